#pragma once
// The CUDA backend's host interface. Compiled only with -DTALUS_CUDA=ON; kernels are built
// from the same TALUS_HD law headers as the CPU code (dem/linear_contact.hpp).
#include <string>
#include <vector>

#include "talus/dem/linear_contact.hpp"

namespace talus::cuda {

/// Number of usable CUDA devices (0 when there is none or no driver).
int device_count();
std::string device_description(int device);

/// One contact-law evaluation, for checking the device code against the host code.
struct ContactCase {
    dem::LinearContact::Params params;
    Real overlap, v_n, m_eff, dt;
    Vec3 n, v_t, shear;
};
struct ContactOutcome {
    dem::LinearContact::Result result;
    Vec3 shear;
};

/// Evaluates every case on device 0. Returns false (and leaves `out` empty) without a device.
bool evaluate_on_device(const std::vector<ContactCase>& cases, std::vector<ContactOutcome>& out);

/// The device policy's for_each, reduce, exclusive_scan and sort_by_key (backend/device.cuh) on
/// known inputs, against the host policies: `ran` is false without a device.
struct PrimitiveCheck {
    bool ran = false;
    std::vector<std::string> mismatches;
};
PrimitiveCheck check_primitives_on_device();

}  // namespace talus::cuda
