// The SPH engine behind the seam (method = "sph"): its scenario keys and their errors, a run's
// outputs (frames with pressure and density, forces.csv against the weight, summary.json), a
// resumed run bit for bit, and particles leaving the domain removed and counted.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "talus/core/error.hpp"
#include "talus/geometry/mesh.hpp"
#include "talus/sph/engine.hpp"
#include "talus/run/run.hpp"
#include "talus/scenario/scenario.hpp"
#include "test_support.hpp"

using namespace talus;
namespace fs = std::filesystem;

namespace {

// A 2D tank of water at rest: 0.1 m deep, 0.2 m wide, dx = 1 cm.
std::string tank(const std::string& extra = "", const std::string& material = "model = \"newtonian\"") {
    return R"([simulation]
method = "sph"
dimension = 2
duration = "0.3 s"

[sph]
dx = "0.01 m"

[output]
every = "0.1 s"
forces_every = "0.05 s"

[[material]]
name = "water"
density = "1000 kg/m3"
)" + material + R"(

[[wall]]
kind = "box"
min = [0, -1, 0]
max = [0.2, 1, 0.3]

[[body]]
material = "water"
region = { kind = "box", min = [0, 0, 0], max = [0.2, 0, 0.1] }
fill = { kind = "lattice" }
)" + extra;
}

std::string error_of(const std::string& toml) {
    try {
        scenario::parse_scenario_text(toml, "test.toml", fs::temp_directory_path());
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(SphScenario, KeysOfTheOtherEngineAreLocatedErrors) {
    struct Case {
        std::string toml, expected;
    };
    const std::string water = "model = \"newtonian\"";
    const Case cases[] = {
        {tank("", water + "\nfriction = 0.5"), "material[0].friction: is a DEM key, and this scenario's method is \"sph\""},
        {tank("", "model = \"drucker_prager\"\nfriction_angle = \"30 deg\"\nyoungs_modulus = \"1 MPa\"\nviscosity = \"1 Pa s\""),
         "material[0].viscosity: is not a key of model = \"drucker_prager\"; it takes cohesion, friction_angle"},
        {tank("", "viscosity = \"1 Pa s\""), "material[0].model: missing; an SPH material (method = \"sph\") needs its rheology"},
        {tank("\n[[bond]]\ngroups = [\"body0\", \"body0\"]\n"), "bond: [[bond]] is for the DEM engine, and this scenario's method is \"sph\""},
        {tank("", water + "\n[[wall]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]"), ""},  // parses; the build wants a domain
        {std::string(tank()).replace(tank().find("fill = { kind = \"lattice\" }"), 27, "fill = { kind = \"lattice\", radius = \"5 mm\" }"),
         "body[0].fill.radius: is a DEM key; an SPH body's particles are on the lattice at [sph] dx"},
        {std::string(tank()).replace(tank().find("dx = \"0.01 m\""), 13, "dx = \"1 cm/s\""), "sph.dx: \"1 cm/s\": unknown unit"},
        {tank("\n[[stop]]\nratio_below = 1e-3\n"), "stop[0].ratio_below: the unbalanced force ratio is the DEM's measure of equilibrium"},
    };
    for (const Case& c : cases) {
        const std::string e = error_of(c.toml);
        if (c.expected.empty())
            EXPECT_EQ(e, "") << c.toml;
        else
            EXPECT_NE(e.find(c.expected), std::string::npos) << e;
    }
    // The reverse: SPH keys in a DEM scenario.
    const std::string dem = R"([simulation]
duration = "1 s"
[sph]
dx = 0.1
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
model = "newtonian"
[[body]]
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [1, 1, 1] }
fill = { kind = "lattice", radius = 0.1 }
)";
    const std::string e = error_of(dem);
    EXPECT_NE(e.find("sph: [sph] is for method = \"sph\""), std::string::npos) << e;
    EXPECT_NE(e.find("material[0].model: is an SPH key, and this scenario's method is \"dem\""), std::string::npos) << e;
}

TEST(SphScenario, BuildErrorsSayWhatIsMissing) {
    const auto dir = test::temp_dir("sph_build_errors");
    std::ofstream(dir / "plane.toml") << tank("[[wall]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\n");
    EXPECT_EQ(test::run_cli(fmt::format("run {} --out {}", (dir / "plane.toml").string(), (dir / "out").string()), dir / "log.txt"), 2);
    EXPECT_NE(test::read_file(dir / "log.txt").find("wall[1].kind: a plane wall is infinite, and SPH makes it of particles: expected [sph] domain_min"),
              std::string::npos)
        << test::read_file(dir / "log.txt");
    EXPECT_FALSE(fs::exists(dir / "out"));
    std::ofstream(dir / "fields.toml") << std::string(tank()).replace(tank().find("[output]\n"), 9, "[output]\nfields = [\"angular_velocity\"]\n");
    EXPECT_EQ(test::run_cli(fmt::format("run {} --out {}", (dir / "fields.toml").string(), (dir / "out").string()), dir / "log2.txt"), 2);
    EXPECT_NE(test::read_file(dir / "log2.txt").find("output.fields: \"angular_velocity\" is a DEM field"), std::string::npos)
        << test::read_file(dir / "log2.txt");
}

TEST(SphRun, TankAtRestCarriesItsWeightOnTheGroundAndWritesItsFields) {
    const auto dir = test::temp_dir("sph_tank");
    std::ofstream(dir / "tank.toml") << tank();
    ASSERT_EQ(test::run_cli(fmt::format("run {} --out {} --threads 2", (dir / "tank.toml").string(), (dir / "out").string()), dir / "log.txt"), 0)
        << test::read_file(dir / "log.txt");
    const fs::path out = dir / "out";
    // 200 particles of 0.1 kg (1000 kg/m3 x 1 cm x 1 cm x 1 m; the hydrostatic start adds the
    // compression's p / c0^2, under 0.1 %): the floor carries 19.62 N. Each forces.csv row is the
    // mean over its interval, so at rest it is the weight; the momentum balance agrees.
    const double weight = 200 * 0.1 * 9.81;
    const auto rows = test::csv_numbers(out / "forces.csv");
    ASSERT_GE(rows.size(), 6u);
    for (std::size_t r = 1; r < rows.size(); ++r) {
        EXPECT_NEAR(rows[r][3], -weight, 0.01 * weight) << "row " << r;  // fz on the ground: down
        EXPECT_NEAR(rows[r][1], 0, 1e-3 * weight) << "row " << r;
        EXPECT_NEAR(rows[r][6], rows[r][3], 0.01 * weight) << "row " << r;
    }
    const Json summary = test::read_json(out / "summary.json");
    EXPECT_EQ(summary["method"], "sph");
    EXPECT_EQ(summary["particles"], 200);
    EXPECT_EQ(summary["sph"]["boundary_layers"], 3);
    EXPECT_NEAR(summary["sph"]["sound_speed"].get<double>(), 10 * std::sqrt(2 * 9.81 * 0.1), 1e-9);  // "auto": 10 x the free-fall speed over 0.1 m
    EXPECT_NEAR(summary["walls"][0]["force_N"][2].get<double>(), -weight, 0.02 * weight);
    EXPECT_LT(summary["energy_J"]["kinetic"].get<double>(), 1e-4);
    const std::string frame = test::read_file(out / "frame_00003.vtp");
    for (const char* name : {"Name=\"pressure\"", "Name=\"density\"", "Name=\"velocity\""}) EXPECT_NE(frame.find(name), std::string::npos) << name;
    EXPECT_EQ(frame.find("Name=\"stress\""), std::string::npos);  // inviscid water has none
    const std::string resolved = test::read_file(out / "scenario.resolved.toml");
    EXPECT_NE(resolved.find("sound_speed = "), std::string::npos);
    EXPECT_EQ(scenario::parse_scenario_text(resolved, "resolved.toml", out).sph.boundary_layers, 3);  // it runs as it is
}

TEST(SphRun, SoilFramesCarryStressAndAResumedRunIsBitIdentical) {
    const auto dir = test::temp_dir("sph_resume");
    const std::string soil =
        "model = \"drucker_prager\"\nfriction_angle = \"30 deg\"\ncohesion = \"100 Pa\"\nyoungs_modulus = \"2 MPa\"\npoisson_ratio = 0.3";
    std::string toml = tank("[checkpoint]\nevery = \"0.1 s\"\n", soil);
    toml.replace(toml.find("max = [0.2, 0, 0.1]"), 19, "max = [0.1, 0, 0.1]");  // a column against the left wall: it slumps
    std::ofstream(dir / "soil.toml") << toml;
    const std::string run = fmt::format("run {} --threads 2 --out ", (dir / "soil.toml").string());
    ASSERT_EQ(test::run_cli(run + (dir / "whole").string(), dir / "whole.txt"), 0) << test::read_file(dir / "whole.txt");
    ASSERT_EQ(test::run_cli(run + (dir / "split").string() + " --stop-at 0.15", dir / "a.txt"), 0) << test::read_file(dir / "a.txt");
    ASSERT_EQ(test::run_cli(fmt::format("run --resume {}", (dir / "split").string()), dir / "b.txt"), 0) << test::read_file(dir / "b.txt");
    const Json whole = test::read_json(dir / "whole" / "summary.json"), split = test::read_json(dir / "split" / "summary.json");
    EXPECT_EQ(whole["state_checksum"], split["state_checksum"]);
    EXPECT_EQ(test::read_file(dir / "whole" / "forces.csv"), test::read_file(dir / "split" / "forces.csv"));
    EXPECT_EQ(test::read_file(dir / "whole" / "history.csv"), test::read_file(dir / "split" / "history.csv"));
    const std::string frame = test::read_file(dir / "whole" / "frame_00003.vtp");
    EXPECT_NE(frame.find("Name=\"stress\" NumberOfComponents=\"6\""), std::string::npos);
    EXPECT_NE(frame.find("Name=\"plastic_strain\""), std::string::npos);
    const std::string final_particles = test::read_file(dir / "whole" / "final_particles.csv");
    EXPECT_EQ(final_particles.substr(0, final_particles.find('\n')),
              "id,x,y,z,vx,vy,vz,radius,group,x0,y0,z0,mass,fixed,pressure,density,stress_xx,stress_yy,stress_zz,stress_xy,stress_yz,stress_xz,"
              "plastic_strain");
    EXPECT_GT(whole["energy_J"]["kinetic"].get<double>() + 1, 1.0);  // it ran
}

TEST(SphRun, ParticlesLeavingTheDomainAreRemovedAndCounted) {
    const auto dir = test::temp_dir("sph_domain");
    // Water thrown along a floor at 2 m/s runs out of the domain's end, at x = 0.4 m, by 0.5 s.
    std::string toml = R"([simulation]
method = "sph"
dimension = 2
duration = "0.5 s"

[sph]
dx = "0.01 m"
domain_min = [-0.05, 0, -0.2]
domain_max = [0.4, 0, 0.4]

[output]
every = "0.25 s"

[[material]]
name = "water"
density = 1000
model = "newtonian"

[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]

[[body]]
material = "water"
region = { kind = "box", min = [0, 0, 0], max = [0.1, 0, 0.1] }
fill = { kind = "lattice" }
velocity = [2, 0, 0]
)";
    std::ofstream(dir / "off.toml") << toml;
    ASSERT_EQ(test::run_cli(fmt::format("run {} --out {}", (dir / "off.toml").string(), (dir / "out").string()), dir / "log.txt"), 0)
        << test::read_file(dir / "log.txt");
    const Json s = test::read_json(dir / "out" / "summary.json");
    const long long removed = s["sph"]["removed_out_of_domain"].get<long long>();
    EXPECT_GT(removed, 0);
    EXPECT_EQ(s["particles"].get<long long>() + removed, 100);
}

TEST(SphRun, SitesOnABoundaryAreDroppedAndCountedPerBody) {
    const auto dir = test::temp_dir("sph_dropped");
    // The body's box runs two spacings past the tank's right wall: those 2 x 10 sites are the
    // wall's own first layers, and are dropped; the run goes on with the 200 inside.
    std::string toml = tank();
    toml.replace(toml.find("max = [0.2, 0, 0.1]"), 19, "max = [0.22, 0, 0.1]");
    std::ofstream(dir / "tank.toml") << toml;
    ASSERT_EQ(test::run_cli(fmt::format("run {} --out {}", (dir / "tank.toml").string(), (dir / "out").string()), dir / "log.txt"), 0)
        << test::read_file(dir / "log.txt");
    const Json s = test::read_json(dir / "out" / "summary.json");
    EXPECT_EQ(s["bodies"][0]["removed"], 20);
    EXPECT_EQ(s["bodies"][0]["particles"], 200);
    EXPECT_EQ(s["particles"], 200);
    EXPECT_LT(s["energy_J"]["kinetic"].get<double>(), 1e-3);
}

namespace {

// Two triangles of the quad a b c d (counter-clockwise seen from the side its normal points to).
void quad(geometry::TriangleMesh& m, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    const int k = static_cast<int>(m.vertices.size());
    for (const Vec3& v : {a, b, c, d}) m.vertices.push_back(v);
    m.triangles.push_back({k, k + 1, k + 2});
    m.triangles.push_back({k, k + 2, k + 3});
}

// The faces of the box [lo, hi], their normals outward (inward = false) or into it.
geometry::TriangleMesh box_mesh(const Vec3& lo, const Vec3& hi, bool inward, bool top = true) {
    geometry::TriangleMesh m;
    const Vec3 p[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                       {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
    // Outward-facing quads; reversed for inward.
    const int faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {1, 2, 6, 5}, {3, 0, 4, 7}};
    for (int f = 0; f < 6; ++f) {
        if (!top && f == 1) continue;
        const auto& q = faces[f];
        if (inward)
            quad(m, p[q[3]], p[q[2]], p[q[1]], p[q[0]]);
        else
            quad(m, p[q[0]], p[q[1]], p[q[2]], p[q[3]]);
    }
    return m;
}

}  // namespace

TEST(SphRun, MeshWallsAreTheSitesBehindTheirFaces) {
    const auto dir = test::temp_dir("sph_mesh_sites");
    // A closed cube, normals outward: its particles fill it to three spacings (936 of the 1000
    // sites of a 10 cm cube at 1 cm; the 4 x 4 x 4 core is deeper than that).
    geometry::write_stl(dir / "cube.stl", box_mesh({0.3, 0.3, 0}, {0.4, 0.4, 0.1}, false));
    std::string toml = R"([simulation]
method = "sph"
duration = "0.01 s"
[sph]
dx = "0.01 m"
[output]
every = "0.01 s"
[[material]]
name = "water"
density = "1000 kg/m3"
model = "newtonian"
[[wall]]
kind = "mesh"
file = "cube.stl"
[[body]]
material = "water"
region = { kind = "box", min = [0, 0, 0], max = [0.1, 0.1, 0.1] }
fill = { kind = "lattice" }
)";
    std::ofstream(dir / "cube.toml") << toml;
    const auto sc = scenario::parse_scenario_file(dir / "cube.toml");
    auto engine = run::build_engine(sc, 1);
    const auto& solver = dynamic_cast<const sph::Engine&>(*engine).solver();
    ASSERT_EQ(solver.fluid_count(), 1000u);
    ASSERT_EQ(solver.position.size(), 2000u - 64u);
    for (std::size_t i = solver.fluid_count(); i < solver.position.size(); ++i) {
        const Vec3 x = solver.position[i];
        EXPECT_TRUE(x.x > 0.3 && x.x < 0.4 && x.y > 0.3 && x.y < 0.4 && x.z > 0 && x.z < 0.1) << x.x << " " << x.y << " " << x.z;
    }
}

TEST(SphRun, WaterInAnOpenMeshTankRestsOnItsFloor) {
    const auto dir = test::temp_dir("sph_mesh_tank");
    // tank()'s water in an STL tank without a lid (normals inward), in 2D; the floor carries the
    // weight as the box wall's does (same tolerance).
    geometry::write_stl(dir / "tank.stl", box_mesh({0, -1, 0}, {0.2, 1, 0.3}, true, false));
    std::string toml = tank();
    toml.replace(toml.find("kind = \"box\""), 12, "kind = \"mesh\"\nfile = \"tank.stl\"");
    std::ofstream(dir / "tank.toml") << toml;
    ASSERT_EQ(test::run_cli(fmt::format("run {} --out {}", (dir / "tank.toml").string(), (dir / "out").string()), dir / "log.txt"), 0)
        << test::read_file(dir / "log.txt");
    const double weight = 200 * 0.1 * 9.81;
    const auto rows = test::csv_numbers(dir / "out" / "forces.csv");
    ASSERT_GE(rows.size(), 6u);
    for (std::size_t r = 1; r < rows.size(); ++r) EXPECT_NEAR(rows[r][3], -weight, 0.01 * weight) << "row " << r;
    const Json s = test::read_json(dir / "out" / "summary.json");
    EXPECT_EQ(s["particles"], 200);
    EXPECT_LT(s["energy_J"]["kinetic"].get<double>(), 1e-4);
    // Three layers under the floor (20 columns) and beside each wall (30 rows, to its top at
    // 0.3 m), none over the open top; the two bottom corners round at radius 3 dx (8 sites in
    // each quarter-disk), and so do the walls' open top edges, on their outer side.
    EXPECT_EQ(s["sph"]["boundary_particles"].get<int>(), 3 * 20 + 2 * 3 * 30 + 2 * 8 + 2 * 8);
    EXPECT_EQ(test::read_file(dir / "out" / "walls.vtp").find("NumberOfPolys=\"0\""), std::string::npos);  // the mesh is drawn
}

TEST(SphRun, DynamicBoundaryParticlesHoldAColumnAndRefuseDruckerPrager) {
    const auto dir = test::temp_dir("sph_dbc");
    std::string toml = tank();
    toml.replace(toml.find("dx = \"0.01 m\""), 13, "dx = \"0.01 m\"\nboundary_model = \"dynamic\"\nboundary_layers = 1\ngradient_correction = false");
    std::ofstream(dir / "tank.toml") << toml;
    ASSERT_EQ(test::run_cli(fmt::format("run {} --out {}", (dir / "tank.toml").string(), (dir / "out").string()), dir / "log.txt"), 0)
        << test::read_file(dir / "log.txt");
    // One layer of DBC particles keeps the water in (none lost) and carries its weight; the
    // dynamic wall pushes by compression, so the force oscillates about the weight (5 %).
    const Json s = test::read_json(dir / "out" / "summary.json");
    EXPECT_EQ(s["particles"], 200);
    EXPECT_EQ(s["sph"]["boundary_model"], "dynamic");
    EXPECT_EQ(s["sph"]["gradient_correction"], false);
    const double weight = 200 * 0.1 * 9.81;
    const auto rows = test::csv_numbers(dir / "out" / "forces.csv");
    ASSERT_GE(rows.size(), 6u);
    EXPECT_NEAR(rows.back()[3], -weight, 0.05 * weight);
    std::string soil = tank("", "model = \"drucker_prager\"\nfriction_angle = \"30 deg\"\nyoungs_modulus = \"1 MPa\"");
    soil.replace(soil.find("dx = \"0.01 m\""), 13, "dx = \"0.01 m\"\nboundary_model = \"dynamic\"");
    std::ofstream(dir / "soil.toml") << soil;
    try {
        run::build_engine(scenario::parse_scenario_file(dir / "soil.toml"), 1);
        ADD_FAILURE() << "a DP material on dynamic boundaries was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("sph.boundary_model: dynamic boundary particles carry a pressure only"), std::string::npos) << e.what();
    }
}

TEST(SphRun, APeriodicXCarriesAFlowAroundAndKeepsEveryParticle) {
    const auto dir = test::temp_dir("sph_periodic");
    // tank()'s water, 0.2 m long, moving at 1 m/s along a free-slip floor that is periodic over
    // the same 0.2 m: after 0.3 s it has gone round 1.5 times, every particle inside the range,
    // none removed, its momentum kept (free slip, no wall across x).
    std::string toml = R"([simulation]
method = "sph"
dimension = 2
duration = "0.3 s"
[sph]
dx = "0.01 m"
boundary = "free_slip"
periodic_x_min = "0 m"
periodic_x_max = "0.2 m"
domain_min = [0, 0, -0.1]
domain_max = [0.2, 0, 0.4]
[output]
every = "0.1 s"
[[material]]
name = "water"
density = "1000 kg/m3"
model = "newtonian"
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
[[body]]
material = "water"
region = { kind = "box", min = [0, 0, 0], max = [0.2, 0, 0.1] }
fill = { kind = "lattice" }
velocity = [1, 0, 0]
)";
    std::ofstream(dir / "p.toml") << toml;
    ASSERT_EQ(test::run_cli(fmt::format("run {} --out {}", (dir / "p.toml").string(), (dir / "out").string()), dir / "log.txt"), 0)
        << test::read_file(dir / "log.txt");
    const Json s = test::read_json(dir / "out" / "summary.json");
    EXPECT_EQ(s["particles"], 200);
    EXPECT_EQ(s["sph"]["removed_out_of_domain"], 0);
    const auto rows = test::csv_numbers(dir / "out" / "final_particles.csv", 5);  // id, x, y, z, vx
    EXPECT_EQ(rows.size(), 200u);
    double vx = 0;
    for (const auto& r : rows) {
        EXPECT_GE(r[1], 0.0);
        EXPECT_LT(r[1], 0.2);
        vx += r[4] / 200;
    }
    EXPECT_NEAR(vx, 1.0, 0.02);  // artificial viscosity and the floor take a little
    // A periodic range too short for the kernel, and a body outside the range, are located errors.
    std::string shorter = toml;
    shorter.replace(shorter.find("periodic_x_max = \"0.2 m\""), 24, "periodic_x_max = \"0.05 m\"");
    std::ofstream(dir / "short.toml") << shorter;
    try {
        run::build_engine(scenario::parse_scenario_file(dir / "short.toml"), 1);
        ADD_FAILURE() << "a periodic length under three supports was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("sph.periodic_x_max: the periodic length 0.05 m is under three kernel supports"), std::string::npos) << e.what();
    }
}

TEST(SphRun, DeviceCudaIsRefusedWhereItCannotRun) {
    // --device cuda: a DEM scenario is refused (its device step is not built), and so is an SPH
    // one in a build without CUDA (in a CUDA build without a GPU: test_cuda_backend.cpp). Exit
    // code 2 before anything is written.
    const auto dir = test::temp_dir("sph_device_refused");
    std::ofstream(dir / "tank.toml") << tank();
    ASSERT_EQ(test::run_cli(fmt::format("run --device cuda --out {}", (dir / "dem").string()), dir / "dem.log"), 2) << test::read_file(dir / "dem.log");
    EXPECT_NE(test::read_file(dir / "dem.log").find("error: --device: cuda: the DEM step runs on the CPU only"), std::string::npos) << test::read_file(dir / "dem.log");
    EXPECT_FALSE(fs::exists(dir / "dem"));
#ifndef TALUS_HAVE_CUDA
    ASSERT_EQ(test::run_cli(fmt::format("run {} --device cuda --out {}", (dir / "tank.toml").string(), (dir / "sph").string()), dir / "sph.log"), 2);
    EXPECT_NE(test::read_file(dir / "sph.log").find("error: --device: cuda: this build has no CUDA backend"), std::string::npos) << test::read_file(dir / "sph.log");
    EXPECT_FALSE(fs::exists(dir / "sph"));
#endif
    EXPECT_EQ(test::run_cli(fmt::format("run {} --device gpu --out {}", (dir / "tank.toml").string(), (dir / "typo").string()), dir / "typo.log"), 2)
        << test::read_file(dir / "typo.log");
    ASSERT_EQ(test::run_cli(fmt::format("run {} --device cpu --out {}", (dir / "tank.toml").string(), (dir / "cpu").string()), dir / "cpu.log"), 0)
        << test::read_file(dir / "cpu.log");
    EXPECT_EQ(test::read_json(dir / "cpu" / "summary.json")["sph"]["device"], "cpu");
}
