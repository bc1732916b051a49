// The TALUS_HD headers evaluated on the device, for comparison with the host
// (tests/unit/test_cuda_backend.cpp): one functor a header, run by backend::map_on_device.
#include <cuda_runtime.h>

#include <string>

#include "talus/backend/cuda.hpp"
#include "talus/backend/device.cuh"
#include "talus/geometry/solid.hpp"

namespace talus::cuda {

namespace {

struct ContactKernel {
    TALUS_HD ContactOutcome operator()(const ContactCase& c) const {
        ContactOutcome o;
        o.shear = c.shear;
        o.result = dem::LinearContact::evaluate(c.params, c.overlap, c.n, c.v_n, c.v_t, c.m_eff, o.shear, c.dt);
        return o;
    }
};

struct RollingKernel {
    TALUS_HD RollingOutcome operator()(const RollingCase& c) const {
        RollingOutcome o;
        o.moment = c.moment;
        o.dissipated = dem::RollingResistance::evaluate(c.rolling_friction, c.normal_stiffness, c.r_eff, c.f_n, c.n, c.omega_rel, o.moment, c.dt);
        return o;
    }
};

struct BondKernel {
    TALUS_HD BondOutcome operator()(const BondCase& c) const {
        using dem::ParallelBond;
        BondOutcome o;
        o.section = ParallelBond::section(c.params, c.r_i, c.r_j, c.dimension);
        o.state = c.state;
        o.broke = ParallelBond::update(c.params, o.section, o.state, c.n, c.dv, c.dw, c.dt);
        o.shear_strength = ParallelBond::shear_strength(c.params, o.state, o.section);
        o.elastic_energy = ParallelBond::elastic_energy(o.section, o.state);
        o.volume_i = geometry::ball_volume(c.r_i, c.dimension);
        return o;
    }
};

struct TriangleKernel {
    TALUS_HD geometry::ClosestPoint operator()(const TriangleCase& c) const { return geometry::closest_point_on_triangle(c.p, c.a, c.b, c.c); }
};

/// A law of known type with its evaluator, as with_law hands them to the DEM loops.
template <class Law, class Evaluate>
struct LawKernel {
    Law law;
    Evaluate evaluate;
    TALUS_HD LawOutcome operator()(const LawCase& c) const {
        return {evaluate(law, c.d, c.v, c.sigma), evaluate(law, static_cast<float>(c.d), static_cast<float>(c.v), static_cast<float>(c.sigma))};
    }
};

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
    return device_count() > 0 && backend::map_on_device(cases, out, ContactKernel{});
}

bool evaluate_on_device(const std::vector<RollingCase>& cases, std::vector<RollingOutcome>& out) {
    return device_count() > 0 && backend::map_on_device(cases, out, RollingKernel{});
}

bool evaluate_on_device(const std::vector<BondCase>& cases, std::vector<BondOutcome>& out) {
    return device_count() > 0 && backend::map_on_device(cases, out, BondKernel{});
}

bool evaluate_on_device(const std::vector<TriangleCase>& cases, std::vector<geometry::ClosestPoint>& out) {
    return device_count() > 0 && backend::map_on_device(cases, out, TriangleKernel{});
}

bool evaluate_on_device(const friction::FrictionLaw& law, const std::vector<LawCase>& cases, std::vector<LawOutcome>& out) {
    if (device_count() == 0) return false;
    bool ok = false;
    friction::with_law(law, [&]<class Law, class Evaluate>(const Law& l, Evaluate e) {
        ok = backend::map_on_device(cases, out, LawKernel<Law, Evaluate>{l, e});
    });
    return ok;
}

}  // namespace talus::cuda
