#pragma once
// The parallel bond of Potyondy and Cundall (2004), as PFC and seeds 000 and 002 use it: a
// cemented patch of radius R = multiplier x min(r_i, r_j) between two particles, acting in
// parallel with their linear contact. It carries a normal force, a shear force, a bending
// and (3D) a twisting moment, each grown incrementally from the relative motion through
// stiffnesses per unit area, and breaks for good when the largest tensile or shear stress on
// its section reaches the strength.
#include <cmath>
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
        Real cohesion = 0;           // tau_c = cohesion + compression x tan(friction angle) [Pa]
        Real friction_angle = 0;     // [rad]; 0 = shear strength is the cohesion alone
        Real contact_friction = -1;  // friction of the linear contact in parallel (a joint's); < 0 = the pair table's
    };

    /// The section: area, bending and polar moments, and the stiffnesses per area of this
    /// bond. 2D: a rectangle 2R x 1 m (no twisting).
    struct Section {
        Real radius, area, inertia, polar, kn, ks;
    };
    TALUS_HD static Section section(const Params& p, Real ri, Real rj, int dimension) {
        const Real R = p.radius_multiplier * (ri < rj ? ri : rj);
        const Real kn = p.effective_modulus > 0 ? p.effective_modulus / (ri + rj) : p.normal_stiffness;
        const Real ks = p.effective_modulus > 0 ? kn / p.stiffness_ratio : p.shear_stiffness;
        if (dimension == 2) return {R, 2 * R, 2 * R * R * R / 3, 0, kn, ks};
        const Real pi = std::numbers::pi;
        return {R, pi * R * R, 0.25 * pi * R * R * R * R, 0.5 * pi * R * R * R * R, kn, ks};
    }

    enum class Break : int { none = 0, tension = 1, shear = 2 };

    /// State carried from step to step, as the force and moments on particle i.
    struct State {
        Real normal_force = 0;  // > 0 tension [N]
        Vec3 shear_force;       // [N]
        Vec3 bending_moment;    // [N m]
        Real twisting_moment = 0;
    };

    /// Largest tensile and shear stress on the section [Pa].
    TALUS_HD static Real max_tension(const State& s, const Section& c) {
        return s.normal_force / c.area + norm(s.bending_moment) * c.radius / c.inertia;
    }
    TALUS_HD static Real max_shear(const State& s, const Section& c) {
        return norm(s.shear_force) / c.area + (c.polar > 0 ? std::fabs(s.twisting_moment) * c.radius / c.polar : 0);
    }
    /// Shear strength under the section's mean normal stress (compression adds friction).
    TALUS_HD static Real shear_strength(const Params& p, const State& s, const Section& c) {
        const Real compression = -s.normal_force / c.area;
        return p.cohesion + (compression > 0 ? compression * std::tan(p.friction_angle) : 0);
    }

    /// Advances the bond by the relative motion of j with respect to i over dt: n is the unit
    /// vector from i to j, dv the velocity of j's section point relative to i's, dw = w_j - w_i.
    /// Old shear force and bending moment are first turned into the current section plane.
    TALUS_HD static Break update(const Params& p, const Section& c, State& s, const Vec3& n, const Vec3& dv, const Vec3& dw, Real dt) {
        auto in_plane = [&](const Vec3& v) {
            const Real len = norm(v);
            const Vec3 t = v - dot(v, n) * n;
            const Real lt = norm(t);
            return lt > 0 ? (len / lt) * t : Vec3{};
        };
        s.shear_force = in_plane(s.shear_force);
        s.bending_moment = in_plane(s.bending_moment);
        const Real dun = dot(dv, n) * dt;
        const Vec3 dus = (dv - dot(dv, n) * n) * dt;
        const Real dtt = dot(dw, n) * dt;
        const Vec3 dtb = (dw - dot(dw, n) * n) * dt;
        s.normal_force += c.kn * c.area * dun;
        s.shear_force += (c.ks * c.area) * dus;
        s.bending_moment += (c.kn * c.inertia) * dtb;
        if (c.polar > 0) s.twisting_moment += c.ks * c.polar * dtt;
        if (p.tensile_strength > 0 && max_tension(s, c) >= p.tensile_strength) return Break::tension;
        const Real tau = shear_strength(p, s, c);
        if (tau > 0 && max_shear(s, c) >= tau) return Break::shear;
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

}  // namespace talus::dem
