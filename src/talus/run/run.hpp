#pragma once
// Running a scenario with whichever engine its method names: the time loop with its stages,
// stop rules, progress, signals and checkpoints, and the observers (history, monitors, frames,
// summary, deposit maps), written once against the engine seam (run/engine.hpp).
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "talus/run/engine.hpp"

namespace talus::scenario {
struct Scenario;
}

namespace talus::run {

/// Where the steps run: the CPU (OpenMP), or CUDA device 0 (SPH, in a CUDA build).
enum class Device { cpu, cuda };

struct RunOptions {
    int threads = 0;                                  // > 0 overrides the scenario
    Device device = Device::cpu;
    std::optional<std::filesystem::path> output_dir;  // overrides output.dir
    bool overwrite = false;                           // as output.overwrite = true
    std::optional<double> stop_at;                    // stop (with a checkpoint) at this simulated time
    bool progress = true;                             // progress line when stderr is a terminal
};

struct RunResult {
    std::filesystem::path dir;
    std::string stopped_by;  // "duration", "stages", "max_speed_below", "ratio_below", "time", "interrupted"
    double simulated_time = 0;
    long long steps = 0;
    std::string state_checksum;
    bool interrupted = false;  // by a signal (exit code 130)
};

/// The engine of the scenario's method, built and checked (every error located in the
/// scenario, or on --device). `sc` must outlive it. threads: 0 = all cores.
std::unique_ptr<Engine> build_engine(const scenario::Scenario& sc, int threads, Device device = Device::cpu);

RunResult run_scenario(const scenario::Scenario& sc, const RunOptions& options);

/// Continues the run in `dir` from its latest checkpoint; the result equals an uninterrupted
/// run bit for bit when the thread count is the same.
RunResult resume_run(const std::filesystem::path& dir, const RunOptions& options);

}  // namespace talus::run
