// `talus compare deposit|force`: a run's deposit map or force history against the observed one
// (analysis/compare.hpp; seed 004 Eqs. 9-13); `talus invert`: the observed force history from
// seismic records (analysis/inversion.hpp; seed 004 Eq. 1).
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <stdexcept>

#include "commands.hpp"
#include "talus/analysis/compare.hpp"
#include "talus/analysis/inversion.hpp"
#include "talus/core/files.hpp"
#include "talus/core/error.hpp"
#include "talus/core/units.hpp"
#include "talus/terrain/raster.hpp"

namespace fs = std::filesystem;

namespace talus::cli {

namespace {

/// What the metrics refuse, as bad input naming what was compared (exit 2).
template <class F>
auto as_input_error(const std::string& what, F&& f) {
    try {
        return f();
    } catch (const std::invalid_argument& e) {
        throw InputError(Diagnostic{what, 0, 0, "", e.what()});
    }
}

std::string shown(double v, const char* format = "{:.4g}") { return std::isnan(v) ? std::string("undefined") : fmt::format(fmt::runtime(format), v); }

}  // namespace

int compare_deposit_command(const CompareDepositOptions& o) {
    const terrain::Raster simulated = terrain::read_raster(o.simulated), observed = terrain::read_raster(o.observed);
    if (!o.difference.empty() && fs::exists(o.difference) && !o.overwrite)
        throw InputError(Diagnostic{o.difference, 0, 0, "--difference", "exists; expected a new file, or --overwrite to replace it"});
    bool resampled = false;
    const std::vector<double> zs = analysis::on_grid_of(simulated, observed, resampled);
    std::vector<double> zo(observed.values.size());
    for (std::size_t k = 0; k < zo.size(); ++k) zo[k] = observed.is_nodata(observed.values[k]) ? std::nan("") : observed.values[k];
    const auto over = o.over == "grid" ? analysis::CompareOver::grid : analysis::CompareOver::deposits;
    const double cell_area = std::fabs(observed.dx * observed.dy);
    const auto c = as_input_error(o.observed, [&] { return analysis::compare_deposits(zs, zo, cell_area, o.min_thickness, over); });
    if (resampled)
        spdlog::warn("{} is on another grid than {}: resampled bilinearly onto the observed cells ({} x {}, {:g} m), no deposit outside its extent", o.simulated,
                     o.observed, observed.cols, observed.rows, std::fabs(observed.dx));
    if (!o.difference.empty()) {
        terrain::Raster d = observed;
        d.nodata = -9999;
        for (std::size_t k = 0; k < d.values.size(); ++k) d.values[k] = std::isnan(zs[k]) || std::isnan(zo[k]) ? -9999 : zs[k] - zo[k];
        terrain::write_geotiff(o.difference, d);
        spdlog::info("wrote {} (simulated - observed thickness, m)", o.difference);
    }
    if (o.json) {
        Json j = analysis::to_json(c);
        j["resampled"] = resampled;
        fmt::print("{}\n", j.dump(2));
        return 0;
    }
    fmt::print("deposit {} against {} ({} cells of {:g} m2{}; deposit where thicker than {:g} m)\n", o.simulated, o.observed, c.cells, cell_area,
               resampled ? ", simulated resampled" : "", c.min_thickness);
    fmt::print("  area: simulated {:.6g} m2, observed {:.6g} m2, eta = {:+.3f} (Eq. 9)\n", c.area_simulated, c.area_observed, c.eta);
    fmt::print("  overlap {:.6g} m2, simulated only {:.6g} m2, observed only {:.6g} m2\n", c.true_positive_area, c.false_positive_area,
               c.false_negative_area);
    fmt::print("  over the {}: rmse = {} m (Eq. 10), nse = {} (Eq. 11)\n", o.over == "grid" ? "whole grid" : "union of both deposits", shown(c.rmse),
               shown(c.nse, "{:.3f}"));
    return 0;
}

int compare_force_command(const CompareForceOptions& o) {
    const auto simulated = analysis::read_force_series(o.simulated), observed = analysis::read_force_series(o.observed);
    std::optional<std::array<double, 2>> band;
    if (!o.band.empty()) {
        const auto colon = o.band.find(':');
        auto period = [&](const std::string& t) {
            const auto q = parse_quantity(t, Dimension::time);
            if (q.value) return *q.value;
            char* end = nullptr;
            const double v = std::strtod(t.c_str(), &end);
            if (end == t.c_str() || *end != '\0') throw InputError(Diagnostic{"", 0, 0, "--band", fmt::format("\"{}\": expected TMIN:TMAX in s, e.g. 30:140", o.band)});
            return v;
        };
        if (colon == std::string::npos) throw InputError(Diagnostic{"", 0, 0, "--band", fmt::format("\"{}\": expected TMIN:TMAX in s, e.g. 30:140", o.band)});
        band = std::array<double, 2>{period(o.band.substr(0, colon)), period(o.band.substr(colon + 1))};
    }
    const auto c = as_input_error(o.simulated + " and " + o.observed, [&] { return analysis::compare_forces(simulated, observed, band); });
    if (o.json) {
        fmt::print("{}\n", analysis::to_json(c).dump(2));
        return 0;
    }
    fmt::print("force {} against {}: {} samples over {:g} to {:g} s{}\n", o.simulated, o.observed, c.samples, c.t_begin, c.t_end,
               band ? fmt::format(", band-passed to {:g}-{:g} s", (*band)[0], (*band)[1]) : std::string());
    const char* names[3] = {"x (east)", "y (north)", "z (up)"};
    for (int k = 0; k < 3; ++k)
        fmt::print("  {:<10} cc = {} (Eq. 12), nr = {} (Eq. 13)\n", names[k], shown(c.component[static_cast<std::size_t>(k)].cc, "{:+.3f}"),
                   shown(c.component[static_cast<std::size_t>(k)].nr, "{:.3f}"));
    return 0;
}

int invert_command(const InvertOptions& o) {
    if (o.records.size() != o.greens.size())
        throw InputError(Diagnostic{"", 0, 0, "--record, --green",
                                    fmt::format("{} records and {} Green's function files; expected one --green for each --record, in the same order",
                                                o.records.size(), o.greens.size())});
    if (fs::exists(o.out) && !o.overwrite) throw InputError(Diagnostic{o.out, 0, 0, "--out", "exists; expected a new file, or --overwrite to replace it"});
    std::optional<double> alpha;
    if (o.alpha != "auto") {
        char* end = nullptr;
        const double a = std::strtod(o.alpha.c_str(), &end);
        if (end == o.alpha.c_str() || *end != '\0' || !(a > 0))
            throw InputError(Diagnostic{"", 0, 0, "--alpha", fmt::format("\"{}\": expected auto or a damping > 0", o.alpha)});
        alpha = a;
    }
    std::vector<analysis::Station> stations;
    for (std::size_t k = 0; k < o.records.size(); ++k) stations.push_back(analysis::read_station(o.records[k], o.greens[k]));
    const auto inv = as_input_error(o.records.front(), [&] { return analysis::invert_force(stations, alpha); });
    std::string csv = fmt::format("# alpha = {:.6g} ({}); residual |G* F - d| = {:.6g} m, |F| = {:.6g} N; {} station(s)\n", inv.alpha,
                                  inv.alpha_from_l_curve ? "the L-curve's corner" : "given", inv.residual_norm, inv.force_norm, stations.size());
    csv += "time,fx,fy,fz\n";
    for (std::size_t t = 0; t < inv.force[0].size(); ++t)
        csv += fmt::format("{:.9g},{:.9g},{:.9g},{:.9g}\n", inv.t0 + static_cast<double>(t) * inv.dt, inv.force[0][t], inv.force[1][t], inv.force[2][t]);
    write_file_atomically(o.out, csv);
    fmt::print("force history of {} samples every {:g} s written to {}; alpha = {:.4g} ({})\n", inv.force[0].size(), inv.dt, o.out, inv.alpha,
               inv.alpha_from_l_curve ? "L-curve corner" : "given");
    return 0;
}

}  // namespace talus::cli
