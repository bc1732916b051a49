// Bodies from elevation: regions between rasters and inside polygons, and the three fills.
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <numbers>

#include "talus/core/error.hpp"
#include "talus/scenario/fill.hpp"
#include "talus/scenario/region.hpp"
#include "talus/terrain/raster.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

template <class F>
terrain::Raster grid(int n, double cell, double x0, double y0, F&& z) {
    terrain::Raster r;
    r.cols = r.rows = n;
    r.dx = cell;
    r.dy = -cell;
    r.x0 = x0;
    r.y0 = y0;
    r.values.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
    for (int row = 0; row < n; ++row)
        for (int col = 0; col < n; ++col) r.at(col, row) = z(r.x_center(col), r.y_center(row));
    return r;
}

scenario::RegionSpec surfaces(const std::filesystem::path& top, const std::filesystem::path& bottom) {
    scenario::RegionSpec s;
    s.kind = "between_surfaces";
    s.top = top;
    s.bottom = bottom;
    return s;
}

/// A GeoJSON square [x0, x1] x [y0, y1], with an optional square hole.
void write_square(const std::filesystem::path& file, double x0, double y0, double x1, double y1, double hole = 0) {
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    std::string rings = fmt::format("[[{},{}],[{},{}],[{},{}],[{},{}],[{},{}]]", x0, y0, x1, y0, x1, y1, x0, y1, x0, y0);
    if (hole > 0)
        rings += fmt::format(",[[{},{}],[{},{}],[{},{}],[{},{}],[{},{}]]", cx - hole, cy - hole, cx - hole, cy + hole, cx + hole, cy + hole,
                             cx + hole, cy - hole, cx - hole, cy - hole);
    std::ofstream(file) << R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{},"geometry":{"type":"Polygon","coordinates":[)"
                        << rings << "]}}]}";
}

}  // namespace

TEST(Regions, BetweenSurfacesVolumeMatchesTheExactIntegral) {
    const auto dir = test::temp_dir("between_surfaces");
    // A paraboloid cap z = H - (x^2 + y^2) / a over a flat floor: where the cap dips below the
    // floor the floor is the lower surface and the thickness is zero. Exact: pi a H^2 / 2.
    const double H = 30, R = 80, a = R * R / H;
    terrain::write_geotiff(dir / "top.tif", grid(101, 2.0, -101, 101, [&](double x, double y) { return H - (x * x + y * y) / a; }));
    terrain::write_geotiff(dir / "bottom.tif", grid(101, 2.0, -101, 101, [](double, double) { return 0.0; }));
    const scenario::Region cap(surfaces(dir / "top.tif", dir / "bottom.tif"), 3, test::locator());
    const double exact = std::numbers::pi * a * H * H / 2;
    EXPECT_NEAR(cap.volume(), exact, 0.005 * exact);
    EXPECT_TRUE(cap.contains({0, 0, 29}));
    EXPECT_FALSE(cap.contains({0, 0, 31}));
    EXPECT_FALSE(cap.contains({90, 0, 0}));

    // Smooth surfaces everywhere apart: a wavy top over an inclined sliding surface.
    auto top = [](double x, double y) { return 100 + 0.2 * x + 5 * std::sin(x / 20) * std::cos(y / 30); };
    auto bottom = [](double x, double y) { return 40 + 0.1 * x + 0.05 * y; };
    terrain::write_geotiff(dir / "wavy.tif", grid(101, 2.0, -101, 101, top));
    terrain::write_geotiff(dir / "plane.tif", grid(101, 2.0, -101, 101, bottom));
    const scenario::Region slab(surfaces(dir / "wavy.tif", dir / "plane.tif"), 3, test::locator());
    // Over the centres' hull [-100, 100]^2: the linear terms integrate to zero by symmetry and
    // the wave to 5 (40 sin 5)(60 sin(100/30)) * 2 ... in closed form:
    const double L = 100;
    const double wave = 5 * (20 * (std::cos(-L / 20) - std::cos(L / 20))) * (30 * (std::sin(L / 30) - std::sin(-L / 30)));
    const double exact_slab = 60 * (2 * L) * (2 * L) + wave;
    EXPECT_NEAR(slab.volume(), exact_slab, 0.005 * exact_slab);
}

TEST(Regions, PolygonsFromGeoJsonWithHolesAndZRange) {
    const auto dir = test::temp_dir("polygon_region");
    write_square(dir / "src.geojson", 0, 0, 40, 20, 5);  // 40 x 20 with a 10 x 10 hole
    scenario::RegionSpec s;
    s.kind = "polygon";
    s.polygon = dir / "src.geojson";
    s.zmin = 100;
    s.zmax = 110;
    const scenario::Region r(s, 3, test::locator());
    EXPECT_NEAR(r.volume(), (800 - 100) * 10, 1e-6);
    EXPECT_TRUE(r.contains({2, 2, 105}));
    EXPECT_FALSE(r.contains({20, 10, 105}));  // in the hole
    EXPECT_FALSE(r.contains({2, 2, 111}));

    // The same polygon cutting a between-surfaces body (thickness 10 everywhere).
    terrain::write_geotiff(dir / "top.tif", grid(60, 1.0, -10, 40, [](double, double) { return 10.0; }));
    terrain::write_geotiff(dir / "bot.tif", grid(60, 1.0, -10, 40, [](double, double) { return 0.0; }));
    auto cut = surfaces(dir / "top.tif", dir / "bot.tif");
    cut.polygon = dir / "src.geojson";
    const scenario::Region c(cut, 3, test::locator());
    EXPECT_NEAR(c.volume(), 7000, 0.005 * 7000);  // the boundary followed to a quarter cell
}

TEST(Regions, ClearErrorsForMismatchedGridsAndNodata) {
    const auto dir = test::temp_dir("region_errors");
    terrain::write_geotiff(dir / "a.tif", grid(20, 1.0, 0, 20, [](double, double) { return 5.0; }));
    terrain::write_geotiff(dir / "b.tif", grid(20, 2.0, 0, 40, [](double, double) { return 0.0; }));
    try {
        scenario::Region r(surfaces(dir / "a.tif", dir / "b.tif"), 3, test::locator());
        FAIL() << "mismatched grids accepted";
    } catch (const InputError& e) { EXPECT_NE(std::string(e.what()).find("b.tif"), std::string::npos) << e.what(); }
    auto holed = grid(20, 1.0, 0, 20, [](double, double) { return 0.0; });
    holed.nodata = -9999;
    holed.at(3, 3) = -9999;  // at x = 3.5, y = 16.5
    terrain::write_geotiff(dir / "holed.tif", holed);
    try {
        scenario::Region r(surfaces(dir / "a.tif", dir / "holed.tif"), 3, test::locator());
        FAIL() << "nodata inside the body accepted";
    } catch (const InputError& e) { EXPECT_NE(std::string(e.what()).find("nodata at cell (col 3, row 3)"), std::string::npos) << e.what(); }
    // A polygon that keeps the body away from the hole makes the same pair usable.
    write_square(dir / "east.geojson", 10, 0, 20, 20);
    auto ok = surfaces(dir / "a.tif", dir / "holed.tif");
    ok.polygon = dir / "east.geojson";
    EXPECT_NO_THROW(scenario::Region(ok, 3, test::locator()));
}

TEST(Fills, RandomFillReachesTheTargetPorosity) {
    // 3D: 0.45 in a box; 2D: 0.3 with radii 1-2 (the Yigong profile's 10-20 m, scaled).
    for (const auto& [dim, porosity, rmin, rmax] : {std::tuple{3, 0.45, 0.4, 0.6}, std::tuple{2, 0.30, 1.0, 2.0}}) {
        scenario::RegionSpec box;
        box.kind = "box";
        box.min = {0, 0, 0};
        box.max = dim == 3 ? Vec3{12, 8, 6} : Vec3{120, 0, 60};
        scenario::FillSpec f;
        f.kind = "random";
        f.radius_min = rmin;
        f.radius_max = rmax;
        f.porosity = porosity;
        const scenario::Region region(box, dim, test::locator());
        const auto fill = scenario::fill_random(f, region, 7);
        EXPECT_LE(fill.max_overlap, 1e-3) << "dimension " << dim;
        for (const auto& s : fill.spheres) EXPECT_TRUE(region.holds(s.position, s.radius * (1 - 1e-9)));
        const double n = scenario::sampled_porosity(region, fill.spheres, 3);
        EXPECT_NEAR(n, porosity, 0.02) << "dimension " << dim << ", " << fill.spheres.size() << " particles";
    }
}

TEST(Fills, RandomBodyBetweenSurfacesAccountsForItsVolume) {
    const auto dir = test::temp_dir("random_between");
    // A 20 m slab on a 20 deg sliding surface.
    const double t = std::tan(20 * std::numbers::pi / 180);
    terrain::write_geotiff(dir / "top.tif", grid(41, 1.0, 0, 40, [&](double x, double) { return 20 + x * t; }));
    terrain::write_geotiff(dir / "bot.tif", grid(41, 1.0, 0, 40, [&](double x, double) { return x * t; }));
    const auto sc = test::parse(fmt::format(R"(
[simulation]
duration = "1 s"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e8
[[body]]
name = "slide"
material = "rock"
region = {{ kind = "between_surfaces", top = "{}", bottom = "{}" }}
fill = {{ kind = "random", radius_min = 0.8, radius_max = 1.2, porosity = 0.45 }}
)",
                                            (dir / "top.tif").string(), (dir / "bot.tif").string()));
    const auto built = scenario::build_simulation(sc, 2);
    const auto& b = built.scene.bodies.at(0);
    EXPECT_NEAR(b.region_volume, 40 * 40 * 20, 1e-6 * 40 * 40 * 20);
    EXPECT_NEAR(b.porosity, 0.45, 0.02);
    EXPECT_NEAR(b.volume_from_particles, b.region_volume, 0.02 * b.region_volume);
}

TEST(Fills, DepositFillAndRemoveLeavesNothingOutsideAndSettles) {
    const auto sc = test::parse(R"(
[simulation]
duration = "1 s"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 2e6
shear_stiffness = 1e6
friction = 0.5
normal_damping = 0.3
shear_damping = 0.3
[[wall]]
kind = "box"
min = [0, 0, 0]
max = [2, 1.5, 5]
material = "rock"
[[body]]
name = "fill"
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [2, 1.5, 1.0] }
fill = { kind = "deposit", radius_min = 0.08, radius_max = 0.12, max_time = 60 }  # the heap creeps for longer than the default 20 free-fall times
)");
    auto built = scenario::build_simulation(sc, 2);
    const auto& b = built.scene.bodies.at(0);
    EXPECT_GT(b.removed, 0u);
    EXPECT_GT(b.particles, 250u);
    EXPECT_GT(b.porosity, 0.3);   // a poured, frictional packing: looser than random close
    EXPECT_LT(b.porosity, 0.52);  // five grains deep in a walled box: wall and surface layers pack loose
    auto& s = built.solver;
    for (const Vec3& p : s.particles.position) {
        EXPECT_GE(p.z, 0);
        EXPECT_LE(p.z, 1.0);
    }
    EXPECT_TRUE(b.settled);
    EXPECT_GT(b.settle_time, 0.5);
    // The run restarts every contact spring from zero, so the grains re-seat: they stay put
    // (mean speed < 1 % of sqrt(g d), nothing rises out of the body) but surface grains may rock.
    s.initialize();
    test::run_for(s, 0.5);
    double mean = 0, ztop = 0;
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
        mean += norm(s.particles.velocity[i]) / static_cast<double>(s.particles.size());
        ztop = std::max(ztop, s.particles.position[i].z);
    }
    EXPECT_LT(mean, 0.01 * std::sqrt(9.81 * 0.2));
    EXPECT_LT(ztop, 1.0 + 0.01);
}

TEST(Regions, TwoDimensionalBodiesReadTheRastersAlongTheProfile) {
    // In 2D the rasters are read along y = 0: the body is the profile's area (x unit width).
    const auto dir = test::temp_dir("region_2d");
    terrain::write_geotiff(dir / "top.tif", grid(21, 1.0, 0, 10, [](double x, double) { return 10 + 0.1 * x; }));
    terrain::write_geotiff(dir / "bot.tif", grid(21, 1.0, 0, 10, [](double, double) { return 0.0; }));
    const scenario::Region r(surfaces(dir / "top.tif", dir / "bot.tif"), 2, test::locator());
    // Over the centres' hull x in [0.5, 20.5]: integral of 10 + 0.1 x = 200 + 0.05 (20.5^2 - 0.5^2).
    EXPECT_NEAR(r.volume(), 200 + 0.05 * (20.5 * 20.5 - 0.25), 1e-9);
    EXPECT_TRUE(r.contains({5, 0, 5}));
    EXPECT_FALSE(r.contains({5, 0, 12}));
}

TEST(Zones, RegroupPartsOfAFillByWhereTheirCentresLie) {
    // One lattice block 1 x 1 x 1 m (r = 0.1: 125 spheres, centres at 0.1 ... 0.9); a zone takes
    // its two upper layers (centres above z = 0.6) into group "top" of a denser material, a second
    // zone takes the part of "top" with x < 0.4 into "corner". A third is refused: its "of" names
    // no body or zone group.
    const std::string base = R"(
[simulation]
duration = "1 s"
[[material]]
name = "rock"
density = 2000
normal_stiffness = 1e6
[[material]]
name = "dense"
density = 3000
normal_stiffness = 1e6
[[body]]
name = "block"
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [1, 1, 1] }
fill = { kind = "lattice", packing = "cubic", radius = 0.1 }
[[zone]]
group = "top"
material = "dense"
region = { kind = "box", min = [-1, -1, 0.6], max = [2, 2, 2] }
[[zone]]
group = "corner"
of = ["top"]
region = { kind = "box", min = [-1, -1, -1], max = [0.4, 2, 2] }
)";
    auto sim = test::build(base);
    const auto& p = sim.solver.particles;
    ASSERT_EQ(p.size(), 125u);
    std::map<std::string, int> count;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const std::string g = sim.scene.group_names[static_cast<std::size_t>(p.group[i])];
        ++count[g];
        const bool upper = p.position[i].z > 0.6, left = p.position[i].x < 0.4;
        EXPECT_EQ(g, upper ? (left ? "corner" : "top") : "block") << p.position[i].x << " " << p.position[i].z;
        const double rho = p.mass[i] / (4.0 / 3.0 * std::numbers::pi * 1e-3);
        EXPECT_NEAR(rho, upper ? 3000 : 2000, 1e-6);  // the corner keeps the top's material
    }
    EXPECT_EQ(count["block"], 75);  // three layers of 25
    EXPECT_EQ(count["top"], 30);    // two layers, less two columns of x
    EXPECT_EQ(count["corner"], 20);
    EXPECT_THROW(test::build(base + "[[zone]]\ngroup = \"x\"\nof = [\"nope\"]\nregion = { kind = \"box\", min = [0, 0, 0], max = [1, 1, 1] }\n"),
                 InputError);
}

TEST(Fills, ABodyWithFixedRotationSlidesWithoutTurning) {
    // Two spheres on a plane tilted by gravity 20 deg off the normal, friction 0.5 (> tan 20):
    // a free sphere rolls down; one of a body with fix_rotation (PFC's ball fix spin) stays,
    // held by friction, and never turns.
    auto run_body = [](bool no_spin) {
        const std::string toml = fmt::format(R"(
[simulation]
duration = "1 s"
gravity = [3.355, 0, -9.218]
[[material]]
name = "rock"
density = 2000
normal_stiffness = 1e6
normal_damping = 0.5
friction = 0.5
[[wall]]
name = "floor"
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "rock"
[[body]]
name = "grain"
material = "rock"
region = {{ kind = "box", min = [0, 0, 0], max = [0.2, 0.2, 0.2] }}
fill = {{ kind = "lattice", packing = "cubic", radius = 0.1 }}
fix_rotation = {}
)",
                                             no_spin);
        auto sim = test::build(toml);
        test::run_for(sim.solver, 1.0);
        return std::pair{sim.solver.particles.position[0].x - 0.1, norm(sim.solver.particles.angular_velocity[0])};
    };
    const auto [rolled, spin] = run_body(false);
    const auto [held, no_spin] = run_body(true);
    EXPECT_GT(rolled, 0.5);  // rolling down at 5/7 g sin 20 deg: 1.2 m in a second
    EXPECT_GT(spin, 1.0);
    EXPECT_LT(std::fabs(held), 1e-3);
    EXPECT_EQ(no_spin, 0.0);
}
