#pragma once
// FNV-1a, 64 bit: the digests of checkpoints, scenario texts and input files, and of a
// calibration's inputs. Not cryptographic: it tells a changed or damaged file from the same one.
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace talus {

inline std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = 1469598103934665603ULL) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
    return h;
}
inline std::uint64_t fnv1a(std::string_view s, std::uint64_t h = 1469598103934665603ULL) { return fnv1a(s.data(), s.size(), h); }

}  // namespace talus
