// The CUDA build evaluates the same contact law on the device; where a GPU is present the
// results must equal the host's (up to fused multiply-add rounding).
#include <gtest/gtest.h>

#ifdef TALUS_HAVE_CUDA
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "talus/backend/cuda.hpp"
#include "talus/dem/contact_models.hpp"
#include "talus/geometry/solid.hpp"
#include "talus/sph/solver.hpp"
#include "test_support.hpp"

using namespace talus;

TEST(CudaBackend, ContactLawMatchesHost) {
    if (cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device here; the kernels were compiled";
    std::vector<cuda::ContactCase> cases;
    for (int k = 0; k < 64; ++k) {
        cuda::ContactCase c{};
        c.params.normal_stiffness = 1e5;
        c.params.shear_stiffness = 4e4;
        c.params.friction = 0.3;
        c.params.normal_damping = 0.2;
        c.params.shear_damping = 0.1;
        c.params.slip_rule = k % 2 ? dem::LinearContact::SlipRule::lammps : dem::LinearContact::SlipRule::pfc;
        c.overlap = 1e-4 * (k + 1);
        c.v_n = -0.01 * k;
        c.m_eff = 0.5;
        c.dt = 1e-5;
        c.n = {0, 0, 1};
        c.v_t = {0.02 * k, 0.01, 0};
        c.shear = {1e-5 * k, 0, 0};
        cases.push_back(c);
    }
    std::vector<cuda::ContactOutcome> out;
    ASSERT_TRUE(cuda::evaluate_on_device(cases, out));
    for (std::size_t k = 0; k < cases.size(); ++k) {
        Vec3 shear = cases[k].shear;
        const auto& c = cases[k];
        const auto host = dem::LinearContact::evaluate(c.params, c.overlap, c.n, c.v_n, c.v_t, c.m_eff, shear, c.dt);
        EXPECT_NEAR(out[k].result.normal_force, host.normal_force, 1e-12 * (1 + std::fabs(host.normal_force)));
        EXPECT_NEAR(out[k].result.tangential_force.x, host.tangential_force.x, 1e-12 * (1 + norm(host.tangential_force)));
        EXPECT_NEAR(out[k].shear.x, shear.x, 1e-15);
    }
}

namespace {

/// Deterministic pseudo-random numbers in [lo, hi) for the cases (a 64-bit LCG).
struct Cases {
    std::uint64_t state = 0x9e3779b97f4a7c15ull;
    double uniform(double lo, double hi) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return lo + (hi - lo) * static_cast<double>(state >> 11) * 0x1.0p-53;
    }
    Vec3 vec(double scale) { return {uniform(-scale, scale), uniform(-scale, scale), uniform(-scale, scale)}; }
    Vec3 unit() {
        const Vec3 v = vec(1);
        return v / norm(v);
    }
};

// Host and device both compile without implicit fused multiply-adds (-ffp-contract=off,
// --fmad=false): they differ only where the device's math library does (exp, log, pow within an
// ulp or two) and where atomics sum in another order: relative 1e-12 in double. The float
// evaluations (the friction laws' transcendentals) differ by a few float ulp: 1e-6 on a
// coefficient of order 0.1-1.
constexpr double tol = 1e-12;
double near(double a) { return tol * (1 + std::fabs(a)); }
void expect_near(const Vec3& device, const Vec3& host, const char* what) {
    const double scale = tol * (1 + norm(host));
    EXPECT_NEAR(device.x, host.x, scale) << what;
    EXPECT_NEAR(device.y, host.y, scale) << what;
    EXPECT_NEAR(device.z, host.z, scale) << what;
}

}  // namespace

TEST(CudaBackend, RollingResistanceMatchesHost) {
    if (cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device here; the kernels were compiled";
    Cases rng;
    std::vector<cuda::RollingCase> cases;
    for (int k = 0; k < 256; ++k)
        cases.push_back({rng.uniform(0, 0.3), rng.uniform(1e4, 1e7), rng.uniform(1e-3, 0.5), rng.uniform(-10, 1e3), 1e-5, rng.unit(), rng.vec(5),
                         rng.vec(k % 3 == 0 ? 10.0 : 1e-3)});  // a third past the plastic limit
    std::vector<cuda::RollingOutcome> out;
    ASSERT_TRUE(cuda::evaluate_on_device(cases, out));
    int plastic = 0;
    for (std::size_t k = 0; k < cases.size(); ++k) {
        const auto& c = cases[k];
        Vec3 moment = c.moment;
        const Real dissipated =
            dem::RollingResistance::evaluate(c.rolling_friction, c.normal_stiffness, c.r_eff, c.f_n, c.n, c.omega_rel, moment, c.dt);
        expect_near(out[k].moment, moment, "rolling moment");
        EXPECT_NEAR(out[k].dissipated, dissipated, near(dissipated));
        plastic += dissipated > 0;
    }
    EXPECT_GT(plastic, 10);  // the cases reach both branches
}

TEST(CudaBackend, ParallelBondMatchesHost) {
    if (cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device here; the kernels were compiled";
    Cases rng;
    std::vector<cuda::BondCase> cases;
    for (int k = 0; k < 256; ++k) {
        cuda::BondCase c{};
        c.params.effective_modulus = k % 2 ? 1e9 : 0;
        c.params.normal_stiffness = 1e11;
        c.params.shear_stiffness = 4e10;
        c.params.stiffness_ratio = 2.5;
        c.params.radius_multiplier = rng.uniform(0.5, 1);
        c.params.tensile_strength = rng.uniform(1e5, 1e7);
        c.params.cohesion = rng.uniform(1e5, 1e7);
        c.params.shear_friction = k % 3 ? 0.5 : 0;
        c.state.normal_force = rng.uniform(-1e4, 1e4);
        c.state.shear_force = rng.vec(1e4);
        c.state.bending_moment = rng.vec(1e3);
        c.state.twisting_moment = rng.uniform(-1e3, 1e3);
        c.r_i = rng.uniform(0.01, 0.5);
        c.r_j = rng.uniform(0.01, 0.5);
        c.dt = 1e-5;
        c.dimension = k % 4 ? 3 : 2;
        c.n = rng.unit();
        c.dv = rng.vec(1);
        c.dw = rng.vec(1);
        cases.push_back(c);
    }
    std::vector<cuda::BondOutcome> out;
    ASSERT_TRUE(cuda::evaluate_on_device(cases, out));
    int broken = 0;
    for (std::size_t k = 0; k < cases.size(); ++k) {
        using dem::ParallelBond;
        const auto& c = cases[k];
        const auto section = ParallelBond::section(c.params, c.r_i, c.r_j, c.dimension);
        auto state = c.state;
        const auto broke = ParallelBond::update(c.params, section, state, c.n, c.dv, c.dw, c.dt);
        EXPECT_NEAR(out[k].section.area, section.area, near(section.area));
        EXPECT_NEAR(out[k].section.kn, section.kn, near(section.kn));
        EXPECT_NEAR(out[k].section.r_over_inertia, section.r_over_inertia, near(section.r_over_inertia));
        EXPECT_NEAR(out[k].state.normal_force, state.normal_force, near(state.normal_force));
        expect_near(out[k].state.shear_force, state.shear_force, "bond shear force");
        expect_near(out[k].state.bending_moment, state.bending_moment, "bond bending moment");
        EXPECT_NEAR(out[k].state.twisting_moment, state.twisting_moment, near(state.twisting_moment));
        EXPECT_EQ(out[k].broke, broke) << "case " << k;
        const Real tau = ParallelBond::shear_strength(c.params, state, section), energy = ParallelBond::elastic_energy(section, state);
        EXPECT_NEAR(out[k].shear_strength, tau, near(tau));
        EXPECT_NEAR(out[k].elastic_energy, energy, near(energy));
        EXPECT_NEAR(out[k].volume_i, geometry::ball_volume(c.r_i, c.dimension), near(1));
        broken += broke != ParallelBond::Break::none;
    }
    EXPECT_GT(broken, 10);
    EXPECT_LT(broken, 246);  // both outcomes are reached
}

TEST(CudaBackend, ClosestPointOnTriangleMatchesHost) {
    if (cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device here; the kernels were compiled";
    Cases rng;
    std::vector<cuda::TriangleCase> cases;
    for (int k = 0; k < 512; ++k) cases.push_back({rng.vec(3), rng.vec(1), rng.vec(1), rng.vec(1)});
    std::vector<geometry::ClosestPoint> out;
    ASSERT_TRUE(cuda::evaluate_on_device(cases, out));
    int features[3] = {0, 0, 0};
    for (std::size_t k = 0; k < cases.size(); ++k) {
        const auto& c = cases[k];
        const auto host = geometry::closest_point_on_triangle(c.p, c.a, c.b, c.c);
        expect_near(out[k].point, host.point, "closest point");
        EXPECT_EQ(out[k].feature, host.feature) << "case " << k;
        EXPECT_EQ(out[k].local, host.local) << "case " << k;
        ++features[static_cast<int>(host.feature)];
    }
    for (int f : features) EXPECT_GT(f, 10);  // faces, edges and vertices all reached
}

TEST(CudaBackend, EveryFrictionLawMatchesHost) {
    if (cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device here; the kernels were compiled";
    Cases rng;
    std::vector<cuda::LawCase> cases{{0, 0, 0}, {0, 1, 1e6}, {1, 0, 0}};  // the limits first
    for (int k = 0; k < 500; ++k) cases.push_back({rng.uniform(0, 20), rng.uniform(0, 50), rng.uniform(0, 5e7)});
    friction::FrictionLaw mizoguchi_eq8;
    ASSERT_TRUE(friction::preset("yigong", mizoguchi_eq8));
    const std::vector<friction::FrictionLaw> laws{
        friction::Constant{0.42},      friction::Mizoguchi{},     mizoguchi_eq8,
        friction::VelocityWeakening{}, friction::SlipWeakening{}, friction::SlipWeakening{0.6, 0.1, 2.0, true}};
    for (const auto& law : laws) {
        std::vector<cuda::LawOutcome> out;
        ASSERT_TRUE(cuda::evaluate_on_device(law, cases, out)) << friction::describe(law);
        friction::with_law(law, [&](const auto& l, auto evaluate) {
            for (std::size_t k = 0; k < cases.size(); ++k) {
                const auto& c = cases[k];
                const Real host = evaluate(l, c.d, c.v, c.sigma);
                const Real host_float = evaluate(l, static_cast<float>(c.d), static_cast<float>(c.v), static_cast<float>(c.sigma));
                EXPECT_NEAR(out[k].mu_double, host, 1e-6) << friction::describe(law) << ", case " << k;
                EXPECT_NEAR(out[k].mu_float, host_float, 1e-6) << friction::describe(law) << ", case " << k;
            }
        });
    }
}

TEST(CudaBackend, IntegratorMatchesHost) {
    if (cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device here; the kernels were compiled";
    Cases rng;
    cuda::IntegratorArrays a;
    const std::size_t n = 1000;
    for (std::size_t i = 0; i < n; ++i) {
        a.position.push_back(rng.vec(10));
        a.reference_position.push_back(a.position.back() + rng.vec(1e-3));
        a.velocity.push_back(rng.vec(2));
        a.angular_velocity.push_back(i % 5 ? rng.vec(3) : Vec3{});  // some at rest: no damping there
        a.force.push_back(rng.vec(1e3));
        a.torque.push_back(rng.vec(10));
        a.path_length.push_back(rng.uniform(0, 1));
        a.mass.push_back(rng.uniform(0.1, 10));
        a.inv_mass.push_back(i % 7 ? 1 / a.mass.back() : 0);  // some fixed
        a.inv_inertia.push_back(i % 7 ? rng.uniform(1, 100) : 0);
        a.contact_class.push_back(static_cast<std::int32_t>(i % 3));
        a.fixed.push_back(i % 7 ? static_cast<std::uint8_t>(dem::fixed_none) : static_cast<std::uint8_t>(dem::fixed_translation | dem::fixed_rotation));
    }
    a.classes = {{0}, {0.7}, {0.3}};
    for (bool planar : {false, true}) {
        cuda::IntegratorArrays host = a, device = a;
        host.planar = device.planar = planar;
        cuda::integrate_on_host(host);
        ASSERT_TRUE(cuda::integrate_on_device(device));
        int moved = 0;
        for (std::size_t i = 0; i < n; ++i) {
            expect_near(device.position[i], host.position[i], "position");
            expect_near(device.velocity[i], host.velocity[i], "velocity");
            expect_near(device.angular_velocity[i], host.angular_velocity[i], "angular velocity");
            expect_near(device.force[i], host.force[i], "force");
            expect_near(device.torque[i], host.torque[i], "torque");
            EXPECT_NEAR(device.path_length[i], host.path_length[i], near(host.path_length[i]));
            EXPECT_NEAR(device.damping_work[i], host.damping_work[i], near(host.damping_work[i]));
            EXPECT_EQ(device.moved[i], host.moved[i]) << "particle " << i;
            moved += host.moved[i];
        }
        EXPECT_GT(moved, 0);
        EXPECT_LT(moved, static_cast<int>(n));  // both answers reached
    }
}

TEST(CudaBackend, ContactPassesMatchHost) {
    if (cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device here; the kernels were compiled";
    // A loose heap of 400 spheres on a floor, against a side plane and a tilted mesh of two
    // triangles, a tenth of the touching pairs bonded: the pair pass and the wall pass on the
    // device, one particle a thread, against the same functors particle by particle on the host.
    Cases rng;
    cuda::ContactPassArrays a;
    const std::size_t n = 400;
    for (std::size_t i = 0; i < n; ++i) {
        a.position.push_back({rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0.02, 1)});
        a.velocity.push_back(rng.vec(0.5));
        a.angular_velocity.push_back(rng.vec(5));
        a.radius.push_back(rng.uniform(0.03, 0.05));
        a.mass.push_back(rng.uniform(0.1, 0.5));
        a.particle_mu.push_back(0.5);
        a.contact_class.push_back(static_cast<std::int32_t>(i % 2));
    }
    a.classes = 3;  // two particle classes and the walls'
    for (int c = 0; c < 9; ++c) {
        dem::LinearContact::Params p;
        p.normal_stiffness = 1e5 * (1 + c % 3);
        p.shear_stiffness = 4e4;
        p.friction = 0.2 + 0.1 * (c % 4);
        p.normal_damping = 0.2;
        p.shear_damping = 0.1;
        p.rolling_friction = 0.05;
        if (c % 4 == 1) {  // some pairs Hertz-Mindlin: the model's dispatch on the device too
            p.model = *dem::contact_model_tag("hertz");
            p.modulus = 2e7;
            p.shear_modulus = 8e6;
        }
        a.contact_table.push_back(p);
    }
    a.bond_params.push_back({});
    a.bond_params[0].effective_modulus = 1e8;
    a.bond_params[0].stiffness_ratio = 2;
    a.bond_params[0].tensile_strength = 1e5;
    a.bond_params[0].cohesion = 1e5;
    a.offsets.push_back(0);
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t j = i + 1; j < n; ++j) {
            if (norm(a.position[i] - a.position[j]) > 1.1 * (a.radius[i] + a.radius[j])) continue;
            a.partners.push_back(static_cast<std::int32_t>(j));
            a.shear.push_back(rng.vec(1e-4));
            a.rolling.push_back(rng.vec(1e-3));
            std::int32_t b = -1;
            if (a.partners.size() % 10 == 0) {
                b = static_cast<std::int32_t>(a.bonds.size());
                dem::Bond bond{static_cast<std::int32_t>(i), static_cast<std::int32_t>(j), 0, {}, 0, 0};
                bond.state.normal_force = rng.uniform(-10, 10);
                bond.state.shear_force = rng.vec(5);
                a.bonds.push_back(bond);
            }
            a.entry_bond.push_back(b);
        }
        a.offsets.push_back(static_cast<std::int32_t>(a.partners.size()));
    }
    a.planes.push_back({{0, 0, 0}, {0, 0, 1}, 2, true});
    a.planes.push_back({{0, 0, 0}, {1, 0, 0}, 2, true});
    a.planes.push_back({{1, 0, 0}, {-1, 0, 0}, 2, false});  // removed: no contacts
    a.vertices = {{0, 1, 0}, {1, 1, 0}, {1, 0.8, 1}, {0, 0.8, 1}};
    a.triangles = {{0, 1, 2}, {0, 2, 3}};
    a.triangle_edges = {{0, 1, 2}, {2, 3, 4}};
    a.mesh_class = 2;
    a.cand_offsets.push_back(0);
    for (std::size_t i = 0; i < n; ++i) {
        a.candidates.push_back(0);
        a.candidates.push_back(1);
        a.cand_offsets.push_back(static_cast<std::int32_t>(a.candidates.size()));
    }
    a.slot_key.assign(n * static_cast<std::size_t>(a.slots), -1);
    a.slot_shear.assign(a.slot_key.size(), Vec3{});
    a.slot_rolling.assign(a.slot_key.size(), Vec3{});
    a.slot_overlap.assign(a.slot_key.size(), 0);
    a.slot_count.assign(n, 0);
    a.rolling_enabled = true;
    cuda::ContactPassArrays host = a, device = a;
    cuda::contact_passes_on_host(host);
    ASSERT_TRUE(cuda::contact_passes_on_device(device));
    double scale = 0;
    for (const Vec3& f : host.force) scale = std::max(scale, norm(f));
    ASSERT_GT(scale, 0);
    int wall_contacts = 0;
    for (std::size_t i = 0; i < n; ++i) {
        EXPECT_NEAR(norm(device.force[i] - host.force[i]), 0, tol * scale) << "force on particle " << i;
        EXPECT_NEAR(norm(device.torque[i] - host.torque[i]), 0, tol * scale) << "torque on particle " << i;
        EXPECT_EQ(device.slot_count[i], host.slot_count[i]) << "wall contacts of particle " << i;
        wall_contacts += host.slot_count[i];
    }
    for (std::size_t k = 0; k < host.slot_key.size(); ++k) {
        EXPECT_EQ(device.slot_key[k], host.slot_key[k]) << "wall slot " << k;
        expect_near(device.slot_shear[k], host.slot_shear[k], "wall spring");
    }
    for (std::size_t k = 0; k < host.shear.size(); ++k) {
        expect_near(device.shear[k], host.shear[k], "pair spring");
        expect_near(device.rolling[k], host.rolling[k], "rolling moment");
    }
    for (std::size_t b = 0; b < host.bonds.size(); ++b) {
        EXPECT_EQ(device.bonds[b].broken, host.bonds[b].broken) << "bond " << b;
        EXPECT_NEAR(device.bonds[b].state.normal_force, host.bonds[b].state.normal_force, near(host.bonds[b].state.normal_force));
    }
    for (std::size_t w = 0; w < host.wall_loads.size(); ++w)
        EXPECT_NEAR(norm(device.wall_loads[w].force - host.wall_loads[w].force), 0, tol * (1 + norm(host.wall_loads[w].force)));
    EXPECT_NEAR(device.damping_work, host.damping_work, near(host.damping_work));
    EXPECT_NEAR(device.friction_work, host.friction_work, near(host.friction_work));
    EXPECT_EQ(device.breaks, host.breaks);
    EXPECT_EQ(host.queued, 0);
    EXPECT_EQ(device.queued, 0);
    EXPECT_EQ(device.parked, host.parked);
    // The case reaches what it checks: wall contacts on the floor and the mesh, bonds, loads.
    EXPECT_GT(wall_contacts, 20);
    EXPECT_GT(host.bonds.size(), 10u);
    EXPECT_GT(norm(host.wall_loads[0].force), 0);
    EXPECT_GT(norm(host.wall_loads[3].force), 0);
    EXPECT_EQ(norm(host.wall_loads[2].force), 0);
}

TEST(CudaBackend, NeighbourBuildMatchesHost) {
    if (cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device here; the kernels were compiled";
    // 3000 spheres of three sizes in a slab: the device's list is the host's, entry for entry
    // (the cell sort is stable on both, so rows come in the same order).
    Cases rng;
    cuda::NeighbourListArrays a;
    for (int i = 0; i < 3000; ++i) {
        a.position.push_back({rng.uniform(0, 2), rng.uniform(0, 1), rng.uniform(0, 0.3)});
        a.radius.push_back(0.01 * (1 + i % 3));
    }
    a.skin = 0.005;
    cuda::NeighbourListArrays host = a, device = a;
    cuda::neighbour_list_on_host(host);
    ASSERT_TRUE(cuda::neighbour_list_on_device(device));
    EXPECT_GT(host.partners.size(), 3000u);
    EXPECT_EQ(device.offsets, host.offsets);
    EXPECT_EQ(device.partners, host.partners);
}

TEST(CudaBackend, PrimitivesMatchTheHost) {
    const auto check = cuda::check_primitives_on_device();
    if (!check.ran) GTEST_SKIP() << "no CUDA device here; the device primitives were compiled";
    for (const auto& m : check.mismatches) ADD_FAILURE() << m;
}

namespace {

/// Three small SPH states that between them take every branch of the passes: a 3D
/// Drucker-Prager block sliding on a no-slip floor (Wendland C2, gradient correction,
/// artificial stress, basal friction); a 2D rheological DP layer on a periodic free-slip floor
/// (cubic spline); 3D water in a box of dynamic boundary particles (linear equation of state, no
/// correction, two boundary tags). Each has taken three steps.
sph::Solver sph_case(int which) {
    sph::Settings s;
    s.dx = 0.02;
    s.rho0 = 2000;
    sph::Material m;
    m.density = 2000;
    if (which == 0) {
        m.model = sph::Model::drucker_prager;
        m.dp = sph::DruckerPrager::from(5e6, 0.3, 200, 0.5, 0.05);
        m.wall_friction = std::tan(0.5);
    } else if (which == 1) {
        s.dimension = 2;
        s.cubic_spline = true;
        s.no_slip = false;
        s.periodic_origin = 0;
        s.periodic_length = 20 * s.dx;
        m.model = sph::Model::rheological_dp;
        m.rdp = sph::RheologicalDP{50, 0.3, 100, 0};
    } else {
        s.dynamic_boundary = true;
        s.gradient_correction = false;
        s.linear_eos = true;
        s.rho0 = m.density = 1000;
        m.model = sph::Model::newtonian;
        m.viscosity = 1e-3;
    }
    s.c0 = 20;
    s.materials = {m};
    sph::Solver solver(s);
    const int nx = which == 1 ? 20 : 6, ny = which == 1 ? 1 : 6, nz = which == 2 ? 8 : 5;
    auto y = [&](int j) { return which == 1 ? 0.0 : (j + 0.5) * s.dx; };
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const double depth = (nz - k - 0.5) * s.dx, p = m.density * 9.81 * depth;
                solver.add_particle({(i + 0.5) * s.dx, y(j), (k + 0.5) * s.dx}, 0, {-0.5 * p, -0.5 * p, -p, 0, 0, 0});
            }
    for (std::size_t i = 0; i < solver.fluid_count(); ++i) solver.velocity[i] = {0.5 + 0.01 * (i % 7), 0, -0.02 * (i % 3)};
    const int layers = which == 2 ? 1 : 3, wide = which == 1 ? 0 : 4;
    for (int k = -layers; k < (which == 2 ? nz + 2 : 0); ++k)
        for (int j = (which == 1 ? 0 : -wide); j < (which == 1 ? 1 : ny + wide); ++j)
            for (int i = (which == 1 ? 0 : -wide); i < (which == 1 ? nx : nx + wide); ++i) {
                const bool inside = k >= 0 && i >= 0 && i < nx && j >= 0 && j < ny;
                if (!inside) solver.add_boundary({(i + 0.5) * s.dx, y(j), (k + 0.5) * s.dx}, {0, 0, 1}, static_cast<std::uint8_t>(k < 0 ? 0 : 1));
            }
    solver.initialize();
    for (int n = 0; n < 3; ++n) solver.step();
    return solver;
}

}  // namespace

TEST(CudaBackend, EverySphPassMatchesTheHost) {
    // One run of each pass on each side from the same arrays: equal to the last places of
    // the device's pow, exp and trigonometric functions (1e-12 of each array's magnitude).
    // The cases are built first, so that without a device their host steps still run.
    std::vector<sph::Solver> cases;
    for (int which = 0; which < 3; ++which) {
        cases.push_back(sph_case(which));
        for (std::size_t i = 0; i < cases.back().fluid_count(); ++i) ASSERT_TRUE(std::isfinite(norm(cases.back().velocity[i])));
    }
    if (cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device here; the SPH kernels were compiled";
    const int expected[3] = {7, 6, 6};  // the passes each case's settings use
    for (int which = 0; which < 3; ++which) {
        const auto check = cuda::check_sph_passes_on_device(cases[static_cast<std::size_t>(which)]);
        ASSERT_TRUE(check.ran);
        EXPECT_EQ(check.passes, expected[which]) << "case " << which;
        for (const auto& m : check.mismatches) ADD_FAILURE() << "case " << which << ": " << m;
        std::printf("SPH case %d: %d passes, worst difference %.2e of an array's magnitude\n", which, check.passes, check.worst);
    }
}


TEST(CudaBackend, SphDeviceStepsMatchTheHost) {
    // Twenty steps of each case on the device and on the host from the same state: the device
    // files its own cells and runs every pass, so the states agree to the device math library's
    // last places as twenty steps amplify them (1e-9 of each field's magnitude); the wall force
    // and the count of escaped particles as the host's.
    std::vector<sph::Solver> cases;
    for (int which = 0; which < 3; ++which) cases.push_back(sph_case(which));
    if (cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device here; the SPH device step was compiled";
    for (int which = 0; which < 3; ++which) {
        sph::Solver host = cases[static_cast<std::size_t>(which)], device_copy = host;
        cuda::SphDevice device(device_copy);
        for (int n = 0; n < 20; ++n) {
            host.step();
            device.step();
        }
        EXPECT_EQ(device.steps(), host.steps());
        EXPECT_DOUBLE_EQ(device.time(), host.time());
        device.download(device_copy);
        auto worst = [](const auto& a, const auto& b, auto magnitude) {
            double scale = 0, diff = 0;
            for (std::size_t i = 0; i < a.size(); ++i) {
                scale = std::max(scale, magnitude(a[i]));
                diff = std::max(diff, magnitude(a[i] - b[i]));
            }
            return scale > 0 ? diff / scale : diff;
        };
        auto vec = [](const Vec3& v) { return norm(v); };
        auto real = [](double x) { return std::fabs(x); };
        EXPECT_LT(worst(host.position, device_copy.position, vec), 1e-9) << "case " << which;
        EXPECT_LT(worst(host.velocity, device_copy.velocity, vec), 1e-9) << "case " << which;
        EXPECT_LT(worst(host.density, device_copy.density, real), 1e-9) << "case " << which;
        EXPECT_LT(worst(host.pressure, device_copy.pressure, real), 1e-9) << "case " << which;
        EXPECT_LT(worst(host.plastic_strain, device_copy.plastic_strain, real), 1e-9) << "case " << which;
        double stress_scale = 0, stress_diff = 0;
        for (std::size_t i = 0; i < host.stress.size(); ++i) {
            const sph::Sym3 &a = host.stress[i], &b = device_copy.stress[i];
            stress_scale = std::max({stress_scale, std::fabs(a.xx), std::fabs(a.zz), std::fabs(a.xz)});
            stress_diff = std::max({stress_diff, std::fabs(a.xx - b.xx), std::fabs(a.zz - b.zz), std::fabs(a.xz - b.xz), std::fabs(a.xy - b.xy)});
        }
        EXPECT_LT(stress_diff, 1e-9 * stress_scale) << "case " << which;
        for (int tag = 0; tag < (which == 2 ? 2 : 1); ++tag) {  // the water's box has a floor (0) and walls (1)
            const Vec3 h = host.wall_force(tag), d = device.wall_force(tag);
            EXPECT_LT(norm(h - d), 1e-9 * (1 + norm(h))) << "case " << which << ", tag " << tag;
        }
        // A domain that cuts the material in half: the same particles escape on both sides.
        Vec3 lo{-1, -1, -1}, hi{1, 1, 1};
        hi.x = 0.5 * (host.position.front().x + host.position[host.fluid_count() - 1].x);
        const sph::Escaped e{lo, hi, host.settings.dimension == 2, host.position.data(), host.density.data(), host.material.data(),
                             host.settings.materials.data()};
        std::size_t count = 0;
        for (std::size_t i = 0; i < host.fluid_count(); ++i) count += e(i) != 0 ? 1 : 0;
        EXPECT_GT(count, 0u);
        EXPECT_EQ(device.escaped(lo, hi), count) << "case " << which;
    }
}

TEST(CudaBackend, AnSphRunOnTheDeviceMatchesTheCpuRun) {
    // The program end to end: the same scenario with --device cpu and --device cuda. Without a
    // device, --device cuda is a located error (exit 2) and nothing is written.
    const auto dir = test::temp_dir("cuda_sph_run");
    std::ofstream(dir / "s.toml") << R"([simulation]
method = "sph"
dimension = 2
duration = "0.1 s"
[sph]
dx = "0.01 m"
domain_min = [-0.05, 0, -0.05]
domain_max = [0.6, 0, 0.4]
[output]
every = "0.05 s"
forces_every = "0.01 s"
[[material]]
name = "water"
density = "1000 kg/m3"
model = "newtonian"
viscosity = "1 mPa s"
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [1, 0, 0]
[[body]]
material = "water"
region = { kind = "box", min = [0, 0, 0], max = [0.2, 0, 0.2] }
fill = { kind = "lattice" }
)";
    const std::string scenario = (dir / "s.toml").string();
    if (cuda::device_count() == 0) {
        EXPECT_EQ(test::run_cli(fmt::format("run {} --device cuda --out {}", scenario, (dir / "gpu").string()), dir / "gpu.log"), 2);
        EXPECT_NE(test::read_file(dir / "gpu.log").find("error: --device: cuda: no CUDA device found"), std::string::npos) << test::read_file(dir / "gpu.log");
        EXPECT_FALSE(std::filesystem::exists(dir / "gpu"));
        GTEST_SKIP() << "no CUDA device here: only the refusal was checked";
    }
    ASSERT_EQ(test::run_cli(fmt::format("run {} --out {}", scenario, (dir / "cpu").string()), dir / "cpu.log"), 0) << test::read_file(dir / "cpu.log");
    ASSERT_EQ(test::run_cli(fmt::format("run {} --device cuda --out {}", scenario, (dir / "gpu").string()), dir / "gpu.log"), 0)
        << test::read_file(dir / "gpu.log");
    const auto cpu = test::read_json(dir / "cpu" / "summary.json"), gpu = test::read_json(dir / "gpu" / "summary.json");
    EXPECT_EQ(gpu["sph"]["device"], "cuda");
    EXPECT_EQ(cpu["sph"]["device"], "cpu");
    EXPECT_EQ(gpu["particles"], cpu["particles"]);
    EXPECT_EQ(gpu["steps"], cpu["steps"]);
    // The force and energy histories, and every particle's position and velocity after 0.1 s of
    // a dam break: within 1e-5 of each column's largest magnitude (the files print 6 to 10
    // digits; a wrong pass on the device misses by the quantity itself). final_particles.csv is
    // read up to its first text column (group), after id, x, y, z, vx, vy, vz.
    auto compare = [&](const std::string& name, std::size_t columns) {
        const auto a = test::csv_numbers(dir / "cpu" / name, columns), b = test::csv_numbers(dir / "gpu" / name, columns);
        ASSERT_EQ(a.size(), b.size()) << name;
        ASSERT_FALSE(a.empty()) << name;
        for (std::size_t k = 1; k < a.front().size(); ++k) {
            double scale = 0, diff = 0;
            for (std::size_t i = 0; i < a.size(); ++i) {
                scale = std::max(scale, std::fabs(a[i][k]));
                diff = std::max(diff, std::fabs(a[i][k] - b[i][k]));
            }
            EXPECT_LE(diff, 1e-5 * scale) << name << ", column " << k;
        }
    };
    compare("forces.csv", 0);
    compare("history.csv", 0);
    compare("final_particles.csv", 7);
}

#else
TEST(CudaBackend, NotCompiled) { GTEST_SKIP() << "configure with -DTALUS_CUDA=ON to build the CUDA backend"; }
#endif
