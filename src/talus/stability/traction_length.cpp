#include "talus/stability/traction_length.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include "talus/core/error.hpp"

namespace talus::stability {

namespace {

[[noreturn]] void fail(const std::string& flag, const std::string& what) { throw InputError(Diagnostic{"", 0, 0, flag, what}); }

constexpr double deg = std::numbers::pi / 180;
constexpr double inf = std::numeric_limits<double>::infinity();

/// The input checked, with the trapezoid's crest completed from h or x0.
TractionInput resolved(TractionInput in) {
    if (!(in.beta > in.alpha)) fail("--beta", "the excavation slope must be steeper than the bedding (beta > alpha)");
    if (!(in.alpha > 0 && in.alpha < 90)) fail("--alpha", "expected a bedding dip between 0 and 90 deg");
    if (!(in.beta <= 90)) fail("--beta", "expected an excavation slope angle of at most 90 deg");
    if (!(in.L0 > 0)) fail("--L0", "expected a weakened width > 0 m");
    if (!(in.unit_weight > 0)) fail("--unit-weight", "expected a unit weight > 0 kN/m3");
    if (in.fp < 0 || in.fr < 0) fail(in.fp < 0 ? "--fp" : "--fr", "expected a friction coefficient >= 0");
    if (in.Sp < 0 || in.Sr < 0 || in.cp < 0 || in.cr < 0) fail("--Sp, --Sr, --cp, --cr", "expected strengths >= 0 kPa");
    if (!in.trapezoid) return in;
    if (in.h < 0 || in.x0 < 0) fail(in.h < 0 ? "--h" : "--x0", "expected a length > 0 m");
    const double t = std::tan((in.beta - in.alpha) * deg);
    if (in.h == 0 && in.x0 == 0) fail("--h", "the trapezoid needs its height h (or the crest's abscissa x0) > 0 m");
    if (in.h == 0) in.h = in.x0 * t;
    if (in.x0 == 0) in.x0 = in.h / t;
    if (std::fabs(in.h - in.x0 * t) > 5e-3 * in.h)
        fail("--x0", fmt::format("the crest lies on the face, so h = x0 tan(beta - alpha) = {:.4g} m, not {:.4g} m; give one of --h and --x0",
                                 in.x0 * t, in.h));
    return in;
}

/// The roots of a x^2 + b x + c in (lo, hi), by the formula that does not cancel.
std::vector<double> roots_within(const std::array<double, 3>& q, double lo, double hi) {
    const auto [a, b, c] = q;
    std::vector<double> r;
    if (a == 0) {
        if (b != 0) r.push_back(-c / b);
    } else {
        const double disc = b * b - 4 * a * c;
        if (disc >= 0) {
            const double s = -0.5 * (b + std::copysign(std::sqrt(disc), b));
            r.push_back(s / a);
            if (s != 0) r.push_back(c / s);
        }
    }
    std::erase_if(r, [&](double x) { return !(x > lo && x < hi); });
    return r;
}

/// The margin of an input already resolved (the public one checks and completes it first).
double margin_of(const TractionInput& in, double x) {
    const double a = in.alpha * deg, t = std::tan((in.beta - in.alpha) * deg), L0 = in.L0;
    // The block: a triangle up to the crest, then a trapezoid of height h (Eqs. 3 and 10).
    const bool trapezoid = in.trapezoid && x > in.x0;
    const double area = trapezoid ? in.h * (x - 0.5 * in.x0) : 0.5 * x * x * t;
    const double crack = trapezoid ? in.h : x * t;
    // Eq. 1: the strength at the crack, and the means of friction and cohesion over the base.
    const bool weak = x <= L0;
    const double S = weak ? in.Sr + (in.Sp - in.Sr) * x / L0 : in.Sp;
    const double f = weak ? in.fr + 0.5 * (in.fp - in.fr) * x / L0 : in.fp - 0.5 * (in.fp - in.fr) * L0 / x;
    const double c = weak ? in.cr + 0.5 * (in.cp - in.cr) * x / L0 : in.cp - 0.5 * (in.cp - in.cr) * L0 / x;
    const double W = in.unit_weight * area;
    return crack * S + W * std::cos(a) * f + x * c - W * std::sin(a);  // Eq. 7 minus Eq. 6
}

}  // namespace

double traction_margin(const TractionInput& raw, double x) { return margin_of(resolved(raw), x); }

TractionResult traction_length(const TractionInput& raw) {
    const TractionInput in = resolved(raw);
    const double a = in.alpha * deg, b = in.beta * deg;
    const double g = in.unit_weight, L0 = in.L0;
    const double kf = (in.fp - in.fr) / L0, kc = (in.cp - in.cr) / L0, ks = (in.Sp - in.Sr) / L0;  // Eq. 2
    const double ca = std::cos(a), sa = std::sin(a), t = std::tan(b - a);
    TractionResult out;
    out.h = in.h;
    out.x0 = in.x0;
    // Eq. 9: the margin is x (A11 x^2 + A12 x + A13) within L0 and A21 x^2 + A22 x + A23 beyond.
    out.A = {0.25 * g * t * ca * kf,          0.5 * t * (2 * ks + g * ca * in.fr - g * sa) + 0.5 * kc,        t * in.Sr + in.cr,
             0.5 * g * t * (ca * in.fp - sa), 0.25 * t * (4 * in.Sp + g * ca * (in.fr - in.fp) * L0) + in.cp, 0.5 * (in.cr - in.cp) * L0};
    if (in.trapezoid) {
        // Eq. 10: the margin is C11 x^2 + C12 x + C13 within L0 and (C21 x^2 + C22 x + C23) / x
        // beyond. Written out from Eqs. 3-7, C21 also holds c_p (the cohesion x c_mean gives c_p x^2
        // once multiplied by x); the seed's C21 drops it.
        const double h = in.h, x0 = in.x0;
        out.C = {0.5 * kf * h * g * ca + 0.5 * kc,
                 h * (ks + g * in.fr * ca - 0.25 * x0 * g * ca * kf - g * sa) + in.cr,
                 0.5 * h * (2 * in.Sr - x0 * g * in.fr * ca + x0 * g * sa),
                 h * g * (in.fp * ca - sa) + in.cp,
                 h * (in.Sp + 0.5 * g * L0 * (in.fr - in.fp) * ca - 0.5 * g * x0 * ca * in.fp + 0.5 * g * x0 * sa) + 0.5 * L0 * (in.cr - in.cp),
                 0.25 * h * g * x0 * L0 * ca * (in.fp - in.fr)};
    }
    // The margin's sign changes only at the quadratics' roots: collect them piece by piece
    // (pieces end at L0 and at the crest), then read the sign between consecutive points.
    std::vector<double> ends = {0, L0, inf};
    if (in.trapezoid) ends.push_back(in.x0);
    std::sort(ends.begin(), ends.end());
    ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
    std::vector<double> points = ends;
    for (std::size_t k = 0; k + 1 < ends.size(); ++k) {
        const double lo = ends[k], hi = ends[k + 1];
        const bool trapezoid = in.trapezoid && lo >= in.x0, weak = hi <= L0;
        const auto& q = trapezoid ? out.C : out.A;
        const std::array<double, 3> piece = weak ? std::array<double, 3>{q[0], q[1], q[2]} : std::array<double, 3>{q[3], q[4], q[5]};
        for (double r : roots_within(piece, lo, hi)) points.push_back(r);
    }
    std::sort(points.begin(), points.end());
    // Runs of block lengths that slide (margin < 0), in order of length.
    std::vector<std::pair<double, double>> runs;
    for (std::size_t k = 0; k + 1 < points.size(); ++k) {
        const double lo = points[k], hi = points[k + 1];
        if (!(hi > lo)) continue;
        const double probe = std::isinf(hi) ? 2 * lo + 1 : 0.5 * (lo + hi);
        if (!(margin_of(in, probe) < 0)) continue;
        if (!runs.empty() && runs.back().second == lo)
            runs.back().second = hi;
        else
            runs.emplace_back(lo, hi);
    }
    if (runs.empty()) {
        out.branch = "stable";
        return out;
    }
    out.unstable_from = runs.front().first;
    if (std::isinf(runs.back().second)) out.whole_slope_beyond = runs.back().first;
    if (std::isinf(runs.front().second)) {
        out.branch = "whole-slope";
        return out;
    }
    out.L_H = runs.front().second;
    out.branch = *out.L_H <= L0 ? "x<=L0" : "x>L0";
    return out;
}

double& traction_parameter(TractionInput& in, const std::string& name, const std::string& flag) {
    if (name == "alpha") return in.alpha;
    if (name == "beta") return in.beta;
    if (name == "L0") return in.L0;
    if (name == "unit-weight") return in.unit_weight;
    if (name == "Sp") return in.Sp;
    if (name == "cp") return in.cp;
    if (name == "fp") return in.fp;
    if (name == "Sr") return in.Sr;
    if (name == "cr") return in.cr;
    if (name == "fr") return in.fr;
    if (name == "h") return in.h;
    if (name == "x0") return in.x0;
    fail(flag, fmt::format("no input named \"{}\"; expected one of alpha, beta, L0, unit-weight, Sp, cp, fp, Sr, cr, fr, h, x0", name));
}

std::vector<TractionSweepRow> traction_sweep(TractionInput in, const std::string& name, const std::vector<double>& values,
                                             const std::vector<std::pair<std::string, double>>& ties) {
    traction_parameter(in, name, "--sweep");
    for (const auto& [tied, k] : ties) {
        if (tied == name) fail("--tie", fmt::format("\"{}\" is the swept input itself", tied));
        traction_parameter(in, tied, "--tie");
    }
    // h and x0 derive from each other: sweeping one lets the other follow.
    if (name == "h") in.x0 = 0;
    if (name == "x0") in.h = 0;
    std::vector<TractionSweepRow> rows;
    for (double v : values) {
        TractionInput at = in;
        traction_parameter(at, name, "--sweep") = v;
        for (const auto& [tied, k] : ties) traction_parameter(at, tied, "--tie") = k * v;
        rows.push_back({v, traction_length(at)});
    }
    return rows;
}

Json to_json(const TractionResult& r, bool trapezoid) {
    auto or_null = [](const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); };
    Json j{{"L_H", or_null(r.L_H)},
           {"branch", r.branch},
           {"unstable_from", or_null(r.unstable_from)},
           {"whole_slope_beyond", or_null(r.whole_slope_beyond)},
           {"A", r.A}};
    if (trapezoid) {
        j["C"] = r.C;
        j["h"] = r.h;
        j["x0"] = r.x0;
    }
    return j;
}

}  // namespace talus::stability
