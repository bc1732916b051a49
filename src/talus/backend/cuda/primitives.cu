// The device policy's primitives run against the host's on known inputs (tests/unit/test_cuda_backend.cpp).
#include <cuda_runtime.h>

#include <cmath>
#include <string>
#include <vector>

#include "talus/backend/cuda.hpp"
#include "talus/backend/device.cuh"

namespace talus::cuda {

namespace {

struct Square {  // a TALUS_HD functor over a plain view
    const double* in;
    double* out;
    TALUS_HD void operator()(std::size_t i) const { out[i] = in[i] * in[i]; }
};

struct ValueAt {
    const double* in;
    TALUS_HD double operator()(std::size_t i) const { return in[i]; }
};

struct Max {
    TALUS_HD double operator()(double a, double b) const { return a > b ? a : b; }
};

}  // namespace

PrimitiveCheck check_primitives_on_device() {
    PrimitiveCheck c;
    if (device_count() == 0) return c;
    c.ran = true;
    const std::size_t n = 10007;
    std::vector<double> x(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = std::sin(0.37 * static_cast<double>(i)) * 100;
    double* dx = backend::to_device(x);
    double* dy = backend::to_device(std::vector<double>(n, 0.0));
    if (!dx || !dy) {
        c.mismatches.push_back("cudaMalloc failed");
        return c;
    }
    if (backend::for_each(backend::Device{}, n, Square{dx, dy}) != cudaSuccess) c.mismatches.push_back("for_each: the kernel failed");
    const auto y = backend::to_host(dy, n);
    for (std::size_t i = 0; i < n; ++i)
        if (y[i] != x[i] * x[i]) {
            c.mismatches.push_back("for_each: element " + std::to_string(i));
            break;
        }
    const double host_max = backend::reduce(
        backend::Serial{}, n, -1e300, [&](std::size_t i) { return x[i]; }, [](double a, double b) { return a > b ? a : b; });
    if (backend::reduce(backend::Device{}, n, -1e300, ValueAt{dx}, Max{}) != host_max) c.mismatches.push_back("reduce: max differs from the host's");
    std::vector<int> counts(n);
    for (std::size_t i = 0; i < n; ++i) counts[i] = static_cast<int>(i % 7);
    std::vector<int> host_offsets(n);
    backend::exclusive_scan(backend::Serial{}, counts.data(), n, host_offsets.data(), 5);
    int* dc = backend::to_device(counts);
    backend::exclusive_scan(backend::Device{}, dc, n, dc, 5);
    if (backend::to_host(dc, n) != host_offsets) c.mismatches.push_back("exclusive_scan differs from the host's");
    std::vector<int> keys(n);
    std::vector<int> values(n);
    for (std::size_t i = 0; i < n; ++i) {
        keys[i] = static_cast<int>((i * 7919) % 97);
        values[i] = static_cast<int>(i);
    }
    std::vector<int> hk = keys, hv = values;
    backend::sort_by_key(backend::Serial{}, hk.data(), hv.data(), n, 97);
    int* dk = backend::to_device(keys);
    int* dv = backend::to_device(values);
    backend::sort_by_key(backend::Device{}, dk, dv, n);
    if (backend::to_host(dk, n) != hk || backend::to_host(dv, n) != hv) c.mismatches.push_back("sort_by_key differs from the host's (stable order)");
    cudaFree(dx);
    cudaFree(dy);
    cudaFree(dc);
    cudaFree(dk);
    cudaFree(dv);
    return c;
}

}  // namespace talus::cuda
