#pragma once
// The device policy of the parallel primitives (backend/backend.hpp), for .cu translation units
// compiled by nvcc with -DTALUS_CUDA=ON: the same four calls over device arrays, with CUB and
// Thrust from the CUDA toolkit. The functor is a TALUS_HD one over plain views (pointers and
// sizes): no std::string, std::vector, std::visit or allocation inside.
#include <cstdint>
#include <vector>

#include <cuda_runtime.h>
#include <thrust/device_ptr.h>
#include <thrust/execution_policy.h>
#include <thrust/iterator/counting_iterator.h>
#include <thrust/scan.h>
#include <thrust/sort.h>
#include <thrust/transform_reduce.h>

#include "talus/backend/backend.hpp"

namespace talus::backend {

/// The CUDA device this process uses (cudaSetDevice is the caller's).
struct Device {
    // The kernels' launch bound: the SPH Rates pass needs 255 registers a thread, so 256 threads
    // fill an sm_90 block's 65,536; the bound keeps the compiler to it.
    static constexpr int max_block = 256;
    int block = max_block;  // threads a block, at most max_block
};

namespace detail {
template <class Index, class F>
__global__ void __launch_bounds__(Device::max_block) for_each_kernel(Index n, F f) {
    const Index i = static_cast<Index>(blockIdx.x) * blockDim.x + threadIdx.x;
    if (i < n) f(i);
}
template <class In, class Out, class F>
struct Map {
    const In* in;
    Out* out;
    F f;
    __device__ void operator()(std::size_t k) const { out[k] = f(in[k]); }
};
}  // namespace detail

/// f(i) for every i in [0, n) on the device, one thread an index. Synchronizes before it
/// returns; a launch or kernel error is returned (cudaSuccess when none).
template <class Index, class F>
cudaError_t for_each(const Device& exec, Index n, F f) {
    if (n == 0) return cudaSuccess;
    if (exec.block <= 0 || exec.block > Device::max_block) return cudaErrorInvalidConfiguration;
    const auto blocks = static_cast<unsigned>((n + exec.block - 1) / exec.block);
    detail::for_each_kernel<<<blocks, exec.block>>>(n, f);
    const cudaError_t launched = cudaGetLastError();
    return launched != cudaSuccess ? launched : cudaDeviceSynchronize();
}

/// The reduction of map(i) over [0, n) on the device. Exact for min, max and logical
/// operations; a floating-point sum is deterministic for a device and n (Thrust's fixed tree).
template <class T, class Index, class Map, class Combine>
T reduce(const Device&, Index n, T init, Map map, Combine combine) {
    return thrust::transform_reduce(thrust::device, thrust::counting_iterator<Index>(0), thrust::counting_iterator<Index>(n), map, init, combine);
}

/// out[i] = init + in[0] + ... + in[i-1] over device arrays (`out` may be `in`).
template <class T>
void exclusive_scan(const Device&, const T* in, std::size_t n, T* out, T init) {
    thrust::exclusive_scan(thrust::device, in, in + n, out, init);
}

/// Sorts device keys ascending, and values with them; equal keys keep their order (key_count:
/// as the host's, a bound Thrust does not need).
template <class Key, class Value>
void sort_by_key(const Device&, Key* keys, Value* values, std::size_t n, Key /*key_count*/ = 0) {
    thrust::stable_sort_by_key(thrust::device, keys, keys + n, values);
}

/// A copy of `v` in device memory, for the caller to cudaFree; nullptr when `v` is empty or the
/// copy could not be made.
template <class T>
T* to_device(const std::vector<T>& v) {
    T* d = nullptr;
    if (v.empty() || cudaMalloc(&d, sizeof(T) * v.size()) != cudaSuccess) return nullptr;
    if (cudaMemcpy(d, v.data(), sizeof(T) * v.size(), cudaMemcpyHostToDevice) != cudaSuccess) {
        cudaFree(d);
        return nullptr;
    }
    return d;
}

/// n elements of device memory copied back; empty on a CUDA error.
template <class T>
std::vector<T> to_host(const T* d, std::size_t n) {
    std::vector<T> v(n);
    if (n > 0 && (!d || cudaMemcpy(v.data(), d, sizeof(T) * n, cudaMemcpyDeviceToHost) != cudaSuccess)) v.clear();
    return v;
}

/// upload: `v` in device memory, `ok` false if it could not be (an empty `v` gives nullptr and
/// stays ok); download: back into `v` while `ok`, then the device copy is freed either way.
template <class T>
T* upload(const std::vector<T>& v, bool& ok) {
    T* d = to_device(v);
    ok = ok && (v.empty() || d);
    return d;
}
template <class T>
void download(T* d, std::vector<T>& v, bool& ok) {
    if (ok && !v.empty()) {
        auto back = to_host(d, v.size());
        ok = back.size() == v.size();
        if (ok) v.swap(back);
    }
    cudaFree(d);
}

/// out[k] = f(in[k]) for every element, on the device: copies `in` over, runs f one thread an
/// element, copies the results back. For checking device code against the host's on known
/// inputs. False, and `out` empty, on any CUDA error (or no device).
template <class In, class Out, class F>
bool map_on_device(const std::vector<In>& in, std::vector<Out>& out, F f) {
    out.clear();
    if (in.empty()) return true;
    const std::size_t n = in.size();
    In* d_in = to_device(in);
    Out* d_out = to_device(std::vector<Out>(n));
    bool ok = d_in && d_out && for_each(Device{}, n, detail::Map<In, Out, F>{d_in, d_out, f}) == cudaSuccess;
    if (ok) out = to_host(d_out, n);
    ok = ok && out.size() == n;
    cudaFree(d_in);
    cudaFree(d_out);
    if (!ok) {
        cudaGetLastError();
        out.clear();
    }
    return ok;
}

}  // namespace talus::backend
