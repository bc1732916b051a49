#pragma once
// The SPH step's particle passes (docs/sph.md), as TALUS_HD functors over plain views, so that
// sph::Solver runs them on the host through backend::for_each and the CUDA build runs the same
// code on a device (backend/cuda/sph.cu). One functor per pass, in the order a step
// calls them:
//   Predictor (half drift and half kicks), the cells, Correction (L_i), Boundary (the boundary
//   particles' extrapolated stress or DBC density rate), ArtificialStress, Rates (continuity and
//   momentum), Corrector (kick, drift, each material's stress), BoundaryDensity (DBC).
// Every pass writes only its own particle's entries: no atomics, and the same result for any
// thread count or device.
#include <array>
#include <cmath>
#include <cstdint>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"
#include "talus/geometry/cell_list.hpp"
#include "talus/sph/artificial_stress.hpp"
#include "talus/sph/equation_of_state.hpp"
#include "talus/sph/kernel.hpp"
#include "talus/sph/rheology.hpp"

namespace talus::sph {

TALUS_HD inline Sym3 isotropic(Real s) { return {s, s, s, 0, 0, 0}; }

TALUS_HD inline Vec3 times(const Sym3& s, const Vec3& g) {
    return {s.xx * g.x + s.xy * g.y + s.xz * g.z, s.xy * g.x + s.yy * g.y + s.yz * g.z, s.xz * g.x + s.yz * g.y + s.zz * g.z};
}

TALUS_HD inline Sym3 plus(const Sym3& a, const Sym3& b) { return {a.xx + b.xx, a.yy + b.yy, a.zz + b.zz, a.xy + b.xy, a.xz + b.xz, a.yz + b.yz}; }

TALUS_HD inline Sym3 scaled(const Sym3& a, Real k) { return {k * a.xx, k * a.yy, k * a.zz, k * a.xy, k * a.xz, k * a.yz}; }

/// The boundary tags a solver has room for (walls and the terrain, each its own force).
constexpr int max_boundary_tags = 16;

/// Artificial stress exponent n in f_ij^n (Gray et al. 2001).
constexpr Real artificial_stress_exponent = 4;

/// What the passes read and write: the solver's constants and its arrays as plain pointers
/// (host or device memory alike). Particles are material first (fluid of them), then boundary;
/// a boundary array is indexed by k = particle - fluid.
struct StepView {
    // Constants.
    const Material* materials;
    int dimension;
    Real dx, h, support, c0;  // c0: the equation of state's sound speed
    Real wave;                // the fastest wave: the artificial viscosity's and delta-SPH's c, the boundary's equation of state
    Real delta, alpha, artificial_epsilon, rho0, dt;
    Vec3 gravity;
    bool linear_eos, dynamic_boundary, gradient_correction;
    bool deviatoric, artificial;  // a material with a deviator; Gray et al.'s term on
    int tags;
    Real periodic_length, periodic_origin;
    // The cells (half a support wide) over [cells_lo, cells_hi], and which hold material.
    geometry::CellView cells;
    Vec3 cells_lo, cells_hi;
    const std::uint8_t* fluid_cell;
    std::size_t fluid, count;
    // Every particle.
    Vec3* position;
    Vec3* velocity;
    Real* density;
    const Real* mass;
    Real* pressure;
    Sym3* stress;
    Real* plastic_strain;
    const std::uint8_t* material;
    Real* drho;
    Real* start_density;  // the step's start: material, and boundary with DBC
    Sym3* artificial_stress_over_rho2;  // R / rho^2, where artificial
    // Material particles.
    Vec3* accel;
    Vec3* mid_velocity;  // the velocity the rates see: v + dt/2 a of the last rates
    Vec3* wall_force;    // per particle and tag
    Sym3* strain_rate;
    Spin* spin;
    Sym3* start_stress;  // drucker_prager's: the step's start
    Sym3* stress_rate;
    std::array<Real, 9>* correction;  // row-major L_i, with gradient_correction
    // Boundary particles.
    const std::uint8_t* boundary_tag;
    const Vec3* wall_normal;
    const std::uint8_t* wall_no_slip;
    std::uint8_t* boundary_active;
    Vec3* wall_velocity;  // the velocity the velocity gradient sees

    TALUS_HD EquationOfState eos(std::uint8_t m) const { return {materials[m].density, c0, linear_eos}; }
    TALUS_HD bool in_cells(const Vec3& x) const {
        return x.x >= cells_lo.x && x.x <= cells_hi.x && x.y >= cells_lo.y && x.y <= cells_hi.y && x.z >= cells_lo.z && x.z <= cells_hi.z;
    }
    TALUS_HD void wrap(Vec3& x) const {
        if (periodic_length <= 0) return;
        x.x -= periodic_length * std::floor((x.x - periodic_origin) / periodic_length);
    }
    /// Material particles in the cells around x (a support or closer: maybe).
    TALUS_HD bool near_material(const Vec3& x) const;
};

/// The cells are half a support wide (at least): the support around x lies within two of x's
/// cell on every side. Against cells a support wide and one on every side, that scans
/// (5/2)^3 = 15.6 instead of 3^3 = 27 support-cubed volumes for the same neighbours. Finer
/// cells scan fewer candidates (the dense 3D dam break at 0.012 m, 1 thread: 14.1 s at reach 2,
/// 13.4 s at 3, 12.8 s at 4, 13.1 s at 5) but cost more per cell: the Baige-like slide, 3,000
/// material particles over 99,000 terrain particles, went from 4.1 to 5.0 s at reach 4
/// (near_material's scan of 729 cells a boundary particle), and to 7.2 s with the material cells
/// dilated by passes over every cell instead. Reach 2 serves both.
constexpr int cell_reach = 2;

/// The runs of cell slots around x and around its periodic images, one row of cells at a time:
/// `for (RowCursor rows(v, x); rows.next();)` then cells.items[rows.begin, rows.end), at
/// position[j] - rows.image from x. A cursor rather than a callback: the pass's sums then stay
/// in registers (through a lambda GCC kept them in memory, and the loop was bound by their
/// store-to-load latency), and rather than an array of the rows, a device thread keeps no list.
class RowCursor {
public:
    std::int32_t begin = 0, end = 0;
    Vec3 image;

    TALUS_HD RowCursor(const StepView& v, const Vec3& x) : m_cells(v.cells), m_x(x) {
        m_shift[0] = Vec3{};
        m_images = 1;
        if (v.periodic_length > 0) {
            const Real from_start = x.x - v.periodic_origin;
            if (from_start < v.support) m_shift[m_images++] = Vec3{v.periodic_length, 0, 0};
            if (v.periodic_length - from_start < v.support) m_shift[m_images++] = Vec3{-v.periodic_length, 0, 0};
        }
        enter(0);
    }
    TALUS_HD bool next() {
        while (m_image < m_images) {
            if (m_k <= m_k1) {
                begin = m_cells.start[m_cells.grid.index(m_i0, m_j, m_k)];
                end = m_cells.start[m_cells.grid.index(m_i1, m_j, m_k) + 1];
                image = m_shift[m_image];
                if (++m_j > m_j1) {
                    m_j = m_j0;
                    ++m_k;
                }
                return true;
            }
            if (++m_image < m_images) enter(m_image);
        }
        return false;
    }

private:
    TALUS_HD void enter(int which) {
        const std::array<int, 3> c = m_cells.grid.coordinates(m_x + m_shift[which]);
        const geometry::CellGrid& g = m_cells.grid;
        m_i0 = c[0] - cell_reach > 0 ? c[0] - cell_reach : 0;
        m_i1 = c[0] + cell_reach < g.cells_along(0) - 1 ? c[0] + cell_reach : g.cells_along(0) - 1;
        m_j0 = c[1] - cell_reach > 0 ? c[1] - cell_reach : 0;
        m_j1 = c[1] + cell_reach < g.cells_along(1) - 1 ? c[1] + cell_reach : g.cells_along(1) - 1;
        m_k = c[2] - cell_reach > 0 ? c[2] - cell_reach : 0;
        m_k1 = c[2] + cell_reach < g.cells_along(2) - 1 ? c[2] + cell_reach : g.cells_along(2) - 1;
        m_j = m_j0;
    }
    const geometry::CellView& m_cells;
    Vec3 m_x;
    Vec3 m_shift[3];
    int m_images = 1, m_image = 0;
    int m_i0 = 0, m_i1 = 0, m_j0 = 0, m_j1 = 0, m_j = 0, m_k = 0, m_k1 = 0;
};

TALUS_HD inline bool StepView::near_material(const Vec3& x) const {
    if (periodic_length > 0) return true;  // the images' cells are elsewhere
    if (!in_cells(x)) return false;
    const geometry::CellGrid& grid = cells.grid;
    const std::array<int, 3> c = grid.coordinates(x);
    const int r = cell_reach;
    for (int k = c[2] - r > 0 ? c[2] - r : 0; k <= c[2] + r && k < grid.cells_along(2); ++k)
        for (int j = c[1] - r > 0 ? c[1] - r : 0; j <= c[1] + r && j < grid.cells_along(1); ++j)
            for (int i = c[0] - r > 0 ? c[0] - r : 0; i <= c[0] + r && i < grid.cells_along(0); ++i)
                if (fluid_cell[grid.index(i, j, k)]) return true;
    return false;
}

/// An axis-aligned box, and the box of points (a reduction: PointBox maps, BoxUnion combines,
/// from Box::empty()).
struct Box {
    Vec3 lo, hi;
    static TALUS_HD Box empty() {
        const Real big = 1.7976931348623157e308;
        return {{big, big, big}, {-big, -big, -big}};
    }
};
struct PointBox {
    const Vec3* position;
    TALUS_HD Box operator()(std::size_t i) const { return {position[i], position[i]}; }
};
struct BoxUnion {
    TALUS_HD Box operator()(const Box& a, const Box& b) const {
        Box u;
        for (int k = 0; k < 3; ++k) {
            u.lo[k] = b.lo[k] < a.lo[k] ? b.lo[k] : a.lo[k];
            u.hi[k] = a.hi[k] < b.hi[k] ? b.hi[k] : a.hi[k];
        }
        return u;
    }
};

/// The cell a particle is filed in, or cell_count() (not filed) outside the box the cells cover.
struct CellOfParticle {
    StepView v;
    TALUS_HD std::size_t operator()(std::size_t i) const { return v.in_cells(v.position[i]) ? v.cells.grid.index_of(v.position[i]) : v.cells.grid.cell_count(); }
};

/// Marks the cells that hold material particle i (fluid_cell zeroed first; every writer of a
/// cell writes the same 1).
struct MarkMaterialCells {
    geometry::CellGrid grid;
    const Vec3* position;
    std::uint8_t* fluid_cell;
    TALUS_HD void operator()(std::size_t i) const { fluid_cell[grid.index_of(position[i])] = 1; }
};

/// Why a material particle leaves the run: 0 it stays, 1 it is outside the domain [lo, hi] (y
/// not checked in 2D), 2 its density is non-physical (outside 0.1-10 rho0). A NaN is not removed
/// (0): it stops the run through the run loop's check.
struct Escaped {
    Vec3 lo, hi;
    bool planar;
    const Vec3* position;
    const Real* density;
    const std::uint8_t* material;
    const Material* materials;
    TALUS_HD int operator()(std::size_t i) const {
        const Vec3 x = position[i];
        const Real rho = density[i], rho0 = materials[material[i]].density;
        if (!std::isfinite(x.x + x.y + x.z + rho)) return 0;
        const bool out = x.x < lo.x || x.x > hi.x || x.z < lo.z || x.z > hi.z || (!planar && (x.y < lo.y || x.y > hi.y));
        if (out) return 1;
        return rho < Real(0.1) * rho0 || rho > 10 * rho0 ? 2 : 0;
    }
};

/// The start of a step (midpoint predictor-corrector with one evaluation a step): half drift
/// of the positions, and half steps of velocity, density and DP stress by the last rates.
struct Predictor {
    StepView v;
    TALUS_HD void operator()(std::size_t i) const {
        const Real half = Real(0.5) * v.dt;
        v.position[i] += half * v.velocity[i];
        v.wrap(v.position[i]);
        v.mid_velocity[i] = v.velocity[i] + half * v.accel[i];
        if (v.dimension == 2) v.mid_velocity[i].y = 0;
        v.density[i] += half * v.drho[i];
        const Material& m = v.materials[v.material[i]];
        if (m.model == Model::drucker_prager) {
            v.stress[i] = m.dp.return_to_cone(plus(v.stress[i], scaled(v.stress_rate[i], half)));
            v.pressure[i] = -v.stress[i].trace() / 3;
        } else {
            v.pressure[i] = v.eos(v.material[i]).pressure(v.density[i]);
            v.stress[i] = plus(v.stress[i].deviator(), isotropic(-v.pressure[i]));
        }
    }
};

/// Bonet and Lok (1999): L_i = M_i^-1, M_i = sum_j V_j grad W_ij (x_j - x_i)^T, which makes the
/// gradient exact for linear fields. At h = 1.35 dx the plain lattice sum is 1.6-1.7 % short
/// (tests/unit/test_sph_kernels.cpp), and a column at rest would carry that much extra
/// pressure; where the support is truncated (det M < 0.8: the rows at a free surface), L_i = I,
/// which keeps the surface rows as the plain sums have them (a correction there, through a
/// near-singular M, made their pressure jump by up to 70 % of the bottom pressure in the tank).
template <class K>
struct Correction {
    StepView v;
    K kernel;
    TALUS_HD void operator()(std::size_t i) const {
        const Real support2 = v.support * v.support;
        Real m[9] = {};
        const Vec3 xi = v.position[i];
        for (RowCursor rows(v, xi); rows.next();) {
            const Vec3 image = rows.image;
            for (std::int32_t slot = rows.begin; slot < rows.end; ++slot) {
                const auto j = static_cast<std::size_t>(v.cells.items[slot]);
                if (j == i) continue;
                const Vec3 xji = v.position[j] - (xi + image);
                const Real r2 = norm2(xji);
                if (r2 >= support2) continue;
                const Vec3 g = kernel.gradient_over_r(std::sqrt(r2)) * (-1.0 * xji);
                const Real vol = v.mass[j] / v.density[j];
                for (int a = 0; a < 3; ++a)
                    for (int b = 0; b < 3; ++b) m[3 * a + b] += vol * g[a] * xji[b];
            }
        }
        std::array<Real, 9> l{1, 0, 0, 0, 1, 0, 0, 0, 1};
        if (v.dimension == 2) {  // the x-z block
            const Real a = m[0], b = m[2], c = m[6], d = m[8], det = a * d - b * c;
            if (det > 0.8) l = {d / det, 0, -b / det, 0, 1, 0, -c / det, 0, a / det};
        } else {
            const Real det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
            if (det > 0.8)
                l = {(m[4] * m[8] - m[5] * m[7]) / det, (m[2] * m[7] - m[1] * m[8]) / det, (m[1] * m[5] - m[2] * m[4]) / det,
                     (m[5] * m[6] - m[3] * m[8]) / det, (m[0] * m[8] - m[2] * m[6]) / det, (m[2] * m[3] - m[0] * m[5]) / det,
                     (m[3] * m[7] - m[4] * m[6]) / det, (m[1] * m[6] - m[0] * m[7]) / det, (m[0] * m[4] - m[1] * m[3]) / det};
        }
        v.correction[i] = l;
    }
};

/// The boundary particles' stress (Adami et al. 2012 Eq. 27 for a wall at rest, with the full
/// stress): sigma_w = sum_f sigma_f W / sum_f W - I g . sum_f rho_f (x_w - x_f) W / sum_f W, so
/// that the wall pushes back as the material beside it would; a wall in tension pulls nothing
/// (zero stress). Their density is the one that pressure needs. The velocity the velocity
/// gradient sees there: the material's kernel average, mirrored (no-slip) or with its normal
/// part mirrored (free slip: no shear across the wall, no flow into it).
/// With dynamic boundary particles, their density rate instead (continuity, the wall at rest).
/// A boundary particle with no material in the cells around it has nothing to extrapolate.
/// Indexed by boundary particle k.
template <class K>
struct Boundary {
    StepView v;
    K kernel;
    TALUS_HD void operator()(std::size_t k) const {
        const Real support2 = v.support * v.support;
        const std::size_t w = v.fluid + k;
        const Vec3 xw = v.position[w];
        v.boundary_active[k] = v.near_material(xw) ? 1 : 0;
        if (!v.boundary_active[k]) {
            v.drho[w] = 0;
            v.wall_velocity[k] = Vec3{};
            if (!v.dynamic_boundary) {
                v.stress[w] = Sym3{};
                v.pressure[w] = 0;
                v.density[w] = v.rho0;
            }
            return;
        }
        if (v.dynamic_boundary) {
            Real drho = 0;
            for (RowCursor rows(v, xw); rows.next();) {
                const Vec3 image = rows.image;
                for (std::int32_t slot = rows.begin; slot < rows.end; ++slot) {
                    const auto f = static_cast<std::size_t>(v.cells.items[slot]);
                    if (f >= v.fluid) continue;
                    const Vec3 d = xw + image - v.position[f];
                    const Real r2 = norm2(d);
                    if (r2 >= support2) continue;
                    drho -= v.mass[f] * dot(v.mid_velocity[f], kernel.gradient_over_r(std::sqrt(r2)) * d);
                }
            }
            v.drho[w] = drho;
            v.wall_velocity[k] = Vec3{};
            return;
        }
        Real sum_w = 0, sum_g = 0;
        Sym3 sum_s;
        Vec3 sum_v;
        for (RowCursor rows(v, xw); rows.next();) {
            const Vec3 image = rows.image;
            for (std::int32_t slot = rows.begin; slot < rows.end; ++slot) {
                const auto f = static_cast<std::size_t>(v.cells.items[slot]);
                if (f >= v.fluid) continue;
                const Vec3 d = xw + image - v.position[f];
                const Real r2 = norm2(d);
                if (r2 >= support2) continue;
                const Real wk = kernel.value(std::sqrt(r2));
                sum_w += wk;
                sum_s = plus(sum_s, scaled(v.stress[f], wk));
                sum_g += v.density[f] * dot(v.gravity, d) * wk;
                sum_v += wk * v.mid_velocity[f];
            }
        }
        Sym3 s;
        if (sum_w > 0) {
            s = scaled(sum_s, 1 / sum_w);
            const Real extra = sum_g / sum_w;
            s.xx -= extra;
            s.yy -= extra;
            s.zz -= extra;
        }
        Real p = -s.trace() / 3;
        if (!(p > 0)) {
            s = Sym3{};
            p = 0;
        }
        v.stress[w] = s;
        v.pressure[w] = p;
        v.density[w] = EquationOfState{v.rho0, v.wave, v.linear_eos}.density(p);
        const Vec3 vel = sum_w > 0 ? (1 / sum_w) * sum_v : Vec3{}, nw = v.wall_normal[k];
        v.wall_velocity[k] = v.wall_no_slip[k] ? -1.0 * vel : vel - (2 * dot(vel, nw)) * nw;
    }
};

/// Gray et al.'s R / rho^2 of every particle: Drucker-Prager material and the boundary particles
/// that carry its stress (none where a boundary particle is idle).
struct ArtificialStress {
    StepView v;
    TALUS_HD void operator()(std::size_t i) const {
        if (i >= v.fluid && !v.boundary_active[i - v.fluid]) {  // no stress there
            v.artificial_stress_over_rho2[i] = Sym3{};
            return;
        }
        const bool dp = i >= v.fluid || v.materials[v.material[i]].model == Model::drucker_prager;
        v.artificial_stress_over_rho2[i] =
            dp ? scaled(artificial_stress(v.stress[i], v.artificial_epsilon, v.dimension == 2), 1 / (v.density[i] * v.density[i])) : Sym3{};
    }
};

/// Continuity and momentum for material particle i: its density rate, acceleration, the force
/// of each boundary on it, and (for a material with a deviator) its strain rate and spin.
template <class K>
struct Rates {
    StepView v;
    K kernel;
    TALUS_HD void operator()(std::size_t i) const {
        const Real support2 = v.support * v.support;
        const Real h = v.h, c = v.wave, delta = v.delta, alpha = v.alpha;
        const Real eta2 = 0.01 * h * h;
        const Real dx_kernel = kernel.value(v.dx);
        const bool deviatoric = v.deviatoric, artificial = v.artificial;
        Real drho = 0;
        Vec3 acc = v.gravity;
        Vec3 wall[max_boundary_tags];
        Real wall_push = 0;  // the boundary's push along its normals, for the basal friction
        Vec3 wall_normal, wall_total;
        int wall_tag = -1;
        const Real mu_wall = v.materials[v.material[i]].wall_friction;
        Real grad_v[3][3] = {};
        const Vec3 xi = v.position[i], vi = v.mid_velocity[i];
        const Real rhoi = v.density[i], pi = v.pressure[i];
        const Sym3 si = v.stress[i], ri = artificial ? v.artificial_stress_over_rho2[i] : Sym3{};
        const std::uint8_t mi = v.material[i];
        const Real rho0i = v.materials[mi].density;
        const std::array<Real, 9> l = v.gradient_correction ? v.correction[i] : std::array<Real, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1};
        for (RowCursor rows(v, xi); rows.next();) {
            const Vec3 image = rows.image;
            for (std::int32_t slot = rows.begin; slot < rows.end; ++slot) {
                const auto j = static_cast<std::size_t>(v.cells.items[slot]);
                if (j == i) continue;
                const Vec3 xij = xi + image - v.position[j];
                const Real r2 = norm2(xij);
                if (r2 >= support2) continue;
                const Real r = std::sqrt(r2);
                const Vec3 grad = kernel.gradient_over_r(r) * xij;
                const bool boundary = j >= v.fluid;
                const Vec3 vij = boundary ? vi : vi - v.mid_velocity[j];  // boundary particles are at rest
                const Real mj = v.mass[j], rhoj = v.density[j];
                drho += mj * dot(vij, grad);
                // delta-SPH with Fourtakas et al.'s (2019) psi_ij = 2 (rho_ji - rho_ji^H) x_ji / r^2: the
                // density difference less its hydrostatic part rho0 g . x_ji / c^2, so that a column
                // at rest diffuses nothing (Molteni and Colagrossi's psi, without it, moves density up
                // the column: -3 % at the floor, +2 % mid-depth in the tank test). Within one material.
                if (!boundary && v.material[j] == mi) {
                    const Vec3 xji = -1.0 * xij;
                    const Real hydrostatic = rho0i * dot(v.gravity, xji) / (c * c);
                    drho += delta * h * c * (mj / rhoj) * 2 * ((rhoj - rhoi) - hydrostatic) * dot(xji, grad) / r2;
                }
                // Against a free-slip boundary particle only the normal part of the relative
                // velocity is viscous: the tangential part would be a friction the wall must not
                // have (a layer sliding at 1 m/s on a free-slip floor lost 15 % of its speed in
                // 0.3 s to it; tests/unit/test_sph_engine.cpp).
                Real pi_visc = 0;
                Vec3 v_visc = vij;
                if (boundary && !v.wall_no_slip[j - v.fluid]) {
                    const Vec3 nw = v.wall_normal[j - v.fluid];
                    v_visc = dot(vij, nw) * nw;
                }
                const Real vx = dot(v_visc, xij);
                if (vx < 0) {  // Monaghan (1992): approaching pairs only
                    const Real mu = h * vx / (r2 + eta2);
                    pi_visc = -alpha * c * mu / (0.5 * (rhoi + rhoj));
                }
                const Vec3 cgrad{l[0] * grad.x + l[1] * grad.y + l[2] * grad.z, l[3] * grad.x + l[4] * grad.y + l[5] * grad.z,
                                 l[6] * grad.x + l[7] * grad.y + l[8] * grad.z};
                Vec3 a = deviatoric ? (mj / (rhoi * rhoj)) * times(plus(si, v.stress[j]), cgrad) : (-mj * (pi + v.pressure[j]) / (rhoi * rhoj)) * cgrad;
                a -= (mj * pi_visc) * grad;
                if (artificial) {
                    const Real f = kernel.value(r) / dx_kernel, fn = f * f * f * f;
                    static_assert(artificial_stress_exponent == 4);
                    a += (mj * fn) * times(plus(ri, v.artificial_stress_over_rho2[j]), grad);
                }
                acc += a;
                if (boundary) {
                    const std::size_t w = j - v.fluid;
                    wall[v.boundary_tag[w]] += a;
                    if (mu_wall > 0 && v.wall_no_slip[w]) {
                        wall_push += dot(a, v.wall_normal[w]);
                        wall_normal += v.wall_normal[w];
                        wall_total += a;
                        wall_tag = v.boundary_tag[w];
                    }
                }
                if (deviatoric) {
                    const Vec3 vj = boundary ? v.wall_velocity[j - v.fluid] : v.mid_velocity[j];
                    const Vec3 dv = vj - vi;
                    const Real vol = mj / rhoj;
                    for (int p = 0; p < 3; ++p)
                        for (int q = 0; q < 3; ++q) grad_v[p][q] += vol * dv[p] * grad[q];
                }
            }
        }
        // A rough (no-slip) boundary holds a frictional material by Coulomb friction at the
        // material's own angle: it pushes along its normals through the stress, and resists
        // sliding with mu times that push (against the sliding velocity, at most what stops the
        // particle in this step) in place of the stress's tangential share. The stress alone
        // lets a sheet one or two particles thick, which rides above the boundary at about
        // 1.6 dx where the mirrored velocity's shear is weak, slide on (docs/sph.md).
        if (wall_tag >= 0 && norm2(wall_normal) > 0) {
            const Vec3 wn = (1 / norm(wall_normal)) * wall_normal;
            const Vec3 tangential = wall_total - dot(wall_total, wn) * wn;
            acc -= tangential;
            wall[wall_tag] -= tangential;
            const Vec3 vt = vi - dot(vi, wn) * wn;
            const Real speed = norm(vt);
            if (speed > 0 && wall_push > 0) {
                const Real stop = speed / v.dt, limit = mu_wall * wall_push;
                const Vec3 f = (-(stop < limit ? stop : limit) / speed) * vt;  // std::min(limit, stop)
                acc += f;
                wall[wall_tag] += f;
            }
        }
        v.drho[i] = drho;
        v.accel[i] = acc;
        for (int t = 0; t < v.tags; ++t) v.wall_force[i * static_cast<std::size_t>(v.tags) + static_cast<std::size_t>(t)] = v.mass[i] * wall[t];
        if (deviatoric) {
            Real g[3][3];  // grad v L^T (the corrected gradient)
            for (int p = 0; p < 3; ++p)
                for (int q = 0; q < 3; ++q) g[p][q] = grad_v[p][0] * l[3 * q] + grad_v[p][1] * l[3 * q + 1] + grad_v[p][2] * l[3 * q + 2];
            v.strain_rate[i] = {
                g[0][0], g[1][1], g[2][2], Real(0.5) * (g[0][1] + g[1][0]), Real(0.5) * (g[0][2] + g[2][0]), Real(0.5) * (g[1][2] + g[2][1])};
            v.spin[i] = {Real(0.5) * (g[0][1] - g[1][0]), Real(0.5) * (g[0][2] - g[2][0]), Real(0.5) * (g[1][2] - g[2][1])};
        }
    }
};

/// The end of a step: kick, half drift, density from the step's start, and each material's
/// stress for the step's end (DP from the step's start by its strain rate and spin; the fluids
/// from the equation of state and their deviator).
struct Corrector {
    StepView v;
    TALUS_HD void operator()(std::size_t i) const {
        const Real dt = v.dt, half = Real(0.5) * dt;
        v.velocity[i] += dt * v.accel[i];
        if (v.dimension == 2) v.velocity[i].y = 0;
        v.position[i] += half * v.velocity[i];
        v.wrap(v.position[i]);
        v.density[i] = v.start_density[i] + dt * v.drho[i];
        const Material& m = v.materials[v.material[i]];
        if (m.model == Model::drucker_prager) {
            const Sym3& start = v.start_stress[i];
            const Sym3 next = m.dp.update(start, v.strain_rate[i], v.spin[i], dt, v.plastic_strain[i]);
            v.stress_rate[i] = {(next.xx - start.xx) / dt, (next.yy - start.yy) / dt, (next.zz - start.zz) / dt,
                                (next.xy - start.xy) / dt, (next.xz - start.xz) / dt, (next.yz - start.yz) / dt};
            v.stress[i] = next;
            v.pressure[i] = -next.trace() / 3;
            return;
        }
        const Real p = v.eos(v.material[i]).pressure(v.density[i]);
        v.pressure[i] = p;
        Sym3 s = isotropic(-p);
        if (m.model == Model::newtonian) s = plus(s, scaled(v.strain_rate[i].deviator(), 2 * m.viscosity));
        if (m.model == Model::rheological_dp) s = plus(s, m.rdp.deviatoric_stress(v.strain_rate[i], p));
        v.stress[i] = s;
    }
};

/// DBC: a boundary particle's density by continuity from the step's start over `dt`, never
/// below the reference (a wall that the material leaves does not pull it back, as
/// DualSPHysics'), and its pressure from it. Indexed by boundary particle k.
struct BoundaryDensity {
    StepView v;
    Real dt;
    TALUS_HD void operator()(std::size_t k) const {
        const std::size_t w = v.fluid + k;
        const Real rho = v.start_density[w] + dt * v.drho[w];
        v.density[w] = rho > v.rho0 ? rho : v.rho0;
        v.pressure[w] = EquationOfState{v.rho0, v.wave, v.linear_eos}.pressure(v.density[w]);
        v.stress[w] = isotropic(-v.pressure[w]);
    }
};

}  // namespace talus::sph
