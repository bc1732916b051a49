// The SPH core at rest: a 2D tank of water 0.5 m deep (dx = 2 cm, h = 1.35 dx, c0 = 10 sqrt(g H))
// and a 3D one 0.3 m deep (dx = 3 cm, 10 particles deep) settle for a second from the
// hydrostatic state. Pressure against rho g (H - z): every particle below the free-surface row
// within 2 % of the bottom pressure rho g H (the usual measure: near the surface the exact value
// tends to 0), and the lower half within 2 % of its local value. The surface row itself, whose
// kernel support is half empty, is held to 4 %. No spurious flow: the largest speed stays below 1 %
// of sqrt(g H). Measured (2026-12-18): 2D 0.75 % of the bottom pressure (surface row 0.6 %),
// max speed 0.18 % of sqrt(g H); 3D 1.5 % (surface row 2.4 %), 0.8 %. Without the kernel gradient
// correction the 2D column carries 3.5 % too much
// pressure at the floor, with Molteni-Colagrossi's density diffusion instead of Fourtakas' a
// 3 % deficit there.
#include <gtest/gtest.h>

#include <cmath>

#include "talus/sph/solver.hpp"

using namespace talus;

namespace {

struct TankResult {
    double worst_bottom_fraction = 0, worst_surface_row = 0, worst_local = 0, max_speed = 0, scale = 0;
};

TankResult settle_tank(int dimension, double width, double depth, double dx, double seconds) {
    sph::Settings s;
    s.dimension = dimension;
    s.dx = dx;
    s.rho0 = 1000;
    s.c0 = 10 * std::sqrt(9.81 * depth);
    sph::Solver solver(s);
    const int nx = static_cast<int>(std::lround(width / dx)), nz = static_cast<int>(std::lround(depth / dx));
    const int ny = dimension == 2 ? 1 : nx;
    auto y_of = [&](int j) { return dimension == 2 ? 0.0 : (j + 0.5) * dx; };
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const double z = (k + 0.5) * dx;
                solver.add_fluid({(i + 0.5) * dx, y_of(j), z}, s.rho0 * 9.81 * (depth - z));
            }
    // Three layers of boundary particles: the floor and the side walls, up past the surface.
    const int layers = 3, top = nz + 4;
    for (int k = -layers; k < top; ++k)
        for (int j = (dimension == 2 ? 0 : -layers); j < (dimension == 2 ? 1 : ny + layers); ++j)
            for (int i = -layers; i < nx + layers; ++i) {
                const bool inside = i >= 0 && i < nx && k >= 0 && (dimension == 2 || (j >= 0 && j < ny));
                if (!inside) solver.add_boundary({(i + 0.5) * dx, y_of(j), (k + 0.5) * dx});
            }
    solver.initialize();
    while (solver.time() < seconds) solver.step();
    TankResult r;
    r.scale = std::sqrt(9.81 * depth);
    const double bottom = s.rho0 * 9.81 * depth;
    for (std::size_t i = 0; i < solver.fluid_count(); ++i) {
        const double z = solver.position[i].z, exact = s.rho0 * 9.81 * (depth - z);
        double& worst = z < depth - dx ? r.worst_bottom_fraction : r.worst_surface_row;
        worst = std::max(worst, std::fabs(solver.pressure[i] - exact) / bottom);
        if (z < 0.5 * depth) r.worst_local = std::max(r.worst_local, std::fabs(solver.pressure[i] - exact) / exact);
        r.max_speed = std::max(r.max_speed, norm(solver.velocity[i]));
    }
    return r;
}

}  // namespace

TEST(SphHydrostatic, TankAtRest2D) {
    const auto r = settle_tank(2, 1.0, 0.5, 0.02, 1.0);
    EXPECT_LT(r.worst_bottom_fraction, 0.02);
    EXPECT_LT(r.worst_surface_row, 0.04);
    EXPECT_LT(r.worst_local, 0.02);
    EXPECT_LT(r.max_speed, 0.01 * r.scale);
    std::printf("2D tank: pressure within %.2f %% of the bottom pressure (surface row %.2f %%), %.2f %% locally in the lower half; max speed %.2e m/s (%.2f %% of sqrt(gH))\n",
                100 * r.worst_bottom_fraction, 100 * r.worst_surface_row, 100 * r.worst_local, r.max_speed, 100 * r.max_speed / r.scale);
}

TEST(SphHydrostatic, TankAtRest3D) {
    const auto r = settle_tank(3, 0.3, 0.3, 0.03, 1.0);
    EXPECT_LT(r.worst_bottom_fraction, 0.02);
    EXPECT_LT(r.worst_surface_row, 0.04);
    EXPECT_LT(r.worst_local, 0.02);
    EXPECT_LT(r.max_speed, 0.01 * r.scale);
    std::printf("3D tank: pressure within %.2f %% of the bottom pressure (surface row %.2f %%), %.2f %% locally in the lower half; max speed %.2e m/s (%.2f %% of sqrt(gH))\n",
                100 * r.worst_bottom_fraction, 100 * r.worst_surface_row, 100 * r.worst_local, r.max_speed, 100 * r.max_speed / r.scale);
}
