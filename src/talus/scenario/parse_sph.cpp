// The SPH engine's tables (method = "sph"): [sph] and the SPH side of [[material]]; what a DEM
// scenario may not give and what an SPH one may not (docs/sph.md, "Scenario keys").
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "talus/scenario/parse.hpp"

namespace talus::scenario::parse {

namespace {

// The [[material]] keys of each engine (name and density are both's).
const std::vector<std::string> sph_only_material_keys{"model", "viscosity", "cohesion", "friction_angle", "dilatancy_angle", "regularization", "k0"};

// Which of the SPH keys each model takes.
std::vector<std::string> keys_of_model(const std::string& model) {
    if (model == "newtonian") return {"viscosity"};
    if (model == "drucker_prager") return {"cohesion", "friction_angle", "dilatancy_angle", "youngs_modulus", "poisson_ratio", "k0"};
    if (model == "rheological_dp") return {"cohesion", "friction_angle", "regularization"};
    return {};
}

}  // namespace

const std::vector<std::string>& dem_only_tables() {
    static const std::vector<std::string> t{"contact", "friction_law", "bond", "joint_set", "anchor", "particle", "clump", "zone", "stage"};
    return t;
}

void sph(TableReader& r, SphSpec& s) {
    s.dx = r.quantity("dx").value_or(0);
    s.cubic_spline = r.text("kernel") == "cubic_spline";
    s.h_over_dx = r.number("h_over_dx");
    s.delta = r.number("delta");
    if (const toml::node* n = r.node("sound_speed")) {
        if (n->value<std::string>() == std::optional<std::string>("auto"))
            s.sound_speed.reset();
        else
            s.sound_speed = r.quantity("sound_speed", Dimension::velocity, false, positive("a sound speed > 0, or \"auto\""));
    }
    s.cfl = r.number("cfl");
    s.artificial_viscosity = r.number("artificial_viscosity");
    s.artificial_stress = r.number("artificial_stress");
    s.no_slip = r.text("boundary") != "free_slip";
    s.linear_eos = r.text("equation_of_state") == "linear";
    s.dynamic_boundary = r.text("boundary_model") == "dynamic";
    s.gradient_correction = r.boolean("gradient_correction").value_or(true);
    s.boundary_layers = static_cast<int>(r.integer("boundary_layers").value_or(0));
    s.periodic_x_min = r.quantity("periodic_x_min");
    s.periodic_x_max = r.quantity("periodic_x_max");
    if (s.periodic_x_min.has_value() != s.periodic_x_max.has_value())
        r.diagnostics().error(r.where(), r.key_path(s.periodic_x_min ? "periodic_x_max" : "periodic_x_min"),
                              "missing; a periodic x needs both ends: expected periodic_x_min and periodic_x_max");
    if (s.periodic_x_min && s.periodic_x_max && !(*s.periodic_x_max > *s.periodic_x_min))
        r.diagnostics().error(r.where("periodic_x_max"), r.key_path("periodic_x_max"), "must exceed periodic_x_min");
    s.domain_min = r.vec3("domain_min");
    s.domain_max = r.vec3("domain_max");
    if (s.domain_min.has_value() != s.domain_max.has_value())
        r.diagnostics().error(r.where(), r.key_path(s.domain_min ? "domain_max" : "domain_min"),
                              "missing; the domain is a box: expected both domain_min and domain_max");
    if (s.domain_min && s.domain_max) {
        const Vec3 lo = *s.domain_min, hi = *s.domain_max;
        if (!(hi.x > lo.x && hi.y >= lo.y && hi.z > lo.z))
            r.diagnostics().error(r.where("domain_max"), r.key_path("domain_max"), "must exceed domain_min in x and z (and not be below it in y)");
    }
    r.check_unknown();
}

void sph_material(TableReader& r, MaterialSpec& m, Diagnostics& d) {
    m.model = r.choice("model").value_or("");
    if (!r.has("model"))
        d.error(r.where(), r.key_path("model"),
                "missing; an SPH material (method = \"sph\") needs its rheology: model = \"newtonian\", \"drucker_prager\" or \"rheological_dp\"");
    const std::vector<std::string> own = keys_of_model(m.model);
    auto takes = [&](const std::string& k) { return std::find(own.begin(), own.end(), k) != own.end(); };
    m.viscosity = takes("viscosity") ? r.number("viscosity") : 0;
    m.cohesion = takes("cohesion") ? r.number("cohesion") : 0;
    if (takes("friction_angle")) {
        m.friction_angle = r.quantity("friction_angle", Dimension::angle, true, r.declared("friction_angle").bounds).value_or(0);
        m.dilatancy_angle = takes("dilatancy_angle") ? r.number("dilatancy_angle") : 0;
        if (m.dilatancy_angle > m.friction_angle)
            d.error(r.where("dilatancy_angle"), r.key_path("dilatancy_angle"),
                    fmt::format("{:.4g} deg is above the friction angle {:.4g} deg; expected psi <= phi", m.dilatancy_angle * 180 / std::numbers::pi,
                                m.friction_angle * 180 / std::numbers::pi));
    }
    if (takes("youngs_modulus")) {
        m.youngs_modulus = r.quantity("youngs_modulus", Dimension::stress, true, r.declared("youngs_modulus").bounds).value_or(0);
        m.poisson_ratio = r.quantity("poisson_ratio").value_or(0.3);
        if (m.poisson_ratio >= 0.5 || m.poisson_ratio < 0)
            d.error(r.where("poisson_ratio"), r.key_path("poisson_ratio"),
                    fmt::format("{} is not a soil's Poisson's ratio; expected one in [0, 0.5) (0.5 would make the bulk modulus infinite)", m.poisson_ratio));
    }
    m.regularization = takes("regularization") ? r.number("regularization") : 100;
    if (takes("k0")) m.k0 = r.quantity("k0");
    // A key of another model, or of the DEM, says so.
    std::vector<std::string> applies{"name", "density", "model"};
    applies.insert(applies.end(), own.begin(), own.end());
    for (const Key& k : keys_of("material")) {
        if (!r.has(k.name) || std::find(applies.begin(), applies.end(), k.name) != applies.end()) continue;
        r.node(k.name);  // reported here, not again by check_unknown
        const bool sph_key = std::find(sph_only_material_keys.begin(), sph_only_material_keys.end(), k.name) != sph_only_material_keys.end() ||
                             k.name == "youngs_modulus" || k.name == "poisson_ratio";
        if (sph_key && !m.model.empty())
            d.error(r.where(k.name), r.key_path(k.name),
                    fmt::format("is not a key of model = \"{}\"; it takes {}", m.model, own.empty() ? "none" : fmt::format("{}", fmt::join(own, ", "))));
        else if (!sph_key)
            d.error(r.where(k.name), r.key_path(k.name),
                    fmt::format("is a DEM key, and this scenario's method is \"sph\"; an SPH material takes name, density, model{}{}",
                                own.empty() ? "" : ", ", fmt::join(own, ", ")));
    }
    r.check_unknown();
}

void report_sph_keys_in_dem(TableReader& r, Diagnostics& d) {
    for (const std::string& k : sph_only_material_keys)
        if (r.has(k)) {
            r.node(k);
            d.error(r.where(k), r.key_path(k), "is an SPH key, and this scenario's method is \"dem\"; expected it with method = \"sph\" only");
        }
}

}  // namespace talus::scenario::parse
