// The neighbour build (neighbour_pass.hpp's kernels through backend/): the list (CSR, with contact
// history), the mesh candidates, bonds mapped onto list entries, and the threads' partition.
#include "talus/dem/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "talus/core/error.hpp"
#include "talus/backend/backend.hpp"
#include "talus/dem/neighbour_pass.hpp"
#include "talus/dem/solver_internal.hpp"

namespace talus::dem {

void Solver::rebuild() {
    ++m_rebuilds;
    const std::size_t n = particles.size();
    const int threads = settings.threads;
    const backend::Host exec{threads};
    if (n == 0) return;
    Particles& p = particles;
    const ParticleExtent extent = backend::reduce(exec, n, ParticleExtent{}, ExtentOf{p.position.data(), p.radius.data()}, ExtentUnion{});
    if (!extent.finite) throw SimulationError("a particle position became NaN or infinite; the time step is probably too large");
    // Cells at least one interaction range wide; coarser if particles are spread very far apart.
    geometry::CellList& cells = m_cells;
    cells.set_grid(geometry::CellGrid(extent.lo, extent.hi, 2 * extent.rmax + settings.skin, 2.0 * static_cast<double>(n) + 64, 1.26));
    m_cell_of.resize(n);
    backend::for_each(exec, n, CellOfParticle{cells.grid(), p.position.data(), m_cell_of.data()});
    // Stable sort by cell: particles that are near in space become near in memory.
    cells.file(exec, n, [this](std::size_t i) { return m_cell_of[i]; });
    const std::vector<std::int32_t>& order = cells.items();  // order[new] = old
    // The particle arrays are put in cell order only every reorder_interval rebuilds: between
    // rebuilds a particle moves less than half the skin, so locality decays slowly, and the
    // permutation is the costliest part of a rebuild. Otherwise cells index the arrays through
    // the list's items. m_rebuilds is checkpointed, so the schedule resumes identically.
    constexpr std::int64_t reorder_interval = 8;
    const bool reorder = (m_rebuilds - 1) % reorder_interval == 0;
    m_history_map.clear();  // new index -> index in the old list; empty = same
    if (reorder) {
        p.permute(order, threads);
        m_cell_of = cells.sorted_cells();
        // Wall-contact slots follow their particles.
        m_scratch_key.resize(m_wall_key.size());
        m_scratch_shear.resize(m_wall_shear.size());
        m_scratch_rolling.resize(m_wall_rolling.size());
        m_scratch_overlap.resize(m_wall_overlap.size());
        m_scratch_slip.resize(m_wall_slip.size());
        m_scratch_mu.resize(m_wall_mu.size());
        m_scratch_held.resize(m_wall_held.size());
        m_scratch_count.resize(n);
        const WallSlotArrays from{m_wall_key.data(), m_wall_shear.data(), m_wall_rolling.data(), m_wall_overlap.data(),
                                  m_wall_slip.data(), m_wall_mu.data(),    m_wall_count.data(), m_hold ? m_wall_held.data() : nullptr};
        const WallSlotArrays to{m_scratch_key.data(),     m_scratch_shear.data(), m_scratch_rolling.data(), m_scratch_overlap.data(),
                                m_scratch_slip.data(),    m_scratch_mu.data(),    m_scratch_count.data(), m_hold ? m_scratch_held.data() : nullptr};
        backend::for_each(exec, n, GatherWallSlots{from, to, order.data(), static_cast<std::size_t>(m_wall_slots), m_contact_laws, m_rolling_enabled});
        m_wall_key.swap(m_scratch_key);
        m_wall_shear.swap(m_scratch_shear);
        m_wall_rolling.swap(m_scratch_rolling);
        m_wall_overlap.swap(m_scratch_overlap);
        m_wall_slip.swap(m_scratch_slip);
        m_wall_mu.swap(m_scratch_mu);
        m_wall_held.swap(m_scratch_held);
        m_wall_count.swap(m_scratch_count);
        if (!bonds.empty() || !anchors.empty() || !clumps.empty()) {
            std::vector<std::int32_t> new_index(n);
            backend::for_each(exec, n, InvertPermutation{order.data(), new_index.data()});
            backend::for_each(exec, bonds.size(), RenumberBonds{new_index.data(), bonds.data()});
            backend::for_each(exec, anchors.size(), RenumberParticle<Anchor>{new_index.data(), anchors.data()});
            for (Clump& c : clumps)
                for (std::int32_t& i : c.members) i = new_index[static_cast<std::size_t>(i)];
            if (!clumps.empty()) order_clumps();
        }
        m_history_map.assign(order.begin(), order.end());
        cells.number_items_by_slot();  // the arrays are in cell order now
    }
    const std::int64_t max_id = backend::reduce(
        exec, n, std::int64_t{-1}, [&p](std::size_t i) { return p.id[i]; }, [](std::int64_t a, std::int64_t b) { return a > b ? a : b; });
    m_index_of_id.assign(std::max<std::size_t>(n, static_cast<std::size_t>(max_id + 1)), -1);
    backend::for_each(exec, n, IndexIds{p.id.data(), m_index_of_id.data()});

    // New half list (j > i) from the 27 surrounding cells, counted, scanned, filled; history
    // moves over by particle pair. The previous list stays in m_old_* (its memory is reused).
    m_old_offsets.swap(m_offsets);
    m_old_partners.swap(m_partners);
    m_old_shear.swap(m_shear);
    m_old_rolling.swap(m_rolling);
    m_old_contact_law.swap(m_contact_law);
    m_old_held.swap(m_held);
    const NeighbourSearch search{cells.view(), m_cell_of.data(), p.position.data(), p.radius.data(), settings.skin,
                                 clumps.empty() ? nullptr : p.body.data()};
    m_offsets.resize(n + 1);
    m_offsets[n] = 0;
    backend::for_each(exec, n, CountNeighbours{search, m_offsets.data()});
    backend::exclusive_scan(exec, m_offsets.data(), n + 1, m_offsets.data(), std::int32_t{0});
    const auto entries = static_cast<std::size_t>(m_offsets[n]);
    m_partners.resize(entries);
    // Every entry is written by the fill: no zero fill. The other layout's array is left empty.
    const bool laws = m_contact_laws;  // the springs are in m_contact_law (place_shear_springs)
    if (laws) {
        m_contact_law.resize(entries);
        m_shear.clear();
    } else {
        m_shear.resize(entries);
        m_contact_law.clear();
    }
    if (m_rolling_enabled) m_rolling.resize(entries);
    if (m_hold) m_held.resize(entries);
    const bool have_history = !m_old_partners.empty();
    const ListHistory old{have_history ? m_old_offsets.data() : nullptr,
                          m_old_partners.data(),
                          m_old_shear.data(),
                          m_old_contact_law.data(),
                          m_old_rolling.data(),
                          m_history_map.empty() ? nullptr : m_history_map.data(),
                          m_old_held.data()};
    backend::for_each(exec, n,
                      FillNeighbours{search, m_offsets.data(), m_partners.data(), m_shear.data(), laws ? m_contact_law.data() : nullptr,
                                     m_rolling_enabled ? m_rolling.data() : nullptr, old, m_hold ? m_held.data() : nullptr});
    m_reference_position = p.position;
    map_bond_contacts();
    find_mesh_candidates();
    if (settings.density_scaled) scale_inertia();  // the new list's possible contacts

    // Thread partition balanced on a deterministic cost model, never on timings, so that
    // results depend on `threads` only.
    {
        std::vector<std::int64_t> cost(n + 1, 0);
        backend::for_each(exec, n, RowCost{m_offsets.data(), m_partners.data(), p.position.data(), p.radius.data(), m_wall_count.data(), cost.data()});
        backend::exclusive_scan(exec, cost.data(), n + 1, cost.data(), std::int64_t{0});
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

void Solver::find_mesh_candidates() {
    const std::size_t n = particles.size();
    const backend::Host exec{settings.threads};
    m_mesh_cand_offsets.assign(n + 1, 0);
    m_mesh_candidates.clear();
    if (meshes.empty()) return;
    std::vector<MeshSource> sources(meshes.size());
    for (std::size_t w = 0; w < meshes.size(); ++w) sources[w] = {meshes[w].search(), meshes[w].active};
    const MeshCandidates search{particles.position.data(), particles.radius.data(), settings.skin, sources.data(), static_cast<int>(sources.size())};
    // Rows bounded above by the broad phase's offers, filled, then compacted to their lengths.
    std::vector<std::int32_t> bound(n + 1, 0);
    backend::for_each(exec, n, CountMeshCandidates{search, bound.data()});
    backend::exclusive_scan(exec, bound.data(), n + 1, bound.data(), std::int32_t{0});
    std::vector<std::int32_t> rows(static_cast<std::size_t>(bound[n]));
    backend::for_each(exec, n, FillMeshCandidates{search, bound.data(), rows.data(), m_mesh_cand_offsets.data()});
    backend::exclusive_scan(exec, m_mesh_cand_offsets.data(), n + 1, m_mesh_cand_offsets.data(), std::int32_t{0});
    m_mesh_candidates.resize(static_cast<std::size_t>(m_mesh_cand_offsets[n]));
    backend::for_each(exec, n, CompactRows{bound.data(), rows.data(), m_mesh_cand_offsets.data(), m_mesh_candidates.data()});
}

void Solver::map_bond_contacts() {
    m_entry_bond.clear();
    m_unlisted_bonds.clear();
    if (bonds.empty()) return;
    const backend::Host exec{settings.threads};
    const std::size_t nb = bonds.size();
    // Each bond's list entry; the bonds are then put in list order (stably), so that the force
    // pass reads them front to back.
    const auto unlisted = static_cast<std::int32_t>(m_partners.size());
    std::vector<std::int32_t> entry(nb), order(nb);
    backend::for_each(exec, nb, FindBondEntry{bonds.data(), m_offsets.data(), m_partners.data(), unlisted, entry.data()});
    std::iota(order.begin(), order.end(), 0);
    backend::sort_by_key(exec, entry.data(), order.data(), nb, unlisted + 1);
    std::vector<Bond> sorted(nb);
    backend::for_each(exec, nb, backend::Gather<Bond>{bonds.data(), order.data(), sorted.data()});
    bonds.swap(sorted);
    m_entry_bond.assign(m_partners.size(), -1);
    std::vector<std::int32_t> flag(nb + 1, 0), place(nb + 1);
    backend::for_each(exec, nb, MarkBondEntries{bonds.data(), entry.data(), unlisted, m_entry_bond.data(), flag.data()});
    backend::exclusive_scan(exec, flag.data(), nb + 1, place.data(), std::int32_t{0});
    m_unlisted_bonds.resize(static_cast<std::size_t>(place[nb]));
    backend::for_each(exec, nb, CompactFlagged{flag.data(), place.data(), m_unlisted_bonds.data()});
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
