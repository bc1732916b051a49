#include "talus/io/table.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "talus/core/error.hpp"

namespace talus::io {

namespace {

std::string trim(std::string s) {
    const auto first = s.find_first_not_of(" \t\r");
    if (first == std::string::npos) return "";
    return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

std::vector<std::string> fields(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    for (std::string v; std::getline(ss, v, ',');) out.push_back(trim(v));
    if (!line.empty() && line.back() == ',') out.emplace_back();
    return out;
}

}  // namespace

bool NumericTable::has(const std::string& name) const { return std::find(names.begin(), names.end(), name) != names.end(); }

const std::vector<double>& NumericTable::column(const std::string& name) const {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) throw std::logic_error("NumericTable::column: no column " + name);
    return columns[static_cast<std::size_t>(it - names.begin())];
}

NumericTable read_numeric_table(const std::filesystem::path& file, const std::vector<std::string>& required) {
    auto fail = [&](int line, int column, const std::string& message) { throw InputError(Diagnostic{file.string(), line, column, "", message}); };
    std::ifstream in(file);
    if (!in) fail(0, 0, "cannot read it; expected a CSV table with a header line");
    NumericTable t;
    t.file = file;
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
        ++number;
        const std::string s = trim(line);
        if (s.empty() || s[0] == '#') continue;
        if (t.names.empty()) {
            t.names = fields(s);
            for (std::size_t c = 0; c < t.names.size(); ++c)
                if (t.names[c].empty()) fail(number, 0, fmt::format("column {} of the header has no name", c + 1));
            t.columns.assign(t.names.size(), {});
            continue;
        }
        const auto row = fields(s);
        if (row.size() != t.names.size())
            fail(number, 0, fmt::format("has {} fields; expected {}, as the header ({})", row.size(), t.names.size(), fmt::join(t.names, ",")));
        for (std::size_t c = 0; c < row.size(); ++c) {
            double v = 0;
            const auto [end, ec] = std::from_chars(row[c].data(), row[c].data() + row[c].size(), v);
            if (ec != std::errc() || end != row[c].data() + row[c].size() || !std::isfinite(v))
                fail(number, static_cast<int>(c + 1), fmt::format("{}: \"{}\" is not a finite number", t.names[c], row[c]));
            t.columns[c].push_back(v);
        }
        t.lines.push_back(number);
    }
    if (t.names.empty()) fail(0, 0, "is empty; expected a header line and rows of numbers");
    for (const std::string& name : required)
        if (!t.has(name)) fail(0, 0, fmt::format("has no column \"{}\"; its columns are {}; expected {}", name, fmt::join(t.names, ","), fmt::join(required, ",")));
    if (t.rows() == 0) fail(0, 0, "has a header but no rows");
    return t;
}

}  // namespace talus::io
