#pragma once
// Numeric CSV tables as users bring them (force histories, seismic records, Green's functions):
// a header line of column names, then rows of numbers; '#' lines and blank lines are skipped.
#include <filesystem>
#include <string>
#include <vector>

namespace talus::io {

struct NumericTable {
    std::filesystem::path file;
    std::vector<std::string> names;
    std::vector<std::vector<double>> columns;  // one per name, all of one length
    std::vector<int> lines;                    // each row's line in the file, for messages

    std::size_t rows() const { return lines.size(); }
    bool has(const std::string& name) const;
    /// The column of this name (one the reader was asked to require).
    const std::vector<double>& column(const std::string& name) const;
};

/// Reads a table and checks that it has the `required` columns (in any order, other columns
/// allowed). Throws InputError naming the file, and the line and column where a row is short,
/// long or holds something that is not a finite number; also for an unreadable or empty file
/// and a missing column (listing the columns it has).
NumericTable read_numeric_table(const std::filesystem::path& file, const std::vector<std::string>& required);

}  // namespace talus::io
