#pragma once
// Clumps (rigid bodies of member spheres, issue 22): the mass properties of the union of the
// members, overlaps counted once.
//
// How the union is integrated: on a regular grid of columns along z over the union's bounding
// box in x and y, each column's stretch inside the union is the union of the members' chords
// through it (intervals, merged), and the integrals of 1, z and z^2 along it are exact; across
// the columns the midpoint rule (with a column's own x and y spread, h^2 / 12, in the second
// moments). The error comes from the columns at the silhouettes, errs upwards and falls about
// as h^1.5: tests/unit/test_clump.cpp measures it against a sphere, a box-shaped clump and an
// overlapping dumbbell (1e-5 in the volume, 1e-5 to 3e-5 in the moments, at 400 columns).
#include <array>
#include <cstdint>
#include <vector>

#include "talus/core/vec3.hpp"
#include "talus/dem/rigid_body.hpp"

namespace talus::dem {

struct ClumpMember {
    Vec3 centre;
    Real radius = 0;
};

/// The union's geometry, per unit density.
struct UnionProperties {
    Real volume = 0;  // [m3]
    Vec3 centroid;    // [m]
    /// About the centroid, on the space axes: xx, yy, zz, xy, xz, yz [m5] (the tensor's own
    /// entries: I_xy = -integral of x y).
    std::array<Real, 6> inertia{};
    Vec3 principal_moments;   // I_1 <= I_2 <= I_3 [m5]
    Quaternion orientation;   // principal axes (body frame) to space
};

/// `columns`: grid columns across the larger of the union's x and y extents (at least 8).
UnionProperties union_properties(const std::vector<ClumpMember>& members, int columns = 400);

/// A clump's: exact where no two members overlap (touching is allowed: the spheres' own
/// volumes and moments, moved by the parallel-axis theorem), as a lattice-filled block's are;
/// else union_properties.
UnionProperties clump_properties(const std::vector<ClumpMember>& members);

/// A clump in the solver: a rigid body whose member spheres are particles (Particles::body).
/// Contacts act on the members; their forces and moments, gravity on the clump's own mass (the
/// union's, overlaps once) and local damping make the body's; the members move with it.
struct Clump {
    std::vector<std::int32_t> members;  // particle indices, in the solver's current order
    std::vector<Vec3> offsets;          // each member's centre in the body frame [m]
    std::int64_t id = -1;               // its first member's id: the clump's in monitors, frames and results
    Real volume = 0;                    // what it stands for [m3]: the union's, or a joint-cut block's
    Real mass = 0;                      // density x volume [kg]
    Vec3 moments;                       // principal moments of inertia [kg m2]
    Vec3 position, velocity;            // centroid [m], its velocity [m/s]
    Vec3 initial_position;              // the centroid as built [m]
    Quaternion orientation;             // body frame (principal axes) to space
    Vec3 momentum;                      // angular momentum about the centroid, space frame [kg m2/s]
    Vec3 force, torque;                 // the last force pass's, gravity and local damping included
    std::int32_t contact_class = 0;     // whose local damping applies

    Vec3 inverse_moments() const { return {1 / moments.x, 1 / moments.y, 1 / moments.z}; }
    Vec3 angular_velocity() const {
        const Vec3 pi = orientation.unrotate(momentum), inv = inverse_moments();
        return orientation.rotate({pi.x * inv.x, pi.y * inv.y, pi.z * inv.z});
    }
};

}  // namespace talus::dem
