#pragma once
// Quantities with units, converted to SI once at parse time ("26 MPa", "60 t", "15 deg").
#include <optional>
#include <string>
#include <string_view>

namespace talus {

enum class Dimension {
    dimensionless,
    length,
    time,
    mass,
    density,
    force,
    stiffness,
    stress,
    velocity,
    acceleration,
    angle,
    rate,
    energy,
    stiffness_per_area,  // bond stiffness [Pa/m = N/m3]
    viscosity            // dynamic viscosity [Pa s]
};

/// Human name of a dimension with an example, for error messages ("a length like \"2.5 km\"").
std::string describe(Dimension dim);

/// Result of parsing: the SI value, or an error message saying what was expected.
struct QuantityResult {
    std::optional<double> value;
    std::string error;
};

/// Parses "<number> <unit>" (space optional) into SI for the expected dimension.
/// A bare number string ("12") is accepted as SI, except for angles, where it is ambiguous.
QuantityResult parse_quantity(std::string_view text, Dimension dim);

/// Whether a bare number is unambiguous for this dimension (angles are not: deg or rad?).
bool bare_number_allowed(Dimension dim);

}  // namespace talus
