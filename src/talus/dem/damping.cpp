#include "talus/dem/damping.hpp"

#include <cmath>
#include <numbers>

#include "talus/dem/contact_models.hpp"

namespace talus::dem {

namespace {

/// The normalized Hertz impact with a dashpot for the tangent stiffness: the rebound speed for
/// an impact at speed 1 (damping.hpp).
Real hertz_restitution(Real beta, LinearContact::NormalMode mode) {
    const Real c = 2 * std::sqrt(1.5) * beta;
    auto accel = [c](Real x, Real v) {
        const Real xp = x > 0 ? x : 0;
        return -xp * std::sqrt(xp) - c * std::sqrt(std::sqrt(xp)) * v;
    };
    auto force = [c](Real x, Real v) { return x * std::sqrt(x) + c * std::sqrt(std::sqrt(x)) * v; };
    constexpr Real h = 1e-4;
    Real x = 0, v = 1;
    for (int step = 0; step < 1000000; ++step) {  // the undamped contact lasts 3.22 time units
        const Real k1x = v, k1v = accel(x, v);
        const Real k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
        const Real k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
        const Real k4x = v + h * k3v, k4v = accel(x + h * k3x, v + h * k3v);
        const Real xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x), vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
        if (xn <= 0) {  // the overlap closes within this step: the speed there, by interpolation
            const Real s = x / (x - xn);
            return -(v + s * (vn - v));
        }
        if (mode == LinearContact::NormalMode::no_tension && step > 0 && force(xn, vn) <= 0) return -vn;  // released
        x = xn;
        v = vn;
    }
    return 0;  // overdamped: it never comes back out
}

}  // namespace

Real LinearContact::restitution(Real beta, NormalMode mode) {
    if (beta <= 0) return 1;
    if (beta >= 1) return mode == NormalMode::full ? 0 : std::exp(-2.0);
    const Real s = std::sqrt(1 - beta * beta);
    if (mode == NormalMode::full) return std::exp(-beta * std::numbers::pi / s);
    const Real theta = std::atan2(2 * beta * s, 2 * beta * beta - 1);
    return std::exp(-beta * theta / s);
}

Real HertzMindlinContact::restitution(Real beta, NormalMode mode) {
    if (beta <= 0) return 1;
    return hertz_restitution(beta < 1 ? beta : 1, mode);
}

Real restitution_from_damping(Real beta, LinearContact::NormalMode mode) { return LinearContact::restitution(beta, mode); }

Real restitution_from_damping(Real beta, LinearContact::NormalMode mode, std::uint8_t model) {
    Real e = 1;
    for_each_contact_model([&](auto m, std::uint8_t tag) {
        if (tag == model) e = decltype(m)::restitution(beta, mode);
    });
    return e;
}

Real minimum_restitution(LinearContact::NormalMode mode, std::uint8_t model) { return restitution_from_damping(1, mode, model); }

Real damping_from_restitution(Real e, LinearContact::NormalMode mode, std::uint8_t model) {
    if (!(e > minimum_restitution(mode, model)) || e > 1) return -1;
    if (e == 1) return 0;
    Real lo = 0, hi = 1;  // restitution falls monotonically with beta on [0, 1)
    for (int it = 0; it < 200; ++it) {
        const Real mid = 0.5 * (lo + hi);
        if (mid == lo || mid == hi) break;  // adjacent doubles: more halvings would not move the answer
        if (restitution_from_damping(mid, mode, model) > e)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

}  // namespace talus::dem
