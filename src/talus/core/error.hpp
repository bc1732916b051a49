#pragma once
// Errors in user input: each names the file, line, column, key and what was expected.
#include <stdexcept>
#include <string>
#include <vector>

namespace talus {

struct Diagnostic {
    std::string file;
    int line = 0;  // 0 when unknown
    int column = 0;
    std::string key;  // dotted path, e.g. "material.sandstone.friction"
    std::string message;

    /// "slope.toml:14:12: material.sandstone.friction: -0.3 is negative; expected ..."
    std::string format() const;
};

/// Where a key was given in an input file: the line and column of its value (1-based).
struct SourcePosition {
    int line = 0, column = 0;
};

/// Bad input (scenario, data file, command line). The program reports it and exits with code 2.
class InputError : public std::runtime_error {
public:
    explicit InputError(std::vector<Diagnostic> diagnostics);
    explicit InputError(Diagnostic diagnostic) : InputError(std::vector<Diagnostic>{std::move(diagnostic)}) {}
    const std::vector<Diagnostic>& diagnostics() const { return m_diagnostics; }

private:
    std::vector<Diagnostic> m_diagnostics;
};

/// The run failed numerically (NaN, overlap larger than a radius). Exit code 3.
class SimulationError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// A file could not be written (disk full, no permission, I/O error): names the file and the
/// system's reason. Exit code 4.
class OutputError : public std::runtime_error {
public:
    OutputError(std::string file, std::string reason);
    const std::string& file() const { return m_file; }
    const std::string& reason() const { return m_reason; }

private:
    std::string m_file, m_reason;
};

/// Ctrl-C or SIGTERM arrived during work that cannot stop with a checkpoint (building a scene,
/// a strength-reduction trial). Exit code 130.
class Interrupted : public std::runtime_error {
public:
    Interrupted() : std::runtime_error("interrupted") {}
};

/// Exit codes of the talus program (docs/scenario.md, "Exit codes").
namespace exit_code {
constexpr int ok = 0;
constexpr int internal = 1;      // a bug: please report it
constexpr int bad_input = 2;     // InputError
constexpr int numerical = 3;     // SimulationError
constexpr int write_failed = 4;  // OutputError
constexpr int interrupted = 130;
}  // namespace exit_code

}  // namespace talus
