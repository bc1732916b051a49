// Seed 002's lateral length of traction instability (Eqs. 1-10): the worked example, the
// equation it solves, the branches and the errors.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "talus/stability/traction_length.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {
// The seed's inputs (section 4.2): L0 = 6 m, S_p = 0.1 kPa, c_p = 17.5 kPa, f_p = 0.6,
// S_r = 0.07 kPa, f_r = 0.38, c_r = 8.75 kPa, alpha = 25 deg, beta = 88 deg.
stability::TractionInput seed_case(double unit_weight) {
    stability::TractionInput in;
    in.alpha = 25; in.beta = 88; in.L0 = 6; in.unit_weight = unit_weight;
    in.Sp = 0.1; in.cp = 17.5; in.fp = 0.6; in.Sr = 0.07; in.cr = 8.75; in.fr = 0.38;
    return in;
}

/// F_R - F_D of a triangular block of length x (Eqs. 3-7, x <= L0), written out independently.
double margin(const stability::TractionInput& in, double x) {
    const double deg = std::numbers::pi / 180, a = in.alpha * deg, t = std::tan((in.beta - in.alpha) * deg);
    const double S = in.Sr + (in.Sp - in.Sr) * x / in.L0;                 // at the crack
    const double f = in.fr + 0.5 * (in.fp - in.fr) * x / in.L0;           // mean over the base
    const double c = in.cr + 0.5 * (in.cp - in.cr) * x / in.L0;
    const double W = 0.5 * in.unit_weight * x * x * t;
    return x * t * S + W * std::cos(a) * f + x * c - W * std::sin(a);
}
}  // namespace

TEST(TractionLength, SeedExampleGives464mWithTheSeedsUnitWeight) {
    // The seed's 4.64 m comes out with the unit weight taken as 2600 (its bulk density in
    // kg/m3) in kN/m3 against strengths in kPa: 100 times the rock's real 25.5 kN/m3.
    const auto r = stability::traction_length(seed_case(2600));
    ASSERT_TRUE(r.L_H.has_value());
    EXPECT_EQ(r.branch, "x<=L0");
    EXPECT_NEAR(*r.L_H, 4.64, 0.01);
    EXPECT_NEAR(margin(seed_case(2600), *r.L_H), 0, 1e-9 * 2600);  // limit equilibrium, Eq. 8
    // With consistent units (25.5 kN/m3) no block is unstable.
    const auto consistent = stability::traction_length(seed_case(25.5));
    EXPECT_FALSE(consistent.L_H.has_value());
    EXPECT_EQ(consistent.branch, "stable");
    for (double x = 0.05; x < 6; x += 0.05) EXPECT_GT(margin(seed_case(25.5), x), 0) << x;
}

TEST(TractionLength, CoefficientsAreTheSeedsAndTheWeakBranchBeyondL0) {
    auto in = seed_case(2600);
    const auto r = stability::traction_length(in);
    const double deg = std::numbers::pi / 180, t = std::tan(63 * deg), ca = std::cos(25 * deg);
    EXPECT_NEAR(r.coefficients[0], 0.25 * 2600 * t * ca * (0.22 / 6), 1e-9);  // A11
    EXPECT_NEAR(r.coefficients[2], t * 0.07 + 8.75, 1e-12);                   // A13
    // No root within a 2 m weakened zone: the block reaches beyond it (Eq. 9's second branch).
    in.L0 = 2;
    in.unit_weight = 260;
    in.cp = 10;
    in.fp = 0.5;
    const auto far = stability::traction_length(in);
    ASSERT_TRUE(far.L_H.has_value());
    EXPECT_EQ(far.branch, "x>L0");
    EXPECT_NEAR(*far.L_H, 2.322, 0.001);
    const auto& k = far.coefficients;
    EXPECT_NEAR(k[3] * *far.L_H * *far.L_H + k[4] * *far.L_H + k[5], 0, 1e-6 * std::fabs(k[5]) + 1e-9);
}

TEST(TractionLength, ImpossibleInputIsRefusedByTheCommand) {
    const auto dir = test::temp_dir("traction_length");
    const std::string seed = "traction-length --alpha 25 --beta 88 --L0 6 --unit-weight 2600 --Sp 0.1 --cp 17.5 --fp 0.6 --Sr 0.07 --cr 8.75 --fr 0.38";
    ASSERT_EQ(test::run_cli(seed, dir / "ok.txt"), 0);
    EXPECT_NE(test::read_file(dir / "ok.txt").find("L_H = 4.64"), std::string::npos) << test::read_file(dir / "ok.txt");
    ASSERT_EQ(test::run_cli(seed + " --json", dir / "json.txt"), 0);
    EXPECT_NE(test::read_file(dir / "json.txt").find("\"branch\": \"x<=L0\""), std::string::npos) << test::read_file(dir / "json.txt");
    EXPECT_EQ(test::run_cli("traction-length --alpha 25 --beta 20 --L0 6 --unit-weight 26 --Sp 0.1 --cp 17.5 --fp 0.6 --Sr 0.07 --cr 8.75 --fr 0.38", dir / "beta.txt"), 2);
    EXPECT_NE(test::read_file(dir / "beta.txt").find("--beta"), std::string::npos) << test::read_file(dir / "beta.txt");
    EXPECT_EQ(test::run_cli("traction-length --alpha 25 --beta 88 --L0 0 --unit-weight 26 --Sp 0.1 --cp 17.5 --fp 0.6 --Sr 0.07 --cr 8.75 --fr 0.38", dir / "l0.txt"), 2);
    EXPECT_EQ(test::run_cli("traction-length --alpha 25 --beta 88 --L0 6 --unit-weight 26 --Sp 0.1 --cp 17.5 --fp -0.6 --Sr 0.07 --cr 8.75 --fr 0.38", dir / "f.txt"), 2);
    ASSERT_EQ(test::run_cli(std::string("traction-length --alpha 25 --beta 88 --L0 6 --unit-weight 25.5 --Sp 0.1 --cp 17.5 --fp 0.6 --Sr 0.07 --cr 8.75 --fr 0.38"), dir / "stable.txt"), 0);
    EXPECT_NE(test::read_file(dir / "stable.txt").find("stable: no traction instability"), std::string::npos);
}
