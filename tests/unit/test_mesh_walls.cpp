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
)" + wall + "\n[[particle]]\nposition = [" +
           std::to_string(x) + ", " + std::to_string(y) + ", 0.099]\nradius = 0.1\nmaterial = \"rock\"\n";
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
    std::ofstream(dir / "a.stl")
        << "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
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
        wall.for_each_candidate(c - r3, c + r3, [&](int t) {
            if (touches(t)) fast.insert(t);
        });
        for (int t = 0; t < static_cast<int>(wall.mesh.triangles.size()); ++t)
            if (touches(t)) brute.insert(t);
        ASSERT_EQ(fast, brute) << "query " << q << " at (" << c.x << ", " << c.y << ", " << c.z << "), reach " << reach;
    }
}

namespace {

/// A sphere of radius 1 at the origin, held still, and `walls` TOML around it.
std::string caged(const std::string& walls, bool fixed = true) {
    return R"(
[simulation]
duration = "0.01 s"
gravity = [0, 0, )" +
           std::string(fixed ? "0" : "-9.81") + R"(]
threads = 1
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.5
)" + walls +
           "\n[[particle]]\nposition = [0, 0, 0]\nradius = 1\nmaterial = \"rock\"\nfixed = " + (fixed ? "true" : "false") + "\n";
}

/// Planes 0.9 from the centre along `dirs`, facing it: each overlaps the sphere by 0.1.
std::string planes_around(const std::vector<Vec3>& dirs) {
    std::string out;
    for (std::size_t k = 0; k < dirs.size(); ++k) {
        const Vec3 d = normalized(dirs[k]), p = 0.9 * d;
        out += fmt::format(
            "[[wall]]\nname = \"w{}\"\nkind = \"plane\"\npoint = [{:.17g}, {:.17g}, {:.17g}]\nnormal = [{:.17g}, {:.17g}, {:.17g}]\nmaterial = "
            "\"rock\"\n",
            k, p.x, p.y, p.z, -d.x, -d.y, -d.z);
    }
    return out;
}

std::vector<Vec3> icosahedron() {
    const double f = (1 + std::sqrt(5.0)) / 2;
    std::vector<Vec3> v;
    for (double a : {-1.0, 1.0})
        for (double b : {-f, f}) {
            v.push_back({0, a, b});
            v.push_back({a, b, 0});
            v.push_back({b, 0, a});
        }
    return v;
}

}  // namespace

TEST(WallContacts, AParticleTouchingMoreWallsThanItsSlotsKeepsEveryContact) {
    // Twelve planes around one sphere (a particle starts with 2 wall-contact slots): each must
    // push with k_n x overlap, k_n = 1e6 / 2 (the two bodies in series), overlap 0.1 m. Before,
    // the contacts past the eighth were dropped without a word.
    auto sim = test::build(caged(planes_around(icosahedron())));
    test::run_for(sim.solver, 0.002);
    ASSERT_EQ(sim.solver.plane_loads().size(), 12u);
    const auto dirs = icosahedron();
    for (std::size_t k = 0; k < 12; ++k) {
        const Vec3 f = sim.solver.plane_loads()[k].force, d = normalized(dirs[k]);
        EXPECT_NEAR(norm(f), 5e4, 5e4 * 1e-9) << "plane " << k;
        EXPECT_NEAR(dot(f, d), 5e4, 5e4 * 1e-9) << "plane " << k;  // pushed away from the sphere
    }
}

TEST(WallContacts, AMeshOfManyTouchingFacetsKeepsEveryContact) {
    // 40 small separate facets on a ring 60 deg from the downward axis, each 0.9 from the centre
    // and facing it: the mesh's load is 40 x 5e4 N x cos(60 deg) straight down (the ring's
    // horizontal parts cancel). The old limits (8 slots, 32 touching facets) gave less.
    const auto dir = test::temp_dir("many_facets");
    geometry::TriangleMesh ring;
    const double theta = std::acos(0.5);
    for (int k = 0; k < 40; ++k) {
        const double phi = 2 * std::acos(-1.0) * k / 40;
        const Vec3 d{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), -std::cos(theta)};
        const Vec3 c = 0.9 * d, t1 = normalized(cross(d, Vec3{0, 0, 1})), t2 = cross(d, t1);
        const int base = static_cast<int>(ring.vertices.size());
        for (int v = 0; v < 3; ++v) {
            const double a = 2 * std::acos(-1.0) * v / 3;
            ring.vertices.push_back(c + 0.02 * (std::cos(a) * t1 + std::sin(a) * t2));
        }
        ring.triangles.push_back({base, base + 1, base + 2});
    }
    ring.build_edges();
    geometry::write_stl(dir / "ring.stl", ring);
    auto sim =
        test::build(caged("[[wall]]\nname = \"ring\"\nkind = \"mesh\"\nfile = \"" + (dir / "ring.stl").string() + "\"\nmaterial = \"rock\"\n"));
    test::run_for(sim.solver, 0.002);
    const Vec3 f = sim.solver.mesh_loads()[0].force;
    EXPECT_NEAR(f.z, -40 * 5e4 * 0.5, 1e6 * 1e-6);
    EXPECT_NEAR(f.x, 0, 1e6 * 1e-6);
    EXPECT_NEAR(f.y, 0, 1e6 * 1e-6);
}

TEST(WallContacts, AContactBeyondTheSlotsAdvancesItsFrictionLaw) {
    // A sphere sliding along a channel of three planes at 120 deg around its path, under a
    // slip-weakening contact law: the three contacts are alike (the same overlap, sliding speed,
    // slip and friction), so the three planes' drag along the path must be equal. A particle
    // starts with 2 wall-contact slots, so the third contact is parked in the first pass; until
    // 2026-12-22 its law was not advanced in that pass, and its slip lagged the others' by one
    // step's sliding for the rest of the run.
    std::vector<Vec3> dirs;
    for (int k = 0; k < 3; ++k) dirs.push_back({0, std::cos(2 * std::acos(-1.0) * k / 3), std::sin(2 * std::acos(-1.0) * k / 3)});
    std::string text = caged(planes_around(dirs), false);
    text.replace(text.find("gravity = [0, 0, -9.81]"), 23, "gravity = [0, 0, 0]");
    text.replace(text.find("fixed = false"), 13, "fixed = false\nvelocity = [1, 0, 0]\ngroup = \"ball\"");
    for (std::size_t at = text.find("material = \"rock\"\n", text.find("[[wall]]")); at != std::string::npos && at < text.find("[[particle]]");
         at = text.find("material = \"rock\"\n", at + 1))
        text.insert(at, "group = \"channel\"\n"), at += 18;
    text += R"(
[[friction_law]]
name = "weak"
law  = "slip_weakening"
mode = "contact"
mu_s = 0.5
mu_d = 0.2
d_c  = 0.1
[[contact]]
groups   = ["ball", "channel"]
friction = "weak"
)";
    auto sim = test::build(text);
    test::run_for(sim.solver, 0.1);  // 6 steps, the slip short of d_c
    ASSERT_EQ(sim.solver.plane_loads().size(), 3u);
    const double drag0 = sim.solver.plane_loads()[0].force.x;
    EXPECT_GT(drag0, 0);  // the sphere drags each plane along +x
    for (std::size_t k = 1; k < 3; ++k) EXPECT_NEAR(sim.solver.plane_loads()[k].force.x, drag0, 1e-9 * drag0) << "plane " << k;
}

TEST(WallContacts, GrownSlotsResumeBitForBit) {
    // A free sphere squeezed between twelve planes under gravity, stopped and resumed after its
    // slots grew: the checkpoint carries the wider slots.
    const auto dir = test::temp_dir("slots_resume");
    std::string text = caged(planes_around(icosahedron()), false) + "[checkpoint]\nevery = \"0.2 s\"\n";
    text.replace(text.find("duration = \"0.01 s\""), 19, "duration = \"1 s\"");
    std::ofstream(dir / "s.toml") << text;
    auto sc = scenario::parse_scenario_file(dir / "s.toml");  // a resume reads the scenario from its file
    run::RunOptions opt;
    opt.progress = false;
    sc.output.dir = (dir / "whole").string();
    const auto whole = run::run_scenario(sc, opt);
    const auto resumed = test::run_stopped_and_resumed(sc, dir / "resumed", opt, 0.5);
    EXPECT_EQ(resumed.state_checksum, whole.state_checksum);
    EXPECT_EQ(resumed.steps, whole.steps);
}

TEST(WallContacts, MoreTouchingFeaturesThanAParticleCanHoldStopTheRun) {
    // 260 planes around one sphere: beyond the 255 slots a particle can have, the run stops as
    // a blow-up does (exit code 3), saying why, instead of losing contacts.
    std::vector<Vec3> dirs;
    const double golden = std::acos(-1.0) * (3 - std::sqrt(5.0));
    for (int k = 0; k < 260; ++k) {
        const double z = 1 - 2 * (k + 0.5) / 260, r = std::sqrt(1 - z * z);
        dirs.push_back({r * std::cos(golden * k), r * std::sin(golden * k), z});
    }
    try {
        test::build(caged(planes_around(dirs)));
        FAIL() << "260 touching planes accepted";
    } catch (const SimulationError& e) {
        EXPECT_NE(std::string(e.what()).find("particle 0 touches more than 255 wall features at once"), std::string::npos) << e.what();
    }
}

TEST(MeshWall, TruncatedOrEmptyAsciiStlIsAnErrorNamingTheLine) {
    const auto dir = test::temp_dir("stl_truncated");
    const std::string facet = "facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 1 0\n endloop\nendfacet\n";
    const std::string facet2 = "facet normal 0 0 1\n outer loop\n  vertex 1 0 0\n  vertex 1 1 0\n  vertex 0 1 0\n endloop\nendfacet\n";
    auto error_of = [&](const std::string& name, const std::string& text) {
        std::ofstream(dir / name) << text;
        try {
            geometry::read_stl(dir / name);
        } catch (const InputError& e) { return std::string(e.what()); }
        return std::string();
    };
    // Cut inside the second facet (a copy that stopped): lines 1-8 whole, the facet of line 9 cut after a vertex.
    const std::string whole = "solid cut\n" + facet + facet2 + "endsolid cut\n";
    const std::string cut = whole.substr(0, whole.find("vertex 1 1 0"));
    std::string e = error_of("cut.stl", cut);
    EXPECT_NE(e.find((dir / "cut.stl").string() + ":12:1: the file ends inside the facet that begins on line 9"), std::string::npos) << e;
    e = error_of("noend.stl", "solid x\n" + facet);
    EXPECT_NE(e.find("the file ends without endsolid: it is truncated"), std::string::npos) << e;
    e = error_of("empty.stl", "solid x\nendsolid x\n");
    EXPECT_NE(e.find("has no facet"), std::string::npos) << e;
    EXPECT_EQ(error_of("whole.stl", whole), "");
    EXPECT_EQ(geometry::read_stl(dir / "whole.stl").triangles.size(), 2u);
    // Through a scenario: exit code 2, the STL named with its line.
    std::ofstream(dir / "s.toml") << caged("[[wall]]\nname = \"cut\"\nkind = \"mesh\"\nfile = \"cut.stl\"\nmaterial = \"rock\"\n");
    EXPECT_EQ(test::run_cli("check " + (dir / "s.toml").string(), dir / "c.log"), 2);
    EXPECT_NE(test::read_file(dir / "c.log").find("cut.stl:12:1: the file ends inside the facet"), std::string::npos)
        << test::read_file(dir / "c.log");
}
