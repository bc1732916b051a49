// Drucker-Prager SPH on the 2D collapse of aluminium bars of Bui et al. (2008): a column 0.2 m
// long and 0.1 m high against a wall at x = 0, released at t = 0 (the gate at x = 0.2 m gone),
// rho = 2650 kg/m3, phi = 19.8 deg, c = 0, psi = 0, E = 0.84 MPa, nu = 0.3 (the re-runs' set
// quoted in ../shared/data/validation/README.md), geostatic start with K0 = 1 - sin phi (Jaky;
// the elastic nu / (1 - nu) = 0.43 lies outside the cone at this phi). Rough floor: no-slip, a
// Coulomb wall at phi (docs/sph.md).
// Compared with the experiment's final free surface (../shared/data/validation/
// bui_2008_aluminium_bars_final_surface.csv, copied below; digitised from a figure): the runout
// where the surface falls below 10 % of the column's height, and the surface at the tabulated x
// where the experiment's is above that (the body). Tolerances: bars 1 mm thick make a surface
// ragged by a bar; the runout within 25 % at dx = 4 mm (where 10 % of the height is two and a
// half particles) and 10 % at 2 mm, the body's surface within 6 mm on average and 10 mm at
// worst, the farthest particle within 1.5 times the experiment's last point. Measured
// (2026-12-18): dx = 4 mm runout 0.444 m against 0.368 m, body 2.6 / 5.0 mm, front 0.526 m;
// dx = 2 mm 0.400 m, 3.4 / 6.7 mm, 0.557 m.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "talus/sph/solver.hpp"

using namespace talus;

namespace {

// x [m], z [m] of the experiment's final surface (Bui et al. 2008; see the header).
const double experiment[][2] = {{0.00012, 0.09923}, {0.01960, 0.09928}, {0.03984, 0.09587}, {0.06004, 0.08900}, {0.08027, 0.08444},
                                {0.10008, 0.07756}, {0.12030, 0.07223}, {0.14013, 0.06651}, {0.16035, 0.06157}, {0.18016, 0.05392},
                                {0.19998, 0.04744}, {0.22020, 0.04249}, {0.24079, 0.03485}, {0.26219, 0.03067}, {0.28202, 0.02649},
                                {0.30224, 0.02154}, {0.32209, 0.01890}, {0.34231, 0.01357}, {0.36216, 0.01093}, {0.38240, 0.00790},
                                {0.40224, 0.00372}, {0.42209, 0.00224}, {0.44235, 0.00152}};

struct Collapse {
    double runout = 0;           // where the surface falls below 10 % of the column's height [m]
    double front = 0;            // the farthest particle [m]
    double mean_difference = 0;  // |surface - experiment| over the body's points (experiment above 10 %) [m]
    double worst_difference = 0;
    double kinetic_end = 0;  // [J per m of width]
};

// The experiment's runout at 10 % of the height (0.01 m), between its points at 0.362 and 0.382 m.
double experiment_runout() {
    for (std::size_t k = 1; k < std::size(experiment); ++k)
        if (experiment[k][1] < 0.01) {
            const auto& a = experiment[k - 1];
            const auto& b = experiment[k];
            return a[0] + (a[1] - 0.01) / (a[1] - b[1]) * (b[0] - a[0]);
        }
    return 0;
}

Collapse collapse(double dx, double seconds, bool no_slip = true) {
    const double length = 0.2, height = 0.1, rho = 2650, g = 9.81;
    const double phi = 19.8 * std::numbers::pi / 180, k0 = 1 - std::sin(phi);
    sph::Settings s;
    s.dimension = 2;
    s.dx = dx;
    s.rho0 = rho;
    s.no_slip = no_slip;
    s.threads = 2;
    sph::Material soil;
    soil.model = sph::Model::drucker_prager;
    soil.density = rho;
    soil.dp = sph::DruckerPrager::from(0.84e6, 0.3, 0, phi, 0);
    soil.wall_friction = std::tan(phi);  // the rough floor's Coulomb friction (docs/sph.md)
    s.materials = {soil};
    sph::Solver solver(s);
    const int nx = static_cast<int>(std::lround(length / dx)), nz = static_cast<int>(std::lround(height / dx));
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            const double z = (k + 0.5) * dx, szz = -rho * g * (height - z);
            solver.add_particle({(i + 0.5) * dx, 0, z}, 0, {k0 * szz, k0 * szz, szz, 0, 0, 0});
        }
    const int layers = 3, floor_length = static_cast<int>(std::lround(1.0 / dx)), wall_height = static_cast<int>(std::lround(0.15 / dx));
    for (int k = -layers; k < wall_height; ++k)
        for (int i = -layers; i < floor_length; ++i)
            if (i < 0 || k < 0) solver.add_boundary({(i + 0.5) * dx, 0, (k + 0.5) * dx}, {i < 0 ? 1.0 : 0.0, 0, k < 0 ? 1.0 : 0.0});
    solver.initialize();
    while (solver.time() < seconds) solver.step();

    Collapse c;
    const std::size_t n = solver.fluid_count();
    for (std::size_t i = 0; i < n; ++i) c.kinetic_end += 0.5 * solver.mass[i] * norm2(solver.velocity[i]);
    // The surface: the top of the highest particle within dx of each x.
    auto surface = [&](double x) {
        double top = 0;
        for (std::size_t i = 0; i < n; ++i)
            if (std::fabs(solver.position[i].x - x) < dx) top = std::max(top, solver.position[i].z + 0.5 * dx);
        return top;
    };
    for (double x = 0; x < 1.0; x += 0.25 * dx)
        if (surface(x) >= 0.01) c.runout = x;
    for (std::size_t i = 0; i < n; ++i) c.front = std::max(c.front, solver.position[i].x + 0.5 * dx);
    double sum = 0;
    int body = 0;
    for (const auto& [x, z] : experiment) {
        const double d = surface(x) - z;
        std::printf("x = %.3f m: surface %.4f m, experiment %.4f m (%+.1f mm)\n", x, surface(x), z, 1e3 * d);
        if (z < 0.01) continue;
        sum += std::fabs(d);
        ++body;
        c.worst_difference = std::max(c.worst_difference, std::fabs(d));
    }
    c.mean_difference = sum / body;
    std::printf("dx = %.4f m, %s: runout %.4f m (experiment %.4f m, ratio %.3f), front %.4f m, body mean |dz| %.1f mm, worst %.1f mm, kinetic energy at %.2f s %.3g J\n",
                dx, no_slip ? "no-slip" : "free slip", c.runout, experiment_runout(), c.runout / experiment_runout(), c.front, 1e3 * c.mean_difference,
                1e3 * c.worst_difference, seconds, c.kinetic_end);
    return c;
}

void expect_like_the_experiment(const Collapse& c, double runout_tolerance) {
    EXPECT_NEAR(c.runout / experiment_runout(), 1.0, runout_tolerance);
    EXPECT_LT(c.front, 1.5 * 0.44235);  // the experiment's last point: the thin sheet beyond it stays near
    EXPECT_LT(c.mean_difference, 0.006);
    EXPECT_LT(c.worst_difference, 0.010);
    EXPECT_LT(c.kinetic_end, 1e-4);  // at rest: 5.3 kg of bars, 1e-4 J is 6 mm/s
}

}  // namespace

TEST(SphSoilCollapse, AluminiumBarsComeToRestAsInTheExperiment) { expect_like_the_experiment(collapse(0.004, 1.0), 0.25); }

TEST(SphSoilCollapse, AluminiumBarsAtTheSeedsResolutionLong) { expect_like_the_experiment(collapse(0.002, 1.0), 0.10); }
