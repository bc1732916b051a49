#include "talus/dem/damping.hpp"

#include <cmath>
#include <numbers>

namespace talus::dem {

Real restitution_from_damping(Real beta, LinearContact::NormalMode mode) {
    if (beta <= 0) return 1;
    if (beta >= 1) return mode == LinearContact::NormalMode::full ? 0 : std::exp(-2.0);
    const Real s = std::sqrt(1 - beta * beta);
    if (mode == LinearContact::NormalMode::full) return std::exp(-beta * std::numbers::pi / s);
    const Real theta = std::atan2(2 * beta * s, 2 * beta * beta - 1);
    return std::exp(-beta * theta / s);
}

Real minimum_restitution(LinearContact::NormalMode mode) { return mode == LinearContact::NormalMode::full ? 0.0 : std::exp(-2.0); }

Real damping_from_restitution(Real e, LinearContact::NormalMode mode) {
    if (!(e > minimum_restitution(mode)) || e > 1) return -1;
    if (e == 1) return 0;
    Real lo = 0, hi = 1;  // restitution falls monotonically with beta on [0, 1)
    for (int it = 0; it < 200; ++it) {
        const Real mid = 0.5 * (lo + hi);
        if (restitution_from_damping(mid, mode) > e)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

}  // namespace talus::dem
