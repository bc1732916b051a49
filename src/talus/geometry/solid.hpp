#pragma once
// The volume of a ball of radius r: a sphere, or in 2D a disk of unit thickness (a particle,
// a spherical region).
#include <numbers>

#include "talus/core/hd.hpp"

namespace talus::geometry {

TALUS_HD inline Real ball_volume(Real r, int dimension) {
    return dimension == 2 ? std::numbers::pi * r * r : 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

}  // namespace talus::geometry
