// The force inversion (analysis/inversion.hpp, seed 004 Eq. 1) recovers a known force history
// from synthetic records made with known Green's functions: where the records see it without
// noise, and with 2 % noise at the L-curve's corner nearly as well as the best damping does
// (14 % against 13 %, L2); and it refuses records that do not fit together.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <random>

#include "talus/analysis/inversion.hpp"
#include "talus/core/error.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

constexpr std::size_t samples = 240;  // 240 s at 1 s
constexpr double dt = 1.0;

/// Green's functions as a distant station's long-period ones are: a Ricker wavelet (central
/// period 40 s, no static part) arriving 30 s after the force, coupling every force component
/// into every station component with its own weight. The force's last 30 s never reach the
/// record and its mean is invisible: the inversion is ill-posed, as real ones are.
analysis::Station synthetic_station(double scale) {
    analysis::Station s;
    s.name = "synthetic";
    s.dt = dt;
    const double w[3][3] = {{1.0, 0.3, -0.2}, {0.25, 0.9, 0.15}, {-0.1, 0.2, 1.2}};
    for (std::size_t k = 0; k < 3; ++k)
        for (std::size_t j = 0; j < 3; ++j)
            for (std::size_t m = 0; m < 150; ++m) {
                const double u = std::numbers::pi * (static_cast<double>(m) * dt - 30) / 40;
                s.green[k][j].push_back(scale * w[k][j] * 1e-12 * (1 - 2 * u * u) * std::exp(-u * u));
            }
    return s;
}

/// A landslide's force: a downslope pull while the mass accelerates, a push back as it stops.
std::array<std::vector<double>, 3> true_force() {
    std::array<std::vector<double>, 3> f;
    const double amplitude[3] = {4e10, -2e10, 3e10};
    for (std::size_t j = 0; j < 3; ++j)
        for (std::size_t t = 0; t < samples; ++t) {
            const double x = static_cast<double>(t) * dt;
            f[j].push_back(amplitude[j] * (std::exp(-std::pow((x - 60) / 12, 2)) - 0.8 * std::exp(-std::pow((x - 100) / 15, 2))));
        }
    return f;
}

double relative_error(const std::array<std::vector<double>, 3>& a, const std::array<std::vector<double>, 3>& b) {
    double num = 0, den = 0;
    for (std::size_t j = 0; j < 3; ++j)
        for (std::size_t t = 0; t < a[j].size(); ++t) {
            num += (a[j][t] - b[j][t]) * (a[j][t] - b[j][t]);
            den += b[j][t] * b[j][t];
        }
    return std::sqrt(num / den);
}

}  // namespace

TEST(Inversion, RecoversAKnownForceWithoutNoise) {
    analysis::Station s = synthetic_station(1);
    const auto f = true_force();
    s.record = analysis::forward_records(s, f);
    // Next to no damping: the records are reproduced exactly, and so is the force wherever the
    // records see it (its mean and its last 30 s are beyond them: G* is singular there).
    const auto inv = analysis::invert_force({s}, 1e-9 * 1e-12);
    EXPECT_LT(inv.residual_norm, 1e-6 * [&] {
        double n = 0;
        for (const auto& c : s.record)
            for (double v : c) n += v * v;
        return std::sqrt(n);
    }());
    EXPECT_LT(relative_error(inv.force, f), 0.05);
    EXPECT_DOUBLE_EQ(inv.dt, dt);
}

TEST(Inversion, RecoversAKnownForceFromNoisyRecordsAtTheLCurvesCorner) {
    const auto f = true_force();
    std::mt19937 rng(17);
    std::vector<analysis::Station> stations;
    for (double scale : {1.0, 0.6}) {  // two stations, the second farther away
        analysis::Station s = synthetic_station(scale);
        s.record = analysis::forward_records(s, f);
        double peak = 0;
        for (const auto& c : s.record)
            for (double v : c) peak = std::max(peak, std::fabs(v));
        std::normal_distribution<double> noise(0, 0.02 * peak);  // 2 % of the peak displacement
        for (auto& c : s.record)
            for (double& v : c) v += noise(rng);
        stations.push_back(s);
    }
    const auto inv = analysis::invert_force(stations);
    EXPECT_TRUE(inv.alpha_from_l_curve);
    ASSERT_EQ(inv.l_curve.size(), 60u);
    // The best that every third alpha of the curve does, knowing the answer: the records'
    // noise and what they cannot see (the mean, the last 30 s) bound it.
    double best = 1e300;
    for (std::size_t q = 0; q < inv.l_curve.size(); q += 3) best = std::min(best, relative_error(analysis::invert_force(stations, inv.l_curve[q][0]).force, f));
    const double err = relative_error(inv.force, f);
    std::printf("inversion with 2 %% noise: alpha %.3g, force error %.3g (L2, relative; the best alpha of the curve gives %.3g)\n", inv.alpha, err, best);
    EXPECT_LT(err, 0.2);
    EXPECT_LT(err, 1.3 * best);  // the corner is close to the best damping, found without knowing the force
    // Undamped, the same records give a worse force: the damping earns its place.
    EXPECT_GT(relative_error(analysis::invert_force(stations, inv.l_curve.front()[0]).force, f), 1.3 * err);
}

TEST(Inversion, ReadsStationsAndRefusesMismatches) {
    const auto dir = test::temp_dir("inversion_files");
    {
        std::ofstream d(dir / "d.csv");
        d << "time,e,n,z\n";
        for (int t = 0; t < 10; ++t) d << t * 0.5 << ",0,0,0\n";
        std::ofstream g(dir / "g.csv");
        g << "time,g_ex,g_ey,g_ez,g_nx,g_ny,g_nz,g_zx,g_zy,g_zz\n";
        for (int t = 0; t < 5; ++t) g << t * 0.5 << ",1,0,0,0,1,0,0,0,1\n";
        std::ofstream g2(dir / "g_step.csv");
        g2 << "time,g_ex,g_ey,g_ez,g_nx,g_ny,g_nz,g_zx,g_zy,g_zz\n";
        for (int t = 0; t < 5; ++t) g2 << t * 1.0 << ",1,0,0,0,1,0,0,0,1\n";
        std::ofstream g3(dir / "g_late.csv");
        g3 << "time,g_ex,g_ey,g_ez,g_nx,g_ny,g_nz,g_zx,g_zy,g_zz\n";
        for (int t = 1; t < 5; ++t) g3 << t * 0.5 << ",1,0,0,0,1,0,0,0,1\n";
    }
    const auto s = analysis::read_station(dir / "d.csv", dir / "g.csv");
    EXPECT_DOUBLE_EQ(s.dt, 0.5);
    EXPECT_EQ(s.green[1][1].size(), 5u);
    EXPECT_THROW(analysis::read_station(dir / "d.csv", dir / "g_step.csv"), InputError);  // another time step
    EXPECT_THROW(analysis::read_station(dir / "d.csv", dir / "g_late.csv"), InputError);  // not from t = 0
    analysis::Station shorter = s;
    for (auto& c : shorter.record) c.pop_back();
    EXPECT_THROW(analysis::invert_force({s, shorter}), std::invalid_argument);
    EXPECT_THROW(analysis::invert_force({}), std::invalid_argument);
}
