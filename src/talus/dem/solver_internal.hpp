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

/// A particle's mean normal stress from the sum of its contacts' normal forces (Love-Weber
/// average over the particle): r sum F_n / (dim x volume), i.e. sum F_n / (4 pi r^2) for a
/// sphere, sum F_n / (2 pi r) for a disk of unit thickness.
inline Real mean_normal_stress(Real force_sum, Real r, int dimension) {
    constexpr Real pi = 3.141592653589793;
    return dimension == 2 ? force_sum / (2 * pi * r) : force_sum / (4 * pi * r * r);
}

}  // namespace talus::dem::detail

namespace talus::dem {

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
