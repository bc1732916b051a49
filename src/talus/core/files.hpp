#pragma once
// Writing files so that a full disk or a failing device is never silent: every write, flush and
// close is checked and a failure throws OutputError naming the file and the system's reason.
// Whole files (frames, summaries, checkpoints, rasters) are written to a temporary name in the
// same directory and renamed over the old one, so each is whole or absent, never partial.
#include <filesystem>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>

namespace talus {

enum class Durability { normal, synced };  // synced: fsync before the rename (checkpoints)

/// Writes `bytes` as `file`, whole or not at all (the temporary is removed on failure).
void write_file_atomically(const std::filesystem::path& file, std::string_view bytes, Durability durability = Durability::normal);

/// A file written piece by piece under a temporary name and renamed over `file` by commit():
/// whole or absent like write_file_atomically, without the whole file in memory first (a frame
/// of a million particles is hundreds of MB). append() and stream() may be mixed; a failed
/// write throws at once from append(), and at commit() for what went through stream().
/// Destroyed without commit(), the temporary is removed.
class AtomicFile {
public:
    explicit AtomicFile(const std::filesystem::path& file);
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    void append(std::string_view bytes);
    std::ostream& stream();  // buffered: 64 KiB at a time go to append
    void commit(Durability durability = Durability::normal);

private:
    class Buffer;
    std::filesystem::path m_file, m_tmp;
    int m_fd = -1;
    int m_error = 0;  // the first failed write's errno, through stream()
    std::unique_ptr<Buffer> m_buffer;
    std::unique_ptr<std::ostream> m_stream;
    void fail_now(int error);
};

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
