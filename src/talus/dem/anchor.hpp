#pragma once
// Ground anchors (seed 000's prestressed cables): a tendon from a particle to a fixed point.
#include <cmath>
#include <cstdint>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"

namespace talus::dem {

/// A ground anchor: a tendon from particle i (its head, on the sliding mass) to a point fixed
/// in stable ground. It pulls only in tension, k x (length - rest length), and breaks for good
/// when the tension reaches its capacity.
struct Anchor {
    std::int32_t i = 0;       // current particle index (renumbered with the arrays)
    Vec3 ground;              // the fixed end [m]
    Real rest_length = 0;     // [m]
    Real stiffness = 0;       // axial [N/m]
    Real capacity = 0;        // [N]
    Real tension = 0;         // last step's [N]
    std::int32_t broken = 0;  // 1 once broken
    Real broken_at = 0;       // [s]
};

/// Anchor q's tension from its particle's position now, and its pull on the particle
/// (Out::add(p, force)), or its break (Out::anchor_broke()). Run in anchor order.
template <class Out>
struct AnchorPass {
    Anchor* anchors;
    const Vec3* position;
    Real time;
    TALUS_HD void operator()(std::size_t q, Out& out) const {
        Anchor& a = anchors[q];
        if (a.broken) return;
        const Vec3 d = a.ground - position[a.i];
        const Real len = norm(d);
        a.tension = len > a.rest_length ? a.stiffness * (len - a.rest_length) : 0;
        if (a.tension >= a.capacity) {
            a.broken = 1;
            a.broken_at = time;
            out.anchor_broke();
            return;
        }
        if (a.tension > 0) out.add(a.i, (a.tension / len) * d);
    }
};

}  // namespace talus::dem
