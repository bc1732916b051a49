#pragma once
// Slip-, rate- and stress-dependent weakening (Mizoguchi et al.; seed 001 Eqs. 1, 4, 5):
//   mu(d, V, sigma) = mu_ss + (mu_p - mu_ss) exp(ln(0.05) d / D_c)
//   mu_ss(V, sigma) = mu_inf + mu_p (exp(-V / V_c) + exp(-sigma / sigma_c))
//   D_c(V, sigma)   = a V^b + c sigma^e
// V in m/s, sigma in MPa (converted from Pa here), d and D_c in m, as the seed fitted them.
// D_c is the slip over which mu loses 95 % of (mu_p - mu_ss). V_c or sigma_c = 0 drops that
// term of mu_ss (seed Eq. 8 drops both).
//
// Domain: d < 0, V < 0, sigma < 0 count as their magnitudes. V = 0 or sigma = 0 with a
// negative exponent make D_c infinite: no weakening, mu = mu_p. D_c = 0 (no term left) means
// instant weakening: mu = mu_ss for any d > 0. Eq. 4 exceeds mu_p at low V and sigma (up to
// mu_inf + 2 mu_p): with cap_at_peak (default) mu_ss is capped at mu_p, so the law never
// strengthens with slip (see docs/friction.md).
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

#include "talus/friction/fast_math.hpp"

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"

namespace talus {

class TableReader;

namespace friction {

struct Mizoguchi {
    static constexpr std::string_view name = "mizoguchi";
    /// Starting points a scenario names instead (law = "yigong"), any constant then overridable:
    /// "yigong_full" is seed 001's Eqs. 6 and 7 (the defaults below); "yigong" its Eq. 8
    /// (V_c = sigma_c = 0: mu = 0.1 + 0.54 exp(ln(0.05) d / D_c(V, sigma))).
    static constexpr std::array<std::string_view, 2> presets{"yigong", "yigong_full"};
    static std::optional<Mizoguchi> preset(std::string_view preset_name);
    Real mu_p = 0.64;                // peak
    Real mu_inf = 0.10;              // steady state at infinite V and sigma
    Real v_c = 1 / 6.4;              // [m/s]; 0 = no rate term in mu_ss
    Real sigma_c = 1 / 1.6;          // [MPa]; 0 = no stress term in mu_ss
    Real dc_a = 0.52, dc_b = -0.84;  // D_c rate term a V^b [m]
    Real dc_c = 2.5, dc_e = -1.1;    // D_c stress term c sigma^e [m]
    bool cap_at_peak = true;

    // Branch-free, so that loops over particles vectorize (see fast_math.hpp): every term is
    // computed, and the special cases are picked by selects on the inputs, since GCC does not
    // vectorize a select on a constant of the law; those enter as arithmetic instead.

    // The transcendental parts in float (fast_math.hpp). The combination is in T, the type of
    // the inputs: double where a caller has doubles (values that need no transcendental stay
    // exact), float where a loop wants all its lanes in float (the contact-mode batch: 16 lanes
    // of a 512-bit vector instead of 8).

    /// a x^b for x >= 0, with its limit at x = 0 (infinite for b < 0, a for b = 0, 0 for b > 0).
    TALUS_HD static float power_term(float a, float x, float b) {
        const float p = a * exp_fast(b * log_fast(x));  // x = 0: log = -inf, so exp gives inf or 0
        // NaN only from 0 x inf: b = 0 at x = 0 (the limit is a), or a = 0 (the term is 0).
        const float fallback = a * static_cast<float>(b == 0);
        return p != p ? fallback : p;
    }
    /// exp(-x / c), or 0 when c = 0 (the term is off: -x / 0 = -inf, or NaN at x = 0).
    TALUS_HD static float decay_term(float x, float c) {
        const float e = exp_fast(-x * (1 / c));  // 1 / c: once per loop, not per particle
        return e != e ? 0.0f : e;
    }
    /// The steady state; without_terms: V_c = sigma_c = 0 is known (seed Eq. 8), and the two
    /// exponentials, which would be 0, are not computed (the same result, for loops that know).
    template <bool without_terms = false, class T = Real>
    TALUS_HD T steady(T v, T sigma_mpa) const {
        T ss = static_cast<T>(mu_inf);
        if constexpr (!without_terms)
            ss += static_cast<T>(mu_p) * static_cast<T>(decay_term(static_cast<float>(v), static_cast<float>(v_c)) +
                                                        decay_term(static_cast<float>(sigma_mpa), static_cast<float>(sigma_c)));
        const T cap = static_cast<T>(mu_p) / static_cast<T>(cap_at_peak);  // no cap: inf (or NaN, which caps nothing either)
        return ss > cap ? cap : ss;
    }
    TALUS_HD float weakening_distance(float v, float sigma_mpa) const {
        return power_term(static_cast<float>(dc_a), v, static_cast<float>(dc_b)) +
               power_term(static_cast<float>(dc_c), sigma_mpa, static_cast<float>(dc_e));
    }
    /// True when mu_ss has no V or sigma term (seed Eq. 8): mu<true> may then be used.
    TALUS_HD bool steady_is_constant() const { return !(v_c > 0) && !(sigma_c > 0); }
    template <bool without_terms = false, class T = Real>
    TALUS_HD Real mu(T d, T v, T sigma) const {
        static_assert(std::is_same_v<T, double> || std::is_same_v<T, float>);
        d = std::fabs(d);
        v = std::fabs(v);
        const T s = std::fabs(sigma) * static_cast<T>(1e-6);  // Pa -> MPa
        const T ss = steady<without_terms>(v, s);
        const float dc = weakening_distance(static_cast<float>(v), static_cast<float>(s));
        const T decay = exp_fast(-2.99573227f * static_cast<float>(d) / dc);  // ln(0.05) = -2.9957; d / inf = 0
        T out = ss + (static_cast<T>(mu_p) - ss) * decay;
        out = dc > 0.0f ? out : ss;  // D_c = 0: instant weakening
        return d == 0 ? mu_p : static_cast<Real>(out);
    }
    /// mu_p, mu_inf, v_c, sigma_c (a bare number in MPa, as the seed fitted it), dc_a, dc_b,
    /// dc_c, dc_e, cap_at_peak, over `base` (the defaults, or a preset).
    static Mizoguchi from_toml(TableReader& r, const Mizoguchi& base);
    static Mizoguchi from_toml(TableReader& r) { return from_toml(r, Mizoguchi{}); }
    std::string describe() const;
    template <class Put>
    void parameters(Put&& put) const {
        put("mu_p", mu_p);
        put("mu_inf", mu_inf);
        put("v_c", v_c, "m/s");
        put("sigma_c", sigma_c, "MPa as a bare number, or a stress with its unit");  // written bare: MPa
        put("dc_a", dc_a, "m per (m/s)^dc_b");
        put("dc_b", dc_b);
        put("dc_c", dc_c, "m per MPa^dc_e");
        put("dc_e", dc_e);
        put("cap_at_peak", cap_at_peak);
    }
};

}  // namespace friction
}  // namespace talus
