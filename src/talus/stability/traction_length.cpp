#include "talus/stability/traction_length.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "talus/core/error.hpp"

namespace talus::stability {

namespace {

[[noreturn]] void fail(const char* flag, const char* what) { throw InputError(Diagnostic{"", 0, 0, flag, what}); }

/// The seed's root of a x^2 + b x + c = 0, (-b + sqrt(b^2 - 4ac)) / 2a (a linear equation when
/// a = 0), or nothing when it has no real root.
std::optional<double> seed_root(double a, double b, double c) {
    if (a == 0) return b != 0 ? std::optional<double>(-c / b) : std::nullopt;
    const double disc = b * b - 4 * a * c;
    if (disc < 0) return std::nullopt;
    return (-b + std::sqrt(disc)) / (2 * a);
}

}  // namespace

TractionResult traction_length(const TractionInput& in) {
    if (!(in.beta > in.alpha)) fail("--beta", "the excavation slope must be steeper than the bedding (beta > alpha)");
    if (!(in.alpha > 0 && in.alpha < 90)) fail("--alpha", "expected a bedding dip between 0 and 90 deg");
    if (!(in.beta <= 90)) fail("--beta", "expected an excavation slope angle of at most 90 deg");
    if (!(in.L0 > 0)) fail("--L0", "expected a weakened width > 0 m");
    if (!(in.unit_weight > 0)) fail("--unit-weight", "expected a unit weight > 0 kN/m3");
    if (in.fp < 0 || in.fr < 0) fail(in.fp < 0 ? "--fp" : "--fr", "expected a friction coefficient >= 0");
    if (in.Sp < 0 || in.Sr < 0 || in.cp < 0 || in.cr < 0) fail("--Sp, --Sr, --cp, --cr", "expected strengths >= 0 kPa");
    if (in.trapezoid && !(in.h > 0)) fail("--h", "the trapezoid needs a height > 0 m");
    const double deg = std::numbers::pi / 180, a = in.alpha * deg, b = in.beta * deg;
    const double g = in.unit_weight, L0 = in.L0;
    const double kf = (in.fp - in.fr) / L0, kc = (in.cp - in.cr) / L0, ks = (in.Sp - in.Sr) / L0;  // Eq. 2
    const double ca = std::cos(a), sa = std::sin(a);
    TractionResult out;
    if (!in.trapezoid) {  // Eq. 9
        const double t = std::tan(b - a);
        out.coefficients = {0.25 * g * t * ca * kf,
                            0.5 * t * (2 * ks + g * ca * in.fr - g * sa) + 0.5 * kc,
                            t * in.Sr + in.cr,
                            0.5 * g * t * (ca * in.fp - sa),
                            0.25 * t * (4 * in.Sp + g * ca * (in.fr - in.fp) * L0) + in.cp,
                            0.5 * (in.cr - in.cp) * L0};
    } else {  // Eq. 10 (its first root divides by 2 C11; the seed's "2 A11" is a misprint)
        const double h = in.h, x0 = in.x0;
        out.coefficients = {0.5 * kf * h * g * ca + 0.5 * kc,
                            h * (ks + g * in.fr * ca - 0.25 * x0 * g * ca * kf - g * sa) + in.cr,
                            0.5 * h * (2 * in.Sr - x0 * g * in.fr * ca + x0 * g * sa),
                            h * g * (in.fp * ca - sa),
                            h * (in.Sp + 0.5 * g * L0 * (in.fr - in.fp) * ca - 0.5 * g * x0 * ca * in.fp + 0.5 * g * x0 * sa) + 0.5 * L0 * (in.cr - in.cp),
                            0.25 * h * g * x0 * L0 * ca * (in.fp - in.fr)};
    }
    const auto& k = out.coefficients;
    // The first block within the weakened zone if a root lies there, else beyond it.
    if (const auto r = seed_root(k[0], k[1], k[2]); r && *r > 0 && *r <= L0) {
        out.L_H = *r;
        out.branch = "x<=L0";
    } else if (const auto r2 = seed_root(k[3], k[4], k[5]); r2 && *r2 > L0) {
        out.L_H = *r2;
        out.branch = "x>L0";
    } else {
        out.branch = "stable";
    }
    return out;
}

}  // namespace talus::stability
