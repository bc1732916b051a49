// The friction laws' state: particle-mode mu from the normal stress, refreshed when laws change or a stage resets them.
#include "talus/dem/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "talus/backend/backend.hpp"
#include "talus/dem/solver_internal.hpp"

namespace talus::dem {

using detail::infinity;
using detail::mean_normal_stress;

void Solver::update_particle_friction(std::size_t lo, std::size_t hi, bool fresh) {
    Particles& p = particles;
    const Real* r = p.radius.data();
    const Real* sum = m_normal_sum.data();
    Real* sigma = p.normal_stress.data();
    const int dimension = settings.dimension;
    TALUS_SIMD
    for (std::size_t i = lo; i < hi; ++i) sigma[i] = mean_normal_stress(sum[i], r[i], dimension);
    // Each law in a loop of its own, with the law's type known, so that the loop vectorizes.
    const std::int32_t* model_of_class = m_particle_model_of_class.data();
    const std::int32_t* cls = p.contact_class.data();
    const Vec3* x = p.position.data();
    const Vec3* x0 = p.initial_position.data();
    const Vec3* v = p.velocity.data();
    const Real* path = p.path_length.data();
    Real* mu = p.friction.data();
    for (std::size_t k = 0; k < friction_models.size(); ++k) {
        const friction::Model& m = friction_models[k];
        if (m.mode != friction::Model::Mode::particle) continue;
        const auto model = static_cast<std::int32_t>(k);
        // The options enter as weights, not as conditions on a constant (GCC does not vectorize
        // those): forget = +inf makes the old value lose every comparison.
        const Real forget = m.monotonic && !fresh ? 0.0 : std::numeric_limits<Real>::infinity();
        const Real w_path = m.path_length ? 1.0 : 0.0;
        friction::with_law(m.law, [&](const auto& law, auto evaluate) {
            TALUS_SIMD
            for (std::size_t i = lo; i < hi; ++i) {
                const Vec3 moved = x[i] - x0[i];
                const Real d = w_path * path[i] + (1 - w_path) * std::sqrt(norm2(moved));
                const Real now = evaluate(law, d, std::sqrt(norm2(v[i])), sigma[i]);
                const Real old = mu[i];
                const Real kept = old + forget;  // NaN (no value yet) loses too
                const Real next = kept < now ? kept : now;
                mu[i] = model_of_class[cls[i]] == model ? next : old;
            }
        });
    }
}

void Solver::refresh_friction() {
    fit_friction_state();
    // The law may be another one now: every contact takes its value at rest for one pass.
    for (ContactLaw& c : m_contact_law) c.mu = std::numeric_limits<Real>::quiet_NaN();
    std::fill(m_wall_mu.begin(), m_wall_mu.end(), std::numeric_limits<Real>::quiet_NaN());
}

void Solver::fit_friction_state() {
    const bool had_contact_laws = m_contact_laws;
    prepare();
    // Slips are kept only while a contact-mode law is in use: one that starts now starts from 0
    // (the pairs' slips: place_shear_springs, in prepare).
    if (m_contact_laws && !had_contact_laws) std::fill(m_wall_slip.begin(), m_wall_slip.end(), 0.0);
    const std::size_t n = particles.size();
    if (particles.friction.size() != n) particles.friction.assign(n, std::numeric_limits<Real>::quiet_NaN());
    if (particles.normal_stress.size() != n) particles.normal_stress.assign(n, 0);
    if (m_particle_laws) {
        if (m_normal_sum.size() != n) m_normal_sum.assign(n, 0);
        if (settings.threads > 1)
            for (auto& nb : m_thread_normal) nb.resize(n);
    }
    // Particles that start using a particle-mode law take its value at their current state; the
    // others lose theirs.
    for (std::size_t i = 0; i < n; ++i) {
        const std::int32_t model =
            m_particle_model_of_class.empty() ? -1 : m_particle_model_of_class[static_cast<std::size_t>(particles.contact_class[i])];
        if (model < 0)
            particles.friction[i] = std::numeric_limits<Real>::quiet_NaN();
        else if (std::isnan(particles.friction[i])) {
            const friction::Model& m = friction_models[static_cast<std::size_t>(model)];
            const Real d = m.path_length ? particles.path_length[i] : norm(particles.position[i] - particles.initial_position[i]);
            particles.friction[i] = friction::mu(m.law, d, norm(particles.velocity[i]), particles.normal_stress[i]);
        }
    }
}

void Solver::reset_friction_history() {
    for (ContactLaw& c : m_contact_law) c.slip = 0;
    std::fill(m_wall_slip.begin(), m_wall_slip.end(), 0.0);
    std::fill(particles.friction.begin(), particles.friction.end(), std::numeric_limits<Real>::quiet_NaN());
    refresh_friction();
}

void Solver::set_new_contact_friction(std::optional<Real> mu) {
    const bool was_on = m_hold;
    m_hold = mu.has_value();
    m_new_mu = mu.value_or(0);
    if (!m_hold) {
        m_held.clear();
        m_wall_held.clear();
        return;
    }
    if (was_on) return;  // a later stage that keeps the rule: contacts made since it began stay new
    // What touches now is held; anything else is new when it touches.
    const Particles& p = particles;
    const std::size_t n = p.size();
    m_held.assign(m_partners.size(), 0);
    for (std::size_t i = 0; i < n && !m_offsets.empty(); ++i)
        for (auto k = static_cast<std::size_t>(m_offsets[i]); k < static_cast<std::size_t>(m_offsets[i + 1]); ++k) {
            const auto j = static_cast<std::size_t>(m_partners[k]);
            const Real reach = p.radius[i] + p.radius[j];
            m_held[k] = norm2(p.position[i] - p.position[j]) < reach * reach ? 1 : 0;
        }
    m_wall_held.assign(m_wall_key.size(), 0);
    const auto slots = static_cast<std::size_t>(m_wall_slots);
    for (std::size_t i = 0; i < n; ++i)  // a particle's slots hold the wall contacts it touched in the last pass
        for (std::size_t q = 0; q < m_wall_count[i]; ++q) m_wall_held[i * slots + q] = 1;
}

}  // namespace talus::dem
