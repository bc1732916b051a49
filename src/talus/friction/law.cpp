#include "talus/friction/law.hpp"

#include <fmt/format.h>

namespace talus::friction {

bool preset(const std::string& name, FrictionLaw& out) {
    if (name == "yigong_full") {  // seed 001 Eqs. 6 and 7 in Eq. 1
        out = Mizoguchi{};
        return true;
    }
    if (name == "yigong") {  // seed 001 Eq. 8: mu = 0.1 + 0.54 exp(ln(0.05) d / D_c(V, sigma))
        Mizoguchi m;
        m.v_c = 0;
        m.sigma_c = 0;
        out = m;
        return true;
    }
    return false;
}

std::string describe(const FrictionLaw& law) {
    struct Describe {
        std::string operator()(const Constant& c) const { return fmt::format("constant: mu = {}", c.value); }
        std::string operator()(const Mizoguchi& m) const {
            return fmt::format("mizoguchi: mu_p = {}, mu_inf = {}, V_c = {} m/s, sigma_c = {} MPa, D_c = {} V^{} + {} sigma^{} m{}", m.mu_p, m.mu_inf,
                               m.v_c, m.sigma_c, m.dc_a, m.dc_b, m.dc_c, m.dc_e, m.cap_at_peak ? " (mu_ss capped at mu_p)" : "");
        }
        std::string operator()(const VelocityWeakening& v) const {
            return fmt::format("velocity_weakening: mu_s = {}, mu_w = {}, V_w = {} m/s", v.mu_s, v.mu_w, v.v_w);
        }
        std::string operator()(const SlipWeakening& s) const {
            return fmt::format("slip_weakening ({}): mu_s = {}, mu_d = {}, D_c = {} m", s.exponential ? "exponential" : "linear", s.mu_s, s.mu_d,
                               s.d_c);
        }
    };
    return std::visit(Describe{}, law);
}

}  // namespace talus::friction
