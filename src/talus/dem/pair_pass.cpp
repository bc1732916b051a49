// The particle-particle pass (pair_pass.hpp) over one thread's rows, and the contact-mode friction laws' batches.
#include "talus/dem/solver.hpp"

#include <cmath>

#include "talus/backend/backend.hpp"  // TALUS_SIMD
#include "talus/dem/pair_pass.hpp"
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
    const bool buffered = settings.threads > 1;
    // One thread's rows: forces on its own particles (< hi) in place, on later threads'
    // particles into its buffers (summed in thread order after the pass: deterministic), the
    // contact-mode laws in batches, the breaks in its list.
    struct HostPairOut {
        const Solver& solver;
        Vec3 *f, *tq, *fb, *tb;
        Real *normal_sum, *normal_buffer;
        std::int32_t hi;
        bool buffered;
        LawBatch& batch;
        ContactLaw* contact_law;
        std::uint64_t pass;
        std::vector<BondBreak>& breaks;
        Real damping_work = 0, friction_work = 0;
        Trouble worst{};

        void add(std::int32_t p, const Vec3& force, const Vec3& torque, Real normal) {
            if (p < hi || !buffered) {
                f[p] += force;
                tq[p] += torque;
                if (normal_sum) normal_sum[p] += normal;
            } else {
                fb[p] += force;
                tb[p] += torque;
                if (normal_sum) normal_buffer[p] += normal;
            }
        }
        void queue_law(std::int32_t entry, std::int32_t model, Real slip, const Vec3& vt, Real normal_force, Real r_min) {
            solver.queue_law(batch, static_cast<std::size_t>(entry), model, slip, vt, normal_force, r_min);
            if (batch.size == LawBatch::capacity) evaluate_queued();
        }
        void evaluate_queued() {
            solver.evaluate_law_batch(batch);
            for (std::size_t q = 0; q < batch.size; ++q) {
                ContactLaw& c = contact_law[batch.entry[q]];  // its spring is this pass's already
                c.slip = batch.slip[q];
                c.mu = batch.mu[q];
                c.pass = pass;
            }
            batch.size = 0;
        }
        void bond_broke(const Bond& b, const Vec3& where, int mode) { solver.record_break(breaks, b, where, mode); }
        void excess_overlap(Real overlap, std::int32_t i, std::int32_t j) {
            if (overlap > worst.overlap) worst = {overlap, i, j};
        }
    };
    const PairPass<HostPairOut> pass{PairArrays{.body = contact_bodies(),
                                                .offsets = m_offsets.data(),
                                                .partners = m_partners.data(),
                                                .shear = m_shear.data(),
                                                .contact_law = m_contact_laws ? m_contact_law.data() : nullptr,
                                                .rolling = m_rolling.data(),
                                                .contact_table = contact_table.data(),
                                                .classes = class_count(),
                                                .entry_bond = m_entry_bond.empty() ? nullptr : m_entry_bond.data(),
                                                .bonds = bonds.data(),
                                                .bond_params = bond_params.data(),
                                                .pair_law = m_pair_law.empty() ? nullptr : m_pair_law.data(),
                                                .dt = settings.dt,
                                                .time = m_time,
                                                .dimension = settings.dimension,
                                                .pass = m_force_pass,
                                                .rolling_enabled = m_rolling_enabled,
                                                .advance_bonds = advance_bonds,
                                                .normal_sums = m_particle_laws,
                                                .held = m_hold ? m_held.data() : nullptr,
                                                .new_mu = m_new_mu}};
    const auto t = static_cast<std::size_t>(thread);
    HostPairOut out{*this,
                    particles.force.data(),
                    particles.torque.data(),
                    buffered ? m_thread_force[t].data() : nullptr,
                    buffered ? m_thread_torque[t].data() : nullptr,
                    m_particle_laws ? m_normal_sum.data() : nullptr,
                    m_particle_laws && buffered ? m_thread_normal[t].data() : nullptr,
                    hi,
                    buffered,
                    m_thread_law_batch[2 * t],
                    m_contact_laws ? m_contact_law.data() : nullptr,
                    m_force_pass,
                    m_thread_breaks[t]};
    for (std::int32_t i = lo; i < hi; ++i) pass(i, out);
    if (out.batch.size > 0) out.evaluate_queued();
    damping_work += out.damping_work;
    friction_work += out.friction_work;
    m_thread_trouble[t] = out.worst;
}

}  // namespace talus::dem
