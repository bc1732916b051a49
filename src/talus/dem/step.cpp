// One step: velocity Verlet around the force passes, the bonds outside the list, anchors, local damping.
#include "talus/dem/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "talus/core/error.hpp"
#include <fmt/format.h>
#include "talus/backend/backend.hpp"
#include "talus/dem/integrator.hpp"
#include "talus/dem/solver_internal.hpp"

namespace talus::dem {

void Solver::compute_forces(bool kick) {
    ++m_force_pass;
    const Real half_dt = 0.5 * settings.dt;
    const int threads = settings.threads;
    const auto nt = static_cast<std::size_t>(threads);
    m_thread_plane_loads.assign(nt, std::vector<WallLoad>(planes.size()));
    m_thread_mesh_loads.assign(nt, std::vector<WallLoad>(meshes.size()));
    std::vector<Real> dwork(nt * 8, 0), fwork(nt * 8, 0);  // padded against false sharing
    refresh_wall_views();
    const Vec3 g = settings.gravity;
    const Real dt = settings.dt;
    const bool planar = settings.dimension == 2;
    // Three passes over virtual threads t = 0..threads-1 (the partition is fixed at rebuild, so
    // results depend on `threads`, never on how many OS threads OpenMP actually gives us).
    backend::for_each(backend::Host{threads}, threads, [&](int t) {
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
    });
    backend::for_each(backend::Host{threads}, threads, [&](int t) {
        // Wall forces go in the same pass: they only touch this thread's own particles.
        const std::int32_t lo = m_thread_begin[static_cast<std::size_t>(t)];
        const std::int32_t hi = m_thread_begin[static_cast<std::size_t>(t) + 1];
        pair_forces(t, lo, hi, kick, dwork[static_cast<std::size_t>(t) * 8], fwork[static_cast<std::size_t>(t) * 8]);
        wall_forces(lo, hi, t, dwork[static_cast<std::size_t>(t) * 8], fwork[static_cast<std::size_t>(t) * 8]);
    });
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
    const FinishForces finish{particles.force.data(),
                              particles.torque.data(),
                              particles.velocity.data(),
                              particles.angular_velocity.data(),
                              particles.mass.data(),
                              particles.inv_mass.data(),
                              particles.inv_inertia.data(),
                              particles.contact_class.data(),
                              particles.fixed.data(),
                              classes.data(),
                              g,
                              dt,
                              half_dt,
                              planar,
                              kick,
                              settings.rotation_frozen,
                              clumps.empty() ? nullptr : particles.body.data()};
    backend::for_each(backend::Host{threads}, threads, [&](int t) {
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
        for (std::int32_t i = lo; i < hi; ++i) finish(static_cast<std::size_t>(i), dw);
        // The seed's rule: the law is evaluated after the step, and its mu is used by the next.
        if (kick && m_particle_laws) update_particle_friction(static_cast<std::size_t>(lo), static_cast<std::size_t>(hi), false);
    });
    for (std::size_t t = 0; t < nt; ++t) {
        m_damping_work += dwork[t * 8];
        m_friction_work += fwork[t * 8];
    }
    if (!clumps.empty()) finish_clumps(kick);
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
    const Vec3 before = m_ground_force;
    m_ground_force = ground_reaction();
    if (kick) m_ground_impulse += half_dt * (before + m_ground_force);
}

Vec3 Solver::ground_reaction() {
    Vec3 f;
    for (const WallLoad& w : m_plane_loads) f += w.force;
    for (const WallLoad& w : m_mesh_loads) f += w.force;
    // A fixed particle's force less its weight is what the others (and the walls) put on it;
    // between two fixed particles, or a fixed one and a wall, the terms cancel.
    if (m_fixed_count < 0) m_fixed_count = static_cast<int>(std::count_if(particles.fixed.begin(), particles.fixed.end(), [](std::uint8_t x) { return (x & fixed_translation) != 0; }));
    if (m_fixed_count > 0) {
        const Particles& p = particles;
        const Vec3 g = settings.gravity;
        f += backend::reduce(
            backend::Host{settings.threads}, p.size(), Vec3{},
            [&](std::size_t i) { return (p.fixed[i] & fixed_translation) ? p.force[i] - p.mass[i] * g : Vec3{}; },
            [](const Vec3& a, const Vec3& b) { return a + b; });
    }
    // An anchor pulls its particle toward the ground point, and the ground toward the particle.
    for (const Anchor& a : anchors) {
        if (a.broken || a.tension <= 0) continue;
        const Vec3 d = a.ground - particles.position[static_cast<std::size_t>(a.i)];
        f -= (a.tension / norm(d)) * d;
    }
    return f;
}

void Solver::record_break(std::vector<BondBreak>& to, const Bond& b, const Vec3& where, int mode) const {
    to.push_back({m_time, where, particles.id[static_cast<std::size_t>(b.i)], particles.id[static_cast<std::size_t>(b.j)], mode});
}

/// The serial passes' Out: forces straight onto the particles, breaks into the solver's lists.
struct Solver::SerialForceOut {
    const Solver& solver;
    Vec3* force;
    Vec3* torque;
    std::vector<BondBreak>& breaks;
    std::int64_t& anchors_broken;
    void add(std::int32_t p, const Vec3& f, const Vec3& t, Real) {
        force[p] += f;
        torque[p] += t;
    }
    void add(std::int32_t p, const Vec3& f) { force[p] += f; }
    void bond_broke(const Bond& b, const Vec3& where, int mode) { solver.record_break(breaks, b, where, mode); }
    void anchor_broke() { ++anchors_broken; }
};

void Solver::bond_forces(bool advance) {
    SerialForceOut out{*this, particles.force.data(), particles.torque.data(), m_bond_breaks, m_anchors_broken};
    const UnlistedBondPass<SerialForceOut> pass{contact_bodies(), bonds.data(),           bond_params.data(), m_unlisted_bonds.data(),
                                                settings.dt,      m_time,                 settings.dimension, advance};
    backend::for_each(backend::Serial{}, m_unlisted_bonds.size(), [&](std::size_t k) { pass(k, out); });
}

void Solver::anchor_forces() {
    SerialForceOut out{*this, particles.force.data(), particles.torque.data(), m_bond_breaks, m_anchors_broken};
    const AnchorPass<SerialForceOut> pass{anchors.data(), particles.position.data(), m_time};
    backend::for_each(backend::Serial{}, anchors.size(), [&](std::size_t q) { pass(q, out); });
}

void Solver::step() {
    const std::size_t n = particles.size();
    const Real dt = settings.dt, half = 0.5 * dt;
    const Real trigger = 0.25 * settings.skin * settings.skin;  // (skin / 2)^2
    const bool planar = settings.dimension == 2;
    Particles& p = particles;
    // Half kick and drift; the reduction says whether any particle moved past half the skin.
    const KickDrift kick_drift{p.velocity.data(),
                               p.angular_velocity.data(),
                               p.position.data(),
                               p.path_length.data(),
                               p.force.data(),
                               p.torque.data(),
                               p.inv_mass.data(),
                               p.inv_inertia.data(),
                               m_reference_position.data(),
                               dt,
                               half,
                               trigger,
                               planar,
                               settings.rotation_frozen};
    bool need_rebuild = backend::for_each_any(backend::Host{settings.threads}, n, kick_drift);
    if (!clumps.empty()) need_rebuild = advance_clumps(trigger) || need_rebuild;
    m_time += dt;
    ++m_steps;
    update_walls();
    if (need_rebuild) {
        if (settings.domain) park_escapees();
        rebuild();  // rescales a density-scaled stage's inertia
    }
    else if (settings.density_scaled && m_steps % density_scaling_interval == 0) scale_inertia();
    compute_forces(true);
    for (const Trouble& t : m_thread_trouble) {
        if (t.overlap <= 0) continue;
        const auto& ps = particles;
        throw SimulationError(
            fmt::format("at t = {:.6g} s particles {} and {} overlap by {:.3g} m, more than the smaller radius ({:.3g} m): the time step "
                        "is too large for the contact stiffness or the particles are driven together too fast; reduce dt or dt_safety",
                        m_time, ps.id[static_cast<std::size_t>(t.i)], ps.id[static_cast<std::size_t>(t.j)], t.overlap,
                        std::min(ps.radius[static_cast<std::size_t>(t.i)], ps.radius[static_cast<std::size_t>(t.j)])));
    }
}

}  // namespace talus::dem
