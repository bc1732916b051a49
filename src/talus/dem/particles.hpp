#pragma once
// Particle store: one array per quantity (struct of arrays), in the solver's current order.
#include <cstdint>
#include <vector>

#include "talus/core/vec3.hpp"

namespace talus::dem {

/// Bit flags for prescribed motion.
enum FixedFlags : std::uint8_t {
    fixed_none = 0,
    fixed_translation = 1,  // velocity kept as given (zero for a fixed particle)
    fixed_rotation = 2,     // angular velocity kept as given
    fixed_left_domain = 4,  // parked where it left the domain (with both of the above)
};

struct Particles {
    std::vector<Vec3> position, velocity, angular_velocity, force, torque;
    std::vector<Vec3> initial_position;
    std::vector<Real> radius, mass, inertia;
    std::vector<Real> inv_mass, inv_inertia;  // 0 where the motion is fixed
    std::vector<Real> path_length;            // distance travelled [m]
    std::vector<Real> friction;               // particle-mode friction law: the particle's mu (NaN: none)
    std::vector<Real> normal_stress;          // mean normal stress from contacts [Pa] (particle-mode laws' input; see Solver::normal_stress_field)
    std::vector<std::int32_t> material;       // index into the solver's materials
    std::vector<std::int32_t> group;          // index into the scenario's group names
    std::vector<std::int32_t> contact_class;  // index into the contact property table
    std::vector<std::uint8_t> fixed;          // FixedFlags
    std::vector<std::int64_t> id;             // stable id (0-based, order of creation)
    std::vector<std::int32_t> body;           // the clump it is a member of (Solver::clumps), or -1

    std::size_t size() const { return position.size(); }

    void resize(std::size_t n);

    /// Sets radius, mass and inertia of particle i: a sphere, or in 2D a disk of unit
    /// thickness; inverse mass and inertia are 0 when it is fixed.
    void set_solid(std::size_t i, Real r, Real density, int dimension, bool is_fixed);

    /// inv_mass and inv_inertia of particle i from inertia m and I (its own, or a density-scaled
    /// stage's larger ones); 0 where its motion is fixed, and for a clump's member (its clump
    /// moves it).
    void set_inverse_inertia(std::size_t i, Real m, Real I) {
        const bool member = body[i] >= 0;
        inv_mass[i] = member || (fixed[i] & fixed_translation) ? 0 : 1 / m;
        inv_inertia[i] = member || (fixed[i] & fixed_rotation) ? 0 : 1 / I;
    }

    /// Reorders every per-particle array: new[i] = old[order[i]].
    void permute(const std::vector<std::int32_t>& order, int threads = 1);
};

}  // namespace talus::dem
