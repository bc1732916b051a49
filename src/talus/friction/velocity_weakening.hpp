#pragma once
// Velocity weakening (Lucas et al. 2014): mu = mu_w + (mu_s - mu_w) / (1 + V / V_w).
// V in m/s, as a magnitude; mu_s at rest, tending to mu_w fast.
#include <cmath>
#include <string>
#include <string_view>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"

namespace talus {

class TableReader;

namespace friction {

struct VelocityWeakening {
    static constexpr std::string_view name = "velocity_weakening";
    Real mu_s = 0.6;  // static
    Real mu_w = 0.1;  // fully weakened
    Real v_w = 1.0;   // [m/s], > 0 (checked when read)
    TALUS_HD Real mu(Real, Real v, Real) const { return mu_w + (mu_s - mu_w) / (1 + std::fabs(v) / v_w); }
    static VelocityWeakening from_toml(TableReader& r);  // mu_s, mu_w, v_w
    std::string describe() const;
    template <class Put>
    void parameters(Put&& put) const {
        put("mu_s", mu_s);
        put("mu_w", mu_w);
        put("v_w", v_w, "m/s");
    }
};

}  // namespace friction
}  // namespace talus
