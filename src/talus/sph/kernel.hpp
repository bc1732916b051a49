#pragma once
// SPH smoothing kernels (docs/sph.md): the Wendland C2 kernel the seed uses (Wendland 1995;
// seed 004 section 3.1, h = 1.35 dx) and Monaghan's cubic spline (Monaghan 1992), in 2D and
// 3D, both with support 2h. Plain TALUS_HD structs, so that the particle passes run them on
// the host and on a device alike.
#include <cmath>
#include <numbers>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"

namespace talus::sph {

/// W(r, h) = alpha_d (1 - q/2)^4 (2q + 1), q = r / h <= 2; alpha_2 = 7 / (4 pi h^2),
/// alpha_3 = 21 / (16 pi h^3).
struct WendlandC2 {
    static constexpr const char* name = "wendland_c2";
    Real h = 1;
    int dimension = 3;

    TALUS_HD Real alpha() const {
        return dimension == 2 ? Real(7) / (4 * std::numbers::pi * h * h) : Real(21) / (16 * std::numbers::pi * h * h * h);
    }
    TALUS_HD Real support() const { return 2 * h; }
    TALUS_HD Real value(Real r) const {
        const Real q = r / h;
        if (q >= 2) return 0;
        const Real a = 1 - Real(0.5) * q;
        return alpha() * a * a * a * a * (2 * q + 1);
    }
    /// dW/dr / r: the gradient is this times the separation vector x_i - x_j (defined at r = 0).
    TALUS_HD Real gradient_over_r(Real r) const {
        const Real q = r / h;
        if (q >= 2) return 0;
        const Real a = 1 - Real(0.5) * q;
        return -5 * alpha() * a * a * a / (h * h);  // dW/dr = -5 alpha q (1 - q/2)^3 / h
    }
    TALUS_HD Vec3 gradient(const Vec3& xij) const { return gradient_over_r(norm(xij)) * xij; }
};

/// W(r, h) = alpha_d (1 - 3/2 q^2 + 3/4 q^3) for q < 1, alpha_d (2 - q)^3 / 4 for q < 2;
/// alpha_2 = 10 / (7 pi h^2), alpha_3 = 1 / (pi h^3).
struct CubicSpline {
    static constexpr const char* name = "cubic_spline";
    Real h = 1;
    int dimension = 3;

    TALUS_HD Real alpha() const { return dimension == 2 ? Real(10) / (7 * std::numbers::pi * h * h) : Real(1) / (std::numbers::pi * h * h * h); }
    TALUS_HD Real support() const { return 2 * h; }
    TALUS_HD Real value(Real r) const {
        const Real q = r / h;
        if (q >= 2) return 0;
        if (q < 1) return alpha() * (1 - Real(1.5) * q * q + Real(0.75) * q * q * q);
        const Real b = 2 - q;
        return alpha() * Real(0.25) * b * b * b;
    }
    TALUS_HD Real gradient_over_r(Real r) const {
        const Real q = r / h;
        if (q >= 2) return 0;
        // dW/dq = alpha (-3 q + 9/4 q^2) below 1, -3/4 alpha (2 - q)^2 above; over r = q h: / (q h^2).
        if (q < 1) return alpha() * (-3 + Real(2.25) * q) / (h * h);
        const Real b = 2 - q;
        return -Real(0.75) * alpha() * b * b / (q * h * h);
    }
    TALUS_HD Vec3 gradient(const Vec3& xij) const { return gradient_over_r(norm(xij)) * xij; }
};

}  // namespace talus::sph
