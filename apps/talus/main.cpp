// talus: landslide runout simulation. Parses the command line and dispatches to the subcommands
// (commands.hpp): run, check, srm, lab, friction, traction-length, cracks, terrain, info.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fmt/format.h>

#include "commands.hpp"
#include "talus/core/error.hpp"
#include "talus/core/interrupt.hpp"
#include "talus/core/log.hpp"
#include "talus/scenario/default_scenario.hpp"

using namespace talus;
using namespace talus::cli;

int main(int argc, char** argv) {
    CLI::App app{"talus: landslide runout simulation (DEM)"};
    app.set_version_flag("--version", std::string("talus ") + TALUS_VERSION);
    app.require_subcommand(1);
    int verbosity = 1;
    app.add_flag_function(
        "-q,--quiet", [&](std::int64_t) { verbosity = 0; }, "only warnings and errors");
    app.add_flag_function(
        "-v,--verbose", [&](std::int64_t) { verbosity = 2; }, "debug messages");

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
    std::string device = "cpu";
    run->add_option("--device", device, "where the steps run: cpu, or cuda (SPH scenarios, in a CUDA build)")->check(CLI::IsMember({"cpu", "cuda"}));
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
    terr->add_option("--cell-size", terrain_cell,
                     "resample to this cell size [m] first (bilinear), as terrain.cell_size (for a raster without georeference: its cell size)")
        ->check(CLI::PositiveNumber);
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
    srm_cmd->add_option("--time", srm.trial_time, "simulated time a trial may take [s] (default 10 x the fall time over the mass's height)")
        ->check(CLI::PositiveNumber);
    srm_cmd->add_option("--ratio", srm.ratio_below, "equilibrium: unbalanced force ratio below this")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    srm_cmd->add_option("--max-displacement", srm.max_displacement, "failure: a free particle moved more than this [m] (default its mean diameter)")
        ->check(CLI::PositiveNumber);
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
    lab_cmd->add_option("--size", lab.diameters_across, "specimen width in mean particle diameters")
        ->capture_default_str()
        ->check(CLI::Range(4.0, 200.0));
    lab_cmd->add_option("--strain-per-step", lab.strain_per_step, "loading: axial strain per step (shear: twice that, of the width)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    lab_cmd->add_option("--max-strain", lab.max_strain, "end uniaxial compression here if it has not softened")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    lab_cmd->add_option("--csv", lab_csv, "write the curves to PREFIXucs.csv and PREFIXshear_<kPa>kPa.csv");
    lab_cmd->add_option("--threads", lab.threads, "threads (as for run)");
    lab_cmd->add_flag("--json", lab_json, "print the results as JSON");

    std::string fr_law, fr_d = "0", fr_v = "0", fr_sigma = "0", fr_plot;
    auto* fr_cmd = app.add_subcommand("friction", "evaluate a friction law: mu alone for single values, a CSV (d,v,sigma,mu) over ranges");
    fr_cmd->add_option("LAW", fr_law, "a preset, yigong (seed 001 Eq. 8) or yigong_full (Eqs. 6 + 7), or SCENARIO.toml:NAME for a [[friction_law]]")
        ->required();
    fr_cmd->add_option("--d", fr_d, "slip distance [m], or FROM:TO:STEP; units may be given (\"50 cm\")")->capture_default_str();
    fr_cmd->add_option("--v", fr_v, "slip rate [m/s], or FROM:TO:STEP")->capture_default_str();
    fr_cmd->add_option("--sigma", fr_sigma, "normal stress [MPa], or FROM:TO:STEP; units may be given (\"500 kPa\")")->capture_default_str();
    fr_cmd->add_option("--plot", fr_plot,
                       "write a PNG of mu against d for several V and sigma (default d 0-20 m, V 0.1/1/10/50 m/s, sigma 0.5/1.5/5 MPa)");

    TractionOptions tl;
    auto* tl_cmd = app.add_subcommand("traction-length", "lateral length of traction instability of a slope cut at its toe (seed 002, Eqs. 1-10)");
    tl_cmd->add_option("--alpha", tl.input.alpha, "bedding dip [deg]")->required();
    tl_cmd->add_option("--beta", tl.input.beta, "excavation slope angle [deg]")->required();
    tl_cmd->add_option("--L0", tl.input.L0, "width of the weakened zone [m]")->required();
    tl_cmd->add_option("--unit-weight", tl.input.unit_weight, "average unit weight of the overlying strata [kN/m3], consistent with strengths in kPa")
        ->required();
    tl_cmd->add_option("--Sp", tl.input.Sp, "natural tensile strength [kPa]")->required();
    tl_cmd->add_option("--cp", tl.input.cp, "natural cohesion [kPa]")->required();
    tl_cmd->add_option("--fp", tl.input.fp, "natural friction coefficient")->required();
    tl_cmd->add_option("--Sr", tl.input.Sr, "disturbed tensile strength [kPa]")->required();
    tl_cmd->add_option("--cr", tl.input.cr, "disturbed cohesion [kPa]")->required();
    tl_cmd->add_option("--fr", tl.input.fr, "disturbed friction coefficient")->required();
    tl_cmd->add_option("--shape", tl.shape, "triangle (Eq. 9) or trapezoid (Eq. 10: behind the crest the ground parallels the bedding)")
        ->check(CLI::IsMember({"triangle", "trapezoid"}))
        ->capture_default_str();
    tl_cmd->add_option("--h", tl.input.h, "trapezoid: the crest's height above the sliding plane [m]");
    tl_cmd->add_option("--x0", tl.input.x0, "trapezoid: the crest's abscissa along the bedding [m] (h = x0 tan(beta - alpha); give either)");
    tl_cmd->add_flag("--json", tl.json,
                     "print {\"L_H\", \"branch\", \"unstable_from\", \"whole_slope_beyond\", \"A\": [...]} (and \"C\" for the trapezoid)");
    tl_cmd->add_option("--sweep", tl.sweep,
                       "NAME=FROM:TO:STEP: a CSV of L_H over one input (alpha, beta, L0, unit-weight, Sp, cp, fp, Sr, cr, fr, h, x0)");
    tl_cmd->add_option("--tie", tl.ties, "NAME=K with --sweep: NAME follows the swept input, NAME = K x its value (repeatable)");
    tl_cmd->add_option("--plot", tl.plot, "with --sweep: write a PNG of L_H against the swept input");

    CrackCommand cr;
    auto* cr_cmd = app.add_subcommand("cracks", "cluster a run's bond breaks (bond_breaks.csv) into crack traces, in the order they formed");
    cr_cmd->add_option("DIR", cr.dir, "output directory of a run with bonds")->required()->check(CLI::ExistingDirectory);
    cr_cmd->add_option("--link", cr.link, "breaks closer than this are one crack (default 2 mean particle diameters)");
    cr_cmd->add_option("--min-length", cr.min_length, "a cluster is a crack once its trace is this long (default 5 mean diameters)");
    cr_cmd->add_option("--after", cr.after, "only breaks at or after this time (e.g. the start of a stage), in s");
    cr_cmd->add_option("--mode", cr.mode, "which breaks count: tension, shear or all")
        ->check(CLI::IsMember({"tension", "shear", "all"}))
        ->capture_default_str();
    cr_cmd->add_option("--csv", cr.csv, "write the cracks as CSV to this file");
    cr_cmd->add_flag("--json", cr.json, "print the cracks as JSON");

    ReportCommandOptions rep;
    auto* rep_cmd = app.add_subcommand("report", "a run's figures as PNGs and one self-contained report.html (speeds, energy, forces, friction, deposit map)");
    rep_cmd->add_option("RUN_DIR", rep.dir, "output directory of a run")->required()->check(CLI::ExistingDirectory);
    rep_cmd->add_option("--observed", rep.observed, "an observed thickness raster: its outline on the deposit map")->check(CLI::ExistingFile);
    rep_cmd->add_option("--min-thickness", rep.min_thickness, "the outline's thickness [m]")->capture_default_str()->check(CLI::NonNegativeNumber);
    rep_cmd->add_option("--out", rep.out, "the HTML file (default RUN_DIR/report.html)");

    CalibrateCommandOptions cal;
    auto* cal_cmd = app.add_subcommand("calibrate", "a grid search over scenario keys: every point a run, scored against observations (results.csv, best.toml, plots)");
    cal_cmd->add_option("SCENARIO", cal.scenario, "the scenario to vary")->required()->check(CLI::ExistingFile);
    cal_cmd->add_option("--grid", cal.grid, "the grid: [[parameter]] key and values or range, [[objective]] metric, observed or target, weight")
        ->required()
        ->check(CLI::ExistingFile);
    cal_cmd->add_option("--out", cal.out, "the calibration's directory: point_NNNN/ runs, results.csv, best.toml; run again to continue it")->required();
    cal_cmd->add_option("--jobs", cal.jobs, "points run at once, in worker processes (under mpirun: one a rank)")->capture_default_str()->check(CLI::PositiveNumber);
    cal_cmd->add_option("--threads", cal.threads, "threads a run (default: the scenario's simulation.threads, or 1); results depend on it, not on --jobs")
        ->check(CLI::NonNegativeNumber);
    cal_cmd->add_flag("--no-plots", cal.no_plots, "skip the PNGs");

    AnalyzeOptions an;
    auto* an_cmd = app.add_subcommand("analyze", "what a run did: runout, deposit extent, run-up, apparent and equivalent friction, kinematics (analysis.json)");
    an_cmd->add_option("RUN_DIR", an.dir, "output directory of a finished run")->required()->check(CLI::ExistingDirectory);
    an_cmd->add_option("--groups", an.groups, "the groups that form the moving mass (default: every free particle not in --bed)")->delimiter(',');
    an_cmd->add_option("--bed", an.bed, "groups of erodible bed: particles of them that moved count as entrained")->delimiter(',');
    an_cmd->add_option("--min-travel", an.min_travel, "a particle is in the deposit once displaced farther than this (default 2 mean radii), e.g. \"1 m\"");
    an_cmd->add_option("--stop-fraction", an.stop_fraction, "a group has stopped once its mean speed stays below this fraction of its peak")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 1.0));
    an_cmd->add_option("--zones", an.zones, "polygons (GeoJSON or any OGR format): the deposit's mass fraction inside each")->check(CLI::ExistingFile);
    an_cmd->add_option("--zone-field", an.zone_field, "the property that names a zone")->capture_default_str();
    an_cmd->add_flag("--json", an.json, "print analysis.json");

    auto* cmp_cmd = app.add_subcommand("compare", "a run against what happened: its deposit map or its force history against the observed one");
    cmp_cmd->require_subcommand(1);
    CompareDepositOptions cd;
    auto* cd_cmd = cmp_cmd->add_subcommand("deposit", "two thickness rasters: eta (area error), rmse, nse, true and false positive areas (seed 004 Eqs. 9-11)");
    cd_cmd->add_option("SIMULATED", cd.simulated, "the run's deposit thickness raster (any GDAL format)")->required()->check(CLI::ExistingFile);
    cd_cmd->add_option("OBSERVED", cd.observed, "the observed thickness raster; the simulated one is resampled onto its grid where they differ")
        ->required()
        ->check(CLI::ExistingFile);
    cd_cmd->add_option("--min-thickness", cd.min_thickness, "a cell is deposit where it is thicker than this [m]")->capture_default_str()->check(CLI::NonNegativeNumber);
    cd_cmd->add_option("--over", cd.over, "rmse and nse over the union of both deposits, or every cell of the grid")
        ->check(CLI::IsMember({"union", "grid"}))
        ->capture_default_str();
    cd_cmd->add_option("--difference", cd.difference, "write simulated - observed thickness as a GeoTIFF on the observed grid");
    cd_cmd->add_flag("--overwrite", cd.overwrite, "replace an existing --difference file");
    cd_cmd->add_flag("--json", cd.json, "print the metrics as JSON");
    CompareForceOptions cf;
    auto* cf_cmd = cmp_cmd->add_subcommand("force", "two force histories (time,fx,fy,fz): cc and nr per component (seed 004 Eqs. 12-13)");
    cf_cmd->add_option("SIMULATED", cf.simulated, "the run's forces.csv")->required()->check(CLI::ExistingFile);
    cf_cmd->add_option("OBSERVED", cf.observed, "the observed (e.g. seismically inverted) force history, interpolated onto the simulated times")
        ->required()
        ->check(CLI::ExistingFile);
    cf_cmd->add_option("--band", cf.band, "TMIN:TMAX: band-pass both to these periods [s] first (zero-phase 4th-order Butterworth), e.g. 30:140");
    cf_cmd->add_flag("--json", cf.json, "print {\"x\": {\"cc\", \"nr\"}, \"y\": ..., \"z\": ...} as JSON");

    InvertOptions inv;
    auto* inv_cmd = app.add_subcommand("invert", "the force history of a single-force source from seismic records (seed 004 Eq. 1, Tikhonov damping)");
    inv_cmd->add_option("--record", inv.records, "a station's displacement, time,e,n,z [s, m] (repeat for more stations)")->required()->check(CLI::ExistingFile);
    inv_cmd->add_option("--green", inv.greens, "that station's Green's functions, time,g_ex,...,g_zz, from t = 0 on the same step (one a --record)")
        ->required()
        ->check(CLI::ExistingFile);
    inv_cmd->add_option("--alpha", inv.alpha, "the damping alpha, or auto: the L-curve's corner")->capture_default_str();
    inv_cmd->add_option("--out", inv.out, "the force history to write, time,fx,fy,fz [s, N]")->required();
    inv_cmd->add_flag("--overwrite", inv.overwrite, "replace an existing --out file");

    std::string keys_table;
    auto* keys_cmd = app.add_subcommand("keys", "the scenario keys talus accepts: name, default, value, meaning (as docs/scenario.md)");
    keys_cmd->add_option("TABLE", keys_table, "one table (simulation, material, body, fill, ...); default: every table");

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
        if (app.got_subcommand("info")) return info_command();
        if (app.got_subcommand("keys")) return keys_command(keys_table);
        if (app.got_subcommand("cracks")) return cracks_command(cr);
        if (app.got_subcommand("analyze")) return analyze_command(an);
        if (app.got_subcommand("calibrate")) return calibrate_command(cal);
        if (app.got_subcommand("report")) return report_command(rep);
        if (cmp_cmd->got_subcommand("deposit")) return compare_deposit_command(cd);
        if (cmp_cmd->got_subcommand("force")) return compare_force_command(cf);
        if (app.got_subcommand("invert")) return invert_command(inv);
        if (app.got_subcommand("traction-length")) return traction_command(tl);
        if (app.got_subcommand("friction")) return friction_command(fr_law, fr_d, fr_v, fr_sigma, fr_plot);
        if (app.got_subcommand("lab")) return lab_command(lab_file, lab, lab_tests, lab_normal, lab_csv, lab_json);
        if (app.got_subcommand("srm")) return srm_command(srm_file, srm, srm_reduce, srm_json);
        if (app.got_subcommand("terrain")) return terrain_command(terrain_file, terrain_cell, terrain_stl, terrain_vtk);
        if (app.got_subcommand("check")) return check_command(check_file, check_threads);
        if (print_default) {
            std::fputs(scenario::embedded_scenario_text(), stdout);
            return 0;
        }
        run::RunOptions opt;
        opt.threads = threads;
        opt.device = device == "cuda" ? run::Device::cuda : run::Device::cpu;
        opt.overwrite = overwrite;
        opt.progress = !no_progress;
        if (!out_dir.empty()) opt.output_dir = out_dir;
        if (stop_at > 0) opt.stop_at = stop_at;
        return run_command(scenario_file, resume_dir, opt);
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
