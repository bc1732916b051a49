#include "talus/core/files.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <unistd.h>
#include <utility>

#include "talus/core/error.hpp"

namespace talus {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const fs::path& file, int error) { throw OutputError(file.string(), std::strerror(error)); }

/// write(2) until everything is written; returns 0 or the errno of the failure.
int write_all(int fd, std::string_view bytes) {
    const char* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
        const ssize_t n = ::write(fd, p, left);
        if (n < 0) {
            if (errno == EINTR) continue;
            return errno;
        }
        if (n == 0) return ENOSPC;
        p += n;
        left -= static_cast<std::size_t>(n);
    }
    return 0;
}

}  // namespace

void write_file_atomically(const fs::path& file, std::string_view bytes, Durability durability) {
    const fs::path tmp = file.string() + ".tmp";
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) fail(file, errno);
    int error = write_all(fd, bytes);
    if (!error && durability == Durability::synced && ::fsync(fd) != 0) error = errno;
    if (::close(fd) != 0 && !error) error = errno;
    if (!error && ::rename(tmp.c_str(), file.c_str()) != 0) error = errno;
    if (error) {
        ::unlink(tmp.c_str());
        fail(file, error);
    }
}

AppendFile::AppendFile(AppendFile&& other) noexcept : m_fd(std::exchange(other.m_fd, -1)), m_path(std::move(other.m_path)) {}

AppendFile& AppendFile::operator=(AppendFile&& other) noexcept {
    if (this != &other) {
        if (m_fd >= 0) ::close(m_fd);
        m_fd = std::exchange(other.m_fd, -1);
        m_path = std::move(other.m_path);
    }
    return *this;
}

AppendFile::~AppendFile() {
    if (m_fd >= 0) ::close(m_fd);
}

void AppendFile::open(const fs::path& file, bool truncate) {
    if (m_fd >= 0) ::close(m_fd);
    m_path = file;
    m_fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC | (truncate ? O_TRUNC : 0), 0644);
    if (m_fd < 0) fail(file, errno);
}

void AppendFile::append(std::string_view bytes) {
    if (m_fd < 0) throw OutputError(m_path.string(), "the file is not open");
    // A row is whole or absent: a write that fails halfway is cut back off.
    const off_t before = ::lseek(m_fd, 0, SEEK_END);
    if (const int error = write_all(m_fd, bytes)) {
        if (before >= 0 && ::ftruncate(m_fd, before) != 0) { /* the error below is the one to report */
        }
        fail(m_path, error);
    }
}

std::string read_file(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(Diagnostic{file.string(), 0, 0, "", "cannot open this file"});
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw InputError(Diagnostic{file.string(), 0, 0, "", "reading this file failed"});
    return ss.str();
}

}  // namespace talus
