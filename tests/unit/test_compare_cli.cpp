// `talus compare deposit|force` and `talus invert` as a user runs them: files in, numbers or
// files out, bad input refused with exit code 2 and a located message, nothing half-written.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "talus/analysis/inversion.hpp"
#include "talus/io/table.hpp"
#include "talus/terrain/raster.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace talus;

namespace {

terrain::Raster grid(int n, double cell, std::vector<double> values) {
    terrain::Raster r;
    r.cols = r.rows = n;
    r.x0 = 1000;
    r.y0 = 2000;
    r.dx = cell;
    r.dy = -cell;
    r.nodata = -9999;
    r.values = std::move(values);
    return r;
}

Json json_of(const fs::path& log) { return Json::parse(test::read_file(log)); }

}  // namespace

TEST(CompareCli, DepositMetricsOnTheSameGridAndOnAnother) {
    const auto dir = test::temp_dir("compare_deposit_cli");
    terrain::write_geotiff(dir / "obs.tif", grid(3, 2, {0, 1, 2, 0, 0, 3, 0, 0, 0}));
    terrain::write_geotiff(dir / "sim.tif", grid(3, 2, {0, 1, 1, 1, 0, 3, 0, 0, 0}));
    ASSERT_EQ(test::run_cli(fmt::format("compare deposit {} {} --json", (dir / "sim.tif").string(), (dir / "obs.tif").string()), dir / "a.log"), 0)
        << test::read_file(dir / "a.log");
    const Json a = json_of(dir / "a.log");
    EXPECT_DOUBLE_EQ(a["eta"].get<double>(), 1.0 / 3.0);  // as tests/unit/test_compare.cpp works it out
    EXPECT_DOUBLE_EQ(a["nse"].get<double>(), 0.6);
    EXPECT_FALSE(a["resampled"].get<bool>());
    // The same simulated map as 6 x 6 cells of 1 m: resampled onto the observed grid, and said so.
    std::vector<double> fine(36);
    for (int r = 0; r < 6; ++r)
        for (int c = 0; c < 6; ++c) fine[static_cast<std::size_t>(r * 6 + c)] = std::vector<double>{0, 1, 1, 1, 0, 3, 0, 0, 0}[static_cast<std::size_t>(r / 2 * 3 + c / 2)];
    terrain::write_geotiff(dir / "fine.tif", grid(6, 1, fine));
    ASSERT_EQ(test::run_cli(fmt::format("compare deposit {} {}", (dir / "fine.tif").string(), (dir / "obs.tif").string()), dir / "b.log"), 0)
        << test::read_file(dir / "b.log");
    const std::string b = test::read_file(dir / "b.log");
    EXPECT_NE(b.find("resampled"), std::string::npos) << b;
    EXPECT_NE(b.find("eta ="), std::string::npos) << b;
    // A difference map, once; a second time it is refused rather than overwritten.
    const std::string diff = fmt::format("compare deposit {} {} --difference {}", (dir / "sim.tif").string(), (dir / "obs.tif").string(), (dir / "d.tif").string());
    ASSERT_EQ(test::run_cli(diff, dir / "c.log"), 0) << test::read_file(dir / "c.log");
    const auto d = terrain::read_raster(dir / "d.tif");
    EXPECT_DOUBLE_EQ(d.at(2, 0), -1);  // 1 - 2
    EXPECT_EQ(test::run_cli(diff, dir / "e.log"), 2);
    EXPECT_NE(test::read_file(dir / "e.log").find("exists; expected a new file, or --overwrite"), std::string::npos);
    EXPECT_EQ(test::run_cli(diff + " --overwrite", dir / "f.log"), 0);
    // An observed map without deposit has no area to compare with: exit 2, naming it.
    terrain::write_geotiff(dir / "empty.tif", grid(3, 2, std::vector<double>(9, 0.0)));
    EXPECT_EQ(test::run_cli(fmt::format("compare deposit {} {}", (dir / "sim.tif").string(), (dir / "empty.tif").string()), dir / "g.log"), 2);
    EXPECT_NE(test::read_file(dir / "g.log").find("empty.tif"), std::string::npos) << test::read_file(dir / "g.log");
}

TEST(CompareCli, ForceMetricsAndBadSeries) {
    const auto dir = test::temp_dir("compare_force_cli");
    {
        std::ofstream s(dir / "sim.csv"), f(dir / "obs.csv");
        s.precision(17);
        f.precision(17);
        s << "time,fx,fy,fz\n";
        f << "time,fx,fy,fz\n";
        for (int k = 0; k <= 400; ++k) {
            const double t = k, w = std::sin(2 * std::numbers::pi * t / 60);
            s << t << "," << w << "," << -w << "," << 2 * w << "\n";
            f << t << "," << 2 * w << "," << w << "," << 2 * w << "\n";
        }
    }
    const std::string files = (dir / "sim.csv").string() + " " + (dir / "obs.csv").string();
    ASSERT_EQ(test::run_cli("compare force " + files + " --json", dir / "a.log"), 0) << test::read_file(dir / "a.log");
    const Json a = json_of(dir / "a.log");
    EXPECT_NEAR(a["x"]["cc"].get<double>(), 1, 1e-12);
    EXPECT_NEAR(a["y"]["cc"].get<double>(), -1, 1e-12);
    EXPECT_NEAR(a["z"]["nr"].get<double>(), 0, 1e-12);
    EXPECT_NEAR(a["x"]["nr"].get<double>(), 1, 1e-12);  // sum (s - 2 s)^2 / sum s^2
    ASSERT_EQ(test::run_cli("compare force " + files + " --band 30:140 --json", dir / "b.log"), 0) << test::read_file(dir / "b.log");
    EXPECT_NEAR(json_of(dir / "b.log")["x"]["cc"].get<double>(), 1, 1e-9);  // the same filter on both: still in phase
    EXPECT_EQ(test::run_cli("compare force " + files + " --band 140", dir / "c.log"), 2);
    EXPECT_NE(test::read_file(dir / "c.log").find("--band"), std::string::npos);
    EXPECT_EQ(test::run_cli("compare force " + files + " --band 1:140", dir / "d.log"), 2);  // below two steps
    std::ofstream(dir / "bad.csv") << "time,fx,fy,fz\n0,1,2,3\n1,1,two,3\n";
    EXPECT_EQ(test::run_cli("compare force " + (dir / "bad.csv").string() + " " + (dir / "obs.csv").string(), dir / "e.log"), 2);
    EXPECT_NE(test::read_file(dir / "e.log").find("bad.csv:3:3: fy: \"two\" is not a finite number"), std::string::npos) << test::read_file(dir / "e.log");
}

TEST(CompareCli, InvertWritesTheForceHistory) {
    const auto dir = test::temp_dir("invert_cli");
    // One station with a direct, decaying response: the force comes back from its records.
    analysis::Station s;
    s.dt = 0.5;
    for (std::size_t k = 0; k < 3; ++k)
        for (std::size_t j = 0; j < 3; ++j)
            for (int m = 0; m < 40; ++m) s.green[k][j].push_back((k == j ? 1e-11 : 2e-12) * std::exp(-m * 0.5 / 4));
    std::array<std::vector<double>, 3> f;
    for (int t = 0; t < 120; ++t)
        for (std::size_t j = 0; j < 3; ++j) f[j].push_back((j + 1) * 1e9 * std::exp(-std::pow((t * 0.5 - 20) / 5, 2)));
    s.record = analysis::forward_records(s, f);
    {
        std::ofstream d(dir / "d.csv"), g(dir / "g.csv");
        d.precision(17);
        g.precision(17);
        d << "time,e,n,z\n";
        for (int t = 0; t < 120; ++t) d << t * 0.5 << "," << s.record[0][static_cast<std::size_t>(t)] << "," << s.record[1][static_cast<std::size_t>(t)] << "," << s.record[2][static_cast<std::size_t>(t)] << "\n";
        g << "time,g_ex,g_ey,g_ez,g_nx,g_ny,g_nz,g_zx,g_zy,g_zz\n";
        for (int m = 0; m < 40; ++m) {
            g << m * 0.5;
            for (std::size_t k = 0; k < 3; ++k)
                for (std::size_t j = 0; j < 3; ++j) g << "," << s.green[k][j][static_cast<std::size_t>(m)];
            g << "\n";
        }
    }
    const std::string args = fmt::format("invert --record {} --green {} --alpha 1e-24 --out {}", (dir / "d.csv").string(), (dir / "g.csv").string(), (dir / "f.csv").string());
    ASSERT_EQ(test::run_cli(args, dir / "a.log"), 0) << test::read_file(dir / "a.log");
    const auto out = io::read_numeric_table(dir / "f.csv", {"time", "fx", "fy", "fz"});
    ASSERT_EQ(out.rows(), 120u);
    EXPECT_NEAR(out.column("fz")[40], 3e9, 1e-3 * 3e9);  // t = 20 s, the peak of fz
    EXPECT_NE(test::read_file(dir / "f.csv").find("# alpha = 1e-24 (given)"), std::string::npos);
    EXPECT_EQ(test::run_cli(args, dir / "b.log"), 2);  // the output exists: not overwritten
    EXPECT_EQ(test::run_cli(fmt::format("invert --record {} --record {} --green {} --out {}", (dir / "d.csv").string(), (dir / "d.csv").string(),
                                        (dir / "g.csv").string(), (dir / "f2.csv").string()),
                            dir / "c.log"),
              2);
    EXPECT_NE(test::read_file(dir / "c.log").find("one --green for each --record"), std::string::npos) << test::read_file(dir / "c.log");
    EXPECT_FALSE(fs::exists(dir / "f2.csv"));
}
