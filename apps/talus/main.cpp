// talus: landslide runout simulation. Subcommands: run, check, srm, lab, friction, traction-length, cracks, terrain, info.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <omp.h>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <spdlog/version.h>
#include <toml++/toml.h>

#include "talus/build_info.hpp"

#include "talus/analysis/cracks.hpp"
#ifdef TALUS_HAVE_CUDA
#include "talus/backend/cuda.hpp"
#endif
#include "talus/core/error.hpp"
#include "talus/core/files.hpp"
#include "talus/core/interrupt.hpp"
#include "talus/core/log.hpp"
#include "talus/run/run.hpp"
#include "talus/scenario/build.hpp"
#include "talus/scenario/default_scenario.hpp"
#include "talus/geometry/mesh.hpp"
#include "talus/calibrate/lab_tests.hpp"
#include "talus/friction/law.hpp"
#include "talus/core/units.hpp"
#include "talus/core/json.hpp"
#include "talus/io/plot.hpp"
#include "talus/io/vtk.hpp"
#include "talus/stability/strength_reduction.hpp"
#include "talus/stability/traction_length.hpp"
#include "talus/terrain/heightfield.hpp"
#include "talus/terrain/raster.hpp"

namespace fs = std::filesystem;
using namespace talus;

namespace {

scenario::Scenario load(const std::string& file) {
    if (file.empty()) {
        spdlog::info("no scenario given: running the embedded default scenario (a small Cidu-like dip-slope slide in stages; see `talus run --print-default`)");
        return scenario::parse_scenario_text(scenario::embedded_scenario_text(), "<embedded>", fs::current_path());
    }
    return scenario::parse_scenario_file(file);
}

int print_info() {
    fmt::print("talus {} (commit {}, {} build, {})\n", TALUS_VERSION, TALUS_GIT_COMMIT, TALUS_BUILD_TYPE, TALUS_COMPILER);
#ifdef TALUS_HAVE_CUDA
    fmt::print("backends: cpu (OpenMP {}), cuda (compiled for sm_90)\n", _OPENMP);
    const int devices = cuda::device_count();
    if (devices == 0) fmt::print("CUDA devices: none found\n");
    for (int d = 0; d < devices; ++d) fmt::print("CUDA device {}: {}\n", d, cuda::device_description(d));
#else
    fmt::print("backends: cpu (OpenMP {}); cuda not compiled (configure with -DTALUS_CUDA=ON)\n", _OPENMP);
#endif
    fmt::print("OpenMP threads available: {} (cores: {})\n", omp_get_max_threads(), omp_get_num_procs());
    fmt::print("methods: dem (3D spheres, 2D disks)\n");
    fmt::print("dependencies: toml++ {}.{}.{}, CLI11 {}, spdlog {}.{}.{}, fmt {}.{}.{}, GDAL {}\n", TOML_LIB_MAJOR, TOML_LIB_MINOR, TOML_LIB_PATCH,
               CLI11_VERSION, SPDLOG_VER_MAJOR, SPDLOG_VER_MINOR, SPDLOG_VER_PATCH, FMT_VERSION / 10000, FMT_VERSION / 100 % 100,
               FMT_VERSION % 100, terrain::gdal_version());
    return 0;
}

/// `talus terrain`: what talus makes of a raster, optionally exported for inspection.
int terrain_command(const std::string& file, double cell, const std::string& stl, const std::string& vtk) {
    // As terrain.cell_size: the cell size of a raster without georeference, else a resampling.
    terrain::Raster dem = terrain::read_raster(file, 1, cell > 0 ? std::optional<double>(cell) : std::nullopt);
    if (cell > 0 && dem.georeferenced) dem = terrain::resample(dem, cell);
    const auto mesh = terrain::heightfield_mesh(dem, file);
    double zmin = 1e300, zmax = -1e300, steepest = 0;
    long nodata = 0;
    for (double z : dem.values) {
        if (dem.is_nodata(z)) { ++nodata; continue; }
        zmin = std::min(zmin, z);
        zmax = std::max(zmax, z);
    }
    for (const auto& t : mesh.triangles) {
        const Vec3 n = normalized(cross(mesh.vertices[static_cast<std::size_t>(t[1])] - mesh.vertices[static_cast<std::size_t>(t[0])],
                                        mesh.vertices[static_cast<std::size_t>(t[2])] - mesh.vertices[static_cast<std::size_t>(t[0])]));
        steepest = std::max(steepest, std::acos(std::clamp(n.z, -1.0, 1.0)) * 180 / 3.14159265358979);
    }
    fmt::print("{}: {} x {} cells of {:.4g} x {:.4g} m, x {:.2f} .. {:.2f}, y {:.2f} .. {:.2f}\n", file, dem.cols, dem.rows, dem.dx,
               -dem.dy, dem.xmin(), dem.xmax(), dem.ymin(), dem.ymax());
    fmt::print("  elevation {:.2f} .. {:.2f} m, {} nodata cells, {} facets, steepest facet {:.1f} deg\n", zmin, zmax, nodata,
               mesh.triangles.size(), steepest);
    if (!stl.empty()) {
        geometry::write_stl(stl, mesh);
        fmt::print("  wrote {}\n", stl);
    }
    if (!vtk.empty()) {
        io::write_mesh_vtp(vtk, mesh);
        fmt::print("  wrote {}\n", vtk);
    }
    return 0;
}

/// `talus srm`: factor of safety by strength reduction.
int srm_command(const std::string& file, stability::ReductionOptions opt, const std::string& reduce, bool json) {
    opt.friction = opt.bonds = opt.anchors = false;
    std::stringstream list(reduce);
    for (std::string item; std::getline(list, item, ',');) {
        if (item == "friction") opt.friction = true;
        else if (item == "bonds") opt.bonds = true;
        else if (item == "anchors") opt.anchors = true;
        else throw InputError(Diagnostic{"", 0, 0, "--reduce", fmt::format("unknown strength \"{}\"; expected a list of friction, bonds, anchors", item)});
    }
    const auto sc = scenario::parse_scenario_file(file);
    const auto r = stability::strength_reduction(sc, opt);
    if (json) {
        fmt::print("{}\n", stability::to_json(r).dump(2));
        return 0;
    }
    fmt::print("factor,stable,reason,time_s,max_displacement_m,unbalanced_ratio\n");
    for (const auto& t : r.trials)
        fmt::print("{:.5f},{},{},{:.5g},{:.5g},{:.4g}\n", t.factor, t.stable ? "yes" : "no", t.reason, t.time, t.max_displacement, t.unbalanced_ratio);
    if (r.bracketed) fmt::print("factor of safety {:.3f} (stable at {:.4f}, fails at {:.4f})\n", r.factor_of_safety, r.stable_factor, r.failed_factor);
    else if (r.trials.size() == 1) fmt::print("factor of safety below {:.4f}: the slope fails at the smallest factor tried\n", r.failed_factor);
    else fmt::print("factor of safety above {:.4f}: the slope is stable at the largest factor tried\n", r.stable_factor);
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
            throw InputError(Diagnostic{"", 0, 0, "--normal-stress", fmt::format("\"{}\": {}; expected a stress > 0 such as \"2 MPa\"", text, q.value ? "not positive" : q.error)});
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
            fmt::print("uniaxial compression of \"{}\" ({} particles, {} bonds, {:.4g} x {:.4g} m):\n", opt.group, r.particles, r.bonds, r.width, r.height);
            fmt::print("  UCS {:.4g} MPa at axial strain {:.4g} %\n  Young's modulus {:.4g} GPa, Poisson's ratio {:.3f} (10-50 % of the peak)\n",
                       r.ucs / 1e6, 100 * r.peak_strain, r.young / 1e9, r.poisson);
            fmt::print("  {} after the peak; bonds broken: {} in tension, {} in shear\n", r.softened ? "softened" : "did not soften within --max-strain",
                       r.broken_tension, r.broken_shear);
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
                fmt::print("direct shear of \"{}\" at {:.4g} MPa normal stress: peak {:.4g} MPa at {:.3g} m, residual {:.4g} MPa\n", opt.group, sn / 1e6,
                           r.peak / 1e6, r.peak_displacement, r.residual / 1e6);
            }
        }
        if (json) j["direct_shear"] = rows;
    }
    if (json) fmt::print("{}\n", j.dump(2));
    return 0;
}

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
            throw InputError(Diagnostic{file, 0, 0, "friction_law", fmt::format("no [[friction_law]] named \"{}\"; the scenario has: {}", law_name,
                                                                                names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", ")))});
    } else if (!friction::preset(name, law)) {
        throw InputError(Diagnostic{"", 0, 0, "LAW", fmt::format("no friction law preset named \"{}\"; expected yigong (seed 001 Eq. 8), yigong_full (Eqs. 6 + 7) or SCENARIO.toml:NAME", name)});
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
            throw InputError(Diagnostic{"", 0, 0, "--plot", fmt::format("{} curves (V x sigma values) would not be readable; expected at most 24", vs.size() * ss.size())});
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

struct TractionOptions {
    stability::TractionInput input;
    std::string shape = "triangle", sweep, plot;
    std::vector<std::string> ties;
    bool json = false;
};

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
        std::string title = fmt::format("{} slope: alpha {:g} deg, beta {:g} deg, L0 {:g} m, unit weight {:g} kN/m3, S_p {:g}, c_p {:g}, S_r {:g}, c_r {:g} kPa, f_p {:g}, f_r {:g}",
                                        o.shape, o.input.alpha, o.input.beta, o.input.L0, o.input.unit_weight, o.input.Sp, o.input.cp, o.input.Sr, o.input.cr, o.input.fp, o.input.fr);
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
        fmt::print("warning: every block longer than {:.3g} m slides too (f_p = {:g} < tan(alpha)): the slope is unstable as a whole\n", *r.whole_slope_beyond, o.input.fp);
    return 0;
}

struct CrackCommand {
    std::string dir, link, min_length, after, mode = "tension", csv;
    bool json = false;
};

/// `talus cracks DIR`: cluster a run's bond breaks into crack traces, in the order they formed.
int cracks_command(const CrackCommand& o) {
    const fs::path dir = o.dir;
    const auto breaks = analysis::read_bond_breaks((dir / "bond_breaks.csv").string());
    // Defaults scale with the particles: link 2 mean diameters, minimum trace 5 diameters.
    double mean_radius = 0;
    if (o.link.empty() || o.min_length.empty()) {
        const fs::path table = dir / "final_particles.csv";
        std::ifstream in(table);
        if (!in) throw InputError(Diagnostic{table.string(), 0, 0, "--link, --min-length", "the defaults need the run's final_particles.csv; give both lengths instead"});
        std::string line;
        std::getline(in, line);
        std::size_t count = 0;
        while (std::getline(in, line)) {
            std::stringstream ss(line);
            std::string v;
            for (int k = 0; k <= 7 && std::getline(ss, v, ','); ++k) {}
            mean_radius += std::stod(v);
            ++count;
        }
        if (count == 0) throw InputError(Diagnostic{table.string(), 2, 0, "", "no particles"});
        mean_radius /= static_cast<double>(count);
    }
    analysis::CrackOptions opt;
    opt.link_distance = o.link.empty() ? 4 * mean_radius : values_of(o.link, Dimension::length, 1, "--link").at(0);
    opt.min_length = o.min_length.empty() ? 10 * mean_radius : values_of(o.min_length, Dimension::length, 1, "--min-length").at(0);
    if (!(opt.link_distance > 0) || !(opt.min_length > 0)) throw InputError(Diagnostic{"", 0, 0, "--link, --min-length", "expected lengths > 0 m"});
    opt.tension = o.mode != "shear";
    opt.shear = o.mode != "tension";
    if (!o.after.empty()) opt.after = values_of(o.after, Dimension::time, 1, "--after").at(0);
    const auto report = analysis::find_cracks(breaks, opt);
    std::string table = "crack,formed_at,started_at,breaks,length,centroid_x,centroid_y,centroid_z,dip_deg,end_a_x,end_a_y,end_a_z,end_b_x,end_b_y,end_b_z\n";
    for (std::size_t k = 0; k < report.cracks.size(); ++k) {
        const auto& c = report.cracks[k];
        table += fmt::format("{},{:.6g},{:.6g},{},{:.4g},{:.6g},{:.6g},{:.6g},{:.3g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", k + 1, c.formed_at, c.started_at,
                             c.breaks, c.length, c.centroid.x, c.centroid.y, c.centroid.z, c.dip_deg, c.end_a.x, c.end_a.y, c.end_a.z, c.end_b.x, c.end_b.y, c.end_b.z);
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

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"talus: landslide runout simulation (DEM)"};
    app.set_version_flag("--version", std::string("talus ") + TALUS_VERSION);
    app.require_subcommand(1);
    int verbosity = 1;
    app.add_flag_function("-q,--quiet", [&](std::int64_t) { verbosity = 0; }, "only warnings and errors");
    app.add_flag_function("-v,--verbose", [&](std::int64_t) { verbosity = 2; }, "debug messages");

    std::string scenario_file, out_dir, resume_dir;
    int threads = 0;
    bool overwrite = false, no_progress = false, print_default = false;
    double stop_at = -1;
    auto* run = app.add_subcommand("run", "run a scenario (without one: the embedded default scenario)");
    run->add_option("SCENARIO", scenario_file, "scenario TOML file")->check(CLI::ExistingFile);
    run->add_option("--threads", threads, "OpenMP threads (overrides simulation.threads; 0 = scenario or all cores)")->check(CLI::NonNegativeNumber);
    run->add_option("--out", out_dir, "output directory (overrides output.dir)");
    run->add_flag("--overwrite", overwrite, "replace an existing output directory");
    run->add_option("--resume", resume_dir, "continue the run in this output directory from its latest checkpoint")->check(CLI::ExistingDirectory);
    run->add_option("--stop-at", stop_at, "stop at this simulated time [s] and write a checkpoint (continue with --resume)");
    run->add_flag("--no-progress", no_progress, "no progress line");
    run->add_flag("--print-default", print_default, "print the embedded default scenario and exit");

    std::string check_file;
    int check_threads = 0;
    auto* check = app.add_subcommand("check", "validate a scenario without running it");
    check->add_option("SCENARIO", check_file, "scenario TOML file")->required()->check(CLI::ExistingFile);
    check->add_option("--threads", check_threads, "threads (as for run)");

    std::string terrain_file, terrain_stl, terrain_vtk;
    double terrain_cell = 0;
    auto* terr = app.add_subcommand("terrain", "describe a raster as the terrain talus builds from it; export it as STL or VTK");
    terr->add_option("RASTER", terrain_file, "any raster GDAL reads (GeoTIFF, ESRI ASCII grid, ...)")->required()->check(CLI::ExistingFile);
    terr->add_option("--cell-size", terrain_cell, "resample to this cell size [m] first (bilinear), as terrain.cell_size (for a raster without georeference: its cell size)")->check(CLI::PositiveNumber);
    terr->add_option("--stl", terrain_stl, "write the terrain mesh as binary STL");
    terr->add_option("--vtk", terrain_vtk, "write the terrain mesh as VTK PolyData (.vtp) with elevation");

    std::string srm_file, srm_reduce = "friction,bonds";
    bool srm_json = false;
    stability::ReductionOptions srm;
    auto* srm_cmd = app.add_subcommand("srm", "factor of safety by strength reduction: bisect the factor F that strengths are divided by");
    srm_cmd->add_option("SCENARIO", srm_file, "scenario TOML file (its [[stage]] tables are not used)")->required()->check(CLI::ExistingFile);
    srm_cmd->add_option("--min", srm.factor_min, "smallest factor tried")->capture_default_str();
    srm_cmd->add_option("--max", srm.factor_max, "largest factor tried")->capture_default_str();
    srm_cmd->add_option("--tolerance", srm.tolerance, "width of the final bracket")->capture_default_str()->check(CLI::PositiveNumber);
    srm_cmd->add_option("--time", srm.trial_time, "simulated time a trial may take [s] (default 10 x the fall time over the mass's height)")->check(CLI::PositiveNumber);
    srm_cmd->add_option("--ratio", srm.ratio_below, "equilibrium: unbalanced force ratio below this")->capture_default_str()->check(CLI::PositiveNumber);
    srm_cmd->add_option("--max-displacement", srm.max_displacement, "failure: a free particle moved more than this [m] (default its mean diameter)")->check(CLI::PositiveNumber);
    srm_cmd->add_option("--reduce", srm_reduce, "strengths divided by F: friction, bonds, anchors")->capture_default_str();
    srm_cmd->add_option("--threads", srm.threads, "threads (as for run)");
    srm_cmd->add_flag("--json", srm_json, "print the result as JSON");

    std::string lab_file, lab_tests = "all", lab_csv;
    std::vector<std::string> lab_normal;
    bool lab_json = false;
    calibrate::LabOptions lab;
    lab.threads = 0;  // the scenario's, else all cores
    auto* lab_cmd = app.add_subcommand("lab", "numerical laboratory tests of a bonded material: uniaxial compression, direct shear");
    lab_cmd->add_option("SCENARIO", lab_file, "scenario TOML file with the body and [[bond]] of the material")->required()->check(CLI::ExistingFile);
    lab_cmd->add_option("--group", lab.group, "the body's group: its material, fill and [[bond]] make the specimen")->required();
    lab_cmd->add_option("--test", lab_tests, "ucs, shear or all")->check(CLI::IsMember({"ucs", "shear", "all"}))->capture_default_str();
    lab_cmd->add_option("--normal-stress", lab_normal, "direct shear normal stress (repeat for several), e.g. \"1 MPa\"");
    lab_cmd->add_option("--size", lab.diameters_across, "specimen width in mean particle diameters")->capture_default_str()->check(CLI::Range(4.0, 200.0));
    lab_cmd->add_option("--strain-per-step", lab.strain_per_step, "loading: axial strain per step (shear: twice that, of the width)")->capture_default_str()->check(CLI::PositiveNumber);
    lab_cmd->add_option("--max-strain", lab.max_strain, "end uniaxial compression here if it has not softened")->capture_default_str()->check(CLI::PositiveNumber);
    lab_cmd->add_option("--csv", lab_csv, "write the curves to PREFIXucs.csv and PREFIXshear_<kPa>kPa.csv");
    lab_cmd->add_option("--threads", lab.threads, "threads (as for run)");
    lab_cmd->add_flag("--json", lab_json, "print the results as JSON");

    std::string fr_law, fr_d = "0", fr_v = "0", fr_sigma = "0", fr_plot;
    auto* fr_cmd = app.add_subcommand("friction", "evaluate a friction law: mu alone for single values, a CSV (d,v,sigma,mu) over ranges");
    fr_cmd->add_option("LAW", fr_law, "a preset, yigong (seed 001 Eq. 8) or yigong_full (Eqs. 6 + 7), or SCENARIO.toml:NAME for a [[friction_law]]")->required();
    fr_cmd->add_option("--d", fr_d, "slip distance [m], or FROM:TO:STEP; units may be given (\"50 cm\")")->capture_default_str();
    fr_cmd->add_option("--v", fr_v, "slip rate [m/s], or FROM:TO:STEP")->capture_default_str();
    fr_cmd->add_option("--sigma", fr_sigma, "normal stress [MPa], or FROM:TO:STEP; units may be given (\"500 kPa\")")->capture_default_str();
    fr_cmd->add_option("--plot", fr_plot, "write a PNG of mu against d for several V and sigma (default d 0-20 m, V 0.1/1/10/50 m/s, sigma 0.5/1.5/5 MPa)");

    TractionOptions tl;
    auto* tl_cmd = app.add_subcommand("traction-length", "lateral length of traction instability of a slope cut at its toe (seed 002, Eqs. 1-10)");
    tl_cmd->add_option("--alpha", tl.input.alpha, "bedding dip [deg]")->required();
    tl_cmd->add_option("--beta", tl.input.beta, "excavation slope angle [deg]")->required();
    tl_cmd->add_option("--L0", tl.input.L0, "width of the weakened zone [m]")->required();
    tl_cmd->add_option("--unit-weight", tl.input.unit_weight, "average unit weight of the overlying strata [kN/m3], consistent with strengths in kPa")->required();
    tl_cmd->add_option("--Sp", tl.input.Sp, "natural tensile strength [kPa]")->required();
    tl_cmd->add_option("--cp", tl.input.cp, "natural cohesion [kPa]")->required();
    tl_cmd->add_option("--fp", tl.input.fp, "natural friction coefficient")->required();
    tl_cmd->add_option("--Sr", tl.input.Sr, "disturbed tensile strength [kPa]")->required();
    tl_cmd->add_option("--cr", tl.input.cr, "disturbed cohesion [kPa]")->required();
    tl_cmd->add_option("--fr", tl.input.fr, "disturbed friction coefficient")->required();
    tl_cmd->add_option("--shape", tl.shape, "triangle (Eq. 9) or trapezoid (Eq. 10: behind the crest the ground parallels the bedding)")->check(CLI::IsMember({"triangle", "trapezoid"}))->capture_default_str();
    tl_cmd->add_option("--h", tl.input.h, "trapezoid: the crest's height above the sliding plane [m]");
    tl_cmd->add_option("--x0", tl.input.x0, "trapezoid: the crest's abscissa along the bedding [m] (h = x0 tan(beta - alpha); give either)");
    tl_cmd->add_flag("--json", tl.json, "print {\"L_H\", \"branch\", \"unstable_from\", \"whole_slope_beyond\", \"A\": [...]} (and \"C\" for the trapezoid)");
    tl_cmd->add_option("--sweep", tl.sweep, "NAME=FROM:TO:STEP: a CSV of L_H over one input (alpha, beta, L0, unit-weight, Sp, cp, fp, Sr, cr, fr, h, x0)");
    tl_cmd->add_option("--tie", tl.ties, "NAME=K with --sweep: NAME follows the swept input, NAME = K x its value (repeatable)");
    tl_cmd->add_option("--plot", tl.plot, "with --sweep: write a PNG of L_H against the swept input");

    CrackCommand cr;
    auto* cr_cmd = app.add_subcommand("cracks", "cluster a run's bond breaks (bond_breaks.csv) into crack traces, in the order they formed");
    cr_cmd->add_option("DIR", cr.dir, "output directory of a run with bonds")->required()->check(CLI::ExistingDirectory);
    cr_cmd->add_option("--link", cr.link, "breaks closer than this are one crack (default 2 mean particle diameters)");
    cr_cmd->add_option("--min-length", cr.min_length, "a cluster is a crack once its trace is this long (default 5 mean diameters)");
    cr_cmd->add_option("--after", cr.after, "only breaks at or after this time (e.g. the start of a stage), in s");
    cr_cmd->add_option("--mode", cr.mode, "which breaks count: tension, shear or all")->check(CLI::IsMember({"tension", "shear", "all"}))->capture_default_str();
    cr_cmd->add_option("--csv", cr.csv, "write the cracks as CSV to this file");
    cr_cmd->add_flag("--json", cr.json, "print the cracks as JSON");

    app.add_subcommand("info", "print the build: version, backends, threads, dependencies");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : 2;
    }
    configure_logging(verbosity);
    // Ctrl-C and SIGTERM: a run stops with a checkpoint; anything else stops where it is, having
    // written nothing half (every file goes to a temporary name first).
    const InterruptHandlers handlers;
    try {
        if (app.got_subcommand("info")) return print_info();
        if (app.got_subcommand("cracks")) return cracks_command(cr);
        if (app.got_subcommand("traction-length")) return traction_command(tl);
        if (app.got_subcommand("friction")) return friction_command(fr_law, fr_d, fr_v, fr_sigma, fr_plot);
        if (app.got_subcommand("lab")) return lab_command(lab_file, lab, lab_tests, lab_normal, lab_csv, lab_json);
        if (app.got_subcommand("srm")) return srm_command(srm_file, srm, srm_reduce, srm_json);
        if (app.got_subcommand("terrain")) return terrain_command(terrain_file, terrain_cell, terrain_stl, terrain_vtk);
        if (app.got_subcommand("check")) {
            const auto sc = scenario::parse_scenario_file(check_file);
            const auto built = scenario::build_simulation(sc, scenario::resolve_threads(check_threads, sc.simulation.threads));
            fmt::print("{}: ok\n  {} particles in {} bodies, {} walls, {} contact classes\n  dt = {:.4g} s ({}, critical {:.4g} s), duration {} s\n",
                       check_file, built.solver.particles.size(), built.scene.bodies.size(), built.solver.planes.size() + built.solver.meshes.size(),
                       built.solver.class_count(), built.solver.settings.dt, built.scene.dt_auto ? "auto" : "given", built.scene.critical_dt,
                       sc.simulation.duration);
            for (const auto& b : built.scene.bodies)
                fmt::print("  body {}: {} fill, {} particles, porosity {:.3f}{}; volume {:.4g} m3 from the region, {:.4g} m3 from the particles "
                           "(solid {:.4g} m3 / (1 - porosity)); largest overlap {:.2g} % of a radius; {} particles removed by the fill\n",
                           b.name, b.fill, b.particles, b.porosity, b.porosity_target ? fmt::format(" (target {:.3f})", *b.porosity_target) : "",
                           b.region_volume, b.volume_from_particles, b.particle_volume, 100 * b.max_overlap, b.removed);
            return 0;
        }
        if (print_default) {
            std::fputs(scenario::embedded_scenario_text(), stdout);
            return 0;
        }
        run::RunOptions opt;
        opt.threads = threads;
        opt.overwrite = overwrite;
        opt.progress = !no_progress;
        if (!out_dir.empty()) opt.output_dir = out_dir;
        if (stop_at > 0) opt.stop_at = stop_at;
        const run::RunResult res = resume_dir.empty() ? run::run_scenario(load(scenario_file), opt) : run::resume_run(resume_dir, opt);
        spdlog::info("results in {}", res.dir.string());
        return res.interrupted ? exit_code::interrupted : exit_code::ok;
    } catch (const InputError& e) {
        for (const auto& d : e.diagnostics()) fmt::print(stderr, "error: {}\n", d.format());
        return exit_code::bad_input;
    } catch (const SimulationError& e) {
        fmt::print(stderr, "error: simulation failed: {}\n", e.what());
        return exit_code::numerical;
    } catch (const OutputError& e) {
        fmt::print(stderr, "error: {}\n", e.what());
        return exit_code::write_failed;
    } catch (const Interrupted&) {
        fmt::print(stderr, "interrupted: stopped before the run began; nothing was written\n");
        return exit_code::interrupted;
    } catch (const std::bad_alloc&) {
        fmt::print(stderr, "error: out of memory; expected a smaller model (fewer or larger particles, a coarser terrain)\n");
        return exit_code::internal;
    } catch (const std::exception& e) {
        fmt::print(stderr, "error: {}\n", e.what());
        return exit_code::internal;
    }
}
