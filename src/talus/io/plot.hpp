#pragma once
// Plots through Python and matplotlib (scripts/plots/*.py, embedded in the program at build
// time, so an installed talus needs no source tree).
#include <filesystem>
#include <string>
#include <vector>

namespace talus::io {

/// Runs the embedded plot script `name` (e.g. "friction_curves") with python3 as
/// `script OUT TABLE ARGS...`, TABLE a file holding `table` (CSV). Throws std::runtime_error naming what is missing if python3 or
/// matplotlib is not there, or if the script fails; `out` is then not touched (the script
/// writes a temporary file that is moved into place).
void run_plot_script(const std::string& name, const std::filesystem::path& out, const std::string& table, const std::vector<std::string>& args);

}  // namespace talus::io
