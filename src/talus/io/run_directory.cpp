#include "talus/io/run_directory.hpp"

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fmt/chrono.h>
#include <fmt/format.h>
#include <fstream>
#include <optional>
#include <sys/file.h>
#include <unistd.h>
#include <utility>

namespace talus::io {

namespace fs = std::filesystem;

namespace {

fs::path canonical_or_lexical(const fs::path& p) {
    std::error_code ec;
    fs::path c = fs::weakly_canonical(fs::absolute(p, ec), ec);
    return ec ? fs::absolute(p).lexically_normal() : c;
}

/// Whether `p` is `dir` or lies inside it (both canonical).
bool within(const fs::path& dir, const fs::path& p) {
    auto q = p.begin();
    for (auto d = dir.begin(); d != dir.end(); ++d, ++q) {
        if (d->empty()) continue;  // a trailing separator
        if (q == p.end() || *d != *q) return false;
    }
    return true;
}

/// The holder a marker names ("process 1234 on host, since ..."), or "".
std::string holder_of(const fs::path& marker) {
    std::ifstream in(marker);
    std::string line, pid, host, since;
    while (std::getline(in, line)) {
        if (line.rfind("pid ", 0) == 0)
            pid = line.substr(4);
        else if (line.rfind("host ", 0) == 0)
            host = line.substr(5);
        else if (line.rfind("started ", 0) == 0)
            since = line.substr(8);
    }
    if (pid.empty()) return "";
    return fmt::format("talus process {}{}{}", pid, host.empty() ? "" : " on " + host, since.empty() ? "" : ", running since " + since);
}

/// Opens the marker (creating it if asked) and takes its lock; -1 with errno when the file is
/// missing, or EWOULDBLOCK when another process holds the lock.
int lock_marker(const fs::path& marker, bool create) {
    const int fd = ::open(marker.c_str(), O_RDWR | O_CLOEXEC | (create ? O_CREAT : 0), 0644);
    if (fd < 0) return -1;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        const int error = errno;
        ::close(fd);
        errno = error;
        return -1;
    }
    return fd;
}

[[noreturn]] void refuse(const Diagnostic& where, const fs::path& dir, const std::string& why) {
    Diagnostic d = where;
    d.message = fmt::format("\"{}\" {}", dir.string(), why);
    throw InputError(d);
}

std::string in_use(const fs::path& dir) {
    const std::string holder = holder_of(dir / run_marker);
    return fmt::format("is in use by {}: wait for that run to end or stop it, or choose another directory",
                       holder.empty() ? std::string("another talus process") : holder);
}

/// Why `dir` may not be replaced, or nothing.
std::optional<std::string> protected_reason(const fs::path& dir, const std::vector<fs::path>& inputs) {
    const fs::path d = canonical_or_lexical(dir);
    if (d == d.root_path()) return "is the root directory";
    std::error_code ec;
    const fs::path cwd = canonical_or_lexical(fs::current_path(ec));
    if (!ec && within(d, cwd)) return d == cwd ? "is the current directory" : "contains the current directory";
    if (const char* home = std::getenv("HOME"); home && *home) {
        const fs::path h = canonical_or_lexical(home);
        if (within(d, h)) return d == h ? "is the home directory ($HOME)" : "contains the home directory ($HOME)";
    }
    for (const auto& f : inputs)
        if (within(d, canonical_or_lexical(f))) return fmt::format("contains {}, an input of this run", f.string());
    return std::nullopt;
}

bool is_empty_dir(const fs::path& dir) {
    std::error_code ec;
    return fs::is_empty(dir, ec) && !ec;
}

}  // namespace

void RunDirectory::check_new_run(const fs::path& dir, bool overwrite, const std::vector<fs::path>& inputs, const Diagnostic& where) {
    std::error_code ec;
    if (!fs::exists(dir, ec)) return;
    if (!fs::is_directory(dir, ec)) refuse(where, dir, "exists and is not a directory; expected a directory for the results");
    if (is_empty_dir(dir)) return;
    if (!overwrite)
        refuse(where, dir,
               "exists and is not empty; expected a new directory, or --overwrite (output.overwrite = true) to replace a directory talus wrote");
    if (const auto why = protected_reason(dir, inputs))
        refuse(where, dir,
               fmt::format("{}: --overwrite replaces only a directory of results; expected a directory of its own for the results", *why));
    const fs::path marker = dir / run_marker;
    if (!fs::exists(marker, ec))
        refuse(where, dir,
               fmt::format("was not written by talus (it has no {} file), so --overwrite does not replace it; "
                           "expected a new directory, or move its files away first",
                           run_marker));
    const int fd = lock_marker(marker, false);
    if (fd < 0) refuse(where, dir, errno == EWOULDBLOCK ? in_use(dir) : fmt::format("cannot be opened ({})", std::strerror(errno)));
    ::close(fd);  // only a probe: create() takes the lock for the run
}

namespace {

/// Takes the lock on dir's marker (creating it) and writes who holds it, for a second run's refusal.
int hold(const fs::path& dir, const Diagnostic& where) {
    const fs::path marker = dir / run_marker;
    const int fd = lock_marker(marker, true);
    if (fd < 0) {
        if (errno == EWOULDBLOCK) refuse(where, dir, in_use(dir));
        throw OutputError(marker.string(), std::strerror(errno));
    }
    char host[256] = {};
    ::gethostname(host, sizeof host - 1);
    const std::string text = fmt::format(
        "talus run directory: `talus run --overwrite` may replace this directory (and only directories with this file).\n"
        "pid {}\nhost {}\nstarted {:%Y-%m-%dT%H:%M:%SZ}\n",
        ::getpid(), host, fmt::gmtime(std::chrono::system_clock::to_time_t(std::chrono::system_clock::now())));
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
        const int error = errno;
        ::close(fd);
        throw OutputError(marker.string(), std::strerror(error));
    }
    return fd;
}

}  // namespace

RunDirectory RunDirectory::create(const fs::path& dir, bool overwrite, const std::vector<fs::path>& inputs, const Diagnostic& where) {
    check_new_run(dir, overwrite, inputs, where);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw OutputError(dir.string(), ec.message());
    const bool had_files = !is_empty_dir(dir);
    RunDirectory held(dir, hold(dir, where));
    if (had_files) {  // check_new_run allowed it: a talus directory, replaced; the marker stays (it carries the lock)
        for (const auto& e : fs::directory_iterator(dir)) {
            if (e.path().filename() == run_marker) continue;
            fs::remove_all(e.path(), ec);
            if (ec) throw OutputError(e.path().string(), fmt::format("cannot remove the old result ({})", ec.message()));
        }
    }
    return held;
}

RunDirectory RunDirectory::resume(const fs::path& dir) {
    // A run of an older talus has no marker yet: its checkpoints make it a talus directory.
    RunDirectory held(dir, hold(dir, Diagnostic{dir.string(), 0, 0, "--resume", ""}));
    // A process killed while it wrote (a second Ctrl-C, a power cut) leaves its temporary files:
    // never named by anything, they go now that this process holds the directory.
    std::error_code ec;
    for (const fs::path& d : {dir, dir / "checkpoints"})
        for (const auto& e : fs::directory_iterator(d, ec))
            if (e.path().extension() == ".tmp" && e.is_regular_file()) fs::remove(e.path(), ec);
    return held;
}

RunDirectory::RunDirectory(RunDirectory&& other) noexcept : m_dir(std::move(other.m_dir)), m_fd(std::exchange(other.m_fd, -1)) {}

RunDirectory::~RunDirectory() {
    if (m_fd >= 0) ::close(m_fd);  // releases the flock
}

}  // namespace talus::io
