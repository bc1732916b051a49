// Drucker-Prager SPH on the quasi-2D granular column collapse of Lube et al. (2005, Phys. Rev. E
// 72, 041301): a column L0 wide and H0 = a L0 high against a wall, released onto a rough floor.
// Their scaling for the runout: (L_inf - L0) / L0 = 1.2 a for a < 1.8 and 1.9 a^(2/3) for
// a > 2.8; the final height H_inf = H0 for a < 1.15 (the top does not move). As quoted in
// ../shared/data/validation/README.md. The runs: L0 = 0.1 m, dx = 5 mm, rho = 2600 kg/m3,
// phi = 30 deg (a dry sand's), c = 0, psi = 0, E = 1 MPa, nu = 0.3, geostatic start (Jaky).
// The floor is rough (a Coulomb wall at phi, docs/sph.md), the 3D slice's side walls smooth.
// Runout: the deposit's front, where it thins to less than one particle layer (its thickness:
// the particles' volume per unit area, spread over 2 dx along the flow). The same in 2D and
// 3D: a single layer at the particle spacing or looser is the film at the front that a 3D
// slice spreads wider than a 2D row, and it does not count (the farthest particle with a
// neighbour, the measure before 2026-12-22, counted the 3D film: 1.65 against 1.20 for
// deposits whose thickness profiles agree within a particle layer). The experiments
// scatter by about 15 % about the fits. This continuum with one constant friction angle
// under-runs the low column and over-runs the tall one, and at dx = L0 / 20 its front is not
// converged (docs/sph.md: the 2D a = 1 front, (L - L0) / L0, is 0.87, 1.22, 1.64 and 1.89 at
// dx = 10, 5, 2.5 and 1.25 mm). The tolerance, 35 %, is the experiments' scatter and what the
// front's resolution at this dx leaves (measured 2026-12-22: a = 0.5 at 0.70 of Lube et al.,
// a = 4 at 1.26), so that a change for the worse fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "talus/sph/solver.hpp"

using namespace talus;

namespace {

struct Deposit {
    double runout = 0;        // the front [m from the back wall]
    double travel = 0;        // how far the material's centroid moved along x [m]
    double height = 0, kinetic = 0;
    double out_of_plane = 0;  // the largest RMS v_y over the run against the largest RMS v_x
    std::vector<double> x;    // each particle's final x, sorted
};

/// The largest difference between the fractions of two deposits' material behind any x (the
/// Kolmogorov-Smirnov distance of their x, each sorted).
double deposit_distance(const std::vector<double>& a, const std::vector<double>& b) {
    double worst = 0;
    for (const std::vector<double>* at : {&a, &b})
        for (const double x : *at) {
            const auto behind = [x](const std::vector<double>& v) {
                return static_cast<double>(std::upper_bound(v.begin(), v.end(), x) - v.begin()) / static_cast<double>(v.size());
            };
            worst = std::max(worst, std::fabs(behind(a) - behind(b)));
        }
    return worst;
}

Deposit collapse(double aspect, double seconds, int dimension = 2, double dx = 0.005) {
    const double l0 = 0.1, h0 = aspect * l0, rho = 2600, g = 9.81;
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
    const std::size_t n = solver.fluid_count();
    double largest_x = 0, largest_y = 0, next_sample = 0;
    while (solver.time() < seconds) {
        solver.step();
        if (solver.time() < next_sample) continue;
        next_sample += 0.02;
        double sx = 0, sy = 0;
        for (std::size_t i = 0; i < n; ++i) {
            sx += solver.velocity[i].x * solver.velocity[i].x;
            sy += solver.velocity[i].y * solver.velocity[i].y;
        }
        largest_x = std::max(largest_x, std::sqrt(sx / static_cast<double>(n)));
        largest_y = std::max(largest_y, std::sqrt(sy / static_cast<double>(n)));
    }
    Deposit d;
    d.out_of_plane = largest_y / largest_x;
    for (std::size_t i = 0; i < n; ++i) {
        d.kinetic += 0.5 * solver.mass[i] * norm2(solver.velocity[i]);
        d.height = std::max(d.height, solver.position[i].z + 0.5 * dx);
        d.x.push_back(solver.position[i].x);
        d.travel += solver.position[i].x / static_cast<double>(n);
    }
    d.travel -= 0.5 * l0;
    std::sort(d.x.begin(), d.x.end());
    // The front: the first x beyond the column where the thickness, each particle's volume per
    // unit area (dx^2 / ny) spread by a hat 2 dx wide on each side, is below one layer.
    const double reach = 2 * dx, per_particle = dx * dx / ny;
    for (double x = l0;; x += dx / 20) {
        double thickness = 0;
        for (auto it = std::lower_bound(d.x.begin(), d.x.end(), x - reach); it != d.x.end() && *it < x + reach; ++it)
            thickness += per_particle * (1 - std::fabs(x - *it) / reach) / reach;
        if (thickness < dx) {
            d.runout = x;
            break;
        }
    }
    const double expected = aspect < 1.8 ? 1.2 * aspect : 1.9 * std::pow(aspect, 2.0 / 3);
    std::printf("%dD a = %.2f, dx = %.4g m: (L - L0) / L0 = %.3f (Lube et al. %.3f, ratio %.3f), H / H0 = %.3f, centroid travel %.4f m, "
                "out-of-plane speed %.4f, kinetic energy %.3g J\n",
                dimension, aspect, dx, (d.runout - l0) / l0, expected, (d.runout - l0) / l0 / expected, d.height / h0, d.travel, d.out_of_plane,
                d.kinetic);
    return d;
}

void expect_lube(double aspect, const Deposit& d) {
    const double l0 = 0.1, expected = aspect < 1.8 ? 1.2 * aspect : 1.9 * std::pow(aspect, 2.0 / 3);
    EXPECT_NEAR((d.runout - l0) / l0 / expected, 1.0, 0.35) << "a = " << aspect;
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
    // normals, the stress's y components), to within the 2D column's own discretisation error.
    const double l0 = 0.1, dx = 0.005;
    const Deposit slice = collapse(1.0, 1.0, 3, dx), planar = collapse(1.0, 1.0, 2, dx), finer = collapse(1.0, 1.0, 2, dx / 2);
    // Hardly any motion across: measured 2026-12-22, the largest RMS v_y is 5.2 % of the largest
    // RMS v_x (the rows beside the walls, whose kernels the wall particles complete, ripple
    // across; periodic across instead of walls, at dx = 10 mm, 0.6 %); a mode across of the
    // flow's order would show here.
    EXPECT_LT(slice.out_of_plane, 0.1);
    // The deposits: measured, at most 3.2 % of the material lies on different sides of any x
    // (their thickness profiles agree within a particle layer over the whole length).
    EXPECT_LT(deposit_distance(slice.x, planar.x), 0.06);
    // Movement: the slice is a little more mobile than the 2D column at the same dx and less
    // than the 2D column at dx / 2, which is where the column converges towards (measured:
    // centroid travel 0.0304 m against 0.0269 at dx and 0.0322 at dx / 2; (L - L0) / L0 1.32
    // against 1.22 and 1.64). The slice's kernel, summed across y, is a smoother 2D kernel than the 2D
    // Wendland: it resolves the thin front as a finer 2D run would. Below the bracket, the 3D
    // path loses mobility; above it, it gains some that no resolution gives.
    EXPECT_GT(slice.travel, 0.95 * planar.travel);
    EXPECT_LT(slice.travel, 1.05 * finer.travel);
    EXPECT_GT(slice.runout, planar.runout - dx);
    EXPECT_LT(slice.runout, finer.runout + dx);
    EXPECT_NEAR(slice.height / planar.height, 1.0, 0.05) << "a 3D slice between free-slip walls must collapse as the 2D column";
    // And against the experiments, with the continuum's constant friction angle (see the top).
    EXPECT_NEAR((slice.runout - l0) / l0 / 1.2, 1.0, 0.5);
}
