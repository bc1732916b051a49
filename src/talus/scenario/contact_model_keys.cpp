// The contact models' material keys (dem/contact_models.hpp's list): each model declares the
// keys of its elastic constants, reads them, and says what scenario.resolved.toml writes. The
// [[material]] table (keys.cpp), its parser (parse_model.cpp) and the resolved file
// (resolved.cpp) go through these for the material's contact_model.
#include <fmt/format.h>

#include "talus/core/toml_reader.hpp"
#include "talus/dem/contact_models.hpp"

namespace talus::dem {

namespace {
Key stiffness_key(std::string name, std::string meaning, std::string shown = "") {
    Key k;
    k.name = std::move(name);
    k.dimension = Dimension::stiffness;
    k.bounds = positive("a stiffness > 0");
    k.meaning = std::move(meaning);
    k.shown_default = std::move(shown);
    return k;
}
}  // namespace

std::vector<Key> LinearContact::material_keys() {
    return {stiffness_key("normal_stiffness",
                          "linear: per-body stiffness, PFC style; the contact takes the two bodies in series, k = kA kB / (kA + kB) (seed 000 Eq. "
                          "1); this or `contact_normal_stiffness` is required"),
            stiffness_key("shear_stiffness", "linear: per-body shear stiffness", "`normal_stiffness`"),
            stiffness_key("contact_normal_stiffness",
                          "linear, LAMMPS style: the stiffness of a contact between two bodies of this material (stored as twice the body "
                          "stiffness, so the series rule gives it back)"),
            stiffness_key("contact_shear_stiffness", "linear, LAMMPS style, as `contact_normal_stiffness`")};
}

void LinearContact::read_material(TableReader& r, ElasticConstants& e) {
    // Stiffness per body (PFC: contact = springs in series) or per contact (LAMMPS style).
    const auto kn = r.quantity("normal_stiffness"), ks = r.quantity("shear_stiffness");
    const auto ckn = r.quantity("contact_normal_stiffness"), cks = r.quantity("contact_shear_stiffness");
    if (kn && ckn)
        r.diagnostics().error(r.where("contact_normal_stiffness"), r.key_path("contact_normal_stiffness"),
                              "give normal_stiffness or contact_normal_stiffness, not both");
    if (!kn && !ckn && !r.has("normal_stiffness") && !r.has("contact_normal_stiffness"))
        r.diagnostics().error(r.where(), r.key_path("normal_stiffness"),
                              "missing; expected a stiffness like \"1e8 N/m\" (per body; the contact takes the two in series), or contact_model = "
                              "\"hertz\" with youngs_modulus and poisson_ratio");
    // Equal bodies in series give half the body stiffness; a contact value is stored doubled.
    e.normal_stiffness = kn ? *kn : (ckn ? 2 * *ckn : 0);
    e.shear_stiffness = ks ? *ks : (cks ? 2 * *cks : e.normal_stiffness);
}

std::vector<std::pair<std::string, double>> LinearContact::material_values(const ElasticConstants& e) {
    return {{"normal_stiffness", e.normal_stiffness}, {"shear_stiffness", e.shear_stiffness}};
}

std::vector<Key> HertzMindlinContact::material_keys() {
    Key youngs;
    youngs.name = "youngs_modulus";
    youngs.dimension = Dimension::stress;
    youngs.bounds = positive("a modulus > 0");
    youngs.meaning =
        "hertz: the grains' Young's modulus E, e.g. \"70 GPa\" (required with `contact_model = \"hertz\"`); SPH `drucker_prager`: the soil's "
        "(required)";
    Key poisson;
    poisson.name = "poisson_ratio";
    poisson.bounds = Bounds{-1.0, 0.5, true, "a Poisson's ratio in (-1, 0.5]"};
    poisson.meaning = "hertz: the grains' Poisson's ratio nu (required with `contact_model = \"hertz\"`); SPH `drucker_prager`: the soil's (default 0.3)";
    return {youngs, poisson};
}

void HertzMindlinContact::read_material(TableReader& r, ElasticConstants& e) {
    for (const char* key : {"youngs_modulus", "poisson_ratio"})
        if (!r.has(key))
            r.diagnostics().error(r.where(), r.key_path(key), "missing; contact_model = \"hertz\" needs youngs_modulus (e.g. \"70 GPa\") and poisson_ratio (e.g. 0.25)");
    e.youngs_modulus = r.quantity("youngs_modulus").value_or(0);
    e.poisson_ratio = r.quantity("poisson_ratio").value_or(0);
}

std::vector<std::pair<std::string, double>> HertzMindlinContact::material_values(const ElasticConstants& e) {
    return {{"youngs_modulus", e.youngs_modulus}, {"poisson_ratio", e.poisson_ratio}};
}

}  // namespace talus::dem
