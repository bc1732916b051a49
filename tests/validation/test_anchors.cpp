// Ground anchors: a sphere hanging on an anchor stretches it by m g / k; an anchor pulled
// past its capacity ("60 t", the Cidu anchors') breaks at it.
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <numbers>

#include "test_support.hpp"

using namespace talus;

namespace {
std::string anchored(const char* particle_extra, const char* gravity, const char* inclination) {
    return fmt::format(R"(
[simulation]
duration = "5 s"
gravity = {}
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
local_damping = 0.7
[[particle]]
position = [0, 0, 0]
radius = 0.1
material = "rock"
group = "slide"
{}
[[anchor]]
group = "slide"
start = [0, 0, 0]
azimuth = "135 deg"
inclination = "{}"
length = "20 m"
capacity = "60 t"
stiffness = "1e7 N/m"
)",
                       gravity, particle_extra, inclination);
}
}  // namespace

TEST(Anchors, HangingSphereStretchesItsAnchorByWeightOverStiffness) {
    // The tendon points straight up (inclination -90 deg below horizontal).
    auto sim = test::build(anchored("", "[0, 0, -9.81]", "-90 deg"));
    ASSERT_EQ(sim.solver.anchors.size(), 1u);
    EXPECT_NEAR(sim.solver.anchors[0].ground.z, 20, 1e-9);
    test::run_for(sim.solver, 1.0);
    const double m = 2600 * 4.0 / 3 * std::numbers::pi * 1e-3;
    EXPECT_NEAR(-sim.solver.particles.position[0].z, m * 9.81 / 1e7, 0.01 * m * 9.81 / 1e7);
    EXPECT_NEAR(sim.solver.anchors[0].tension, m * 9.81, 0.01 * m * 9.81);
}

TEST(Anchors, PulledAnchorBreaksAtItsCapacity) {
    // The head is dragged up-slope at 0.1 m/s, away from the ground end 20 m down at 20 deg.
    auto sim = test::build(anchored("fixed = true\nvelocity = [-0.0664, 0.0664, 0.0342]", "[0, 0, 0]", "20 deg"));
    auto& s = sim.solver;
    double peak = 0;
    for (int k = 0; k < 100000 && !s.anchors[0].broken; ++k) {
        peak = std::max(peak, s.anchors[0].tension);
        s.step();
    }
    EXPECT_EQ(s.anchors_broken(), 1);
    const double capacity = 60e3 * 9.80665;  // 60 tonne-force
    EXPECT_NEAR(peak, capacity, 0.01 * capacity);
    EXPECT_LT(peak, capacity);
}

TEST(Anchors, RunWritesAnchorCountsAndLines) {
    const auto dir = test::temp_dir("anchors_run");
    std::ofstream(dir / "a.toml") << anchored("", "[0, 0, -9.81]", "-90 deg") << "[output]\ndir = \"out\"\nevery = \"0.5 s\"\n";
    ASSERT_EQ(test::run_cli("-q run --no-progress --stop-at 1 " + (dir / "a.toml").string(), dir / "log.txt"), 0) << test::read_file(dir / "log.txt");
    EXPECT_NE(test::read_file(dir / "out" / "history.csv").find(",anchors_intact,anchors_broken"), std::string::npos);
    EXPECT_EQ(test::read_json(dir / "out" / "summary.json")["anchors"]["installed"], 1);
    EXPECT_NE(test::read_file(dir / "out" / "anchors_00000.vtp").find("NumberOfLines=\"1\""), std::string::npos);
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / "anchors.pvd"));
}
