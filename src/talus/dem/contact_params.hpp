#pragma once
// What every contact model shares (contact_models.hpp): a class pair's contact properties, and
// the springs a model gives a contact at its overlap, which the one spring-dashpot-slider
// evaluator (LinearContact::evaluate) then uses.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"

namespace talus {
struct Key;  // core/toml_reader.hpp: a model declares its scenario keys
class TableReader;
}  // namespace talus

namespace talus::dem {

enum class NormalMode : std::uint8_t { full, no_tension };
enum class SlipRule : std::uint8_t { pfc, lammps };

/// A class pair's contact: its model (a tag in ContactModels), the model's elastic constants and
/// the damping, slip and rolling properties every model has.
struct ContactParams {
    Real normal_stiffness = 0;  // linear: k_n [N/m]
    Real shear_stiffness = 0;   // linear: k_t [N/m]
    Real friction = 0;          // mu [-]
    Real normal_damping = 0;    // beta_n [-] or gamma_n [1/s] (damping_is_rate)
    Real shear_damping = 0;     // beta_t [-] or gamma_t [1/s]
    bool damping_is_rate = false;
    NormalMode normal_mode = NormalMode::full;
    SlipRule slip_rule = SlipRule::pfc;
    Real rolling_friction = 0;  // mu_r [-]; 0 disables rolling resistance
    std::uint8_t model = 0;     // the contact model's tag (index in ContactModels)
    Real modulus = 0;           // hertz: the contact modulus E* [Pa]
    Real shear_modulus = 0;     // hertz: the contact shear modulus G* [Pa]
};

/// A contact's springs at its overlap now, as its model gives them.
struct Springs {
    Real normal;   // secant stiffness: the elastic normal force is normal x overlap [N/m]
    Real tangent;  // dF_n / d overlap [N/m]: what the dashpots' critical damping and the rolling spring use
    Real shear;    // k_t [N/m]
    Real energy;   // the elastic normal energy is energy x normal x overlap^2 (1/2 linear, 2/5 Hertz)
};

/// A material's elastic constants, of which each model reads its own (the mixing rules).
/// Each model also declares the material keys that give them, defined with the scenario code
/// (scenario/contact_model_keys.cpp, as friction laws' from_toml are in friction/law.cpp):
///   static std::vector<Key> material_keys();           the keys, for the parser and the reference
///   static void read_material(TableReader&, ElasticConstants&);   read them, reporting what is missing
///   static std::vector<std::pair<std::string, double>> material_values(const ElasticConstants&);
///                                                      what scenario.resolved.toml writes
struct ElasticConstants {
    Real normal_stiffness = 0, shear_stiffness = 0;  // linear: per body [N/m]
    Real youngs_modulus = 0, poisson_ratio = 0;      // hertz: E [Pa], nu [-]
};

}  // namespace talus::dem
