// A sphere on a sloped heightfield (a GeoTIFF written here, triangulated through the cell
// centres) slides as on the analytic incline: a = g (sin(theta) - mu cos(theta)). It crosses
// about 16 facet edges in 1 s; with one contact per feature there are no bumps, so the
// displacement and speed after 1 s match the analytic values within 1 % (the issue's bound).
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "talus/terrain/raster.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {
/// A GeoTIFF of the plane z = -tan(th) x: 48 x 16 cells of 0.25 m, x from -2 m, y from -2 to 2 m.
void write_slope(const std::filesystem::path& file, double th) {
    terrain::Raster dem;
    dem.cols = 48;
    dem.rows = 16;
    dem.dx = 0.25;
    dem.dy = -0.25;
    dem.x0 = -2;
    dem.y0 = 2;
    dem.values.resize(static_cast<std::size_t>(dem.cols * dem.rows));
    for (int row = 0; row < dem.rows; ++row)
        for (int col = 0; col < dem.cols; ++col) dem.at(col, row) = -std::tan(th) * dem.x_center(col);
    terrain::write_geotiff(file, dem);
}
}  // namespace

TEST(Terrain, SphereSlidesDownAHeightfieldAsOnAPlane) {
    const auto dir = test::temp_dir("terrain_slope");
    const double th = 30 * std::numbers::pi / 180, mu = 0.1, r = 0.1;
    write_slope(dir / "slope.tif", th);
    const Vec3 n{std::sin(th), 0, std::cos(th)};
    const double m = 2600 * 4.0 / 3 * std::numbers::pi * r * r * r, k = 1e7 / 2;
    const Vec3 p = (r - m * 9.81 * std::cos(th) / k) * n + Vec3{0, 0.03, 0};
    auto sim = test::build(fmt::format(R"(
[simulation]
duration = "2 s"
dt_safety = 0.1
[[material]]
name = "m"
density = 2600
normal_stiffness = 1e7
friction = {}
normal_damping = 0.7
[terrain]
file = "{}"
material = "m"
[[particle]]
position = [{}, {}, {}]
radius = {}
material = "m"
)",
                                       mu, (dir / "slope.tif").string(), p.x, p.y, p.z, r));
    ASSERT_EQ(sim.solver.meshes.size(), 1u);
    EXPECT_EQ(sim.solver.meshes[0].mesh.triangles.size(), 2u * 47 * 15);
    test::run_for(sim.solver, 1.0);
    const double a = 9.81 * (std::sin(th) - mu * std::cos(th));
    const Vec3 d = sim.solver.particles.position[0] - p;
    const Vec3 down{std::cos(th), 0, -std::sin(th)};
    EXPECT_NEAR(dot(d, down), 0.5 * a, 0.01 * 0.5 * a);
    EXPECT_NEAR(dot(sim.solver.particles.velocity[0], down), a, 0.01 * a);
    EXPECT_NEAR(dot(d, n), 0, 1e-4);  // stayed on the surface: no bumps
}

// The same sphere on the heightfield and on the analytic plane it samples, held (friction and
// rolling resistance above tan(theta): a free sphere would roll) and released (sliding): the
// trajectories agree to 1e-4 of the travel. What differs is the shear spring, which starts
// afresh on each new facet the sphere slides onto (about 1e-5 of the travel is measured).
TEST(Terrain, HeightfieldHoldsOrReleasesASphereExactlyAsItsPlane) {
    const auto dir = test::temp_dir("terrain_vs_plane");
    const double th = 30 * std::numbers::pi / 180, r = 0.1;
    write_slope(dir / "slope.tif", th);
    const Vec3 n{std::sin(th), 0, std::cos(th)};
    for (double mu : {0.8, 0.3}) {
        const double rolling = mu > std::tan(th) ? 0.8 : 0.0;
        Vec3 end[2];
        for (int plane = 0; plane < 2; ++plane) {
            const std::string ground =
                plane ? fmt::format("[[wall]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [{}, 0, {}]\nmaterial = \"m\"\ngroup = \"terrain\"", n.x,
                                    n.z)
                      : fmt::format("[terrain]\nfile = \"{}\"\nmaterial = \"m\"", (dir / "slope.tif").string());
            const Vec3 p = r * n + Vec3{0, 0.03, 0};
            auto sim = test::build(fmt::format(R"(
[simulation]
duration = "2 s"
dt_safety = 0.1
[[material]]
name = "m"
density = 2600
normal_stiffness = 1e7
friction = {}
rolling_friction = {}
normal_damping = 0.7
{}
[[particle]]
position = [{}, {}, {}]
radius = {}
material = "m"
)",
                                               mu, rolling, ground, p.x, p.y, p.z, r));
            test::run_for(sim.solver, 1.0);
            end[plane] = sim.solver.particles.position[0];
        }
        const double travel = std::max(1e-3, norm(end[1] - r * n));
        EXPECT_LT(norm(end[0] - end[1]), 1e-4 * travel) << "mu = " << mu;
        if (mu > std::tan(th))
            EXPECT_LT(norm(end[1] - (r * n + Vec3{0, 0.03, 0})), 1e-3) << "a held sphere stays (it moves only elastically)";
        else
            EXPECT_GT(norm(end[1] - (r * n + Vec3{0, 0.03, 0})), 1.0);
    }
}
