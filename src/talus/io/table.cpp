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

int TextTable::column(const std::string& name, bool required) const {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it != names.end()) return static_cast<int>(it - names.begin());
    if (required) throw InputError(Diagnostic{file.string(), 0, 0, "", fmt::format("has no column \"{}\"; its columns are {}", name, fmt::join(names, ","))});
    return -1;
}

double TextTable::number(std::size_t row, int col) const {
    const std::string& f = rows[row][static_cast<std::size_t>(col)];
    double v = 0;
    const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    if (ec != std::errc() || end != f.data() + f.size() || !std::isfinite(v))
        throw InputError(Diagnostic{file.string(), lines[row], col + 1, "", fmt::format("{}: \"{}\" is not a finite number", names[static_cast<std::size_t>(col)], f)});
    return v;
}

TextTable read_text_table(const std::filesystem::path& file) {
    auto fail = [&](int line, const std::string& message) { throw InputError(Diagnostic{file.string(), line, 0, "", message}); };
    std::ifstream in(file);
    if (!in) fail(0, "cannot read it; expected a CSV table with a header line");
    TextTable t;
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
                if (t.names[c].empty()) fail(number, fmt::format("column {} of the header has no name", c + 1));
            continue;
        }
        auto row = fields(s);
        if (row.size() != t.names.size())
            fail(number, fmt::format("has {} fields; expected {}, as the header ({})", row.size(), t.names.size(), fmt::join(t.names, ",")));
        t.rows.push_back(std::move(row));
        t.lines.push_back(number);
    }
    if (t.names.empty()) fail(0, "is empty; expected a header line and rows");
    return t;
}

NumericTable read_numeric_table(const std::filesystem::path& file, const std::vector<std::string>& required) {
    const TextTable text = read_text_table(file);
    NumericTable t;
    t.file = file;
    t.names = text.names;
    t.lines = text.lines;
    t.columns.assign(t.names.size(), {});
    for (std::size_t r = 0; r < text.rows.size(); ++r)
        for (std::size_t c = 0; c < t.names.size(); ++c) t.columns[c].push_back(text.number(r, static_cast<int>(c)));
    auto fail = [&](const std::string& message) { throw InputError(Diagnostic{file.string(), 0, 0, "", message}); };
    for (const std::string& name : required)
        if (!t.has(name)) fail(fmt::format("has no column \"{}\"; its columns are {}; expected {}", name, fmt::join(t.names, ","), fmt::join(required, ",")));
    if (t.rows() == 0) fail("has a header but no rows");
    return t;
}

}  // namespace talus::io
