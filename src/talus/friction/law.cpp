#include "talus/friction/law.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include "talus/core/toml_reader.hpp"

namespace talus::friction {

namespace {

Real coefficient(TableReader& r, std::string_view key, Real fallback) {
    return r.quantity_or(key, Dimension::dimensionless, fallback, non_negative("a friction coefficient >= 0"));
}

template <class Law>
concept HasPresets = requires {
    Law::presets;
};

}  // namespace

Constant Constant::from_toml(TableReader& r) {
    return Constant{r.quantity("mu", Dimension::dimensionless, true, non_negative("a friction coefficient >= 0")).value_or(0)};
}

std::string Constant::describe() const { return fmt::format("constant: mu = {}", value); }

std::optional<Mizoguchi> Mizoguchi::preset(std::string_view preset_name) {
    if (preset_name == "yigong_full") return Mizoguchi{};  // seed 001 Eqs. 6 and 7 in Eq. 1
    if (preset_name == "yigong") {                         // seed 001 Eq. 8: mu = 0.1 + 0.54 exp(ln(0.05) d / D_c(V, sigma))
        Mizoguchi m;
        m.v_c = 0;
        m.sigma_c = 0;
        return m;
    }
    return std::nullopt;
}

Mizoguchi Mizoguchi::from_toml(TableReader& r, const Mizoguchi& base) {
    Mizoguchi m = base;
    m.mu_p = coefficient(r, "mu_p", m.mu_p);
    m.mu_inf = coefficient(r, "mu_inf", m.mu_inf);
    m.v_c = r.quantity_or("v_c", Dimension::velocity, m.v_c, non_negative("a speed >= 0 (0: no rate term)"));
    // sigma_c with a unit is converted; a bare number is in MPa, as the seed fitted it.
    if (const toml::node* n = r.node("sigma_c"); n && n->is_number()) {
        m.sigma_c = n->value<double>().value_or(m.sigma_c);
        if (m.sigma_c < 0)
            r.diagnostics().error(n->source(), r.key_path("sigma_c"),
                                  fmt::format("{} is negative; expected a stress >= 0 in MPa (0: no stress term)", m.sigma_c));
    } else if (n) {
        m.sigma_c = r.quantity("sigma_c", Dimension::stress, false, non_negative("a stress >= 0 (0: no stress term)")).value_or(0) * 1e-6;
    }
    m.dc_a = r.quantity_or("dc_a", Dimension::dimensionless, m.dc_a, non_negative("a D_c coefficient >= 0 [m per (m/s)^b]"));
    m.dc_b = r.quantity_or("dc_b", Dimension::dimensionless, m.dc_b, unbounded());
    m.dc_c = r.quantity_or("dc_c", Dimension::dimensionless, m.dc_c, non_negative("a D_c coefficient >= 0 [m per MPa^e]"));
    m.dc_e = r.quantity_or("dc_e", Dimension::dimensionless, m.dc_e, unbounded());
    m.cap_at_peak = r.boolean("cap_at_peak", false).value_or(true);
    return m;
}

std::string Mizoguchi::describe() const {
    return fmt::format("mizoguchi: mu_p = {}, mu_inf = {}, V_c = {} m/s, sigma_c = {} MPa, D_c = {} V^{} + {} sigma^{} m{}", mu_p, mu_inf, v_c,
                       sigma_c, dc_a, dc_b, dc_c, dc_e, cap_at_peak ? " (mu_ss capped at mu_p)" : "");
}

VelocityWeakening VelocityWeakening::from_toml(TableReader& r) {
    VelocityWeakening v;
    v.mu_s = coefficient(r, "mu_s", v.mu_s);
    v.mu_w = coefficient(r, "mu_w", v.mu_w);
    v.v_w = r.quantity_or("v_w", Dimension::velocity, v.v_w, positive("a speed > 0"));
    return v;
}

std::string VelocityWeakening::describe() const { return fmt::format("velocity_weakening: mu_s = {}, mu_w = {}, V_w = {} m/s", mu_s, mu_w, v_w); }

SlipWeakening SlipWeakening::from_toml(TableReader& r) {
    SlipWeakening w;
    w.mu_s = coefficient(r, "mu_s", w.mu_s);
    w.mu_d = coefficient(r, "mu_d", w.mu_d);
    w.d_c = r.quantity_or("d_c", Dimension::length, w.d_c, positive("a slip distance > 0"));
    w.exponential = r.choice("shape", {"linear", "exponential"}, false).value_or("linear") == "exponential";
    return w;
}

std::string SlipWeakening::describe() const {
    return fmt::format("slip_weakening ({}): mu_s = {}, mu_d = {}, D_c = {} m", exponential ? "exponential" : "linear", mu_s, mu_d, d_c);
}

std::vector<std::string> law_names() {
    std::vector<std::string> names, presets;
    for_each_law([&]<class Law>(const Law&) {
        names.emplace_back(Law::name);
        if constexpr (HasPresets<Law>)
            for (auto p : Law::presets) presets.emplace_back(p);
    });
    names.insert(names.end(), presets.begin(), presets.end());
    return names;
}

std::optional<FrictionLaw> law_from_toml(const std::string& name, TableReader& r) {
    std::optional<FrictionLaw> out;
    for_each_law([&]<class Law>(const Law&) {
        if (out) return;
        if (name == Law::name) out = Law::from_toml(r);
        if constexpr (HasPresets<Law>)
            if (auto base = Law::preset(name)) out = Law::from_toml(r, *base);  // the preset, its constants overridable
    });
    return out;
}

bool preset(const std::string& name, FrictionLaw& out) {
    bool found = false;
    for_each_law([&]<class Law>(const Law&) {
        if constexpr (HasPresets<Law>)
            if (auto p = Law::preset(name); p && !found) {
                out = *p;
                found = true;
            }
    });
    return found;
}

std::string describe(const FrictionLaw& law) {
    return std::visit([](const auto& l) { return l.describe(); }, law);
}

}  // namespace talus::friction
