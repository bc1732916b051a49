// Clumps' mass properties and rigid rotation (src/talus/dem/clump.hpp, rigid_body.hpp):
// - the union of member spheres against closed forms: one sphere, a box-shaped clump of 24
//   spheres that touch but do not overlap (turned by a known rotation, so that the principal
//   axes must come back as that rotation's), and a dumbbell of two overlapping spheres, its lens
//   counted once (a body of revolution whose profile is a polynomial, integrated exactly);
// - the free rotation: a tumbling asymmetric body keeps its angular momentum to round-off and
//   its energy to the splitting's second-order error, a symmetric top precesses at
//   (I_3 - I_1) / I_1 omega_3, and a spin about a principal axis turns the body as it should;
// - in the solver: a free clump keeps its momentum, energy and shape (its members never touch
//   each other), a sphere striking one conserves linear and angular momentum, one rests on a
//   floor with the union's weight, and a checkpoint resumes it bit for bit.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include <fstream>
#include <sstream>
#include <utility>

#include "talus/analysis/runout.hpp"
#include "talus/dem/clump.hpp"
#include "talus/dem/rigid_body.hpp"
#include "talus/dem/solver.hpp"
#include "talus/io/table.hpp"
#include "talus/terrain/raster.hpp"
#include "test_support.hpp"

using namespace talus;
using dem::ClumpMember;
using dem::Quaternion;

namespace {

const double pi = std::numbers::pi;

double sphere_volume(double r) { return 4.0 / 3.0 * pi * r * r * r; }

/// Three-point Gauss-Legendre on [a, b]: exact for polynomials up to degree 5.
template <class F>
double gauss3(F f, double a, double b) {
    const double m = 0.5 * (a + b), h = 0.5 * (b - a), t = std::sqrt(0.6);
    return h * (5.0 / 9.0 * f(m - h * t) + 8.0 / 9.0 * f(m) + 5.0 / 9.0 * f(m + h * t));
}

}  // namespace

TEST(ClumpUnion, OneSphere) {
    const double r = 0.7;
    const auto u = dem::union_properties({{{1.0, -2.0, 3.0}, r}});
    const double v = sphere_volume(r);
    std::printf("sphere: volume %.3g, inertia %.3g %.3g %.3g\n", u.volume / v - 1, u.inertia[0] / (0.4 * v * r * r) - 1, u.inertia[1] / (0.4 * v * r * r) - 1,
                u.inertia[2] / (0.4 * v * r * r) - 1);
    // Measured 2026-12-22 at the default 400 columns: volume 8.4e-6 over, inertia 1.6e-5 and
    // 3.2e-5 over (the midpoint rule across the silhouette columns errs upwards, and I_zz takes
    // it from both x and y; z is exact along each column). The tolerances: twice that.
    EXPECT_NEAR(u.volume / v, 1, 2e-5);
    EXPECT_NEAR(u.centroid.x, 1.0, 1e-12);
    EXPECT_NEAR(u.centroid.y, -2.0, 1e-12);
    EXPECT_NEAR(u.centroid.z, 3.0, 1e-12);
    for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(u.inertia[static_cast<std::size_t>(k)] / (0.4 * v * r * r), 1, 6e-5);
        EXPECT_NEAR(u.inertia[static_cast<std::size_t>(k + 3)] / (v * r * r), 0, 1e-9);
    }
}

TEST(ClumpUnion, ErrorFallsWithTheColumns) {
    // The silhouette columns' error: at least halved from 50 to 200 columns (h^1.5 gives 8x).
    const double v = sphere_volume(1);
    const double coarse = std::fabs(dem::union_properties({{{0, 0, 0}, 1}}, 50).volume / v - 1);
    const double fine = std::fabs(dem::union_properties({{{0, 0, 0}, 1}}, 200).volume / v - 1);
    EXPECT_LT(fine, 0.5 * coarse);
    EXPECT_LT(coarse, 1e-3);
}

TEST(ClumpUnion, BoxOfTouchingSpheresTurned) {
    // 4 x 3 x 2 spheres of radius r at spacing 2 r (touching, no overlap), then turned by q.
    const double r = 0.5;
    const Quaternion q = Quaternion::about(normalized(Vec3{1, 2, 3}), 0.7);
    const Vec3 shift{10, -4, 2};
    std::vector<ClumpMember> members;
    std::vector<Vec3> local;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 2; ++k) {
                const Vec3 p{(i - 1.5) * 2 * r, (j - 1.0) * 2 * r, (k - 0.5) * 2 * r};
                local.push_back(p);
                members.push_back({shift + q.rotate(p), r});
            }
    const auto u = dem::union_properties(members);
    const double vs = sphere_volume(r), v = 24 * vs;
    std::printf("box: volume %.3g\n", u.volume / v - 1);
    // The closed form on the box's own axes: each sphere's 2/5 m r^2 plus its parallel axis.
    std::array<double, 3> moments{};
    for (const Vec3& p : local)
        for (int a = 0; a < 3; ++a) moments[static_cast<std::size_t>(a)] += 0.4 * vs * r * r + vs * (norm2(p) - p[a] * p[a]);
    EXPECT_NEAR(u.volume / v, 1, 2e-5);
    EXPECT_NEAR(norm(u.centroid - shift), 0, 1e-5 * r);
    // Ascending: x (the long side) has the smallest moment, then y, then z.
    for (int a = 0; a < 3; ++a) {
        std::printf("box: moment %d %.3g\n", a, u.principal_moments[a] / moments[static_cast<std::size_t>(a)] - 1);
        EXPECT_NEAR(u.principal_moments[a] / moments[static_cast<std::size_t>(a)], 1, 5e-5) << "axis " << a;  // measured 1.9e-5 to 2.4e-5
    }
    // The principal axes are the box's axes, turned by q (each up to its sign).
    for (int a = 0; a < 3; ++a) {
        Vec3 e{};
        e[a] = 1;
        EXPECT_NEAR(std::fabs(dot(u.orientation.rotate(e), q.rotate(e))), 1, 1e-6) << "axis " << a;
    }
}

TEST(ClumpUnion, DumbbellCountsItsLensOnce) {
    // Two spheres of radius r, centres d apart on x (d < 2 r): a body of revolution with the
    // profile rho^2(x) = r^2 - (|x| - d/2)^2, so V = 2 int pi rho^2, I_xx = 2 int pi rho^4 / 2 and
    // I_yy = 2 int (pi rho^4 / 4 + pi rho^2 x^2) over [0, d/2 + r]: polynomials, integrated exactly.
    const double r = 1.0, d = 1.2;
    const auto u = dem::union_properties({{{-0.5 * d, 0, 0}, r}, {{0.5 * d, 0, 0}, r}});
    const auto rho2 = [&](double x) { return r * r - (x - 0.5 * d) * (x - 0.5 * d); };
    const double end = 0.5 * d + r;
    const double v = 2 * gauss3([&](double x) { return pi * rho2(x); }, 0, end);
    const double ixx = 2 * gauss3([&](double x) { return 0.5 * pi * rho2(x) * rho2(x); }, 0, end);
    const double iyy = 2 * gauss3([&](double x) { return 0.25 * pi * rho2(x) * rho2(x) + pi * rho2(x) * x * x; }, 0, end);
    // The lens formula agrees: two spheres less pi (4 r + d) (2 r - d)^2 / 12.
    EXPECT_NEAR(v, 2 * sphere_volume(r) - pi * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12, 1e-12);
    std::printf("dumbbell: volume %.3g, inertia %.3g %.3g %.3g\n", u.volume / v - 1, u.inertia[0] / ixx - 1, u.inertia[1] / iyy - 1, u.inertia[2] / iyy - 1);
    // Measured: volume 6.8e-6, inertia 2.5e-5, 1.4e-5, 2.4e-5 over.
    EXPECT_NEAR(u.volume / v, 1, 2e-5);
    EXPECT_NEAR(u.inertia[0] / ixx, 1, 5e-5);
    EXPECT_NEAR(u.inertia[1] / iyy, 1, 5e-5);
    EXPECT_NEAR(u.inertia[2] / iyy, 1, 5e-5);
    EXPECT_NEAR(norm(u.centroid), 0, 1e-9);
}

TEST(ClumpUnion, BadMembersAreRefused) {
    EXPECT_THROW(dem::union_properties({}), std::invalid_argument);
    EXPECT_THROW(dem::union_properties({{{0, 0, 0}, 0}}), std::invalid_argument);
    EXPECT_THROW(dem::union_properties({{{0, 0, 0}, 1}, {{std::nan(""), 0, 0}, 1}}), std::invalid_argument);
}

namespace {

double energy(const Vec3& momentum, const Vec3& inverse) {
    return 0.5 * (momentum.x * momentum.x * inverse.x + momentum.y * momentum.y * inverse.y + momentum.z * momentum.z * inverse.z);
}

}  // namespace

TEST(RigidRotation, TumblingBodyKeepsItsAngularMomentumAndEnergy) {
    // I = 1, 2, 3, spun nearly about the intermediate axis: the unstable case, which flips over
    // and over (Dzhanibekov). 100,000 steps of 1e-3 s.
    const Vec3 inverse{1, 0.5, 1.0 / 3};
    Quaternion q = Quaternion::about(normalized(Vec3{0.3, -1, 0.5}), 1.1);
    Vec3 pi_body{0.02, 2, 0.01};
    const Vec3 l0 = q.rotate(pi_body);
    const double e0 = energy(pi_body, inverse);
    int flips = 0;
    double worst_energy = 0;
    for (int step = 0; step < 100000; ++step) {
        const double before = pi_body.y;
        dem::rotate_freely(q, pi_body, inverse, 1e-3);
        flips += (before > 0) != (pi_body.y > 0);
        worst_energy = std::max(worst_energy, std::fabs(energy(pi_body, inverse) / e0 - 1));
    }
    std::printf("tumbling: %d flips, worst energy error %.3g, momentum error %.3g\n", flips, worst_energy, norm(q.rotate(pi_body) - l0) / norm(l0));
    EXPECT_GE(flips, 3) << "the body must tumble for the test to mean anything";
    EXPECT_NEAR(norm(q.rotate(pi_body) - l0) / norm(l0), 0, 1e-11);
    EXPECT_LT(worst_energy, 1e-7);  // measured: 7e-9 (second order in dt, bounded: no drift)
    EXPECT_NEAR(q.norm(), 1, 1e-14);
}

TEST(RigidRotation, SymmetricTopPrecesses) {
    // I_1 = I_2 = 1, I_3 = 2: the body-frame (omega_1, omega_2) turns at
    // Omega = (I_3 - I_1) / I_1 omega_3 = 0.5 rad/s about axis 3, omega_3 = pi_3 / I_3 = 0.5.
    const Vec3 inverse{1, 1, 0.5};
    Quaternion q;
    Vec3 pi_body{0.3, 0, 1};
    for (int step = 0; step < 10000; ++step) dem::rotate_freely(q, pi_body, inverse, 1e-3);
    const double angle = 0.5 * 10;
    EXPECT_NEAR(pi_body.x, 0.3 * std::cos(angle), 1e-6);
    EXPECT_NEAR(pi_body.y, 0.3 * std::sin(angle), 1e-6);
    EXPECT_NEAR(pi_body.z, 1, 1e-9);  // kept by the exact flow; the splitting's sub-steps move it at O(dt^2)
}

TEST(RigidRotation, SpinAboutAPrincipalAxisTurnsTheBody) {
    // Spinning at 2 rad/s about body axis 3 (aligned with z) for 0.5 s: 1 rad about z.
    const Vec3 inverse{1, 0.5, 0.25};
    Quaternion q;
    Vec3 pi_body{0, 0, 8};  // omega_3 = 8 / 4 = 2 rad/s
    for (int step = 0; step < 500; ++step) dem::rotate_freely(q, pi_body, inverse, 1e-3);
    const Vec3 x = q.rotate({1, 0, 0});
    EXPECT_NEAR(x.x, std::cos(1.0), 1e-12);
    EXPECT_NEAR(x.y, std::sin(1.0), 1e-12);
    EXPECT_NEAR(x.z, 0, 1e-12);
    EXPECT_NEAR(norm(q.unrotate(x) - Vec3{1, 0, 0}), 0, 1e-14);
}

// ---- Clumps in the solver -------------------------------------------------------------------

namespace {

/// A scenario of one material ("rock", k_n = 1e7 N/m, no contact damping, friction 0.5) and
/// `extra` TOML (walls, particles, clumps), dt 1e-4 s.
std::string clump_text(const std::string& extra, const Vec3& gravity, double local_damping = 0, double friction = 0.5) {
    return fmt::format(R"(
[simulation]
duration = "1 s"
dt = "1e-4 s"
gravity = [{}, {}, {}]
threads = 1
[[material]]
name = "rock"
density = 2000
normal_stiffness = 1e7
friction = {}
local_damping = {}
)",
                       gravity.x, gravity.y, gravity.z, friction, local_damping) +
           extra;
}

/// clump_text's model, built; the clumps are added to the solver by the caller.
scenario::BuiltSimulation clump_model(const std::string& extra, const Vec3& gravity, double local_damping = 0, double friction = 0.5) {
    return scenario::build_simulation(test::parse(clump_text(extra, gravity, local_damping, friction)), 1);
}

const char* const floor_wall = R"(
[[wall]]
name = "floor"
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "rock"
)";

/// Three unequal overlapping spheres: an asymmetric body.
std::vector<ClumpMember> lump(const Vec3& at) {
    return {{at + Vec3{0, 0, 0}, 0.30}, {at + Vec3{0.35, 0.05, 0}, 0.22}, {at + Vec3{-0.1, 0.3, 0.15}, 0.18}};
}

}  // namespace

TEST(ClumpInSolver, FreeTumblingKeepsMomentumEnergyAndShape) {
    // No gravity, nothing to touch: the clump drifts at its velocity and tumbles freely; its
    // overlapping members must not push each other apart.
    auto sim = clump_model("[[particle]]\nposition = [50, 50, 50]\nradius = 0.1\nmaterial = \"rock\"\n", {0, 0, 0});
    dem::Solver& s = sim.solver;
    const auto members = lump({0, 0, 0});
    const std::size_t c = s.add_clump(members, 2000, {0.5, -0.2, 0.1}, 0, 0, 0);
    s.clumps[c].momentum = {0.3, 2.0, -0.5};  // about an axis near none of the principal ones
    s.initialize();
    const Vec3 l0 = s.clumps[c].momentum, x0 = s.clumps[c].position;
    const double e0 = s.energy().kinetic;
    auto distance = [&](int a, int b) { return norm(s.particles.position[static_cast<std::size_t>(s.clumps[c].members[static_cast<std::size_t>(a)])] - s.particles.position[static_cast<std::size_t>(s.clumps[c].members[static_cast<std::size_t>(b)])]); };
    const double d01 = distance(0, 1), d02 = distance(0, 2), d12 = distance(1, 2);
    EXPECT_EQ(s.contact_count(), 0u) << "members of one clump never touch";
    test::run_for(s, 0.5);
    EXPECT_NEAR(norm(s.clumps[c].momentum - l0) / norm(l0), 0, 1e-12);
    EXPECT_NEAR(s.energy().kinetic / e0, 1, 1e-6);
    EXPECT_NEAR(norm(s.clumps[c].position - (x0 + 0.5 * Vec3{0.5, -0.2, 0.1})), 0, 1e-9);
    EXPECT_NEAR(distance(0, 1), d01, 1e-12);
    EXPECT_NEAR(distance(0, 2), d02, 1e-12);
    EXPECT_NEAR(distance(1, 2), d12, 1e-12);
    // The members move with the body: v = V + w x r.
    const Vec3 w = s.clumps[c].angular_velocity();
    for (const std::int32_t i : s.clumps[c].members) {
        const Vec3 r = s.particles.position[static_cast<std::size_t>(i)] - s.clumps[c].position;
        EXPECT_NEAR(norm(s.particles.velocity[static_cast<std::size_t>(i)] - (s.clumps[c].velocity + cross(w, r))), 0, 1e-12);
    }
}

TEST(ClumpInSolver, ASphereStrikingAClumpConservesMomentum) {
    // A free sphere thrown at the clump, no gravity: the contact acts on one member, the body
    // takes its force and moment; linear and angular momentum (about the origin) are kept to
    // round-off. Frictionless: with friction the pair law's moments use the radii as lever arms,
    // not the contact point, and angular momentum drifts by the overlap's share (4e-4 here).
    auto sim = clump_model("[[particle]]\nposition = [1.2, 0.1, 0.05]\nradius = 0.2\nmaterial = \"rock\"\n", {0, 0, 0}, 0, 0);
    dem::Solver& s = sim.solver;
    s.particles.velocity[0] = {-3, 0, 0};
    const std::size_t c = s.add_clump(lump({0, 0, 0}), 2000, {0, 0, 0}, 0, 0, 0);
    s.initialize();
    auto momenta = [&] {
        const dem::Clump& b = s.clumps[c];
        const auto ball = static_cast<std::size_t>(s.index_of_id(0));  // the scenario's particle (the rebuild reorders)
        const double m = s.particles.mass[ball];
        const Vec3 p = m * s.particles.velocity[ball] + b.mass * b.velocity;
        const Vec3 l = cross(s.particles.position[ball], m * s.particles.velocity[ball]) + s.particles.inertia[ball] * s.particles.angular_velocity[ball] +
                       cross(b.position, b.mass * b.velocity) + b.momentum;
        return std::pair{p, l};
    };
    const auto [p0, l0] = momenta();
    test::run_for(s, 0.4);
    const auto [p1, l1] = momenta();
    EXPECT_GT(norm(s.clumps[c].velocity), 0.5) << "the sphere must have struck the clump";
    EXPECT_NEAR(norm(p1 - p0) / norm(p0), 0, 1e-12);
    EXPECT_NEAR(norm(l1 - l0), 0, 1e-9 * (norm(l0) + norm(p0)));
}

TEST(ClumpInSolver, RestsOnAFloorWithItsOwnWeight) {
    // A dumbbell of two overlapping spheres dropped onto a floor, local damping 0.7: it comes to
    // rest on it, and the floor carries the clump's weight, the union's mass (the lens once) -
    // not the two spheres' masses.
    auto sim = clump_model(std::string(floor_wall) + R"(
[[particle]]
position = [50, 50, 50]
radius = 0.1
material = "rock"
fixed = true
)",
                           {0, 0, -9.81}, 0.7);
    dem::Solver& s = sim.solver;
    const double r = 0.3, d = 0.36;
    const std::size_t c = s.add_clump({{{-0.5 * d, 0, 0.31}, r}, {{0.5 * d, 0, 0.31}, r}}, 2000, {0, 0, 0}, 0, 0, 0);
    s.initialize();
    test::run_for(s, 2.0);
    const double lens = pi * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12, union_mass = 2000 * (2 * sphere_volume(r) - lens);
    EXPECT_NEAR(s.clumps[c].mass / union_mass, 1, 3e-5);
    EXPECT_LT(norm(s.clumps[c].velocity), 1e-4);
    EXPECT_NEAR(-s.plane_loads()[0].force.z / (union_mass * 9.81), 1, 1e-3);
    EXPECT_NEAR(s.clumps[c].position.z, r - union_mass * 9.81 / 2 / 1e7, 2e-4);  // both members on the floor, each k_n = 1e7
}

TEST(ClumpInSolver, CheckpointResumesBitForBit) {
    auto make = [] {
        auto sim = clump_model(std::string(floor_wall) + R"(
[[particle]]
position = [0.1, 0.0, 1.2]
radius = 0.2
material = "rock"
)",
                               {0, 0, -9.81}, 0.2);
        sim.solver.add_clump(lump({0, 0, 0.4}), 2000, {0.3, 0, 0}, 0, 0, 0);
        sim.solver.clumps[0].momentum = {0.1, -0.2, 0.3};
        sim.solver.initialize();
        return sim;
    };
    auto whole = make();
    test::run_for(whole.solver, 0.3);
    std::stringstream state;
    whole.solver.save_state(state);
    test::run_for(whole.solver, 0.3);
    auto resumed = make();
    resumed.solver.load_state(state);
    test::run_for(resumed.solver, 0.3);
    ASSERT_EQ(resumed.solver.particles.size(), whole.solver.particles.size());
    for (std::size_t i = 0; i < whole.solver.particles.size(); ++i) {
        EXPECT_EQ(resumed.solver.particles.position[i].x, whole.solver.particles.position[i].x) << i;
        EXPECT_EQ(resumed.solver.particles.position[i].z, whole.solver.particles.position[i].z) << i;
    }
    EXPECT_EQ(resumed.solver.clumps[0].orientation.w, whole.solver.clumps[0].orientation.w);
    EXPECT_EQ(resumed.solver.clumps[0].momentum.y, whole.solver.clumps[0].momentum.y);
}

TEST(ClumpInSolver, FrozenRotationStopsASpinningClump) {
    // A stage's fix_rotation: a clump that was turning stops turning, its members keep their
    // places on it and carry no spin (they would otherwise slide on their contacts at w x r).
    auto sim = clump_model("[[particle]]\nposition = [50, 50, 50]\nradius = 0.1\nmaterial = \"rock\"\n", {0, 0, 0});
    dem::Solver& s = sim.solver;
    const std::size_t c = s.add_clump(lump({0, 0, 0}), 2000, {0.1, 0, 0}, 0, 0, 0);
    s.clumps[c].momentum = {0.3, 2.0, -0.5};
    s.initialize();
    test::run_for(s, 0.1);
    s.settings.rotation_frozen = true;
    const dem::Quaternion q = s.clumps[c].orientation;
    test::run_for(s, 0.1);
    EXPECT_EQ(norm(s.clumps[c].momentum), 0);
    EXPECT_EQ(s.clumps[c].orientation.w, q.w);
    for (const std::int32_t i : s.clumps[c].members) {
        EXPECT_EQ(norm(s.particles.angular_velocity[static_cast<std::size_t>(i)]), 0);
        EXPECT_NEAR(norm(s.particles.velocity[static_cast<std::size_t>(i)] - s.clumps[c].velocity), 0, 1e-15);
    }
}

TEST(ClumpInSolver, ManyClumpsOnTwoThreadsAreDeterministicAndKeepTheirShapes) {
    // 27 lumps dropped in a heap on a floor, 2 threads: the particles are reordered at the
    // rebuilds (the members' indices renumbered), the clump loops run in parallel; two runs
    // agree bit for bit, and every clump keeps its members' distances.
    auto run = [] {
        auto sim = clump_model(std::string(floor_wall) + "[[particle]]\nposition = [50, 50, 50]\nradius = 0.1\nmaterial = \"rock\"\nfixed = true\n",
                               {0, 0, -9.81}, 0.2);
        sim.solver.settings.threads = 2;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                for (int k = 0; k < 3; ++k) sim.solver.add_clump(lump({0.9 * i + 0.05 * k, 0.9 * j, 0.4 + 0.9 * k}), 2000, {}, 0, 0, 0);
        sim.solver.initialize();
        test::run_for(sim.solver, 0.6);
        return sim;
    };
    const auto a = run(), b = run();
    EXPECT_GT(a.solver.rebuilds(), 3);
    for (std::size_t i = 0; i < a.solver.particles.size(); ++i) EXPECT_EQ(a.solver.particles.position[i].z, b.solver.particles.position[i].z) << i;
    const auto shape = lump({0, 0, 0});
    for (const dem::Clump& c : a.solver.clumps) {
        const auto& x = a.solver.particles.position;
        EXPECT_NEAR(norm(x[static_cast<std::size_t>(c.members[0])] - x[static_cast<std::size_t>(c.members[1])]), norm(shape[0].centre - shape[1].centre), 1e-12);
        EXPECT_NEAR(norm(x[static_cast<std::size_t>(c.members[1])] - x[static_cast<std::size_t>(c.members[2])]), norm(shape[1].centre - shape[2].centre), 1e-12);
        EXPECT_NEAR(a.solver.particles.radius[static_cast<std::size_t>(c.members[2])], shape[2].radius, 0);
    }
}

TEST(ClumpInSolver, BadClumpsAreRefused) {
    auto sim = clump_model("[[particle]]\nposition = [0, 0, 0]\nradius = 0.1\nmaterial = \"rock\"\n", {0, 0, 0});
    EXPECT_THROW(sim.solver.add_clump({}, 2000, {}, 0, 0, 0), std::invalid_argument);
    EXPECT_THROW(sim.solver.add_clump({{{1, 1, 1}, 0.2}}, 0, {}, 0, 0, 0), std::invalid_argument);
    EXPECT_THROW(sim.solver.add_clump({{{1, 1, 1}, -0.2}}, 2000, {}, 0, 0, 0), std::invalid_argument);
}

TEST(ClumpInSolver, AScenarioClumpRunsStopsAndResumesBitForBit) {
    // [[clump]] from a scenario: a dumbbell thrown along a floor against a sphere, stopped
    // half-way and resumed from its checkpoint.
    const auto dir = test::temp_dir("clump_resume");
    std::ofstream(dir / "s.toml") << clump_text(std::string(floor_wall) + R"(
[checkpoint]
every = "0.25 s"
[[clump]]
material = "rock"
group = "block"
members = [{ position = [0, 0, 0.6], radius = 0.5 }, { position = [0.6, 0, 0.6], radius = 0.5 }]
velocity = [2, 0, 0]
[[particle]]
position = [2.5, 0, 0.5]
radius = 0.5
material = "rock"
)",
                                                {0, 0, -9.81}, 0.1);
    auto sc = scenario::parse_scenario_file(dir / "s.toml");
    run::RunOptions opt;
    opt.progress = false;
    sc.output.dir = (dir / "whole").string();
    const auto whole = run::run_scenario(sc, opt);
    EXPECT_EQ(whole.stopped_by, "duration");
    const auto resumed = test::run_stopped_and_resumed(sc, dir / "resumed", opt, 0.5);
    EXPECT_EQ(resumed.state_checksum, whole.state_checksum);
    EXPECT_EQ(resumed.steps, whole.steps);
}

TEST(ClumpInResults, AClumpIsOneBodyInMonitorsHistoryForcesDepositsAndAnalysis) {
    // A dumbbell of two equal overlapping spheres (ids 1 and 2) and a free sphere (id 0) dropped
    // onto a flat terrain. Everything that counts particles counts the clump once; what sums
    // masses gets the clump's (its union's), not its members' spheres.
    const auto dir = test::temp_dir("clump_results");
    terrain::Raster flat;
    flat.cols = flat.rows = 20;
    flat.dx = 0.25;
    flat.dy = -0.25;
    flat.x0 = -2;
    flat.y0 = 3;
    flat.values.assign(400, 0.0);
    terrain::write_geotiff(dir / "flat.tif", flat);
    std::ofstream(dir / "s.toml") << clump_text(fmt::format(R"(
[output]
dir = "{}"
every = "0.1 s"
history_every = "0.01 s"
[terrain]
file = "{}"
material = "rock"
[deposit]
porosity = 0
[[clump]]
material = "rock"
group = "block"
members = [{{ position = [0, 0, 0.8], radius = 0.3 }}, {{ position = [0.4, 0, 0.8], radius = 0.3 }}]
velocity = [0.5, 0, 0]
[[particle]]
position = [1.5, 0.5, 0.5]
radius = 0.25
material = "rock"
group = "probe"
[[monitor]]
name = "by_member"
target = {{ id = 2 }}
every = "0.01 s"
[[monitor]]
name = "blocks"
target = {{ group = "block" }}
every = "0.01 s"
)",
                                                            (dir / "out").string(), (dir / "flat.tif").string()),
                                                {0, 0, -9.81});  // no local damping: it would take a share of the weight that no wall carries
    auto sc = scenario::parse_scenario_file(dir / "s.toml");
    sc.simulation.duration = 0.4;
    run::RunOptions opt;
    opt.progress = false;
    run::run_scenario(sc, opt);
    const auto out = dir / "out";

    // final_particles.csv: the members carry the clump's id, and their masses sum to its mass.
    const Json summary = test::read_json(out / "summary.json");
    const double clump_mass = summary["clumps"]["mass_kg"];
    const auto table = io::read_text_table(out / "final_particles.csv");
    const int col_id = table.column("id", true), col_clump = table.column("clump", true), col_mass = table.column("mass", true);
    ASSERT_EQ(table.rows.size(), 3u);
    double member_mass = 0;
    Vec3 mid;
    for (std::size_t r = 0; r < 3; ++r) {
        const bool member = table.number(r, col_id) > 0;
        EXPECT_EQ(table.number(r, col_clump), member ? 1 : -1);  // the clump's id: its first member's
        if (member) {
            member_mass += table.number(r, col_mass);
            for (int c = 0; c < 3; ++c) mid[c] += 0.5 * table.number(r, table.column(std::string(1, "xyz"[c]), true));
        }
    }
    EXPECT_NEAR(member_mass, clump_mass, 1e-8 * clump_mass);

    // A monitor on a member's id follows the clump: its centroid (the members' midpoint here).
    const auto by_member = test::csv_numbers(out / "monitor_by_member.csv"), blocks = test::csv_numbers(out / "monitor_blocks.csv");
    ASSERT_FALSE(by_member.empty());
    EXPECT_NEAR(by_member.back()[0], 0.4, 1e-9);
    EXPECT_NEAR(norm(Vec3{by_member.back()[1], by_member.back()[2], by_member.back()[3]} - mid), 0, 1e-6);
    for (std::size_t k = 1; k <= 3; ++k) EXPECT_DOUBLE_EQ(blocks.back()[k], by_member.back()[k]);  // the group's one body

    // kinematics.csv: the block group is one body.
    const auto kin = io::read_text_table(out / "kinematics.csv");
    const int group = kin.column("group", true), count = kin.column("particles", true);
    for (std::size_t r = 0; r < kin.rows.size(); ++r)
        EXPECT_EQ(kin.number(r, count), 1) << kin.rows[r][static_cast<std::size_t>(group)];

    // forces.csv: the force on the terrain and the moving mass's momentum balance m g - dP/dt
    // agree, which needs the clump's own mass, momentum and force.
    const auto forces = test::csv_numbers(out / "forces.csv");
    ASSERT_GT(forces.size(), 10u);
    double worst = 0, largest = 0;
    for (std::size_t r = 1; r < forces.size(); ++r) {
        worst = std::max(worst, std::fabs(forces[r][3] - forces[r][6]));
        largest = std::max(largest, std::fabs(forces[r][3]));
    }
    EXPECT_GT(largest, 100.0);  // it has landed
    EXPECT_LT(worst, 1e-6 * largest);

    // The deposit: the clump's union once (the members' spheres overlap) and the sphere.
    const double density = 2000, sphere = 4.0 / 3.0 * std::numbers::pi * std::pow(0.25, 3);
    EXPECT_NEAR(summary["deposit"]["volume_method"]["volume_m3"].get<double>(), clump_mass / density + sphere, 1e-9);

    // Frames: the member spheres, with their clump's id.
    EXPECT_NE(test::read_file(out / "frame_00004.vtp").find("Name=\"clump\""), std::string::npos);

    // talus analyze: two bodies.
    const auto run = analysis::read_run(out);
    ASSERT_EQ(run.particles.size(), 2u);
    EXPECT_EQ(run.particles[1].id, 1);
    EXPECT_NEAR(run.particles[1].mass, clump_mass, 1e-8 * clump_mass);
    EXPECT_NEAR(norm(run.particles[1].position - mid), 0, 1e-6);
}

// ---- Blocks cut by joint sets (body.cut_by) -----------------------------------------------

namespace {

/// A 10 m cube of cubic-packed spheres (r = 0.5 m) cut by `sets` ([[joint_set]] TOML).
std::string cube_cut(const std::string& sets, const std::string& cut_by) {
    return std::string(R"(
[simulation]
duration = "0.01 s"
gravity = [0, 0, 0]
threads = 1
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e8
friction = 0.5
[[body]]
name = "source"
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [10, 10, 10] }
fill = { kind = "lattice", packing = "cubic", radius = 0.5 }
cut_by = )") + cut_by + "\n" +
           sets;
}

const char* const three_orthogonal = R"(
[[joint_set]]
name = "ns"
dip_direction = "090/90"
spacing = "5 m"
[[joint_set]]
name = "ew"
dip_direction = "000/90"
spacing = "5 m"
[[joint_set]]
name = "bedding"
dip_direction = "000/0"
spacing = "5 m"
)";

}  // namespace

TEST(JointCutBlocks, ThreeOrthogonalSetsCutACubeIntoEightBlocks) {
    auto sim = scenario::build_simulation(test::parse(cube_cut(three_orthogonal, R"(["ns", "ew", "bedding"])")), 1);
    const auto& clumps = sim.solver.clumps;
    ASSERT_EQ(clumps.size(), 8u);
    const double density = 2600, block = 125;  // 5 m cubes [m3]
    for (const dem::Clump& c : clumps) {
        EXPECT_EQ(c.members.size(), 125u);  // 5 x 5 x 5 spheres
        // The mass is the block's (the spheres fill pi / 6 of it); the inertia the spheres' scaled to it.
        EXPECT_NEAR(c.mass, density * block, 1e-9 * density * block);
        // A cube's m a^2 / 6 = 4.167 m; the spheres' lattice: m (2 + 2 + 0.4 x 0.25) = 4.1 m, 1.6 % less.
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(c.moments[a] / (c.mass * 25.0 / 6.0), 4.1 / (25.0 / 6.0), 1e-9);
        // Each block is a cube's quarter-octant: its centroid at 2.5 or 7.5 on each axis.
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(std::fabs(c.position[a] - 5), 2.5, 1e-9);
    }
    ASSERT_EQ(sim.scene.bodies.size(), 1u);
    EXPECT_EQ(sim.scene.bodies[0].blocks, 8u);
    EXPECT_EQ(sim.scene.bodies[0].block_spheres_min, 125u);
    EXPECT_EQ(sim.scene.bodies[0].block_spheres_max, 125u);
}

TEST(JointCutBlocks, TheXinmoSetsCutCellsOfTheirParallelepipedsVolume) {
    // Seed 003's three sets at 20 m: a block between two planes of each is a parallelepiped of
    // volume s^3 / |n1 . (n2 x n3)|. In a 120 m cube of 2 m spheres the largest blocks are
    // whole cells; their share of the region's volume is their spheres' (the lattice's cells).
    const std::string sets = R"(
[[joint_set]]
name = "j1"
strike_dip = "N70W/51SW"
spacing = "20 m"
[[joint_set]]
name = "j2"
strike_dip = "N7E/71NW"
spacing = "20 m"
[[joint_set]]
name = "j3"
strike_dip = "N40E/29NW"
spacing = "20 m"
)";
    std::string toml = cube_cut(sets, R"(["j1", "j2", "j3"])");
    toml.replace(toml.find("max = [10, 10, 10]"), 18, "max = [120, 120, 120]");
    toml.replace(toml.find("radius = 0.5"), 12, "radius = 1.0");
    auto sc = test::parse(toml);
    auto sim = scenario::build_simulation(sc, 1);
    Vec3 n[3];
    for (int k = 0; k < 3; ++k) n[k] = sc.joint_sets[static_cast<std::size_t>(k)].normal;
    const double cell = 8000 / std::fabs(dot(n[0], cross(n[1], n[2])));
    double largest = 0, total = 0;
    for (const dem::Clump& c : sim.solver.clumps) {
        largest = std::max(largest, c.volume);
        total += c.volume;
    }
    std::printf("xinmo sets: %zu blocks, cell %.0f m3, largest %.0f m3\n", sim.solver.clumps.size(), cell, largest);
    EXPECT_NEAR(total, 120.0 * 120 * 120, 1e-6 * total);  // the mass is the region's
    EXPECT_NEAR(largest / cell, 1, 0.1);                  // a whole cell, to the lattice's 2 m grain
    EXPECT_GT(sim.solver.clumps.size(), 0.8 * 120.0 * 120 * 120 / cell);
}

TEST(JointCutBlocks, BadCutsAreLocatedErrors) {
    auto error = [](const std::string& toml) {
        try {
            scenario::build_simulation(test::parse(toml), 1);
        } catch (const InputError& e) { return std::string(e.what()); }
        return std::string();
    };
    // A spacing wider than the body: the set cuts nothing.
    std::string wide(three_orthogonal);
    wide.replace(wide.rfind("spacing = \"5 m\""), 15, "spacing = \"50 m\"");
    const std::string none = error(cube_cut(wide, R"(["ns", "ew", "bedding"])"));
    EXPECT_NE(none.find("joint_set[2].spacing: joint set \"bedding\" cuts no block of body \"source\""), std::string::npos) << none;
    EXPECT_NE(none.find("test.toml:"), std::string::npos) << none;
    // One plane (no spacing) that misses the body.
    const std::string miss = error(cube_cut("[[joint_set]]\nname = \"far\"\ndip_direction = \"000/0\"\norigin = [0, 0, 50]\n", R"(["far"])"));
    EXPECT_NE(miss.find("joint_set[0].origin: joint set \"far\" cuts no block"), std::string::npos) << miss;
    // A name that is no joint set.
    const std::string typo = error(cube_cut(three_orthogonal, R"(["ns", "ew", "beding"])"));
    EXPECT_NE(typo.find("body[0].cut_by: no [[joint_set]] named \"beding\""), std::string::npos) << typo;
    // An attitude that cannot be parsed.
    const std::string attitude = error(cube_cut("[[joint_set]]\nname = \"j\"\nstrike_dip = \"N70W/SW51x\"\nspacing = \"5 m\"\n", R"(["j"])"));
    EXPECT_NE(attitude.find("joint_set[0].strike_dip"), std::string::npos) << attitude;
    // Bond strengths on a set that only cuts blocks; a set that does neither.
    const std::string strength = error(cube_cut(std::string(three_orthogonal) + "tensile_strength = \"1 MPa\"\n", R"(["ns", "ew", "bedding"])"));
    EXPECT_NE(strength.find("joint_set[2].tensile_strength: is a strength or stiffness of the joint's bonds"), std::string::npos) << strength;
    const std::string idle = error(cube_cut(three_orthogonal, R"(["ns", "ew"])"));
    EXPECT_NE(idle.find("joint_set[2]: joint set \"bedding\" weakens no bond"), std::string::npos) << idle;
    // Blocks turn as bodies: no fix_rotation with cut_by.
    std::string spinless = cube_cut(three_orthogonal, R"(["ns", "ew", "bedding"])");
    spinless.replace(spinless.find("cut_by ="), 8, "fix_rotation = true\ncut_by =");
    const std::string frozen = error(spinless);
    EXPECT_NE(frozen.find("body[0].fix_rotation: is given with cut_by"), std::string::npos) << frozen;
    // Blocks are clumps: 3D only.
    std::string planar = cube_cut(three_orthogonal, R"(["ns", "ew", "bedding"])");
    planar.replace(planar.find("threads = 1"), 11, "threads = 1\ndimension = 2");
    const std::string flat = error(planar);
    EXPECT_NE(flat.find("body[0].cut_by: rigid blocks are clumps, which are 3D"), std::string::npos) << flat;
}

TEST(JointCutBlocks, ARunReportsItsBlocks) {
    const auto dir = test::temp_dir("blocks_run");
    std::ofstream(dir / "s.toml") << cube_cut(three_orthogonal, R"(["ns", "ew", "bedding"])");
    auto sc = scenario::parse_scenario_file(dir / "s.toml");
    sc.output.dir = (dir / "out").string();
    run::RunOptions opt;
    opt.progress = false;
    run::run_scenario(sc, opt);
    const Json s = test::read_json(dir / "out" / "summary.json");
    const Json& b = s["bodies"][0]["blocks"];
    EXPECT_EQ(b["count"].get<int>(), 8);
    EXPECT_DOUBLE_EQ(b["spheres_mean"].get<double>(), 125);
    EXPECT_NEAR(b["volume_lost_percent"].get<double>(), 100 * (1 - std::numbers::pi / 6), 1e-6);
    EXPECT_EQ(s["clumps"]["count"].get<int>(), 8);
    EXPECT_NEAR(s["clumps"]["mass_kg"].get<double>(), 2600.0 * 1000, 1e-3);
}
