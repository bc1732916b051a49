// The SPH core on the dam break of Martin and Moyce (1952): a water column a wide and 2a high
// (a = 0.1 m, 25 particles across, h = 1.35 dx, c0 = 10 sqrt(2 g a)) released at the left wall
// of a long tank. The surge front Z = x/a against T = t sqrt(2g/a), their Tables 2 and 6
// (../shared/data/validation/martin_moyce_1952_surge_front.csv, as tabulated by the Ocellaris
// validation scripts; an independent digitisation agrees).
// Tolerances: the experiment's gate was lifted, not removed, so its front lags any simulation
// early on (SPH codes report 5-15 % ahead at T < 2); the front is held between 0.95 and 1.15 of
// the experiment's at every tabulated time, and its late speed (T = 2.32 to 3.33), which the
// gate no longer affects, within 8 %. Measured (2026-12-18): ratios 0.99 at T = 0.41, 1.14 at
// T = 1.19, 1.01-1.04 for T > 2.3; late speed 1.336 against 1.317 (+1.4 %). At 40 particles
// across the front runs 5 % ahead at the end (late speed +6 %).
#include <gtest/gtest.h>

#include <cmath>

#include "talus/sph/solver.hpp"

using namespace talus;

namespace {

// Martin & Moyce (1952), n^2 = 2: T, Z.
const double experiment[][2] = {{0.41, 1.11}, {0.84, 1.22}, {1.19, 1.44}, {1.43, 1.67}, {1.63, 1.89}, {1.83, 2.11}, {1.98, 2.33}, {2.20, 2.56},
                                {2.32, 2.78}, {2.51, 3.00}, {2.65, 3.22}, {2.83, 3.44}, {2.98, 3.67}, {3.11, 3.89}, {3.33, 4.11}};

}  // namespace

TEST(SphDamBreak, SurgeFrontAgainstMartinMoyce) {
    const double a = 0.1, dx = a / 25;
    sph::Settings s;
    s.dimension = 2;
    s.dx = dx;
    s.c0 = 10 * std::sqrt(9.81 * 2 * a);
    sph::Solver solver(s);
    const int nx = 25, nz = 50, length = 6 * nx, top = nz + 6;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            const double z = (k + 0.5) * dx;
            solver.add_fluid({(i + 0.5) * dx, 0, z}, s.rho0 * 9.81 * (2 * a - z));
        }
    for (int k = -3; k < top; ++k)
        for (int i = -3; i < length + 3; ++i)
            if (!(i >= 0 && i < length && k >= 0)) solver.add_boundary({(i + 0.5) * dx, 0, (k + 0.5) * dx});
    solver.initialize();
    const double scale = std::sqrt(2 * 9.81 / a);
    double z_at_232 = 0, z_at_333 = 0;
    for (const auto& [t, z_exp] : experiment) {
        while (solver.time() * scale < t) solver.step();
        double front = 0;
        for (std::size_t i = 0; i < solver.fluid_count(); ++i) front = std::max(front, solver.position[i].x + 0.5 * dx);
        const double z = front / a;
        EXPECT_GT(z / z_exp, 0.95) << "T = " << t;
        EXPECT_LT(z / z_exp, 1.15) << "T = " << t;
        if (t == 2.32) z_at_232 = z;
        if (t == 3.33) z_at_333 = z;
        std::printf("T = %.2f: Z = %.3f (experiment %.2f, ratio %.3f)\n", t, z, z_exp, z / z_exp);
    }
    const double speed = (z_at_333 - z_at_232) / (3.33 - 2.32), speed_exp = (4.11 - 2.78) / (3.33 - 2.32);
    EXPECT_NEAR(speed / speed_exp, 1.0, 0.08);
}
