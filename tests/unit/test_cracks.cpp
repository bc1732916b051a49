// Crack traces from bond breaks (analysis/cracks): clustering by link distance, the order in
// which cracks reach their minimum length, their shape, and `talus cracks` on a run's files.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "talus/analysis/cracks.hpp"
#include "talus/core/error.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {
constexpr int tension = static_cast<int>(dem::ParallelBond::Break::tension);
constexpr int shear = static_cast<int>(dem::ParallelBond::Break::shear);

/// Breaks every 0.2 m along a straight trace from `from` (n of them), `dt` apart from `t0`.
void trace(std::vector<dem::BondBreak>& out, Vec3 from, Vec3 step, int n, double t0, double dt, int mode = tension) {
    for (int k = 0; k < n; ++k) out.push_back({t0 + k * dt, from + static_cast<double>(k) * step, k, k + 1, mode});
}
}  // namespace

TEST(Cracks, TracesFormInTheOrderTheyReachTheirLength) {
    std::vector<dem::BondBreak> b;
    // A: vertical at x = 0, 26 breaks from z = 0 to 5 m, one every 0.02 s from t = 1 s: 3 m long at t = 1.30 s.
    trace(b, {0, 0, 0}, {0, 0, 0.2}, 26, 1.0, 0.02);
    // B: inclined at x = 10 m, steps of 0.2 m at 36.9 deg, started earlier (0.5 s) but growing
    // slower, one break every 0.05 s: 3 m long at 0.5 + 15 x 0.05 = 1.25 s.
    trace(b, {10, 0, 0}, {0.16, 0, 0.12}, 20, 0.5, 0.05);
    // Scattered microcracks 3 m apart: never linked.
    for (int k = 0; k < 5; ++k) b.push_back({0.1 * k, {30.0 + 3 * k, 0, 0}, 100, 101, tension});
    // Shear breaks along a third line: not counted unless asked.
    trace(b, {50, 0, 0}, {0, 0, 0.2}, 30, 0.0, 0.01, shear);
    std::stable_sort(b.begin(), b.end(), [](const auto& x, const auto& y) { return x.time < y.time; });

    const auto r = analysis::find_cracks(b, {0.5, 3.0, true, false});
    EXPECT_EQ(r.events, 26u + 20u + 5u);
    EXPECT_EQ(r.isolated, 5u);
    ASSERT_EQ(r.cracks.size(), 2u);
    // Both reach 3 m at their 16th break: B at 1.25 s, A at 1.30 s. B is first, though A's
    // breaks came faster.
    EXPECT_NEAR(r.cracks[0].formed_at, 1.25, 1e-12);
    EXPECT_NEAR(r.cracks[0].started_at, 0.5, 1e-12);
    EXPECT_NEAR(r.cracks[1].formed_at, 1.30, 1e-12);
    const auto& a = r.cracks[1];
    EXPECT_EQ(a.breaks, 26u);
    EXPECT_NEAR(a.length, 5.0, 1e-9);
    EXPECT_NEAR(a.centroid.z, 2.5, 1e-9);
    EXPECT_NEAR(a.direction.z, 1.0, 1e-9);  // vertical, pointing up
    EXPECT_NEAR(std::min(a.end_a.z, a.end_b.z), 0.0, 1e-9);
    EXPECT_NEAR(std::max(a.end_a.z, a.end_b.z), 5.0, 1e-9);
    const auto& inclined = r.cracks[0];
    EXPECT_NEAR(std::asin(inclined.direction.z) * 180 / 3.141592653589793, 36.87, 0.01);  // atan(0.12 / 0.16)
    EXPECT_NEAR(inclined.dip_deg, 36.87, 0.01);
    EXPECT_NEAR(a.dip_deg, 90, 1e-6);
    // Breaks before `after` are left out: from 1.17 s on, A keeps 17 of its breaks (3.2 m) and
    // B 6 (1 m, no longer a crack).
    const auto late = analysis::find_cracks(b, {0.5, 3.0, true, false, 1.17});
    ASSERT_EQ(late.cracks.size(), 1u);
    EXPECT_EQ(late.cracks[0].breaks, 17u);
    // With shear breaks too, the third line is a crack; a link shorter than the spacing splits everything.
    EXPECT_EQ(analysis::find_cracks(b, {0.5, 3.0, true, true}).cracks.size(), 3u);
    EXPECT_EQ(analysis::find_cracks(b, {0.1, 3.0, true, false}).cracks.size(), 0u);
    EXPECT_THROW(analysis::find_cracks(b, {0, 3.0, true, false}), std::invalid_argument);
}

TEST(Cracks, CommandReadsARunsBreaksAndSaysWhatIsWrong) {
    const auto dir = test::temp_dir("cracks_cli");
    {
        std::ofstream f(dir / "bond_breaks.csv");
        f << "time,x,y,z,mode,id_i,id_j\n";
        for (int k = 0; k < 30; ++k) f << 0.1 * k << ",2," << 0 << "," << 0.2 * k << ",tension," << k << "," << k + 1 << "\n";
        std::ofstream p(dir / "final_particles.csv");
        p << "id,x,y,z,vx,vy,vz,radius,group,x0,y0,z0\n0,0,0,0,0,0,0,0.1,rock,0,0,0\n";
    }
    // Defaults from the mean radius 0.1 m: link 0.4 m, cracks from 1 m.
    ASSERT_EQ(test::run_cli("cracks " + dir.string() + " --json", dir / "out.json"), 0);
    const Json json = test::read_json(dir / "out.json");
    EXPECT_EQ(json["min_length_m"], 1.0) << json.dump(2);
    EXPECT_EQ(json["cracks"][0]["formed_at"], 0.5) << json.dump(2);  // 1 m at the 6th break
    ASSERT_EQ(test::run_cli("cracks " + dir.string() + " --min-length 2m --csv " + (dir / "c.csv").string(), dir / "out.txt"), 0);
    EXPECT_NE(test::read_file(dir / "c.csv").find("\n1,1,0,30,"), std::string::npos) << test::read_file(dir / "c.csv");
    std::ofstream(dir / "bond_breaks.csv", std::ios::app) << "0.5,1,2\n";
    EXPECT_EQ(test::run_cli("cracks " + dir.string(), dir / "bad.txt"), 2);
    EXPECT_NE(test::read_file(dir / "bad.txt").find("bond_breaks.csv:32"), std::string::npos) << test::read_file(dir / "bad.txt");
}
