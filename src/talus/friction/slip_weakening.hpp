#pragma once
// Slip weakening: from mu_s to mu_d over the slip distance D_c, linearly (mu_d reached at
// d = D_c) or exponentially (mu_d + (mu_s - mu_d) exp(-d / D_c)). d in m, as a magnitude.
#include <cmath>
#include <string>
#include <string_view>

#include "talus/core/hd.hpp"
#include "talus/friction/fast_math.hpp"
#include "talus/core/vec3.hpp"

namespace talus {

class TableReader;

namespace friction {

struct SlipWeakening {
    static constexpr std::string_view name = "slip_weakening";
    Real mu_s = 0.6, mu_d = 0.1;
    Real d_c = 1.0;  // [m], > 0 (checked when read)
    bool exponential = false;
    TALUS_HD Real mu(Real d, Real, Real) const {
        const Real x = std::fabs(d) / d_c;
        const Real smooth = mu_d + (mu_s - mu_d) * static_cast<Real>(exp_fast(static_cast<float>(-x)));
        const Real linear = x >= 1 ? mu_d : mu_s - (mu_s - mu_d) * x;
        // Both shapes, then a blend (not a select on the bool), so that loops over particles vectorize.
        const Real w = exponential ? 1.0 : 0.0;
        return w * smooth + (1 - w) * linear;
    }
    static SlipWeakening from_toml(TableReader& r);  // mu_s, mu_d, d_c, shape = "linear" | "exponential"
    std::string describe() const;
    template <class Put>
    void parameters(Put&& put) const {
        put("mu_s", mu_s);
        put("mu_d", mu_d);
        put("d_c", d_c, "m");
        put("shape", exponential ? "exponential" : "linear");
    }
};

}  // namespace friction
}  // namespace talus
