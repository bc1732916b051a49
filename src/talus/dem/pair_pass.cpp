// The particle-particle pass: contacts, the bonds of listed pairs, and the contact-mode friction laws' batches.
#include "talus/dem/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "talus/backend/backend.hpp"
#include "talus/dem/solver_internal.hpp"

namespace talus::dem {

void Solver::evaluate_law_batch(LawBatch& b) const {
    const std::size_t n = b.size;
    const Real dt = settings.dt;
    // A contact's normal stress [Pa]: its normal force over the section of the smaller body, as
    // a parallel bond's area (pi r^2 for spheres, 2 r x unit thickness for disks); 0 in tension.
    const float by_r = settings.dimension == 2 ? 2.0f : 0.0f, by_r2 = settings.dimension == 2 ? 0.0f : 3.14159265f;
    std::array<float, LawBatch::capacity> rate, slip, stress;  // the law's inputs in float
    TALUS_SIMD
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
            TALUS_SIMD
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
                if (joint_mu >= 0)
                    mu = joint_mu;  // a contact across a joint: the joint's friction
                else if (law.model >= 0) {
                    if (law.contact) {
                        const ContactLaw& c = contact_law[k];     // read before the batch overwrites it
                        const bool goes_on = c.pass + 1 == pass;  // it touched in the previous pass
                        mu = goes_on && c.mu == c.mu ? c.mu : law.rest_mu;
                        queue_law(law_batch, static_cast<std::size_t>(k), law.model, goes_on ? c.slip : 0, vt, p.normal_stiffness * overlap,
                                  std::min(ri, rj));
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
                    fwork += RollingResistance::evaluate(p.rolling_friction, p.normal_stiffness, ri * rj / radsum, res.normal_force, nrm, wi - w[j],
                                                         mr, dt);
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

}  // namespace talus::dem
