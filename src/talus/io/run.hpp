#pragma once
// Running a scenario: the time loop with its observers (history, monitors, VTK frames, stop
// rules, checkpoints, progress) and the run summary.
#include <filesystem>
#include <optional>
#include <string>

#include "talus/dem/solver.hpp"
#include "talus/scenario/scenario.hpp"

namespace talus::io {

struct RunOptions {
    int threads = 0;                                  // > 0 overrides the scenario
    std::optional<std::filesystem::path> output_dir;  // overrides output.dir
    bool overwrite = false;                           // as output.overwrite = true
    std::optional<double> stop_at;                    // stop (with a checkpoint) at this simulated time
    bool progress = true;                             // progress line when stderr is a terminal
};

struct RunResult {
    std::filesystem::path dir;
    std::string stopped_by;   // "duration", "max_speed_below", "time", "interrupted"
    double simulated_time = 0;
    long long steps = 0;
    std::string state_checksum;
    bool interrupted = false;  // by a signal (exit code 130)
};

RunResult run_scenario(const scenario::Scenario& sc, const RunOptions& options);

/// Continues the run in `dir` from its latest checkpoint; the result equals an uninterrupted
/// run bit for bit when the thread count is the same.
RunResult resume_run(const std::filesystem::path& dir, const RunOptions& options);

/// Digest of the particle state (positions, velocities, spins, in id order), for reproducibility checks.
std::string state_checksum(const dem::Solver& solver);

}  // namespace talus::io
