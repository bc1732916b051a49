#pragma once
// exp and log for the friction laws, evaluated for every particle or contact at every step, in
// single precision: a law's mu needs 6 digits, not 16, and float lanes are twice as many and
// their polynomials half as long (a particle-mode update became 2.7x faster than with the double
// versions these replaced). The laws combine the results in double, so values that need no
// transcendental (mu_p at d = 0, a constant law) stay exact. Written with selects instead of
// branches, so that a loop over particles vectorizes, and so that CPU and GPU agree.
//
// Accuracy (tests/unit/test_friction_laws.cpp): within 4 ulp of std::exp and std::log in float
// (relative 2.4e-7 or better). Limits: exp_fast gives 0 below x = -87 (where std::exp goes
// subnormal) and infinity above 88; log_fast takes subnormal inputs (< 1.2e-38) as 0
// (-infinity). NaN gives NaN.
#include <bit>
#include <cstdint>
#include <limits>

#include "talus/core/hd.hpp"

namespace talus::friction {

TALUS_HD inline float exp_fast(float x) {
    // x = n ln 2 + r with |r| <= ln 2 / 2; e^r by its Taylor series to r^7 (truncation < 6e-9).
    constexpr float log2e = 1.44269504f, ln2_hi = 0.693145752f, ln2_lo = 1.42860677e-6f;
    constexpr float shifter = 12582912.0f;  // 1.5 x 2^23: the sum's low bits hold round(x log2e)
    const float xc = x < -87.0f ? -87.0f : (x > 88.0f ? 88.0f : x);
    const float t = xc * log2e + shifter;
    const float n = t - shifter;
    const float r = (xc - n * ln2_hi) - n * ln2_lo;
    // Estrin's scheme: independent pairs, so the multiplications overlap instead of waiting
    // for each other as in Horner's.
    const float r2 = r * r, r4 = r2 * r2;
    const float p01 = 1.0f + r, p23 = 0.5f + r * (1.0f / 6.0f);
    const float p45 = 1.0f / 24.0f + r * (1.0f / 120.0f), p67 = 1.0f / 720.0f + r * (1.0f / 5040.0f);
    const float p = (p01 + r2 * p23) + r4 * (p45 + r2 * p67);
    // Times 2^n: add n to the exponent field (n << 23, from the low bits of t).
    const std::int32_t scale = static_cast<std::int32_t>(std::bit_cast<std::uint32_t>(t) << 23);
    float y = std::bit_cast<float>(std::bit_cast<std::int32_t>(p) + scale);
    y = x < -87.0f ? 0.0f : y;
    y = x > 88.0f ? std::numeric_limits<float>::infinity() : y;
    return x != x ? x : y;
}

TALUS_HD inline float log_fast(float x) {
    // x = 2^e m with m in [sqrt(1/2), sqrt(2)); log m = 2 atanh(s), s = (m - 1) / (m + 1), by
    // its series to s^9 (|s| < 0.172: truncation < 1e-9).
    constexpr float ln2_hi = 0.693145752f, ln2_lo = 1.42860677e-6f;
    const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
    const auto exponent_bits = static_cast<std::int32_t>((bits >> 23) & 0xffu);
    float m = std::bit_cast<float>((bits & 0x007fffffu) | 0x3f800000u);  // in [1, 2)
    const bool big = m > 1.41421356f;
    m = big ? 0.5f * m : m;
    const float e = static_cast<float>(exponent_bits - 127) + (big ? 1.0f : 0.0f);
    const float s = (m - 1.0f) / (m + 1.0f);
    const float z = s * s;
    const float p = 1.0f / 3.0f + z * (1.0f / 5.0f + z * (1.0f / 7.0f + z * (1.0f / 9.0f)));
    const float log_m = 2.0f * s + 2.0f * s * z * p;
    float y = e * ln2_hi + (log_m + e * ln2_lo);
    constexpr float inf = std::numeric_limits<float>::infinity();
    y = x < 1.17549435e-38f ? -inf : y;  // 0 and subnormals
    y = x == inf ? inf : y;
    y = x < 0.0f ? std::numeric_limits<float>::quiet_NaN() : y;
    return x != x ? x : y;
}

}  // namespace talus::friction
