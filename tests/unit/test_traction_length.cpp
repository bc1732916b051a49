// Seed 002's lateral length of traction instability (Eqs. 1-10): the worked example, the
// equation it solves, the root rule, the seed's sensitivity curves (Figs. 14-18), the
// trapezoid's coefficients, and the command's sweep, plot and errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "talus/core/error.hpp"
#include "talus/stability/traction_length.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {
// The seed's inputs (section 3.1): L0 = 6 m, S_p = 0.1 kPa, c_p = 17.5 kPa, f_p = 0.6,
// S_r = 0.07 kPa, f_r = 0.38, c_r = 8.75 kPa, alpha = 25 deg, beta = 88 deg.
stability::TractionInput seed_case(double unit_weight) {
    stability::TractionInput in;
    in.alpha = 25;
    in.beta = 88;
    in.L0 = 6;
    in.unit_weight = unit_weight;
    in.Sp = 0.1;
    in.cp = 17.5;
    in.fp = 0.6;
    in.Sr = 0.07;
    in.cr = 8.75;
    in.fr = 0.38;
    return in;
}
const std::string seed_flags =
    "traction-length --alpha 25 --beta 88 --L0 6 --unit-weight 2600 --Sp 0.1 --cp 17.5 --fp 0.6 --Sr 0.07 --cr 8.75 --fr 0.38";

/// F_R - F_D of a block of length x (Eqs. 3-7), written out here independently of the library:
/// a triangle, or past the crest x0 a trapezoid of height h.
double margin(const stability::TractionInput& in, double x, double h = 0, double x0 = 0) {
    const double deg = std::numbers::pi / 180, a = in.alpha * deg, t = std::tan((in.beta - in.alpha) * deg);
    const bool inside = x <= in.L0;
    // Strength at the crack; friction and cohesion integrated over the base (linear to L0, then flat).
    const double S = inside ? in.Sr + (in.Sp - in.Sr) * x / in.L0 : in.Sp;
    const double xi = inside ? x : in.L0;
    const double f_int = in.fr * xi + 0.5 * (in.fp - in.fr) * xi * xi / in.L0 + in.fp * (x - xi);
    const double c_int = in.cr * xi + 0.5 * (in.cp - in.cr) * xi * xi / in.L0 + in.cp * (x - xi);
    const bool trapezoid = h > 0 && x > x0;
    const double W = in.unit_weight * (trapezoid ? 0.5 * x0 * h + (x - x0) * h : 0.5 * x * x * t);
    const double crack = trapezoid ? h : x * t;
    return crack * S + W * std::cos(a) * f_int / x + c_int - W * std::sin(a);
}

std::optional<double> L_H_of(stability::TractionInput in, const std::string& name, double value) {
    stability::traction_parameter(in, name, "test") = value;
    return stability::traction_length(in).L_H;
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
    EXPECT_NEAR(stability::traction_margin(seed_case(2600), 3.0), margin(seed_case(2600), 3.0), 1e-9 * 2600);
    // Blocks between the small root (where cohesion stops holding them) and L_H slide.
    ASSERT_TRUE(r.unstable_from.has_value());
    EXPECT_NEAR(*r.unstable_from, 0.045, 0.001);
    EXPECT_LT(margin(seed_case(2600), 0.5 * (*r.unstable_from + *r.L_H)), 0);
    EXPECT_GT(margin(seed_case(2600), *r.L_H + 0.01), 0);
    EXPECT_FALSE(r.whole_slope_beyond.has_value());
    // With consistent units (25.5 kN/m3) no block is unstable.
    const auto consistent = stability::traction_length(seed_case(25.5));
    EXPECT_FALSE(consistent.L_H.has_value());
    EXPECT_EQ(consistent.branch, "stable");
    for (double x = 0.05; x < 60; x += 0.05) EXPECT_GT(margin(seed_case(25.5), x), 0) << x;
}

TEST(TractionLength, CoefficientsAreTheSeedsAndTheBranchBeyondL0) {
    auto in = seed_case(2600);
    const auto r = stability::traction_length(in);
    const double deg = std::numbers::pi / 180, t = std::tan(63 * deg), ca = std::cos(25 * deg);
    EXPECT_NEAR(r.A[0], 0.25 * 2600 * t * ca * (0.22 / 6), 1e-9);  // A11
    EXPECT_NEAR(r.A[2], t * 0.07 + 8.75, 1e-12);                   // A13
    for (double x : {1.0, 4.0, 6.0}) EXPECT_NEAR(x * (r.A[0] * x * x + r.A[1] * x + r.A[2]), margin(in, x), 1e-9 * 2600 * x * x);
    for (double x : {7.0, 30.0}) EXPECT_NEAR(r.A[3] * x * x + r.A[4] * x + r.A[5], margin(in, x), 1e-9 * 2600 * x * x);
    // No root within a 2 m weakened zone: the block reaches beyond it (Eq. 9's second branch).
    in.L0 = 2;
    in.unit_weight = 260;
    in.cp = 10;
    in.fp = 0.5;
    const auto far = stability::traction_length(in);
    ASSERT_TRUE(far.L_H.has_value());
    EXPECT_EQ(far.branch, "x>L0");
    EXPECT_NEAR(*far.L_H, 2.322, 0.001);
    EXPECT_NEAR(margin(in, *far.L_H), 0, 1e-6);
}

TEST(TractionLength, BelowTanAlphaTheWholeSlopeSlides) {
    // f_p < tan(25 deg) = 0.466: every long block's weight component beats its friction, and
    // its cohesion and crack tension grow only with x against a weight growing with x^2. The
    // seed's root formula would return a small root of the x > L0 branch here; talus says so.
    auto in = seed_case(2600);
    in.fp = 0.4;
    const auto r = stability::traction_length(in);
    EXPECT_EQ(r.branch, "whole-slope");
    EXPECT_FALSE(r.L_H.has_value());
    ASSERT_TRUE(r.whole_slope_beyond.has_value());
    for (double x = *r.whole_slope_beyond + 0.01; x < 500; x *= 1.5) EXPECT_LT(margin(in, x), 0) << x;
    // Where f_r and f_p both exceed tan(alpha) (and strengths are >= 0) nothing slides:
    // a finite L_H needs f_r < tan(alpha) < f_p, so A11 > 0 whenever one exists.
    auto rough = seed_case(2600);
    rough.fr = 0.55;
    rough.fp = 0.5;
    EXPECT_EQ(stability::traction_length(rough).branch, "stable");
}

TEST(TractionLength, ReproducesTheSeedsSensitivityCurves) {
    // Section 3.2, with the seed's unit weight of 2600: the numbers its text gives for Figs. 14-18.
    const auto in = seed_case(2600);
    // Fig. 14: S_p = 0 gives 4.65 m, L_H falls by 0.8 m per 100 kPa, limit equilibrium at 480 kPa.
    EXPECT_NEAR(*L_H_of(in, "Sp", 0), 4.65, 0.01);
    EXPECT_NEAR(*L_H_of(in, "Sp", 0) - *L_H_of(in, "Sp", 100), 0.8, 0.05);
    EXPECT_TRUE(L_H_of(in, "Sp", 470).has_value());
    EXPECT_FALSE(L_H_of(in, "Sp", 500).has_value());
    // Fig. 15, with the disturbed cohesion kept at half the natural one (c_r / c_p = 8.75 / 17.5,
    // as in the worked example): c_p = 0 gives 4.71 m, and above 400 kPa the slope is stable.
    const auto cohesion = stability::traction_sweep(in, "cp", {0, 300, 350, 400}, {{"cr", 0.5}});
    EXPECT_NEAR(*cohesion[0].result.L_H, 4.71, 0.01);
    EXPECT_TRUE(cohesion[2].result.L_H.has_value());
    EXPECT_EQ(cohesion[3].result.branch, "stable");
    // Fig. 16: L_H reaches 73.5 m at f_p = 0.47. It diverges at tan(alpha) = 0.4663, where a
    // 0.001 change in f_p moves it by 20 m: 5 % here.
    EXPECT_NEAR(*L_H_of(in, "fp", 0.47), 73.5, 0.05 * 73.5);
    EXPECT_EQ(stability::traction_sweep(in, "fp", {0.46}, {})[0].result.branch, "whole-slope");
    // Fig. 17: L_H grows as f_r falls.
    EXPECT_GT(*L_H_of(in, "fr", 0.2), *L_H_of(in, "fr", 0.35));
    // Fig. 18: stable for a dip of 21 deg or less, the whole slope slides above 30 deg.
    EXPECT_FALSE(L_H_of(in, "alpha", 21).has_value());
    EXPECT_TRUE(L_H_of(in, "alpha", 22).has_value());
    EXPECT_EQ(stability::traction_sweep(in, "alpha", {31}, {})[0].result.branch, "whole-slope");
}

TEST(TractionLength, TrapezoidCoefficientsFollowFromTheBlocksGeometry) {
    // Eq. 10's block: past the crest (x0, h) the ground parallels the bedding. Its margin is
    // C11 x^2 + C12 x + C13 within L0 and (C21 x^2 + C22 x + C23) / x beyond; the seed's
    // printed C21 lacks the + c_p of the cohesion term, which this check would catch.
    auto in = seed_case(260);
    in.trapezoid = true;
    in.h = 3;
    const auto r = stability::traction_length(in);
    const double x0 = r.x0;
    EXPECT_NEAR(x0, 3 / std::tan(63 * std::numbers::pi / 180), 1e-12);
    const auto& C = r.C;
    for (double x : {x0 + 0.5, 4.0, 6.0}) EXPECT_NEAR(C[0] * x * x + C[1] * x + C[2], margin(in, x, 3, x0), 1e-9 * 260 * x * x) << x;
    for (double x : {6.5, 20.0, 80.0}) EXPECT_NEAR((C[3] * x * x + C[4] * x + C[5]) / x, margin(in, x, 3, x0), 1e-9 * 260 * x * x) << x;
    const double seed_C21 = 3 * 260 * (0.6 * std::cos(25 * std::numbers::pi / 180) - std::sin(25 * std::numbers::pi / 180));
    EXPECT_NEAR(C[3] - seed_C21, in.cp, 1e-9);
    // L_H from the piecewise margin (triangle up to the crest, trapezoid beyond).
    if (r.L_H) {
        EXPECT_NEAR(margin(in, *r.L_H, 3, x0), 0, 1e-6);
        EXPECT_GT(margin(in, *r.L_H + 0.01, 3, x0), 0);
    }
    // A crest off the face is an impossible geometry.
    in.x0 = 5;
    EXPECT_THROW(stability::traction_length(in), InputError);
}

TEST(TractionLength, ImpossibleInputIsRefusedByTheCommand) {
    const auto dir = test::temp_dir("traction_length");
    ASSERT_EQ(test::run_cli(seed_flags, dir / "ok.txt"), 0);
    EXPECT_NE(test::read_file(dir / "ok.txt").find("L_H = 4.64"), std::string::npos) << test::read_file(dir / "ok.txt");
    ASSERT_EQ(test::run_cli(seed_flags + " --json", dir / "json.txt"), 0);
    EXPECT_EQ(test::read_json(dir / "json.txt")["branch"], "x<=L0") << test::read_file(dir / "json.txt");
    const std::string rest = " --Sp 0.1 --cp 17.5 --Sr 0.07 --cr 8.75 --fr 0.38";
    EXPECT_EQ(test::run_cli("traction-length --alpha 25 --beta 20 --L0 6 --unit-weight 26 --fp 0.6" + rest, dir / "beta.txt"), 2);
    EXPECT_NE(test::read_file(dir / "beta.txt").find("--beta"), std::string::npos) << test::read_file(dir / "beta.txt");
    EXPECT_EQ(test::run_cli("traction-length --alpha 25 --beta 88 --L0 0 --unit-weight 26 --fp 0.6" + rest, dir / "l0.txt"), 2);
    EXPECT_EQ(test::run_cli("traction-length --alpha 25 --beta 88 --L0 6 --unit-weight 26 --fp -0.6" + rest, dir / "f.txt"), 2);
    EXPECT_EQ(test::run_cli(seed_flags + " --shape trapezoid --h 3 --x0 9", dir / "x0.txt"), 2);
    EXPECT_NE(test::read_file(dir / "x0.txt").find("--x0"), std::string::npos) << test::read_file(dir / "x0.txt");
    EXPECT_EQ(test::run_cli(seed_flags + " --sweep nope=0:1:0.5", dir / "name.txt"), 2);
    EXPECT_NE(test::read_file(dir / "name.txt").find("expected one of alpha"), std::string::npos) << test::read_file(dir / "name.txt");
    EXPECT_EQ(test::run_cli(seed_flags + " --plot " + (dir / "p.png").string(), dir / "plot_alone.txt"), 2);
    ASSERT_EQ(test::run_cli("traction-length --alpha 25 --beta 88 --L0 6 --unit-weight 25.5 --fp 0.6" + rest, dir / "stable.txt"), 0);
    EXPECT_NE(test::read_file(dir / "stable.txt").find("stable: no traction instability"), std::string::npos);
    ASSERT_EQ(test::run_cli("traction-length --alpha 25 --beta 88 --L0 6 --unit-weight 2600 --fp 0.4" + rest, dir / "whole.txt"), 0);
    EXPECT_NE(test::read_file(dir / "whole.txt").find("unstable as a whole"), std::string::npos) << test::read_file(dir / "whole.txt");
}

TEST(TractionLength, CommandSweepsAndPlots) {
    const auto dir = test::temp_dir("traction_sweep");
    ASSERT_EQ(test::run_cli(seed_flags + " --sweep cp=0:450:50 --tie cr=0.5", dir / "sweep.csv"), 0);
    const std::string csv = test::read_file(dir / "sweep.csv");
    EXPECT_EQ(csv.substr(0, csv.find('\n')), "cp,cr,L_H,branch");
    EXPECT_NE(csv.find("\n0,0,4.70"), std::string::npos) << csv;
    EXPECT_NE(csv.find("\n400,200,,stable"), std::string::npos) << csv;
    const auto png = dir / "fp.png";
    const int rc = test::run_cli(seed_flags + " --sweep fp=0.45:0.8:0.01 --plot " + png.string(), dir / "plot.txt");
    if (rc != 0 && test::read_file(dir / "plot.txt").find("need python3 with matplotlib") != std::string::npos)
        GTEST_SKIP() << "no matplotlib here (scripts/install-deps.sh installs python3-matplotlib)";
    ASSERT_EQ(rc, 0) << test::read_file(dir / "plot.txt");
    const std::string image = test::read_file(png);
    ASSERT_GT(image.size(), 10000u);
    EXPECT_EQ(image.substr(1, 3), "PNG");
}
