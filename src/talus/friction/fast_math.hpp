#pragma once
// exp and log for the friction laws, evaluated for every particle or contact at every step.
// Written with selects instead of branches, so that a loop over particles vectorizes (glibc's
// exp and pow are scalar calls, and they were most of a particle-mode step), and so that CPU
// and GPU give the same numbers.
//
// Accuracy (tests/unit/test_friction_laws.cpp): within 4 ulp of std::exp and std::log. Limits:
// exp_fast gives 0 below x = -708 (where std::exp goes subnormal) and infinity above 709;
// log_fast takes subnormal inputs (< 2.2e-308) as 0 (-infinity). NaN gives NaN.
#include <bit>
#include <cstdint>
#include <limits>

#include "talus/core/hd.hpp"

namespace talus::friction {

TALUS_HD inline double exp_fast(double x) {
    // x = n ln 2 + r with |r| <= ln 2 / 2; e^r by its Taylor series to r^13 (truncation < 1e-17).
    constexpr double log2e = 1.4426950408889634, ln2_hi = 0.6931471803691238, ln2_lo = 1.9082149292705877e-10;
    constexpr double shifter = 6755399441055744.0;  // 1.5 x 2^52: the sum's low bits hold round(x log2e)
    const double xc = x < -708.0 ? -708.0 : (x > 709.0 ? 709.0 : x);
    const double t = xc * log2e + shifter;
    const double n = t - shifter;
    const double r = (xc - n * ln2_hi) - n * ln2_lo;
    // Estrin's scheme: independent pairs, so the multiplications overlap instead of waiting
    // for each other as in Horner's.
    const double r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
    const double p01 = 1.0 + r, p23 = 0.5 + r * (1.0 / 6.0), p45 = 1.0 / 24.0 + r * (1.0 / 120.0);
    const double p67 = 1.0 / 720.0 + r * (1.0 / 5040.0), p89 = 1.0 / 40320.0 + r * (1.0 / 362880.0);
    const double p1011 = 1.0 / 3628800.0 + r * (1.0 / 39916800.0), p1213 = 1.0 / 479001600.0 + r * (1.0 / 6227020800.0);
    const double q0 = p01 + r2 * p23, q1 = p45 + r2 * p67, q2 = p89 + r2 * p1011;
    const double p = (q0 + r4 * q1) + r8 * (q2 + r4 * p1213);
    // Times 2^n: add n to the exponent field (n << 52, from the low bits of t).
    const std::int64_t scale = std::bit_cast<std::int64_t>(t) << 52;
    double y = std::bit_cast<double>(std::bit_cast<std::int64_t>(p) + scale);
    y = x < -708.0 ? 0.0 : y;
    y = x > 709.0 ? std::numeric_limits<double>::infinity() : y;
    return x != x ? x : y;
}

TALUS_HD inline double log_fast(double x) {
    // x = 2^e m with m in [sqrt(1/2), sqrt(2)); log m = 2 atanh(s), s = (m - 1) / (m + 1), by
    // its series to s^21 (|s| < 0.172: truncation < 1e-18).
    constexpr double ln2_hi = 0.6931471803691238, ln2_lo = 1.9082149292705877e-10;
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
    const std::uint64_t exponent_bits = (bits >> 52) & 0x7ff;
    double m = std::bit_cast<double>((bits & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL);  // in [1, 2)
    const bool big = m > 1.4142135623730951;
    m = big ? 0.5 * m : m;
    // The exponent as a double without a 64-bit integer conversion (AVX2 has none): 2^52 + e, minus 2^52.
    const double e = (std::bit_cast<double>(0x4330000000000000ULL | exponent_bits) - 4503599627370496.0) - 1023.0 + (big ? 1.0 : 0.0);
    const double s = (m - 1.0) / (m + 1.0);
    const double z = s * s;
    double p = 1.0 / 21.0;
    p = p * z + 1.0 / 19.0;
    p = p * z + 1.0 / 17.0;
    p = p * z + 1.0 / 15.0;
    p = p * z + 1.0 / 13.0;
    p = p * z + 1.0 / 11.0;
    p = p * z + 1.0 / 9.0;
    p = p * z + 1.0 / 7.0;
    p = p * z + 1.0 / 5.0;
    p = p * z + 1.0 / 3.0;
    const double log_m = 2.0 * s + 2.0 * s * z * p;
    double y = e * ln2_hi + (log_m + e * ln2_lo);
    constexpr double inf = std::numeric_limits<double>::infinity();
    y = x < 2.2250738585072014e-308 ? -inf : y;  // 0 and subnormals
    y = x == inf ? inf : y;
    y = x < 0.0 ? std::numeric_limits<double>::quiet_NaN() : y;
    return x != x ? x : y;
}

}  // namespace talus::friction
