#pragma once
// The time series a run appends to: history.csv (energies, speeds and the engine's counters)
// and monitor_<name>.csv (one particle, or a group's means). Rows are whole or absent; a
// resumed run first drops the rows after its checkpoint's time.
#include <filesystem>
#include <string>
#include <vector>

#include "talus/core/files.hpp"
#include "talus/run/engine.hpp"
#include "talus/run/scene.hpp"

namespace talus::scenario {
struct MonitorSpec;
struct OutputSpec;
}

namespace talus::io {

/// When a series is next due after time t: `next` if it is later, else the first next + k x
/// every (k >= 1) past t, in one step however far t has run ahead (an interval lost in t's
/// rounding cannot loop forever).
double next_after(double next, double every, double t);

/// Keeps the header and the rows up to time t (the first column) of a CSV series whose rows
/// are at step times dt apart or more: those up to t + dt / 2, so that the row of the step at t,
/// written in 10 digits (0.05 for 0.0499999999997), is kept.
void truncate_series(const std::filesystem::path& file, double t, double dt);

class HistoryWriter {
public:
    /// Opens dir/history.csv: anew with its header, or (resuming) cut back to the engine's time.
    void open(const std::filesystem::path& dir, const run::Engine& engine, bool staged, bool resuming);
    /// A row for the engine's time (once per time: a final row is not repeated); `stage` is
    /// written when the run is staged.
    void write(const run::Engine& engine, int stage);

private:
    AppendFile m_file;
    double m_last_time = -1;
    bool m_staged = false;
};

class MonitorWriter {
public:
    void open(const std::filesystem::path& dir, const std::vector<scenario::MonitorSpec>& specs, const run::Scene& scene, const run::Engine& engine,
              bool resuming);
    /// A row for each monitor due (all when `force`), advancing `next` (one time per monitor).
    void write(const run::Engine& engine, bool force, std::vector<double>& next);

private:
    struct Monitor {
        std::string name;
        run::MonitorTarget target;
        AppendFile out;
    };
    std::vector<Monitor> m_monitors;
    std::vector<std::string> m_fields;  // the engine's extra columns
};

/// kinematics.csv: per group of free particles, at each history time, its particle count,
/// mean and largest speed, centre of mass and mean and largest displacement (long format: one
/// row per group and time), for `talus analyze`.
class KinematicsWriter {
public:
    void open(const std::filesystem::path& dir, const run::Scene& scene, const run::Engine& engine, bool resuming);
    /// Rows for the engine's time (once per time).
    void write(const run::Engine& engine);

private:
    AppendFile m_file;
    std::vector<std::string> m_groups;
    double m_last_time = -1;
};

/// forces.csv's last row: where the next row's means begin (kept in checkpoints).
struct ForceSample {
    double time = -1;  // < 0: no row yet
    Vec3 impulse;      // the engine's ground impulse then [N s]
    Vec3 momentum;     // the free particles' momentum then [kg m/s]
};

/// forces.csv (docs/output.md): the force of the moving material on the ground, as the mean
/// over each interval (the first row: at that instant), beside the same from the free particles'
/// momentum balance, m g - dP/dt, and where the scenario gives a slope, the apparent basal
/// friction of seed 004 Eq. 2.
class ForceWriter {
public:
    void open(const std::filesystem::path& dir, const scenario::OutputSpec& spec, const run::Scene& scene, const run::Engine& engine, bool resuming);
    /// A row for the engine's time, unless `last` is already there; `last` moves to it.
    void write(const run::Engine& engine, ForceSample& last);

private:
    AppendFile m_file;
    Vec3 m_gravity;
    bool m_slope = false;
    Vec3 m_downslope;  // unit vector down the slope
    double m_sin = 0, m_cos = 1;
};

}  // namespace talus::io
