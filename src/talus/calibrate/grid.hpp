#pragma once
// A calibration grid (docs/calibrate.md): scenario keys and the values each takes, the
// objectives a point is scored by, and the points themselves (every combination), each a
// scenario text. Everything a grid can get wrong is refused here, before any run.
#include <filesystem>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace talus::calibrate {

struct Parameter {
    std::string key;                 // its column in results.csv: `name`, or the keys joined by "+"
    std::vector<std::string> keys;   // "material.rock.friction": an array-of-tables entry by its name; several: set together
    toml::array values;              // as the grid gives them: numbers, strings with units, booleans
    std::vector<std::string> shown;  // each value as results.csv writes it
    std::vector<double> numeric;     // each value as a number (a string's quantity in SI); empty if any is not one
    int line = 0;
};

struct Objective {
    std::string metric;          // "nse", "eta", "rmse", "cc_x".."cc_z", "nr_x".."nr_z", or an analyze figure
    std::filesystem::path observed;  // a raster (deposit metrics) or a force CSV (force metrics)
    std::optional<double> target;    // analyze figures: the observed value (its loss is |v - target| / |target|)
    std::optional<std::array<double, 2>> band;  // force metrics: periods [s] to band-pass both to
    double min_thickness = 0;                   // deposit metrics
    double weight = 1;
    int line = 0;
};

struct Grid {
    std::filesystem::path file;
    std::vector<Parameter> parameters;
    std::vector<Objective> objectives;
    std::size_t points() const;
    /// The value index of each parameter at point k (the last parameter varies fastest).
    std::vector<std::size_t> indices(std::size_t k) const;
};

/// The analyze figures a metric may name (runout, deposit_length, ...), in results.csv's order.
const std::vector<std::string>& analyze_metrics();
/// Whether a metric is computed from a deposit raster or a force series.
bool is_deposit_metric(const std::string& metric);
bool is_force_metric(const std::string& metric);

/// Reads GRID.toml; throws InputError with the file:line of each problem.
Grid read_grid(const std::filesystem::path& file);

/// The scenario text of point k: the scenario's TOML with each parameter's key set. Throws
/// InputError at the grid's line for a key that addresses nothing settable (an entry name the
/// scenario does not have, a key under a value that is not a table).
std::string point_scenario(const std::string& scenario_text, const Grid& grid, std::size_t k);

/// Sets `key` (dotted; an array-of-tables step takes the entry whose `name` is the next part, or
/// [N] an index) to `value` in `root`; returns an empty string, or why it cannot.
std::string set_key(toml::table& root, const std::string& key, const toml::node& value);

}  // namespace talus::calibrate
