#pragma once
// The lateral length of traction instability L_H of a retrogressive slope cut at its toe
// (seed 002, Eqs. 1-10): how far behind the excavated face the first block breaks off. A
// block of length x slides on the bedding (dip alpha) and pulls away along a vertical crack;
// strength and friction grow linearly over the weakened width L0 from their disturbed values
// (S_r, c_r, f_r) to the natural ones (S_p, c_p, f_p). L_H is where the block's resistance
// (crack tension, friction and cohesion on its base) equals its driving weight component.
//
// Units: lengths in m, strengths S and c in kPa, unit weight in kN/m3 (consistent: kN per m of
// slope width), frictions as coefficients, angles in degrees.
#include <array>
#include <optional>
#include <string>

namespace talus::stability {

struct TractionInput {
    double alpha = 0, beta = 0;      // bedding dip, excavation slope angle [deg]; beta > alpha
    double L0 = 0;                   // width of the weakened zone [m]
    double unit_weight = 0;          // average unit weight of the overlying strata [kN/m3]
    double Sp = 0, cp = 0, fp = 0;   // natural: tensile strength [kPa], cohesion [kPa], friction
    double Sr = 0, cr = 0, fr = 0;   // disturbed (at the face)
    bool trapezoid = false;          // Eq. 10: the block is a trapezoid of height h, apex at x0
    double h = 0, x0 = 0;            // [m]
};

struct TractionResult {
    std::optional<double> L_H;          // [m]; empty: stable, no traction instability
    std::string branch;                 // "x<=L0", "x>L0" or "stable"
    std::array<double, 6> coefficients; // A11..A23 (triangle) or C11..C23 (trapezoid)
};

/// Throws InputError naming the flag for an impossible geometry or input.
TractionResult traction_length(const TractionInput& in);

}  // namespace talus::stability
