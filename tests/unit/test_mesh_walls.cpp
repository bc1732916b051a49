#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>

#include "talus/core/error.hpp"
#include "talus/core/rng.hpp"
#include "talus/dem/walls.hpp"
#include "talus/geometry/mesh.hpp"
#include "talus/geometry/triangle.hpp"
#include "talus/terrain/heightfield.hpp"
#include "test_support.hpp"

using namespace talus;
namespace fs = std::filesystem;

namespace {

/// A flat square [-1, 1]^2 at z = 0 made of n x n cells, two triangles each.
geometry::TriangleMesh flat_grid(int n) {
    geometry::TriangleMesh m;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) m.vertices.push_back({-1 + 2.0 * i / n, -1 + 2.0 * j / n, 0});
    auto v = [&](int i, int j) { return j * (n + 1) + i; };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            m.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
            m.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
        }
    m.build_edges();
    return m;
}

std::string scene(const std::string& wall, double x, double y) {
    return R"(
[simulation]
duration = "1 s"
gravity = [0, 0, 0]
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.5
)" + wall + "\n[[particle]]\nposition = [" + std::to_string(x) + ", " + std::to_string(y) + ", 0.099]\nradius = 0.1\nmaterial = \"rock\"\n";
}

}  // namespace

TEST(MeshWall, StlRoundTripWeldsSharedVertices) {
    const auto dir = test::temp_dir("stl");
    const auto mesh = flat_grid(2);
    geometry::write_stl(dir / "g.stl", mesh);
    const auto back = geometry::read_stl(dir / "g.stl");
    EXPECT_EQ(back.triangles.size(), 8u);
    EXPECT_EQ(back.vertices.size(), 9u);
    EXPECT_EQ(back.edge_count, 16);
    // ASCII STL with one facet.
    std::ofstream(dir / "a.stl") << "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    EXPECT_EQ(geometry::read_stl(dir / "a.stl").triangles.size(), 1u);
    std::ofstream(dir / "bad.stl") << "not an stl";
    EXPECT_THROW(geometry::read_stl(dir / "bad.stl"), InputError);
}

// A sphere touching a flat mesh on a face, on a seam between two triangles and on a vertex
// shared by six triangles must feel exactly the force of the equivalent infinite plane.
TEST(MeshWall, OneContactPerFeatureOnFlatSeamsAndVertices) {
    const auto dir = test::temp_dir("mesh_seam");
    geometry::write_stl(dir / "flat.stl", flat_grid(4));
    const std::string plane = "[[wall]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\nmaterial = \"rock\"\n";
    const std::string mesh = "[[wall]]\nkind = \"mesh\"\nfile = \"" + (dir / "flat.stl").string() + "\"\nmaterial = \"rock\"\n";
    auto ref = test::build(scene(plane, 0.1, 0.3));
    const Vec3 f_ref = ref.solver.particles.force[0];
    ASSERT_GT(f_ref.z, 0);
    for (auto [x, y] : {std::pair{0.1, 0.3}, std::pair{0.25, 0.25}, std::pair{0.0, 0.0}, std::pair{0.5, 0.2}}) {
        auto sim = test::build(scene(mesh, x, y));
        const Vec3 f = sim.solver.particles.force[0];
        EXPECT_NEAR(f.z, f_ref.z, 1e-9 * f_ref.z) << "at " << x << ", " << y;
        EXPECT_NEAR(f.x, 0, 1e-9 * f_ref.z);
        EXPECT_NEAR(f.y, 0, 1e-9 * f_ref.z);
    }
}

TEST(MeshWall, SphereOnARidgeTouchesTheEdge) {
    // Two faces meeting at a convex ridge along y: the sphere above the ridge touches the edge,
    // and its contact normal points straight up.
    const auto dir = test::temp_dir("mesh_ridge");
    geometry::TriangleMesh m;
    m.vertices = {{-1, -1, -0.5}, {0, -1, 0}, {0, 1, 0}, {-1, 1, -0.5}, {1, -1, -0.5}, {1, 1, -0.5}};
    m.triangles = {{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {1, 5, 2}};
    m.build_edges();
    geometry::write_stl(dir / "ridge.stl", m);
    auto sim = test::build(scene("[[wall]]\nkind = \"mesh\"\nfile = \"" + (dir / "ridge.stl").string() + "\"\nmaterial = \"rock\"\n", 0, 0));
    const Vec3 f = sim.solver.particles.force[0];
    EXPECT_NEAR(f.z, 1e6 / 2 * 0.001, 1e-6);  // contact stiffness: 1e6 and 1e6 in series; overlap 1 mm
    EXPECT_NEAR(f.x, 0, 1e-9);
}

TEST(MeshWall, HeightfieldLookupFindsWhatABruteForceSearchFinds) {
    // A bumpy 60 x 40 raster with a nodata hole; random query boxes, some off the grid.
    terrain::Raster dem;
    dem.cols = 60;
    dem.rows = 40;
    dem.dx = 2;
    dem.dy = -2;
    dem.x0 = 100;
    dem.y0 = 500;
    dem.nodata = -9999;
    dem.values.resize(60 * 40);
    for (int row = 0; row < dem.rows; ++row)
        for (int col = 0; col < dem.cols; ++col) dem.at(col, row) = 3 * std::sin(0.3 * col) * std::cos(0.2 * row) + 0.1 * col;
    dem.at(20, 10) = -9999;
    dem::MeshWall wall;
    wall.mesh = terrain::heightfield_mesh(dem, "bumps");
    ASSERT_TRUE(wall.mesh.grid.has_value());
    Rng rng(4);
    for (int q = 0; q < 2000; ++q) {
        const Vec3 c{rng.uniform(90, 230), rng.uniform(410, 510), rng.uniform(-5, 10)};
        const Real reach = rng.uniform(0.2, 5);
        std::set<int> fast, brute;
        const Vec3 r3{reach, reach, reach};
        auto touches = [&](int t) {
            const auto& tri = wall.mesh.triangles[static_cast<std::size_t>(t)];
            const auto cp = geometry::closest_point_on_triangle(c, wall.mesh.vertices[static_cast<std::size_t>(tri[0])],
                                                                wall.mesh.vertices[static_cast<std::size_t>(tri[1])],
                                                                wall.mesh.vertices[static_cast<std::size_t>(tri[2])]);
            return norm2(cp.point - c) <= reach * reach;
        };
        wall.for_each_candidate(c - r3, c + r3, [&](int t) { if (touches(t)) fast.insert(t); });
        for (int t = 0; t < static_cast<int>(wall.mesh.triangles.size()); ++t)
            if (touches(t)) brute.insert(t);
        ASSERT_EQ(fast, brute) << "query " << q << " at (" << c.x << ", " << c.y << ", " << c.z << "), reach " << reach;
    }
}
