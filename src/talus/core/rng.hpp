#pragma once
// Deterministic random numbers: the same seed gives the same stream on every machine.
#include <cstdint>

namespace talus {

/// xoshiro256** (Blackman & Vigna), seeded through splitmix64.
class Rng {
public:
    explicit Rng(std::uint64_t seed) {
        for (auto& s : m_s) {
            seed += 0x9e3779b97f4a7c15ULL;
            std::uint64_t z = seed;
            z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
            z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
            s = z ^ (z >> 31);
        }
    }
    std::uint64_t next() {
        const std::uint64_t result = rotl(m_s[1] * 5, 7) * 9;
        const std::uint64_t t = m_s[1] << 17;
        m_s[2] ^= m_s[0];
        m_s[3] ^= m_s[1];
        m_s[1] ^= m_s[2];
        m_s[0] ^= m_s[3];
        m_s[2] ^= t;
        m_s[3] = rotl(m_s[3], 45);
        return result;
    }
    /// Uniform in [0, 1).
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

private:
    static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    std::uint64_t m_s[4];
};

/// The 64-bit LCG of the DEM peer benchmark (../bench: x <- 6364136223846793005 x + 1442695040888963407,
/// u = (x >> 11) / 2^53), so that talus builds exactly the benchmark's initial condition.
class Lcg64 {
public:
    explicit Lcg64(std::uint64_t seed) : m_x(seed) {}
    double uniform() {
        m_x = 6364136223846793005ULL * m_x + 1442695040888963407ULL;
        return static_cast<double>(m_x >> 11) / 9007199254740992.0;
    }

private:
    std::uint64_t m_x;
};

}  // namespace talus
