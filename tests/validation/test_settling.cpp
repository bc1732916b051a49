// A granular pile settles to rest on a plane, and 2D mode (disks of unit thickness) gives
// the same motion as a 3D run of spheres kept in the x-z plane with the same masses.
#include <gtest/gtest.h>

#include <fstream>

#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "talus/core/rng.hpp"
#include "test_support.hpp"

using namespace talus;

TEST(Settling, PileComesToRest) {
    auto sim = test::build(R"(
[simulation]
duration = "10 s"
dt_safety = 0.25
[[material]]
name = "m"
density = 2600
normal_stiffness = 2e5
friction = 0.5
restitution = 0.3
local_damping = 0.2
rolling_friction = 0.1
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "m"
[[body]]
material = "m"
region = { kind = "box", min = [0, 0, 0], max = [0.2, 0.2, 0.3] }
fill = { kind = "lattice", packing = "cubic", radius = 0.01, spacing = 0.024, jitter = 0.001 }
)");
    ASSERT_GT(sim.solver.particles.size(), 500u);
    // A few particles roll off the pile's foot before rolling resistance stops them (~3.5 s).
    test::run_for(sim.solver, 4.5);
    double vmax = 0;
    for (const auto& v : sim.solver.particles.velocity) vmax = std::max(vmax, norm(v));
    EXPECT_LT(vmax, 1e-3);
    double zmax = 0;
    for (const auto& x : sim.solver.particles.position) zmax = std::max(zmax, x.z);
    EXPECT_LT(zmax, 0.3);  // it spread out
}

namespace {
std::string disks(int dimension, double density) {
    std::string s = fmt::format(R"(
[simulation]
dimension = {}
duration = "1 s"
dt = "2e-5 s"
[[material]]
name = "m"
density = {}
normal_stiffness = 1e5
friction = 0
restitution = 0.5
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "m"
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [1, 0, 0]
material = "m"
)",
                                dimension, density);
    Rng rng(3);
    for (int k = 0; k < 60; ++k)
        s += fmt::format("[[particle]]\nposition = [{}, 0, {}]\nradius = 0.01\nmaterial = \"m\"\n", 0.012 + 0.025 * (k % 6) + rng.uniform(0, 0.002),
                         0.02 + 0.025 * (k / 6));
    return s;
}
}  // namespace

TEST(Settling, TwoDimensionalModeMatchesPlanarThreeDimensionalRun) {
    const double r = 0.01, rho2 = 2600;
    // Same mass per particle: disk of unit thickness (rho pi r^2) vs sphere (rho' 4/3 pi r^3).
    const double rho3 = rho2 * std::numbers::pi * r * r / (4.0 / 3.0 * std::numbers::pi * r * r * r);
    auto a = test::build(disks(2, rho2));
    auto b = test::build(disks(3, rho3));
    EXPECT_NEAR(a.solver.particles.mass[0], b.solver.particles.mass[0], 1e-12);
    test::run_for(a.solver, 0.5);
    test::run_for(b.solver, 0.5);
    for (std::int64_t id = 0; id < 60; ++id) {
        const Vec3 pa = a.solver.particles.position[static_cast<std::size_t>(a.solver.index_of_id(id))];
        const Vec3 pb = b.solver.particles.position[static_cast<std::size_t>(b.solver.index_of_id(id))];
        EXPECT_NEAR(pa.x, pb.x, 1e-9);
        EXPECT_NEAR(pa.z, pb.z, 1e-9);
        EXPECT_EQ(pa.y, 0);
        EXPECT_NEAR(pb.y, 0, 1e-12);
    }
}

TEST(SettlingLong, EmbeddedDefaultScenarioFinishesInTwoMinutes) {
    const auto dir = test::temp_dir("default");
    const auto start = std::chrono::steady_clock::now();
    ASSERT_EQ(test::run_cli("run --no-progress --threads 2 --out " + (dir / "out").string(), dir / "log"), 0) << test::read_file(dir / "log");
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(wall, 120.0);
    EXPECT_NE(test::read_file(dir / "log").find("embedded default scenario"), std::string::npos);
}

TEST(Settling, UnbalancedForceRatioMarksEquilibrium) {
    // PFC's criterion: a cubic stack on a floor with local damping settles; once
    // mean unbalanced force / mean contact force < 1e-4 the stack is at rest and the floor
    // carries its weight.
    auto sim = test::build(R"(
[simulation]
duration = "5 s"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.5
local_damping = 0.7
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "rock"
[[body]]
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [0.6, 0.6, 0.6] }
fill = { kind = "lattice", packing = "cubic", radius = 0.1 }
)");
    auto& s = sim.solver;
    double t_eq = -1;
    for (int k = 0; k < 200000 && t_eq < 0; ++k) {
        s.step();
        if (k % 100 == 0 && s.time() > 0.05 && s.unbalanced_force_ratio() < 1e-4) t_eq = s.time();
    }
    ASSERT_GT(t_eq, 0) << "no equilibrium within the steps";
    double vmax = 0;
    for (const Vec3& v : s.particles.velocity) vmax = std::max(vmax, norm(v));
    EXPECT_LT(vmax, 1e-3);
    double weight = 0;
    for (std::size_t i = 0; i < s.particles.size(); ++i) weight += s.particles.mass[i] * 9.81;
    EXPECT_NEAR(s.plane_loads()[0].force.z, -weight, 1e-3 * weight);
}

TEST(Settling, RatioBelowStopRuleEndsTheRun) {
    const auto dir = test::temp_dir("ratio_stop");
    std::ofstream(dir / "s.toml") << R"(
[simulation]
duration = "5 s"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.5
local_damping = 0.7
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "rock"
[[body]]
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [0.6, 0.6, 0.6] }
fill = { kind = "lattice", packing = "cubic", radius = 0.1 }
[output]
dir = "out"
frames = false
[[stop]]
ratio_below = 1e-4
after = "0.05 s"
)";
    ASSERT_EQ(test::run_cli("-q run --no-progress " + (dir / "s.toml").string(), dir / "log.txt"), 0) << test::read_file(dir / "log.txt");
    EXPECT_EQ(test::read_json(dir / "out" / "summary.json")["stopped_by"], "ratio_below");
}
