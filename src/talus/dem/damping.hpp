#pragma once
// Coefficient of restitution <-> viscous damping ratio, for each contact model's springs.
#include <cstdint>

#include "talus/dem/linear_contact.hpp"

namespace talus::dem {

/// Restitution of a linear spring-dashpot impact with damping ratio beta in [0, 1).
///   full:       the contact lasts until the overlap is zero, e = exp(-beta pi / sqrt(1 - beta^2))
///               (the relation behind seed 000 Table 1).
///   no_tension: the contact ends when the total force reaches zero, earlier, so e is higher:
///               e = exp(-beta theta / sqrt(1 - beta^2)), theta = atan2(2 beta sqrt(1 - beta^2), 2 beta^2 - 1)
///               (solution of m x'' + c x' + k x = 0 until k x + c x' = 0; Schwager & Poeschel 2007).
Real restitution_from_damping(Real beta, LinearContact::NormalMode mode);

/// The same for a contact model (a ContactModels tag). Hertz (hertz_contact.hpp): the dashpot is
/// beta of critical for the tangent stiffness, c = 2 beta sqrt(1.5 m K) x^(1/4) with
/// F = K x^(3/2); in units where the impact speed and K / m are 1 the impact is
/// X'' = -X^(3/2) - 2 sqrt(1.5) beta X^(1/4) X', the same for every speed, so e depends on beta
/// only: it is integrated (RK4, step 1e-4 of the contact's time scale; e to about 1e-6).
Real restitution_from_damping(Real beta, LinearContact::NormalMode mode, std::uint8_t model);

/// Inverse of restitution_from_damping, by bisection. e in (0, 1] and above the restitution of
/// beta = 1 (minimum_restitution). Returns a negative value when e is out of range.
Real damping_from_restitution(Real e, LinearContact::NormalMode mode, std::uint8_t model = 0);

/// The restitution at beta = 1, below which no damping ratio reaches (0 for a linear contact in
/// full mode, exp(-2) in no_tension mode).
Real minimum_restitution(LinearContact::NormalMode mode, std::uint8_t model = 0);

}  // namespace talus::dem
