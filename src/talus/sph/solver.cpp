#include "talus/sph/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "talus/backend/backend.hpp"
#include "talus/core/binary_io.hpp"
#include "talus/sph/artificial_stress.hpp"

namespace talus::sph {

namespace {

Sym3 isotropic(Real s) { return {s, s, s, 0, 0, 0}; }

TALUS_HD inline Vec3 times(const Sym3& s, const Vec3& g) {
    return {s.xx * g.x + s.xy * g.y + s.xz * g.z, s.xy * g.x + s.yy * g.y + s.yz * g.z, s.xz * g.x + s.yz * g.y + s.zz * g.z};
}

TALUS_HD inline Sym3 plus(const Sym3& a, const Sym3& b) { return {a.xx + b.xx, a.yy + b.yy, a.zz + b.zz, a.xy + b.xy, a.xz + b.xz, a.yz + b.yz}; }

TALUS_HD inline Sym3 scaled(const Sym3& a, Real k) { return {k * a.xx, k * a.yy, k * a.zz, k * a.xy, k * a.xz, k * a.yz}; }

// Artificial stress exponent n in f_ij^n (Gray et al. 2001).
constexpr Real artificial_stress_exponent = 4;

}  // namespace

void Solver::add_fluid(const Vec3& x, Real p) { add_particle(x, 0, isotropic(-p)); }

void Solver::add_particle(const Vec3& x, std::uint8_t mat, const Sym3& sigma) {
    if (m_adding_boundary) throw std::logic_error("sph::Solver: add the material particles before the boundary ones");
    if (mat >= settings.materials.size()) throw std::logic_error("sph::Solver: no such material");
    const Material& m = settings.materials[mat];
    const Real volume = settings.dimension == 2 ? settings.dx * settings.dx : settings.dx * settings.dx * settings.dx;
    const Real p = -sigma.trace() / 3;
    // A fluid gets the density its pressure needs and the mass that density has in a lattice
    // cell: a compressed column on the lattice is then already at its own density and does not
    // settle (rho0 x volume would sink by p / (rho c0^2)). A DP particle's stress does not come
    // from its density: rho0.
    const Real rho = m.has_eos() ? eos(mat).density(p) : m.density;
    position.push_back(x);
    velocity.push_back({});
    density.push_back(rho);
    mass.push_back(rho * volume);
    pressure.push_back(p);
    stress.push_back(m.has_eos() ? isotropic(-p) : sigma);
    plastic_strain.push_back(0);
    material.push_back(mat);
    ++m_fluid;
}

void Solver::add_boundary(const Vec3& x, const Vec3& normal, std::uint8_t tag, int slip) {
    if (tag >= max_boundary_tags) throw std::logic_error("sph::Solver: too many boundaries");
    const bool no_slip = slip < 0 ? settings.no_slip : slip == 1;
    m_wall_no_slip.push_back(no_slip ? 1 : 0);
    boundary_tag.push_back(tag);
    m_tags = std::max(m_tags, tag + 1);
    if (!no_slip && !(norm2(normal) > 0)) throw std::logic_error("sph::Solver: a free-slip boundary particle needs its wall's normal");
    m_adding_boundary = true;
    m_wall_normal.push_back(norm2(normal) > 0 ? (1 / norm(normal)) * normal : normal);
    const Real volume = settings.dimension == 2 ? settings.dx * settings.dx : settings.dx * settings.dx * settings.dx;
    position.push_back(x);
    velocity.push_back({});
    density.push_back(settings.rho0);
    mass.push_back(settings.rho0 * volume);
    pressure.push_back(0);
    stress.push_back({});
    plastic_strain.push_back(0);
    material.push_back(0);
}

void Solver::initialize() {
    const Real h = settings.h();
    m_support = 2 * h;
    if (settings.periodic_length > 0 && settings.periodic_length < 3 * m_support)
        throw std::logic_error("sph::Solver: the periodic length must be at least three kernel supports");
    m_wave = 0;
    m_plastic = m_deviatoric = m_artificial_stress = false;
    for (const Material& m : settings.materials) {
        m_plastic = m_plastic || m.model == Model::drucker_prager;
        m_deviatoric = m_deviatoric || m.model != Model::inviscid;
        m_artificial_stress = m_artificial_stress || (m.model == Model::drucker_prager && settings.artificial_stress > 0);
        if (m.has_eos())
            m_wave = std::max(m_wave, settings.c0);
        else
            m_wave = std::max(m_wave, std::sqrt((m.dp.bulk_modulus + Real(4) / 3 * m.dp.shear_modulus) / m.density));
    }
    m_dt = settings.cfl * h / m_wave;
    // The viscous bound dt <= h^2 / (8 nu) (Morris et al. 1997). A rheological DP fluid's
    // viscosity is capped at the largest the acoustic step resolves unless given: near rest its
    // apparent viscosity tends to (c + p tan phi) m, which would otherwise set the step.
    for (Material& m : settings.materials) {
        if (m.model == Model::newtonian && m.viscosity > 0) m_dt = std::min(m_dt, Real(0.125) * h * h * m.density / m.viscosity);
        if (m.model == Model::rheological_dp) {
            if (m.rdp.max_viscosity <= 0) m.rdp.max_viscosity = Real(0.125) * h * h * m.density / m_dt;
            m_dt = std::min(m_dt, Real(0.125) * h * h * m.density / m.rdp.max_viscosity);
        }
    }
    const std::size_t n = position.size();
    m_drho.assign(n, 0);
    m_accel.assign(m_fluid, Vec3{});
    m_mid_velocity.assign(velocity.begin(), velocity.begin() + static_cast<std::ptrdiff_t>(m_fluid));
    m_wall_force.assign(m_fluid * static_cast<std::size_t>(m_tags), Vec3{});
    m_wall_velocity.assign(n - m_fluid, Vec3{});
    m_boundary_active.assign(n - m_fluid, 0);
    m_stress_rate.assign(m_fluid, Sym3{});
    size_rate_arrays();
    neighbours();
    if (settings.cubic_spline)
        evaluate(CubicSpline{h, settings.dimension});
    else
        evaluate(WendlandC2{h, settings.dimension});
}

void Solver::size_rate_arrays() {
    // Only what the materials use: an inviscid fluid has no deviator and no artificial stress
    // (120 bytes a particle saved).
    m_strain_rate.assign(m_deviatoric ? m_fluid : 0, Sym3{});
    m_spin.assign(m_deviatoric ? m_fluid : 0, Spin{});
    m_artificial.assign(m_artificial_stress ? position.size() : 0, Sym3{});
}

void Solver::neighbours() {
    // The cells cover the material and a support around it: a boundary particle beyond that
    // cannot be a neighbour of anything and is left out of the cells (a terrain's boundary is
    // mostly such particles, and a grid over all of it would be mostly empty cells). With a
    // periodic x the images need the whole scene.
    const bool all = m_fluid == 0 || settings.periodic_length > 0;
    const std::size_t boxed = all ? position.size() : m_fluid;
    Vec3 lo{std::numeric_limits<Real>::max(), std::numeric_limits<Real>::max(), std::numeric_limits<Real>::max()}, hi = -1.0 * lo;
    for (std::size_t i = 0; i < boxed; ++i)
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], position[i][a]);
            hi[a] = std::max(hi[a], position[i][a]);
        }
    if (!all) {
        const Vec3 margin{m_support, m_support, m_support};
        lo -= margin;
        hi += margin;
    }
    m_cells_lo = lo;
    m_cells_hi = hi;
    m_cells.set_grid(geometry::grid_for_points(lo, hi, m_support / cell_reach, position.size(), settings.dimension));
    const geometry::CellGrid grid = m_cells.grid();
    const std::size_t unfiled = grid.cell_count();
    m_cells.file(backend::Host{settings.threads}, position.size(),
                 [&](std::size_t i) { return in_cells(position[i]) ? grid.index_of(position[i]) : unfiled; });
    m_fluid_cell.assign(grid.cell_count(), 0);
    for (std::size_t i = 0; i < m_fluid; ++i) m_fluid_cell[grid.index_of(position[i])] = 1;
}

bool Solver::near_material(const Vec3& x) const {
    if (settings.periodic_length > 0) return true;  // the images' cells are elsewhere
    if (!in_cells(x)) return false;
    const geometry::CellGrid& grid = m_cells.grid();
    const std::array<int, 3> c = grid.coordinates(x);
    const int r = cell_reach;
    for (int k = std::max(0, c[2] - r); k <= std::min(grid.cells_along(2) - 1, c[2] + r); ++k)
        for (int j = std::max(0, c[1] - r); j <= std::min(grid.cells_along(1) - 1, c[1] + r); ++j)
            for (int i = std::max(0, c[0] - r); i <= std::min(grid.cells_along(0) - 1, c[0] + r); ++i)
                if (m_fluid_cell[grid.index(i, j, k)]) return true;
    return false;
}

template <class K>
void Solver::evaluate(const K& kernel) {
    const geometry::CellView cells = m_cells.view();
    const std::size_t n = position.size();
    const Real support2 = m_support * m_support;
    const bool planar = settings.dimension == 2;
    const backend::Host host{settings.threads};
    const bool deviatoric = m_deviatoric, artificial = m_artificial_stress;

    if (settings.gradient_correction) {
        // Bonet and Lok (1999): L_i = M_i^-1, M_i = sum_j V_j grad W_ij (x_j - x_i)^T, which makes the
        // gradient exact for linear fields. At h = 1.35 dx the plain lattice sum is 1.6-1.7 % short
        // (tests/unit/test_sph_kernels.cpp), and a column at rest would carry that much extra
        // pressure; where the support is truncated (det M < 0.8: the rows at a free surface), L_i = I,
        // which keeps the surface rows as the plain sums have them (a correction there, through a
        // near-singular M, made their pressure jump by up to 70 % of the bottom pressure in the tank).
        m_correction.resize(m_fluid);
        backend::for_each(host, m_fluid, [&](std::size_t i) {
            std::array<Real, 9> m{};
            const Vec3 xi = position[i];
            Rows rows;
            rows_near(cells, xi, rows);
            for (int row = 0; row < rows.count; ++row) {
                const Vec3 image = rows.image[row];
                for (std::int32_t slot = rows.begin[row]; slot < rows.end[row]; ++slot) {
                    const auto j = static_cast<std::size_t>(cells.items[slot]);
                    if (j == i) continue;
                    const Vec3 xji = position[j] - (xi + image);
                    const Real r2 = norm2(xji);
                    if (r2 >= support2) continue;
                    const Vec3 g = kernel.gradient_over_r(std::sqrt(r2)) * (-1.0 * xji);
                    const Real v = mass[j] / density[j];
                    for (int a = 0; a < 3; ++a)
                        for (int b = 0; b < 3; ++b) m[static_cast<std::size_t>(3 * a + b)] += v * g[a] * xji[b];
                }
            }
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

    // The boundary particles' stress (Adami et al. 2012 Eq. 27 for a wall at rest, with the full
    // stress): sigma_w = sum_f sigma_f W / sum_f W - I g . sum_f rho_f (x_w - x_f) W / sum_f W, so
    // that the wall pushes back as the material beside it would; a wall in tension pulls nothing
    // (zero stress). Their density is the one that pressure needs. The velocity the velocity
    // gradient sees there: the material's kernel average, mirrored (no-slip) or with its normal
    // part mirrored (free slip: no shear across the wall, no flow into it).
    // With dynamic boundary particles, their density rate instead (continuity, the wall at rest).
    // A boundary particle with no material in the cells around it has nothing to extrapolate.
    const EquationOfState wall_eos{settings.rho0, m_wave, settings.linear_eos};
    backend::for_each(host, n - m_fluid, [&](std::size_t k) {
        const std::size_t w = m_fluid + k;
        m_boundary_active[k] = near_material(position[w]) ? 1 : 0;
        if (!m_boundary_active[k]) {
            m_drho[w] = 0;
            m_wall_velocity[k] = Vec3{};
            if (!settings.dynamic_boundary) {
                stress[w] = Sym3{};
                pressure[w] = 0;
                density[w] = settings.rho0;
            }
            return;
        }
        if (settings.dynamic_boundary) {
            Real drho = 0;
            Rows rows;
            rows_near(cells, position[w], rows);
            for (int row = 0; row < rows.count; ++row) {
                const Vec3 image = rows.image[row];
                for (std::int32_t slot = rows.begin[row]; slot < rows.end[row]; ++slot) {
                    const auto f = static_cast<std::size_t>(cells.items[slot]);
                    if (f >= m_fluid) continue;
                    const Vec3 d = position[w] + image - position[f];
                    const Real r2 = norm2(d);
                    if (r2 >= support2) continue;
                    drho -= mass[f] * dot(m_mid_velocity[f], kernel.gradient_over_r(std::sqrt(r2)) * d);
                }
            }
            m_drho[w] = drho;
            m_wall_velocity[k] = Vec3{};
            return;
        }
        Real sum_w = 0, sum_g = 0;
        Sym3 sum_s;
        Vec3 sum_v;
        Rows rows;
        rows_near(cells, position[w], rows);
        for (int row = 0; row < rows.count; ++row) {
            const Vec3 image = rows.image[row];
            for (std::int32_t slot = rows.begin[row]; slot < rows.end[row]; ++slot) {
                const auto f = static_cast<std::size_t>(cells.items[slot]);
                if (f >= m_fluid) continue;
                const Vec3 d = position[w] + image - position[f];
                const Real r2 = norm2(d);
                if (r2 >= support2) continue;
                const Real wk = kernel.value(std::sqrt(r2));
                sum_w += wk;
                sum_s = plus(sum_s, scaled(stress[f], wk));
                sum_g += density[f] * dot(settings.gravity, d) * wk;
                sum_v += wk * m_mid_velocity[f];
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
        stress[w] = s;
        pressure[w] = p;
        density[w] = wall_eos.density(p);
        const Vec3 v = sum_w > 0 ? (1 / sum_w) * sum_v : Vec3{}, nw = m_wall_normal[k];
        m_wall_velocity[k] = m_wall_no_slip[k] ? -1.0 * v : v - (2 * dot(v, nw)) * nw;
    });

    const Real dx_kernel = kernel.value(settings.dx);
    if (artificial)
        backend::for_each(host, n, [&](std::size_t i) {
            if (i >= m_fluid && !m_boundary_active[i - m_fluid]) {  // no stress there
                m_artificial[i] = Sym3{};
                return;
            }
            const bool dp = i >= m_fluid || settings.materials[material[i]].model == Model::drucker_prager;
            m_artificial[i] = dp ? scaled(artificial_stress(stress[i], settings.artificial_stress, planar), 1 / (density[i] * density[i])) : Sym3{};
        });

    const Real h = settings.h(), c = m_wave, delta = settings.delta, alpha = settings.alpha;
    const Real eta2 = 0.01 * h * h;
    const bool correct = settings.gradient_correction;
    backend::for_each(host, m_fluid, [&](std::size_t i) {
        Real drho = 0;
        Vec3 acc = settings.gravity;
        Vec3 wall[max_boundary_tags];
        Real wall_push = 0;  // the boundary's push along its normals, for the basal friction
        Vec3 wall_normal, wall_total;
        int wall_tag = -1;
        const Real mu_wall = settings.materials[material[i]].wall_friction;
        Real grad_v[3][3] = {};
        const Vec3 xi = position[i], vi = m_mid_velocity[i];
        const Real rhoi = density[i], pi = pressure[i];
        const Sym3 si = stress[i], ri = artificial ? m_artificial[i] : Sym3{};
        const std::uint8_t mi = material[i];
        const Real rho0i = settings.materials[mi].density;
        const std::array<Real, 9> l = correct ? m_correction[i] : std::array<Real, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1};
        // A plain loop over the rows of cells around xi (not a callback): the sums below then
        // stay in registers; through a lambda GCC kept them in memory, and the loop was bound
        // by their store-to-load latency.
        Rows rows;
        rows_near(cells, xi, rows);
        for (int row = 0; row < rows.count; ++row) {
            const Vec3 image = rows.image[row];
            for (std::int32_t slot = rows.begin[row]; slot < rows.end[row]; ++slot) {
                const auto j = static_cast<std::size_t>(cells.items[slot]);
                if (j == i) continue;
                const Vec3 xij = xi + image - position[j];
                const Real r2 = norm2(xij);
                if (r2 >= support2) continue;
                const Real r = std::sqrt(r2);
                const Vec3 grad = kernel.gradient_over_r(r) * xij;
                const bool boundary = j >= m_fluid;
                const Vec3 vij = boundary ? vi : vi - m_mid_velocity[j];  // boundary particles are at rest
                const Real mj = mass[j], rhoj = density[j];
                drho += mj * dot(vij, grad);
                // delta-SPH with Fourtakas et al.'s (2019) psi_ij = 2 (rho_ji - rho_ji^H) x_ji / r^2: the
                // density difference less its hydrostatic part rho0 g . x_ji / c^2, so that a column
                // at rest diffuses nothing (Molteni and Colagrossi's psi, without it, moves density up
                // the column: -3 % at the floor, +2 % mid-depth in the tank test). Within one material.
                if (!boundary && material[j] == mi) {
                    const Vec3 xji = -1.0 * xij;
                    const Real hydrostatic = rho0i * dot(settings.gravity, xji) / (c * c);
                    drho += delta * h * c * (mj / rhoj) * 2 * ((rhoj - rhoi) - hydrostatic) * dot(xji, grad) / r2;
                }
                // Against a free-slip boundary particle only the normal part of the relative
                // velocity is viscous: the tangential part would be a friction the wall must not
                // have (a layer sliding at 1 m/s on a free-slip floor lost 15 % of its speed in
                // 0.3 s to it; tests/unit/test_sph_engine.cpp).
                Real pi_visc = 0;
                Vec3 v_visc = vij;
                if (boundary && !m_wall_no_slip[j - m_fluid]) {
                    const Vec3 nw = m_wall_normal[j - m_fluid];
                    v_visc = dot(vij, nw) * nw;
                }
                const Real vx = dot(v_visc, xij);
                if (vx < 0) {  // Monaghan (1992): approaching pairs only
                    const Real mu = h * vx / (r2 + eta2);
                    pi_visc = -alpha * c * mu / (0.5 * (rhoi + rhoj));
                }
                const Vec3 cgrad{l[0] * grad.x + l[1] * grad.y + l[2] * grad.z, l[3] * grad.x + l[4] * grad.y + l[5] * grad.z,
                                 l[6] * grad.x + l[7] * grad.y + l[8] * grad.z};
                Vec3 a = deviatoric ? (mj / (rhoi * rhoj)) * times(plus(si, stress[j]), cgrad) : (-mj * (pi + pressure[j]) / (rhoi * rhoj)) * cgrad;
                a -= (mj * pi_visc) * grad;
                if (artificial) {
                    const Real f = kernel.value(r) / dx_kernel, fn = f * f * f * f;
                    static_assert(artificial_stress_exponent == 4);
                    a += (mj * fn) * times(plus(ri, m_artificial[j]), grad);
                }
                acc += a;
                if (boundary) {
                    const std::size_t w = j - m_fluid;
                    wall[boundary_tag[w]] += a;
                    if (mu_wall > 0 && m_wall_no_slip[w]) {
                        wall_push += dot(a, m_wall_normal[w]);
                        wall_normal += m_wall_normal[w];
                        wall_total += a;
                        wall_tag = boundary_tag[w];
                    }
                }
                if (deviatoric) {
                    const Vec3 vj = boundary ? m_wall_velocity[j - m_fluid] : m_mid_velocity[j];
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
                const Vec3 f = (-std::min(mu_wall * wall_push, speed / m_dt) / speed) * vt;
                acc += f;
                wall[wall_tag] += f;
            }
        }
        m_drho[i] = drho;
        m_accel[i] = acc;
        for (int t = 0; t < m_tags; ++t) m_wall_force[i * static_cast<std::size_t>(m_tags) + static_cast<std::size_t>(t)] = mass[i] * wall[t];
        if (deviatoric) {
            Real g[3][3];  // grad v L^T (the corrected gradient)
            for (int p = 0; p < 3; ++p)
                for (int q = 0; q < 3; ++q)
                    g[p][q] = grad_v[p][0] * l[static_cast<std::size_t>(3 * q)] + grad_v[p][1] * l[static_cast<std::size_t>(3 * q + 1)] +
                              grad_v[p][2] * l[static_cast<std::size_t>(3 * q + 2)];
            m_strain_rate[i] = {
                g[0][0], g[1][1], g[2][2], Real(0.5) * (g[0][1] + g[1][0]), Real(0.5) * (g[0][2] + g[2][0]), Real(0.5) * (g[1][2] + g[2][1])};
            m_spin[i] = {Real(0.5) * (g[0][1] - g[1][0]), Real(0.5) * (g[0][2] - g[2][0]), Real(0.5) * (g[1][2] - g[2][1])};
        }
    });
}

void Solver::update_stress(std::size_t i, Real dt) {
    const Material& m = settings.materials[material[i]];
    if (m.model == Model::drucker_prager) {
        const Sym3 next = m.dp.update(m_start_stress[i], m_strain_rate[i], m_spin[i], dt, plastic_strain[i]);
        const Sym3& start = m_start_stress[i];
        m_stress_rate[i] = {(next.xx - start.xx) / dt, (next.yy - start.yy) / dt, (next.zz - start.zz) / dt,
                            (next.xy - start.xy) / dt, (next.xz - start.xz) / dt, (next.yz - start.yz) / dt};
        stress[i] = next;
        pressure[i] = -next.trace() / 3;
        return;
    }
    const Real p = eos(material[i]).pressure(density[i]);
    pressure[i] = p;
    Sym3 s = isotropic(-p);
    if (m.model == Model::newtonian) s = plus(s, scaled(m_strain_rate[i].deviator(), 2 * m.viscosity));
    if (m.model == Model::rheological_dp) s = plus(s, m.rdp.deviatoric_stress(m_strain_rate[i], p));
    stress[i] = s;
}

void Solver::step() {
    // Midpoint predictor-corrector with one evaluation a step: half drift of the positions, and
    // half steps of velocity, density and DP stress by the last rates; the rates there (the
    // velocity gradient from the mid-step velocity: from v_n, the stress-velocity coupling of an
    // elastic solid is forward Euler, which amplifies its waves); kick, half drift; then each
    // material's stress for the step's end.
    const Real dt = m_dt, half = 0.5 * dt;
    const bool planar = settings.dimension == 2;
    const backend::Host host{settings.threads};
    const bool dbc = settings.dynamic_boundary;
    const std::size_t evolving = dbc ? position.size() : m_fluid;                                      // particles whose density follows continuity
    m_start_density.assign(density.begin(), density.begin() + static_cast<std::ptrdiff_t>(evolving));  // kept: no allocation a step
    if (dbc) boundary_density(half);
    if (m_plastic)  // only Drucker-Prager integrates its stress from the step's start
        m_start_stress.assign(stress.begin(), stress.begin() + static_cast<std::ptrdiff_t>(m_fluid));
    backend::for_each(host, m_fluid, [&](std::size_t i) {
        position[i] += half * velocity[i];
        wrap(position[i]);
        m_mid_velocity[i] = velocity[i] + half * m_accel[i];
        if (planar) m_mid_velocity[i].y = 0;
        density[i] += half * m_drho[i];
        const Material& m = settings.materials[material[i]];
        if (m.model == Model::drucker_prager) {
            stress[i] = m.dp.return_to_cone(plus(stress[i], scaled(m_stress_rate[i], half)));
            pressure[i] = -stress[i].trace() / 3;
        } else {
            pressure[i] = eos(material[i]).pressure(density[i]);
            stress[i] = plus(stress[i].deviator(), isotropic(-pressure[i]));
        }
    });
    neighbours();
    if (settings.cubic_spline)
        evaluate(CubicSpline{settings.h(), settings.dimension});
    else
        evaluate(WendlandC2{settings.h(), settings.dimension});
    backend::for_each(host, m_fluid, [&](std::size_t i) {
        velocity[i] += dt * m_accel[i];
        if (planar) velocity[i].y = 0;
        position[i] += half * velocity[i];
        wrap(position[i]);
        density[i] = m_start_density[i] + dt * m_drho[i];
        update_stress(i, dt);
    });
    if (dbc) boundary_density(dt);
    m_time += dt;
    ++m_steps;
}

void Solver::boundary_density(Real dt) {
    // DBC: density by continuity from the step's start, never below the reference (a wall that
    // the material leaves does not pull it back, as DualSPHysics'), pressure from it.
    const EquationOfState wall_eos{settings.rho0, m_wave, settings.linear_eos};
    backend::for_each(backend::Host{settings.threads}, position.size() - m_fluid, [&](std::size_t k) {
        const std::size_t w = m_fluid + k;
        density[w] = std::max(settings.rho0, m_start_density[w] + dt * m_drho[w]);
        pressure[w] = wall_eos.pressure(density[w]);
        stress[w] = isotropic(-pressure[w]);
    });
}

Vec3 Solver::wall_force(int tag) const {
    const std::size_t tags = static_cast<std::size_t>(m_tags);
    if (tag >= m_tags) return {};
    return backend::reduce(
        backend::Host{settings.threads}, m_fluid, Vec3{}, [&](std::size_t i) { return m_wall_force[i * tags + static_cast<std::size_t>(tag)]; },
        [](const Vec3& a, const Vec3& b) { return a + b; });
}

namespace {

constexpr char state_magic[8] = {'t', 'a', 'l', 'u', 's', 'S', 'P', 'A'};

}  // namespace

void Solver::remove(const std::vector<std::uint8_t>& keep) {
    if (keep.size() != m_fluid) throw std::logic_error("sph::Solver::remove: one flag per material particle");
    // The arrays of every particle hold the boundary ones after the material: those stay.
    std::vector<std::uint8_t> all(keep);
    all.resize(position.size(), 1);
    keep_where(position, all);
    keep_where(velocity, all);
    keep_where(density, all);
    keep_where(mass, all);
    keep_where(pressure, all);
    keep_where(stress, all);
    keep_where(plastic_strain, all);
    keep_where(material, all);
    keep_where(m_drho, all);
    keep_where(m_artificial, all);
    keep_where(m_accel, keep);
    keep_where(m_mid_velocity, keep);
    keep_where(m_strain_rate, keep);
    keep_where(m_stress_rate, keep);
    keep_where(m_spin, keep);
    keep_where(m_wall_force, keep, static_cast<std::size_t>(m_tags));
    keep_where(m_correction, keep);
    m_fluid = static_cast<std::size_t>(std::count(keep.begin(), keep.end(), std::uint8_t{1}));
}

void Solver::save(std::ostream& out) const {
    out.write(state_magic, sizeof state_magic);
    write_value(out, static_cast<std::uint64_t>(m_fluid));
    write_value(out, m_time);
    write_value(out, m_dt);
    write_value(out, m_steps);
    write_vector(out, position);
    write_vector(out, velocity);
    write_vector(out, density);
    write_vector(out, mass);
    write_vector(out, pressure);
    write_vector(out, stress);
    write_vector(out, plastic_strain);
    write_vector(out, material);
    write_vector(out, m_drho);
    write_vector(out, m_accel);
    write_vector(out, m_stress_rate);
    write_vector(out, m_wall_force);
}

void Solver::load(std::istream& in) {
    char magic[sizeof state_magic] = {};
    in.read(magic, sizeof magic);
    if (!in || !std::equal(magic, magic + sizeof magic, state_magic)) throw std::runtime_error("not an SPH state (talusSPA)");
    std::uint64_t fluid = 0;
    const std::string header = "the SPH state's header";
    read_value(in, fluid, header);
    read_value(in, m_time, header);
    read_value(in, m_dt, header);
    read_value(in, m_steps, header);
    if (!(m_dt > 0)) throw std::runtime_error("the SPH state's time step is not positive");
    const std::size_t boundary = position.size() - m_fluid;
    read_vector(in, position, "the SPH state\'s positions");
    read_vector(in, velocity, "the SPH state\'s velocities");
    read_vector(in, density, "the SPH state\'s densities");
    read_vector(in, mass, "the SPH state\'s masses");
    read_vector(in, pressure, "the SPH state\'s pressures");
    read_vector(in, stress, "the SPH state\'s stresses");
    read_vector(in, plastic_strain, "the SPH state\'s plastic strains");
    read_vector(in, material, "the SPH state\'s materials");
    read_vector(in, m_drho, "the SPH state\'s density rates");
    read_vector(in, m_accel, "the SPH state\'s accelerations");
    read_vector(in, m_stress_rate, "the SPH state\'s stress rates");
    read_vector(in, m_wall_force, "the SPH state\'s boundary forces");
    m_fluid = fluid;
    const std::size_t n = m_fluid + boundary;
    if (position.size() != n || velocity.size() != n || density.size() != n || mass.size() != n || pressure.size() != n || stress.size() != n ||
        plastic_strain.size() != n || material.size() != n || m_drho.size() != n || m_accel.size() != m_fluid || m_stress_rate.size() != m_fluid ||
        m_wall_force.size() != m_fluid * static_cast<std::size_t>(m_tags))
        throw std::runtime_error("the SPH state does not match the scenario's boundaries");
    m_mid_velocity.assign(m_fluid, Vec3{});
    size_rate_arrays();
    m_correction.clear();
}

}  // namespace talus::sph
