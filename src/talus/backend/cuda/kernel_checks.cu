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

/// KickDrift over `a`'s arrays, through host or device pointers alike.
dem::KickDrift kick_drift_of(IntegratorArrays& a, Vec3* x, Vec3* v, Vec3* w, Real* path, const Vec3* f, const Vec3* t, const Real* im, const Real* ii,
                             const Vec3* ref) {
    return {v, w, x, path, f, t, im, ii, ref, a.dt, 0.5 * a.dt, a.trigger, a.planar, a.rotation_frozen};
}

struct MovedFlag {  // KickDrift's result stored, for the device's for_each
    dem::KickDrift step;
    char* moved;
    TALUS_HD void operator()(std::size_t i) const { moved[i] = step(i) ? 1 : 0; }
};
struct FinishWork {  // FinishForces' work stored particle by particle
    dem::FinishForces finish;
    Real* work;
    TALUS_HD void operator()(std::size_t i) const {
        Real w = 0;
        finish(i, w);
        work[i] = w;
    }
};

}  // namespace

using backend::download;
using backend::upload;

void integrate_on_host(IntegratorArrays& a) {
    const std::size_t n = a.position.size();
    a.moved.assign(n, 0);
    a.damping_work.assign(n, 0);
    const auto step = kick_drift_of(a, a.position.data(), a.velocity.data(), a.angular_velocity.data(), a.path_length.data(), a.force.data(),
                                    a.torque.data(), a.inv_mass.data(), a.inv_inertia.data(), a.reference_position.data());
    const dem::FinishForces finish{a.force.data(),
                                   a.torque.data(),
                                   a.velocity.data(),
                                   a.angular_velocity.data(),
                                   a.mass.data(),
                                   a.inv_mass.data(),
                                   a.inv_inertia.data(),
                                   a.contact_class.data(),
                                   a.fixed.data(),
                                   a.classes.data(),
                                   a.gravity,
                                   a.dt,
                                   0.5 * a.dt,
                                   a.planar,
                                   true,
                                   a.rotation_frozen};
    for (std::size_t i = 0; i < n; ++i) a.moved[i] = step(i) ? 1 : 0;
    for (std::size_t i = 0; i < n; ++i) finish(i, a.damping_work[i]);
}

bool integrate_on_device(IntegratorArrays& a) {
    if (device_count() == 0 || a.position.empty()) return false;
    const std::size_t n = a.position.size();
    a.moved.assign(n, 0);
    a.damping_work.assign(n, 0);
    bool ok = true;
    Vec3 *x = upload(a.position, ok), *v = upload(a.velocity, ok), *w = upload(a.angular_velocity, ok), *f = upload(a.force, ok),
         *t = upload(a.torque, ok), *ref = upload(a.reference_position, ok);
    Real *path = upload(a.path_length, ok), *m = upload(a.mass, ok), *im = upload(a.inv_mass, ok), *ii = upload(a.inv_inertia, ok),
         *work = upload(a.damping_work, ok);
    std::int32_t* cls = upload(a.contact_class, ok);
    std::uint8_t* fixed = upload(a.fixed, ok);
    dem::ClassProperties* classes = upload(a.classes, ok);
    char* moved = upload(a.moved, ok);
    if (ok) {
        const backend::Device exec;
        ok = backend::for_each(exec, n, MovedFlag{kick_drift_of(a, x, v, w, path, f, t, im, ii, ref), moved}) == cudaSuccess;
        const dem::FinishForces finish{f, t, v, w, m, im, ii, cls, fixed, classes, a.gravity, a.dt, 0.5 * a.dt, a.planar, true, a.rotation_frozen};
        ok = ok && backend::for_each(exec, n, FinishWork{finish, work}) == cudaSuccess;
    }
    download(x, a.position, ok);
    download(v, a.velocity, ok);
    download(w, a.angular_velocity, ok);
    download(f, a.force, ok);
    download(t, a.torque, ok);
    download(ref, a.reference_position, ok);
    download(path, a.path_length, ok);
    download(m, a.mass, ok);
    download(im, a.inv_mass, ok);
    download(ii, a.inv_inertia, ok);
    download(classes, a.classes, ok);
    download(work, a.damping_work, ok);
    download(cls, a.contact_class, ok);
    download(fixed, a.fixed, ok);
    download(moved, a.moved, ok);
    if (!ok) cudaGetLastError();
    return ok;
}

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
