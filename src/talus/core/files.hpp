#pragma once
// Writing files so that a full disk or a failing device is never silent: every write, flush and
// close is checked and a failure throws OutputError naming the file and the system's reason.
// Whole files (frames, summaries, checkpoints, rasters) are written to a temporary name in the
// same directory and renamed over the old one, so each is whole or absent, never partial.
#include <filesystem>
#include <string>
#include <string_view>

namespace talus {

enum class Durability { normal, synced };  // synced: fsync before the rename (checkpoints)

/// Writes `bytes` as `file`, whole or not at all (the temporary is removed on failure).
void write_file_atomically(const std::filesystem::path& file, std::string_view bytes, Durability durability = Durability::normal);

/// A file grown row by row (history.csv, monitor CSVs): each append goes to the kernel at once,
/// so a crash loses no row written before it; each write is checked.
class AppendFile {
public:
    AppendFile() = default;
    AppendFile(const AppendFile&) = delete;
    AppendFile& operator=(const AppendFile&) = delete;
    AppendFile(AppendFile&& other) noexcept;
    AppendFile& operator=(AppendFile&& other) noexcept;
    ~AppendFile();

    /// Opens for appending (truncate: empty it first).
    void open(const std::filesystem::path& file, bool truncate);
    void append(std::string_view bytes);
    bool is_open() const { return m_fd >= 0; }
    const std::filesystem::path& path() const { return m_path; }

private:
    int m_fd = -1;
    std::filesystem::path m_path;
};

/// Reads a whole file; throws InputError naming it when it cannot be read.
std::string read_file(const std::filesystem::path& file);

}  // namespace talus
