// What observers ask of the solver: fields, energies, contact counts, the unbalanced force ratio.
#include "talus/dem/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "talus/dem/solver_internal.hpp"

namespace talus::dem {

using detail::infinity;
using detail::mean_normal_stress;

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
                const Real mu = c.mu;                                      // the law at the last pass
                sum[i] += mu;
                sum[j] += mu;
                ++count[i];
                ++count[j];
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
        if (!std::isnan(p.friction[i]))
            out[i] = p.friction[i];
        else if (count[i] > 0)
            out[i] = sum[i] / count[i];
        else
            out[i] = contact_params(c, c).friction;
    }
    return out;
}

Energy Solver::energy() const {
    Energy e;
    const std::size_t n = particles.size();
    for (std::size_t i = 0; i < n; ++i) {
        e.kinetic += 0.5 * particles.mass[i] * norm2(particles.velocity[i]) + 0.5 * particles.inertia[i] * norm2(particles.angular_velocity[i]);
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

}  // namespace talus::dem
