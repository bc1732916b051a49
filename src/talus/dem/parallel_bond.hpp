#pragma once
// The parallel bond of Potyondy and Cundall (2004), as PFC and seeds 000 and 002 use it: a
// cemented patch of radius R = multiplier x min(r_i, r_j) between two particles, acting in
// parallel with their linear contact. It carries a normal force, a shear force, a bending
// and (3D) a twisting moment, each grown incrementally from the relative motion through
// stiffnesses per unit area, and breaks for good when the largest tensile or shear stress on
// its section reaches the strength.
#include <cmath>
#include <cstdint>
#include <numbers>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"

namespace talus::dem {

struct ParallelBond {
    struct Params {
        Real normal_stiffness = 0;   // k_n per area [Pa/m]; or from the modulus:
        Real shear_stiffness = 0;    // k_s per area [Pa/m]
        Real effective_modulus = 0;  // E [Pa]: k_n = E / (r_i + r_j), k_s = k_n / stiffness_ratio (PFC)
        Real stiffness_ratio = 1;    // k_n / k_s
        Real radius_multiplier = 1;  // lambda
        Real tensile_strength = 0;   // sigma_c [Pa]
        Real cohesion = 0;           // tau_c = cohesion + compression x shear_friction [Pa]
        Real shear_friction = 0;     // tan(friction angle) [-], kept as the tangent (used every step); 0 = the cohesion alone
        Real contact_friction = -1;  // friction of the linear contact in parallel (a joint's); < 0 = the pair table's
    };

    /// The section: area, bending and polar moments, and the stiffnesses per area of this
    /// bond. 2D: a rectangle 2R x 1 m (no twisting). The derived terms spare the step's
    /// divisions.
    struct Section {
        Real radius, area, inertia, polar, kn, ks;
        Real inv_area, r_over_inertia, r_over_polar;  // 1/A, R/I, R/J (0 in 2D)
    };
    TALUS_HD static Section section(const Params& p, Real ri, Real rj, int dimension) {
        // Evaluated every step for every bond (cheaper than storing it): one division.
        const Real R = p.radius_multiplier * (ri < rj ? ri : rj);
        const Real kn = p.effective_modulus > 0 ? p.effective_modulus / (ri + rj) : p.normal_stiffness;
        const Real ks = p.effective_modulus > 0 ? kn / p.stiffness_ratio : p.shear_stiffness;
        const Real pi = std::numbers::pi, inv_r = 1 / R;
        if (dimension == 2)  // a 2R x 1 m rectangle: A = 2R, I = 2R^3/3
            return {R, 2 * R, 2 * R * R * R / 3, 0, kn, ks, 0.5 * inv_r, 1.5 * inv_r * inv_r, 0};
        // a disk: A = pi R^2, I = pi R^4 / 4, J = 2 I
        const Real inv_r3 = inv_r * inv_r * inv_r;
        return {R, pi * R * R, 0.25 * pi * R * R * R * R, 0.5 * pi * R * R * R * R, kn, ks, inv_r * inv_r / pi, 4 * inv_r3 / pi, 2 * inv_r3 / pi};
    }

    enum class Break : int { none = 0, tension = 1, shear = 2 };

    /// State carried from step to step, as the force and moments on particle i.
    struct State {
        Real normal_force = 0;  // > 0 tension [N]
        Vec3 shear_force;       // [N]
        Vec3 bending_moment;    // [N m]
        Real twisting_moment = 0;
    };

    /// Shear strength under the section's mean normal stress (compression adds friction).
    TALUS_HD static Real shear_strength(const Params& p, const State& s, const Section& c) {
        const Real compression = -s.normal_force * c.inv_area;
        return p.cohesion + (compression > 0 ? compression * p.shear_friction : 0);
    }

    /// Advances the bond by the relative motion of j with respect to i over dt: n is the unit
    /// vector from i to j, dv the velocity of j's section point relative to i's, dw = w_j - w_i.
    /// Old shear force and bending moment are first turned into the current section plane.
    TALUS_HD static Break update(const Params& p, const Section& c, State& s, const Vec3& n, const Vec3& dv, const Vec3& dw, Real dt) {
        // The section turns by a small angle theta a step: removing the normal component of
        // the old shear force and bending moment turns them with it, shortening them by
        // theta^2 / 2 (5e-9 for a spin of 1 rad/s at dt = 1e-4 s), so no renormalisation.
        s.shear_force -= dot(s.shear_force, n) * n;
        s.bending_moment -= dot(s.bending_moment, n) * n;
        const Real dun = dot(dv, n) * dt;
        const Vec3 dus = (dv - dot(dv, n) * n) * dt;
        const Real dtt = dot(dw, n) * dt;
        const Vec3 dtb = (dw - dot(dw, n) * n) * dt;
        s.normal_force += c.kn * c.area * dun;
        s.shear_force += (c.ks * c.area) * dus;
        s.bending_moment += (c.kn * c.inertia) * dtb;
        if (c.polar > 0) s.twisting_moment += c.ks * c.polar * dtt;
        // Breaks when the largest tensile stress F_n / A + |M_b| R / I reaches sigma_c, or the
        // largest shear stress |F_s| / A + |M_t| R / J reaches tau_c; checked squared to
        // spare the roots: |M_b| R / I >= sigma_c - F_n / A, |F_s| / A >= tau_c - |M_t| R / J.
        if (p.tensile_strength > 0) {
            const Real margin = p.tensile_strength - s.normal_force * c.inv_area;
            if (margin <= 0 || norm2(s.bending_moment) * c.r_over_inertia * c.r_over_inertia >= margin * margin) return Break::tension;
        }
        const Real tau = shear_strength(p, s, c);
        if (tau > 0) {
            const Real margin = tau - std::fabs(s.twisting_moment) * c.r_over_polar;
            if (margin <= 0 || norm2(s.shear_force) * c.inv_area * c.inv_area >= margin * margin) return Break::shear;
        }
        return Break::none;
    }

    /// Energy in the bond's springs [J].
    TALUS_HD static Real elastic_energy(const Section& c, const State& s) {
        Real e = 0;
        if (c.kn > 0) e += 0.5 * s.normal_force * s.normal_force / (c.kn * c.area) + 0.5 * norm2(s.bending_moment) / (c.kn * c.inertia);
        if (c.ks > 0) {
            e += 0.5 * norm2(s.shear_force) / (c.ks * c.area);
            if (c.polar > 0) e += 0.5 * s.twisting_moment * s.twisting_moment / (c.ks * c.polar);
        }
        return e;
    }
};

/// A parallel bond between particles i and j (current indices; the solver renumbers them when
/// it reorders its arrays). Broken bonds stay in the list, with how and when they broke.
struct Bond {
    std::int32_t i = 0, j = 0;
    std::int32_t params = 0;  // index into Solver::bond_params
    ParallelBond::State state;
    std::int32_t broken = 0;  // ParallelBond::Break
    Real broken_at = 0;       // simulated time [s]
};

}  // namespace talus::dem
