// The commands that compute from a scenario or a run without running it: srm, lab, friction,
// traction-length, cracks, analyze, report.
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <limits>
#include <numbers>
#include <sstream>
#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "talus/core/error.hpp"
#include "talus/core/files.hpp"
#include "talus/analysis/cracks.hpp"
#include "talus/analysis/runout.hpp"
#include "talus/calibrate/lab_tests.hpp"
#include "talus/core/json.hpp"
#include "talus/core/units.hpp"
#include "talus/friction/law.hpp"
#include "talus/io/plot.hpp"
#include "talus/io/report.hpp"
#include "talus/scenario/build.hpp"
#include "talus/stability/strength_reduction.hpp"
#include "talus/stability/traction_length.hpp"

namespace fs = std::filesystem;

namespace talus::cli {

namespace {

/// A value or a FROM:TO:STEP range of one quantity; a bare number is in `unit_scale` units
/// (sigma: MPa), one with a unit is converted.
std::vector<double> values_of(const std::string& text, Dimension dim, double unit_scale, const std::string& flag) {
    auto one = [&](const std::string& t) {
        char* end = nullptr;
        const double x = std::strtod(t.c_str(), &end);
        if (end != t.c_str() && *end == '\0') return x * unit_scale;
        const auto q = parse_quantity(t, dim);
        if (!q.value) throw InputError(Diagnostic{"", 0, 0, flag, fmt::format("\"{}\": {}", t, q.error)});
        return *q.value;
    };
    std::vector<std::string> parts;
    std::stringstream ss(text);
    for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
    if (parts.size() == 1) return {one(parts[0])};
    if (parts.size() != 3) throw InputError(Diagnostic{"", 0, 0, flag, fmt::format("\"{}\": expected a value or FROM:TO:STEP", text)});
    const double from = one(parts[0]), to = one(parts[1]), step = one(parts[2]);
    if (!(step > 0) || to < from) throw InputError(Diagnostic{"", 0, 0, flag, fmt::format("\"{}\": expected FROM <= TO and STEP > 0", text)});
    std::vector<double> v;
    for (long k = 0; from + static_cast<double>(k) * step <= to * (1 + 1e-12) + 1e-300; ++k) v.push_back(from + static_cast<double>(k) * step);
    return v;
}

}  // namespace

/// `talus srm`: factor of safety by strength reduction.
int srm_command(const std::string& file, stability::ReductionOptions opt, const std::string& reduce, bool json) {
    opt.friction = opt.bonds = opt.anchors = false;
    std::stringstream list(reduce);
    for (std::string item; std::getline(list, item, ',');) {
        if (item == "friction")
            opt.friction = true;
        else if (item == "bonds")
            opt.bonds = true;
        else if (item == "anchors")
            opt.anchors = true;
        else
            throw InputError(
                Diagnostic{"", 0, 0, "--reduce", fmt::format("unknown strength \"{}\"; expected a list of friction, bonds, anchors", item)});
    }
    const auto sc = scenario::parse_scenario_file(file);
    const auto r = stability::strength_reduction(sc, opt);
    if (json) {
        fmt::print("{}\n", stability::to_json(r).dump(2));
        return 0;
    }
    fmt::print("factor,stable,reason,time_s,max_displacement_m,unbalanced_ratio\n");
    for (const auto& t : r.trials)
        fmt::print("{:.5f},{},{},{:.5g},{:.5g},{:.4g}\n", t.factor, t.stable ? "yes" : "no", t.reason, t.time, t.max_displacement,
                   t.unbalanced_ratio);
    if (r.bracketed)
        fmt::print("factor of safety {:.3f} (stable at {:.4f}, fails at {:.4f})\n", r.factor_of_safety, r.stable_factor, r.failed_factor);
    else if (r.trials.size() == 1)
        fmt::print("factor of safety below {:.4f}: the slope fails at the smallest factor tried\n", r.failed_factor);
    else
        fmt::print("factor of safety above {:.4f}: the slope is stable at the largest factor tried\n", r.stable_factor);
    return 0;
}

/// `talus lab`: numerical laboratory tests of a bonded material.
int lab_command(const std::string& file, calibrate::LabOptions opt, const std::string& tests, const std::vector<std::string>& normal,
                const std::string& csv_prefix, bool json) {
    const auto sc = scenario::parse_scenario_file(file);
    opt.threads = scenario::resolve_threads(opt.threads, sc.simulation.threads);
    for (const auto& text : normal) {
        const auto q = parse_quantity(text, Dimension::stress);
        if (!q.value || *q.value <= 0)
            throw InputError(
                Diagnostic{"", 0, 0, "--normal-stress",
                           fmt::format("\"{}\": {}; expected a stress > 0 such as \"2 MPa\"", text, q.value ? "not positive" : q.error)});
        opt.normal_stress.push_back(*q.value);
    }
    const bool ucs = tests == "ucs" || tests == "all", shear = tests == "shear" || tests == "all";
    if (shear && opt.normal_stress.empty())
        throw InputError(Diagnostic{"", 0, 0, "--normal-stress", "direct shear needs at least one normal stress, e.g. --normal-stress \"1 MPa\""});
    auto write_curve = [&](const std::string& name, const std::string& header, const auto& curve) {
        if (csv_prefix.empty()) return;
        std::string text = header + "\n";
        for (const auto& c : curve) text += fmt::format("{:.8g},{:.8g},{:.8g}\n", c[0], c[1], c[2]);
        write_file_atomically(csv_prefix + name + ".csv", text);
    };
    Json j{{"group", opt.group}};
    if (ucs) {
        const auto r = calibrate::uniaxial_compression(sc, opt);
        write_curve("ucs", "axial_strain,axial_stress_Pa,lateral_strain", r.curve);
        if (json) {
            j["uniaxial_compression"] = calibrate::to_json(r);
        } else {
            fmt::print("uniaxial compression of \"{}\" ({} particles, {} bonds, {:.4g} x {:.4g} m):\n", opt.group, r.particles, r.bonds, r.width,
                       r.height);
            fmt::print("  UCS {:.4g} MPa at axial strain {:.4g} %\n  Young's modulus {:.4g} GPa, Poisson's ratio {:.3f} (10-50 % of the peak)\n",
                       r.ucs / 1e6, 100 * r.peak_strain, r.young / 1e9, r.poisson);
            fmt::print("  {} after the peak; bonds broken: {} in tension, {} in shear\n",
                       r.softened ? "softened" : "did not soften within --max-strain", r.broken_tension, r.broken_shear);
        }
    }
    if (shear) {
        Json rows = Json::array();
        for (double sn : opt.normal_stress) {
            const auto r = calibrate::direct_shear(sc, opt, sn);
            write_curve(fmt::format("shear_{:g}kPa", sn / 1e3), "shear_displacement_m,shear_stress_Pa,normal_displacement_m", r.curve);
            if (json) {
                rows.push_back(calibrate::to_json(sn, r));
            } else {
                fmt::print("direct shear of \"{}\" at {:.4g} MPa normal stress: peak {:.4g} MPa at {:.3g} m, residual {:.4g} MPa\n", opt.group,
                           sn / 1e6, r.peak / 1e6, r.peak_displacement, r.residual / 1e6);
            }
        }
        if (json) j["direct_shear"] = rows;
    }
    if (json) fmt::print("{}\n", j.dump(2));
    return 0;
}

/// `talus friction LAW`: evaluate a friction law (a preset) at points or over ranges; with
/// `plot`, draw mu against d for several V and sigma instead.
int friction_command(const std::string& name, const std::string& d, const std::string& v, const std::string& sigma, const std::string& plot) {
    friction::FrictionLaw law;
    if (const auto colon = name.rfind(':'); colon != std::string::npos && colon > 0) {  // SCENARIO.toml:NAME
        const std::string file = name.substr(0, colon), law_name = name.substr(colon + 1);
        const auto sc = scenario::parse_scenario_file(file);
        std::vector<std::string> names;
        for (const auto& f : sc.friction_laws) {
            names.push_back(f.name);
            if (f.name == law_name) law = f.model.law;
        }
        if (std::find(names.begin(), names.end(), law_name) == names.end())
            throw InputError(Diagnostic{file, 0, 0, "friction_law",
                                        fmt::format("no [[friction_law]] named \"{}\"; the scenario has: {}", law_name,
                                                    names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", ")))});
    } else if (!friction::preset(name, law)) {
        throw InputError(Diagnostic{
            "", 0, 0, "LAW",
            fmt::format("no friction law preset named \"{}\"; expected yigong (seed 001 Eq. 8), yigong_full (Eqs. 6 + 7) or SCENARIO.toml:NAME",
                        name)});
    }
    auto ds = values_of(d, Dimension::length, 1, "--d");
    auto vs = values_of(v, Dimension::velocity, 1, "--v");
    auto ss = values_of(sigma, Dimension::stress, 1e6, "--sigma");
    if (!plot.empty()) {
        // A single value (the defaults are 0) is not a curve: d then spans 0-20 m, and V and
        // sigma take a few values across the range of the seed's tests.
        if (ds.size() == 1) ds = values_of("0:20:0.05", Dimension::length, 1, "--d");
        if (vs.size() == 1 && vs[0] == 0) vs = {0.1, 1, 10, 50};
        if (ss.size() == 1 && ss[0] == 0) ss = {0.5e6, 1.5e6, 5e6};
        if (vs.size() * ss.size() > 24)
            throw InputError(Diagnostic{
                "", 0, 0, "--plot", fmt::format("{} curves (V x sigma values) would not be readable; expected at most 24", vs.size() * ss.size())});
    }
    if (plot.empty() && ds.size() == 1 && vs.size() == 1 && ss.size() == 1) {
        fmt::print("{:.6g}\n", friction::mu(law, ds[0], vs[0], ss[0]));
        return 0;
    }
    std::string table = "d,v,sigma,mu\n";  // m, m/s, MPa, -
    for (double dd : ds)
        for (double vv : vs)
            for (double s : ss) table += fmt::format("{:.6g},{:.6g},{:.6g},{:.6g}\n", dd, vv, s * 1e-6, friction::mu(law, dd, vv, s));
    if (plot.empty()) {
        fmt::print("{}", table);
        return 0;
    }
    io::run_plot_script("friction_curves", plot, table, {friction::describe(law)});
    spdlog::info("wrote {}", plot);
    return 0;
}

/// `talus traction-length`: seed 002's lateral length of traction instability, for one slope or
/// over one input (--sweep, a CSV; with --plot a PNG).
int traction_command(TractionOptions o) {
    o.input.trapezoid = o.shape == "trapezoid";
    if (!o.plot.empty() && o.sweep.empty()) throw InputError(Diagnostic{"", 0, 0, "--plot", "a plot needs --sweep NAME=FROM:TO:STEP"});
    if (!o.ties.empty() && o.sweep.empty()) throw InputError(Diagnostic{"", 0, 0, "--tie", "--tie goes with --sweep"});
    if (!o.sweep.empty()) {
        const auto eq = o.sweep.find('=');
        if (eq == std::string::npos) throw InputError(Diagnostic{"", 0, 0, "--sweep", fmt::format("\"{}\": expected NAME=FROM:TO:STEP", o.sweep)});
        const std::string name = o.sweep.substr(0, eq);
        const auto values = values_of(o.sweep.substr(eq + 1), Dimension::dimensionless, 1, "--sweep");
        std::vector<std::pair<std::string, double>> ties;
        for (const auto& t : o.ties) {
            const auto teq = t.find('=');
            char* end = nullptr;
            const double k = teq == std::string::npos ? 0 : std::strtod(t.c_str() + teq + 1, &end);
            if (teq == std::string::npos || end == t.c_str() + teq + 1 || *end != '\0')
                throw InputError(Diagnostic{"", 0, 0, "--tie", fmt::format("\"{}\": expected NAME=FACTOR (NAME = FACTOR x the swept value)", t)});
            ties.emplace_back(t.substr(0, teq), k);
        }
        const auto rows = stability::traction_sweep(o.input, name, values, ties);
        std::string table = name;
        for (const auto& [tied, k] : ties) table += "," + tied;
        table += ",L_H,branch\n";
        for (const auto& row : rows) {
            table += fmt::format("{:.6g}", row.value);
            for (const auto& [tied, k] : ties) table += fmt::format(",{:.6g}", k * row.value);
            table += fmt::format(",{},{}\n", row.result.L_H ? fmt::format("{:.6g}", *row.result.L_H) : std::string(), row.result.branch);
        }
        if (o.plot.empty()) {
            fmt::print("{}", table);
            return 0;
        }
        std::string title = fmt::format(
            "{} slope: alpha {:g} deg, beta {:g} deg, L0 {:g} m, unit weight {:g} kN/m3, S_p {:g}, c_p {:g}, S_r {:g}, c_r {:g} kPa, f_p {:g}, f_r "
            "{:g}",
            o.shape, o.input.alpha, o.input.beta, o.input.L0, o.input.unit_weight, o.input.Sp, o.input.cp, o.input.Sr, o.input.cr, o.input.fp,
            o.input.fr);
        title += fmt::format("; {} swept", name);
        for (const auto& [tied, k] : ties) title += fmt::format(", {} = {:g} {}", tied, k, name);
        io::run_plot_script("traction_sweep", o.plot, table, {title});
        spdlog::info("wrote {}", o.plot);
        return 0;
    }
    const stability::TractionResult r = stability::traction_length(o.input);
    if (o.json) {
        fmt::print("{}\n", stability::to_json(r, o.input.trapezoid).dump(2));
        return 0;
    }
    if (r.L_H) {
        fmt::print("L_H = {:.4g} m ({} branch); blocks from {:.3g} m to {:.4g} m long slide\n", *r.L_H, r.branch == "x<=L0" ? "x <= L0" : "x > L0",
                   *r.unstable_from, *r.L_H);
    } else if (r.branch == "stable") {
        fmt::print("stable: no traction instability\n");
    } else {
        fmt::print("unstable as a whole: every block longer than {:.3g} m slides (f_p = {:g} < tan(alpha) = {:.4g}), so there is no finite L_H\n",
                   *r.whole_slope_beyond, o.input.fp, std::tan(o.input.alpha * std::numbers::pi / 180));
    }
    if (r.L_H && r.whole_slope_beyond)
        fmt::print("warning: every block longer than {:.3g} m slides too (f_p = {:g} < tan(alpha)): the slope is unstable as a whole\n",
                   *r.whole_slope_beyond, o.input.fp);
    return 0;
}

/// `talus cracks DIR`: cluster a run's bond breaks into crack traces, in the order they formed.
int cracks_command(const CrackCommand& o) {
    const fs::path dir = o.dir;
    const auto breaks = analysis::read_bond_breaks((dir / "bond_breaks.csv").string());
    // Defaults scale with the particles: link 2 mean diameters, minimum trace 5 diameters.
    const double mean_radius = o.link.empty() || o.min_length.empty() ? analysis::mean_radius_of_run(dir) : 0;
    analysis::CrackOptions opt;
    opt.link_distance = o.link.empty() ? 4 * mean_radius : values_of(o.link, Dimension::length, 1, "--link").at(0);
    opt.min_length = o.min_length.empty() ? 10 * mean_radius : values_of(o.min_length, Dimension::length, 1, "--min-length").at(0);
    if (!(opt.link_distance > 0) || !(opt.min_length > 0)) throw InputError(Diagnostic{"", 0, 0, "--link, --min-length", "expected lengths > 0 m"});
    opt.tension = o.mode != "shear";
    opt.shear = o.mode != "tension";
    if (!o.after.empty()) opt.after = values_of(o.after, Dimension::time, 1, "--after").at(0);
    const auto report = analysis::find_cracks(breaks, opt);
    std::string table =
        "crack,formed_at,started_at,breaks,length,centroid_x,centroid_y,centroid_z,dip_deg,end_a_x,end_a_y,end_a_z,end_b_x,end_b_y,end_b_z\n";
    for (std::size_t k = 0; k < report.cracks.size(); ++k) {
        const auto& c = report.cracks[k];
        table += fmt::format("{},{:.6g},{:.6g},{},{:.4g},{:.6g},{:.6g},{:.6g},{:.3g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", k + 1, c.formed_at,
                             c.started_at, c.breaks, c.length, c.centroid.x, c.centroid.y, c.centroid.z, c.dip_deg, c.end_a.x, c.end_a.y, c.end_a.z,
                             c.end_b.x, c.end_b.y, c.end_b.z);
    }
    if (!o.csv.empty()) {
        write_file_atomically(o.csv, table);
        spdlog::info("wrote {}", o.csv);
    }
    if (o.json) {
        fmt::print("{}\n", analysis::to_json(report, opt).dump(2));
        return 0;
    }
    fmt::print("{} {} breaks: {} cracks, {} microcracks (link {:.3g} m, cracks from {:.3g} m long)\n", report.events, o.mode, report.cracks.size(),
               report.isolated, opt.link_distance, opt.min_length);
    if (o.csv.empty()) fmt::print("{}", table);
    return 0;
}

int analyze_command(const AnalyzeOptions& o) {
    const fs::path dir(o.dir);
    const analysis::RunRecord run = analysis::read_run(dir);
    analysis::RunoutOptions opt;
    opt.groups = o.groups;
    opt.bed = o.bed;
    opt.stop_fraction = o.stop_fraction;
    if (!o.min_travel.empty()) {
        opt.min_travel = values_of(o.min_travel, Dimension::length, 1, "--min-travel").at(0);
        if (!(*opt.min_travel >= 0)) throw InputError(Diagnostic{"", 0, 0, "--min-travel", "expected a length >= 0 m"});
    }
    if (!o.zones.empty()) opt.zones = terrain::read_zones(o.zones, o.zone_field);
    analysis::RunoutReport r;
    try {
        r = analysis::analyze_runout(run, opt);
    } catch (const std::invalid_argument& e) {
        throw InputError(Diagnostic{(dir / "final_particles.csv").string(), 0, 0, o.groups.empty() && o.bed.empty() ? "" : "--groups, --bed", e.what()});
    }
    Json j = analysis::to_json(r);
    j["run"] = dir.string();
    write_file_atomically(dir / "analysis.json", j.dump(2) + "\n");
    for (const auto& note : r.notes) spdlog::warn("{}", note);
    if (o.json) {
        fmt::print("{}\n", j.dump(2));
        return 0;
    }
    auto shown = [](const std::optional<double>& v) { return v ? fmt::format("{:.3f}", *v) : std::string("undefined"); };
    auto point = [](const Vec3& p) { return fmt::format("({:.1f}, {:.1f}, {:.1f})", p.x, p.y, p.z); };
    fmt::print("{}: {} particles in the moving mass ({:.4g} t), {} moved farther than {:.3g} m\n", dir.string(), r.source_particles, r.source_mass / 1000,
               r.moved_particles, r.min_travel);
    if (r.direction) {
        const double az = std::atan2(r.direction->x, r.direction->y) * 180 / std::numbers::pi;
        fmt::print("  travel toward azimuth {:.1f} deg: runout {:.2f} m (rear of the source to the deposit's distal edge), front {:.2f} m, "
                   "largest horizontal travel {:.2f} m\n",
                   az < 0 ? az + 360 : az, r.runout, r.front_travel, r.max_horizontal_travel);
        fmt::print("  deposit {:.2f} m long, {:.2f} m wide; run-up {:.2f} m\n", r.deposit_length, r.deposit_width, r.runup);
    }
    fmt::print("  P_h {} P_d {}: apparent friction H/L = {}\n", point(r.highest_source_point), point(r.distal_deposit_point), shown(r.apparent_friction));
    fmt::print("  C_s {} C_d {}: equivalent friction = {}\n", point(r.source_centre), point(r.deposit_centre), shown(r.equivalent_friction));
    if (r.volume_amplification)
        fmt::print("  entrained {} bed particles ({:.4g} t): volume amplification {:.3f}\n", r.entrained_particles, r.entrained_mass / 1000,
                   *r.volume_amplification);
    for (const auto& g : r.groups)
        fmt::print("  group {}: mean speed peaks at {:.3g} m/s (t = {:.3g} s), max speed {:.3g} m/s (t = {:.3g} s), {}\n", g.group, g.peak_mean_speed,
                   g.time_of_peak_mean_speed, g.peak_max_speed, g.time_of_peak_max_speed,
                   g.stop_time ? fmt::format("stopped at {:.3g} s", *g.stop_time)
                               : std::string(g.peak_mean_speed > 0 ? "still moving at the end" : "never moved"));
    for (const auto& [name, f] : r.zone_fractions) fmt::print("  zone {}: {:.1f} % of the deposit's mass\n", name, 100 * f);
    fmt::print("  wrote {}\n", (dir / "analysis.json").string());
    return 0;
}

int report_command(const ReportCommandOptions& o) {
    io::ReportOptions opt;
    if (!o.observed.empty()) opt.observed = o.observed;
    opt.min_thickness = o.min_thickness;
    opt.html = o.out;
    io::ReportResult r;
    try {
        r = io::write_report(o.dir, opt);
    } catch (const std::runtime_error& e) {
        if (dynamic_cast<const InputError*>(&e) || dynamic_cast<const OutputError*>(&e)) throw;
        throw InputError(Diagnostic{o.dir, 0, 0, "", e.what()});  // no python3 with matplotlib, or a plot that failed
    }
    for (const auto& s : r.skipped) spdlog::info("not shown: {}", s);
    fmt::print("wrote {} ({} figures inlined)\n", r.html.string(), r.images.size());
    return 0;
}

}  // namespace talus::cli
