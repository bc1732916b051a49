#pragma once
// The Hertz-Mindlin contact model: springs that stiffen with the overlap.
#include <cmath>
#include <string_view>

#include "talus/core/hd.hpp"
#include "talus/dem/contact_params.hpp"

namespace talus::dem {

/// Hertz normal force with Mindlin's no-slip tangential stiffness (PFC's `hertz` model, LIGGGHTS'
/// `hertz` with its tangential history), evaluated by the shared spring-dashpot-slider
/// (LinearContact::evaluate) with the springs at the contact's overlap delta:
///
///   normal:     F_n = 4/3 E* sqrt(R*) delta^(3/2)          secant  k = 4/3 E* sqrt(R* delta)
///                                                          tangent dF_n/d delta = 2 E* sqrt(R* delta)
///   tangential: k_t = 8 G* sqrt(R* delta), F_t = -k_t xi (the history spring), Coulomb slip as linear
///   dashpots:   fractions of critical damping for the tangent stiffnesses, c_n = 2 beta sqrt(m* k_tan):
///               c grows as delta^(1/4), so the restitution does not depend on the impact speed
///               (damping.hpp converts restitution <-> beta for this model)
///   mixing:     1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b, 1/G* = (2 - nu_a)/G_a + (2 - nu_b)/G_b,
///               G = E / (2 (1 + nu)); R* = r_a r_b / (r_a + r_b), a wall's radius infinite
///
/// Units: E, E*, G* [Pa], nu [-], R*, delta [m]. Valid for elastic spheres with delta << R*.
/// The time step: the tangent stiffness grows without bound with delta; the automatic step uses
/// it at an overlap of reference_overlap x the particle's radius (critical_time_step).
/// Citations: Hertz (1882); Mindlin (1949); Johnson, Contact Mechanics (1985) ch. 4 and 7;
/// Itasca PFC hertz model; Di Renzo & Di Maio (2004), Chem. Eng. Sci. 59, 525-541.
struct HertzMindlinContact {
    static constexpr std::string_view name = "hertz";
    static constexpr Real reference_overlap = 0.01;  // of the radius, for the automatic time step

    /// rj = 0: a wall (R* = ri).
    TALUS_HD static Springs springs(const ContactParams& p, Real overlap, Real ri, Real rj) {
        const Real r_eff = rj > 0 ? ri * rj / (ri + rj) : ri;
        const Real a = std::sqrt(r_eff * (overlap > 0 ? overlap : 0));  // the contact radius [m]
        const Real tangent = 2 * p.modulus * a;
        return {tangent * (2.0 / 3.0), tangent, 8 * p.shear_modulus * a, 0.4};
    }
    /// The restitution of a normal impact with damping ratio beta (damping.hpp: the same at every speed).
    static Real restitution(Real beta, NormalMode mode);
    // Scenario keys (contact_params.hpp; defined in scenario/contact_model_keys.cpp).
    static std::vector<Key> material_keys();
    static void read_material(TableReader& r, ElasticConstants& e);
    static std::vector<std::pair<std::string, double>> material_values(const ElasticConstants& e);
    static void mix(const ElasticConstants& a, const ElasticConstants& b, ContactParams& p) {
        auto shear = [](const ElasticConstants& m) { return m.youngs_modulus / (2 * (1 + m.poisson_ratio)); };
        p.modulus = 1 / ((1 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus + (1 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus);
        p.shear_modulus = 1 / ((2 - a.poisson_ratio) / shear(a) + (2 - b.poisson_ratio) / shear(b));
    }
};

}  // namespace talus::dem
