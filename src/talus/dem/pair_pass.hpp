#pragma once
// The particle-particle pass as a TALUS_HD functor over plain views (pointers and scalars: no
// std::vector, std::string, std::visit or allocation inside), so that the same code runs in the
// host step and compiles into CUDA kernels. PairPass<Out> visits one particle's row of the half
// neighbour list: its contacts, the bonds of listed pairs, and the contact-mode friction laws'
// inputs. Where a row's results go is Out's business: the host's (pair_pass.cpp) buffers forces
// on later threads' particles and batches the laws; a device Out adds with atomics.
//
// Out provides:
//   add(p, force, torque, normal)         force and torque on particle p; normal: the normal
//                                         force sum of particle-mode laws (only when
//                                         PairArrays::normal_sums)
//   queue_law(entry, model, slip, v_t, normal_force, r_min)   a contact-mode law's inputs
//   bond_broke(bond, where, mode)         a bond broke this pass (rare)
//   excess_overlap(overlap, i, j)         an overlap beyond the smaller radius (unstable step)
//   damping_work, friction_work           Real members the pass adds to
#include <cmath>
#include <cstdint>
#include <limits>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"
#include "talus/dem/contact_models.hpp"
#include "talus/dem/linear_contact.hpp"
#include "talus/dem/parallel_bond.hpp"

namespace talus::dem {

/// What the contact passes need of a class pair's friction law, in one load.
struct PairLaw {
    Real rest_mu = 0;         // the law at d = V = sigma = 0
    std::int32_t model = -1;  // in Solver::friction_models, or -1: the pair's constant friction
    bool contact = false;     // contact mode
};

/// A list entry's history while a contact-mode law is in use. Each contact uses the mu of its
/// slip, rate and stress at the previous pass (a one-step lag, as particle mode has; a new
/// contact the law at rest), so that the law is evaluated in vectorized batches after the
/// contacts, not one contact at a time inside them, where it cost as much as the contact itself.
/// The state shares a record with the contact's shear spring, which the pass reads anyway, in
/// entry order: in a separate array, read only for touching entries, its load missed the cache
/// (2 % of a step). Entries that do not touch are never visited (reading them cost 7 % of a
/// step): `pass` says whether a touching contact goes on from the previous pass or starts anew.
struct ContactLaw {
    Vec3 shear{};                                      // the tangential history spring [m]
    Real slip = 0;                                     // accumulated slip [m]
    Real mu = std::numeric_limits<Real>::quiet_NaN();  // the law after pass `pass` (NaN: the law changed since)
    std::uint64_t pass = ~std::uint64_t{0};            // the last force pass in which it touched (~0: none)
};

/// The forces and torques of one bond on its two particles, and the break (if any).
struct BondLoad {
    Vec3 fi, ti, tj;  // force on i (-fi on j), torques
    int broke = 0;    // ParallelBond::Break
};
struct BondKinematics {
    Vec3 vi, wi, vj, wj;
    Real ri, rj;
};

/// One bond's update and forces. n: unit vector i -> j, dist: centre distance. `advance`: the
/// velocities are the half-step ones of velocity Verlet, so v dt is the relative motion over
/// this step; at initialize the bond only applies what it carries. A break is stamped `time`.
TALUS_HD TALUS_INLINE BondLoad bond_load(const ParallelBond::Params& bp, Bond& b, const BondKinematics& k, const Vec3& n, Real dist, bool advance,
                                         Real dt, Real time, int dimension) {
    const ParallelBond::Section sec = ParallelBond::section(bp, k.ri, k.rj, dimension);
    const Real si = k.ri + 0.5 * (dist - k.ri - k.rj), sj = dist - si;  // to the section centre
    BondLoad out;
    if (advance) {
        const Vec3 vi = k.vi + si * cross(k.wi, n);
        const Vec3 vj = k.vj - sj * cross(k.wj, n);
        const auto mode = ParallelBond::update(bp, sec, b.state, n, vj - vi, k.wj - k.wi, dt);
        if (mode != ParallelBond::Break::none) {
            b.broken = static_cast<std::int32_t>(mode);
            b.broken_at = time;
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

/// The particles as both contact passes read them.
struct ContactBodies {
    const Vec3* position;
    const Vec3* velocity;
    const Vec3* angular_velocity;
    const Real* radius;
    const Real* mass;
    const std::int32_t* contact_class;
    const Real* particle_mu;  // per particle: its particle-mode law's mu
};

/// What the pair pass reads and writes: the particles, the half neighbour list (CSR over
/// particle indices, partners j > i) with its per-entry history, and the pair tables.
struct PairArrays {
    ContactBodies body;
    const std::int32_t* offsets;                 // row i is entries offsets[i] .. offsets[i + 1] - 1
    const std::int32_t* partners;                // j of each entry
    Vec3* shear;                                 // per entry: the tangential spring [m] (when contact_law is null)
    ContactLaw* contact_law;                     // per entry while a contact-mode law is in use (the spring is in it), else null
    Vec3* rolling;                               // per entry: the rolling moment [N m] (with rolling resistance)
    const ContactParams* contact_table;          // per class pair, row-major
    std::int32_t classes;                        // contact classes (the table's row length)
    const std::int32_t* entry_bond;              // per entry: the index of the pair's bond, or -1; null without bonds
    Bond* bonds;
    const ParallelBond::Params* bond_params;
    const PairLaw* pair_law;  // per class pair, as contact_table; null when no pair uses a law
    Real dt, time;
    int dimension;
    std::uint64_t pass;  // this force pass's number (contact-mode laws: does a contact go on?)
    bool rolling_enabled, advance_bonds, normal_sums;
    // A stage's new_contact_friction: per entry, 1 while the pair has touched ever since the stage
    // began (it keeps its pair's friction); a contact that begins later takes new_mu. Null: no
    // such rule.
    std::uint8_t* held = nullptr;
    Real new_mu = 0;
};

template <class Out>
struct PairPass {
    PairArrays a;

    TALUS_HD TALUS_INLINE void operator()(std::int32_t i, Out& out) const {
        const Vec3 xi = a.body.position[i], vi = a.body.velocity[i], wi = a.body.angular_velocity[i];
        const Real ri = a.body.radius[i], mi = a.body.mass[i];
        const std::int32_t row = a.body.contact_class[i] * a.classes;  // of i's class pairs in the tables
        // Entry k's shear spring. One expression for both layouts, not one instantiation each:
        // the compiler may fuse multiply-adds differently in two copies, and a constant law must
        // give the constant-friction result bit for bit.
        ContactLaw* const contact_law = a.contact_law;
        Vec3* const shear = a.shear;
        auto spring = [contact_law, shear](std::int32_t k) -> Vec3& { return contact_law ? contact_law[k].shear : shear[k]; };
        Vec3 fi{}, ti{};
        Real ni = 0;  // sum of normal forces on i (particle-mode laws)
        for (std::int32_t k = a.offsets[i]; k < a.offsets[i + 1]; ++k) {
            const std::int32_t j = a.partners[k];
            const Vec3 d = xi - a.body.position[j];
            const Real rsq = norm2(d);
            const Real rj = a.body.radius[j];
            const Real radsum = ri + rj;
            const std::int32_t b = a.entry_bond ? a.entry_bond[k] : -1;
            const bool bonded = b >= 0 && !a.bonds[b].broken;
            const bool touching = rsq < radsum * radsum;
            if (!touching) {
                spring(k) = Vec3{};
                if (a.rolling_enabled) a.rolling[k] = Vec3{};
                if (a.held) a.held[k] = 0;  // should it touch again, it is a new contact
                if (!bonded) continue;
            }
            const Real r = std::sqrt(rsq);
            const Vec3 nrm = d * (1 / r);
            Vec3 fj{}, tj{};  // on j
            Real nj = 0;
            if (touching) {
                const Vec3 vr = vi - a.body.velocity[j];
                const Real vn = dot(vr, nrm);
                const Vec3 vt = vr - vn * nrm - cross(ri * wi + rj * a.body.angular_velocity[j], nrm);
                const Real overlap = radsum - r;
                const std::int32_t pair = row + a.body.contact_class[j];
                const ContactParams& p = a.contact_table[pair];
                const Springs springs = contact_springs(p, overlap, ri, rj);
                Real mu = p.friction;
                const Real joint_mu = b >= 0 ? a.bond_params[a.bonds[b].params].contact_friction : -1;
                const PairLaw law = a.pair_law ? a.pair_law[pair] : PairLaw{};
                if (joint_mu >= 0)
                    mu = joint_mu;  // a contact across a joint: the joint's friction
                else if (law.model >= 0) {
                    if (law.contact) {
                        const ContactLaw& c = contact_law[k];       // read before the batch overwrites it
                        const bool goes_on = c.pass + 1 == a.pass;  // it touched in the previous pass
                        mu = goes_on && c.mu == c.mu ? c.mu : law.rest_mu;
                        out.queue_law(k, law.model, goes_on ? c.slip : 0, vt, springs.normal * overlap, ri < rj ? ri : rj);
                    } else {
                        const Real mu_i = a.body.particle_mu[i], mu_j = a.body.particle_mu[j];
                        mu = mu_j < mu_i ? mu_j : mu_i;
                    }
                }
                if (a.held && !a.held[k] && joint_mu < 0) mu = a.new_mu;  // a contact made since the rule began
                const Real mj = a.body.mass[j];
                const Real m_eff = mi * mj / (mi + mj);
                // Blow-up guard: an overlap beyond the smaller radius means the step is unstable.
                // (Pairs without stiffness, e.g. the two halves of a shear box, may pass through.)
                if (overlap > (ri < rj ? ri : rj) && springs.normal > 0) out.excess_overlap(overlap, i, j);
                const auto res = LinearContact::evaluate(p, springs, mu, overlap, nrm, vn, vt, m_eff, spring(k), a.dt);
                out.damping_work += res.damping_work;
                out.friction_work += res.friction_work;
                const Vec3 fc = res.normal_force * nrm + res.tangential_force;
                const Vec3 tor = cross(nrm, res.tangential_force);
                Vec3 ti_c = -ri * tor, tj_c = -rj * tor;
                if (a.rolling_enabled && p.rolling_friction > 0) {
                    Vec3& mr = a.rolling[k];
                    out.friction_work += RollingResistance::evaluate(p.rolling_friction, springs.tangent, ri * rj / radsum, res.normal_force, nrm,
                                                                     wi - a.body.angular_velocity[j], mr, a.dt);
                    ti_c += mr;
                    tj_c -= mr;
                }
                fi += fc;
                ti += ti_c;
                fj -= fc;
                tj += tj_c;
                if (a.normal_sums && res.normal_force > 0) {
                    ni += res.normal_force;
                    nj = res.normal_force;
                }
            }
            if (bonded) {
                Bond& bond = a.bonds[b];
                const BondLoad bl =
                    bond_load(a.bond_params[bond.params], bond, BondKinematics{vi, wi, a.body.velocity[j], a.body.angular_velocity[j], ri, rj}, -nrm,
                              r, a.advance_bonds, a.dt, a.time, a.dimension);
                if (bl.broke) out.bond_broke(bond, xi - (ri + 0.5 * (r - radsum)) * nrm, bl.broke);  // rare
                fi += bl.fi;
                ti += bl.ti;
                fj -= bl.fi;
                tj += bl.tj;
            }
            out.add(j, fj, tj, nj);
        }
        out.add(i, fi, ti, ni);
    }
};

/// The bonds whose pair is not in the neighbour list (stretched beyond the skin): bond
/// list[k]'s load, to Out::add(p, force, torque, 0), or Out::bond_broke. Run in list order.
template <class Out>
struct UnlistedBondPass {
    ContactBodies body;
    Bond* bonds;
    const ParallelBond::Params* bond_params;
    const std::int32_t* list;
    Real dt, time;
    int dimension;
    bool advance;

    TALUS_HD void operator()(std::size_t k, Out& out) const {
        Bond& b = bonds[list[k]];
        if (b.broken) return;
        const std::int32_t i = b.i, j = b.j;
        const Vec3 d = body.position[j] - body.position[i];
        const Real dist = norm(d);
        if (dist <= 0) return;
        const Real ri = body.radius[i], rj = body.radius[j];
        const BondKinematics kin{body.velocity[i], body.angular_velocity[i], body.velocity[j], body.angular_velocity[j], ri, rj};
        const BondLoad bl = bond_load(bond_params[b.params], b, kin, (1 / dist) * d, dist, advance, dt, time, dimension);
        if (bl.broke) {
            out.bond_broke(b, body.position[i] + (ri + 0.5 * (dist - ri - rj)) / dist * d, bl.broke);
            return;
        }
        out.add(i, bl.fi, bl.ti, 0);
        out.add(j, -bl.fi, bl.tj, 0);
    }
};

}  // namespace talus::dem
