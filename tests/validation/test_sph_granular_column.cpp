// Drucker-Prager SPH on the quasi-2D granular column collapse of Lube et al. (2005, Phys. Rev. E
// 72, 041301): a column L0 wide and H0 = a L0 high against a wall, released onto a rough floor.
// Their scaling for the runout: (L_inf - L0) / L0 = 1.2 a for a < 1.8 and 1.9 a^(2/3) for
// a > 2.8; the final height H_inf = H0 for a < 1.15 (the top does not move). As quoted in
// ../shared/data/validation/README.md. The runs: L0 = 0.1 m, dx = 5 mm, rho = 2600 kg/m3,
// phi = 30 deg (a dry sand's), c = 0, psi = 0, E = 1 MPa, nu = 0.3, geostatic start (Jaky).
// The floor is rough (a Coulomb wall at phi, docs/sph.md), the 3D slice's side walls smooth.
// Runout: the farthest particle with another within 1.5 dx. The experiments scatter by about
// 15 % about the fits. This continuum with one constant friction angle under-runs the low
// column and over-runs the tall one; the tolerance, 30 %, holds it where it is, so that a change
// for the worse fails. Measured (2026-12-18): a = 0.5: 0.433 against 0.600 (0.72), the top
// unmoved; a = 4: 5.98 against 4.79 (1.25), H_inf / H0 = 0.36 (Lube: a^(2/5) / a = 0.44);
// 3D slice, a = 1, between free-slip side walls: the 2D run's collapse (SliceIn3DLong).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "talus/sph/solver.hpp"

using namespace talus;

namespace {

struct Deposit {
    double runout = 0, height = 0, kinetic = 0;
};

Deposit collapse(double aspect, double seconds, int dimension = 2) {
    const double l0 = 0.1, h0 = aspect * l0, dx = 0.005, rho = 2600, g = 9.81;
    const double phi = 30 * std::numbers::pi / 180, k0 = 1 - std::sin(phi);
    sph::Settings s;
    s.dimension = dimension;
    s.dx = dx;
    s.rho0 = rho;
    s.threads = 2;
    sph::Material sand;
    sand.model = sph::Model::drucker_prager;
    sand.density = rho;
    sand.dp = sph::DruckerPrager::from(1e6, 0.3, 0, phi, 0);
    sand.wall_friction = std::tan(phi);
    s.materials = {sand};
    sph::Solver solver(s);
    const int nx = static_cast<int>(std::lround(l0 / dx)), nz = static_cast<int>(std::lround(h0 / dx));
    const int ny = dimension == 2 ? 1 : 6;  // 3D: a slice 3 cm wide between smooth side walls
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const double z = (k + 0.5) * dx, szz = -rho * g * (h0 - z);
                solver.add_particle({(i + 0.5) * dx, dimension == 2 ? 0 : (j + 0.5) * dx, z}, 0, {k0 * szz, k0 * szz, szz, 0, 0, 0});
            }
    const int layers = 3, floor_length = static_cast<int>(std::lround((l0 * (2.5 + 2.5 * aspect)) / dx)),
              wall_height = nz + 4;
    const int y0 = dimension == 2 ? 0 : -layers, y1 = dimension == 2 ? 1 : ny + layers;
    for (int k = -layers; k < wall_height; ++k)
        for (int j = y0; j < y1; ++j)
            for (int i = -layers; i < floor_length; ++i) {
                const bool side = dimension == 3 && (j < 0 || j >= ny);
                if (i < 0 || k < 0 || side)
                    solver.add_boundary({(i + 0.5) * dx, dimension == 2 ? 0 : (j + 0.5) * dx, (k + 0.5) * dx},
                                        {i < 0 ? 1.0 : 0.0, j < 0 ? 1.0 : (j >= ny && side ? -1.0 : 0.0), k < 0 ? 1.0 : 0.0}, 0,
                                        side && i >= 0 && k >= 0 ? 0 : 1);  // smooth side walls (free slip), rough floor
            }
    solver.initialize();
    while (solver.time() < seconds) solver.step();
    Deposit d;
    const std::size_t n = solver.fluid_count();
    // Runout: the farthest x with a particle that has another within 1.5 dx (no lone grain).
    for (std::size_t i = 0; i < n; ++i) {
        d.kinetic += 0.5 * solver.mass[i] * norm2(solver.velocity[i]);
        d.height = std::max(d.height, solver.position[i].z + 0.5 * dx);
        bool neighbour = false;
        for (std::size_t j = 0; j < n && !neighbour; ++j) neighbour = j != i && norm2(solver.position[j] - solver.position[i]) < 2.25 * dx * dx;
        if (neighbour) d.runout = std::max(d.runout, solver.position[i].x + 0.5 * dx);
    }
    const double expected = aspect < 1.8 ? 1.2 * aspect : 1.9 * std::pow(aspect, 2.0 / 3);
    std::printf("%dD a = %.2f: (L - L0) / L0 = %.3f (Lube et al. %.3f, ratio %.3f), H / H0 = %.3f, kinetic energy %.3g J\n", dimension, aspect,
                (d.runout - l0) / l0, expected, (d.runout - l0) / l0 / expected, d.height / h0, d.kinetic);
    return d;
}

void expect_lube(double aspect, const Deposit& d) {
    const double l0 = 0.1, expected = aspect < 1.8 ? 1.2 * aspect : 1.9 * std::pow(aspect, 2.0 / 3);
    EXPECT_NEAR((d.runout - l0) / l0 / expected, 1.0, 0.30) << "a = " << aspect;
    // The top stays below a = 1.15 (Lube); at a = 1, near that crossover, it sinks by 9 % here.
    if (aspect < 1.15) {
        EXPECT_NEAR(d.height / (aspect * l0), 1.0, 0.10) << "a = " << aspect;
    }
}

}  // namespace

TEST(SphGranularColumn, LowColumnRunsOutAsLubeEtAl) { expect_lube(0.5, collapse(0.5, 0.6)); }

TEST(SphGranularColumn, TallColumnRunsOutAsLubeEtAl) { expect_lube(4.0, collapse(4.0, 1.5)); }

TEST(SphGranularColumn, SliceIn3DLong) {
    // Between free-slip side walls the slice is in plane strain: it must collapse as the 2D
    // column does (the 3D code path against the 2D one: neighbours across y, the side walls'
    // normals, the stress's y components). Until 2026-12-22 the artificial viscosity saw the
    // tangential velocity along free-slip walls too, a side-wall friction that held the slice
    // back: 1.21-1.24 then, against Lube et al.'s 1.20 from channels whose walls do have
    // friction. 5 % covers the slice's six particles across.
    const Deposit slice = collapse(1.0, 1.0, 3), planar = collapse(1.0, 1.0, 2);
    const double l0 = 0.1;
    // Measured 2026-12-22: slice 1.68, H / H0 0.81; 2D 1.23, 0.83. The slice runs 37 % farther,
    // on out-of-plane motion of its particles: with v_y held at 0 in the 3D step it runs as the
    // 2D column within 10 % (dx = 10 mm: 0.945 against 0.855, free 1.26; and free with 1, 2, 3, 6
    // particles across: 0.95, 1.10, 1.26, 1.36, growing with each layer); with the stronger
    // compression-cone constants in both the gap stays (0.81 against 0.62), so it is not only the
    // plane-strain fit's cone yielding out of plane strain. Likely a spurious out-of-plane mode
    // of the 3D discretisation (issue 20's note); this test keeps it in view and fails until fixed.
    EXPECT_NEAR((slice.runout - l0) / (planar.runout - l0), 1.0, 0.05) << "a 3D slice between free-slip walls must collapse as the 2D column";
    EXPECT_NEAR(slice.height / planar.height, 1.0, 0.05) << "a 3D slice between free-slip walls must collapse as the 2D column";
    // And against the experiments, with the continuum's constant friction angle (see the top).
    EXPECT_NEAR((slice.runout - l0) / l0 / 1.2, 1.0, 0.5);
}
