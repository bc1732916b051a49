// Device kernels built from the host/device law headers (one source for CPU and GPU).
#include <cuda_runtime.h>

#include <string>

#include "talus/backend/cuda.hpp"

namespace talus::cuda {

namespace {

__global__ void evaluate_contacts(const ContactCase* cases, ContactOutcome* out, int n) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= n) return;
    ContactCase c = cases[i];
    Vec3 shear = c.shear;
    out[i].result = dem::LinearContact::evaluate(c.params, c.overlap, c.n, c.v_n, c.v_t, c.m_eff, shear, c.dt);
    out[i].shear = shear;
}

}  // namespace

int device_count() {
    int n = 0;
    if (cudaGetDeviceCount(&n) != cudaSuccess) {
        cudaGetLastError();  // clear the sticky "no driver" error
        return 0;
    }
    return n;
}

std::string device_description(int device) {
    cudaDeviceProp prop{};
    if (cudaGetDeviceProperties(&prop, device) != cudaSuccess) return "unknown device";
    return std::string(prop.name) + " (sm_" + std::to_string(prop.major) + std::to_string(prop.minor) + ", " +
           std::to_string(prop.totalGlobalMem >> 20) + " MiB)";
}

bool evaluate_on_device(const std::vector<ContactCase>& cases, std::vector<ContactOutcome>& out) {
    out.clear();
    if (device_count() == 0 || cases.empty()) return false;
    const int n = static_cast<int>(cases.size());
    ContactCase* d_cases = nullptr;
    ContactOutcome* d_out = nullptr;
    bool ok = cudaMalloc(&d_cases, sizeof(ContactCase) * n) == cudaSuccess && cudaMalloc(&d_out, sizeof(ContactOutcome) * n) == cudaSuccess &&
              cudaMemcpy(d_cases, cases.data(), sizeof(ContactCase) * n, cudaMemcpyHostToDevice) == cudaSuccess;
    if (ok) {
        evaluate_contacts<<<(n + 127) / 128, 128>>>(d_cases, d_out, n);
        out.resize(cases.size());
        ok = cudaGetLastError() == cudaSuccess && cudaMemcpy(out.data(), d_out, sizeof(ContactOutcome) * n, cudaMemcpyDeviceToHost) == cudaSuccess;
    }
    cudaFree(d_cases);
    cudaFree(d_out);
    if (!ok) out.clear();
    return ok;
}

}  // namespace talus::cuda
