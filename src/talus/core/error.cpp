#include "talus/core/error.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace talus {

std::string Diagnostic::format() const {
    const std::string where = line > 0 ? (column > 0 ? fmt::format("{}:{}:{}", file, line, column) : fmt::format("{}:{}", file, line)) : file;
    if (where.empty()) return key.empty() ? message : fmt::format("{}: {}", key, message);  // a command-line flag
    if (!key.empty()) return fmt::format("{}: {}: {}", where, key, message);
    return fmt::format("{}: {}", where, message);
}

static std::string join(const std::vector<Diagnostic>& ds) {
    std::vector<std::string> lines;
    for (const auto& d : ds) lines.push_back(d.format());
    return fmt::format("{}", fmt::join(lines, "\n"));
}

InputError::InputError(std::vector<Diagnostic> diagnostics) : std::runtime_error(join(diagnostics)), m_diagnostics(std::move(diagnostics)) {}

OutputError::OutputError(std::string file, std::string reason)
        : std::runtime_error(fmt::format("cannot write {}: {}", file, reason)), m_file(std::move(file)), m_reason(std::move(reason)) {}

}  // namespace talus
