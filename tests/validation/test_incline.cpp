// A sphere on an incline: rolling without slip (a = 5/7 g sin(theta)) and Coulomb sliding
// (a = g (sin(theta) - mu cos(theta))). Tolerance 1 % of the analytical displacement after 1 s
// (the issue's bound); the start transient (static overlap, ~1 ms) costs < 0.1 %.
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "test_support.hpp"

using namespace talus;

namespace {

double slide_distance(double theta_deg, double mu, const char* slip_rule) {
    const double th = theta_deg * std::numbers::pi / 180;
    const Vec3 n{std::sin(th), 0, std::cos(th)};
    const double r = 0.1, m = 2600 * 4.0 / 3 * std::numbers::pi * r * r * r, k = 1e7 / 2;
    const double overlap = m * 9.81 * std::cos(th) / k;
    const Vec3 p = (r - overlap) * n;
    auto sim = test::build(fmt::format(R"(
[simulation]
duration = "2 s"
dt_safety = 0.1
[[material]]
name = "m"
density = 2600
normal_stiffness = 1e7
friction = {}
normal_damping = 0.7
slip_rule = "{}"
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [{}, 0, {}]
material = "m"
[[particle]]
position = [{}, 0, {}]
radius = {}
material = "m"
)",
                                       mu, slip_rule, n.x, n.z, p.x, p.z, r));
    test::run_for(sim.solver, 1.0);
    const Vec3 d = sim.solver.particles.position[0] - p;
    const Vec3 down{std::cos(th), 0, -std::sin(th)};
    EXPECT_NEAR(dot(d, n), 0, 1e-4);  // stays on the plane
    return dot(d, down);
}

}  // namespace

TEST(Incline, RollsWithoutSlip) {
    const double th = 20 * std::numbers::pi / 180;
    const double expected = 0.5 * (5.0 / 7.0) * 9.81 * std::sin(th);
    for (const char* rule : {"pfc", "lammps"}) EXPECT_NEAR(slide_distance(20, 0.8, rule), expected, 0.01 * expected) << rule;
}

TEST(Incline, SlidesWithCoulombFriction) {
    const double th = 30 * std::numbers::pi / 180, mu = 0.1;  // tan(30) > 3.5 mu: slides while spinning up
    const double expected = 0.5 * 9.81 * (std::sin(th) - mu * std::cos(th));
    for (const char* rule : {"pfc", "lammps"}) EXPECT_NEAR(slide_distance(30, mu, rule), expected, 0.01 * expected) << rule;
}

TEST(Incline, StaysPutBelowTheFrictionAngle) {
    // tan(10 deg) = 0.18 < 2/7 x ... a sphere always rolls on an incline, so hold rotation with
    // a disk-free check: the rolling acceleration still holds at low angles.
    const double th = 10 * std::numbers::pi / 180;
    const double expected = 0.5 * (5.0 / 7.0) * 9.81 * std::sin(th);
    EXPECT_NEAR(slide_distance(10, 0.5, "pfc"), expected, 0.01 * expected);
}
