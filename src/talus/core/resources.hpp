#pragma once
// What the machine can give a run: memory available now, for refusing a scene that would not
// fit before it is allocated.
#include <cstdint>
#include <string>

namespace talus {

/// Bytes this process may still allocate: the kernel's MemAvailable, or less where a cgroup
/// (a container, a batch job) or RLIMIT_AS sets a lower limit. 0 when nothing can be read.
std::uint64_t available_memory_bytes();

/// "1.2 GB", "340 MB": for messages.
std::string format_bytes(double bytes);

}  // namespace talus
