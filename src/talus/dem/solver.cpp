#include "talus/dem/solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>

#include "talus/core/error.hpp"
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include "talus/geometry/triangle.hpp"

namespace talus::dem {

namespace {

constexpr Real infinity = std::numeric_limits<Real>::infinity();

/// Feature key of a mesh contact: wall, kind (face/edge/vertex) and the feature's index.
std::int64_t mesh_key(int wall, geometry::Feature kind, int index) {
    return (static_cast<std::int64_t>(wall) << 40) | (static_cast<std::int64_t>(kind) << 32) |
           static_cast<std::int64_t>(static_cast<std::uint32_t>(index));
}

}  // namespace

std::int64_t Solver::index_of_id(std::int64_t id) const {
    if (id < 0 || static_cast<std::size_t>(id) >= m_index_of_id.size()) return -1;
    return m_index_of_id[static_cast<std::size_t>(id)];
}

void Solver::initialize() {
    const std::size_t n = particles.size();
    if (settings.threads < 1) settings.threads = 1;
    if (settings.skin <= 0) {
        Real mean_r = 0;
        for (Real r : particles.radius) mean_r += r;
        mean_r = n ? mean_r / static_cast<Real>(n) : 1;
        settings.skin = 0.8 * mean_r;  // 0.4 d: fewer rebuilds pay for the extra candidate pairs
    }
    prepare();
    particles.friction.assign(n, std::numeric_limits<Real>::quiet_NaN());
    particles.normal_stress.assign(n, 0);
    m_contact_law.clear();
    m_force_pass = 0;
    m_wall_slots = initial_wall_slots;
    const std::size_t slots = n * static_cast<std::size_t>(m_wall_slots);
    m_wall_count.assign(n, 0);
    m_wall_key.assign(slots, -1);
    m_wall_shear.assign(slots, Vec3{});
    m_wall_overlap.assign(slots, 0);
    m_wall_slip.assign(slots, 0);
    m_wall_mu.assign(slots, std::numeric_limits<Real>::quiet_NaN());
    if (m_rolling_enabled) m_wall_rolling.assign(slots, Vec3{});
    m_plane_loads.assign(planes.size(), WallLoad{});
    m_mesh_loads.assign(meshes.size(), WallLoad{});
    m_offsets.assign(n + 1, 0);
    m_partners.clear();
    m_shear.clear();
    m_rolling.clear();
    update_walls();
    rebuild();
    // Particle-mode laws: before the first force pass the stress is unknown (taken as 0); the
    // pass then gives every particle its first value (not compared with this one).
    refresh_friction();
    compute_forces(false);
    if (m_particle_laws) update_particle_friction(0, n, true);
}

void Solver::prepare() {
    const int nc = class_count();
    m_particle_model_of_class.assign(static_cast<std::size_t>(nc), -1);
    m_contact_laws = false;
    m_particle_laws = false;
    m_pair_law.clear();
    for (const friction::Model& m : friction_models) m_particle_laws = m_particle_laws || m.mode == friction::Model::Mode::particle;
    if (!friction_model_of_pair.empty()) {
        if (friction_model_of_pair.size() != contact_table.size())
            throw std::invalid_argument("friction_model_of_pair must have one entry per class pair, as contact_table");
        for (int a = 0; a < nc; ++a)
            for (int b = 0; b < nc; ++b) {
                const std::int32_t m = friction_model_of_pair[static_cast<std::size_t>(a * nc + b)];
                if (m < 0) continue;
                if (static_cast<std::size_t>(m) >= friction_models.size()) throw std::invalid_argument("friction_model_of_pair names a model that does not exist");
                const friction::Model& model = friction_models[static_cast<std::size_t>(m)];
                if (m_pair_law.empty()) m_pair_law.resize(friction_model_of_pair.size());
                m_pair_law[static_cast<std::size_t>(a * nc + b)] = {friction::mu(model.law, 0, 0, 0), m, model.mode == friction::Model::Mode::contact};
                if (model.mode == friction::Model::Mode::contact) {
                    m_contact_laws = true;
                    continue;
                }
                for (const int c : {a, b}) {
                    std::int32_t& own = m_particle_model_of_class[static_cast<std::size_t>(c)];
                    if (own >= 0 && own != m)
                        throw std::invalid_argument(fmt::format("contact class {} is in pairs of two particle-mode friction laws; a particle carries one mu", c));
                    own = m;
                }
            }
    }
    m_rolling_enabled = std::any_of(contact_table.begin(), contact_table.end(),
                                    [](const LinearContact::Params& p) { return p.rolling_friction > 0; });
    Real rmax = 0;
    for (Real r : particles.radius) rmax = std::max(rmax, r);
    for (auto& m : meshes)
        if (!m.mesh.grid && m.cell_start.empty()) m.build_grid(4 * rmax + settings.skin);  // cells a few particles wide
    place_shear_springs();
}

void Solver::place_shear_springs() {
    // Exactly one of the two arrays holds the list's springs (both are empty before the first
    // list). A law that starts now starts every contact from zero slip.
    const std::size_t entries = m_partners.size();
    if (m_contact_laws && m_contact_law.size() != entries) {
        m_contact_law.assign(entries, ContactLaw{});
        for (std::size_t k = 0; k < std::min(entries, m_shear.size()); ++k) m_contact_law[k].shear = m_shear[k];
        m_shear.clear();
    } else if (!m_contact_laws && m_shear.size() != entries) {
        m_shear.assign(entries, Vec3{});
        for (std::size_t k = 0; k < std::min(entries, m_contact_law.size()); ++k) m_shear[k] = m_contact_law[k].shear;
        m_contact_law.clear();
    }
}

Real Solver::critical_time_step() const {
    const int nc = class_count();
    std::vector<Real> kn_max(static_cast<std::size_t>(nc), 0), kt_max(static_cast<std::size_t>(nc), 0);
    for (int a = 0; a < nc; ++a)
        for (int b = 0; b < nc; ++b) {
            kn_max[static_cast<std::size_t>(a)] = std::max(kn_max[static_cast<std::size_t>(a)], contact_params(a, b).normal_stiffness);
            kt_max[static_cast<std::size_t>(a)] = std::max(kt_max[static_cast<std::size_t>(a)], contact_params(a, b).shear_stiffness);
        }
    Real dt = infinity;
    for (std::size_t i = 0; i < particles.size(); ++i) {
        const auto c = static_cast<std::size_t>(particles.contact_class[i]);
        const Real m = particles.mass[i], r = particles.radius[i];
        if (kn_max[c] > 0) dt = std::min(dt, std::sqrt(m / kn_max[c]));
        if (kt_max[c] > 0) dt = std::min(dt, std::sqrt(particles.inertia[i] / (r * r * kt_max[c])));
    }
    for (const Anchor& a : anchors) {
        const auto q = static_cast<std::size_t>(a.i);
        const auto c = static_cast<std::size_t>(particles.contact_class[q]);
        dt = std::min(dt, std::sqrt(particles.mass[q] / (kn_max[c] + a.stiffness)));
    }
    // Bonds act in parallel with the contact: their stiffness adds to the stiffest contact's.
    for (const Bond& b : bonds) {
        if (b.broken) continue;
        const ParallelBond::Params& bp = bond_params[static_cast<std::size_t>(b.params)];
        for (const std::int32_t k : {b.i, b.j}) {
            const auto q = static_cast<std::size_t>(k);
            const auto c = static_cast<std::size_t>(particles.contact_class[q]);
            const auto sec = ParallelBond::section(bp, particles.radius[static_cast<std::size_t>(b.i)], particles.radius[static_cast<std::size_t>(b.j)],
                                                   settings.dimension);
            const Real r = particles.radius[q];
            dt = std::min(dt, std::sqrt(particles.mass[q] / (kn_max[c] + sec.kn * sec.area)));
            dt = std::min(dt, std::sqrt(particles.inertia[q] / (r * r * kt_max[c] + r * r * sec.ks * sec.area + sec.kn * sec.inertia)));
        }
    }
    return dt;
}

void Solver::update_walls() {
    // An inactive wall is skipped, so its contact history is dropped at the next step.
    for (auto& w : planes)
        if (w.active && m_time >= w.until) w.active = false;
    for (auto& m : meshes)
        if (m.active && m_time >= m.until) m.active = false;
}

int Solver::remove_wall(const std::string& name) {
    int removed = 0;
    for (auto& w : planes)
        if (w.active && (w.name == name || w.name.rfind(name + ".", 0) == 0)) w.active = false, ++removed;
    for (auto& m : meshes)
        if (m.active && m.name == name) m.active = false, ++removed;
    return removed;
}

void Solver::rebuild() {
    ++m_rebuilds;
    const std::size_t n = particles.size();
    const int threads = settings.threads;
    if (n == 0) return;
    Real rmax = 0;
    Real lox = infinity, loy = infinity, loz = infinity, hix = -infinity, hiy = -infinity, hiz = -infinity;
    bool finite = true;
#pragma omp parallel for schedule(static) num_threads(threads) reduction(min : lox, loy, loz) reduction(max : hix, hiy, hiz, rmax) reduction(&& : finite)
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3& x = particles.position[i];
        finite = finite && std::isfinite(x.x + x.y + x.z);
        lox = std::min(lox, x.x); loy = std::min(loy, x.y); loz = std::min(loz, x.z);
        hix = std::max(hix, x.x); hiy = std::max(hiy, x.y); hiz = std::max(hiz, x.z);
        rmax = std::max(rmax, particles.radius[i]);
    }
    if (!finite) throw SimulationError("a particle position became NaN or infinite; the time step is probably too large");
    const Vec3 lo{lox, loy, loz}, hi{hix, hiy, hiz};
    // Cells at least one interaction range wide; coarser if particles are spread very far apart.
    Real cell = 2 * rmax + settings.skin;
    int nx, ny, nz;
    for (;;) {
        nx = static_cast<int>((hi.x - lo.x) / cell) + 1;
        ny = static_cast<int>((hi.y - lo.y) / cell) + 1;
        nz = static_cast<int>((hi.z - lo.z) / cell) + 1;
        if (static_cast<double>(nx) * ny * nz <= 2.0 * static_cast<double>(n) + 64) break;
        cell *= 1.26;
    }
    const std::size_t cells = static_cast<std::size_t>(nx) * ny * nz;
    std::vector<std::int32_t> cell_of(n);
    const Real inv_cell = 1 / cell;
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3& x = particles.position[i];
        const int cx = std::min(nx - 1, static_cast<int>((x.x - lo.x) * inv_cell));
        const int cy = std::min(ny - 1, static_cast<int>((x.y - lo.y) * inv_cell));
        const int cz = std::min(nz - 1, static_cast<int>((x.z - lo.z) * inv_cell));
        cell_of[i] = (cz * ny + cy) * nx + cx;
    }
    // Stable counting sort by cell: particles that are near in space become near in memory.
    std::vector<std::int32_t> cell_start(cells + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++cell_start[static_cast<std::size_t>(cell_of[i]) + 1];
    for (std::size_t c = 0; c < cells; ++c) cell_start[c + 1] += cell_start[c];
    std::vector<std::int32_t>& order = m_order_scratch;  // order[new] = old
    order.resize(n);
    {
        std::vector<std::int32_t> fill(cell_start.begin(), cell_start.end() - 1);
        for (std::size_t i = 0; i < n; ++i)
            order[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_of[i])]++)] = static_cast<std::int32_t>(i);
    }
    // The particle arrays are put in cell order only every reorder_interval rebuilds: between
    // rebuilds a particle moves less than half the skin, so locality decays slowly, and the
    // permutation is the costliest part of a rebuild. Otherwise cells index the arrays through
    // `sorted`. m_rebuilds is checkpointed, so the schedule resumes identically.
    constexpr std::int64_t reorder_interval = 8;
    const bool reorder = (m_rebuilds - 1) % reorder_interval == 0;
    std::vector<std::int32_t>& sorted = order;  // particle indices in cell order
    m_history_map.clear();                      // new index -> index in the old list; empty = same
    if (reorder) {
        particles.permute(order, threads);
        std::vector<std::int32_t> sorted_cell(n);
        for (std::size_t i = 0; i < n; ++i) sorted_cell[i] = cell_of[static_cast<std::size_t>(order[i])];
        cell_of.swap(sorted_cell);
        // Wall-contact slots follow their particles (only the slots in use are copied).
        m_scratch_key.resize(m_wall_key.size());
        m_scratch_shear.resize(m_wall_shear.size());
        m_scratch_rolling.resize(m_wall_rolling.size());
        m_scratch_overlap.resize(m_wall_overlap.size());
        m_scratch_slip.resize(m_wall_slip.size());
        m_scratch_mu.resize(m_wall_mu.size());
        m_scratch_count.resize(n);
#pragma omp parallel for schedule(static) num_threads(threads)
        for (std::size_t i = 0; i < n; ++i) {
            const auto o = static_cast<std::size_t>(order[i]);
            m_scratch_count[i] = m_wall_count[o];
            const auto w = static_cast<std::size_t>(m_wall_slots);
            for (std::size_t k = 0; k < m_wall_count[o]; ++k) {
                m_scratch_key[i * w + k] = m_wall_key[o * w + k];
                m_scratch_shear[i * w + k] = m_wall_shear[o * w + k];
                m_scratch_overlap[i * w + k] = m_wall_overlap[o * w + k];
                if (m_contact_laws) {
                    m_scratch_slip[i * w + k] = m_wall_slip[o * w + k];
                    m_scratch_mu[i * w + k] = m_wall_mu[o * w + k];
                }
                if (m_rolling_enabled) m_scratch_rolling[i * w + k] = m_wall_rolling[o * w + k];
            }
        }
        m_wall_key.swap(m_scratch_key);
        m_wall_shear.swap(m_scratch_shear);
        m_wall_rolling.swap(m_scratch_rolling);
        m_wall_overlap.swap(m_scratch_overlap);
        m_wall_slip.swap(m_scratch_slip);
        m_wall_mu.swap(m_scratch_mu);
        m_wall_count.swap(m_scratch_count);
        // Bonds and anchors follow their particles: old index -> new index.
        if (!bonds.empty() || !anchors.empty()) {
            std::vector<std::int32_t> new_index(n);
            for (std::size_t k = 0; k < n; ++k) new_index[static_cast<std::size_t>(order[k])] = static_cast<std::int32_t>(k);
            for (Bond& b : bonds) {
                b.i = new_index[static_cast<std::size_t>(b.i)];
                b.j = new_index[static_cast<std::size_t>(b.j)];
            }
            for (Anchor& a : anchors) a.i = new_index[static_cast<std::size_t>(a.i)];
        }
        m_history_map.swap(order);
        order.resize(n);
        for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<std::int32_t>(i);
    }
    m_index_of_id.assign(n, -1);
    for (std::size_t i = 0; i < n; ++i) {
        const auto id = particles.id[i];
        if (id >= 0 && static_cast<std::size_t>(id) >= m_index_of_id.size()) m_index_of_id.resize(static_cast<std::size_t>(id) + 1, -1);
        m_index_of_id[static_cast<std::size_t>(id)] = static_cast<std::int64_t>(i);
    }

    // New half list (j > i) from the 27 surrounding cells; history moves over by particle pair.
    // The previous list stays in m_old_* (kept, so its memory is reused next time).
    m_old_offsets.swap(m_offsets);
    m_old_partners.swap(m_partners);
    m_old_shear.swap(m_shear);
    m_old_rolling.swap(m_rolling);
    m_old_contact_law.swap(m_contact_law);
    const auto& old_offsets = m_old_offsets;
    const auto& old_partners = m_old_partners;
    const auto& old_shear = m_old_shear;
    const auto& old_rolling = m_old_rolling;
    const bool laws = m_contact_laws;  // the springs are in m_contact_law (place_shear_springs)
    m_offsets.assign(n + 1, 0);
    const Vec3* x = particles.position.data();
    const Real* rad = particles.radius.data();
    const Real skin = settings.skin;
    auto for_each_neighbour = [&](std::size_t i, auto&& visit) {
        const int c = cell_of[i];
        const int cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
        for (int dz = -1; dz <= 1; ++dz) {
            const int z = cz + dz;
            if (z < 0 || z >= nz) continue;
            for (int dy = -1; dy <= 1; ++dy) {
                const int y = cy + dy;
                if (y < 0 || y >= ny) continue;
                const int x0 = std::max(cx - 1, 0), x1 = std::min(cx + 1, nx - 1);
                // Cells x0..x1 in one row are contiguous in the sorted arrays.
                const auto row = static_cast<std::size_t>((z * ny + y) * nx);
                const std::int32_t s0 = cell_start[row + static_cast<std::size_t>(x0)];
                const std::int32_t s1 = cell_start[row + static_cast<std::size_t>(x1) + 1];
                for (std::int32_t slot = s0; slot < s1; ++slot) {
                    const std::int32_t j = sorted[static_cast<std::size_t>(slot)];
                    if (j <= static_cast<std::int32_t>(i)) continue;
                    const Real cut = rad[i] + rad[j] + skin;
                    if (norm2(x[i] - x[j]) < cut * cut) visit(j);
                }
            }
        }
    };
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::size_t i = 0; i < n; ++i) {
        std::int32_t count = 0;
        for_each_neighbour(i, [&](std::int32_t) { ++count; });
        m_offsets[i + 1] = count;
    }
    for (std::size_t i = 0; i < n; ++i) m_offsets[i + 1] += m_offsets[i];
    const auto entries = static_cast<std::size_t>(m_offsets[n]);
    m_partners.resize(entries);
    // Every entry is written below: no zero fill. The other layout's array is left empty.
    if (laws) {
        m_contact_law.resize(entries);
        m_shear.clear();
    } else {
        m_shear.resize(entries);
        m_contact_law.clear();
    }
    if (m_rolling_enabled) m_rolling.resize(entries);
    const bool have_history = !old_partners.empty();
    const bool mapped = !m_history_map.empty();
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::size_t i = 0; i < n; ++i) {
        auto k = static_cast<std::size_t>(m_offsets[i]);
        const std::int32_t oi = mapped ? m_history_map[i] : static_cast<std::int32_t>(i);
        for_each_neighbour(i, [&](std::int32_t j) {
            m_partners[k] = j;
            if (laws) m_contact_law[k] = ContactLaw{};
            else m_shear[k] = Vec3{};
            if (m_rolling_enabled) m_rolling[k] = Vec3{};
            if (have_history) {
                const std::int32_t oj = mapped ? m_history_map[static_cast<std::size_t>(j)] : j;
                const std::int32_t owner = std::min(oi, oj), other = std::max(oi, oj);
                for (std::int32_t e = old_offsets[static_cast<std::size_t>(owner)];
                     e < old_offsets[static_cast<std::size_t>(owner) + 1]; ++e) {
                    if (old_partners[static_cast<std::size_t>(e)] == other) {
                        // The spring was stored from the lower old index's side; flip it if the
                        // pair's orientation (which body is i) changed.
                        const Real sign = (owner == oi) ? 1 : -1;
                        if (laws) {
                            m_contact_law[k] = m_old_contact_law[static_cast<std::size_t>(e)];
                            m_contact_law[k].shear = sign * m_contact_law[k].shear;
                        } else {
                            m_shear[k] = sign * old_shear[static_cast<std::size_t>(e)];
                        }
                        if (m_rolling_enabled) m_rolling[k] = sign * old_rolling[static_cast<std::size_t>(e)];
                        break;
                    }
                }
            }
            ++k;
        });
    }
    m_reference_position = particles.position;
    map_bond_contacts();

    // Mesh candidates: triangles within reach (radius + skin) of each particle.
    m_mesh_cand_offsets.assign(n + 1, 0);
    m_mesh_candidates.clear();
    if (!meshes.empty()) {
        std::vector<std::vector<std::int32_t>> per(n);
#pragma omp parallel for schedule(static) num_threads(threads)
        for (std::size_t i = 0; i < n; ++i) {
            const Real reach = rad[i] + skin;
            const Vec3 r3{reach, reach, reach};
            for (std::size_t w = 0; w < meshes.size(); ++w) {
                const MeshWall& m = meshes[w];
                if (!m.active) continue;
                m.for_each_candidate(x[i] - r3, x[i] + r3, [&](int t) {
                    const auto& tri = m.mesh.triangles[static_cast<std::size_t>(t)];
                    const auto cp = geometry::closest_point_on_triangle(
                        x[i], m.mesh.vertices[static_cast<std::size_t>(tri[0])],
                        m.mesh.vertices[static_cast<std::size_t>(tri[1])], m.mesh.vertices[static_cast<std::size_t>(tri[2])]);
                    if (norm2(cp.point - x[i]) <= reach * reach) per[i].push_back(static_cast<std::int32_t>((w << 24) | static_cast<std::size_t>(t)));
                });
            }
            std::sort(per[i].begin(), per[i].end());
            per[i].erase(std::unique(per[i].begin(), per[i].end()), per[i].end());
        }
        for (std::size_t i = 0; i < n; ++i) m_mesh_cand_offsets[i + 1] = m_mesh_cand_offsets[i] + static_cast<std::int32_t>(per[i].size());
        m_mesh_candidates.reserve(static_cast<std::size_t>(m_mesh_cand_offsets[n]));
        for (auto& v : per) m_mesh_candidates.insert(m_mesh_candidates.end(), v.begin(), v.end());
    }

    // Thread partition balanced on a deterministic cost model (candidate pairs, touching pairs
    // and wall contacts cost differently), never on timings, so results depend on `threads` only.
    {
        std::vector<std::int64_t> cost(n + 1, 0);
#pragma omp parallel for schedule(static) num_threads(threads)
        for (std::size_t i = 0; i < n; ++i) {
            std::int64_t c = 4 + 6 * m_wall_count[i] + (m_offsets[i + 1] - m_offsets[i]);
            for (std::int32_t k = m_offsets[i]; k < m_offsets[i + 1]; ++k) {
                const auto j = static_cast<std::size_t>(m_partners[static_cast<std::size_t>(k)]);
                const Real rs = rad[i] + rad[j];
                if (norm2(x[i] - x[j]) < rs * rs) c += 12;
            }
            cost[i + 1] = c;
        }
        for (std::size_t i = 0; i < n; ++i) cost[i + 1] += cost[i];
        m_thread_begin.assign(static_cast<std::size_t>(threads) + 1, static_cast<std::int32_t>(n));
        m_thread_begin[0] = 0;
        for (int t = 1; t < threads; ++t) {
            const std::int64_t target = cost[n] * t / threads;
            m_thread_begin[static_cast<std::size_t>(t)] =
                static_cast<std::int32_t>(std::lower_bound(cost.begin(), cost.end() - 1, target) - cost.begin());
        }
    }
    update_thread_reach();
    m_thread_force.resize(static_cast<std::size_t>(threads));
    m_thread_torque.resize(static_cast<std::size_t>(threads));
    m_thread_normal.resize(static_cast<std::size_t>(threads));
    m_thread_trouble.assign(static_cast<std::size_t>(threads), Trouble{});
    m_thread_breaks.assign(static_cast<std::size_t>(threads), {});
    m_thread_wall_overflow.assign(static_cast<std::size_t>(threads), {});
    m_thread_law_batch.resize(2 * static_cast<std::size_t>(threads));  // per thread: pairs, walls
    for (int t = 0; t < threads; ++t) {
        if (threads > 1) {
            m_thread_force[static_cast<std::size_t>(t)].resize(n);
            m_thread_torque[static_cast<std::size_t>(t)].resize(n);
            if (m_particle_laws) m_thread_normal[static_cast<std::size_t>(t)].resize(n);
        }
    }
}

void Solver::map_bond_contacts() {
    m_entry_bond.clear();
    m_unlisted_bonds.clear();
    if (bonds.empty()) return;
    // Each bond's list entry; the bonds are then put in list order, so that the force pass
    // reads them front to back.
    const auto unlisted = static_cast<std::int64_t>(m_partners.size());
    std::vector<std::pair<std::int64_t, std::int32_t>> at(bonds.size());  // (entry, bond)
    for (std::size_t q = 0; q < bonds.size(); ++q) {
        const Bond& b = bonds[q];
        const auto lo = static_cast<std::size_t>(std::min(b.i, b.j));
        const std::int32_t hi = std::max(b.i, b.j);
        at[q] = {unlisted, static_cast<std::int32_t>(q)};
        for (std::int32_t k = m_offsets[lo]; k < m_offsets[lo + 1]; ++k)
            if (m_partners[static_cast<std::size_t>(k)] == hi) { at[q].first = k; break; }
    }
    std::sort(at.begin(), at.end());
    std::vector<Bond> sorted(bonds.size());
    for (std::size_t q = 0; q < at.size(); ++q) sorted[q] = bonds[static_cast<std::size_t>(at[q].second)];
    bonds.swap(sorted);
    m_entry_bond.assign(m_partners.size(), -1);
    for (std::size_t q = 0; q < at.size(); ++q) {
        if (at[q].first < unlisted) m_entry_bond[static_cast<std::size_t>(at[q].first)] = static_cast<std::int32_t>(q);
        else if (!bonds[q].broken) m_unlisted_bonds.push_back(static_cast<std::int32_t>(q));
    }
}

void Solver::refresh_bonds() {
    if (!m_offsets.empty()) map_bond_contacts();
}

void Solver::update_thread_reach() {
    // Each thread's buffer only spans the later particles its pairs reach: [end of own range, reach).
    const auto threads = static_cast<int>(m_thread_begin.size()) - 1;
    m_thread_reach.assign(static_cast<std::size_t>(threads), 0);
#pragma omp parallel for schedule(static, 1) num_threads(threads)
    for (int t = 0; t < threads; ++t) {
        const auto lo = static_cast<std::size_t>(m_thread_begin[static_cast<std::size_t>(t)]);
        const auto hi = static_cast<std::size_t>(m_thread_begin[static_cast<std::size_t>(t) + 1]);
        std::int32_t reach = static_cast<std::int32_t>(hi);
        for (auto k = static_cast<std::size_t>(m_offsets[lo]); k < static_cast<std::size_t>(m_offsets[hi]); ++k)
            reach = std::max(reach, m_partners[k] + 1);
        m_thread_reach[static_cast<std::size_t>(t)] = reach;
    }
}

// Inlined into the pair pass: passing the kinematics through memory stalled the loads.
[[gnu::always_inline]] inline Solver::BondLoad Solver::bond_load(Bond& b, const Kinematics& k, const Vec3& n, Real dist, bool advance) const {
    // `advance`: the velocities are the half-step ones of velocity Verlet, so v dt is the
    // relative motion over this step; at initialize the bond only applies what it carries.
    const ParallelBond::Params& bp = bond_params[static_cast<std::size_t>(b.params)];
    const ParallelBond::Section sec = ParallelBond::section(bp, k.ri, k.rj, settings.dimension);
    const Real si = k.ri + 0.5 * (dist - k.ri - k.rj), sj = dist - si;  // to the section centre
    BondLoad out;
    if (advance) {
        const Vec3 vi = k.vi + si * cross(k.wi, n);
        const Vec3 vj = k.vj - sj * cross(k.wj, n);
        const auto mode = ParallelBond::update(bp, sec, b.state, n, vj - vi, k.wj - k.wi, settings.dt);
        if (mode != ParallelBond::Break::none) {
            b.broken = static_cast<std::int32_t>(mode);
            b.broken_at = m_time;
            b.state = {};
            out.broke = static_cast<int>(mode);
            return out;
        }
    }
    const Vec3 f = b.state.normal_force * n + b.state.shear_force;  // on i
    const Vec3 m = b.state.bending_moment + b.state.twisting_moment * n;
    const Vec3 nf = cross(n, f);
    out.fi = f;
    out.ti = si * nf + m;
    out.tj = sj * nf - m;
    return out;
}

// Inlined into the contact passes.
[[gnu::always_inline]] inline void Solver::queue_law(LawBatch& batch, std::size_t entry, std::int32_t model, Real slip, const Vec3& vt,
                                                     Real normal_force, Real r_min) {
    const std::size_t q = batch.size++;
    batch.entry[q] = static_cast<std::int32_t>(entry);
    batch.model[q] = model;
    batch.slip[q] = slip;
    batch.rate2[q] = static_cast<float>(norm2(vt));
    batch.normal_force[q] = static_cast<float>(normal_force);
    batch.r_min[q] = static_cast<float>(r_min);
}

void Solver::evaluate_law_batch(LawBatch& b) const {
    const std::size_t n = b.size;
    const Real dt = settings.dt;
    // A contact's normal stress [Pa]: its normal force over the section of the smaller body, as
    // a parallel bond's area (pi r^2 for spheres, 2 r x unit thickness for disks); 0 in tension.
    const float by_r = settings.dimension == 2 ? 2.0f : 0.0f, by_r2 = settings.dimension == 2 ? 0.0f : 3.14159265f;
    std::array<float, LawBatch::capacity> rate, slip, stress;  // the law's inputs in float
#pragma omp simd
    for (std::size_t q = 0; q < n; ++q) {
        rate[q] = std::sqrt(b.rate2[q]);
        b.slip[q] += static_cast<Real>(rate[q]) * dt;  // accumulated in double: increments are ~1e-6 of it
        slip[q] = static_cast<float>(b.slip[q]);
        const float r = b.r_min[q], f = b.normal_force[q];
        stress[q] = f > 0.0f ? f / (r * (by_r + by_r2 * r)) : 0.0f;
    }
    // Each law in a loop of its own, with the law's type known, so that the loop vectorizes.
    for (std::size_t m = 0; m < friction_models.size(); ++m) {
        if (friction_models[m].mode != friction::Model::Mode::contact) continue;
        const auto model = static_cast<std::int32_t>(m);
        friction::with_law(friction_models[m].law, [&](const auto& law, auto evaluate) {
#pragma omp simd
            for (std::size_t q = 0; q < n; ++q) {
                const Real mu = evaluate(law, slip[q], rate[q], stress[q]);
                b.mu[q] = b.model[q] == model ? mu : b.mu[q];
            }
        });
    }
}

void Solver::pair_forces(int thread, std::int32_t lo, std::int32_t hi, bool advance_bonds, Real& damping_work, Real& friction_work) {
    const Vec3* x = particles.position.data();
    const Vec3* v = particles.velocity.data();
    const Vec3* w = particles.angular_velocity.data();
    const Real* rad = particles.radius.data();
    const Real* mass = particles.mass.data();
    const std::int32_t* cls = particles.contact_class.data();
    Vec3* f = particles.force.data();
    Vec3* tq = particles.torque.data();
    const bool buffered = settings.threads > 1;
    Vec3* fb = buffered ? m_thread_force[static_cast<std::size_t>(thread)].data() : nullptr;
    Vec3* tb = buffered ? m_thread_torque[static_cast<std::size_t>(thread)].data() : nullptr;
    const std::int32_t* partners = m_partners.data();
    const std::int32_t* offsets = m_offsets.data();
    Vec3* shear = m_shear.data();
    ContactLaw* contact_law = m_contact_laws ? m_contact_law.data() : nullptr;
    // Entry k's shear spring. One loop for both layouts, not one instantiation each: the
    // compiler may fuse multiply-adds differently in two copies, and a constant law must give
    // the constant-friction result bit for bit.
    auto spring = [&](std::int32_t k) -> Vec3& { return contact_law ? contact_law[k].shear : shear[k]; };
    const LinearContact::Params* table = contact_table.data();
    const std::int32_t* entry_bond = m_entry_bond.empty() ? nullptr : m_entry_bond.data();
    const int nc = class_count();
    const Real dt = settings.dt;
    const bool rolling = m_rolling_enabled;
    Real dwork = 0, fwork = 0;
    Trouble worst{};
    Bond* bond_list = bonds.data();
    auto& breaks = m_thread_breaks[static_cast<std::size_t>(thread)];
    // Friction laws (null when no pair uses one).
    const PairLaw* pair_law = m_pair_law.empty() ? nullptr : m_pair_law.data();
    const Real* particle_mu = particles.friction.data();
    LawBatch& law_batch = m_thread_law_batch[2 * static_cast<std::size_t>(thread)];
    const std::uint64_t pass = m_force_pass;
    auto evaluate_queued = [&] {
        evaluate_law_batch(law_batch);
        for (std::size_t q = 0; q < law_batch.size; ++q) {
            ContactLaw& c = contact_law[law_batch.entry[q]];  // its spring is this pass's already
            c.slip = law_batch.slip[q];
            c.mu = law_batch.mu[q];
            c.pass = pass;
        }
        law_batch.size = 0;
    };
    Real* normal_sum = m_particle_laws ? m_normal_sum.data() : nullptr;
    Real* normal_buffer = m_particle_laws && buffered ? m_thread_normal[static_cast<std::size_t>(thread)].data() : nullptr;
    for (std::int32_t i = lo; i < hi; ++i) {
        const Vec3 xi = x[i], vi = v[i], wi = w[i];
        const Real ri = rad[i], mi = mass[i];
        const std::int32_t row = cls[i] * nc;  // of i's class pairs in contact_table and m_pair_law
        Vec3 fi{}, ti{};
        Real ni = 0;  // sum of normal forces on i (particle-mode laws)
        for (std::int32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
            const std::int32_t j = partners[k];
            const Vec3 d = xi - x[j];
            const Real rsq = norm2(d);
            const Real rj = rad[j];
            const Real radsum = ri + rj;
            const std::int32_t b = entry_bond ? entry_bond[k] : -1;
            const bool bonded = b >= 0 && !bond_list[b].broken;
            const bool touching = rsq < radsum * radsum;
            if (!touching) {
                spring(k) = Vec3{};
                if (rolling) m_rolling[static_cast<std::size_t>(k)] = Vec3{};
                if (!bonded) continue;
            }
            const Real r = std::sqrt(rsq);
            const Vec3 nrm = d * (1 / r);
            Vec3 fj{}, tj{};  // on j
            Real nj = 0;
            if (touching) {
                const Vec3 vr = vi - v[j];
                const Real vn = dot(vr, nrm);
                const Vec3 vt = vr - vn * nrm - cross(ri * wi + rj * w[j], nrm);
                const Real overlap = radsum - r;
                const std::int32_t pair = row + cls[j];
                const LinearContact::Params& p = table[pair];
                Real mu = p.friction;
                const Real joint_mu = b >= 0 ? bond_params[static_cast<std::size_t>(bond_list[b].params)].contact_friction : -1;
                const PairLaw law = pair_law ? pair_law[pair] : PairLaw{};
                if (joint_mu >= 0) mu = joint_mu;  // a contact across a joint: the joint's friction
                else if (law.model >= 0) {
                    if (law.contact) {
                        const ContactLaw& c = contact_law[k];  // read before the batch overwrites it
                        const bool goes_on = c.pass + 1 == pass;  // it touched in the previous pass
                        mu = goes_on && c.mu == c.mu ? c.mu : law.rest_mu;
                        queue_law(law_batch, static_cast<std::size_t>(k), law.model, goes_on ? c.slip : 0, vt,
                                  p.normal_stiffness * overlap, std::min(ri, rj));
                        if (law_batch.size == LawBatch::capacity) evaluate_queued();
                    } else {
                        mu = std::min(particle_mu[i], particle_mu[j]);
                    }
                }
                const Real mj = mass[j];
                const Real m_eff = mi * mj / (mi + mj);
                // Blow-up guard: an overlap beyond the smaller radius means the step is unstable.
                // (Pairs without stiffness, e.g. the two halves of a shear box, may pass through.)
                if (overlap > std::min(ri, rj) && overlap > worst.overlap && p.normal_stiffness > 0) worst = {overlap, i, j};
                const auto res = LinearContact::evaluate(p, mu, overlap, nrm, vn, vt, m_eff, spring(k), dt);
                dwork += res.damping_work;
                fwork += res.friction_work;
                const Vec3 fc = res.normal_force * nrm + res.tangential_force;
                const Vec3 tor = cross(nrm, res.tangential_force);
                Vec3 ti_c = -ri * tor, tj_c = -rj * tor;
                if (rolling && p.rolling_friction > 0) {
                    Vec3& mr = m_rolling[static_cast<std::size_t>(k)];
                    fwork += RollingResistance::evaluate(p.rolling_friction, p.normal_stiffness, ri * rj / radsum,
                                                         res.normal_force, nrm, wi - w[j], mr, dt);
                    ti_c += mr;
                    tj_c -= mr;
                }
                fi += fc;
                ti += ti_c;
                fj -= fc;
                tj += tj_c;
                if (normal_sum && res.normal_force > 0) {
                    ni += res.normal_force;
                    nj = res.normal_force;
                }
            }
            if (bonded) {
                const BondLoad bl = bond_load(bond_list[b], Kinematics{vi, wi, v[j], w[j], ri, rj}, -nrm, r, advance_bonds);
                if (bl.broke) record_break(breaks, bond_list[b], xi - (ri + 0.5 * (r - radsum)) * nrm, bl.broke);  // rare
                fi += bl.fi;
                ti += bl.ti;
                fj -= bl.fi;
                tj += bl.tj;
            }
            if (j < hi || !buffered) {
                f[j] += fj;
                tq[j] += tj;
                if (normal_sum) normal_sum[j] += nj;
            } else {
                fb[j] += fj;
                tb[j] += tj;
                if (normal_sum) normal_buffer[j] += nj;
            }
        }
        f[i] += fi;
        tq[i] += ti;
        if (normal_sum) normal_sum[i] += ni;
    }
    if (law_batch.size > 0) evaluate_queued();
    damping_work += dwork;
    friction_work += fwork;
    m_thread_trouble[static_cast<std::size_t>(thread)] = worst;
}

void Solver::wall_forces(std::int32_t lo, std::int32_t hi, int thread, Real& damping_work, Real& friction_work) {
    const Real dt = settings.dt;
    const int nc = class_count();
    const auto n_planes = static_cast<int>(planes.size());
    auto& plane_loads = m_thread_plane_loads[static_cast<std::size_t>(thread)];
    auto& mesh_loads = m_thread_mesh_loads[static_cast<std::size_t>(thread)];
    // A particle's new contacts. Scratch declared once per call: zero-filling it per particle
    // cost more than the contacts. (Plain arrays: a vector of WallSlot here changed how the
    // compiler fused the contact arithmetic, and the results in the last bits.)
    std::int64_t new_key[max_wall_slots];
    Vec3 new_shear[max_wall_slots], new_rolling[max_wall_slots];
    Real new_overlap[max_wall_slots], new_slip[max_wall_slots];
    Real new_mu[max_wall_slots];
    auto& overflow = m_thread_wall_overflow[static_cast<std::size_t>(thread)];
    const auto slots = static_cast<std::size_t>(m_wall_slots);
    const PairLaw* pair_law = m_pair_law.empty() ? nullptr : m_pair_law.data();
    LawBatch& law_batch = m_thread_law_batch[2 * static_cast<std::size_t>(thread) + 1];
    auto evaluate_queued = [&] {
        evaluate_law_batch(law_batch);
        for (std::size_t q = 0; q < law_batch.size; ++q) {
            m_wall_slip[static_cast<std::size_t>(law_batch.entry[q])] = law_batch.slip[q];
            m_wall_mu[static_cast<std::size_t>(law_batch.entry[q])] = law_batch.mu[q];
        }
        law_batch.size = 0;
    };
    struct Touch {
        int wall, tri;
        geometry::Feature kind;
        int feature;
        int v0, v1;  // vertices of an edge, or v0 the vertex
        Vec3 point;
        Real dist2;
    };
    std::vector<Touch> touches;  // the touching mesh features of one particle
    touches.reserve(32);
    // The first max_planes_fast planes as plain arrays of their active members.
    constexpr int max_planes_fast = 16;
    Real plane_nx[max_planes_fast], plane_ny[max_planes_fast], plane_nz[max_planes_fast], plane_d[max_planes_fast];
    int plane_index[max_planes_fast];
    int n_fast = 0;
    for (int w = 0; w < std::min(n_planes, max_planes_fast); ++w) {
        const PlaneWall& wall = planes[static_cast<std::size_t>(w)];
        if (!wall.active) continue;
        plane_nx[n_fast] = wall.normal.x;
        plane_ny[n_fast] = wall.normal.y;
        plane_nz[n_fast] = wall.normal.z;
        plane_d[n_fast] = dot(wall.point, wall.normal);
        plane_index[n_fast++] = w;
    }
    for (std::int32_t ii = lo; ii < hi; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        const Vec3 xi = particles.position[i];
        const Real ri = particles.radius[i];
        const std::size_t base = i * slots;
        const int old_count = m_wall_count[i];
        int nn = 0;
        // One contact with a body of infinite mass at rest: history looked up by key.
        const int ci = particles.contact_class[i];
        auto wall_contact = [&](std::int64_t key, int wall_class, Real overlap, const Vec3& nrm, WallLoad& load) {
            if (nn >= max_wall_slots) {  // more than a particle can hold: grow_wall_slots() stops the run
                if (overflow.empty() || overflow.back().particle != ii || overflow.back().slot < max_wall_slots) overflow.push_back({ii, max_wall_slots, {}});
                return;
            }
            const bool in_slot = static_cast<std::size_t>(nn) < slots;  // else parked until the slots grow
            Vec3 shear{}, rolling{};
            Real slip = 0, prior_mu = std::numeric_limits<Real>::quiet_NaN();
            for (int s = 0; s < old_count; ++s)
                if (m_wall_key[base + static_cast<std::size_t>(s)] == key) {
                    shear = m_wall_shear[base + static_cast<std::size_t>(s)];
                    if (m_rolling_enabled) rolling = m_wall_rolling[base + static_cast<std::size_t>(s)];
                    if (m_contact_laws) {
                        slip = m_wall_slip[base + static_cast<std::size_t>(s)];
                        prior_mu = m_wall_mu[base + static_cast<std::size_t>(s)];
                    }
                    break;
                }
            const Vec3 vi = particles.velocity[i], wi = particles.angular_velocity[i];
            const Real vn = dot(vi, nrm);
            const Vec3 vt = vi - vn * nrm - cross(ri * wi, nrm);
            const auto pair = static_cast<std::size_t>(ci * nc + wall_class);
            const LinearContact::Params& p = contact_table[pair];
            Real mu = p.friction;
            const PairLaw law = pair_law ? pair_law[pair] : PairLaw{};
            if (law.model >= 0) {
                if (law.contact) {  // as in the pair pass; the slot is this contact's after the copy below
                    mu = prior_mu == prior_mu ? prior_mu : law.rest_mu;
                    // A parked contact's law waits for its slot: slip and mu stay as they were for this step.
                    if (in_slot) queue_law(law_batch, base + static_cast<std::size_t>(nn), law.model, slip, vt, p.normal_stiffness * overlap, ri);
                } else {
                    mu = particles.friction[i];
                }
            }
            const auto res = LinearContact::evaluate(p, mu, overlap, nrm, vn, vt, particles.mass[i], shear, dt);
            damping_work += res.damping_work;
            friction_work += res.friction_work;
            const Vec3 fc = res.normal_force * nrm + res.tangential_force;
            particles.force[i] += fc;
            particles.torque[i] -= ri * cross(nrm, res.tangential_force);
            if (m_particle_laws && res.normal_force > 0) m_normal_sum[i] += res.normal_force;
            if (m_rolling_enabled && p.rolling_friction > 0) {
                friction_work += RollingResistance::evaluate(p.rolling_friction, p.normal_stiffness, ri, res.normal_force, nrm, wi, rolling, dt);
                particles.torque[i] += rolling;
            }
            const Vec3 cp = xi - (ri - overlap) * nrm;
            load.force -= fc;
            load.moment -= cross(cp, fc);
            new_key[nn] = key;
            new_shear[nn] = shear;
            new_rolling[nn] = rolling;
            new_overlap[nn] = overlap;
            new_slip[nn] = slip;
            new_mu[nn] = prior_mu;
            ++nn;
        };
        // Distances to all planes first (a tight loop on local copies), contacts after.
        const Real px = xi.x, py = xi.y, pz = xi.z;
        int touching[max_planes_fast];
        Real gap[max_planes_fast];
        int nt_planes = 0;
        for (int w = 0; w < n_fast; ++w) {
            const Real h = plane_nx[w] * px + plane_ny[w] * py + plane_nz[w] * pz - plane_d[w];
            if (h < ri && h > -ri) {
                touching[nt_planes] = plane_index[w];
                gap[nt_planes++] = h;
            }
        }
        for (int w = max_planes_fast; w < n_planes; ++w) {  // beyond the fast set: the plain loop
            const PlaneWall& wall = planes[static_cast<std::size_t>(w)];
            if (!wall.active) continue;
            const Real h = dot(xi - wall.point, wall.normal);
            if (h >= ri || h <= -ri) continue;
            wall_contact(mesh_key(w, geometry::Feature::face, 0), wall.contact_class, ri - h, wall.normal, plane_loads[static_cast<std::size_t>(w)]);
        }
        for (int k = 0; k < nt_planes; ++k) {
            const int w = touching[k];
            const PlaneWall& wall = planes[static_cast<std::size_t>(w)];
            wall_contact(mesh_key(w, geometry::Feature::face, 0), wall.contact_class, ri - gap[k], wall.normal, plane_loads[static_cast<std::size_t>(w)]);
        }
        if (!meshes.empty() && m_mesh_cand_offsets[i] < m_mesh_cand_offsets[i + 1]) {
            // Gather touching features, then keep one contact per feature: faces first, an edge only
            // if no touching face owns it, a vertex only if no touching face or edge owns it, so a
            // sphere rolling over a flat seam between facets feels one contact, not two.
            touches.clear();
            for (std::int32_t c = m_mesh_cand_offsets[i]; c < m_mesh_cand_offsets[i + 1]; ++c) {
                const std::int32_t code = m_mesh_candidates[static_cast<std::size_t>(c)];
                const int wdx = code >> 24, t = code & 0xFFFFFF;
                const MeshWall& m = meshes[static_cast<std::size_t>(wdx)];
                if (!m.active) continue;
                const auto& tri = m.mesh.triangles[static_cast<std::size_t>(t)];
                const auto cp = geometry::closest_point_on_triangle(xi, m.mesh.vertices[static_cast<std::size_t>(tri[0])],
                                                                    m.mesh.vertices[static_cast<std::size_t>(tri[1])],
                                                                    m.mesh.vertices[static_cast<std::size_t>(tri[2])]);
                const Real d2 = norm2(xi - cp.point);
                if (d2 >= ri * ri) continue;
                Touch tc{wdx, t, cp.feature, t, tri[0], tri[1], cp.point, d2};
                if (cp.feature == geometry::Feature::edge) {
                    tc.feature = m.mesh.triangle_edges[static_cast<std::size_t>(t)][static_cast<std::size_t>(cp.local)];
                    tc.v0 = tri[static_cast<std::size_t>(cp.local)];
                    tc.v1 = tri[static_cast<std::size_t>((cp.local + 1) % 3)];
                } else if (cp.feature == geometry::Feature::vertex) {
                    tc.feature = tri[static_cast<std::size_t>(cp.local)];
                    tc.v0 = tc.v1 = tc.feature;
                }
                touches.push_back(tc);
            }
            const auto nt = static_cast<int>(touches.size());
            auto owned = [&](const Touch& e) {
                for (int a = 0; a < nt; ++a) {
                    const Touch& o = touches[a];
                    if (o.wall != e.wall || &o == &e) continue;
                    const auto& tri = meshes[static_cast<std::size_t>(o.wall)].mesh.triangles[static_cast<std::size_t>(o.tri)];
                    const bool has0 = tri[0] == e.v0 || tri[1] == e.v0 || tri[2] == e.v0;
                    const bool has1 = tri[0] == e.v1 || tri[1] == e.v1 || tri[2] == e.v1;
                    if (o.kind == geometry::Feature::face && has0 && has1) return true;
                    if (e.kind == geometry::Feature::vertex && o.kind == geometry::Feature::edge && (o.v0 == e.v0 || o.v1 == e.v0))
                        return true;
                }
                return false;
            };
            for (int a = 0; a < nt; ++a) {
                const Touch& e = touches[a];
                if (e.kind != geometry::Feature::face && owned(e)) continue;
                const std::int64_t key = mesh_key(n_planes + e.wall, e.kind, e.feature);
                bool duplicate = false;
                for (int s = 0; s < nn; ++s) duplicate = duplicate || new_key[s] == key;
                if (duplicate) continue;
                const MeshWall& m = meshes[static_cast<std::size_t>(e.wall)];
                const Real dist = std::sqrt(e.dist2);
                Vec3 nrm;
                if (dist > 1e-12 * ri) {
                    nrm = (xi - e.point) / dist;
                } else {  // centre on the surface: push along the face normal
                    const auto& tri = m.mesh.triangles[static_cast<std::size_t>(e.tri)];
                    const Vec3& a0 = m.mesh.vertices[static_cast<std::size_t>(tri[0])];
                    nrm = normalized(cross(m.mesh.vertices[static_cast<std::size_t>(tri[1])] - a0, m.mesh.vertices[static_cast<std::size_t>(tri[2])] - a0));
                }
                wall_contact(key, m.contact_class, ri - dist, nrm, mesh_loads[static_cast<std::size_t>(e.wall)]);
            }
        }
        if (old_count == 0 && nn == 0) continue;
        const int kept = std::min(nn, m_wall_slots);
        for (int s = 0; s < kept; ++s) {
            const WallSlot c{new_key[s], new_shear[s], new_rolling[s], new_overlap[s], new_slip[s], new_mu[s]};
            const std::size_t slot = base + static_cast<std::size_t>(s);
            m_wall_key[slot] = c.key;
            m_wall_shear[slot] = c.shear;
            m_wall_overlap[slot] = c.overlap;
            if (m_contact_laws) {
                m_wall_slip[slot] = c.slip;
                m_wall_mu[slot] = c.mu;
            }
            if (m_rolling_enabled) m_wall_rolling[slot] = c.rolling;
        }
        for (int s = kept; s < nn; ++s) overflow.push_back({ii, s, WallSlot{new_key[s], new_shear[s], new_rolling[s], new_overlap[s], new_slip[s], new_mu[s]}});  // rare
        for (int s = kept; s < old_count; ++s) m_wall_key[base + static_cast<std::size_t>(s)] = -1;
        m_wall_count[i] = static_cast<std::uint8_t>(kept);
        // Between particles, once this one's slots are in place; room for the next one's.
        if (law_batch.size + slots > LawBatch::capacity) evaluate_queued();
    }
    if (law_batch.size > 0) evaluate_queued();
}

void Solver::grow_wall_slots() {
    int needed = m_wall_slots;
    const WallOverflow* worst = nullptr;
    for (const auto& parked : m_thread_wall_overflow)
        for (const WallOverflow& o : parked)
            if (o.slot + 1 > needed) { needed = o.slot + 1; worst = &o; }
    if (needed > max_wall_slots) {
        const std::int64_t id = particles.id[static_cast<std::size_t>(worst->particle)];
        for (auto& parked : m_thread_wall_overflow) parked.clear();
        throw SimulationError(fmt::format("at t = {:.6g} s particle {} touches more than {} wall features at once, the most a particle can hold: "
                                          "the mesh or terrain is much finer than the particles; expected facets at least about a radius across "
                                          "(terrain.cell_size, a coarser STL) or smaller particles", m_time, id, max_wall_slots));
    }
    const auto old_w = static_cast<std::size_t>(m_wall_slots);
    const auto new_w = static_cast<std::size_t>(std::min(max_wall_slots, std::max(needed, 2 * m_wall_slots)));
    const std::size_t n = particles.size();
    auto widen = [&](auto& v, auto fill) {
        if (v.empty()) return;
        std::remove_reference_t<decltype(v)> wide(n * new_w, fill);
        for (std::size_t i = 0; i < n; ++i) std::copy_n(v.begin() + static_cast<std::ptrdiff_t>(i * old_w), old_w, wide.begin() + static_cast<std::ptrdiff_t>(i * new_w));
        v.swap(wide);
    };
    widen(m_wall_key, std::int64_t{-1});
    widen(m_wall_shear, Vec3{});
    widen(m_wall_rolling, Vec3{});
    widen(m_wall_overlap, Real{0});
    widen(m_wall_slip, Real{0});
    widen(m_wall_mu, std::numeric_limits<Real>::quiet_NaN());
    m_wall_slots = static_cast<int>(new_w);
    for (auto& parked : m_thread_wall_overflow) {
        for (const WallOverflow& o : parked) {
            const std::size_t slot = static_cast<std::size_t>(o.particle) * new_w + static_cast<std::size_t>(o.slot);
            m_wall_key[slot] = o.contact.key;
            m_wall_shear[slot] = o.contact.shear;
            m_wall_overlap[slot] = o.contact.overlap;
            if (!m_wall_slip.empty()) m_wall_slip[slot] = o.contact.slip;
            if (!m_wall_mu.empty()) m_wall_mu[slot] = o.contact.mu;
            if (!m_wall_rolling.empty()) m_wall_rolling[slot] = o.contact.rolling;
            auto& count = m_wall_count[static_cast<std::size_t>(o.particle)];
            count = static_cast<std::uint8_t>(std::max<int>(count, o.slot + 1));
        }
        parked.clear();
    }
    spdlog::debug("wall contacts: {} slots per particle (a particle touched {} features)", new_w, needed);
}

void Solver::compute_forces(bool kick) {
    ++m_force_pass;
    const Real half_dt = 0.5 * settings.dt;
    const int threads = settings.threads;
    const auto nt = static_cast<std::size_t>(threads);
    m_thread_plane_loads.assign(nt, std::vector<WallLoad>(planes.size()));
    m_thread_mesh_loads.assign(nt, std::vector<WallLoad>(meshes.size()));
    std::vector<Real> dwork(nt * 8, 0), fwork(nt * 8, 0);  // padded against false sharing
    const Vec3 g = settings.gravity;
    const Real dt = settings.dt;
    const bool planar = settings.dimension == 2;
    // Three passes over virtual threads t = 0..threads-1 (the partition is fixed at rebuild, so
    // results depend on `threads`, never on how many OS threads OpenMP actually gives us).
#pragma omp parallel for schedule(static, 1) num_threads(threads)
    for (int t = 0; t < threads; ++t) {
        const std::int32_t lo = m_thread_begin[static_cast<std::size_t>(t)];
        const std::int32_t hi = m_thread_begin[static_cast<std::size_t>(t) + 1];
        for (std::int32_t i = lo; i < hi; ++i) {
            particles.force[static_cast<std::size_t>(i)] = Vec3{};
            particles.torque[static_cast<std::size_t>(i)] = Vec3{};
        }
        if (m_particle_laws) std::fill(m_normal_sum.begin() + lo, m_normal_sum.begin() + hi, 0.0);
        if (threads > 1) {
            auto& fb = m_thread_force[static_cast<std::size_t>(t)];
            auto& tb = m_thread_torque[static_cast<std::size_t>(t)];
            const std::int32_t reach = m_thread_reach[static_cast<std::size_t>(t)];
            std::fill(fb.begin() + hi, fb.begin() + reach, Vec3{});
            std::fill(tb.begin() + hi, tb.begin() + reach, Vec3{});
            if (m_particle_laws) {
                auto& nb = m_thread_normal[static_cast<std::size_t>(t)];
                std::fill(nb.begin() + hi, nb.begin() + reach, 0.0);
            }
        }
    }
#pragma omp parallel for schedule(static, 1) num_threads(threads)
    for (int t = 0; t < threads; ++t) {
        // Wall forces go in the same pass: they only touch this thread's own particles.
        const std::int32_t lo = m_thread_begin[static_cast<std::size_t>(t)];
        const std::int32_t hi = m_thread_begin[static_cast<std::size_t>(t) + 1];
        pair_forces(t, lo, hi, kick, dwork[static_cast<std::size_t>(t) * 8], fwork[static_cast<std::size_t>(t) * 8]);
        wall_forces(lo, hi, t, dwork[static_cast<std::size_t>(t) * 8], fwork[static_cast<std::size_t>(t) * 8]);
    }
    for (auto& tb : m_thread_breaks) {  // in thread order: deterministic
        m_bond_breaks.insert(m_bond_breaks.end(), tb.begin(), tb.end());
        tb.clear();
    }
    if (std::any_of(m_thread_wall_overflow.begin(), m_thread_wall_overflow.end(), [](const auto& o) { return !o.empty(); })) grow_wall_slots();
    if (!m_unlisted_bonds.empty()) bond_forces(kick);
    for (std::size_t e = m_counted_breaks; e < m_bond_breaks.size(); ++e)
        (m_bond_breaks[e].mode == static_cast<int>(ParallelBond::Break::tension) ? m_broken_tension : m_broken_shear) += 1;
    m_counted_breaks = m_bond_breaks.size();
    if (!anchors.empty()) anchor_forces();
#pragma omp parallel for schedule(static, 1) num_threads(threads)
    for (int t = 0; t < threads; ++t) {
        const std::int32_t lo = m_thread_begin[static_cast<std::size_t>(t)];
        const std::int32_t hi = m_thread_begin[static_cast<std::size_t>(t) + 1];
        Real& dw = dwork[static_cast<std::size_t>(t) * 8];
        // Forces on j particles owned by later threads, summed in thread order (deterministic).
        for (int s = 0; s < t; ++s) {
            const auto& fb = m_thread_force[static_cast<std::size_t>(s)];
            const auto& tb = m_thread_torque[static_cast<std::size_t>(s)];
            const std::int32_t end = std::min(hi, m_thread_reach[static_cast<std::size_t>(s)]);
            for (std::int32_t i = lo; i < end; ++i) {
                particles.force[static_cast<std::size_t>(i)] += fb[static_cast<std::size_t>(i)];
                particles.torque[static_cast<std::size_t>(i)] += tb[static_cast<std::size_t>(i)];
            }
            if (m_particle_laws) {
                const auto& nb = m_thread_normal[static_cast<std::size_t>(s)];
                for (std::int32_t i = lo; i < end; ++i) m_normal_sum[static_cast<std::size_t>(i)] += nb[static_cast<std::size_t>(i)];
            }
        }
        for (std::int32_t ii = lo; ii < hi; ++ii) {
            const auto i = static_cast<std::size_t>(ii);
            Vec3& f = particles.force[i];
            f += particles.mass[i] * g;
            const Real alpha = classes[static_cast<std::size_t>(particles.contact_class[i])].local_damping;
            if (alpha > 0) {
                // PFC local damping: a force -alpha |F| sign(v) per component, also on moments.
                // Not on prescribed motion: there the force is the reaction a platen measures.
                const Vec3& v = particles.velocity[i];
                const Vec3& w = particles.angular_velocity[i];
                Vec3& m = particles.torque[i];
                const bool free_translation = !(particles.fixed[i] & fixed_translation);
                const bool free_rotation = !(particles.fixed[i] & fixed_rotation);
                for (int k = 0; k < 3; ++k) {
                    if (v[k] != 0 && free_translation) {
                        const Real fd = alpha * std::fabs(f[k]);
                        f[k] -= std::copysign(fd, v[k]);
                        dw += fd * std::fabs(v[k]) * dt;
                    }
                    if (w[k] != 0 && free_rotation) {
                        const Real md = alpha * std::fabs(m[k]);
                        m[k] -= std::copysign(md, w[k]);
                        dw += md * std::fabs(w[k]) * dt;
                    }
                }
            }
            if (planar) {
                f.y = 0;
                particles.torque[i].x = particles.torque[i].z = 0;
            }
            if (kick) {  // the second half kick of velocity Verlet, while the particle is in cache
                particles.velocity[i] += (half_dt * particles.inv_mass[i]) * f;
                if (!settings.rotation_frozen) particles.angular_velocity[i] += (half_dt * particles.inv_inertia[i]) * particles.torque[i];
            }
        }
        // The seed's rule: the law is evaluated after the step, and its mu is used by the next.
        if (kick && m_particle_laws) update_particle_friction(static_cast<std::size_t>(lo), static_cast<std::size_t>(hi), false);
    }
    for (std::size_t t = 0; t < nt; ++t) {
        m_damping_work += dwork[t * 8];
        m_friction_work += fwork[t * 8];
    }
    for (std::size_t w = 0; w < planes.size(); ++w) {
        WallLoad sum{};
        for (std::size_t t = 0; t < nt; ++t) {
            sum.force += m_thread_plane_loads[t][w].force;
            sum.moment += m_thread_plane_loads[t][w].moment;
        }
        m_plane_loads[w] = sum;
    }
    for (std::size_t w = 0; w < meshes.size(); ++w) {
        WallLoad sum{};
        for (std::size_t t = 0; t < nt; ++t) {
            sum.force += m_thread_mesh_loads[t][w].force;
            sum.moment += m_thread_mesh_loads[t][w].moment;
        }
        m_mesh_loads[w] = sum;
    }
}

namespace {

/// A particle's mean normal stress from the sum of its contacts' normal forces (Love-Weber
/// average over the particle): r sum F_n / (dim x volume), i.e. sum F_n / (4 pi r^2) for a
/// sphere, sum F_n / (2 pi r) for a disk of unit thickness.
inline Real mean_normal_stress(Real force_sum, Real r, int dimension) {
    constexpr Real pi = 3.141592653589793;
    return dimension == 2 ? force_sum / (2 * pi * r) : force_sum / (4 * pi * r * r);
}

}  // namespace

void Solver::update_particle_friction(std::size_t lo, std::size_t hi, bool fresh) {
    Particles& p = particles;
    const Real* r = p.radius.data();
    const Real* sum = m_normal_sum.data();
    Real* sigma = p.normal_stress.data();
    const int dimension = settings.dimension;
#pragma omp simd
    for (std::size_t i = lo; i < hi; ++i) sigma[i] = mean_normal_stress(sum[i], r[i], dimension);
    // Each law in a loop of its own, with the law's type known, so that the loop vectorizes.
    const std::int32_t* model_of_class = m_particle_model_of_class.data();
    const std::int32_t* cls = p.contact_class.data();
    const Vec3* x = p.position.data();
    const Vec3* x0 = p.initial_position.data();
    const Vec3* v = p.velocity.data();
    const Real* path = p.path_length.data();
    Real* mu = p.friction.data();
    for (std::size_t k = 0; k < friction_models.size(); ++k) {
        const friction::Model& m = friction_models[k];
        if (m.mode != friction::Model::Mode::particle) continue;
        const auto model = static_cast<std::int32_t>(k);
        // The options enter as weights, not as conditions on a constant (GCC does not vectorize
        // those): forget = +inf makes the old value lose every comparison.
        const Real forget = m.monotonic && !fresh ? 0.0 : std::numeric_limits<Real>::infinity();
        const Real w_path = m.path_length ? 1.0 : 0.0;
        friction::with_law(m.law, [&](const auto& law, auto evaluate) {
#pragma omp simd
            for (std::size_t i = lo; i < hi; ++i) {
                const Vec3 moved = x[i] - x0[i];
                const Real d = w_path * path[i] + (1 - w_path) * std::sqrt(norm2(moved));
                const Real now = evaluate(law, d, std::sqrt(norm2(v[i])), sigma[i]);
                const Real old = mu[i];
                const Real kept = old + forget;  // NaN (no value yet) loses too
                const Real next = kept < now ? kept : now;
                mu[i] = model_of_class[cls[i]] == model ? next : old;
            }
        });
    }
}

void Solver::refresh_friction() {
    fit_friction_state();
    // The law may be another one now: every contact takes its value at rest for one pass.
    for (ContactLaw& c : m_contact_law) c.mu = std::numeric_limits<Real>::quiet_NaN();
    std::fill(m_wall_mu.begin(), m_wall_mu.end(), std::numeric_limits<Real>::quiet_NaN());
}

void Solver::fit_friction_state() {
    const bool had_contact_laws = m_contact_laws;
    prepare();
    // Slips are kept only while a contact-mode law is in use: one that starts now starts from 0
    // (the pairs' slips: place_shear_springs, in prepare).
    if (m_contact_laws && !had_contact_laws) std::fill(m_wall_slip.begin(), m_wall_slip.end(), 0.0);
    const std::size_t n = particles.size();
    if (particles.friction.size() != n) particles.friction.assign(n, std::numeric_limits<Real>::quiet_NaN());
    if (particles.normal_stress.size() != n) particles.normal_stress.assign(n, 0);
    if (m_particle_laws) {
        if (m_normal_sum.size() != n) m_normal_sum.assign(n, 0);
        if (settings.threads > 1)
            for (auto& nb : m_thread_normal) nb.resize(n);
    }
    // Particles that start using a particle-mode law take its value at their current state; the
    // others lose theirs.
    for (std::size_t i = 0; i < n; ++i) {
        const std::int32_t model = m_particle_model_of_class.empty() ? -1 : m_particle_model_of_class[static_cast<std::size_t>(particles.contact_class[i])];
        if (model < 0) particles.friction[i] = std::numeric_limits<Real>::quiet_NaN();
        else if (std::isnan(particles.friction[i])) {
            const friction::Model& m = friction_models[static_cast<std::size_t>(model)];
            const Real d = m.path_length ? particles.path_length[i] : norm(particles.position[i] - particles.initial_position[i]);
            particles.friction[i] = friction::mu(m.law, d, norm(particles.velocity[i]), particles.normal_stress[i]);
        }
    }
}

void Solver::reset_friction_history() {
    for (ContactLaw& c : m_contact_law) c.slip = 0;
    std::fill(m_wall_slip.begin(), m_wall_slip.end(), 0.0);
    std::fill(particles.friction.begin(), particles.friction.end(), std::numeric_limits<Real>::quiet_NaN());
    refresh_friction();
}

int Solver::wall_slot_class(std::size_t slot) const {
    const auto wall = static_cast<std::size_t>(m_wall_key[slot] >> 40);
    return wall < planes.size() ? planes[wall].contact_class : meshes[wall - planes.size()].contact_class;
}

template <class Pair, class Wall>
void Solver::for_each_contact(Pair&& pair, Wall&& wall) const {
    const Particles& p = particles;
    for (std::size_t i = 0; i < p.size(); ++i) {
        for (std::int32_t k = m_offsets[i]; k < m_offsets[i + 1]; ++k) {
            const auto j = static_cast<std::size_t>(m_partners[static_cast<std::size_t>(k)]);
            const Real overlap = p.radius[i] + p.radius[j] - norm(p.position[i] - p.position[j]);
            if (overlap > 0) pair(i, j, static_cast<std::size_t>(k), overlap);
        }
        for (int s = 0; s < m_wall_count[i]; ++s) {
            const std::size_t slot = i * static_cast<std::size_t>(m_wall_slots) + static_cast<std::size_t>(s);
            wall(i, slot, wall_slot_class(slot));
        }
    }
}

std::vector<Real> Solver::normal_stress_field() const {
    const Particles& p = particles;
    if (m_particle_laws) return p.normal_stress;  // complete: the pass sums every contact then
    std::vector<Real> sum(p.size(), 0), out(p.size());
    for_each_contact(
        [&](std::size_t i, std::size_t j, std::size_t, Real overlap) {
            const Real f = contact_params(p.contact_class[i], p.contact_class[j]).normal_stiffness * overlap;
            sum[i] += f;
            sum[j] += f;
        },
        [&](std::size_t i, std::size_t slot, int cls) {
            sum[i] += contact_params(p.contact_class[i], cls).normal_stiffness * std::max<Real>(m_wall_overlap[slot], 0);
        });
    for (std::size_t i = 0; i < p.size(); ++i) out[i] = mean_normal_stress(sum[i], p.radius[i], settings.dimension);
    return out;
}

std::vector<Real> Solver::friction_field() const {
    const Particles& p = particles;
    const std::size_t n = p.size();
    const int nc = class_count();
    std::vector<Real> sum(n, 0), out(n);
    std::vector<int> count(n, 0);
    // Called only with m_contact_laws, so m_pair_law is filled.
    auto contact_mode = [&](int a, int b) { return m_pair_law[static_cast<std::size_t>(a * nc + b)].contact; };
    if (m_contact_laws) {
        for (std::size_t i = 0; i < n; ++i)
            for (std::int32_t k = m_offsets[i]; k < m_offsets[i + 1]; ++k) {
                const auto j = static_cast<std::size_t>(m_partners[static_cast<std::size_t>(k)]);
                if (!contact_mode(p.contact_class[i], p.contact_class[j])) continue;
                const ContactLaw& c = m_contact_law[static_cast<std::size_t>(k)];
                if (c.pass != m_force_pass || std::isnan(c.mu)) continue;  // not touching
                const Real mu = c.mu;  // the law at the last pass
                sum[i] += mu; sum[j] += mu;
                ++count[i]; ++count[j];
            }
        for (std::size_t i = 0; i < n; ++i)
            for (int s = 0; s < m_wall_count[i]; ++s) {
                const std::size_t slot = i * static_cast<std::size_t>(m_wall_slots) + static_cast<std::size_t>(s);
                const int cls = wall_slot_class(slot);
                if (!contact_mode(p.contact_class[i], cls) || std::isnan(m_wall_mu[slot])) continue;
                sum[i] += m_wall_mu[slot];
                ++count[i];
            }
    }
    for (std::size_t i = 0; i < n; ++i) {
        const int c = p.contact_class[i];
        if (!std::isnan(p.friction[i])) out[i] = p.friction[i];
        else if (count[i] > 0) out[i] = sum[i] / count[i];
        else out[i] = contact_params(c, c).friction;
    }
    return out;
}

void Solver::record_break(std::vector<BondBreak>& to, const Bond& b, const Vec3& where, int mode) const {
    to.push_back({m_time, where, particles.id[static_cast<std::size_t>(b.i)], particles.id[static_cast<std::size_t>(b.j)], mode});
}

void Solver::bond_forces(bool advance) {
    Particles& p = particles;
    for (const std::int32_t q : m_unlisted_bonds) {
        Bond& b = bonds[static_cast<std::size_t>(q)];
        if (b.broken) continue;
        const auto i = static_cast<std::size_t>(b.i), j = static_cast<std::size_t>(b.j);
        const Vec3 d = p.position[j] - p.position[i];
        const Real dist = norm(d);
        if (dist <= 0) continue;
        const Kinematics kin{p.velocity[i], p.angular_velocity[i], p.velocity[j], p.angular_velocity[j], p.radius[i], p.radius[j]};
        const BondLoad bl = bond_load(b, kin, (1 / dist) * d, dist, advance);
        if (bl.broke) {
            record_break(m_bond_breaks, b, p.position[i] + (p.radius[i] + 0.5 * (dist - p.radius[i] - p.radius[j])) / dist * d, bl.broke);
            continue;
        }
        p.force[i] += bl.fi;
        p.force[j] -= bl.fi;
        p.torque[i] += bl.ti;
        p.torque[j] += bl.tj;
    }
}

void Solver::anchor_forces() {
    for (Anchor& a : anchors) {
        if (a.broken) continue;
        const auto i = static_cast<std::size_t>(a.i);
        const Vec3 d = a.ground - particles.position[i];
        const Real len = norm(d);
        a.tension = len > a.rest_length ? a.stiffness * (len - a.rest_length) : 0;
        if (a.tension >= a.capacity) {
            a.broken = 1;
            a.broken_at = m_time;
            ++m_anchors_broken;
            continue;
        }
        if (a.tension > 0) particles.force[i] += (a.tension / len) * d;
    }
}

void Solver::step() {
    const std::size_t n = particles.size();
    const Real dt = settings.dt, half = 0.5 * dt;
    const Real trigger = 0.25 * settings.skin * settings.skin;  // (skin / 2)^2
    const bool planar = settings.dimension == 2;
    bool need_rebuild = false;
    Particles& p = particles;
#pragma omp parallel for schedule(static) num_threads(settings.threads) reduction(|| : need_rebuild)
    for (std::size_t i = 0; i < n; ++i) {
        Vec3& v = p.velocity[i];
        Vec3& w = p.angular_velocity[i];
        v += (half * p.inv_mass[i]) * p.force[i];
        if (!settings.rotation_frozen) w += (half * p.inv_inertia[i]) * p.torque[i];
        if (planar) {
            v.y = 0;
            w.x = w.z = 0;
        }
        p.position[i] += dt * v;
        p.path_length[i] += dt * norm(v);
        if (norm2(p.position[i] - m_reference_position[i]) > trigger) need_rebuild = true;
    }
    m_time += dt;
    ++m_steps;
    update_walls();
    if (need_rebuild) rebuild();
    compute_forces(true);
    for (const Trouble& t : m_thread_trouble) {
        if (t.overlap <= 0) continue;
        const auto& ps = particles;
        throw SimulationError(fmt::format(
            "at t = {:.6g} s particles {} and {} overlap by {:.3g} m, more than the smaller radius ({:.3g} m): the time step "
            "is too large for the contact stiffness or the particles are driven together too fast; reduce dt or dt_safety",
            m_time, ps.id[static_cast<std::size_t>(t.i)], ps.id[static_cast<std::size_t>(t.j)], t.overlap,
            std::min(ps.radius[static_cast<std::size_t>(t.i)], ps.radius[static_cast<std::size_t>(t.j)])));
    }
}

Energy Solver::energy() const {
    Energy e;
    const std::size_t n = particles.size();
    for (std::size_t i = 0; i < n; ++i) {
        e.kinetic += 0.5 * particles.mass[i] * norm2(particles.velocity[i]) +
                     0.5 * particles.inertia[i] * norm2(particles.angular_velocity[i]);
        e.potential -= particles.mass[i] * dot(settings.gravity, particles.position[i]);
    }
    const std::int32_t* cls = particles.contact_class.data();
    for_each_contact(
        [&](std::size_t i, std::size_t j, std::size_t k, Real overlap) {
            e.elastic += LinearContact::elastic_energy(contact_params(cls[i], cls[j]), overlap, m_contact_laws ? m_contact_law[k].shear : m_shear[k]);
        },
        [&](std::size_t i, std::size_t slot, int wall_class) {
            e.elastic += LinearContact::elastic_energy(contact_params(cls[i], wall_class), m_wall_overlap[slot], m_wall_shear[slot]);
        });
    for (const Bond& b : bonds) {
        if (b.broken) continue;
        const ParallelBond::Params& bp = bond_params[static_cast<std::size_t>(b.params)];
        const auto sec = ParallelBond::section(bp, particles.radius[static_cast<std::size_t>(b.i)], particles.radius[static_cast<std::size_t>(b.j)],
                                               settings.dimension);
        e.elastic += ParallelBond::elastic_energy(sec, b.state);
    }
    for (const Anchor& a : anchors)
        if (!a.broken && a.stiffness > 0) e.elastic += 0.5 * a.tension * a.tension / a.stiffness;
    e.friction_dissipated = m_friction_work;
    e.damping_dissipated = m_damping_work;
    return e;
}

std::size_t Solver::contact_count() const {
    std::size_t count = 0;
    for (std::size_t i = 0; i < particles.size(); ++i)
        for (std::int32_t k = m_offsets[i]; k < m_offsets[i + 1]; ++k) {
            const auto j = static_cast<std::size_t>(m_partners[static_cast<std::size_t>(k)]);
            const Real rs = particles.radius[i] + particles.radius[j];
            if (norm2(particles.position[i] - particles.position[j]) < rs * rs) ++count;
        }
    return count;
}

Real Solver::unbalanced_force_ratio() const {
    Real unbalanced = 0, contact = 0;
    std::size_t free = 0, contacts = 0;
    for (std::size_t i = 0; i < particles.size(); ++i) {
        if (!(particles.fixed[i] & fixed_translation)) {
            unbalanced += norm(particles.force[i]);
            ++free;
        }
    }
    for_each_contact(
        [&](std::size_t i, std::size_t j, std::size_t, Real overlap) {
            contact += contact_params(particles.contact_class[i], particles.contact_class[j]).normal_stiffness * overlap;
            ++contacts;
        },
        [](std::size_t, std::size_t, int) {});  // contacts between particles only
    for (const Bond& b : bonds) {
        if (b.broken) continue;
        contact += std::fabs(b.state.normal_force);
        ++contacts;
    }
    if (free == 0) return 0;
    // Nothing touches: free particles that are pushed are not in equilibrium (a falling cloud).
    if (contacts == 0 || contact <= 0) return unbalanced > 0 ? infinity : 0;
    return (unbalanced / static_cast<Real>(free)) / (contact / static_cast<Real>(contacts));
}

// ---- checkpoint state -------------------------------------------------------------------------

namespace {
template <class T>
void write_vec(std::ostream& out, const std::vector<T>& v) {
    const std::uint64_t n = v.size();
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}
template <class T>
void read_vec(std::istream& in, std::vector<T>& v) {
    std::uint64_t n = 0;
    in.read(reinterpret_cast<char*>(&n), sizeof n);
    if (!in || n > (1ULL << 34)) throw std::runtime_error("checkpoint is truncated or corrupt");
    v.resize(n);
    in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}
template <class T>
void write_pod(std::ostream& out, const T& x) { out.write(reinterpret_cast<const char*>(&x), sizeof x); }
template <class T>
void read_pod(std::istream& in, T& x) { in.read(reinterpret_cast<char*>(&x), sizeof x); }
constexpr std::uint64_t state_magic = 0x74616c7573444538ULL;  // "talusDE8": with bonds and their breaks, the (staged) property tables and friction laws, contacts' lagged mu (with their shear springs), bonds' shear friction as tan(phi)
}  // namespace

void Solver::save_state(std::ostream& out) const {
    write_pod(out, state_magic);
    write_pod(out, m_time);
    write_pod(out, m_steps);
    write_pod(out, m_rebuilds);
    write_pod(out, m_friction_work);
    write_pod(out, m_damping_work);
    const Particles& p = particles;
    write_vec(out, p.position); write_vec(out, p.velocity); write_vec(out, p.angular_velocity);
    write_vec(out, p.force); write_vec(out, p.torque); write_vec(out, p.initial_position);
    write_vec(out, p.radius); write_vec(out, p.mass); write_vec(out, p.inertia);
    write_vec(out, p.inv_mass); write_vec(out, p.inv_inertia); write_vec(out, p.path_length);
    write_vec(out, p.material); write_vec(out, p.group); write_vec(out, p.contact_class);
    write_vec(out, p.fixed); write_vec(out, p.id);
    write_vec(out, m_offsets); write_vec(out, m_partners); write_vec(out, m_shear); write_vec(out, m_rolling);
    write_vec(out, m_reference_position);
    write_vec(out, m_wall_count); write_vec(out, m_wall_key); write_vec(out, m_wall_shear);
    write_vec(out, m_wall_overlap); write_vec(out, m_wall_rolling);
    write_vec(out, m_mesh_cand_offsets); write_vec(out, m_mesh_candidates);
    write_vec(out, m_thread_begin);
    std::vector<std::uint8_t> active;
    for (const auto& w : planes) active.push_back(w.active);
    for (const auto& w : meshes) active.push_back(w.active);
    write_vec(out, active);
    write_vec(out, m_plane_loads); write_vec(out, m_mesh_loads);
    write_vec(out, bonds);
    write_pod(out, m_broken_tension);
    write_pod(out, m_broken_shear);
    write_vec(out, anchors);
    write_pod(out, m_anchors_broken);
    write_vec(out, contact_table);  // stages scale strengths: the tables in force are state
    write_vec(out, bond_params);
    write_vec(out, p.friction); write_vec(out, p.normal_stress);
    write_pod(out, m_force_pass);
    write_vec(out, m_contact_law); write_vec(out, m_wall_slip); write_vec(out, m_wall_mu);
    write_vec(out, friction_model_of_pair);
    write_vec(out, m_bond_breaks);
}

void Solver::load_state(std::istream& in) {
    std::uint64_t magic = 0;
    read_pod(in, magic);
    if (magic != state_magic && (magic >> 8) == (state_magic >> 8))
        throw std::runtime_error(fmt::format("the checkpoint was written by another version of talus (format {}, this one reads {}); rerun from the start",
                                             static_cast<char>(magic & 0xff), static_cast<char>(state_magic & 0xff)));
    if (magic != state_magic) throw std::runtime_error("not a talus DEM checkpoint");
    read_pod(in, m_time);
    read_pod(in, m_steps);
    read_pod(in, m_rebuilds);
    read_pod(in, m_friction_work);
    read_pod(in, m_damping_work);
    Particles& p = particles;
    read_vec(in, p.position); read_vec(in, p.velocity); read_vec(in, p.angular_velocity);
    read_vec(in, p.force); read_vec(in, p.torque); read_vec(in, p.initial_position);
    read_vec(in, p.radius); read_vec(in, p.mass); read_vec(in, p.inertia);
    read_vec(in, p.inv_mass); read_vec(in, p.inv_inertia); read_vec(in, p.path_length);
    read_vec(in, p.material); read_vec(in, p.group); read_vec(in, p.contact_class);
    read_vec(in, p.fixed); read_vec(in, p.id);
    read_vec(in, m_offsets); read_vec(in, m_partners); read_vec(in, m_shear); read_vec(in, m_rolling);
    read_vec(in, m_reference_position);
    read_vec(in, m_wall_count); read_vec(in, m_wall_key); read_vec(in, m_wall_shear);
    read_vec(in, m_wall_overlap); read_vec(in, m_wall_rolling);
    const std::size_t n_loaded = p.position.size();
    m_wall_slots = n_loaded ? static_cast<int>(m_wall_key.size() / n_loaded) : initial_wall_slots;  // slots may have grown
    for (std::size_t size : {p.velocity.size(), p.radius.size(), p.mass.size(), p.id.size(), m_wall_count.size(), m_reference_position.size()})
        if (size != n_loaded) throw std::runtime_error("checkpoint particle arrays differ in length: it is corrupt");
    if (m_offsets.size() != n_loaded + 1 || m_partners.size() != static_cast<std::size_t>(m_offsets.back()) ||
        m_wall_key.size() != n_loaded * static_cast<std::size_t>(m_wall_slots) || m_wall_slots < 1 || m_wall_slots > max_wall_slots)
        throw std::runtime_error("checkpoint contact lists do not match its particles: it is corrupt");
    read_vec(in, m_mesh_cand_offsets); read_vec(in, m_mesh_candidates);
    std::vector<std::int32_t> thread_begin;
    read_vec(in, thread_begin);
    std::vector<std::uint8_t> active;
    read_vec(in, active);
    if (active.size() != planes.size() + meshes.size()) throw std::runtime_error("checkpoint walls do not match the scenario");
    for (std::size_t w = 0; w < planes.size(); ++w) planes[w].active = active[w];
    for (std::size_t w = 0; w < meshes.size(); ++w) meshes[w].active = active[planes.size() + w];
    read_vec(in, m_plane_loads); read_vec(in, m_mesh_loads);
    read_vec(in, bonds);
    read_pod(in, m_broken_tension);
    read_pod(in, m_broken_shear);
    read_vec(in, anchors);
    read_pod(in, m_anchors_broken);
    std::vector<LinearContact::Params> table;
    read_vec(in, table);
    if (table.size() != contact_table.size()) throw std::runtime_error("checkpoint contact classes do not match the scenario");
    contact_table = table;
    read_vec(in, bond_params);
    read_vec(in, p.friction); read_vec(in, p.normal_stress);
    read_pod(in, m_force_pass);
    read_vec(in, m_contact_law); read_vec(in, m_wall_slip); read_vec(in, m_wall_mu);
    std::vector<std::int32_t> law_of_pair;
    read_vec(in, law_of_pair);
    if (!law_of_pair.empty() && law_of_pair.size() != contact_table.size()) throw std::runtime_error("checkpoint friction laws do not match the scenario");
    friction_model_of_pair = law_of_pair;
    read_vec(in, m_bond_breaks);
    m_counted_breaks = m_bond_breaks.size();
    if (!in) throw std::runtime_error("checkpoint is truncated");
    if (static_cast<int>(thread_begin.size()) != settings.threads + 1) {
        throw std::runtime_error("the checkpoint was written with " + std::to_string(thread_begin.size() - 1) +
                                 " threads; resume with the same thread count for a bit-identical result");
    }
    m_thread_begin = thread_begin;
    update_thread_reach();
    m_thread_normal.assign(static_cast<std::size_t>(settings.threads), {});
    prepare();           // the flags of the loaded tables first, so the loaded slips are kept
    fit_friction_state();  // and the contacts' last mu: the laws are the checkpoint's
    map_bond_contacts();
    m_index_of_id.clear();
    for (std::size_t i = 0; i < p.size(); ++i) {
        const auto id = static_cast<std::size_t>(p.id[i]);
        if (id >= m_index_of_id.size()) m_index_of_id.resize(id + 1, -1);
        m_index_of_id[id] = static_cast<std::int64_t>(i);
    }
    m_thread_force.assign(static_cast<std::size_t>(settings.threads), std::vector<Vec3>(settings.threads > 1 ? p.size() : 0));
    m_thread_trouble.assign(static_cast<std::size_t>(settings.threads), Trouble{});
    m_thread_breaks.assign(static_cast<std::size_t>(settings.threads), {});
    m_thread_torque.assign(static_cast<std::size_t>(settings.threads), std::vector<Vec3>(settings.threads > 1 ? p.size() : 0));
}

}  // namespace talus::dem
