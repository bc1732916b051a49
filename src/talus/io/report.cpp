#include "talus/io/report.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <sstream>

#include "talus/analysis/runout.hpp"
#include "talus/core/error.hpp"
#include "talus/core/files.hpp"
#include "talus/core/json.hpp"
#include "talus/io/plot.hpp"
#include "talus/io/table.hpp"
#include "talus/terrain/raster.hpp"

namespace fs = std::filesystem;

namespace talus::io {

namespace {

std::string html_escape(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out;
}

/// A long-format table (series,x,y) for report_series.py.
struct Curves {
    std::string csv = "series,x,y\n";
    int series = 0;
    void add(const std::string& name, const std::vector<double>& x, const std::vector<double>& y) {
        ++series;
        for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) csv += fmt::format("{},{:.10g},{:.10g}\n", name, x[i], y[i]);
    }
};

struct Figure {
    std::string file, caption;
};

std::string shown(const Json& v, const char* unit = "") {
    if (v.is_number_float()) return fmt::format("{:.4g}{}", v.get<double>(), unit);
    if (v.is_number()) return fmt::format("{}{}", v.get<long long>(), unit);
    if (v.is_string()) return v.get<std::string>();
    if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
    return "&mdash;";
}

}  // namespace

std::string base64(const std::string& bytes) {
    static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        const auto b0 = static_cast<unsigned char>(bytes[i]);
        const auto b1 = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0u;
        const auto b2 = i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0u;
        const unsigned v = (b0 << 16) | (b1 << 8) | b2;
        out += digits[(v >> 18) & 63];
        out += digits[(v >> 12) & 63];
        out += i + 1 < bytes.size() ? digits[(v >> 6) & 63] : '=';
        out += i + 2 < bytes.size() ? digits[v & 63] : '=';
    }
    return out;
}

ReportResult write_report(const fs::path& dir, const ReportOptions& o) {
    if (!fs::exists(dir / "summary.json") || !fs::exists(dir / "history.csv"))
        throw InputError(Diagnostic{dir.string(), 0, 0, "", "has no summary.json and history.csv; expected the output directory of a talus run"});
    std::ifstream sin(dir / "summary.json");
    const Json summary = Json::parse(sin, nullptr, false);
    if (summary.is_discarded()) throw InputError(Diagnostic{(dir / "summary.json").string(), 0, 0, "", "is not valid JSON; expected a talus run's summary"});
    ReportResult res;
    res.html = o.html.empty() ? dir / "report.html" : o.html;
    std::vector<Figure> figures;
    auto plot = [&](const std::string& script, const std::string& name, const std::string& table, const std::vector<std::string>& args,
                    const std::string& caption) {
        const fs::path png = dir / fmt::format("report_{}.png", name);
        run_plot_script(script, png, table, args);
        res.images.push_back(png);
        figures.push_back({png.filename().string(), caption});
    };

    // Speeds: each group's mean and fastest particle (kinematics.csv), and the monitors.
    const NumericTable history = read_numeric_table(dir / "history.csv", {"time", "mean_speed", "max_speed"});
    analysis::RunRecord run;
    bool have_run = fs::exists(dir / "final_particles.csv");
    if (have_run) run = analysis::read_run(dir);
    std::vector<fs::path> monitor_files;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename().string().rfind("monitor_", 0) == 0 && e.path().extension() == ".csv") monitor_files.push_back(e.path());
    std::sort(monitor_files.begin(), monitor_files.end());
    std::vector<std::pair<std::string, NumericTable>> monitors;  // read once, for the speed and the friction figures
    for (const auto& m : monitor_files) {
        try {
            monitors.emplace_back(m.stem().string(), read_numeric_table(m, {"time", "speed"}));
        } catch (const InputError& e) {  // a monitor with undefined values (a law's mu before the first contact)
            res.skipped.push_back(fmt::format("{}: {}", m.filename().string(), e.what()));
        }
    }
    {
        Curves c;
        if (have_run && !run.kinematics.empty()) {
            std::map<std::string, std::array<std::vector<double>, 3>> by;
            std::vector<std::string> order;
            for (const auto& r : run.kinematics) {
                if (!by.count(r.group)) order.push_back(r.group);
                auto& s = by[r.group];
                s[0].push_back(r.time);
                s[1].push_back(r.mean_speed);
                s[2].push_back(r.max_speed);
            }
            for (const auto& g : order) {
                c.add(g + " mean", by[g][0], by[g][1]);
                c.add(g + " fastest", by[g][0], by[g][2]);
            }
        } else {
            c.add("mean", history.column("time"), history.column("mean_speed"));
            c.add("fastest", history.column("time"), history.column("max_speed"));
        }
        for (const auto& [name, t] : monitors) c.add(name, t.column("time"), t.column("speed"));
        plot("report_series", "speed", c.csv, {"speed", "time [s]", "speed [m/s]"},
             "Speed over time: each group's mean and its fastest particle (kinematics.csv), and each monitor.");
    }
    // The energy budget: what gravity released, and where it went.
    if (history.has("kinetic_energy") && history.has("potential_energy")) {
        Curves c;
        const auto& t = history.column("time");
        const auto& pot = history.column("potential_energy");
        std::vector<double> released(pot.size());
        for (std::size_t i = 0; i < pot.size(); ++i) released[i] = pot.front() - pot[i];
        c.add("potential released", t, released);
        std::vector<double> sum(t.size(), 0.0);
        for (const char* name : {"kinetic_energy", "elastic_energy", "friction_dissipated", "damping_dissipated"}) {
            if (!history.has(name)) continue;
            const auto& col = history.column(name);
            c.add(name, t, col);
            for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += col[i];
        }
        c.add("kinetic + elastic + dissipated", t, sum);
        plot("report_series", "energy", c.csv, {"energy budget", "time [s]", "energy [J]"},
             "Energy budget (history.csv): the potential energy released beside the kinetic and elastic energy and what friction and damping "
             "dissipated; their sum follows the released energy when the budget closes.");
    } else {
        res.skipped.push_back("energy: history.csv has no energy columns");
    }
    // The force on the ground.
    if (fs::exists(dir / "forces.csv")) {
        const NumericTable f = read_numeric_table(dir / "forces.csv", {"time", "fx", "fy", "fz"});
        Curves c;
        for (const char* k : {"fx", "fy", "fz"}) c.add(k, f.column("time"), f.column(k));
        for (const char* k : {"fx_momentum", "fy_momentum", "fz_momentum"})
            if (f.has(k)) c.add(k, f.column("time"), f.column(k));
        plot("report_series", "forces", c.csv, {"force on the ground", "time [s]", "force [N]"},
             "The force of the moving material on the ground (forces.csv: interval means), beside the momentum balance m g - dP/dt.");
    } else {
        res.skipped.push_back("forces: the run wrote no forces.csv (an older talus)");
    }
    // Friction: the monitors' friction law values, and the apparent basal friction.
    {
        Curves c;
        for (const auto& [name, t] : monitors)
            if (t.has("friction")) c.add(name, t.column("time"), t.column("friction"));
        if (fs::exists(dir / "forces.csv")) {
            const NumericTable f = read_numeric_table(dir / "forces.csv", {"time"});
            if (f.has("apparent_friction")) c.add("apparent basal friction (Eq. 2)", f.column("time"), f.column("apparent_friction"));
        }
        if (c.series > 0)
            plot("report_series", "friction", c.csv, {"friction", "time [s]", "friction coefficient"},
                 "Friction: the friction law's value at each monitor, and the apparent basal friction of seed 004 Eq. 2 where a slope is given.");
        else
            res.skipped.push_back("friction: no monitor carries a friction law and no slope was given");
    }
    // The deposit map, with the observed outline.
    if (fs::exists(dir / "deposit_thickness.tif")) {
        const terrain::Raster t = terrain::read_raster(dir / "deposit_thickness.tif");
        std::optional<terrain::Raster> obs;
        if (o.observed) obs = terrain::read_raster(*o.observed);
        std::string csv = obs ? "x,y,thickness,observed\n" : "x,y,thickness\n";
        for (int r = 0; r < t.rows; ++r)
            for (int col = 0; col < t.cols; ++col) {
                const double x = t.x_center(col), y = t.y_center(r), v = t.at(col, r);
                csv += fmt::format("{:.10g},{:.10g},{}", x, y, t.is_nodata(v) ? std::string() : fmt::format("{:.6g}", v));
                if (obs) {
                    const double ov = obs->sample(x, y);
                    csv += std::isfinite(ov) ? fmt::format(",{:.6g}", ov) : std::string(",");
                }
                csv += "\n";
            }
        plot("report_map", "deposit", csv, {"deposit thickness", fmt::format("{}", o.min_thickness)},
             obs ? fmt::format("Deposit thickness (deposit_thickness.tif), with the outline of the observed deposit ({}) thicker than {:g} m.",
                               o.observed->filename().string(), o.min_thickness)
                 : "Deposit thickness (deposit_thickness.tif).");
    } else {
        res.skipped.push_back("deposit map: the run has no terrain, so no deposit_thickness.tif");
    }

    // The page.
    std::string rows;
    auto row = [&](const std::string& k, const std::string& v) { rows += fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", html_escape(k), v); };
    row("scenario", html_escape(summary.value("scenario", std::string())));
    row("method, dimension", fmt::format("{}, {}D", html_escape(summary.value("method", std::string())), summary.value("dimension", 3)));
    row("particles", shown(summary.value("particles", Json())));
    row("simulated time", shown(summary.value("simulated_time", Json()), " s"));
    row("stopped by", html_escape(summary.value("stopped_by", std::string())));
    row("time step", shown(summary.value("dt", Json()), " s"));
    row("steps", shown(summary.value("steps", Json())));
    row("wall time (threads)", fmt::format("{} ({})", shown(summary.value("wall_seconds", Json()), " s"), shown(summary.value("threads", Json()))));
    row("particle-steps per second", shown(summary.value("particle_steps_per_second", Json())));
    std::string figures_rows;
    if (have_run) {
        try {
            const Json a = analysis::to_json(analysis::analyze_runout(run, {}));
            auto fig = [&](const std::string& k, const Json& v, const char* unit) { figures_rows += fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", k, shown(v, unit)); };
            fig("runout (rear of the source to the distal deposit edge)", a["runout_m"], " m");
            fig("front travel", a["front_travel_m"], " m");
            fig("largest horizontal travel", a["max_horizontal_travel_m"], " m");
            fig("deposit length", a["deposit"]["length_m"], " m");
            fig("deposit width", a["deposit"]["width_m"], " m");
            fig("run-up", a["runup_m"], " m");
            fig("apparent friction H/L", a["apparent_friction"], "");
            fig("equivalent friction (centres of mass)", a["equivalent_friction"], "");
            for (const auto& g : a["groups"])
                fig(fmt::format("group {}: peak mean speed, stop time", html_escape(g["group"].get<std::string>())),
                    Json(fmt::format("{} m/s at {} s, {}", shown(g["peak_mean_speed"]), shown(g["time_of_peak_mean_speed"]),
                                     g["stop_time"].is_null() ? std::string("still moving at the end") : "stopped at " + shown(g["stop_time"]) + " s")),
                    "");
        } catch (const std::exception& e) {
            figures_rows += fmt::format("<tr><td colspan=\"2\">no runout figures: {}</td></tr>\n", html_escape(e.what()));
        }
    }
    if (summary.contains("deposit") && summary["deposit"].contains("volume_method")) {
        const Json& v = summary["deposit"]["volume_method"];
        figures_rows += fmt::format("<tr><th>deposit area, volume, max thickness</th><td>{} m&sup2;, {} m&sup3;, {} m</td></tr>\n", shown(v.value("area_m2", Json())),
                                    shown(v.value("volume_m3", Json())), shown(v.value("max_thickness_m", Json())));
    }
    std::string images;
    for (const Figure& f : figures)
        images += fmt::format("<figure><img alt=\"{0}\" src=\"data:image/png;base64,{1}\"><figcaption>{2}</figcaption></figure>\n", html_escape(f.file),
                              base64(read_file(dir / f.file)), html_escape(f.caption));
    std::string skipped;
    for (const auto& s : res.skipped) skipped += fmt::format("<li>{}</li>\n", html_escape(s));
    const std::string title = fmt::format("talus run: {}", html_escape(fs::absolute(dir).filename().string()));
    const std::string page = fmt::format(R"(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{0}</title>
<style>
body {{ font-family: sans-serif; margin: 2em auto; max-width: 60em; color: #222; }}
table {{ border-collapse: collapse; margin-bottom: 1.5em; }}
th, td {{ text-align: left; padding: 0.25em 1em 0.25em 0; border-bottom: 1px solid #ddd; vertical-align: top; }}
th {{ font-weight: normal; color: #555; }}
figure {{ margin: 1.5em 0; }}
img {{ max-width: 100%; border: 1px solid #eee; }}
figcaption {{ font-size: 0.9em; color: #555; }}
</style>
</head>
<body>
<h1>{0}</h1>
<h2>The run</h2>
<table>
{1}</table>
<h2>What it did</h2>
<table>
{2}</table>
<h2>Figures</h2>
{3}{4}<p>Written by talus report from the run's files (docs/analysis.md).</p>
<script>
window.addEventListener("load", function () {{
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; ++i) if (imgs[i].complete && imgs[i].naturalWidth > 0) ++ok;
  document.body.setAttribute("data-images-loaded", ok + "/" + imgs.length);
}});
</script>
</body>
</html>
)",
                                         title, rows, figures_rows, images, skipped.empty() ? "" : "<h3>Not shown</h3>\n<ul>\n" + skipped + "</ul>\n");
    write_file_atomically(res.html, page);
    return res;
}

}  // namespace talus::io
