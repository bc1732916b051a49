#include "talus/core/resources.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <fstream>
#include <string>
#include <sys/resource.h>
#include <unistd.h>

namespace talus {

namespace {

/// The first number in a file ("max" or unreadable: none).
std::uint64_t read_limit(const char* file) {
    std::ifstream in(file);
    std::string word;
    if (!(in >> word) || word == "max") return 0;
    try {
        return std::stoull(word);
    } catch (...) { return 0; }
}

}  // namespace

std::uint64_t available_memory_bytes() {
    std::uint64_t available = 0;
    std::ifstream meminfo("/proc/meminfo");
    for (std::string key; meminfo >> key;) {
        std::uint64_t kb = 0;
        std::string unit;
        meminfo >> kb >> unit;
        if (key == "MemAvailable:") {
            available = kb * 1024;
            break;
        }
    }
    auto lower = [&](std::uint64_t limit) {
        if (limit > 0) available = available > 0 ? std::min(available, limit) : limit;
    };
    // cgroup v2 (and v1): the limit less what the group already uses.
    const std::uint64_t max2 = read_limit("/sys/fs/cgroup/memory.max"), used2 = read_limit("/sys/fs/cgroup/memory.current");
    if (max2 > 0) lower(max2 > used2 ? max2 - used2 : 1);
    const std::uint64_t max1 = read_limit("/sys/fs/cgroup/memory/memory.limit_in_bytes"),
                        used1 = read_limit("/sys/fs/cgroup/memory/memory.usage_in_bytes");
    if (max1 > 0 && max1 < (1ULL << 60)) lower(max1 > used1 ? max1 - used1 : 1);
    rlimit as{};
    if (getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) {  // the address space already mapped counts
        std::uint64_t pages = 0;
        std::ifstream("/proc/self/statm") >> pages;
        const std::uint64_t mapped = pages * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE)), limit = as.rlim_cur;
        lower(limit > mapped ? limit - mapped : 1);
    }
    return available;
}

std::string format_bytes(double bytes) {
    if (bytes >= 1e12) return fmt::format("{:.3g} TB", bytes / 1e12);
    if (bytes >= 1e9) return fmt::format("{:.3g} GB", bytes / 1e9);
    if (bytes >= 1e6) return fmt::format("{:.3g} MB", bytes / 1e6);
    return fmt::format("{:.3g} kB", bytes / 1e3);
}

}  // namespace talus
