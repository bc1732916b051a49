#pragma once
// The talus program's subcommands (main.cpp parses the command line and dispatches to these).
#include <string>
#include <vector>

#include "talus/calibrate/lab_tests.hpp"
#include "talus/run/run.hpp"
#include "talus/scenario/scenario.hpp"
#include "talus/stability/strength_reduction.hpp"
#include "talus/stability/traction_length.hpp"

namespace talus::cli {

/// The scenario file, or the embedded default scenario when `file` is empty.
scenario::Scenario load(const std::string& file);

int info_command();
/// `talus keys [TABLE]`: the declared keys as Markdown tables (one table, or every one).
int keys_command(const std::string& table);
int check_command(const std::string& file, int threads);
/// `talus run`: a new run of `scenario_file`, or (resume_dir given) the continuation of one.
int run_command(const std::string& scenario_file, const std::string& resume_dir, const run::RunOptions& options);
int terrain_command(const std::string& file, double cell, const std::string& stl, const std::string& vtk);
int srm_command(const std::string& file, stability::ReductionOptions opt, const std::string& reduce, bool json);
int lab_command(const std::string& file, calibrate::LabOptions opt, const std::string& tests, const std::vector<std::string>& normal,
                const std::string& csv_prefix, bool json);
int friction_command(const std::string& name, const std::string& d, const std::string& v, const std::string& sigma, const std::string& plot);

struct TractionOptions {
    stability::TractionInput input;
    std::string shape = "triangle", sweep, plot;
    std::vector<std::string> ties;
    bool json = false;
};
int traction_command(TractionOptions o);

struct CrackCommand {
    std::string dir, link, min_length, after, mode = "tension", csv;
    bool json = false;
};
int cracks_command(const CrackCommand& o);

struct AnalyzeOptions {
    std::string dir, zones, zone_field = "name", min_travel;
    std::vector<std::string> groups, bed;
    double stop_fraction = 0.05;
    bool json = false;
};
int analyze_command(const AnalyzeOptions& o);

struct ReportCommandOptions {
    std::string dir, observed, out;
    double min_thickness = 0;
};
int report_command(const ReportCommandOptions& o);

struct CalibrateCommandOptions {
    std::string scenario, grid, out;
    int jobs = 1, threads = 0;
    bool no_plots = false;
};
int calibrate_command(const CalibrateCommandOptions& o);

struct CompareDepositOptions {
    std::string simulated, observed, over = "union", difference;
    double min_thickness = 0;
    bool json = false, overwrite = false;
};
int compare_deposit_command(const CompareDepositOptions& o);

struct CompareForceOptions {
    std::string simulated, observed, band;
    bool json = false;
};
int compare_force_command(const CompareForceOptions& o);

struct InvertOptions {
    std::vector<std::string> records, greens;
    std::string alpha = "auto", out;
    bool overwrite = false;
};
int invert_command(const InvertOptions& o);

}  // namespace talus::cli
