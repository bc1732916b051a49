// What observers ask of the solver: fields, energies, contact counts, the unbalanced force ratio
// (diagnostics_pass.hpp's kernels, run serially in particle order: the same sums every run).
#include "talus/dem/solver.hpp"

#include <cmath>
#include <limits>

#include "talus/backend/backend.hpp"
#include "talus/dem/diagnostics_pass.hpp"
#include "talus/dem/solver_internal.hpp"

namespace talus::dem {

using detail::infinity;
using detail::mean_normal_stress;

namespace {
/// A field's sums: add(p, value) into sum[p], and a count where it is kept.
struct FieldSums {
    Real* sum;
    int* count;
    void add(std::int32_t p, Real value) {
        sum[p] += value;
        if (count) ++count[p];
    }
};
}  // namespace

ContactState Solver::contact_state(std::vector<std::int32_t>& wall_class) const {
    wall_class.clear();
    for (const PlaneWall& w : planes) wall_class.push_back(w.contact_class);
    for (const MeshWall& w : meshes) wall_class.push_back(w.contact_class);
    return {contact_bodies(),
            m_offsets.data(),
            m_partners.data(),
            m_shear.data(),
            m_contact_laws ? m_contact_law.data() : nullptr,
            m_wall_key.data(),
            m_wall_shear.data(),
            m_wall_overlap.data(),
            m_wall_mu.data(),
            m_wall_count.data(),
            m_wall_slots,
            wall_class.data(),
            contact_table.data(),
            class_count()};
}

std::vector<Real> Solver::normal_stress_field() const {
    const Particles& p = particles;
    if (m_particle_laws) return p.normal_stress;  // complete: the pass sums every contact then
    const std::size_t n = p.size();
    std::vector<Real> sum(n, 0), out(n);
    std::vector<std::int32_t> wall_class;
    const NormalForceSums<FieldSums> pass{contact_state(wall_class)};
    FieldSums sums{sum.data(), nullptr};
    backend::for_each(backend::Serial{}, static_cast<std::int32_t>(n), [&](std::int32_t i) { pass(i, sums); });
    for (std::size_t i = 0; i < n; ++i) out[i] = mean_normal_stress(sum[i], p.radius[i], settings.dimension);
    return out;
}

std::vector<Real> Solver::friction_field() const {
    const Particles& p = particles;
    const std::size_t n = p.size();
    std::vector<Real> sum(n, 0), out(n);
    std::vector<int> count(n, 0);
    if (m_contact_laws) {  // m_pair_law is filled then
        std::vector<std::int32_t> wall_class;
        const ContactFrictionSums<FieldSums> pass{contact_state(wall_class), m_pair_law.data(), m_force_pass};
        FieldSums sums{sum.data(), count.data()};
        backend::for_each(backend::Serial{}, static_cast<std::int32_t>(n), [&](std::int32_t i) { pass(i, sums); });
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

std::vector<Solver::GroupContact> Solver::contacts_between(const std::vector<char>& a, const std::vector<char>& b) const {
    std::vector<GroupContact> out;
    const Particles& p = particles;
    std::vector<std::int32_t> wall_class;
    const ContactState state = contact_state(wall_class);
    auto in = [](const std::vector<char>& flags, std::int32_t g) { return g >= 0 && static_cast<std::size_t>(g) < flags.size() && flags[static_cast<std::size_t>(g)]; };
    for (std::size_t i = 0; i + 1 < m_offsets.size(); ++i)
        for (auto k = m_offsets[i]; k < m_offsets[i + 1]; ++k) {
            const auto j = static_cast<std::size_t>(m_partners[static_cast<std::size_t>(k)]);
            const bool ab = in(a, p.group[i]) && in(b, p.group[j]), ba = in(b, p.group[i]) && in(a, p.group[j]);
            if (!ab && !ba) continue;
            const Vec3 d = p.position[i] - p.position[j];
            const Real r = norm(d), overlap = p.radius[i] + p.radius[j] - r;
            if (overlap <= 0 || r <= 0) continue;
            const Vec3 n = (1 / r) * d;  // j towards i
            const Springs springs = state.pair_springs(static_cast<std::int32_t>(i), static_cast<std::int32_t>(j), overlap);
            const Vec3 on_i = springs.normal * overlap * n - springs.shear * state.spring(k);
            const Vec3 point = p.position[i] - (p.radius[i] - 0.5 * overlap) * n;
            if (ab)
                out.push_back({point, -1.0 * n, -1.0 * on_i});  // b is j
            else
                out.push_back({point, n, on_i});
        }
    return out;
}

Energy Solver::energy() const {
    std::vector<std::int32_t> wall_class;
    const ParticleEnergy per_particle{contact_state(wall_class), particles.inertia.data(), settings.gravity,
                                      clumps.empty() ? nullptr : particles.body.data()};
    EnergySums sums = backend::accumulate(backend::Serial{}, static_cast<std::int32_t>(particles.size()), EnergySums{}, per_particle);
    sums = backend::accumulate(backend::Serial{}, bonds.size(), sums,
                               BondEnergy{bonds.data(), bond_params.data(), particles.radius.data(), settings.dimension});
    Energy e{sums.kinetic, sums.potential, sums.elastic};
    // A clump's motion is its body's, not its members' (whose masses count overlaps twice).
    for (const Clump& c : clumps) {
        const Vec3 pi = c.orientation.unrotate(c.momentum), inv = c.inverse_moments();
        e.kinetic += 0.5 * c.mass * norm2(c.velocity) + 0.5 * (pi.x * pi.x * inv.x + pi.y * pi.y * inv.y + pi.z * pi.z * inv.z);
        e.potential -= c.mass * dot(settings.gravity, c.position);
    }
    for (const Anchor& a : anchors)
        if (!a.broken && a.stiffness > 0) e.elastic += 0.5 * a.tension * a.tension / a.stiffness;
    e.friction_dissipated = m_friction_work;
    e.damping_dissipated = m_damping_work;
    return e;
}

std::size_t Solver::contact_count() const {
    std::vector<std::int32_t> wall_class;
    const auto touching =
        backend::accumulate(backend::Serial{}, static_cast<std::int32_t>(particles.size()), std::int64_t{0}, TouchingPairs{contact_state(wall_class)});
    return static_cast<std::size_t>(touching);
}

Real Solver::unbalanced_force_ratio() const {
    std::vector<std::int32_t> wall_class;
    const ParticleUnbalance per_particle{contact_state(wall_class), particles.force.data(), particles.fixed.data(),
                                         clumps.empty() ? nullptr : particles.body.data()};
    UnbalancedSums u = backend::accumulate(backend::Serial{}, static_cast<std::int32_t>(particles.size()), UnbalancedSums{}, per_particle);
    u = backend::accumulate(backend::Serial{}, bonds.size(), u, BondUnbalance{bonds.data()});
    // A clump is one free body: its net force, not its members' contact forces.
    for (const Clump& c : clumps) {
        u.unbalanced += norm(c.force);
        ++u.free;
    }
    if (u.free == 0) return 0;
    // Nothing touches: free particles that are pushed are not in equilibrium (a falling cloud).
    if (u.contacts == 0 || u.contact <= 0) return u.unbalanced > 0 ? infinity : 0;
    return (u.unbalanced / static_cast<Real>(u.free)) / (u.contact / static_cast<Real>(u.contacts));
}

}  // namespace talus::dem
