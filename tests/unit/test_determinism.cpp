#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "test_support.hpp"

using namespace talus;
namespace fs = std::filesystem;

namespace {
const char* pile = R"(
[simulation]
duration = "0.3 s"
dt_safety = 0.3
seed = 7
[output]
dir = "out"
every = "0.05 s"
[checkpoint]
every = "0.1 s"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 2e5
friction = 0.5
restitution = 0.4
rolling_friction = 0.05
[[wall]]
kind = "box"
min = [0, 0, 0]
max = [0.3, 0.3, 1]
material = "rock"
[[body]]
material = "rock"
region = { kind = "box", min = [0, 0, 0.05], max = [0.3, 0.3, 0.4] }
fill = { kind = "random", radius_min = 0.01, radius_max = 0.015, porosity = 0.7 }
)";

std::string checksum(const fs::path& summary) { return test::read_json(summary).value("state_checksum", ""); }
}  // namespace

TEST(Determinism, SameThreadsSameBits) {
    const auto dir = test::temp_dir("det");
    std::ofstream(dir / "p.toml") << pile;
    const std::string p = (dir / "p.toml").string();
    ASSERT_EQ(test::run_cli("run --no-progress --threads 2 --out " + (dir / "a").string() + " " + p, dir / "a.log"), 0);
    ASSERT_EQ(test::run_cli("run --no-progress --threads 2 --out " + (dir / "b").string() + " " + p, dir / "b.log"), 0);
    EXPECT_EQ(checksum(dir / "a" / "summary.json"), checksum(dir / "b" / "summary.json"));
    EXPECT_FALSE(checksum(dir / "a" / "summary.json").empty());
}

TEST(Determinism, ResumeFromCheckpointIsBitIdentical) {
    const auto dir = test::temp_dir("resume");
    std::ofstream(dir / "p.toml") << pile;
    const std::string p = (dir / "p.toml").string();
    for (int threads : {1, 2}) {
        const std::string t = std::to_string(threads);
        const fs::path full = dir / ("full" + t), part = dir / ("part" + t);
        ASSERT_EQ(test::run_cli("run --no-progress --threads " + t + " --out " + full.string() + " " + p, dir / "f.log"), 0);
        ASSERT_EQ(test::run_cli("run --no-progress --threads " + t + " --stop-at 0.13 --out " + part.string() + " " + p, dir / "p.log"), 0)
            << test::read_file(dir / "p.log");
        EXPECT_EQ(test::read_json(part / "summary.json")["stopped_by"], "interrupted");
        ASSERT_EQ(test::run_cli("run --no-progress --threads " + t + " --resume " + part.string(), dir / "r.log"), 0)
            << test::read_file(dir / "r.log");
        EXPECT_EQ(checksum(full / "summary.json"), checksum(part / "summary.json")) << "threads " << threads;
        // The resumed history has the same rows as the uninterrupted one.
        EXPECT_EQ(test::read_file(full / "history.csv"), test::read_file(part / "history.csv"));
    }
    // Resuming with another thread count is refused with a clear message; without --threads
    // the run goes on with the checkpoint's (not the machine's, or the scenario's).
    EXPECT_EQ(test::run_cli("run --no-progress --threads 1 --resume " + (dir / "part2").string(), dir / "x.log"), 2);
    EXPECT_NE(test::read_file(dir / "x.log").find("written with 2 threads"), std::string::npos);
    const fs::path again = dir / "again";
    ASSERT_EQ(test::run_cli("run --no-progress --threads 1 --stop-at 0.13 --out " + again.string() + " " + p, dir / "a.log"), 0);
    ASSERT_EQ(test::run_cli("run --no-progress --resume " + again.string(), dir / "b.log"), 0) << test::read_file(dir / "b.log");
    EXPECT_EQ(checksum(dir / "full1" / "summary.json"), checksum(again / "summary.json"));
}

TEST(Determinism, BondedPileResumesBitIdentically) {
    // The pile with weak bonds (gap 5 mm) that break as it lands: bond states, broken counts
    // and the bond list's renumbering at reorders all go through the checkpoint.
    const auto dir = test::temp_dir("resume_bonds");
    std::ofstream(dir / "p.toml") << pile << R"(
[[bond]]
groups = ["body0"]
gap = "5 mm"
normal_stiffness = "1e8 Pa/m"
shear_stiffness = "5e7 Pa/m"
tensile_strength = "30 kPa"
shear_strength = "30 kPa"
)";
    const std::string p = (dir / "p.toml").string();
    const fs::path full = dir / "full", part = dir / "part";
    ASSERT_EQ(test::run_cli("run --no-progress --threads 2 --out " + full.string() + " " + p, dir / "f.log"), 0) << test::read_file(dir / "f.log");
    ASSERT_EQ(test::run_cli("run --no-progress --threads 2 --stop-at 0.13 --out " + part.string() + " " + p, dir / "p.log"), 0);
    ASSERT_EQ(test::run_cli("run --no-progress --threads 2 --resume " + part.string(), dir / "r.log"), 0) << test::read_file(dir / "r.log");
    EXPECT_EQ(checksum(full / "summary.json"), checksum(part / "summary.json"));
    const std::string history = test::read_file(full / "history.csv");
    EXPECT_EQ(history, test::read_file(part / "history.csv"));
    EXPECT_NE(history.find("bonds_broken_tension"), std::string::npos);
    const Json bonds = test::read_json(full / "summary.json")["bonds"];
    const int made = bonds["made"], broken = bonds["broken_tension"].get<int>() + bonds["broken_shear"].get<int>();
    EXPECT_GT(made, 50);
    EXPECT_GT(broken, 0);
    EXPECT_LT(broken, made);
    // Bonds, intact and broken, as lines in a series beside the frames.
    EXPECT_TRUE(fs::exists(full / "bonds.pvd"));
    EXPECT_NE(test::read_file(full / "bonds_00000.vtp").find("NumberOfLines=\"" + std::to_string(made) + "\""), std::string::npos);
}

TEST(Determinism, StateSavedThenLoadedSavesTheSameBytes) {
    // The state is written field by field (no struct padding, whose bytes are whatever the memory
    // held): saving, loading into a fresh solver and saving again gives the same bytes.
    auto a = test::build(pile, 2);
    test::run_for(a.solver, 0.05);
    std::ostringstream first(std::ios::binary);
    a.solver.save_state(first);
    auto b = test::build(pile, 2);
    std::istringstream in(first.str(), std::ios::binary);
    b.solver.load_state(in);
    std::ostringstream second(std::ios::binary);
    b.solver.save_state(second);
    EXPECT_EQ(first.str().size(), second.str().size());
    EXPECT_TRUE(first.str() == second.str());
    // And the loaded solver steps on as the original does.
    a.solver.step();
    b.solver.step();
    ASSERT_EQ(a.solver.particles.size(), b.solver.particles.size());
    for (std::size_t i = 0; i < a.solver.particles.size(); ++i) {
        EXPECT_EQ(a.solver.particles.position[i].x, b.solver.particles.position[i].x);
        EXPECT_EQ(a.solver.particles.velocity[i].z, b.solver.particles.velocity[i].z);
    }
}
