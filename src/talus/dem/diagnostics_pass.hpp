#pragma once
// What the observers ask of the DEM state (energies, contact counts, the unbalanced force ratio,
// per-particle fields), as TALUS_HD functors over plain views like the force passes. Each visits
// one particle's row: its body terms, its touching list entries, its wall contacts. A term that
// belongs to two particles (a field's sum) goes to Out::add(p, ...), as the pair pass's forces.
// diagnostics.cpp runs them serially in particle order, so that a figure is the same sum, bit
// for bit, whatever the thread count: they run once an output interval, not every step.
#include <cmath>
#include <cstdint>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"
#include "talus/dem/contact_models.hpp"
#include "talus/dem/linear_contact.hpp"
#include "talus/dem/pair_pass.hpp"
#include "talus/dem/parallel_bond.hpp"
#include "talus/dem/particles.hpp"

namespace talus::dem {

/// The contacts as the diagnostics read them: the list with its springs, the wall slots.
struct ContactState {
    ContactBodies body;
    const std::int32_t* offsets;
    const std::int32_t* partners;
    const Vec3* shear;              // per entry, when contact_law is null
    const ContactLaw* contact_law;  // per entry while a contact-mode law is in use
    const std::int64_t* slot_key;
    const Vec3* slot_shear;
    const Real* slot_overlap;
    const Real* slot_mu;  // with contact-mode laws
    const std::uint8_t* slot_count;
    int slots;
    const std::int32_t* class_of_wall;  // per wall, planes first: the wall of slot key k is k >> 40
    const ContactParams* contact_table;
    std::int32_t classes;

    TALUS_HD const ContactParams& params(std::int32_t a, std::int32_t b) const { return contact_table[a * classes + b]; }
    /// The springs of i's contact with j at this overlap, or with a wall of this class.
    TALUS_HD Springs pair_springs(std::int32_t i, std::int32_t j, Real overlap) const {
        return contact_springs(params(body.contact_class[i], body.contact_class[j]), overlap, body.radius[i], body.radius[j]);
    }
    TALUS_HD Springs wall_springs(std::int32_t i, std::int32_t wall_class, Real overlap) const {
        return contact_springs(params(body.contact_class[i], wall_class), overlap, body.radius[i], 0);
    }
    TALUS_HD const Vec3& spring(std::int32_t k) const { return contact_law ? contact_law[k].shear : shear[k]; }
    /// pair(j, k, overlap) for i's touching list entries k (by the positions now), then
    /// wall(slot, wall class) for its wall contacts.
    template <class Pair, class Wall>
    TALUS_HD void for_each_contact(std::int32_t i, Pair&& pair, Wall&& wall) const {
        for (std::int32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
            const std::int32_t j = partners[k];
            const Real overlap = body.radius[i] + body.radius[j] - norm(body.position[i] - body.position[j]);
            if (overlap > 0) pair(j, k, overlap);
        }
        for (int s = 0; s < slot_count[i]; ++s) {
            const std::int64_t slot = static_cast<std::int64_t>(i) * slots + s;
            wall(slot, class_of_wall[slot_key[slot] >> 40]);
        }
    }
};

/// Energy figures [J] the passes add into (Energy's terms without the dissipated ones).
struct EnergySums {
    Real kinetic = 0, potential = 0, elastic = 0;
};

/// A particle's kinetic and potential energy and its contacts' elastic energy (a contact
/// between particles counts once, in the row of its lower index).
struct ParticleEnergy {
    ContactState c;
    const Real* inertia;
    Vec3 gravity;
    const std::int32_t* body = nullptr;  // with clumps: a member's motion is its clump's energy (Solver::energy adds it)
    TALUS_HD void operator()(EnergySums& e, std::int32_t i) const {
        const ContactBodies& b = c.body;
        if (!body || body[i] < 0) {
            e.kinetic += 0.5 * b.mass[i] * norm2(b.velocity[i]) + 0.5 * inertia[i] * norm2(b.angular_velocity[i]);
            e.potential -= b.mass[i] * dot(gravity, b.position[i]);
        }
        c.for_each_contact(
            i, [&](std::int32_t j, std::int32_t k, Real overlap) { e.elastic += LinearContact::elastic_energy(c.pair_springs(i, j, overlap), overlap, c.spring(k)); },
            [&](std::int64_t slot, std::int32_t wall_class) {
                const Real overlap = c.slot_overlap[slot];
                e.elastic += LinearContact::elastic_energy(c.wall_springs(i, wall_class, overlap), overlap, c.slot_shear[slot]);
            });
    }
};

/// An intact bond's elastic energy.
struct BondEnergy {
    const Bond* bonds;
    const ParallelBond::Params* bond_params;
    const Real* radius;
    int dimension;
    TALUS_HD void operator()(EnergySums& e, std::size_t q) const {
        const Bond& b = bonds[q];
        if (b.broken) return;
        const auto sec = ParallelBond::section(bond_params[b.params], radius[b.i], radius[b.j], dimension);
        e.elastic += ParallelBond::elastic_energy(sec, b.state);
    }
};

/// The terms of PFC's unbalanced force ratio: the unbalanced force of free particles, and the
/// elastic normal force of touching particle pairs (walls excluded) and of intact bonds.
struct UnbalancedSums {
    Real unbalanced = 0, contact = 0;
    std::int64_t free = 0, contacts = 0;
};
struct ParticleUnbalance {
    ContactState c;
    const Vec3* force;
    const std::uint8_t* fixed;
    const std::int32_t* body = nullptr;  // with clumps: a member's force is part of its clump's (Solver adds that)
    TALUS_HD void operator()(UnbalancedSums& u, std::int32_t i) const {
        if (!(fixed[i] & fixed_translation) && (!body || body[i] < 0)) {
            u.unbalanced += norm(force[i]);
            ++u.free;
        }
        c.for_each_contact(
            i,
            [&](std::int32_t j, std::int32_t, Real overlap) {
                u.contact += c.pair_springs(i, j, overlap).normal * overlap;
                ++u.contacts;
            },
            [](std::int64_t, std::int32_t) {});
    }
};
struct BondUnbalance {
    const Bond* bonds;
    TALUS_HD void operator()(UnbalancedSums& u, std::size_t q) const {
        if (bonds[q].broken) return;
        u.contact += std::fabs(bonds[q].state.normal_force);
        ++u.contacts;
    }
};

/// Particle-particle contacts that overlap now.
struct TouchingPairs {
    ContactState c;
    TALUS_HD void operator()(std::int64_t& count, std::int32_t i) const {
        const ContactBodies& b = c.body;
        for (std::int32_t k = c.offsets[i]; k < c.offsets[i + 1]; ++k) {
            const std::int32_t j = c.partners[k];
            const Real rs = b.radius[i] + b.radius[j];
            if (norm2(b.position[i] - b.position[j]) < rs * rs) ++count;
        }
    }
};

/// The elastic normal forces (the springs' normal x overlap) on each particle, to Out::add(p, force).
template <class Out>
struct NormalForceSums {
    ContactState c;
    TALUS_HD void operator()(std::int32_t i, Out& out) const {
        c.for_each_contact(
            i,
            [&](std::int32_t j, std::int32_t, Real overlap) {
                const Real f = c.pair_springs(i, j, overlap).normal * overlap;
                out.add(i, f);
                out.add(j, f);
            },
            [&](std::int64_t slot, std::int32_t wall_class) {
                const Real overlap = c.slot_overlap[slot] > 0 ? c.slot_overlap[slot] : 0;
                out.add(i, c.wall_springs(i, wall_class, overlap).normal * overlap);
            });
    }
};

/// The friction of each contact under a contact-mode law at the last pass, to Out::add(p, mu)
/// for both its bodies (a mean is taken from the sums and counts).
template <class Out>
struct ContactFrictionSums {
    ContactState c;
    const PairLaw* pair_law;  // per class pair
    std::uint64_t pass;       // the last force pass
    TALUS_HD void operator()(std::int32_t i, Out& out) const {
        const std::int32_t ci = c.body.contact_class[i];
        for (std::int32_t k = c.offsets[i]; k < c.offsets[i + 1]; ++k) {
            const std::int32_t j = c.partners[k];
            if (!pair_law[ci * c.classes + c.body.contact_class[j]].contact) continue;
            const ContactLaw& law = c.contact_law[k];
            if (law.pass != pass || law.mu != law.mu) continue;  // not touching (NaN: not evaluated)
            out.add(i, law.mu);
            out.add(j, law.mu);
        }
        for (int s = 0; s < c.slot_count[i]; ++s) {
            const std::int64_t slot = static_cast<std::int64_t>(i) * c.slots + s;
            if (!pair_law[ci * c.classes + c.class_of_wall[c.slot_key[slot] >> 40]].contact || c.slot_mu[slot] != c.slot_mu[slot]) continue;
            out.add(i, c.slot_mu[slot]);
        }
    }
};

}  // namespace talus::dem
