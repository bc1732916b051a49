#include "talus/run/engine.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <numeric>

namespace talus::run {

std::string state_checksum(const ParticleView& p) {
    auto fnv1a = [](const void* data, std::size_t n, std::uint64_t h) {
        const auto* b = static_cast<const unsigned char*>(data);
        for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ULL;
        return h;
    };
    std::vector<std::size_t> order(p.count);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
    std::uint64_t h = 1469598103934665603ULL;
    const Vec3 no_spin{};
    for (std::size_t i : order) {
        h = fnv1a(&p.position[i], sizeof(Vec3), h);
        h = fnv1a(&p.velocity[i], sizeof(Vec3), h);
        h = fnv1a(p.spin ? &p.spin[i] : &no_spin, sizeof(Vec3), h);
    }
    return fmt::format("{:016x}", h);
}

}  // namespace talus::run
