// Numerical laboratory tests on bonded disks (Potyondy and Cundall 2004's published behaviour):
// uniaxial compression shows a linear elastic part, a peak and softening; UCS rises in
// proportion to the bond strength and Young's modulus to the bond stiffness (when the bonds,
// not the contacts, carry the stiffness); direct shear shows a peak above a residual strength,
// both growing with the normal stress.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "talus/calibrate/lab_tests.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

scenario::Scenario rock(double contact_kn, double bond_kn, double strength_mpa) {
    return test::parse(fmt::format(R"(
[simulation]
dimension = 2
duration = 1
seed = 7
[[material]]
name = "rock"
density = 2600
normal_stiffness = {0}
shear_stiffness = {1}
friction = 0.5
normal_damping = 0.2
shear_damping = 0.2
[[body]]
name = "rock"
material = "rock"
region = {{ kind = "box", min = [0, -1, 0], max = [10, 1, 10] }}
fill = {{ kind = "random", radius_min = 0.1, radius_max = 0.15, porosity = 0.2 }}
[[bond]]
groups = ["rock"]
gap = 0.02
normal_stiffness = "{2} Pa/m"
shear_stiffness = "{3} Pa/m"
tensile_strength = "{4} MPa"
shear_strength = "{4} MPa"
)",
                                   contact_kn, 0.5 * contact_kn, bond_kn, 0.5 * bond_kn, strength_mpa));
}

calibrate::LabOptions options() {
    calibrate::LabOptions o;
    o.group = "rock";
    o.threads = 1;
    return o;
}

/// Stress on the curve at a strain (linear between samples).
double stress_at(const calibrate::UcsResult& r, double strain) {
    for (std::size_t k = 1; k < r.curve.size(); ++k)
        if (r.curve[k][0] >= strain) {
            const auto& a = r.curve[k - 1];
            const auto& b = r.curve[k];
            return a[1] + (b[1] - a[1]) * (strain - a[0]) / (b[0] - a[0]);
        }
    return 0;
}

}  // namespace

TEST(LabTests, UniaxialCompressionIsLinearThenPeaksThenSoftens) {
    const auto r = calibrate::uniaxial_compression(rock(1e9, 1e10, 5), options());
    ASSERT_GT(r.ucs, 0);
    EXPECT_TRUE(r.softened);
    EXPECT_GT(r.broken_tension + r.broken_shear, 0);
    // Linear part: the stress at a quarter of the peak strain is half the stress at half of it
    // (within 15 %: the first contacts seat), and the slope there is the reported modulus.
    const double s1 = stress_at(r, 0.25 * r.peak_strain), s2 = stress_at(r, 0.5 * r.peak_strain);
    EXPECT_NEAR(s1 / s2, 0.5, 0.075);
    EXPECT_NEAR((s2 - s1) / (0.25 * r.peak_strain), r.young, 0.15 * r.young);
    EXPECT_GT(r.poisson, 0.05);
    EXPECT_LT(r.poisson, 0.45);
    // After the peak: at least 30 % lost.
    double after = r.ucs;
    for (const auto& c : r.curve)
        if (c[0] > r.peak_strain) after = std::min(after, c[1]);
    EXPECT_LT(after, 0.7 * r.ucs);
}

TEST(LabTests, StrengthScalesWithBondStrengthAndModulusWithBondStiffness) {
    // The same packing (same seed), contacts ten times softer than the bonds.
    const auto base = calibrate::uniaxial_compression(rock(1e8, 1e10, 5), options());
    const auto strong = calibrate::uniaxial_compression(rock(1e8, 1e10, 10), options());
    const auto stiff = calibrate::uniaxial_compression(rock(1e8, 2e10, 5), options());
    // Twice the bond strength: twice the UCS, same modulus (the elastic part is the same).
    EXPECT_NEAR(strong.ucs / base.ucs, 2.0, 0.2);
    EXPECT_NEAR(strong.young / base.young, 1.0, 0.05);
    // Twice the bond stiffness: twice the modulus (the contacts add 2 % at most).
    EXPECT_NEAR(stiff.young / base.young, 2.0, 0.1);
}

TEST(LabTests, DirectShearPeakAboveResidualThatFollowsFriction) {
    // On 100 disks sheared by 10 % of the box the residual strength of one packing scatters
    // (its friction from 0.1 to 0.8): a last-bit change of the arithmetic can reorder the
    // residuals of two normal stresses. So the residual's growth with normal stress is tested
    // on the mean of three packings, and so is brittleness; the peaks (bond-controlled) on each.
    auto sc = rock(1e9, 1e10, 5);
    double low_peak = 0, low_residual = 0, high_residual = 0;
    for (const std::int64_t seed : {7, 8, 9}) {
        sc.simulation.seed = seed;
        const auto low = calibrate::direct_shear(sc, options(), 1e6);
        const auto high = calibrate::direct_shear(sc, options(), 3e6);
        EXPECT_GT(low.peak, low.residual) << seed;
        EXPECT_GT(high.peak, high.residual) << seed;
        EXPECT_GT(high.peak, low.peak) << seed;
        low_peak += low.peak / 3;
        low_residual += low.residual / 3;
        high_residual += high.residual / 3;
    }
    EXPECT_GT(low_peak, 1.5 * low_residual);  // bonded: brittle (measured 2.5x)
    EXPECT_GT(high_residual, low_residual);   // measured 1.5x
}
