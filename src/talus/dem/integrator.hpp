#pragma once
// The integrator's per-particle work as TALUS_HD functors over plain views (pointers and
// scalars, no std::vector, std::string, std::visit or allocation inside): the host step runs them
// through backend::Host, and the same headers compile into the CUDA kernels (backend/cuda/).
// Velocity Verlet around the force passes; PFC local damping on the half-step velocity.
#include <cmath>
#include <cstdint>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"
#include "talus/dem/particles.hpp"

namespace talus::dem {

/// Per-class properties that are not pairwise.
struct ClassProperties {
    Real local_damping = 0;  // PFC local damping alpha [-]
};

/// The first half kick and the drift of particle i. Returns whether it has moved more than
/// half the neighbour skin since the last rebuild (`trigger` = (skin / 2)^2).
struct KickDrift {
    Vec3* velocity;
    Vec3* angular_velocity;
    Vec3* position;
    Real* path_length;
    const Vec3* force;
    const Vec3* torque;
    const Real* inv_mass;
    const Real* inv_inertia;
    const Vec3* reference_position;  // at the last rebuild
    Real dt, half_dt, trigger;
    bool planar, rotation_frozen;

    TALUS_HD bool operator()(std::size_t i) const {
        Vec3& v = velocity[i];
        Vec3& w = angular_velocity[i];
        v += (half_dt * inv_mass[i]) * force[i];
        if (!rotation_frozen) w += (half_dt * inv_inertia[i]) * torque[i];
        if (planar) {
            v.y = 0;
            w.x = w.z = 0;
        }
        position[i] += dt * v;
        path_length[i] += dt * norm(v);
        return norm2(position[i] - reference_position[i]) > trigger;
    }
};

/// PFC local damping of one component of a load (force or moment) against its rate (velocity
/// or angular velocity): -alpha |load| sign(rate); adds the work it does over dt.
TALUS_HD inline void damp_component(Real alpha, Real& load, Real rate, Real dt, Real& work) {
    if (rate == 0) return;
    const Real d = alpha * std::fabs(load);
    load -= std::copysign(d, rate);
    work += d * std::fabs(rate) * dt;
}

/// Particle i's own terms once its contact forces are summed: gravity, PFC local damping (a
/// force -alpha |F| sign(v) per component, on moments too, not on prescribed motion, where the
/// force is the reaction a platen measures), the 2D constraint, and the second half kick.
/// The work local damping does is added to `damping_work`.
struct FinishForces {
    Vec3* force;
    Vec3* torque;
    Vec3* velocity;
    Vec3* angular_velocity;
    const Real* mass;
    const Real* inv_mass;
    const Real* inv_inertia;
    const std::int32_t* contact_class;
    const std::uint8_t* fixed;       // FixedFlags
    const ClassProperties* classes;  // by contact class
    Vec3 gravity;
    Real dt, half_dt;
    bool planar, kick, rotation_frozen;
    const std::int32_t* body = nullptr;  // with clumps: a member's forces stay its contacts' (its clump adds the rest)

    TALUS_HD void operator()(std::size_t i, Real& damping_work) const {
        if (body && body[i] >= 0) return;
        Vec3& f = force[i];
        f += mass[i] * gravity;
        const Real alpha = classes[contact_class[i]].local_damping;
        if (alpha > 0) {
            const Vec3& v = velocity[i];
            const Vec3& w = angular_velocity[i];
            Vec3& m = torque[i];
            const bool free_translation = !(fixed[i] & fixed_translation);
            const bool free_rotation = !(fixed[i] & fixed_rotation);
            for (int k = 0; k < 3; ++k) {
                if (free_translation) damp_component(alpha, f[k], v[k], dt, damping_work);
                if (free_rotation) damp_component(alpha, m[k], w[k], dt, damping_work);
            }
        }
        if (planar) {
            f.y = 0;
            torque[i].x = torque[i].z = 0;
        }
        if (kick) {  // the second half kick of velocity Verlet, while the particle is in cache
            velocity[i] += (half_dt * inv_mass[i]) * f;
            if (!rotation_frozen) angular_velocity[i] += (half_dt * inv_inertia[i]) * torque[i];
        }
    }
};

}  // namespace talus::dem
