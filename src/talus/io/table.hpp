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

/// A CSV table as text, for tables with text columns (a run's group names): the header's
/// names and each row's fields, trimmed; '#' lines and blank lines are skipped.
struct TextTable {
    std::filesystem::path file;
    std::vector<std::string> names;
    std::vector<std::vector<std::string>> rows;
    std::vector<int> lines;  // each row's line in the file, for messages

    /// The index of a column, or -1 where it has none and it is not `required` (then InputError).
    int column(const std::string& name, bool required) const;
    /// Field (row, col) as a number; InputError at its file:line:column where it is not a finite one.
    double number(std::size_t row, int col) const;
};

/// Throws InputError naming the file for one that cannot be read, is empty, has a header column
/// without a name, or a row whose field count differs from the header's.
TextTable read_text_table(const std::filesystem::path& file);

/// Reads a table and checks that it has the `required` columns (in any order, other columns
/// allowed). Throws InputError naming the file, and the line and column where a row is short,
/// long or holds something that is not a finite number; also for an unreadable or empty file
/// and a missing column (listing the columns it has).
NumericTable read_numeric_table(const std::filesystem::path& file, const std::vector<std::string>& required);

}  // namespace talus::io
