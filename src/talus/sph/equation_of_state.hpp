#pragma once
// Weakly compressible SPH: the pressure from the density (docs/sph.md). Tait's equation (Monaghan
// 1994; Batchelor's gamma = 7), or the linear one, both with the reference sound speed c0 that
// sets the time step (the seed's LOQUAT: weakly compressible, seed 004 section 3.1).
#include <cmath>

#include "talus/core/hd.hpp"

namespace talus::sph {

/// p = B ((rho / rho0)^gamma - 1), B = c0^2 rho0 / gamma.
struct TaitEquation {
    Real rho0 = 1000, c0 = 10, gamma = 7;
    TALUS_HD Real pressure(Real rho) const { return c0 * c0 * rho0 / gamma * (std::pow(rho / rho0, gamma) - 1); }
    /// c = sqrt(dp / drho) = c0 (rho / rho0)^((gamma - 1) / 2).
    TALUS_HD Real sound_speed(Real rho) const { return c0 * std::pow(rho / rho0, Real(0.5) * (gamma - 1)); }
    /// The density at which the pressure is p (geostatic initial states).
    TALUS_HD Real density(Real p) const { return rho0 * std::pow(1 + p * gamma / (c0 * c0 * rho0), 1 / gamma); }
};

/// p = c0^2 (rho - rho0).
struct LinearEquation {
    Real rho0 = 1000, c0 = 10;
    TALUS_HD Real pressure(Real rho) const { return c0 * c0 * (rho - rho0); }
    TALUS_HD Real sound_speed(Real) const { return c0; }
    TALUS_HD Real density(Real p) const { return rho0 + p / (c0 * c0); }
};

/// A material's equation of state: p(rho) and rho(p) with the shared sound speed.
struct EquationOfState {
    Real rho0 = 1000, c0 = 10;
    bool linear = false;
    TALUS_HD Real pressure(Real rho) const { return linear ? LinearEquation{rho0, c0}.pressure(rho) : TaitEquation{rho0, c0, 7}.pressure(rho); }
    TALUS_HD Real density(Real p) const { return linear ? LinearEquation{rho0, c0}.density(p) : TaitEquation{rho0, c0, 7}.density(p); }
};

}  // namespace talus::sph
