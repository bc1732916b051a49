#pragma once
// Inside the DEM solver: helpers and always-inlined members that several of its passes share
// (solver.cpp, neighbour_list.cpp, pair_pass.cpp, wall_pass.cpp, step.cpp, ...). Not for use
// outside dem/.
#include <cmath>
#include <cstdint>
#include <limits>

#include "talus/dem/solver.hpp"
#include "talus/geometry/triangle.hpp"

namespace talus::dem::detail {

constexpr Real infinity = std::numeric_limits<Real>::infinity();

/// Feature key of a mesh contact: wall, kind (face/edge/vertex) and the feature's index.
inline std::int64_t mesh_key(int wall, geometry::Feature kind, int index) {
    return (static_cast<std::int64_t>(wall) << 40) | (static_cast<std::int64_t>(kind) << 32) |
           static_cast<std::int64_t>(static_cast<std::uint32_t>(index));
}

/// A particle's mean normal stress from the sum of its contacts' normal forces (Love-Weber
/// average over the particle): r sum F_n / (dim x volume), i.e. sum F_n / (4 pi r^2) for a
/// sphere, sum F_n / (2 pi r) for a disk of unit thickness.
inline Real mean_normal_stress(Real force_sum, Real r, int dimension) {
    constexpr Real pi = 3.141592653589793;
    return dimension == 2 ? force_sum / (2 * pi * r) : force_sum / (4 * pi * r * r);
}

}  // namespace talus::dem::detail

namespace talus::dem {

// Inlined into the pair pass: passing the kinematics through memory stalled the loads.
[[gnu::always_inline]] inline Solver::BondLoad Solver::bond_load(Bond& b, const Kinematics& k, const Vec3& n, Real dist, bool advance) const {
    // `advance`: the velocities are the half-step ones of velocity Verlet, so v dt is the
    // relative motion over this step; at initialize the bond only applies what it carries.
    const ParallelBond::Params& bp = bond_params[static_cast<std::size_t>(b.params)];
    const ParallelBond::Section sec = ParallelBond::section(bp, k.ri, k.rj, settings.dimension);
    const Real si = k.ri + 0.5 * (dist - k.ri - k.rj), sj = dist - si;  // to the section centre
    BondLoad out;
    if (advance) {
        const Vec3 vi = k.vi + si * cross(k.wi, n);
        const Vec3 vj = k.vj - sj * cross(k.wj, n);
        const auto mode = ParallelBond::update(bp, sec, b.state, n, vj - vi, k.wj - k.wi, settings.dt);
        if (mode != ParallelBond::Break::none) {
            b.broken = static_cast<std::int32_t>(mode);
            b.broken_at = m_time;
            b.state = {};
            out.broke = static_cast<int>(mode);
            return out;
        }
    }
    const Vec3 f = b.state.normal_force * n + b.state.shear_force;  // on i
    const Vec3 m = b.state.bending_moment + b.state.twisting_moment * n;
    const Vec3 nf = cross(n, f);
    out.fi = f;
    out.ti = si * nf + m;
    out.tj = sj * nf - m;
    return out;
}

// Inlined into the contact passes.
[[gnu::always_inline]] inline void Solver::queue_law(LawBatch& batch, std::size_t entry, std::int32_t model, Real slip, const Vec3& vt,
                                                     Real normal_force, Real r_min) {
    const std::size_t q = batch.size++;
    batch.entry[q] = static_cast<std::int32_t>(entry);
    batch.model[q] = model;
    batch.slip[q] = slip;
    batch.rate2[q] = static_cast<float>(norm2(vt));
    batch.normal_force[q] = static_cast<float>(normal_force);
    batch.r_min[q] = static_cast<float>(r_min);
}

}  // namespace talus::dem
