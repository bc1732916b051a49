// The SPH kernels and equations of state (src/talus/sph): each kernel integrates to 1 (radial
// Simpson quadrature, 1e-10), its gradient is its value's derivative (central differences,
// 1e-6 relative), it vanishes smoothly at 2h, and on a lattice the discrete first-moment
// identity sum_j V_j grad W_ij (x_j - x_i)^T = I holds to 2 % at the seed's h = 1.35 dx and to
// 0.1 % at h = 3 dx. The lattice sum's own error at 1.35 dx, measured: Wendland C2 -1.7 % (2D)
// and -1.6 % (3D), the cubic spline +1.6 % (2D) and under 1 % (3D); it is why a particle near
// a free surface or at coarse resolution sees a pressure gradient slightly off.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "talus/sph/equation_of_state.hpp"
#include "talus/sph/kernel.hpp"

using namespace talus;

namespace {

template <class Kernel>
double radial_integral(const Kernel& w) {
    // Simpson over [0, 2h] of the kernel times the sphere's (circle's) measure.
    const int n = 4000;
    const double a = 0, b = w.support(), step = (b - a) / n;
    double sum = 0;
    for (int k = 0; k <= n; ++k) {
        const double r = a + k * step;
        const double measure = w.dimension == 2 ? 2 * std::numbers::pi * r : 4 * std::numbers::pi * r * r;
        const double c = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
        sum += c * measure * w.value(r);
    }
    return sum * step / 3;
}

/// sum_j V grad W(x_i - x_j) (x_j - x_i)^T over a full lattice of spacing dx around x_i = 0.
template <class Kernel>
std::array<std::array<double, 3>, 3> first_moment(const Kernel& w, double dx) {
    std::array<std::array<double, 3>, 3> m{};
    const int n = static_cast<int>(std::ceil(w.support() / dx)) + 1;
    const double volume = w.dimension == 2 ? dx * dx : dx * dx * dx;
    for (int i = -n; i <= n; ++i)
        for (int j = (w.dimension == 2 ? 0 : -n); j <= (w.dimension == 2 ? 0 : n); ++j)
            for (int k = -n; k <= n; ++k) {
                const Vec3 xj{i * dx, j * dx, k * dx};
                const Vec3 g = w.gradient(-1.0 * xj);  // grad_i W(x_i - x_j), x_i = 0
                const double gv[3] = {g.x, g.y, g.z}, xv[3] = {xj.x, xj.y, xj.z};
                for (int a = 0; a < 3; ++a)
                    for (int b = 0; b < 3; ++b) m[a][b] += volume * gv[a] * xv[b];
            }
    return m;
}

template <class Kernel>
void check_kernel(const Kernel& w) {
    SCOPED_TRACE(std::string(Kernel::name) + " " + std::to_string(w.dimension) + "D");
    EXPECT_NEAR(radial_integral(w), 1.0, 1e-10);
    EXPECT_EQ(w.value(w.support()), 0.0);
    EXPECT_EQ(w.value(3 * w.h), 0.0);
    EXPECT_EQ(w.gradient_over_r(w.support()), 0.0);
    EXPECT_GT(w.value(0), w.value(0.5 * w.h));
    for (double q : {0.1, 0.5, 0.99, 1.0, 1.01, 1.5, 1.9}) {
        const double r = q * w.h, eps = 1e-6 * w.h;
        const double numeric = (w.value(r + eps) - w.value(r - eps)) / (2 * eps);
        EXPECT_NEAR(w.gradient_over_r(r) * r, numeric, 1e-6 * std::fabs(numeric) + 1e-9 * w.alpha()) << "q = " << q;
    }
    // The gradient points from j to i, and falls off smoothly: near 2h it is small.
    const Vec3 g = w.gradient(Vec3{0.5 * w.h, 0, 0});
    EXPECT_LT(g.x, 0);
    EXPECT_LT(std::fabs(w.gradient_over_r(1.99 * w.h) * 1.99 * w.h), 1e-3 * w.alpha() / w.h);
    for (double ratio : {1.35, 3.0}) {
        const auto m = first_moment(w, w.h / ratio);
        const double tol = ratio < 2 ? 0.02 : 0.001;
        for (int a = 0; a < 3; ++a) {
            if (w.dimension == 2 && a == 1) continue;
            for (int b = 0; b < 3; ++b) {
                if (w.dimension == 2 && b == 1) continue;
                EXPECT_NEAR(m[a][b], a == b ? 1.0 : 0.0, tol) << "h/dx = " << ratio << " [" << a << "][" << b << "]";
            }
        }
    }
}

}  // namespace

TEST(SphKernel, WendlandC2In2DAnd3D) {
    for (int d : {2, 3}) check_kernel(sph::WendlandC2{0.675, d});  // h = 1.35 dx at dx = 0.5 m
}

TEST(SphKernel, CubicSplineIn2DAnd3D) {
    for (int d : {2, 3}) check_kernel(sph::CubicSpline{0.675, d});
}

TEST(SphEquationOfState, TaitAndLinear) {
    const sph::TaitEquation tait{2000, 50, 7};
    EXPECT_DOUBLE_EQ(tait.pressure(2000), 0);
    // dp/drho at rho0 is c0^2; 1 % compression gives B ((1.01)^7 - 1) = c0^2 rho0 / 7 x 0.0721.
    const double drho = 1e-3;
    EXPECT_NEAR((tait.pressure(2000 + drho) - tait.pressure(2000 - drho)) / (2 * drho), 50.0 * 50.0, 1e-4);
    EXPECT_NEAR(tait.pressure(2020), 50.0 * 50 * 2000 / 7 * (std::pow(1.01, 7) - 1), 1e-6);
    EXPECT_NEAR(tait.density(tait.pressure(2031.7)), 2031.7, 1e-9);
    EXPECT_NEAR(tait.sound_speed(2000), 50, 1e-12);
    const sph::LinearEquation lin{2000, 50};
    EXPECT_DOUBLE_EQ(lin.pressure(2001), 2500);
    EXPECT_DOUBLE_EQ(lin.density(2500), 2001);
}
