#pragma once
// Coefficient of restitution <-> viscous damping ratio for the linear spring-dashpot contact.
#include "talus/dem/linear_contact.hpp"

namespace talus::dem {

/// Restitution of a linear spring-dashpot impact with damping ratio beta in [0, 1).
///   full:       the contact lasts until the overlap is zero, e = exp(-beta pi / sqrt(1 - beta^2))
///               (the relation behind seed 000 Table 1).
///   no_tension: the contact ends when the total force reaches zero, earlier, so e is higher:
///               e = exp(-beta theta / sqrt(1 - beta^2)), theta = atan2(2 beta sqrt(1 - beta^2), 2 beta^2 - 1)
///               (solution of m x'' + c x' + k x = 0 until k x + c x' = 0; Schwager & Poeschel 2007).
Real restitution_from_damping(Real beta, LinearContact::NormalMode mode);

/// Inverse of restitution_from_damping, by bisection. e in (0, 1]; in no_tension mode e must be
/// above exp(-2) = 0.135, the restitution of a critically damped no-tension contact.
/// Returns a negative value when e is out of range.
Real damping_from_restitution(Real e, LinearContact::NormalMode mode);

/// Smallest restitution the mode can produce with beta < 1.
Real minimum_restitution(LinearContact::NormalMode mode);

}  // namespace talus::dem
