// The neighbour list (CSR, with contact history), the mesh candidates, bonds mapped onto list entries and the threads' partition.
#include "talus/dem/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "talus/core/error.hpp"
#include "talus/backend/backend.hpp"
#include "talus/dem/solver_internal.hpp"
#include "talus/geometry/triangle.hpp"

namespace talus::dem {

using detail::infinity;

void Solver::rebuild() {
    ++m_rebuilds;
    const std::size_t n = particles.size();
    const int threads = settings.threads;
    if (n == 0) return;
    struct Extent {  // the particles' box and largest radius
        Vec3 lo{infinity, infinity, infinity}, hi{-infinity, -infinity, -infinity};
        Real rmax = 0;
        bool finite = true;
    };
    const Extent extent = backend::reduce(
        backend::Host{threads}, n, Extent{},
        [&](std::size_t i) {
            const Vec3& x = particles.position[i];
            return Extent{x, x, particles.radius[i], std::isfinite(x.x + x.y + x.z)};
        },
        [](const Extent& a, const Extent& b) {
            return Extent{{std::min(a.lo.x, b.lo.x), std::min(a.lo.y, b.lo.y), std::min(a.lo.z, b.lo.z)},
                          {std::max(a.hi.x, b.hi.x), std::max(a.hi.y, b.hi.y), std::max(a.hi.z, b.hi.z)},
                          std::max(a.rmax, b.rmax),
                          a.finite && b.finite};
        });
    if (!extent.finite) throw SimulationError("a particle position became NaN or infinite; the time step is probably too large");
    const Vec3 lo = extent.lo, hi = extent.hi;
    const Real rmax = extent.rmax;
    // Cells at least one interaction range wide; coarser if particles are spread very far apart.
    geometry::CellList& cells = m_cells;
    cells.set_grid(geometry::CellGrid(lo, hi, 2 * rmax + settings.skin, 2.0 * static_cast<double>(n) + 64, 1.26));
    const geometry::CellGrid& grid = cells.grid();
    std::vector<std::int32_t> cell_of(n);
    backend::for_each(backend::Host{threads}, n,
                      [&](std::size_t i) { cell_of[i] = static_cast<std::int32_t>(grid.index_of(particles.position[i])); });
    // Stable counting sort by cell: particles that are near in space become near in memory.
    cells.file(n, [&](std::size_t i) { return cell_of[i]; });
    const std::vector<std::int32_t>& order = cells.items();  // order[new] = old
    // The particle arrays are put in cell order only every reorder_interval rebuilds: between
    // rebuilds a particle moves less than half the skin, so locality decays slowly, and the
    // permutation is the costliest part of a rebuild. Otherwise cells index the arrays through
    // the list's items. m_rebuilds is checkpointed, so the schedule resumes identically.
    constexpr std::int64_t reorder_interval = 8;
    const bool reorder = (m_rebuilds - 1) % reorder_interval == 0;
    m_history_map.clear();  // new index -> index in the old list; empty = same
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
        backend::for_each(backend::Host{threads}, n, [&](std::size_t i) {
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
        });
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
        m_history_map.assign(order.begin(), order.end());
        cells.number_items_by_slot();  // the arrays are in cell order now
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
        cells.for_each_around(grid.coordinates(static_cast<std::size_t>(cell_of[i])), [&](std::int32_t j) {
            if (j <= static_cast<std::int32_t>(i)) return;
            const Real cut = rad[i] + rad[j] + skin;
            if (norm2(x[i] - x[j]) < cut * cut) visit(j);
        });
    };
    backend::for_each(backend::Host{threads}, n, [&](std::size_t i) {
        std::int32_t count = 0;
        for_each_neighbour(i, [&](std::int32_t) { ++count; });
        m_offsets[i + 1] = count;
    });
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
    backend::for_each(backend::Host{threads}, n, [&](std::size_t i) {
        auto k = static_cast<std::size_t>(m_offsets[i]);
        const std::int32_t oi = mapped ? m_history_map[i] : static_cast<std::int32_t>(i);
        for_each_neighbour(i, [&](std::int32_t j) {
            m_partners[k] = j;
            if (laws)
                m_contact_law[k] = ContactLaw{};
            else
                m_shear[k] = Vec3{};
            if (m_rolling_enabled) m_rolling[k] = Vec3{};
            if (have_history) {
                const std::int32_t oj = mapped ? m_history_map[static_cast<std::size_t>(j)] : j;
                const std::int32_t owner = std::min(oi, oj), other = std::max(oi, oj);
                for (std::int32_t e = old_offsets[static_cast<std::size_t>(owner)]; e < old_offsets[static_cast<std::size_t>(owner) + 1]; ++e) {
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
    });
    m_reference_position = particles.position;
    map_bond_contacts();

    // Mesh candidates: triangles within reach (radius + skin) of each particle.
    m_mesh_cand_offsets.assign(n + 1, 0);
    m_mesh_candidates.clear();
    if (!meshes.empty()) {
        std::vector<std::vector<std::int32_t>> per(n);
        backend::for_each(backend::Host{threads}, n, [&](std::size_t i) {
            const Real reach = rad[i] + skin;
            const Vec3 r3{reach, reach, reach};
            for (std::size_t w = 0; w < meshes.size(); ++w) {
                const MeshWall& m = meshes[w];
                if (!m.active) continue;
                m.for_each_candidate(x[i] - r3, x[i] + r3, [&](int t) {
                    const auto& tri = m.mesh.triangles[static_cast<std::size_t>(t)];
                    const auto cp = geometry::closest_point_on_triangle(x[i], m.mesh.vertices[static_cast<std::size_t>(tri[0])],
                                                                        m.mesh.vertices[static_cast<std::size_t>(tri[1])],
                                                                        m.mesh.vertices[static_cast<std::size_t>(tri[2])]);
                    if (norm2(cp.point - x[i]) <= reach * reach) per[i].push_back(static_cast<std::int32_t>((w << 24) | static_cast<std::size_t>(t)));
                });
            }
            std::sort(per[i].begin(), per[i].end());
            per[i].erase(std::unique(per[i].begin(), per[i].end()), per[i].end());
        });
        for (std::size_t i = 0; i < n; ++i) m_mesh_cand_offsets[i + 1] = m_mesh_cand_offsets[i] + static_cast<std::int32_t>(per[i].size());
        m_mesh_candidates.reserve(static_cast<std::size_t>(m_mesh_cand_offsets[n]));
        for (auto& v : per) m_mesh_candidates.insert(m_mesh_candidates.end(), v.begin(), v.end());
    }

    // Thread partition balanced on a deterministic cost model (candidate pairs, touching pairs
    // and wall contacts cost differently), never on timings, so results depend on `threads` only.
    {
        std::vector<std::int64_t> cost(n + 1, 0);
        backend::for_each(backend::Host{threads}, n, [&](std::size_t i) {
            std::int64_t c = 4 + 6 * m_wall_count[i] + (m_offsets[i + 1] - m_offsets[i]);
            for (std::int32_t k = m_offsets[i]; k < m_offsets[i + 1]; ++k) {
                const auto j = static_cast<std::size_t>(m_partners[static_cast<std::size_t>(k)]);
                const Real rs = rad[i] + rad[j];
                if (norm2(x[i] - x[j]) < rs * rs) c += 12;
            }
            cost[i + 1] = c;
        });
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
    m_thread_wall_scratch.resize(static_cast<std::size_t>(threads));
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
            if (m_partners[static_cast<std::size_t>(k)] == hi) {
                at[q].first = k;
                break;
            }
    }
    std::sort(at.begin(), at.end());
    std::vector<Bond> sorted(bonds.size());
    for (std::size_t q = 0; q < at.size(); ++q) sorted[q] = bonds[static_cast<std::size_t>(at[q].second)];
    bonds.swap(sorted);
    m_entry_bond.assign(m_partners.size(), -1);
    for (std::size_t q = 0; q < at.size(); ++q) {
        if (at[q].first < unlisted)
            m_entry_bond[static_cast<std::size_t>(at[q].first)] = static_cast<std::int32_t>(q);
        else if (!bonds[q].broken)
            m_unlisted_bonds.push_back(static_cast<std::int32_t>(q));
    }
}

void Solver::refresh_bonds() {
    if (!m_offsets.empty()) map_bond_contacts();
}

void Solver::update_thread_reach() {
    // Each thread's buffer only spans the later particles its pairs reach: [end of own range, reach).
    const auto threads = static_cast<int>(m_thread_begin.size()) - 1;
    m_thread_reach.assign(static_cast<std::size_t>(threads), 0);
    backend::for_each(backend::Host{threads}, threads, [&](int t) {
        const auto lo = static_cast<std::size_t>(m_thread_begin[static_cast<std::size_t>(t)]);
        const auto hi = static_cast<std::size_t>(m_thread_begin[static_cast<std::size_t>(t) + 1]);
        std::int32_t reach = static_cast<std::int32_t>(hi);
        for (auto k = static_cast<std::size_t>(m_offsets[lo]); k < static_cast<std::size_t>(m_offsets[hi]); ++k)
            reach = std::max(reach, m_partners[k] + 1);
        m_thread_reach[static_cast<std::size_t>(t)] = reach;
    });
}

}  // namespace talus::dem
