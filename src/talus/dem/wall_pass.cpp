// The wall pass (wall_pass.hpp) over one thread's particles, and the wall-contact slots that grow when a particle needs more.
#include "talus/dem/solver.hpp"

#include <algorithm>
#include <limits>

#include "talus/core/error.hpp"
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include "talus/dem/solver_internal.hpp"

namespace talus::dem {

void Solver::wall_forces(std::int32_t lo, std::int32_t hi, int thread, Real& damping_work, Real& friction_work) {
    WallArrays arrays{.body = contact_bodies(),
                      .force = particles.force.data(),
                      .torque = particles.torque.data(),
                      .normal_sum = m_particle_laws ? m_normal_sum.data() : nullptr,
                      .planes = m_plane_views.data(),
                      .plane_count = static_cast<int>(m_plane_views.size()),
                      .meshes = m_mesh_views.data(),
                      .mesh_count = static_cast<int>(m_mesh_views.size()),
                      .mesh_cand_offsets = m_mesh_cand_offsets.data(),
                      .mesh_candidates = m_mesh_candidates.data(),
                      .slot_key = m_wall_key.data(),
                      .slot_shear = m_wall_shear.data(),
                      .slot_rolling = m_wall_rolling.data(),
                      .slot_overlap = m_wall_overlap.data(),
                      .slot_slip = m_wall_slip.data(),
                      .slot_mu = m_wall_mu.data(),
                      .slot_count = m_wall_count.data(),
                      .slots = m_wall_slots,
                      .contact_table = contact_table.data(),
                      .classes = class_count(),
                      .pair_law = m_pair_law.empty() ? nullptr : m_pair_law.data(),
                      .dt = settings.dt,
                      .rolling_enabled = m_rolling_enabled,
                      .contact_laws = m_contact_laws,
                      .particle_laws = m_particle_laws,
                      .slot_held = m_hold ? m_wall_held.data() : nullptr,
                      .new_mu = m_new_mu};
    set_fast_planes(arrays);  // the fast-plane arrays left out above
    // One thread's particles: the walls' loads in its own sums, the contact-mode laws in
    // batches (evaluated between particles, once a particle's slots are in place), contacts
    // beyond the slots parked for grow_wall_slots().
    struct HostWallOut {
        const Solver& solver;
        WallLoad* plane_loads;
        WallLoad* mesh_loads;
        int plane_count;
        LawBatch& batch;
        Real* slot_slip;
        Real* slot_mu;
        std::vector<WallOverflow>& overflow;
        Real damping_work, friction_work;

        void wall_load(int wall, const Vec3& force, const Vec3& point) {
            WallLoad& load = wall < plane_count ? plane_loads[wall] : mesh_loads[wall - plane_count];
            load.force -= force;
            load.moment -= cross(point, force);
        }
        void queue_law(std::size_t slot, std::int32_t model, Real slip, const Vec3& vt, Real normal_force, Real r_min) {
            solver.queue_law(batch, slot, model, slip, vt, normal_force, r_min);
        }
        void evaluate_law(std::int32_t model, Real slip, const Vec3& vt, Real normal_force, Real r_min, Real& slip_out, Real& mu_out) {
            LawBatch one;  // uninitialised arrays: cheap, and a parked contact is rare
            solver.queue_law(one, 0, model, slip, vt, normal_force, r_min);
            solver.evaluate_law_batch(one);  // lane by lane as a full batch: the same result
            slip_out = one.slip[0];
            mu_out = one.mu[0];
        }
        void evaluate_queued() {
            solver.evaluate_law_batch(batch);
            for (std::size_t q = 0; q < batch.size; ++q) {
                slot_slip[static_cast<std::size_t>(batch.entry[q])] = batch.slip[q];
                slot_mu[static_cast<std::size_t>(batch.entry[q])] = batch.mu[q];
            }
            batch.size = 0;
        }
        void park(std::int32_t i, int slot, const WallSlot& contact) {
            // One record says that particle i has more than max_wall_slots (grow_wall_slots() stops the run).
            if (slot == max_wall_slots && !overflow.empty() && overflow.back().particle == i && overflow.back().slot == max_wall_slots) return;
            overflow.push_back({i, slot, contact});
        }
    };
    const auto t = static_cast<std::size_t>(thread);
    HostWallOut out{*this,
                    m_thread_plane_loads[t].data(),
                    m_thread_mesh_loads[t].data(),
                    arrays.plane_count,
                    m_thread_law_batch[2 * t + 1],
                    m_wall_slip.data(),
                    m_wall_mu.data(),
                    m_thread_wall_overflow[t],
                    damping_work,
                    friction_work};
    const WallPass<HostWallOut> pass{arrays};
    WallScratch& scratch = m_thread_wall_scratch[t];
    const auto slots = static_cast<std::size_t>(m_wall_slots);
    for (std::int32_t i = lo; i < hi; ++i) {
        pass(i, out, scratch);
        // Between particles, once this one's slots are in place; room for the next one's.
        if (out.batch.size + slots > LawBatch::capacity) out.evaluate_queued();
    }
    if (out.batch.size > 0) out.evaluate_queued();
    damping_work = out.damping_work;
    friction_work = out.friction_work;
}

void Solver::refresh_wall_views() {
    m_plane_views.resize(planes.size());
    for (std::size_t w = 0; w < planes.size(); ++w) m_plane_views[w] = {planes[w].point, planes[w].normal, planes[w].contact_class, planes[w].active};
    m_mesh_views.resize(meshes.size());
    for (std::size_t w = 0; w < meshes.size(); ++w) {
        const geometry::TriangleMesh& m = meshes[w].mesh;
        m_mesh_views[w] = {m.vertices.data(), m.triangles.data(), m.triangle_edges.data(), meshes[w].contact_class, meshes[w].active};
    }
}

void Solver::grow_wall_slots() {
    int needed = m_wall_slots;
    const WallOverflow* worst = nullptr;
    for (const auto& parked : m_thread_wall_overflow)
        for (const WallOverflow& o : parked)
            if (o.slot + 1 > needed) {
                needed = o.slot + 1;
                worst = &o;
            }
    if (needed > max_wall_slots) {
        const std::int64_t id = particles.id[static_cast<std::size_t>(worst->particle)];
        for (auto& parked : m_thread_wall_overflow) parked.clear();
        throw SimulationError(
            fmt::format("at t = {:.6g} s particle {} touches more than {} wall features at once, the most a particle can hold: "
                        "the mesh or terrain is much finer than the particles; expected facets at least about a radius across "
                        "(terrain.cell_size, a coarser STL) or smaller particles",
                        m_time, id, max_wall_slots));
    }
    const auto old_w = static_cast<std::size_t>(m_wall_slots);
    const auto new_w = static_cast<std::size_t>(std::min(max_wall_slots, std::max(needed, 2 * m_wall_slots)));
    const std::size_t n = particles.size();
    auto widen = [&](auto& v, auto fill) {
        if (v.empty()) return;
        std::remove_reference_t<decltype(v)> wide(n * new_w, fill);
        for (std::size_t i = 0; i < n; ++i)
            std::copy_n(v.begin() + static_cast<std::ptrdiff_t>(i * old_w), old_w, wide.begin() + static_cast<std::ptrdiff_t>(i * new_w));
        v.swap(wide);
    };
    widen(m_wall_key, std::int64_t{-1});
    widen(m_wall_shear, Vec3{});
    widen(m_wall_rolling, Vec3{});
    widen(m_wall_overlap, Real{0});
    widen(m_wall_slip, Real{0});
    widen(m_wall_mu, std::numeric_limits<Real>::quiet_NaN());
    widen(m_wall_held, std::uint8_t{0});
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
            if (!m_wall_held.empty()) m_wall_held[slot] = o.contact.held;
            auto& count = m_wall_count[static_cast<std::size_t>(o.particle)];
            count = static_cast<std::uint8_t>(std::max<int>(count, o.slot + 1));
        }
        parked.clear();
    }
    spdlog::debug("wall contacts: {} slots per particle (a particle touched {} features)", new_w, needed);
}

}  // namespace talus::dem
