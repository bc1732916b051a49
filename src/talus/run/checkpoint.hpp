#pragma once
// Checkpoints: a header (what a resume must match: the scenario's text, its input files, the
// thread count), the run loop's schedule and stages, the engine's state, and a checksum of all
// of it, so that a file cut short by a full disk or a crash, or damaged later, is refused by name
// instead of read as garbage. Written whole under a temporary name, then renamed.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "talus/io/series.hpp"
#include "talus/io/vtk.hpp"
#include "talus/run/engine.hpp"

namespace talus::scenario {
struct Scenario;
}

namespace talus::run {

/// When the run loop writes next, and what the frame series holds so far.
struct Schedule {
    double next_frame = 0, next_history = 0, next_checkpoint = 0;
    std::int64_t frame = 0;
    std::vector<io::PvdEntry> pvd;
    std::vector<double> monitor_next;
    double next_forces = 0;
    io::ForceSample forces_last;
};

/// What a finished [[stage]] left: the figures of seed 000's anchor-reduction stages.
struct StageReport {
    double start = 0, end = 0;
    std::int64_t steps = 0;
    std::int32_t ended_by = 0;  // StageEnd
    double unbalanced_ratio = 0, mean_displacement = 0, max_displacement = 0, mean_speed = 0, max_speed = 0;
    std::vector<Scalar> figures;  // the engine's (bonds and anchors broken)
};
enum StageEnd : std::int32_t { stage_equilibrium = 0, stage_duration = 1, stage_stop_rule = 2 };
const char* stage_end_name(std::int32_t e);

/// Where a staged run is: the stage in progress, and the reports of those finished.
struct StageProgress {
    std::int32_t current = -1;  // -1: not begun (or no stages)
    double start = 0;
    std::int64_t start_steps = 0;
    std::vector<StageReport> done;
};

/// A checkpoint read whole and checked (magic and checksum), its header parsed.
struct Checkpoint {
    std::filesystem::path file;
    std::uint64_t scenario_hash = 0;
    std::string scenario_file;
    std::int32_t threads = 0;
    std::vector<std::pair<std::string, std::uint64_t>> inputs;  // input_digests() when it was written
    std::string bytes;                                          // the whole file
    std::size_t body = 0;                                       // where the schedule begins
};

/// The scenario text's digest, and every file the scenario reads (with a dataset's sidecar
/// files) with a digest of its content.
std::uint64_t scenario_hash(const scenario::Scenario& sc);
std::vector<std::pair<std::string, std::uint64_t>> input_digests(const scenario::Scenario& sc);

/// Writes dir/checkpoints/checkpoint_<steps>.bin whole, then `latest` naming it, then removes
/// all but the newest `keep`; returns the file's name. Throws OutputError.
std::string write_checkpoint(const std::filesystem::path& dir, const scenario::Scenario& sc, const Engine& engine, const Schedule& schedule,
                             const StageProgress& stages, int keep);

/// Reads the checkpoint `latest` names; throws InputError naming the file for one that is
/// missing, empty, foreign, truncated, damaged or of an older format.
Checkpoint read_latest_checkpoint(const std::filesystem::path& dir);

/// Refuses a checkpoint that this scenario, its inputs and thread count cannot continue bit for bit.
void check_resumable(const Checkpoint& c, const scenario::Scenario& sc, int threads);

/// The schedule, the stages and the engine's state, from a checked checkpoint.
void load_checkpoint(const Checkpoint& c, const scenario::Scenario& sc, Engine& engine, Schedule& schedule, StageProgress& stages);

}  // namespace talus::run
