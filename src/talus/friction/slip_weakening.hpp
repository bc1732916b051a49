#pragma once
// Slip weakening: from mu_s to mu_d over the slip distance D_c, linearly (mu_d reached at
// d = D_c) or exponentially (mu_d + (mu_s - mu_d) exp(-d / D_c)). d in m, as a magnitude.
#include <cmath>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"

namespace talus::friction {

struct SlipWeakening {
    Real mu_s = 0.6, mu_d = 0.1;
    Real d_c = 1.0;            // [m], > 0 (checked when read)
    bool exponential = false;
    TALUS_HD Real mu(Real d, Real, Real) const {
        const Real x = std::fabs(d) / d_c;
        if (exponential) return mu_d + (mu_s - mu_d) * std::exp(-x);
        return x >= 1 ? mu_d : mu_s - (mu_s - mu_d) * x;
    }
};

}  // namespace talus::friction
