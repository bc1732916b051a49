#include "talus/stability/strength_reduction.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sstream>

#include "talus/core/error.hpp"
#include "talus/scenario/build.hpp"

namespace talus::stability {

scenario::StrengthScaling reduction_scaling(double factor, const ReductionOptions& o) {
    scenario::StrengthScaling k;
    if (o.friction) k.friction = 1 / factor;
    if (o.bonds) k.bond_strength = 1 / factor;
    if (o.anchors) k.anchor_capacity = 1 / factor;
    return k;
}

namespace {

constexpr long long check_every = 50;  // steps between equilibrium and displacement checks
constexpr long long min_steps = 200;   // a trial runs at least this long: slip shows within it

struct Cycled {
    std::string reason;
    double time = 0, max_displacement = 0, ratio = 0;
};

/// Cycles until equilibrium (ratio below), a free particle moved more than `limit`, or time ran out.
Cycled cycle(dem::Solver& s, double ratio_below, double limit, double max_time) {
    const double start = s.time();
    const long long first = s.steps();
    Cycled c;
    for (;;) {
        s.step();
        const long long done = s.steps() - first;
        if (done % check_every != 0) continue;
        c.time = s.time() - start;
        c.max_displacement = 0;
        for (std::size_t i = 0; i < s.particles.size(); ++i)
            if (!(s.particles.fixed[i] & dem::fixed_translation))
                c.max_displacement = std::max(c.max_displacement, norm(s.particles.position[i] - s.particles.initial_position[i]));
        c.ratio = s.unbalanced_force_ratio();
        if (c.max_displacement > limit) {
            c.reason = "displacement";
            return c;
        }
        if (done >= min_steps && c.ratio < ratio_below) {
            c.reason = "equilibrium";
            return c;
        }
        if (c.time >= max_time) {
            c.reason = "time";
            return c;
        }
    }
}

}  // namespace

ReductionResult strength_reduction(const scenario::Scenario& sc, const ReductionOptions& o) {
    if (!(o.factor_min > 0 && o.factor_max > o.factor_min))
        throw InputError(Diagnostic{"", 0, 0, "--min/--max",
                                    fmt::format("[{}, {}] is not a search interval; expected 0 < min < max", o.factor_min, o.factor_max)});
    if (!(o.tolerance > 0)) throw InputError(Diagnostic{"", 0, 0, "--tolerance", "expected a tolerance > 0"});
    if (!o.friction && !o.bonds && !o.anchors)
        throw InputError(Diagnostic{"", 0, 0, "--reduce", "nothing to reduce; expected friction, bonds and/or anchors"});
    auto built = scenario::build_simulation(sc, scenario::resolve_threads(o.threads, sc.simulation.threads));
    dem::Solver& s = built.solver;
    s.initialize();
    double mean_r = 0, zmin = 1e300, zmax = -1e300;
    std::size_t free = 0;
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
        if (s.particles.fixed[i] & dem::fixed_translation) continue;
        mean_r += s.particles.radius[i];
        zmin = std::min(zmin, s.particles.position[i].z);
        zmax = std::max(zmax, s.particles.position[i].z);
        ++free;
    }
    if (free == 0) throw InputError(Diagnostic{sc.file.string(), 0, 0, "body", "every particle is fixed; expected a free mass to test"});
    mean_r /= static_cast<double>(free);
    const double limit = o.max_displacement > 0 ? o.max_displacement : 2 * mean_r;
    const double g = std::max(1e-9, norm(s.settings.gravity));
    const double max_time = o.trial_time > 0 ? o.trial_time : 10 * std::sqrt(2 * std::max(zmax - zmin, 2 * mean_r) / g);

    ReductionResult res;
    // The initial stress state: the model at F = 1 in equilibrium (bonds and anchors that a
    // stage would install are installed once it has settled).
    const Cycled settle = cycle(s, o.ratio_below, std::numeric_limits<double>::infinity(), max_time);
    res.initial_time = settle.time;
    if (settle.reason != "equilibrium")
        spdlog::warn(
            "strength reduction: the model did not reach equilibrium (ratio {:.3g} > {:.3g}) in {:.4g} s at F = 1; trials start from its state then",
            settle.ratio, o.ratio_below, settle.time);
    if (!built.installed) scenario::install_bonds_and_anchors(built, sc);
    std::stringstream initial(std::ios::in | std::ios::out | std::ios::binary);
    s.save_state(initial);
    const std::string state = initial.str();

    auto trial = [&](double factor) {
        std::istringstream in(state, std::ios::binary);
        s.load_state(in);
        scenario::apply_strengths(built, reduction_scaling(factor, o));
        s.displacements_from_here(false);
        const Cycled c = cycle(s, o.ratio_below, limit, max_time);
        ReductionTrial t{factor, c.reason == "equilibrium", c.reason, c.time, c.max_displacement, c.ratio};
        spdlog::info("F = {:.4f}: {} ({}, {:.4g} s, max displacement {:.4g} m, unbalanced ratio {:.3g})", factor, t.stable ? "stable" : "fails",
                     c.reason, c.time, c.max_displacement, c.ratio);
        res.trials.push_back(t);
        return t.stable;
    };
    double lo = o.factor_min, hi = o.factor_max;
    if (!trial(lo)) {
        res.failed_factor = lo;
        res.factor_of_safety = lo;
        return res;
    }
    if (trial(hi)) {
        res.stable_factor = hi;
        res.factor_of_safety = hi;
        return res;
    }
    while (hi - lo > o.tolerance) {
        const double mid = 0.5 * (lo + hi);
        (trial(mid) ? lo : hi) = mid;
    }
    res.bracketed = true;
    res.stable_factor = lo;
    res.failed_factor = hi;
    res.factor_of_safety = 0.5 * (lo + hi);
    return res;
}

Json to_json(const ReductionResult& r) {
    Json trials = Json::array();
    for (const auto& t : r.trials)
        trials.push_back({{"factor", t.factor},
                          {"stable", t.stable},
                          {"reason", t.reason},
                          {"time_s", t.time},
                          {"max_displacement_m", t.max_displacement},
                          {"unbalanced_ratio", t.unbalanced_ratio}});
    return {{"factor_of_safety", r.factor_of_safety},
            {"bracketed", r.bracketed},
            {"stable_factor", r.stable_factor},
            {"failed_factor", r.failed_factor},
            {"trials", trials}};
}

}  // namespace talus::stability
