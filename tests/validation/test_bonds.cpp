#include <algorithm>
// Parallel bonds (Potyondy and Cundall 2004) against closed forms: a bonded pair pulled apart
// breaks at the tensile strength x the bond's area, sheared at the shear strength x area;
// a bonded chain clamped at one end bends as an Euler-Bernoulli cantilever with the bond's
// E = k_n (r_i + r_j) and I = pi R^4 / 4.
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "talus/analysis/cracks.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

/// Two touching spheres (r = 0.1 m) along x; the second moves at `velocity`, both fixed.
std::string pair_scene(const char* velocity, double tensile, double shear) {
    return fmt::format(R"(
[simulation]
duration = "5 s"
gravity = [0, 0, 0]
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.5
[[particle]]
position = [0, 0, 0]
radius = 0.1
material = "rock"
group = "rock"
fixed = true
[[particle]]
position = [0.2, 0, 0]
radius = 0.1
material = "rock"
group = "rock"
fixed = true
velocity = {}
[[bond]]
groups = ["rock"]
normal_stiffness = "1e10 Pa/m"
shear_stiffness = "1e10 Pa/m"
tensile_strength = "{} MPa"
shear_strength = "{} MPa"
)",
                       velocity, tensile, shear);
}

/// Steps until the bond breaks; returns the largest normal (tension) or shear force it carried.
double force_at_break(dem::Solver& s, bool shear, int& mode) {
    double peak = 0;
    for (int k = 0; k < 200000 && !s.bonds[0].broken; ++k) {
        const auto& st = s.bonds[0].state;
        peak = std::max(peak, shear ? norm(st.shear_force) : st.normal_force);
        s.step();
    }
    mode = s.bonds[0].broken;
    return peak;
}

}  // namespace

TEST(Bonds, PairPulledApartBreaksAtTensileStrengthTimesArea) {
    auto sim = test::build(pair_scene("[1e-4, 0, 0]", 1.0, 10.0));
    ASSERT_EQ(sim.solver.bonds.size(), 1u);
    int mode = 0;
    const double peak = force_at_break(sim.solver, false, mode);
    const double expected = 1e6 * std::numbers::pi * 0.1 * 0.1;  // sigma_c x pi R^2 = 31.4 kN
    EXPECT_EQ(mode, static_cast<int>(dem::ParallelBond::Break::tension));
    EXPECT_NEAR(peak, expected, 0.01 * expected);
    EXPECT_EQ(sim.solver.bonds_broken_tension(), 1);
}

TEST(Bonds, PairShearedBreaksAtShearStrengthTimesArea) {
    auto sim = test::build(pair_scene("[0, 0, 1e-4]", 100.0, 1.0));
    int mode = 0;
    const double peak = force_at_break(sim.solver, true, mode);
    const double expected = 1e6 * std::numbers::pi * 0.1 * 0.1;
    EXPECT_EQ(mode, static_cast<int>(dem::ParallelBond::Break::shear));
    EXPECT_NEAR(peak, expected, 0.01 * expected);
    EXPECT_EQ(sim.solver.bonds_broken_shear(), 1);
}

TEST(Bonds, ClampedChainBendsAsAnEulerBernoulliCantilever) {
    // Eleven spheres (r = 0.1 m) along x; the first fixed, the last ten times denser (a tip
    // load); weight along -z, local damping to reach the static deflection. The contacts are
    // soft (1 kN/m, no friction), so the bonds alone carry the load. Expected: each weight W_k
    // at a_k adds W_k a_k^2 (3 L - a_k) / (6 E I) at the tip. Shear deformation and the
    // discrete joints add about 0.5 % for ten bonds; the tolerance is the issue's 3 %.
    const int n = 10;
    const double r = 0.1, l = 2 * r, kn = 1e10, g = 9.81;
    std::string particles;
    for (int k = 0; k <= n; ++k)
        particles += fmt::format("[[particle]]\nposition = [{}, 0, 0]\nradius = {}\nmaterial = \"{}\"\ngroup = \"beam\"\n{}\n", k * l, r,
                                 k == n ? "tip" : "rock", k == 0 ? "fixed = true" : "");
    auto sim = test::build(fmt::format(R"(
[simulation]
duration = "5 s"
gravity = [0, 0, -{}]
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e3
friction = 0
local_damping = 0.7
[[material]]
name = "tip"
density = 26000
normal_stiffness = 1e3
friction = 0
local_damping = 0.7
{}
[[bond]]
groups = ["beam"]
normal_stiffness = {}
shear_stiffness = {}
tensile_strength = "1 GPa"
shear_strength = "1 GPa"
)",
                                       g, particles, kn, kn));
    ASSERT_EQ(sim.solver.bonds.size(), static_cast<std::size_t>(n));
    test::run_for(sim.solver, 4.0);
    const double E = kn * 2 * r, I = std::numbers::pi * std::pow(r, 4) / 4, L = n * l;
    double expected = 0;
    for (int k = 1; k <= n; ++k) {
        const double m = (k == n ? 26000.0 : 2600.0) * 4.0 / 3 * std::numbers::pi * r * r * r;
        const double a = k * l;
        expected += m * g * a * a * (3 * L - a) / (6 * E * I);
    }
    const auto tip = static_cast<std::size_t>(sim.solver.index_of_id(n));
    const double deflection = -sim.solver.particles.position[tip].z;
    EXPECT_LT(expected / L, 0.02);  // small deflection: linear beam theory applies
    EXPECT_NEAR(deflection, expected, 0.03 * expected) << "E-B " << expected << " m";
    double vmax = 0;
    for (const Vec3& v : sim.solver.particles.velocity) vmax = std::max(vmax, norm(v));
    EXPECT_LT(vmax, 1e-3 * expected);  // static
}

TEST(Bonds, ABlockCutByAJointSplitsExactlyAlongIt) {
    // A bonded 6 x 3 x 3 cubic block (r = 0.1 m) between a fixed clamp column and a grip column
    // pulled at 1 mm/s; a vertical joint at x = 0.7 m (dip direction 90 / dip 90: a N-S plane)
    // is 1000 times weaker than the rock. Exactly the 9 bonds that cross it break, all in
    // tension, and no other.
    auto sim = test::build(R"(
[simulation]
duration = "5 s"
gravity = [0, 0, 0]
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.5
normal_damping = 0.5
[[body]]
name = "clamp"
group = "rock"
material = "rock"
fixed = true
region = { kind = "box", min = [0, 0, 0], max = [0.2, 0.6, 0.6] }
fill = { kind = "lattice", packing = "cubic", radius = 0.1 }
[[body]]
name = "block"
group = "rock"
material = "rock"
region = { kind = "box", min = [0.2, 0, 0], max = [1.2, 0.6, 0.6] }
fill = { kind = "lattice", packing = "cubic", radius = 0.1 }
[[body]]
name = "grip"
group = "rock"
material = "rock"
fixed = true
velocity = [1e-3, 0, 0]
region = { kind = "box", min = [1.2, 0, 0], max = [1.4, 0.6, 0.6] }
fill = { kind = "lattice", packing = "cubic", radius = 0.1 }
[[bond]]
groups = ["rock"]
normal_stiffness = "1e10 Pa/m"
shear_stiffness = "5e9 Pa/m"
tensile_strength = "10 MPa"
shear_strength = "5 MPa"
[[joint_set]]
name = "J1"
dip_direction = "90/90"
origin = [0.7, 0, 0]
tensile_strength = "10 kPa"
shear_strength = "5 kPa"
)");
    auto& s = sim.solver;
    // Every face-neighbour pair of the 7 x 3 x 3 lattice is bonded (6 x 9 along x, 7 x 6 along y
    // and along z), though the spheres touch exactly: rounding must not lose a pair.
    EXPECT_EQ(s.bonds.size(), 138u);
    EXPECT_EQ(std::count_if(s.bonds.begin(), s.bonds.end(), [&](const dem::Bond& b) { return b.params == 1; }), 9);  // the (bond, J1) set
    for (int k = 0; k < 20000 && s.bonds_broken_tension() + s.bonds_broken_shear() < 9; ++k) s.step();
    test::run_for(s, 0.05);  // and a little more: nothing else follows
    EXPECT_EQ(s.bonds_broken_tension(), 9);
    EXPECT_EQ(s.bonds_broken_shear(), 0);
    for (const dem::Bond& b : s.bonds) {
        const double xi = s.particles.initial_position[static_cast<std::size_t>(b.i)].x,
                     xj = s.particles.initial_position[static_cast<std::size_t>(b.j)].x;
        const bool crosses = (xi < 0.7) != (xj < 0.7);
        EXPECT_EQ(b.broken != 0, crosses) << "bond between x = " << xi << " and " << xj;
    }
    // The breaks are logged where the sections were: midway between the two (equal) particles,
    // the columns at x = 0.5 and 0.7 m (the latter's centres lie on the joint, on its far side).
    ASSERT_EQ(s.bond_breaks().size(), 9u);
    for (const dem::BondBreak& e : s.bond_breaks()) {
        const auto i = static_cast<std::size_t>(s.index_of_id(e.id_i)), j = static_cast<std::size_t>(s.index_of_id(e.id_j));
        const Vec3 mid = 0.5 * (s.particles.position[i] + s.particles.position[j]);
        EXPECT_NEAR(e.position.x, 0.6, 0.01);
        EXPECT_NEAR(norm(e.position - mid), 0, 0.01);
        EXPECT_EQ(e.mode, static_cast<int>(dem::ParallelBond::Break::tension));
        EXPECT_GT(e.time, 0);
        EXPECT_LE(e.time, s.time());
    }
    const auto cracks = analysis::find_cracks(s.bond_breaks(), {0.25, 0.3, true, false});
    ASSERT_EQ(cracks.cracks.size(), 1u);
    const auto& c = cracks.cracks[0];
    EXPECT_EQ(c.breaks, 9u);
    EXPECT_NEAR(c.centroid.x, 0.6, 0.01);
    EXPECT_NEAR(c.length, 0.4 * std::sqrt(2.0), 0.01);
    EXPECT_LT(std::fabs(c.direction.x), 0.05);  // within the joint's plane
}
