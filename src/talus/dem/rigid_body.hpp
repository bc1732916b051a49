#pragma once
// Rigid bodies' orientation and rotation (clumps, issue 22): a unit quaternion for the
// orientation, and the free rotation of a body with principal moments I_1, I_2, I_3 advanced
// by the symplectic splitting of Dullweber, Leimkuhler and McLachlan (1997, J. Chem. Phys.
// 107, 5840), the scheme behind LAMMPS' NO_SQUISH: the kinetic energy
// pi_1^2 / 2 I_1 + pi_2^2 / 2 I_2 + pi_3^2 / 2 I_3 is split into its three terms, each of
// which is an exact rotation about one body axis, composed symmetrically
// (1: dt/2, 2: dt/2, 3: dt, 2: dt/2, 1: dt/2). Each sub-step rotates the body-frame angular
// momentum pi one way and the orientation the other, so the space-frame angular momentum is
// kept to round-off, and the energy error stays bounded (second order, no drift) where
// integrating omega_dot = I^-1 (L x omega) with Euler's equations lets it drift.
#include <cmath>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"

namespace talus::dem {

/// A rotation as a unit quaternion w + x i + y j + z k.
struct Quaternion {
    Real w = 1, x = 0, y = 0, z = 0;

    /// The rotation by `angle` [rad] about the unit vector `axis`.
    static TALUS_HD Quaternion about(const Vec3& axis, Real angle) {
        const Real s = std::sin(Real(0.5) * angle);
        return {std::cos(Real(0.5) * angle), s * axis.x, s * axis.y, s * axis.z};
    }
    TALUS_HD Quaternion conjugate() const { return {w, -x, -y, -z}; }
    TALUS_HD Real norm() const { return std::sqrt(w * w + x * x + y * y + z * z); }
    TALUS_HD Quaternion normalized() const {
        const Real n = norm();
        return {w / n, x / n, y / n, z / n};
    }
    /// v rotated by this rotation (body frame to space frame for a body's orientation).
    TALUS_HD Vec3 rotate(const Vec3& v) const {
        const Vec3 u{x, y, z};
        const Vec3 t = 2 * cross(u, v);
        return v + w * t + cross(u, t);
    }
    /// v rotated by the inverse rotation (space frame to body frame).
    TALUS_HD Vec3 unrotate(const Vec3& v) const { return conjugate().rotate(v); }
};

/// a then b applied after it is b * a; this is the Hamilton product a * b.
TALUS_HD inline Quaternion operator*(const Quaternion& a, const Quaternion& b) {
    return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

/// A body's free rotation over dt: `orientation` maps body axes (its principal axes) to space,
/// `momentum` is the body-frame angular momentum pi; `inverse_moments` are 1 / I_k (0 for an
/// axis that does not turn).
TALUS_HD inline void rotate_freely(Quaternion& orientation, Vec3& momentum, const Vec3& inverse_moments, Real dt) {
    // One exact rotation about body axis k for time tau: the body turns by theta = pi_k tau / I_k
    // about e_k, so pi, seen from the body, turns by -theta about it.
    // The half angle's sine and cosine give both the quaternion and, by the double-angle
    // formulas, the rotation of pi: one sincos a turn.
    auto turn = [&](int k, Real tau) {
        const Real half_theta = Real(0.5) * momentum[k] * inverse_moments[k] * tau;
        const Real sh = std::sin(half_theta), ch = std::cos(half_theta);
        const Real c = ch * ch - sh * sh, s = 2 * sh * ch;
        const int a = (k + 1) % 3, b = (k + 2) % 3;
        const Real pa = momentum[a], pb = momentum[b];
        momentum[a] = c * pa + s * pb;
        momentum[b] = -s * pa + c * pb;
        Quaternion q{ch, 0, 0, 0};
        (k == 0 ? q.x : k == 1 ? q.y : q.z) = sh;
        orientation = orientation * q;
    };
    const Real half = Real(0.5) * dt;
    turn(0, half);
    turn(1, half);
    turn(2, dt);
    turn(1, half);
    turn(0, half);
    orientation = orientation.normalized();  // round-off only: each factor is a unit quaternion
}

}  // namespace talus::dem
