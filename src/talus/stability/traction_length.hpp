#pragma once
// The lateral length of traction instability L_H of a retrogressive slope cut at its toe
// (seed 002, Eqs. 1-10): how far behind the excavated face the first block breaks off. A
// block of length x slides on the bedding (dip alpha) and pulls away along a crack at x;
// strength and friction grow linearly over the weakened width L0 from their disturbed values
// (S_r, c_r, f_r) to the natural ones (S_p, c_p, f_p). A block slides where its resistance
// (crack tension, friction and cohesion on its base) is below its driving weight component;
// L_H is the far end of the first range of block lengths that slide (docs/traction_length.md).
//
// Units: lengths in m, strengths S and c in kPa, unit weight in kN/m3 (consistent: kN per m of
// slope width), frictions as coefficients, angles in degrees.
#include "talus/core/json.hpp"
#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace talus::stability {

struct TractionInput {
    double alpha = 0, beta = 0;     // bedding dip, excavation slope angle [deg]; beta > alpha
    double L0 = 0;                  // width of the weakened zone [m]
    double unit_weight = 0;         // average unit weight of the overlying strata [kN/m3]
    double Sp = 0, cp = 0, fp = 0;  // natural: tensile strength [kPa], cohesion [kPa], friction
    double Sr = 0, cr = 0, fr = 0;  // disturbed (at the face)
    // Eq. 10: behind the crest E (x0 along the bedding, h above it) the ground runs parallel to
    // the bedding, so a block longer than x0 is a trapezoid of height h. E lies on the face:
    // h = x0 tan(beta - alpha); give either (0 = from the other) or both, consistent.
    bool trapezoid = false;
    double h = 0, x0 = 0;  // [m]
};

struct TractionResult {
    std::optional<double> L_H;                 // [m]; empty: stable, or the whole slope slides
    std::string branch;                        // "x<=L0", "x>L0", "stable" or "whole-slope"
    std::optional<double> unstable_from;       // the shortest block that slides [m]
    std::optional<double> whole_slope_beyond;  // f_p < tan(alpha): every block longer than this slides [m]
    std::array<double, 6> A{};                 // Eq. 9's A11..A23 (the triangle)
    std::array<double, 6> C{};                 // Eq. 10's C11..C23 (trapezoid only; C21 with the c_p the seed drops)
    double x0 = 0, h = 0;                      // the trapezoid's crest, as used
};

/// Throws InputError naming the flag for an impossible geometry or input.
TractionResult traction_length(const TractionInput& in);

/// `talus traction-length --json`: L_H, its branch and bounds (null where there is none), the
/// coefficients A (and C, h, x0 for the trapezoid).
Json to_json(const TractionResult& result, bool trapezoid);

/// F_R - F_D of a block of length x > 0 (Eqs. 3-7 with the block's own geometry), kN per m.
double traction_margin(const TractionInput& in, double x);

/// The input a --sweep or --tie NAME sets (alpha, beta, L0, unit-weight, Sp, cp, fp, Sr, cr,
/// fr, h, x0); throws InputError naming `flag` for another name.
double& traction_parameter(TractionInput& in, const std::string& name, const std::string& flag);

struct TractionSweepRow {
    double value;
    TractionResult result;
};
/// L_H over one parameter; each tie (NAME, K) sets NAME = K x the swept value as well (the
/// seed's Fig. 15 keeps c_r = c_p / 2).
std::vector<TractionSweepRow> traction_sweep(TractionInput in, const std::string& name, const std::vector<double>& values,
                                             const std::vector<std::pair<std::string, double>>& ties);

}  // namespace talus::stability
