#include <gtest/gtest.h>

#include <fstream>

#include "talus/geometry/mesh.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace talus;

namespace {
const char* small = R"(
[simulation]
duration = "0.05 s"
threads = 1
[output]
dir = "out"
every = "0.01 s"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.5
restitution = 0.5
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "rock"
[[particle]]
position = [0, 0, 0.12]
radius = 0.1
material = "rock"
[[monitor]]
name = "ball"
target = { id = 0 }
)";
}  // namespace

TEST(Cli, VersionInfoAndCheck) {
    const auto dir = test::temp_dir("cli_info");
    EXPECT_EQ(test::run_cli("--version", dir / "v.log"), 0);
    EXPECT_NE(test::read_file(dir / "v.log").find("talus 0."), std::string::npos);
    EXPECT_EQ(test::run_cli("info", dir / "i.log"), 0);
    EXPECT_NE(test::read_file(dir / "i.log").find("OpenMP"), std::string::npos);
    std::ofstream(dir / "s.toml") << small;
    EXPECT_EQ(test::run_cli("check " + (dir / "s.toml").string(), dir / "c.log"), 0);
    EXPECT_NE(test::read_file(dir / "c.log").find("ok"), std::string::npos);
}

TEST(Cli, BadInputExitsTwoAndWritesNothing) {
    const auto dir = test::temp_dir("cli_bad");
    std::string bad = small;
    bad.replace(bad.find("radius = 0.1"), 12, "radius = -1");
    std::ofstream(dir / "bad.toml") << bad;
    EXPECT_EQ(test::run_cli("run " + (dir / "bad.toml").string(), dir / "r.log"), 2);
    const std::string log = test::read_file(dir / "r.log");
    EXPECT_NE(log.find("bad.toml:21:10: particle[0].radius: -1 is negative"), std::string::npos) << log;
    EXPECT_FALSE(fs::exists(dir / "out"));
    EXPECT_EQ(test::run_cli("check " + (dir / "bad.toml").string(), dir / "c.log"), 2);
}

TEST(Cli, RunWritesTheContractFiles) {
    const auto dir = test::temp_dir("cli_run");
    std::ofstream(dir / "s.toml") << small;
    ASSERT_EQ(test::run_cli("run --no-progress " + (dir / "s.toml").string(), dir / "r.log"), 0) << test::read_file(dir / "r.log");
    for (const char* f : {"frames.pvd", "frame_00000.vtp", "history.csv", "monitor_ball.csv", "summary.json", "walls.vtp", "scenario.toml"})
        EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
    const std::string history = test::read_file(dir / "out" / "history.csv");
    EXPECT_EQ(history.rfind("time,kinetic_energy,potential_energy,elastic_energy,friction_dissipated,damping_dissipated,mean_speed,max_speed", 0),
              0u);
    const std::string mon = test::read_file(dir / "out" / "monitor_ball.csv");
    EXPECT_EQ(mon.rfind("time,x,y,z,vx,vy,vz,speed,dx,dy,dz,wx,wy,wz,fx,fy,fz\n", 0), 0u);
    const Json summary = test::read_json(dir / "out" / "summary.json");
    for (const char* k : {"talus_version", "scenario", "method", "dimension", "particles", "steps", "dt", "simulated_time", "wall_seconds", "threads",
                          "particle_steps_per_second", "stopped_by"})
        EXPECT_TRUE(summary.contains(k)) << k;
    EXPECT_EQ(summary["particles"], 1);
    EXPECT_EQ(summary["stopped_by"], "duration");
    // A second run into the same, non-empty directory is refused.
    EXPECT_EQ(test::run_cli("run " + (dir / "s.toml").string(), dir / "r2.log"), 2);
    EXPECT_NE(test::read_file(dir / "r2.log").find("exists and is not empty"), std::string::npos);
    EXPECT_EQ(test::run_cli("run --overwrite --no-progress " + (dir / "s.toml").string(), dir / "r3.log"), 0);
}

TEST(Cli, NumericalBlowUpStopsWithExitCodeThree) {
    // Two soft spheres closing at 4 m/s, 0.24 m per step: the overlap exceeds a radius at once.
    const auto dir = test::temp_dir("cli_blowup");
    std::ofstream(dir / "b.toml") << R"(
[simulation]
duration = "1 s"
gravity = [0, 0, 0]
[output]
dir = "out"
[[material]]
name = "soft"
density = 2600
normal_stiffness = 100
[[particle]]
position = [0, 0, 0]
radius = 0.1
material = "soft"
velocity = [2, 0, 0]
[[particle]]
position = [0.3, 0, 0]
radius = 0.1
material = "soft"
velocity = [-2, 0, 0]
)";
    EXPECT_EQ(test::run_cli("run --no-progress " + (dir / "b.toml").string(), dir / "r.log"), 3);
    const std::string log = test::read_file(dir / "r.log");
    EXPECT_NE(log.find("more than the smaller radius"), std::string::npos) << log;
    EXPECT_EQ(test::read_json(dir / "out" / "summary.json")["stopped_by"], "failed");
}

TEST(Cli, TerrainDescribesAndExportsARaster) {
    const auto dir = test::temp_dir("cli_terrain");
    const fs::path dem = fs::path(TALUS_SOURCE_DIR) / "data" / "maunga_whau_10m.asc";
    ASSERT_EQ(test::run_cli("terrain " + dem.string() + " --stl " + (dir / "t.stl").string() + " --vtk " + (dir / "t.vtp").string(), dir / "log.txt"),
              0)
        << test::read_file(dir / "log.txt");
    const std::string log = test::read_file(dir / "log.txt");
    EXPECT_NE(log.find("87 x 61 cells of 10 x 10 m"), std::string::npos) << log;
    EXPECT_NE(log.find("10320 facets"), std::string::npos) << log;  // 2 x 86 x 60
    const auto mesh = geometry::read_stl(dir / "t.stl");
    EXPECT_EQ(mesh.triangles.size(), 10320u);
    EXPECT_EQ(mesh.vertices.size(), 87u * 61u);  // welded back to the grid's vertices
    EXPECT_NE(test::read_file(dir / "t.vtp").find("Name=\"elevation\""), std::string::npos);
    EXPECT_EQ(test::run_cli("terrain " + (dir / "missing.tif").string(), dir / "log2.txt"), 2);
}
