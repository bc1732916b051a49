#pragma once
// `talus calibrate` (docs/calibrate.md): every point of a grid a full run in DIR/point_NNNN/,
// scored by the grid's objectives; DIR/results.csv, DIR/best.toml and plots at the end.
// Resumable: a point with its metrics.json is never run again. Points are claimed one at a
// time through claim files in DIR, so local worker processes (--jobs) and MPI ranks balance
// the load alike, and results.csv is the same whoever ran which point.
#include <filesystem>
#include <string>
#include <vector>

#include "talus/calibrate/grid.hpp"
#include "talus/core/json.hpp"

namespace talus::calibrate {

struct CalibrateOptions {
    std::filesystem::path scenario, grid, out;
    int jobs = 1;     // local worker processes (ignored under MPI: one worker a rank)
    int threads = 0;  // per point run; 0: the scenario's simulation.threads, or 1 where that is 0
    bool plots = true;
};

struct CalibrationSummary {
    std::size_t points = 0, done = 0, failed = 0, ran_now = 0;
    bool interrupted = false;
    std::optional<std::size_t> best;  // the point of least score
    double best_score = 0;
};

/// Runs the calibration (as rank `rank` of `ranks` when under MPI). Throws InputError for a bad
/// scenario, grid or output directory, before any run.
CalibrationSummary calibrate(const CalibrateOptions& options, int rank = 0, int ranks = 1);

/// One point's figures: the analyze figures, then each objective's metric, its loss and the score.
Json point_metrics(const std::filesystem::path& run_dir, const Grid& grid);

/// The loss of a metric's value against the objective: 1 - nse, |eta|, rmse, 1 - cc, nr, and
/// |value - target| / |target| for analyze figures.
double objective_loss(const Objective& o, double value);

}  // namespace talus::calibrate
