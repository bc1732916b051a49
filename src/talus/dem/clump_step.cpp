// Clumps in the step: built from member spheres, moved as rigid bodies around the force pass
// (velocity Verlet for the centroid, the symplectic free rotation of rigid_body.hpp between
// the half kicks of the angular momentum), their members placed on them.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "talus/backend/backend.hpp"
#include "talus/dem/solver.hpp"

namespace talus::dem {

std::size_t Solver::add_clump(const std::vector<ClumpMember>& members, Real density, const Vec3& velocity, std::int32_t material,
                              std::int32_t group, std::int32_t contact_class, std::optional<Real> volume) {
    if (settings.dimension != 3) throw std::invalid_argument("clumps are 3D only: a 2D model takes bonded disks instead");
    if (!(density > 0)) throw std::invalid_argument(fmt::format("a clump's density must be > 0, got {}", density));
    if (volume && !(*volume > 0)) throw std::invalid_argument(fmt::format("a clump's volume must be > 0, got {}", *volume));
    const UnionProperties u = clump_properties(members);
    Clump c;
    c.volume = volume.value_or(u.volume);
    c.mass = density * c.volume;
    c.moments = (volume ? density * (*volume / u.volume) : density) * u.principal_moments;
    c.position = c.initial_position = u.centroid;
    c.velocity = velocity;
    c.orientation = u.orientation;
    c.contact_class = contact_class;
    const std::size_t index = clumps.size(), first = particles.size();
    c.id = static_cast<std::int64_t>(first);
    Particles& p = particles;
    p.resize(first + members.size());
    for (std::size_t k = 0; k < members.size(); ++k) {
        const std::size_t i = first + k;
        p.body[i] = static_cast<std::int32_t>(index);
        p.set_solid(i, members[k].radius, density, 3, false);  // the member's own mass: its contacts' damping
        p.position[i] = p.initial_position[i] = members[k].centre;
        p.velocity[i] = velocity;
        p.material[i] = material;
        p.group[i] = group;
        p.contact_class[i] = contact_class;
        p.id[i] = static_cast<std::int64_t>(i);
        c.members.push_back(static_cast<std::int32_t>(i));
        c.offsets.push_back(c.orientation.unrotate(members[k].centre - c.position));
    }
    clumps.push_back(std::move(c));
    return index;
}

void Solver::move_members(const Clump& c, bool place) {
    Particles& p = particles;
    const Vec3 w = c.angular_velocity();
    for (std::size_t k = 0; k < c.members.size(); ++k) {
        const auto i = static_cast<std::size_t>(c.members[k]);
        if (place) p.position[i] = c.position + c.orientation.rotate(c.offsets[k]);
        p.velocity[i] = c.velocity + cross(w, p.position[i] - c.position);
        p.angular_velocity[i] = w;
    }
}

void Solver::order_clumps() {
    m_clump_order.resize(clumps.size());
    for (std::size_t b = 0; b < clumps.size(); ++b) m_clump_order[b] = static_cast<std::int32_t>(b);
    auto first = [&](std::int32_t b) { return *std::min_element(clumps[static_cast<std::size_t>(b)].members.begin(), clumps[static_cast<std::size_t>(b)].members.end()); };
    std::sort(m_clump_order.begin(), m_clump_order.end(), [&](std::int32_t a, std::int32_t b) { return first(a) < first(b); });
}

bool Solver::advance_clumps(Real trigger) {
    const Real dt = settings.dt, half = 0.5 * dt;
    if (m_clump_order.size() != clumps.size()) order_clumps();
    // Each clump writes only its own members: in parallel, the same result for any thread count
    // (and any order: the clumps are visited by where their members lie, so that two threads
    // seldom write to one cache line of the particle arrays).
    return backend::for_each_any(backend::Host{settings.threads}, clumps.size(), [&](std::size_t k) {
        Clump& c = clumps[static_cast<std::size_t>(m_clump_order[k])];
        if (particles.fixed[static_cast<std::size_t>(c.members.front())] & fixed_left_domain) return false;  // parked: it stays
        c.velocity += (half / c.mass) * c.force;
        c.position += dt * c.velocity;
        if (settings.rotation_frozen) {
            c.momentum = Vec3{};  // a stage's fix_rotation: no clump turns, as no particle spins
        } else {
            c.momentum += half * c.torque;
            Vec3 pi = c.orientation.unrotate(c.momentum);
            rotate_freely(c.orientation, pi, c.inverse_moments(), dt);
            c.momentum = c.orientation.rotate(pi);
        }
        move_members(c, true);
        bool moved = false;
        for (const std::int32_t i : c.members)
            moved = moved || norm2(particles.position[static_cast<std::size_t>(i)] - m_reference_position[static_cast<std::size_t>(i)]) > trigger;
        return moved;
    });
}

void Solver::finish_clumps(bool kick) {
    const Particles& p = particles;
    const Real half = 0.5 * settings.dt;
    m_clump_damping.resize(clumps.size());
    if (m_clump_order.size() != clumps.size()) order_clumps();
    backend::for_each(backend::Host{settings.threads}, clumps.size(), [&](std::size_t k) {
        const auto b = static_cast<std::size_t>(m_clump_order[k]);
        Clump& c = clumps[b];
        if (p.fixed[static_cast<std::size_t>(c.members.front())] & fixed_left_domain) {
            m_clump_damping[b] = 0;
            return;
        }
        Vec3 f = c.mass * settings.gravity, m;
        for (const std::int32_t i : c.members) {
            const auto q = static_cast<std::size_t>(i);
            f += p.force[q];
            m += p.torque[q] + cross(p.position[q] - c.position, p.force[q]);
        }
        // PFC local damping on the body, as FinishForces on a particle.
        Real work = 0;
        const Real alpha = classes[static_cast<std::size_t>(c.contact_class)].local_damping;
        if (alpha > 0) {
            const Vec3 w = c.angular_velocity();
            for (int a = 0; a < 3; ++a) {
                damp_component(alpha, f[a], c.velocity[a], settings.dt, work);
                if (!settings.rotation_frozen) damp_component(alpha, m[a], w[a], settings.dt, work);
            }
        }
        m_clump_damping[b] = work;
        c.force = f;
        c.torque = m;
        if (kick) {
            c.velocity += (half / c.mass) * f;
            if (!settings.rotation_frozen) c.momentum += half * m;
            move_members(c, false);
        }
    });
    for (const Real work : m_clump_damping) m_damping_work += work;  // in clump order: deterministic
}

}  // namespace talus::dem
