// Energy: an undamped, frictionless elastic gas conserves total energy (velocity Verlet is
// symplectic: the error stays bounded), and with damping and friction the dissipated terms
// close the budget. The dissipation integrals are evaluated once per step, an O(dt / t_c)
// quadrature error: the budget closes within 2 % at dt_safety = 0.05 and the error shrinks
// with the time step (checked).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fmt/format.h>

#include "talus/core/rng.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

std::string gas(int n_side) {
    std::string s = R"(
[simulation]
duration = "100 s"
dt_safety = 0.1
gravity = [0, 0, 0]
[[material]]
name = "m"
density = 2600
normal_stiffness = 1e5
friction = 0
[[wall]]
kind = "box"
min = [0, 0, 0]
max = [1, 1, 1]
material = "m"
)";
    Rng rng(42);
    for (int i = 0; i < n_side; ++i)
        for (int j = 0; j < n_side; ++j)
            for (int k = 0; k < n_side; ++k)
                s += fmt::format("[[particle]]\nposition = [{}, {}, {}]\nradius = 0.05\nmaterial = \"m\"\nvelocity = [{}, {}, {}]\n",
                                 0.1 + 0.8 * i / (n_side - 1), 0.1 + 0.8 * j / (n_side - 1), 0.1 + 0.8 * k / (n_side - 1), rng.uniform(-1, 1),
                                 rng.uniform(-1, 1), rng.uniform(-1, 1));
    return s;
}

double budget_error(double dt_safety) {
    auto sim = test::build(fmt::format(R"(
[simulation]
duration = "10 s"
dt_safety = {}
[[material]]
name = "m"
density = 2600
normal_stiffness = 2e5
friction = 0.5
restitution = 0.4
[[wall]]
kind = "box"
min = [0, 0, 0]
max = [0.3, 0.3, 1]
material = "m"
[[body]]
material = "m"
region = {{ kind = "box", min = [0, 0, 0.1], max = [0.3, 0.3, 0.5] }}
fill = {{ kind = "random", radius_min = 0.015, radius_max = 0.02, porosity = 0.75 }}
)",
                                       dt_safety));
    const double e0 = sim.solver.energy().total();
    test::run_for(sim.solver, 0.8);
    const auto e = sim.solver.energy();
    EXPECT_GT(e.friction_dissipated, 0.01 * e0);
    EXPECT_GT(e.damping_dissipated, 0.01 * e0);
    EXPECT_LT(e.kinetic, 0.5 * (e0 - e.potential));  // most of the drop was dissipated
    return std::fabs(e.total() - e0) / (e0 - e.potential);
}

}  // namespace

TEST(Energy, ElasticGasConservesEnergy) {
    auto sim = test::build(gas(5));
    const double e0 = sim.solver.energy().total();
    for (int k = 0; k < 100000; ++k) sim.solver.step();
    const double e1 = sim.solver.energy().total();
    std::printf("elastic gas: energy drift %.4f %% over 1e5 steps\n", 100 * (e1 - e0) / e0);
    EXPECT_NEAR(e1, e0, 0.005 * e0);
    EXPECT_GT(sim.solver.rebuilds(), 10);  // the gas really moved
}

TEST(Energy, DissipationClosesTheBudget) {
    const double coarse = budget_error(0.1), fine = budget_error(0.05);
    std::printf("energy budget error: %.3f %% at dt_safety 0.1, %.3f %% at 0.05\n", 100 * coarse, 100 * fine);
    EXPECT_LT(fine, 0.02);
    EXPECT_LT(fine, 0.8 * coarse);  // a discretisation error: it falls with dt
}
