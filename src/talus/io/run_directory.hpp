#pragma once
// The output directory of a run, held by one process at a time. talus marks every directory it
// creates with a file, .talus-run, and holds an advisory lock (flock) on it while a run writes
// there; the kernel releases the lock when the process ends, however it ends. `--overwrite`
// replaces only a marked directory that no process holds, and never one that holds the user's
// work: the current directory or one above it, $HOME or one above it, /, or a directory that
// contains the scenario or any of its input files.
#include <filesystem>
#include <string>
#include <vector>

#include "talus/core/error.hpp"

namespace talus::io {

inline constexpr const char* run_marker = ".talus-run";

class RunDirectory {
public:
    /// Throws InputError (located at `where`: the scenario's output.dir, or --out) when a new run
    /// may not write into `dir`; touches nothing. Run it before the scene is built, so that a
    /// refusal does not wait for the build, and again through create().
    static void check_new_run(const std::filesystem::path& dir, bool overwrite, const std::vector<std::filesystem::path>& inputs,
                              const Diagnostic& where);
    /// Takes `dir` for a new run: creates it with its marker, or takes an empty one, or (with
    /// `overwrite`) empties a talus directory of everything but its marker. Refusals as above.
    static RunDirectory create(const std::filesystem::path& dir, bool overwrite, const std::vector<std::filesystem::path>& inputs,
                               const Diagnostic& where);
    /// Takes the directory of a run to resume; refused while another process holds it.
    static RunDirectory resume(const std::filesystem::path& dir);

    RunDirectory(RunDirectory&& other) noexcept;
    RunDirectory& operator=(RunDirectory&& other) = delete;
    RunDirectory(const RunDirectory&) = delete;
    ~RunDirectory();  // releases the lock

    const std::filesystem::path& path() const { return m_dir; }

private:
    RunDirectory(std::filesystem::path dir, int fd) : m_dir(std::move(dir)), m_fd(fd) {}
    std::filesystem::path m_dir;
    int m_fd = -1;
};

}  // namespace talus::io
