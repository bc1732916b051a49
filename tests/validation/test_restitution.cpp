// Normal impacts: the measured coefficient of restitution must follow the damping-ratio
// relation of each normal mode (seed 000 Table 1 for `full`; the force-zero criterion for
// `no_tension`). Tolerance 3 %: with ~250 steps per contact the time discretisation error of
// velocity Verlet on the dashpot is below 0.5 %; 3 % is the issue's acceptance bound.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fmt/format.h>

#include "talus/dem/damping.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

std::string impact_scene(double e, const char* mode, bool two_spheres) {
    std::string s = fmt::format(R"(
[simulation]
duration = "1 s"
dt_safety = 0.02
gravity = [0, 0, 0]
[[material]]
name = "m"
density = 2600
normal_stiffness = 1e6
friction = 0.0
restitution = {}
normal_damping_mode = "{}"
)",
                                e, mode);
    if (two_spheres) {
        s += "[[particle]]\nposition = [0, 0, 0]\nradius = 0.1\nmaterial = \"m\"\nvelocity = [0, 0, 0.5]\n";
        s += "[[particle]]\nposition = [0, 0, 0.201]\nradius = 0.1\nmaterial = \"m\"\nvelocity = [0, 0, -0.5]\n";
    } else {
        s += "[[wall]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\nmaterial = \"m\"\n";
        s += "[[particle]]\nposition = [0, 0, 0.101]\nradius = 0.1\nmaterial = \"m\"\nvelocity = [0, 0, -1]\n";
    }
    return s;
}

double measured_restitution(double e, const char* mode, bool two_spheres) {
    auto sim = test::build(impact_scene(e, mode, two_spheres));
    test::run_for(sim.solver, 0.05);  // contact time ~15 ms (20 ms sphere-sphere)
    const auto& v = sim.solver.particles.velocity;
    if (two_spheres) {
        const auto a = sim.solver.index_of_id(0), b = sim.solver.index_of_id(1);
        return (v[static_cast<std::size_t>(b)].z - v[static_cast<std::size_t>(a)].z) / 1.0;
    }
    return v[0].z / 1.0;
}

}  // namespace

TEST(Restitution, PrintsMeasuredValues) {
    for (const char* mode : {"full", "no_tension"})
        for (double e : {0.2, 0.5, 0.95})
            std::printf("restitution %s target %.2f: wall %.4f, spheres %.4f\n", mode, e, measured_restitution(e, mode, false),
                        measured_restitution(e, mode, true));
}

TEST(Restitution, FullModeFollowsExpRelation) {
    for (double e : {0.2, 0.3, 0.5, 0.7, 0.9, 0.95}) {
        EXPECT_NEAR(measured_restitution(e, "full", false), e, 0.03 * e) << "wall, e = " << e;
        EXPECT_NEAR(measured_restitution(e, "full", true), e, 0.03 * e) << "spheres, e = " << e;
    }
}

TEST(Restitution, NoTensionModeFollowsItsOwnRelation) {
    for (double e : {0.2, 0.3, 0.5, 0.7, 0.9, 0.95}) {
        EXPECT_NEAR(measured_restitution(e, "no_tension", false), e, 0.03 * e) << "wall, e = " << e;
        EXPECT_NEAR(measured_restitution(e, "no_tension", true), e, 0.03 * e) << "spheres, e = " << e;
    }
}

TEST(Restitution, BorrowingTheFullRelationForNoTensionWouldBeWrong) {
    // The same damping ratio gives a clearly higher restitution without tension.
    const double beta = dem::damping_from_restitution(0.3, dem::LinearContact::NormalMode::full);
    EXPECT_GT(dem::restitution_from_damping(beta, dem::LinearContact::NormalMode::no_tension), 1.25 * 0.3);
}
