// Deposit thickness maps by the two methods, and the figures summary.json reports.
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <numbers>

#include "talus/io/table.hpp"
#include "talus/terrain/deposit.hpp"
#include "talus/terrain/raster.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {
terrain::Raster flat(int n, double cell, double z) {
    terrain::Raster r;
    r.cols = r.rows = n;
    r.dx = cell;
    r.dy = -cell;
    r.x0 = 0;
    r.y0 = n * cell;
    r.values.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), z);
    return r;
}
}  // namespace

TEST(Deposit, BothMethodsGiveALayersThickness) {
    // Four layers of a cubic lattice (spacing 0.2 m, r = 0.1 m) over 2 x 2 m of a 1 m grid at
    // z = 10: porosity 1 - pi/6, thickness 0.8 m by either method (exactly, as each 1 m cell
    // holds 5 x 5 columns of spheres).
    const auto dem = flat(4, 1.0, 10);
    std::vector<Vec3> pos;
    std::vector<Real> rad;
    for (int k = 0; k < 4; ++k)
        for (int j = 0; j < 10; ++j)
            for (int i = 0; i < 10; ++i) {
                pos.push_back({1 + 0.1 + 0.2 * i, 1 + 0.1 + 0.2 * j, 10 + 0.1 + 0.2 * k});
                rad.push_back(0.1);
            }
    const double n = 1 - std::numbers::pi / 6;
    const auto maps = terrain::deposit_maps(dem, pos, rad, n, 3);
    EXPECT_NEAR(maps.volume.at(1, 1), 0.8, 1e-9);
    EXPECT_NEAR(maps.volume.at(2, 2), 0.8, 1e-9);
    EXPECT_NEAR(maps.volume.at(0, 0), 0.0, 1e-12);
    EXPECT_NEAR(maps.surface.at(1, 2), 0.8, 1e-9);  // the top spheres' tops over the cell centre
    EXPECT_NEAR(maps.surface.at(3, 0), 0.0, 1e-12);
    const auto f = terrain::deposit_figures(maps.volume, 0.1, 3);
    EXPECT_NEAR(f.area, 4.0, 1e-9);
    EXPECT_NEAR(f.max_thickness, 0.8, 1e-9);
    EXPECT_NEAR(f.mean_thickness, 0.8, 1e-9);
    EXPECT_NEAR(f.volume, 3.2, 1e-9);
}

TEST(Deposit, ABoulderWiderThanTheCellsIsSpreadAndConserved) {
    // One sphere of r = 5 m on a 1 m grid: its volume is spread over ~78 cells by chord length
    // and sums back exactly; its top stands 2 r above the terrain at the centre.
    const auto dem = flat(40, 1.0, 0);
    const double r = 5;
    const auto maps = terrain::deposit_maps(dem, {{20.5, 20.5, r}}, {r}, 0.0, 3);
    const auto f = terrain::deposit_figures(maps.volume, 0.0, 3);
    EXPECT_NEAR(f.volume, 4.0 / 3 * std::numbers::pi * r * r * r, 1e-9);
    EXPECT_NEAR(terrain::deposit_figures(maps.surface, 0.0, 3).max_thickness, 2 * r, 1e-9);
    EXPECT_GT(maps.volume.at(20, 19), maps.volume.at(24, 19));  // thickest under the centre
}

TEST(Deposit, ARunOnTerrainWritesTheThicknessGeoTiffAndFigures) {
    const auto dir = test::temp_dir("deposit_run");
    terrain::write_geotiff(dir / "flat.tif", flat(10, 0.5, 0));
    const std::string toml = fmt::format(R"(
[simulation]
duration = "0.3 s"
[output]
dir = "{}"
frames = false
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
normal_damping = 0.5
[terrain]
file = "{}"
material = "rock"
[[body]]
material = "rock"
region = {{ kind = "box", min = [1, 1, 0.0], max = [4, 4, 0.6] }}
fill = {{ kind = "lattice", packing = "cubic", radius = 0.1 }}
[deposit]
threshold = "0.05 m"
)",
                                         (dir / "out").string(), (dir / "flat.tif").string());
    std::ofstream(dir / "s.toml") << toml;
    ASSERT_EQ(test::run_cli("-q run " + (dir / "s.toml").string(), dir / "log.txt"), 0) << test::read_file(dir / "log.txt");
    const auto t = terrain::read_raster(dir / "out" / "deposit_thickness.tif");
    EXPECT_EQ(t.cols, 10);
    EXPECT_EQ(t.rows, 10);
    EXPECT_NEAR(t.x0, 0, 1e-12);
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / "deposit_thickness_surface.tif"));
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / "terrain.vtp"));
    const Json summary = test::read_json(dir / "out" / "summary.json");
    ASSERT_TRUE(summary.contains("deposit"));
    EXPECT_TRUE(summary["deposit"]["volume_method"].contains("area_m2"));
    // 3 x 3 m of 0.6 m of cubic packing: the volume method returns the bulk volume 5.4 m3.
    const auto f = terrain::deposit_figures(t, 0.05, 3);
    EXPECT_NEAR(f.volume, 3 * 3 * 0.6, 0.03 * 5.4);
}

TEST(Deposit, WhatSlidesOffTheTerrainIsParkedAtItsEdge) {
    // A sphere and a two-sphere clump thrown off a 5 m square of flat terrain at 4 m/s: beyond
    // the terrain's box widened by a tenth of its size they are parked, at rest, out of the
    // results, instead of falling for ever (and stretching the neighbour grid with them).
    const auto dir = test::temp_dir("deposit_domain");
    terrain::write_geotiff(dir / "flat.tif", flat(10, 0.5, 0));
    std::ofstream(dir / "s.toml") << fmt::format(R"(
[simulation]
duration = "3 s"
[output]
dir = "{}"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.0
[terrain]
file = "{}"
material = "rock"
[[particle]]
position = [2.5, 2.5, 0.2]
radius = 0.2
velocity = [4, 0, 0]
material = "rock"
group = "ball"
[[clump]]
material = "rock"
group = "block"
members = [{{ position = [2.5, 1.0, 0.2], radius = 0.2 }}, {{ position = [2.5, 1.4, 0.2], radius = 0.2 }}]
velocity = [-4, 0, 0]
[[particle]]
position = [2.5, 4.0, 0.2]
radius = 0.2
material = "rock"
group = "stays"
)",
                                                 (dir / "out").string(), (dir / "flat.tif").string());
    ASSERT_EQ(test::run_cli("-q run " + (dir / "s.toml").string(), dir / "log.txt"), 0) << test::read_file(dir / "log.txt");
    const Json s = test::read_json(dir / "out" / "summary.json");
    ASSERT_TRUE(s.contains("domain")) << s.dump(1);
    EXPECT_EQ(s["domain"]["left_particles"].get<int>(), 3);  // the ball and the clump's two members
    const double mass = 2600 * 4.0 / 3.0 * std::numbers::pi * 0.008;
    EXPECT_NEAR(s["domain"]["left_mass_kg"].get<double>(), 3 * mass, 1e-6 * mass);  // the ball and the clump (two touching balls)
    const double floor = s["domain"]["min"][2].get<double>();
    EXPECT_NEAR(floor, -0.5, 1e-9);  // the terrain and particles span 5 x 5 x 0.2 m: widened by a tenth of 5 m
    for (const auto& r : io::read_text_table(dir / "out" / "final_particles.csv").rows) {
        const double z = std::stod(r[3]);
        EXPECT_GT(z, floor - 1.0) << "parked near where it left, not fallen on";
    }
    EXPECT_EQ(s["stopped_by"], "duration");
}
