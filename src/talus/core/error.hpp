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

}  // namespace talus
