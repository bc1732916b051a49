// The rheological Drucker-Prager fluid (seed 004 Eq. 8) in steady flow down an inclined plane:
// a layer H = 0.1 m deep on a rough floor tilted by theta = 10 deg, periodic along the slope
// (2D, dx = 5 mm). At depth d the shear stress is tau = rho g sin(theta) d and the pressure
// p = rho g cos(theta) d, so Eq. 8's tau = (c + p tan phi) (1 - exp(-m gamma_dot)) gives the
// shear rate gamma_dot(d) = -ln(1 - tau / (c + p tan phi)) / m, and the velocity is its integral
// from the floor. With c = 20 Pa, phi = 20 deg the rate grows from 0 at the surface (a plug
// where the cohesion holds) to its largest at the floor. m = 0.1 1/s keeps the apparent
// viscosity (at most (c + p tan phi) m near rest) below the cap the acoustic step resolves, so
// the profile is Eq. 8's, not the cap's (docs/sph.md); the seed's m = 100 1/s would need a step
// a thousand times shorter in so thin a layer. Artificial viscosity 0.02 (see below). Tolerance:
// every 1 cm band's mean speed within 5 % of the analytic surface speed after 3 s (steady: the
// viscous time H^2 rho / eta is under 0.4 s), the top band within 5 % of its own. Measured
// (2026-12-18): every band within 0.4 %; at alpha = 0.1, within 4 % (the top band 4 % slow).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "talus/sph/solver.hpp"

using namespace talus;

namespace {

constexpr double rho = 1800, g = 9.81, depth = 0.1, cohesion = 20, m = 0.1;
const double theta = 10 * std::numbers::pi / 180, tan_phi = std::tan(20 * std::numbers::pi / 180);

double shear_rate(double d) {
    const double tau = rho * g * std::sin(theta) * d, yield = cohesion + rho * g * std::cos(theta) * d * tan_phi;
    return -std::log(1 - tau / yield) / m;
}

// u(z) = integral from the floor of gamma_dot(H - z'), by the midpoint rule on 10^4 slices.
double analytic_speed(double z) {
    const int n = 10000;
    double u = 0;
    for (int k = 0; k < n; ++k) u += shear_rate(depth - (k + 0.5) * z / n) * z / n;
    return u;
}

}  // namespace

TEST(SphRheologicalDP, SteadyPlaneFlowFollowsEquationEight) {
    const double dx = 0.005, length = 0.1;
    sph::Settings s;
    s.dimension = 2;
    s.dx = dx;
    s.rho0 = rho;
    s.c0 = 10 * std::sqrt(2 * g * depth);
    s.threads = 2;
    s.gravity = {g * std::sin(theta), 0, -g * std::cos(theta)};
    s.periodic_length = length;
    s.alpha = 0.02;  // at the default 0.1 the artificial viscosity, about alpha c0 h / 8 = 2 Pa s, slows the layer by 4 %
    sph::Material debris;
    debris.model = sph::Model::rheological_dp;
    debris.density = rho;
    debris.rdp = sph::RheologicalDP{cohesion, tan_phi, m, 0};
    s.materials = {debris};
    sph::Solver solver(s);
    const int nx = static_cast<int>(std::lround(length / dx)), nz = static_cast<int>(std::lround(depth / dx));
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            const double z = (k + 0.5) * dx, p = rho * g * std::cos(theta) * (depth - z);
            solver.add_particle({(i + 0.5) * dx, 0, z}, 0, {-p, -p, -p, 0, 0, 0});  // hydrostatic, at rest
        }
    for (int k = -3; k < 0; ++k)
        for (int i = 0; i < nx; ++i) solver.add_boundary({(i + 0.5) * dx, 0, (k + 0.5) * dx}, {0, 0, 1});
    solver.initialize();
    while (solver.time() < 3.0) solver.step();

    const double surface = analytic_speed(depth);
    double worst = 0, top = 0, top_exact = 0;
    int top_count = 0;
    for (int band = 0; band < 10; ++band) {
        const double z0 = band * 0.01, z1 = z0 + 0.01;
        double sum = 0, exact = 0;
        int count = 0;
        for (std::size_t i = 0; i < solver.fluid_count(); ++i) {
            const double z = solver.position[i].z;
            if (z < z0 || z >= z1) continue;
            sum += solver.velocity[i].x;
            exact += analytic_speed(z);
            ++count;
            if (band == 9) {
                top += solver.velocity[i].x;
                top_exact += analytic_speed(z);
                ++top_count;
            }
        }
        if (count == 0) continue;
        const double d = (sum - exact) / count;
        worst = std::max(worst, std::fabs(d));
        std::printf("z %.2f-%.2f m: speed %.4f m/s, Eq. 8 %.4f m/s (%+.1f %% of the surface's)\n", z0, z1, sum / count, exact / count, 100 * d / surface);
    }
    std::printf("top band %.4f m/s against %.4f m/s; worst band %.1f %% of the surface speed %.4f m/s\n", top / top_count, top_exact / top_count,
                100 * worst / surface, surface);
    EXPECT_LT(worst, 0.05 * surface);
    EXPECT_NEAR(top / top_exact, 1.0, 0.05);
}
