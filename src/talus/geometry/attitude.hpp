#pragma once
// Orientations of planes as geologists write them: strike/dip in quadrant ("N45E/15E",
// "N55W/55N") or azimuth form ("045/15SE", or "045/15" by the right-hand rule), and dip
// direction/dip ("135/15"). Azimuths are clockwise from north; x is east, y north, z up.
#include <optional>
#include <string>
#include <string_view>

#include "talus/core/vec3.hpp"

namespace talus::geometry {

struct Attitude {
    double dip_direction = 0;  // azimuth of the steepest descent [rad]
    double dip = 0;            // [rad], 0 horizontal .. pi/2 vertical
};

struct AttitudeResult {
    std::optional<Attitude> value;
    std::string error;  // what was wrong and what was expected
};

AttitudeResult parse_strike_dip(std::string_view text);
AttitudeResult parse_dip_direction(std::string_view text);

/// The plane's unit normal pointing up (for a vertical plane: toward the dip direction's
/// opposite side is arbitrary, so it points horizontally along the dip direction).
Vec3 plane_normal(const Attitude& a);

}  // namespace talus::geometry
