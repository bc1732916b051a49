#pragma once
// `talus report RUN_DIR` (docs/analysis.md): a finished run's figures as PNGs and one
// self-contained report.html (the images inlined, no script or style from elsewhere), from the
// run's engine-neutral files only.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace talus::io {

struct ReportOptions {
    std::optional<std::filesystem::path> observed;  // an observed thickness raster: its outline on the map
    double min_thickness = 0;                        // the outline's thickness [m]
    std::filesystem::path html;                      // default RUN_DIR/report.html
};

struct ReportResult {
    std::filesystem::path html;
    std::vector<std::filesystem::path> images;  // the PNGs, RUN_DIR/report_*.png
    std::vector<std::string> skipped;           // figures the run has no data for, and why
};

/// Throws InputError for a directory that is not a run's; std::runtime_error where python3 with
/// matplotlib is missing (nothing is written then).
ReportResult write_report(const std::filesystem::path& run_dir, const ReportOptions& options);

/// RFC 4648 base64, for images inlined as data: URIs.
std::string base64(const std::string& bytes);

}  // namespace talus::io
