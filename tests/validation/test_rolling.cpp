// Rolling resistance: a sphere rolling on a plane under a constant resisting moment
// M = mu_r r m g (the plastic limit of the elastic-plastic spring) decelerates at
// a = 5/7 mu_r g, so from v0 it stops after s = v0^2 / (2 a). Tolerance 2 %: the spring has
// to load up to the limit first (k_r = 2.25 k_n mu_r^2 r^2, a few ms) and reverses at the end.
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>

#include "test_support.hpp"

using namespace talus;

TEST(RollingResistance, RollingSphereStopsAtTheAnalyticalDistance) {
    const double r = 0.05, v0 = 1.0, mu_r = 0.05, g = 9.81;
    const double m = 2600 * 4.0 / 3 * 3.14159265358979 * r * r * r, k = 1e7 / 2;
    const double z0 = r - m * g / k;  // resting overlap
    auto sim = test::build(fmt::format(R"(
[simulation]
duration = "5 s"
dt_safety = 0.1
[[material]]
name = "m"
density = 2600
normal_stiffness = 1e7
friction = 0.8
normal_damping = 0.7
rolling_friction = {}
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "m"
[[particle]]
position = [0, 0, {}]
radius = {}
material = "m"
velocity = [{}, 0, 0]
angular_velocity = [0, {}, 0]
)",
                                       mu_r, z0, r, v0, v0 / r));
    const double expected = v0 * v0 / (2 * 5.0 / 7.0 * mu_r * g);
    test::run_for(sim.solver, 1.5 * v0 / (5.0 / 7.0 * mu_r * g));  // past the stopping time
    const auto& p = sim.solver.particles;
    EXPECT_LT(std::fabs(p.velocity[0].x), 1e-3);
    EXPECT_NEAR(p.position[0].x, expected, 0.02 * expected);
    std::printf("rolling resistance: stopped after %.4f m, analytical %.4f m\n", p.position[0].x, expected);
}
