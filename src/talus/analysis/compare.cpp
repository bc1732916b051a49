#include "talus/analysis/compare.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "talus/analysis/signal.hpp"
#include "talus/core/error.hpp"
#include "talus/io/table.hpp"

namespace talus::analysis {

namespace {
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
}

DepositComparison compare_deposits(const std::vector<double>& simulated, const std::vector<double>& observed, double cell_area, double min_thickness,
                                   CompareOver over) {
    if (simulated.size() != observed.size())
        throw std::invalid_argument(fmt::format("the simulated map has {} cells and the observed {}; expected the same grid", simulated.size(), observed.size()));
    if (!(cell_area > 0)) throw std::invalid_argument("the cell area must be > 0");
    DepositComparison c;
    c.min_thickness = min_thickness;
    c.over = over;
    // Areas first (Eq. 9), then the observed mean over the cells compared, then Eqs. 10-11.
    std::vector<std::size_t> compared;
    for (std::size_t k = 0; k < observed.size(); ++k) {
        const double zs = simulated[k], zo = observed[k];
        if (std::isnan(zs) || std::isnan(zo)) continue;
        const bool s = zs > min_thickness, o = zo > min_thickness;
        c.area_simulated += s ? cell_area : 0;
        c.area_observed += o ? cell_area : 0;
        c.true_positive_area += s && o ? cell_area : 0;
        c.false_positive_area += s && !o ? cell_area : 0;
        c.false_negative_area += !s && o ? cell_area : 0;
        if (over == CompareOver::grid || s || o) compared.push_back(k);
    }
    if (c.area_observed <= 0)
        throw std::invalid_argument(fmt::format("the observed map has no cell thicker than {} m; expected an observed deposit (eta divides by its area)", min_thickness));
    c.eta = (c.area_simulated - c.area_observed) / c.area_observed;
    c.cells = compared.size();
    double mean_o = 0;
    for (const std::size_t k : compared) mean_o += observed[k];
    mean_o /= static_cast<double>(compared.size());
    double residual = 0, spread = 0;
    for (const std::size_t k : compared) {
        residual += (simulated[k] - observed[k]) * (simulated[k] - observed[k]);
        spread += (observed[k] - mean_o) * (observed[k] - mean_o);
    }
    c.rmse = std::sqrt(residual / static_cast<double>(compared.size()));
    c.nse = spread > 0 ? 1 - residual / spread : nan;
    return c;
}

std::vector<double> on_grid_of(const terrain::Raster& simulated, const terrain::Raster& observed, bool& resampled) {
    auto value = [&](const terrain::Raster& r, double v) { return r.is_nodata(v) ? nan : v; };
    const bool same = simulated.cols == observed.cols && simulated.rows == observed.rows && simulated.x0 == observed.x0 &&
                      simulated.y0 == observed.y0 && simulated.dx == observed.dx && simulated.dy == observed.dy;
    resampled = !same;
    std::vector<double> out(observed.values.size());
    for (int row = 0; row < observed.rows; ++row)
        for (int col = 0; col < observed.cols; ++col) {
            const std::size_t k = static_cast<std::size_t>(row) * static_cast<std::size_t>(observed.cols) + static_cast<std::size_t>(col);
            double v = same ? value(simulated, simulated.values[k]) : simulated.sample(observed.x_center(col), observed.y_center(row));
            if (!same && std::isnan(v)) v = 0;  // outside the simulated map: no deposit there
            out[k] = v;
        }
    return out;
}

ForceSeries read_force_series(const std::filesystem::path& file) {
    const io::NumericTable t = io::read_numeric_table(file, {"time", "fx", "fy", "fz"});
    ForceSeries s;
    s.time = t.column("time");
    s.force = {t.column("fx"), t.column("fy"), t.column("fz")};
    for (std::size_t k = 1; k < s.time.size(); ++k)
        if (!(s.time[k] > s.time[k - 1]))
            throw InputError(Diagnostic{file.string(), t.lines[k], 1, "",
                                        fmt::format("time {} does not follow {}; expected increasing times", s.time[k], s.time[k - 1])});
    return s;
}

namespace {

/// values (at times `from`, ascending) linearly interpolated at the ascending times `to`, held at
/// the end values outside [from.front(), from.back()].
std::vector<double> interpolated(const std::vector<double>& from, const std::vector<double>& values, const std::vector<double>& to) {
    std::vector<double> out;
    out.reserve(to.size());
    std::size_t j = 0;
    for (const double tk : to) {
        while (j + 1 < from.size() && from[j + 1] < tk) ++j;
        const std::size_t j1 = std::min(j + 1, from.size() - 1);
        const double span = from[j1] - from[j];
        const double w = span > 0 ? std::clamp((tk - from[j]) / span, 0.0, 1.0) : 0.0;
        out.push_back((1 - w) * values[j] + w * values[j1]);
    }
    return out;
}

}  // namespace

ForceComparison compare_forces(const ForceSeries& simulated, const ForceSeries& observed, std::optional<std::array<double, 2>> band) {
    if (simulated.time.empty() || observed.time.empty()) throw std::invalid_argument("a force series is empty");
    ForceComparison out;
    out.band = band;
    out.t_begin = std::max(simulated.time.front(), observed.time.front());
    out.t_end = std::min(simulated.time.back(), observed.time.back());
    // The simulated samples inside the overlap, the observed interpolated onto their times.
    std::vector<double> t;
    std::array<std::vector<double>, 3> s, f;
    for (std::size_t k = 0; k < simulated.time.size(); ++k) {
        const double tk = simulated.time[k];
        if (tk < out.t_begin || tk > out.t_end) continue;
        t.push_back(tk);
        for (int c = 0; c < 3; ++c) s[c].push_back(simulated.force[c][k]);
    }
    for (int c = 0; c < 3; ++c) f[c] = interpolated(observed.time, observed.force[c], t);
    out.samples = t.size();
    if (out.samples < 3)
        throw std::invalid_argument(fmt::format("the series overlap over {} to {} s, with {} simulated samples; expected at least 3", out.t_begin,
                                                out.t_end, out.samples));
    if (band) {
        const double dt = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
        bool even = true;
        for (std::size_t k = 1; k < t.size(); ++k) {
            const double step = t[k] - t[k - 1];
            if (std::fabs(step - dt) > 0.5 * dt)
                throw std::invalid_argument(fmt::format("the simulated times are not evenly spaced (step {} s at t = {} s, mean {} s); a band-pass needs "
                                                        "a constant step",
                                                        step, t[k], dt));
            even = even && std::fabs(step - dt) <= 1e-6 * dt;
        }
        // A run's rows fall on the first step at or past each interval, so their spacing jitters
        // by up to a time step: both series are interpolated onto even times first.
        if (!even) {
            std::vector<double> even_t(t.size());
            for (std::size_t k = 0; k < t.size(); ++k) even_t[k] = t.front() + static_cast<double>(k) * dt;
            even_t.back() = t.back();
            for (auto* series : {&s, &f})
                for (int c = 0; c < 3; ++c) (*series)[c] = interpolated(t, (*series)[c], even_t);
            t = std::move(even_t);
        }
        const auto sections = butterworth_bandpass(4, (*band)[0], (*band)[1], dt);
        for (int c = 0; c < 3; ++c) {
            s[c] = filtfilt(sections, s[c]);
            f[c] = filtfilt(sections, f[c]);
        }
    }
    for (int c = 0; c < 3; ++c) {
        const auto n = static_cast<double>(out.samples);
        double ms = 0, mf = 0;
        for (std::size_t k = 0; k < out.samples; ++k) {
            ms += s[c][k];
            mf += f[c][k];
        }
        ms /= n;
        mf /= n;
        double sff = 0, sss = 0, sfs = 0, res = 0, energy = 0;
        for (std::size_t k = 0; k < out.samples; ++k) {
            const double df = f[c][k] - mf, ds = s[c][k] - ms;
            sff += df * df;
            sss += ds * ds;
            sfs += df * ds;
            res += (s[c][k] - f[c][k]) * (s[c][k] - f[c][k]);
            energy += s[c][k] * s[c][k];
        }
        out.component[static_cast<std::size_t>(c)].cc = sff > 0 && sss > 0 ? sfs / (std::sqrt(sff) * std::sqrt(sss)) : nan;
        out.component[static_cast<std::size_t>(c)].nr = energy > 0 ? res / energy : nan;
    }
    return out;
}

Json to_json(const DepositComparison& c) {
    return Json{{"eta", c.eta},
                {"rmse", c.rmse},
                {"nse", c.nse},
                {"area_simulated", c.area_simulated},
                {"area_observed", c.area_observed},
                {"true_positive_area", c.true_positive_area},
                {"false_positive_area", c.false_positive_area},
                {"false_negative_area", c.false_negative_area},
                {"cells", c.cells},
                {"min_thickness", c.min_thickness},
                {"over", c.over == CompareOver::grid ? "grid" : "union"}};
}

Json to_json(const ForceComparison& c) {
    Json j;
    const char* names[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) j[names[k]] = Json{{"cc", c.component[static_cast<std::size_t>(k)].cc}, {"nr", c.component[static_cast<std::size_t>(k)].nr}};
    j["samples"] = c.samples;
    j["t_begin"] = c.t_begin;
    j["t_end"] = c.t_end;
    j["band"] = c.band ? Json::array({(*c.band)[0], (*c.band)[1]}) : Json();
    return j;
}

}  // namespace talus::analysis
