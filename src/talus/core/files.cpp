#include "talus/core/files.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <unistd.h>
#include <utility>
#include <vector>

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
    AtomicFile f(file);
    f.append(bytes);
    f.commit(durability);
}

/// stream()'s buffer: whole chunks to write_all, the first failure kept for commit().
class AtomicFile::Buffer : public std::streambuf {
public:
    explicit Buffer(AtomicFile& file) : m_file(file), m_chunk(64 * 1024) { setp(m_chunk.data(), m_chunk.data() + m_chunk.size()); }
    int sync() override {
        const std::string_view pending(pbase(), static_cast<std::size_t>(pptr() - pbase()));
        setp(m_chunk.data(), m_chunk.data() + m_chunk.size());
        if (m_file.m_error) return -1;
        if (const int error = write_all(m_file.m_fd, pending)) {
            m_file.m_error = error;
            return -1;
        }
        return 0;
    }
    int_type overflow(int_type c) override {
        if (sync() != 0) return traits_type::eof();
        if (!traits_type::eq_int_type(c, traits_type::eof())) {
            *pptr() = traits_type::to_char_type(c);
            pbump(1);
        }
        return traits_type::not_eof(c);
    }

private:
    AtomicFile& m_file;
    std::vector<char> m_chunk;
};

AtomicFile::AtomicFile(const fs::path& file) : m_file(file), m_tmp(file.string() + ".tmp") {
    m_fd = ::open(m_tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (m_fd < 0) fail(file, errno);
}

AtomicFile::~AtomicFile() {
    if (m_fd < 0) return;  // committed, or failed and cleaned up
    ::close(m_fd);
    ::unlink(m_tmp.c_str());
}

void AtomicFile::fail_now(int error) {
    ::close(m_fd);
    m_fd = -1;
    ::unlink(m_tmp.c_str());
    fail(m_file, error);
}

std::ostream& AtomicFile::stream() {
    if (!m_stream) {
        m_buffer = std::make_unique<Buffer>(*this);
        m_stream = std::make_unique<std::ostream>(m_buffer.get());
    }
    return *m_stream;
}

void AtomicFile::append(std::string_view bytes) {
    if (m_fd < 0) throw OutputError(m_file.string(), "the file is already written");
    if (m_stream) m_stream->flush();  // what went through stream() comes first
    if (m_error) fail_now(m_error);
    if (const int error = write_all(m_fd, bytes)) fail_now(error);
}

void AtomicFile::commit(Durability durability) {
    if (m_fd < 0) throw OutputError(m_file.string(), "the file is already written");
    if (m_stream) m_stream->flush();
    int error = m_error;
    if (!error && durability == Durability::synced && ::fsync(m_fd) != 0) error = errno;
    if (error) fail_now(error);
    const int fd = std::exchange(m_fd, -1);
    if (::close(fd) != 0) error = errno;
    if (!error && ::rename(m_tmp.c_str(), m_file.c_str()) != 0) error = errno;
    if (error) {
        ::unlink(m_tmp.c_str());
        fail(m_file, error);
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
