#pragma once
// Helpers shared by the tests: build a simulation from TOML text, step it, run the CLI.
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sys/wait.h>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "talus/io/run.hpp"
#include "talus/scenario/build.hpp"
#include "talus/scenario/region.hpp"
#include "talus/scenario/scenario.hpp"

namespace talus::test {

inline std::filesystem::path temp_dir(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() / ("talus_test_" + name);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

inline scenario::Scenario parse(const std::string& toml, const std::filesystem::path& dir = std::filesystem::temp_directory_path()) {
    return scenario::parse_scenario_text(toml, "test.toml", dir);
}

/// Locates a region's errors in "test.toml", for Region constructed outside a scenario.
inline scenario::Region::Locator locator() {
    return [](const std::string& key, std::string message) { return Diagnostic{"test.toml", 0, 0, "region." + key, std::move(message)}; };
}

inline scenario::BuiltSimulation build(const std::string& toml, int threads = 1) {
    auto sim = scenario::build_simulation(parse(toml), threads);
    sim.solver.initialize();
    return sim;
}

inline void run_for(dem::Solver& s, double seconds) {
    const auto steps = static_cast<long long>(seconds / s.settings.dt + 0.5);
    for (long long k = 0; k < steps; ++k) s.step();
}

/// Runs `sc` into `dir`, stopped at `stop_at` [s] (it must stop there, not end), then resumes
/// it there with the same options; returns the resumed run's result.
inline io::RunResult run_stopped_and_resumed(scenario::Scenario sc, const std::filesystem::path& dir, io::RunOptions opt, double stop_at) {
    sc.output.dir = dir.string();
    opt.stop_at = stop_at;
    EXPECT_EQ(io::run_scenario(sc, opt).stopped_by, "interrupted") << "stopped at " << stop_at << " s";
    opt.stop_at.reset();
    return io::resume_run(dir, opt);
}

/// Runs the talus program; returns its exit code. Output goes to `log`.
inline int run_cli(const std::string& args, const std::filesystem::path& log) {
    const std::string cmd = std::string(TALUS_EXE) + " " + args + " > " + log.string() + " 2>&1";
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

inline std::string read_file(const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace talus::test
