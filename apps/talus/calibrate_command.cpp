// `talus calibrate`: a grid search (calibrate/calibration.hpp), on local worker processes or,
// launched by mpirun, over the ranks.
#include <cstdlib>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#if defined(TALUS_MPI)
#include <mpi.h>
#endif

#include "commands.hpp"
#include "talus/calibrate/calibration.hpp"
#include "talus/core/error.hpp"

namespace talus::cli {

namespace {

/// Whether this process was started by mpirun (Open MPI, or a PMI launcher) with other ranks.
bool launched_by_mpirun() {
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"})
        if (const char* s = std::getenv(v); s && std::atoi(s) > 1) return true;
    return false;
}

#if defined(TALUS_MPI)
/// MPI for the command's lifetime (calibrate() reaches every collective on every rank, even
/// on one whose runs threw).
struct MpiSession {
    int rank = 0, size = 1;
    MpiSession() {
        MPI_Init(nullptr, nullptr);
        MPI_Comm_rank(MPI_COMM_WORLD, &rank);
        MPI_Comm_size(MPI_COMM_WORLD, &size);
    }
    ~MpiSession() { MPI_Finalize(); }
};
#endif

void print_summary(const calibrate::CalibrationSummary& s, const std::string& out) {
    fmt::print("{}: {} points, {} done ({} this time), {} failed, {} pending\n", out, s.points, s.done, s.ran_now, s.failed, s.points - s.done - s.failed);
    if (s.best) fmt::print("  best: point {} (score {:.6g}), its scenario in {}/best.toml\n", *s.best, s.best_score, out);
    fmt::print("  results: {}/results.csv\n", out);
}

}  // namespace

int calibrate_command(const CalibrateCommandOptions& c) {
    calibrate::CalibrateOptions o;
    o.scenario = c.scenario;
    o.grid = c.grid;
    o.out = c.out;
    o.jobs = c.jobs;
    o.threads = c.threads;
    o.plots = !c.no_plots;
    if (launched_by_mpirun()) {
#if defined(TALUS_MPI)
        MpiSession mpi;
        if (mpi.rank != 0) spdlog::set_level(spdlog::level::warn);
        calibrate::CalibrationSummary s;
        try {
            s = calibrate::calibrate(o, mpi.rank, mpi.size);
        } catch (const InputError& e) {
            if (mpi.rank != 0) return exit_code::bad_input;  // rank 0 says why
            throw;
        }
        if (mpi.rank == 0) print_summary(s, c.out);
        if (s.interrupted) return exit_code::interrupted;
        return mpi.rank == 0 && s.done + s.failed < s.points ? exit_code::write_failed : 0;
#else
        throw InputError(Diagnostic{"", 0, 0, "mpirun", "this talus was built without MPI (libopenmpi-dev); run `talus calibrate` without mpirun, with --jobs"});
#endif
    }
    const auto s = calibrate::calibrate(o);
    print_summary(s, c.out);
    if (s.interrupted) {
        fmt::print(stderr, "interrupted: the unfinished points run again when the same command is repeated\n");
        return exit_code::interrupted;
    }
    if (s.done + s.failed < s.points) {  // a worker died (out of memory, a crash): its points wait
        fmt::print(stderr, "error: {} points are left pending (see above); repeat the same command to run them\n", s.points - s.done - s.failed);
        return exit_code::write_failed;
    }
    return 0;
}

}  // namespace talus::cli
