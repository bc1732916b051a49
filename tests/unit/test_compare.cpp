// The comparison metrics (analysis/compare.hpp, seed 004 Eqs. 9-13) on hand-made maps and
// series whose answers are worked out below, and the band-pass (analysis/signal.hpp) against
// the Butterworth response and, where Debian's python3-scipy is installed, against scipy.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <random>
#include <sys/wait.h>

#include "talus/analysis/compare.hpp"
#include "talus/analysis/signal.hpp"
#include "talus/core/error.hpp"
#include "test_support.hpp"

using namespace talus;
using analysis::CompareOver;

namespace {
const double missing = std::nan("");
// 3 x 3 maps, cells of 4 m2. Observed deposit (> 0): 3 cells; simulated: 4 cells, one of them
// where nothing was observed.
const std::vector<double> observed{0, 1, 2, 0, 0, 3, 0, 0, 0};
const std::vector<double> simulated{0, 1, 1, 1, 0, 3, 0, 0, 0};
}  // namespace

TEST(CompareDeposit, AreasAndErrorsOverTheUnionOfDeposits) {
    const auto c = analysis::compare_deposits(simulated, observed, 4.0);
    EXPECT_DOUBLE_EQ(c.area_simulated, 16);
    EXPECT_DOUBLE_EQ(c.area_observed, 12);
    EXPECT_DOUBLE_EQ(c.eta, 1.0 / 3.0);  // (16 - 12) / 12
    EXPECT_DOUBLE_EQ(c.true_positive_area, 12);
    EXPECT_DOUBLE_EQ(c.false_positive_area, 4);
    EXPECT_DOUBLE_EQ(c.false_negative_area, 0);
    // The union's 4 cells: differences 0, -1, 1, 0; observed 1, 2, 0, 3 (mean 1.5, spread 5).
    EXPECT_EQ(c.cells, 4u);
    EXPECT_DOUBLE_EQ(c.rmse, std::sqrt(2.0 / 4.0));
    EXPECT_DOUBLE_EQ(c.nse, 1 - 2.0 / 5.0);
}

TEST(CompareDeposit, OverTheWholeGridAndWithNodata) {
    const auto g = analysis::compare_deposits(simulated, observed, 4.0, 0, CompareOver::grid);
    EXPECT_EQ(g.cells, 9u);
    EXPECT_DOUBLE_EQ(g.rmse, std::sqrt(2.0 / 9.0));
    EXPECT_NEAR(g.nse, 1 - 2.0 / 10.0, 1e-15);  // observed mean 2/3, spread 10
    EXPECT_DOUBLE_EQ(g.eta, 1.0 / 3.0);         // areas do not depend on `over`
    // A cell without an observed value is left out of everything.
    std::vector<double> holed = observed;
    holed[2] = missing;
    const auto h = analysis::compare_deposits(simulated, holed, 4.0, 0, CompareOver::grid);
    EXPECT_EQ(h.cells, 8u);
    EXPECT_DOUBLE_EQ(h.area_observed, 8);
    EXPECT_DOUBLE_EQ(h.area_simulated, 12);
}

TEST(CompareDeposit, ThresholdAndRefusals) {
    // Thicker than 1.5 m: observed cells 2 and 3 (8 m2), simulated cell 3 (4 m2).
    const auto t = analysis::compare_deposits(simulated, observed, 4.0, 1.5);
    EXPECT_DOUBLE_EQ(t.eta, -0.5);
    EXPECT_DOUBLE_EQ(t.false_negative_area, 4);
    EXPECT_THROW(analysis::compare_deposits(simulated, std::vector<double>(9, 0.0), 4.0), std::invalid_argument);  // nothing observed
    EXPECT_THROW(analysis::compare_deposits(simulated, {1, 2}, 4.0), std::invalid_argument);
    // An observed map of one thickness has no spread: NSE is undefined, not a number.
    EXPECT_TRUE(std::isnan(analysis::compare_deposits({1, 1}, {2, 2}, 1.0).nse));
}

TEST(CompareForce, CorrelationAndResidualByHand) {
    analysis::ForceSeries s{{0, 1, 2}, {{{1, 2, 3}, {1, 0, -1}, {0, 0, 0}}}};
    analysis::ForceSeries f{{0, 1, 2}, {{{2, 4, 6}, {-1, 0, 1}, {1, 2, 3}}}};
    const auto c = analysis::compare_forces(s, f);
    EXPECT_EQ(c.samples, 3u);
    EXPECT_DOUBLE_EQ(c.component[0].cc, 1);
    EXPECT_DOUBLE_EQ(c.component[0].nr, 1);  // (1 + 4 + 9) / (1 + 4 + 9)
    EXPECT_DOUBLE_EQ(c.component[1].cc, -1);
    EXPECT_DOUBLE_EQ(c.component[1].nr, 4);       // (4 + 0 + 4) / 2
    EXPECT_TRUE(std::isnan(c.component[2].cc));   // a zero simulated series has no correlation
    EXPECT_TRUE(std::isnan(c.component[2].nr));   // and no energy to divide by
}

TEST(CompareForce, ObservedIsInterpolatedOntoTheSimulatedTimesOverTheOverlap) {
    // Observed f = t every 2 s; simulated s = t every 1 s from -3 s: inside the overlap they agree.
    analysis::ForceSeries f{{0, 2, 4, 6}, {{{0, 2, 4, 6}, {0, 2, 4, 6}, {0, 2, 4, 6}}}};
    analysis::ForceSeries s;
    for (int k = -3; k <= 9; ++k) {
        s.time.push_back(k);
        for (auto& c : s.force) c.push_back(k);
    }
    const auto c = analysis::compare_forces(s, f);
    EXPECT_EQ(c.samples, 7u);  // t = 0 .. 6
    EXPECT_DOUBLE_EQ(c.t_begin, 0);
    EXPECT_DOUBLE_EQ(c.t_end, 6);
    EXPECT_DOUBLE_EQ(c.component[2].cc, 1);
    EXPECT_DOUBLE_EQ(c.component[2].nr, 0);
    analysis::ForceSeries later{{10, 11, 12}, {{{1, 2, 3}, {1, 2, 3}, {1, 2, 3}}}};
    EXPECT_THROW(analysis::compare_forces(later, f), std::invalid_argument);  // no overlap
}

TEST(CompareForce, BandPassTakesARunsJitteredRows) {
    // forces.csv's rows fall on the first step past each interval: 1 s apart to within a time
    // step (here 1e-4 s). Band-passed, the series agrees with the same sinusoid sampled evenly.
    analysis::ForceSeries s, even;
    for (int k = 0; k <= 600; ++k) {
        const double t = k + 1e-4 * ((k * 7) % 10) / 10.0, te = k;
        s.time.push_back(t);
        even.time.push_back(te);
        for (int c = 0; c < 3; ++c) {
            s.force[static_cast<std::size_t>(c)].push_back(std::sin(2 * M_PI * t / 60));
            even.force[static_cast<std::size_t>(c)].push_back(std::sin(2 * M_PI * te / 60));
        }
    }
    const std::array<double, 2> band{30, 140};
    const auto c = analysis::compare_forces(s, even, band);
    EXPECT_GT(c.component[0].cc, 0.999999);
    EXPECT_LT(c.component[0].nr, 1e-6);
    // A gap of a whole interval is not jitter: refused.
    s.time[300] += 0.6;
    EXPECT_THROW(analysis::compare_forces(s, even, band), std::invalid_argument);
}

TEST(Bandpass, CornersAtHalfPowerAndUnitGainAtTheCentre) {
    // Seed 004's band, 30-140 s, at a 1 s step: a Butterworth band-pass is -3 dB at its corners.
    const auto sec = analysis::butterworth_bandpass(4, 30, 140, 1.0);
    ASSERT_EQ(sec.size(), 4u);
    EXPECT_NEAR(analysis::gain(sec, 1.0 / 30, 1.0), std::sqrt(0.5), 1e-12);
    EXPECT_NEAR(analysis::gain(sec, 1.0 / 140, 1.0), std::sqrt(0.5), 1e-12);
    const double centre = std::atan(std::sqrt(std::tan(std::numbers::pi / 30) * std::tan(std::numbers::pi / 140))) / std::numbers::pi;
    EXPECT_NEAR(analysis::gain(sec, centre, 1.0), 1, 1e-12);
    // Fourth-order skirts: a 10 s period, a third of the shortest passed, is below 1 % (-40 dB).
    EXPECT_LT(analysis::gain(sec, 0.1, 1.0), 1e-2);
    EXPECT_THROW(analysis::butterworth_bandpass(4, 1.5, 140, 1.0), std::invalid_argument);  // below two steps
    EXPECT_THROW(analysis::butterworth_bandpass(4, 140, 30, 1.0), std::invalid_argument);
}

TEST(Bandpass, ZeroPhaseFilteringScalesASinusoidByTheSquaredGain) {
    const auto sec = analysis::butterworth_bandpass(4, 30, 140, 1.0);
    for (double period : {20.0, 30.0, 60.0, 140.0, 300.0}) {
        std::vector<double> x(6000);
        for (std::size_t k = 0; k < x.size(); ++k) x[k] = std::sin(2 * std::numbers::pi * static_cast<double>(k) / period);
        const auto y = analysis::filtfilt(sec, x);
        // Away from the ends, the output is the input times |H|^2, in phase.
        double num = 0, den = 0;
        for (std::size_t k = 2000; k < 4000; ++k) {
            num += y[k] * x[k];
            den += x[k] * x[k];
        }
        const double g = analysis::gain(sec, 1 / period, 1.0);
        EXPECT_NEAR(num / den, g * g, 2e-3) << "period " << period << " s";
    }
    EXPECT_THROW(analysis::filtfilt(sec, std::vector<double>(27, 1.0)), std::invalid_argument);  // not longer than the padding
}

TEST(Bandpass, MatchesScipy) {
    // scipy.signal.butter(4, [1/140, 1/30], "bandpass", fs=1, output="sos") and sosfiltfilt on
    // the same noise: the same filter, so the same output to round-off.
    std::mt19937 rng(5);
    std::normal_distribution<double> noise;
    std::vector<double> x(800);
    for (double& v : x) v = noise(rng);
    const auto y = analysis::filtfilt(analysis::butterworth_bandpass(4, 30, 140, 1.0), x);
    const auto dir = test::temp_dir("bandpass_scipy");
    {
        std::ofstream out(dir / "series.csv");
        out.precision(17);
        out << "x,y\n";
        for (std::size_t k = 0; k < x.size(); ++k) out << x[k] << "," << y[k] << "\n";
    }
    const std::string cmd = "/usr/bin/python3 " + std::string(TALUS_SOURCE_DIR) + "/tests/scripts/check_bandpass.py " + (dir / "series.csv").string() +
                            " > " + (dir / "check.log").string() + " 2>&1";
    const int rc = std::system(cmd.c_str());
    const int code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    if (code == 77) GTEST_SKIP() << "python3-scipy is not installed: " << test::read_file(dir / "check.log");
    EXPECT_EQ(code, 0) << test::read_file(dir / "check.log");
}

TEST(CompareForce, ReadsSeriesAndRefusesBadOnes) {
    const auto dir = test::temp_dir("force_series");
    std::ofstream(dir / "good.csv") << "# a comment\ntime,fx,fy,fz\n0,1,2,3\n1,4,5,6\n";
    const auto s = analysis::read_force_series(dir / "good.csv");
    ASSERT_EQ(s.time.size(), 2u);
    EXPECT_DOUBLE_EQ(s.force[2][1], 6);
    std::ofstream(dir / "text.csv") << "time,fx,fy,fz\n0,1,2,3\n1,4,x5,6\n";
    try {
        analysis::read_force_series(dir / "text.csv");
        FAIL() << "a non-number was accepted";
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("text.csv:3:3"), std::string::npos) << m;
        EXPECT_NE(m.find("fy: \"x5\" is not a finite number"), std::string::npos) << m;
    }
    std::ofstream(dir / "back.csv") << "time,fx,fy,fz\n0,1,2,3\n0,4,5,6\n";
    EXPECT_THROW(analysis::read_force_series(dir / "back.csv"), InputError);
    std::ofstream(dir / "cols.csv") << "t,fx,fy,fz\n0,1,2,3\n";
    try {
        analysis::read_force_series(dir / "cols.csv");
        FAIL() << "a missing column was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("has no column \"time\""), std::string::npos) << e.what();
    }
}
