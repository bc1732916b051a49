#include "talus/sph/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "talus/backend/backend.hpp"

namespace talus::sph {

void Solver::add_fluid(const Vec3& x, Real p) {
    if (m_adding_boundary) throw std::logic_error("sph::Solver: add the fluid particles before the boundary ones");
    const TaitEquation eos{settings.rho0, settings.c0, 7};
    const Real rho = eos.density(p);
    const Real volume = settings.dimension == 2 ? settings.dx * settings.dx : settings.dx * settings.dx * settings.dx;
    position.push_back(x);
    velocity.push_back({});
    density.push_back(rho);
    // The mass that density has in a lattice cell: a compressed column on the lattice is then
    // already at its own density and does not settle (rho0 x volume would sink by p / (rho c0^2)).
    mass.push_back(rho * volume);
    pressure.push_back(p);
    ++m_fluid;
}

void Solver::add_boundary(const Vec3& x) {
    m_adding_boundary = true;
    const Real volume = settings.dimension == 2 ? settings.dx * settings.dx : settings.dx * settings.dx * settings.dx;
    position.push_back(x);
    velocity.push_back({});
    density.push_back(settings.rho0);
    mass.push_back(settings.rho0 * volume);
    pressure.push_back(0);
}

void Solver::initialize() {
    m_eos = TaitEquation{settings.rho0, settings.c0, 7};
    m_kernel = WendlandC2{settings.h(), settings.dimension};
    m_dt = settings.cfl * settings.h() / settings.c0;
    m_drho.assign(position.size(), 0);
    m_accel.assign(position.size(), Vec3{});
    neighbours();
    boundary_pressure();
    rates();
}

void Solver::neighbours() {
    Vec3 lo{std::numeric_limits<Real>::max(), std::numeric_limits<Real>::max(), std::numeric_limits<Real>::max()}, hi = -1.0 * lo;
    for (const Vec3& x : position)
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], x[a]);
            hi[a] = std::max(hi[a], x[a]);
        }
    m_cells.set_grid(geometry::grid_for_points(lo, hi, m_kernel.support(), position.size(), settings.dimension));
    const geometry::CellGrid grid = m_cells.grid();
    m_cells.file(backend::Host{settings.threads}, position.size(), [&](std::size_t i) { return grid.index_of(position[i]); });
}

void Solver::boundary_pressure() {
    // Adami et al. (2012) Eq. 27 for a wall at rest: p_w = (sum_f p_f W + g . sum_f rho_f (x_w - x_f) W) / sum_f W,
    // and the density that pressure needs, so that the wall pushes back as the fluid beside it would.
    const geometry::CellView cells = m_cells.view();
    const std::size_t n = position.size();
    backend::for_each(backend::Host{settings.threads}, n - m_fluid, [&](std::size_t k) {
        const std::size_t w = m_fluid + k;
        Real sum_w = 0, sum_p = 0;
        Real sum_g = 0;
        cells.for_each_around(cells.grid.coordinates(position[w]), [&](std::int32_t jj) {
            const auto f = static_cast<std::size_t>(jj);
            if (f >= m_fluid) return;
            const Vec3 d = position[w] - position[f];
            const Real r = norm(d);
            if (r >= m_kernel.support()) return;
            const Real wk = m_kernel.value(r);
            sum_w += wk;
            sum_p += pressure[f] * wk;
            sum_g += density[f] * dot(settings.gravity, d) * wk;
        });
        const Real p = sum_w > 0 ? (sum_p + sum_g) / sum_w : 0;
        pressure[w] = std::max<Real>(p, 0);  // a wall does not pull the fluid
        density[w] = m_eos.density(pressure[w]);
    });
}

void Solver::corrections() {
    // Bonet and Lok (1999): L_i = M_i^-1, M_i = sum_j V_j grad W_ij (x_j - x_i)^T, which makes the
    // gradient exact for linear fields. At h = 1.35 dx the plain lattice sum is 1.6-1.7 % short
    // (tests/unit/test_sph_kernels.cpp), and a column at rest would carry that much extra
    // pressure; where the support is truncated (det M < 0.8: the rows at a free surface), L_i = I, which
    // keeps the surface rows as the plain sums have them (a correction there, through a near-
    // singular M, made their pressure jump by up to 70 % of the bottom pressure in the tank).
    const geometry::CellView cells = m_cells.view();
    const bool planar = settings.dimension == 2;
    m_correction.resize(m_fluid);
    backend::for_each(backend::Host{settings.threads}, m_fluid, [&](std::size_t i) {
        std::array<Real, 9> m{};
        const Vec3 xi = position[i];
        cells.for_each_around(cells.grid.coordinates(xi), [&](std::int32_t jj) {
            const auto j = static_cast<std::size_t>(jj);
            if (j == i) return;
            const Vec3 xji = position[j] - xi;
            const Real r = norm(xji);
            if (r >= m_kernel.support()) return;
            const Vec3 g = m_kernel.gradient_over_r(r) * (-1.0 * xji);
            const Real v = mass[j] / density[j];
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) m[static_cast<std::size_t>(3 * a + b)] += v * g[a] * xji[b];
        });
        std::array<Real, 9> l{1, 0, 0, 0, 1, 0, 0, 0, 1};
        if (planar) {  // the x-z block
            const Real a = m[0], b = m[2], c = m[6], d = m[8], det = a * d - b * c;
            if (det > 0.8) l = {d / det, 0, -b / det, 0, 1, 0, -c / det, 0, a / det};
        } else {
            const Real det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
            if (det > 0.8)
                l = {(m[4] * m[8] - m[5] * m[7]) / det, (m[2] * m[7] - m[1] * m[8]) / det, (m[1] * m[5] - m[2] * m[4]) / det,
                     (m[5] * m[6] - m[3] * m[8]) / det, (m[0] * m[8] - m[2] * m[6]) / det, (m[2] * m[3] - m[0] * m[5]) / det,
                     (m[3] * m[7] - m[4] * m[6]) / det, (m[1] * m[6] - m[0] * m[7]) / det, (m[0] * m[4] - m[1] * m[3]) / det};
        }
        m_correction[i] = l;
    });
}

void Solver::rates() {
    if (settings.gradient_correction) corrections();
    const geometry::CellView cells = m_cells.view();
    const Real h = settings.h(), c0 = settings.c0, delta = settings.delta, alpha = settings.alpha;
    const Real eta2 = 0.01 * h * h;
    backend::for_each(backend::Host{settings.threads}, m_fluid, [&](std::size_t i) {
        Real drho = 0;
        Vec3 acc = settings.gravity;
        const Vec3 xi = position[i], vi = velocity[i];
        const Real rhoi = density[i], pi = pressure[i];
        cells.for_each_around(cells.grid.coordinates(xi), [&](std::int32_t jj) {
            const auto j = static_cast<std::size_t>(jj);
            if (j == i) return;
            const Vec3 xij = xi - position[j];
            const Real r2 = norm2(xij);
            if (r2 >= m_kernel.support() * m_kernel.support()) return;
            const Vec3 grad = m_kernel.gradient_over_r(std::sqrt(r2)) * xij;
            const Vec3 vij = vi - velocity[j];
            const Real mj = mass[j], rhoj = density[j];
            drho += mj * dot(vij, grad);
            // delta-SPH with Fourtakas et al.'s (2019) psi_ij = 2 (rho_ji - rho_ji^H) x_ji / r^2: the
            // density difference less its hydrostatic part rho0 g . x_ji / c0^2, so that a column
            // at rest diffuses nothing (Molteni and Colagrossi's psi, without it, moves density up
            // the column: -3 % at the floor, +2 % mid-depth in the tank test).
            if (j < m_fluid) {
                const Vec3 xji = -1.0 * xij;
                const Real hydrostatic = settings.rho0 * dot(settings.gravity, xji) / (c0 * c0);
                drho += delta * h * c0 * (mj / rhoj) * 2 * ((rhoj - rhoi) - hydrostatic) * dot(xji, grad) / r2;
            }
            Real pi_visc = 0;
            const Real vx = dot(vij, xij);
            if (vx < 0) {  // Monaghan (1992): approaching pairs only
                const Real mu = h * vx / (r2 + eta2);
                pi_visc = -alpha * c0 * mu / (0.5 * (rhoi + rhoj));
            }
            Vec3 pgrad = grad;
            if (settings.gradient_correction) {
                const auto& l = m_correction[i];
                pgrad = Vec3{l[0] * grad.x + l[1] * grad.y + l[2] * grad.z, l[3] * grad.x + l[4] * grad.y + l[5] * grad.z,
                             l[6] * grad.x + l[7] * grad.y + l[8] * grad.z};
            }
            acc -= (mj * (pi + pressure[j]) / (rhoi * rhoj)) * pgrad + (mj * pi_visc) * grad;
        });
        m_drho[i] = drho;
        m_accel[i] = acc;
    });
}

void Solver::step() {
    // Symplectic position Verlet: half drift (and half density), rates there, kick, half drift.
    const Real dt = m_dt, half = 0.5 * dt;
    const bool planar = settings.dimension == 2;
    m_start_density.assign(density.begin(), density.begin() + static_cast<std::ptrdiff_t>(m_fluid));  // kept: no allocation a step
    backend::for_each(backend::Host{settings.threads}, m_fluid, [&](std::size_t i) {
        position[i] += half * velocity[i];
        density[i] += half * m_drho[i];
        pressure[i] = m_eos.pressure(density[i]);
    });
    neighbours();
    boundary_pressure();
    rates();
    backend::for_each(backend::Host{settings.threads}, m_fluid, [&](std::size_t i) {
        velocity[i] += dt * m_accel[i];
        if (planar) velocity[i].y = 0;
        position[i] += half * velocity[i];
        density[i] = m_start_density[i] + dt * m_drho[i];
        pressure[i] = m_eos.pressure(density[i]);
    });
    m_time += dt;
}

}  // namespace talus::sph
