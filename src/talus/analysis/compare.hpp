#pragma once
// A simulation against what happened (seed 004, section 3.4): a deposit thickness map against
// the observed one (Eqs. 9-11), a force history against the seismically inverted one (Eqs. 12,
// 13). docs/analysis.md gives each metric with its equation and the choices made where the seed
// is ambiguous.
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "talus/core/json.hpp"
#include "talus/terrain/raster.hpp"

namespace talus::analysis {

/// Over which cells RMSE and NSE are taken.
enum class CompareOver {
    deposits,  // the union of the simulated and the observed deposit (the default)
    grid,      // every cell with an observed value
};

struct DepositComparison {
    double eta = 0;                 // (A_s - A_o) / A_o (Eq. 9)
    double rmse = 0;                // sqrt(mean (z_s - z_o)^2) [m] (Eq. 10, which the seed calls MSE)
    double nse = 0;                 // 1 - sum (z_s - z_o)^2 / sum (z_o - mean z_o)^2 (Eq. 11); NaN when z_o is constant
    double area_simulated = 0;      // [m2] cells whose simulated thickness exceeds the threshold
    double area_observed = 0;       // [m2]
    double true_positive_area = 0;  // [m2] deposit in both
    double false_positive_area = 0;  // [m2] simulated only
    double false_negative_area = 0;  // [m2] observed only
    std::size_t cells = 0;           // cells RMSE and NSE were taken over
    double min_thickness = 0;        // [m] the threshold used
    CompareOver over = CompareOver::deposits;
};

/// The metrics of two thickness grids of the same shape, cell by cell (row-major, NaN = no
/// value: such a cell is left out of everything). A cell is deposit where its thickness
/// exceeds min_thickness. Throws std::invalid_argument for different sizes, an observed map
/// without deposit (eta is undefined) or a negative cell area.
DepositComparison compare_deposits(const std::vector<double>& simulated, const std::vector<double>& observed, double cell_area,
                                   double min_thickness = 0, CompareOver over = CompareOver::deposits);

/// The simulated raster on the observed one's grid: its own values where the grids agree,
/// else sampled bilinearly at the observed cell centres (no deposit where it has no value:
/// outside its extent or on nodata). `resampled` says which happened.
std::vector<double> on_grid_of(const terrain::Raster& simulated, const terrain::Raster& observed, bool& resampled);

/// A force history: time [s] and the three components [N] (x east, y north, z up).
struct ForceSeries {
    std::vector<double> time;
    std::array<std::vector<double>, 3> force;
};

/// Reads `time,fx,fy,fz` (a header line, then numbers; '#' lines are comments). Throws
/// InputError naming the file and line for a missing column, a non-number, or times that do
/// not increase.
ForceSeries read_force_series(const std::filesystem::path& file);

struct ComponentFit {
    double cc = 0;  // Eq. 12
    double nr = 0;  // Eq. 13 as printed: sum (s - f)^2 / sum s^2, s the simulated series
};
struct ForceComparison {
    std::array<ComponentFit, 3> component;  // x, y, z
    std::size_t samples = 0;                // simulated times inside the overlap
    double t_begin = 0, t_end = 0;          // the overlap [s]
    std::optional<std::array<double, 2>> band;  // periods [s] both were band-passed to
};

/// CC and NR per component over the two series' overlap, at the simulated times, the observed
/// series interpolated linearly onto them; with `band` (period_min, period_max) both filtered
/// first by a zero-phase 4th-order Butterworth band-pass (signal.hpp), which needs the simulated
/// times evenly spaced. Throws std::invalid_argument for no overlap, fewer than 3 samples in
/// it, or uneven times with a band.
ForceComparison compare_forces(const ForceSeries& simulated, const ForceSeries& observed, std::optional<std::array<double, 2>> band = std::nullopt);

/// As `talus compare deposit|force --json` prints them (NaN as null).
Json to_json(const DepositComparison& c);
Json to_json(const ForceComparison& c);

}  // namespace talus::analysis
