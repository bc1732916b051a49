// talus calibrate: a 2 x 2 grid over a sphere sliding down a 30 deg plane (friction and
// duration), scored by its runout; resumed after a point's result is lost (only that point
// runs again); the same results.csv under mpirun -np 2; bad grids refused before any run.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "talus/calibrate/grid.hpp"
#include "test_support.hpp"

using namespace talus;
namespace fs = std::filesystem;

namespace {

const char* scenario_text = R"(
[simulation]
duration = "0.5 s"
dt_safety = 0.2
[output]
every = "0.5 s"
history_every = "0.05 s"
frames = false
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e7
friction = 0.1
normal_damping = 0.7
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0.5, 0, 0.8660254037844386]
material = "rock"
[[particle]]
position = [0.04995, 0, 0.08651766]
radius = 0.1
material = "rock"
group = "ball"
)";

const char* grid_text = R"(
[[parameter]]
key = "material.rock.friction"
values = [0.05, 0.1]

[[parameter]]
key = "simulation.duration"
range = [0.4, 0.6, 0.2]

[[objective]]
metric = "max_horizontal_travel"
target = "0.4 m"
)";

fs::path setup(const std::string& name, const std::string& grid = grid_text) {
    const auto dir = test::temp_dir(name);
    std::ofstream(dir / "scenario.toml") << scenario_text;
    std::ofstream(dir / "grid.toml") << grid;
    return dir;
}

std::string calibrate_args(const fs::path& dir, const std::string& out) {
    return fmt::format("calibrate {} --grid {} --out {} --no-plots", (dir / "scenario.toml").string(), (dir / "grid.toml").string(), (dir / out).string());
}

std::vector<std::vector<std::string>> csv_rows(const fs::path& file) {
    std::vector<std::vector<std::string>> rows;
    std::ifstream in(file);
    for (std::string line; std::getline(in, line);) {
        std::vector<std::string> row;
        std::stringstream ss(line);
        for (std::string f; std::getline(ss, f, ',');) row.push_back(f);
        rows.push_back(row);
    }
    return rows;
}

}  // namespace

TEST(Calibrate, GridRunsEveryPointAndRanksThem) {
    const auto dir = setup("calibrate_grid");
    ASSERT_EQ(test::run_cli(calibrate_args(dir, "out") + " --jobs 2", dir / "log.txt"), 0) << test::read_file(dir / "log.txt");
    const auto rows = csv_rows(dir / "out" / "results.csv");
    ASSERT_EQ(rows.size(), 5u) << test::read_file(dir / "out" / "results.csv");
    EXPECT_EQ(rows[0][0], "point");
    EXPECT_EQ(rows[0][1], "material.rock.friction");
    EXPECT_EQ(rows[0][2], "simulation.duration");
    EXPECT_EQ(rows[0][3], "status");
    EXPECT_EQ(rows[0][4], "score");
    const auto travel_col = static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), "max_horizontal_travel") - rows[0].begin());
    ASSERT_LT(travel_col, rows[0].size());
    // The last parameter varies fastest: (0.05, 0.4), (0.05, 0.6), (0.1, 0.4), (0.1, 0.6).
    EXPECT_EQ(rows[1][1], "0.05");
    EXPECT_EQ(rows[2][2], "0.6");
    double travel[4];
    for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(rows[static_cast<std::size_t>(k) + 1][3], "done");
        travel[k] = std::stod(rows[static_cast<std::size_t>(k) + 1][travel_col]);
    }
    // Coulomb sliding (a = g (sin 30 - mu cos 30) while it slips; it rolls only later): farther
    // with less friction and more time.
    EXPECT_GT(travel[0], travel[2]);
    EXPECT_GT(travel[1], travel[3]);
    EXPECT_GT(travel[1], travel[0]);
    // The score is |travel - 0.4| / 0.4; best.toml is the least score's scenario.
    int best = 0;
    for (int k = 1; k < 4; ++k)
        if (std::fabs(travel[k] - 0.4) < std::fabs(travel[best] - 0.4)) best = k;
    EXPECT_NEAR(std::stod(rows[static_cast<std::size_t>(best) + 1][4]), std::fabs(travel[best] - 0.4) / 0.4, 1e-6);
    const std::string best_toml = test::read_file(dir / "out" / "best.toml");
    EXPECT_NE(best_toml.find(fmt::format("# talus calibrate: point {} of 4", best)), std::string::npos) << best_toml;
    // The point's scenario is a scenario: it parses, with the point's values.
    const auto sc = test::parse(best_toml, dir);
    EXPECT_DOUBLE_EQ(sc.materials[0].friction, best < 2 ? 0.05 : 0.1);
}

TEST(Calibrate, ResumeRunsOnlyUnfinishedPoints) {
    const auto dir = setup("calibrate_resume");
    ASSERT_EQ(test::run_cli(calibrate_args(dir, "out"), dir / "log1.txt"), 0) << test::read_file(dir / "log1.txt");
    const std::string first = test::read_file(dir / "out" / "results.csv");
    const auto kept = fs::last_write_time(dir / "out" / "point_0000" / "metrics.json");
    fs::remove(dir / "out" / "point_0002" / "metrics.json");  // as if the session died in it
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_EQ(test::run_cli(calibrate_args(dir, "out"), dir / "log2.txt"), 0) << test::read_file(dir / "log2.txt");
    EXPECT_NE(test::read_file(dir / "log2.txt").find("4 done (1 this time)"), std::string::npos) << test::read_file(dir / "log2.txt");
    EXPECT_EQ(fs::last_write_time(dir / "out" / "point_0000" / "metrics.json"), kept);
    EXPECT_EQ(test::read_file(dir / "out" / "results.csv"), first);  // runs are deterministic
    // A changed grid is another calibration: refused, nothing touched.
    std::ofstream(dir / "grid.toml", std::ios::app) << "\n[[objective]]\nmetric = \"runout\"\ntarget = \"1 m\"\n";
    EXPECT_EQ(test::run_cli(calibrate_args(dir, "out"), dir / "log3.txt"), 2);
    EXPECT_NE(test::read_file(dir / "log3.txt").find("holds a calibration of another scenario, grid or thread count"), std::string::npos)
        << test::read_file(dir / "log3.txt");
    EXPECT_EQ(test::read_file(dir / "out" / "results.csv"), first);
}

TEST(Calibrate, MpiRanksGiveTheLocalResults) {
    if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "no mpirun (openmpi-bin)";
    const auto dir = setup("calibrate_mpi");
    ASSERT_EQ(test::run_cli(calibrate_args(dir, "local"), dir / "local.txt"), 0) << test::read_file(dir / "local.txt");
    // As CI runs it: as root, in a container (no cross-memory attach between ranks there). Open MPI
    // never frees what MPI_Init allocates in its plug-ins, so the sanitizer build's leak check is off
    // for the ranks; the local calibration above runs the same code with it on.
    const std::string cmd = fmt::format("ASAN_OPTIONS=\"$ASAN_OPTIONS:detect_leaks=0\" OMPI_MCA_btl_vader_single_copy_mechanism=none mpirun --allow-run-as-root --oversubscribe -np 2 {} {} > {} 2>&1", TALUS_EXE, calibrate_args(dir, "mpi"),
                                        (dir / "mpi.txt").string());
    ASSERT_EQ(std::system(cmd.c_str()), 0) << test::read_file(dir / "mpi.txt");
    EXPECT_EQ(test::read_file(dir / "mpi" / "results.csv"), test::read_file(dir / "local" / "results.csv"));
    EXPECT_NE(test::read_file(dir / "mpi.txt").find("4 points, 4 done"), std::string::npos) << test::read_file(dir / "mpi.txt");
}

TEST(Calibrate, BadGridsAreRefusedBeforeAnyRun) {
    struct Case {
        const char* grid;
        const char* expected;
    };
    const Case cases[] = {
        {"[[parameter]]\nkey = \"material.granite.friction\"\nvalues = [0.1]\n",
         "grid.toml:3: parameter[0].key: \"material.granite.friction\": no [[material]] is named \"granite\"; the scenario's: rock"},
        {"[[parameter]]\nkey = \"material.rock.friction\"\nrange = [0.3, 0.1, 0.1]\n", "grid.toml:3:9: parameter[0].range: [0.3, 0.1, 0.1] is empty"},
        {"[[parameter]]\nkey = \"material.rock.friction\"\nvalues = [0.1, -0.5]\n",
         "grid.toml:3: point 1 (material.rock.friction = -0.5): the scenario refuses it: material[0].friction"},
        {"[[parameter]]\nkey = \"material.rock.frction\"\nvalues = [0.1]\n", "did you mean \"friction\""},
        {"[[parameter]]\nkey = \"material.rock.friction\"\nvalues = []\n", "parameter[0].values: is empty"},
        {"[[parameter]]\nkey = \"material.rock.friction\"\nvalues = [0.1]\n[[objective]]\nmetric = \"nse\"\nobserved = \"missing.tif\"\n",
         "objective[0].observed: \"missing.tif\" does not exist"},
        {"[[parameter]]\nkey = \"material.rock.friction\"\nvalues = [0.1]\n[[objective]]\nmetric = \"speed\"\n", "\"speed\" is not a metric"},
        {"[[parameter]]\nkey = \"material.rock.friction\"\nvalues = [0.1]\n[[objective]]\nmetric = \"runout\"\n", "objective[0].target: missing"},
        {"[[parameter]]\nkey = \"material\"\nvalues = [0.1]\n", "parameter[0].key: \"material\": \"material\" is a list, not a value"},
        {"[[parametr]]\nkey = \"material.rock.friction\"\n", "grid.parametr: unknown key"},
    };
    int n = 0;
    for (const Case& c : cases) {
        const auto dir = setup(fmt::format("calibrate_bad{}", n++), c.grid);
        EXPECT_EQ(test::run_cli(calibrate_args(dir, "out"), dir / "log.txt"), 2) << c.grid << test::read_file(dir / "log.txt");
        EXPECT_NE(test::read_file(dir / "log.txt").find(c.expected), std::string::npos) << c.grid << "\n" << test::read_file(dir / "log.txt");
        EXPECT_FALSE(fs::exists(dir / "out")) << c.grid;  // nothing was run or written
    }
    // A directory talus did not write is never used.
    const auto dir = setup("calibrate_foreign");
    fs::create_directories(dir / "out");
    std::ofstream(dir / "out" / "notes.txt") << "mine";
    EXPECT_EQ(test::run_cli(calibrate_args(dir, "out"), dir / "log.txt"), 2);
    EXPECT_NE(test::read_file(dir / "log.txt").find("holds no calibration.json: talus did not write it"), std::string::npos) << test::read_file(dir / "log.txt");
    EXPECT_EQ(test::read_file(dir / "out" / "notes.txt"), "mine");
}

TEST(Calibrate, SetKeyAddressesEntriesByNameOrIndex) {
    toml::table t = toml::parse("[simulation]\nduration = 1.0\n[[material]]\nname = \"a\"\n[[material]]\nname = \"b\"\n");
    EXPECT_EQ(calibrate::set_key(t, "material.b.friction", toml::value<double>(0.3)), "");
    EXPECT_EQ(t["material"][1]["friction"].value<double>(), 0.3);
    EXPECT_EQ(calibrate::set_key(t, "material[0].density", toml::value<double>(2000.0)), "");
    EXPECT_EQ(t["material"][0]["density"].value<double>(), 2000.0);
    EXPECT_EQ(calibrate::set_key(t, "output.every", toml::value<std::string>("1 s")), "");  // a table left to its defaults
    EXPECT_EQ(t["output"]["every"].value<std::string>(), "1 s");
    EXPECT_NE(calibrate::set_key(t, "simulation.duration.x", toml::value<double>(1.0)).find("is a value, not a table"), std::string::npos);
    EXPECT_NE(calibrate::set_key(t, "material[5].density", toml::value<double>(1.0)).find("has 2 entries"), std::string::npos);
}

TEST(Calibrate, TiedKeysTakeOneValue) {
    // Seed 000's ball friction: the material's and the bedding contact's together, one column.
    const auto dir = test::temp_dir("calibrate_tied");
    std::ofstream(dir / "grid.toml") << "[[parameter]]\nname = \"friction\"\nkey = [\"material.a.friction\", \"contact[0].friction\"]\nvalues = [0.1, 0.2]\n";
    const auto grid = calibrate::read_grid(dir / "grid.toml");
    ASSERT_EQ(grid.parameters.size(), 1u);
    EXPECT_EQ(grid.parameters[0].key, "friction");
    EXPECT_EQ(grid.parameters[0].keys.size(), 2u);
    const std::string text = calibrate::point_scenario("[[material]]\nname = \"a\"\nfriction = 0.5\n[[contact]]\ngroups = [\"x\", \"y\"]\nfriction = 0.5\n", grid, 1);
    const toml::table t = toml::parse(text);
    EXPECT_EQ(t["material"][0]["friction"].value<double>(), 0.2);
    EXPECT_EQ(t["contact"][0]["friction"].value<double>(), 0.2);
}

TEST(Calibrate, SigtermStopsTheWorkersAndTheRepeatContinues) {
    // Runs of about a second each; SIGTERM to the calibrate process alone (not its workers):
    // it stops them, each with a checkpoint, and exits 130; the same command then continues
    // those points from their checkpoints and finishes with the results of a calibration never
    // stopped, bit for bit.
    std::string scenario = scenario_text;
    scenario.replace(scenario.find("duration = \"0.5 s\""), 18, "duration = \"60 s\"");
    scenario.replace(scenario.find("history_every = \"0.05 s\""), 24, "history_every = \"1 s\"");
    const char* grid = "[[parameter]]\nkey = \"material.rock.friction\"\nvalues = [0.05, 0.1, 0.15]\n"
                       "[[objective]]\nmetric = \"max_horizontal_travel\"\ntarget = \"100 m\"\n";
    const auto dir = setup("calibrate_sigterm", grid);
    std::ofstream(dir / "scenario.toml") << scenario;
    {
        test::Process p({"calibrate", (dir / "scenario.toml").string(), "--grid", (dir / "grid.toml").string(), "--out", (dir / "out").string(), "--jobs", "2",
                         "--no-plots"},
                        dir / "stopped.txt");
        for (int k = 0; k < 500 && !fs::exists(dir / "out" / "point_0000" / "history.csv"); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(20));
        p.signal(SIGTERM);
        ASSERT_TRUE(p.wait_for(60)) << test::read_file(dir / "stopped.txt");
        EXPECT_EQ(p.exit_code(), 130) << test::read_file(dir / "stopped.txt");
    }
    EXPECT_FALSE(fs::exists(dir / "out" / "point_0002" / "metrics.json"));  // stopped before the last point
    EXPECT_TRUE(fs::exists(dir / "out" / "point_0000" / "checkpoints" / "latest"));
    ASSERT_EQ(test::run_cli(calibrate_args(dir, "out"), dir / "again.txt"), 0) << test::read_file(dir / "again.txt");
    EXPECT_NE(test::read_file(dir / "again.txt").find("3 points, 3 done"), std::string::npos) << test::read_file(dir / "again.txt");
    ASSERT_EQ(test::run_cli(calibrate_args(dir, "whole"), dir / "whole.txt"), 0) << test::read_file(dir / "whole.txt");
    EXPECT_EQ(test::read_file(dir / "out" / "results.csv"), test::read_file(dir / "whole" / "results.csv"));
}
