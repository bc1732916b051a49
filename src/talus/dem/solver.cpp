// The DEM solver: set-up from its tables (initialize, prepare), the critical time step, walls that come and go.
#include "talus/dem/solver.hpp"

#include <algorithm>
#include <stdexcept>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include "talus/dem/solver_internal.hpp"

namespace talus::dem {

using detail::infinity;

std::int64_t Solver::index_of_id(std::int64_t id) const {
    if (id < 0 || static_cast<std::size_t>(id) >= m_index_of_id.size()) return -1;
    return m_index_of_id[static_cast<std::size_t>(id)];
}

void Solver::initialize() {
    const std::size_t n = particles.size();
    if (settings.threads < 1) settings.threads = 1;
    if (settings.skin <= 0) {
        Real mean_r = 0;
        for (Real r : particles.radius) mean_r += r;
        mean_r = n ? mean_r / static_cast<Real>(n) : 1;
        settings.skin = 0.8 * mean_r;  // 0.4 d: fewer rebuilds pay for the extra candidate pairs
    }
    prepare();
    particles.friction.assign(n, std::numeric_limits<Real>::quiet_NaN());
    particles.normal_stress.assign(n, 0);
    m_contact_law.clear();
    m_force_pass = 0;
    m_fixed_count = -1;
    m_ground_impulse = Vec3{};
    m_wall_slots = initial_wall_slots;
    const std::size_t slots = n * static_cast<std::size_t>(m_wall_slots);
    m_wall_count.assign(n, 0);
    m_wall_key.assign(slots, -1);
    m_wall_shear.assign(slots, Vec3{});
    m_wall_overlap.assign(slots, 0);
    m_wall_slip.assign(slots, 0);
    m_wall_mu.assign(slots, std::numeric_limits<Real>::quiet_NaN());
    if (m_rolling_enabled) m_wall_rolling.assign(slots, Vec3{});
    m_plane_loads.assign(planes.size(), WallLoad{});
    m_mesh_loads.assign(meshes.size(), WallLoad{});
    m_offsets.assign(n + 1, 0);
    m_partners.clear();
    m_shear.clear();
    m_rolling.clear();
    update_walls();
    rebuild();
    // Particle-mode laws: before the first force pass the stress is unknown (taken as 0); the
    // pass then gives every particle its first value (not compared with this one).
    refresh_friction();
    compute_forces(false);
    if (m_particle_laws) update_particle_friction(0, n, true);
}

void Solver::prepare() {
    const int nc = class_count();
    m_particle_model_of_class.assign(static_cast<std::size_t>(nc), -1);
    m_contact_laws = false;
    m_particle_laws = false;
    m_pair_law.clear();
    for (const friction::Model& m : friction_models) m_particle_laws = m_particle_laws || m.mode == friction::Model::Mode::particle;
    if (!friction_model_of_pair.empty()) {
        if (friction_model_of_pair.size() != contact_table.size())
            throw std::invalid_argument("friction_model_of_pair must have one entry per class pair, as contact_table");
        for (int a = 0; a < nc; ++a)
            for (int b = 0; b < nc; ++b) {
                const std::int32_t m = friction_model_of_pair[static_cast<std::size_t>(a * nc + b)];
                if (m < 0) continue;
                if (static_cast<std::size_t>(m) >= friction_models.size())
                    throw std::invalid_argument("friction_model_of_pair names a model that does not exist");
                const friction::Model& model = friction_models[static_cast<std::size_t>(m)];
                if (m_pair_law.empty()) m_pair_law.resize(friction_model_of_pair.size());
                m_pair_law[static_cast<std::size_t>(a * nc + b)] = {friction::mu(model.law, 0, 0, 0), m,
                                                                    model.mode == friction::Model::Mode::contact};
                if (model.mode == friction::Model::Mode::contact) {
                    m_contact_laws = true;
                    continue;
                }
                for (const int c : {a, b}) {
                    std::int32_t& own = m_particle_model_of_class[static_cast<std::size_t>(c)];
                    if (own >= 0 && own != m)
                        throw std::invalid_argument(
                            fmt::format("contact class {} is in pairs of two particle-mode friction laws; a particle carries one mu", c));
                    own = m;
                }
            }
    }
    m_rolling_enabled =
        std::any_of(contact_table.begin(), contact_table.end(), [](const ContactParams& p) { return p.rolling_friction > 0; });
    Real rmax = 0;
    for (Real r : particles.radius) rmax = std::max(rmax, r);
    for (auto& m : meshes)
        if (!m.mesh.grid && !m.has_cells) m.build_grid(4 * rmax + settings.skin);  // cells a few particles wide
    place_shear_springs();
}

void Solver::place_shear_springs() {
    // Exactly one of the two arrays holds the list's springs (both are empty before the first
    // list). A law that starts now starts every contact from zero slip.
    const std::size_t entries = m_partners.size();
    if (m_contact_laws && m_contact_law.size() != entries) {
        m_contact_law.assign(entries, ContactLaw{});
        for (std::size_t k = 0; k < std::min(entries, m_shear.size()); ++k) m_contact_law[k].shear = m_shear[k];
        m_shear.clear();
    } else if (!m_contact_laws && m_shear.size() != entries) {
        m_shear.assign(entries, Vec3{});
        for (std::size_t k = 0; k < std::min(entries, m_contact_law.size()); ++k) m_shear[k] = m_contact_law[k].shear;
        m_contact_law.clear();
    }
}

Real Solver::critical_time_step() const {
    const int nc = class_count();
    // Per class, its stiffest pair: a linear pair's springs, a Hertz pair's moduli (its springs
    // grow with the overlap: taken at HertzMindlinContact::reference_overlap of the radius).
    std::vector<Real> kn_max(static_cast<std::size_t>(nc), 0), kt_max(static_cast<std::size_t>(nc), 0);
    std::vector<Real> modulus_max(static_cast<std::size_t>(nc), 0), shear_modulus_max(static_cast<std::size_t>(nc), 0);
    for (int a = 0; a < nc; ++a)
        for (int b = 0; b < nc; ++b) {
            const ContactParams& p = contact_params(a, b);
            const auto c = static_cast<std::size_t>(a);
            kn_max[c] = std::max(kn_max[c], p.normal_stiffness);
            kt_max[c] = std::max(kt_max[c], p.shear_stiffness);
            modulus_max[c] = std::max(modulus_max[c], p.modulus);
            shear_modulus_max[c] = std::max(shear_modulus_max[c], p.shear_modulus);
        }
    // The stiffest a contact of particle i is, normal and shear (R* <= r, a wall's).
    auto contact_radius = [&](std::size_t i) { return particles.radius[i] * std::sqrt(HertzMindlinContact::reference_overlap); };
    auto normal_stiffness = [&](std::size_t i) {
        const auto c = static_cast<std::size_t>(particles.contact_class[i]);
        return std::max(kn_max[c], 2 * modulus_max[c] * contact_radius(i));
    };
    auto shear_stiffness = [&](std::size_t i) {
        const auto c = static_cast<std::size_t>(particles.contact_class[i]);
        return std::max(kt_max[c], 8 * shear_modulus_max[c] * contact_radius(i));
    };
    Real dt = infinity;
    for (std::size_t i = 0; i < particles.size(); ++i) {
        const Real m = particles.mass[i], r = particles.radius[i];
        const Real kn = normal_stiffness(i), kt = shear_stiffness(i);
        if (kn > 0) dt = std::min(dt, std::sqrt(m / kn));
        if (kt > 0) dt = std::min(dt, std::sqrt(particles.inertia[i] / (r * r * kt)));
    }
    for (const Anchor& a : anchors) {
        const auto q = static_cast<std::size_t>(a.i);
        dt = std::min(dt, std::sqrt(particles.mass[q] / (normal_stiffness(q) + a.stiffness)));
    }
    // Bonds act in parallel with the contact: their stiffness adds to the stiffest contact's.
    for (const Bond& b : bonds) {
        if (b.broken) continue;
        const ParallelBond::Params& bp = bond_params[static_cast<std::size_t>(b.params)];
        for (const std::int32_t k : {b.i, b.j}) {
            const auto q = static_cast<std::size_t>(k);
            const auto sec = ParallelBond::section(bp, particles.radius[static_cast<std::size_t>(b.i)],
                                                   particles.radius[static_cast<std::size_t>(b.j)], settings.dimension);
            const Real r = particles.radius[q];
            dt = std::min(dt, std::sqrt(particles.mass[q] / (normal_stiffness(q) + sec.kn * sec.area)));
            dt = std::min(dt, std::sqrt(particles.inertia[q] / (r * r * shear_stiffness(q) + r * r * sec.ks * sec.area + sec.kn * sec.inertia)));
        }
    }
    return dt;
}

void Solver::scale_inertia() {
    const std::size_t n = particles.size();
    if (m_offsets.size() != n + 1) throw std::logic_error("dem::Solver::scale_inertia: the neighbour list is not built (initialize() first)");
    if (!clumps.empty()) throw std::logic_error("dem::Solver::scale_inertia: clumps are not density-scaled (the scenario refuses density_scaling with clumps)");
    const int nc = class_count();
    // Per class, its stiffest contact with any class (walls are classes too), as critical_time_step.
    // And its most damped: a dashpot of damping ratio beta lowers velocity Verlet's stable step by
    // sqrt(1 + beta^2) - beta (0.74 at the usual 0.3). Without it, scaling to the undamped bound
    // left the retrogressive settle ringing at an unbalanced ratio of 0.3, as the same dt does
    // unscaled.
    std::vector<Real> k_class(static_cast<std::size_t>(nc), 0), damped(static_cast<std::size_t>(nc), 1);
    for (int a = 0; a < nc; ++a)
        for (int b = 0; b < nc; ++b) {
            const ContactParams& p = contact_params(a, b);
            const auto c = static_cast<std::size_t>(a);
            k_class[c] = std::max(k_class[c], p.normal_stiffness + p.shear_stiffness);
            const Real beta = p.damping_is_rate ? 0 : std::max(p.normal_damping, p.shear_damping);
            damped[c] = std::min(damped[c], std::sqrt(1 + beta * beta) - beta);
        }
    // What one contact of particle i may add: its class's stiffest pair, or a Hertz pair's springs.
    std::vector<Real> k_one(n);
    for (std::size_t i = 0; i < n; ++i) {
        const ContactParams& p = contact_params(particles.contact_class[i], particles.contact_class[i]);
        const Real hertz = 10 * std::max(p.modulus, p.shear_modulus) * particles.radius[i] * std::sqrt(HertzMindlinContact::reference_overlap);
        k_one[i] = std::max(k_class[static_cast<std::size_t>(particles.contact_class[i])], hertz);
    }
    std::vector<Real> kt(n, 0), kr(n, 0);
    // The listed pairs that touch, or may before the next scaling: a gap under half their radii,
    // or closing within density_scaling_interval steps at their relative speed; and the wall
    // features touched now. A particle with none keeps its true inertia, and falls as it should.
    // (A margin of a twentieth of the radii missed contacts that formed between scalings: the
    // retrogressive settle's unbalanced ratio then rose to 0.1 after 10 s; at half the radii it
    // follows the unscaled run's.)
    const Real horizon = density_scaling_interval * settings.dt;
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3 xi = particles.position[i], vi = particles.velocity[i];
        const Real ri = particles.radius[i];
        for (std::int32_t e = m_offsets[i]; e < m_offsets[i + 1]; ++e) {
            const auto j = static_cast<std::size_t>(m_partners[static_cast<std::size_t>(e)]);
            const Real gap = norm(particles.position[j] - xi) - ri - particles.radius[j];
            if (gap > horizon * norm(particles.velocity[j] - vi) + 0.5 * (ri + particles.radius[j])) continue;
            kt[i] += k_one[i];
            kt[j] += k_one[j];
        }
        kt[i] += static_cast<Real>(i < m_wall_count.size() ? m_wall_count[i] : 0) * k_one[i];
    }
    for (std::size_t i = 0; i < n; ++i) kr[i] = kt[i] * particles.radius[i] * particles.radius[i];
    for (const Bond& b : bonds) {
        if (b.broken) continue;
        const ParallelBond::Params& bp = bond_params[static_cast<std::size_t>(b.params)];
        const auto sec = ParallelBond::section(bp, particles.radius[static_cast<std::size_t>(b.i)], particles.radius[static_cast<std::size_t>(b.j)],
                                               settings.dimension);
        for (const std::int32_t k : {b.i, b.j}) {
            const auto q = static_cast<std::size_t>(k);
            const Real r = particles.radius[q];
            kt[q] += (sec.kn + sec.ks) * sec.area;
            kr[q] += r * r * sec.ks * sec.area + sec.kn * sec.inertia;
        }
    }
    for (const Anchor& a : anchors) kt[static_cast<std::size_t>(a.i)] += a.stiffness;
    const Real scale = settings.dt * settings.dt / (2 * density_scaling_safety * density_scaling_safety);
    for (std::size_t i = 0; i < n; ++i) {
        const Real d = damped[static_cast<std::size_t>(particles.contact_class[i])], k = scale / (d * d);
        particles.set_inverse_inertia(i, std::max(particles.mass[i], k * kt[i]), std::max(particles.inertia[i], k * kr[i]));
    }
}

void Solver::restore_inertia() {
    for (std::size_t i = 0; i < particles.size(); ++i) particles.set_inverse_inertia(i, particles.mass[i], particles.inertia[i]);
}

void Solver::update_walls() {
    // An inactive wall is skipped, so its contact history is dropped at the next step.
    for (auto& w : planes)
        if (w.active && m_time >= w.until) w.active = false;
    for (auto& m : meshes)
        if (m.active && m_time >= m.until) m.active = false;
}

void Solver::keep_particles(const std::vector<char>& keep) {
    if (!clumps.empty()) throw std::logic_error("keep_particles: a model with clumps cannot drop particles yet");
    std::vector<std::int32_t> order, new_index(particles.size(), -1);
    for (std::size_t i = 0; i < particles.size(); ++i)
        if (keep[i]) {
            new_index[i] = static_cast<std::int32_t>(order.size());
            order.push_back(static_cast<std::int32_t>(i));
        }
    if (order.size() == particles.size()) return;
    particles.permute(order);
    particles.resize(order.size());
    for (std::size_t i = 0; i < particles.size(); ++i) particles.id[i] = static_cast<std::int64_t>(i);
    auto renumber = [&](std::int32_t& i) { return (i = new_index[static_cast<std::size_t>(i)]) >= 0; };
    std::erase_if(bonds, [&](Bond& b) { return !(renumber(b.i) & renumber(b.j)); });
    std::erase_if(anchors, [&](Anchor& a) { return !renumber(a.i); });
}

int Solver::add_contact_class(int like) {
    const auto n = static_cast<std::size_t>(class_count()), from = static_cast<std::size_t>(like);
    // Each pair table grows by a row and a column, the new class's entries copied from `like`'s.
    auto grow = [&](auto& table) {
        if (table.empty()) return;
        auto old = table;
        table.resize((n + 1) * (n + 1));
        for (std::size_t a = 0; a <= n; ++a)
            for (std::size_t b = 0; b <= n; ++b) table[a * (n + 1) + b] = old[(a == n ? from : a) * n + (b == n ? from : b)];
    };
    grow(contact_table);
    grow(friction_model_of_pair);
    classes.push_back(classes[from]);
    return static_cast<int>(n);
}

void Solver::set_contact_params(int a, int b, const ContactParams& p) {
    const auto n = static_cast<std::size_t>(class_count());
    contact_table[static_cast<std::size_t>(a) * n + static_cast<std::size_t>(b)] = p;
    contact_table[static_cast<std::size_t>(b) * n + static_cast<std::size_t>(a)] = p;
}

void Solver::rest_here() {
    displacements_from_here(false);
    for (std::size_t i = 0; i < particles.size(); ++i) particles.velocity[i] = particles.angular_velocity[i] = Vec3{};
    for (Clump& c : clumps) c.velocity = c.momentum = Vec3{};
}

std::size_t Solver::park_escapees() {
    Particles& p = particles;
    auto outside = [&](const Vec3& x) {
        for (int a = 0; a < 3; ++a)
            if (!(x[a] >= settings.domain_lo[a] && x[a] <= settings.domain_hi[a])) return true;  // NaN counts as outside
        return false;
    };
    auto park = [&](std::size_t i) {
        p.fixed[i] = fixed_translation | fixed_rotation | fixed_left_domain;
        p.velocity[i] = p.angular_velocity[i] = Vec3{};
        p.set_inverse_inertia(i, p.mass[i], p.inertia[i]);
    };
    std::size_t parked = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.body[i] >= 0 || (p.fixed[i] & fixed_translation) || !outside(p.position[i])) continue;
        park(i);
        ++parked;
    }
    for (Clump& c : clumps) {
        const auto first = static_cast<std::size_t>(c.members.front());
        if ((p.fixed[first] & fixed_left_domain) || !outside(c.position)) continue;
        c.velocity = c.momentum = c.force = c.torque = Vec3{};
        for (const std::int32_t i : c.members) park(static_cast<std::size_t>(i));
        parked += c.members.size();
    }
    if (parked > 0) m_fixed_count = -1;
    return parked;
}

std::size_t Solver::parked_particles() const {
    return static_cast<std::size_t>(std::count_if(particles.fixed.begin(), particles.fixed.end(), [](std::uint8_t f) { return (f & fixed_left_domain) != 0; }));
}

Real Solver::parked_mass() const {
    Real m = 0;
    for (std::size_t i = 0; i < particles.size(); ++i)
        if ((particles.fixed[i] & fixed_left_domain) && particles.body[i] < 0) m += particles.mass[i];
    for (const Clump& c : clumps)
        if (particles.fixed[static_cast<std::size_t>(c.members.front())] & fixed_left_domain) m += c.mass;
    return m;
}

void Solver::displacements_from_here(bool path_lengths) {
    for (std::size_t i = 0; i < particles.size(); ++i) {
        particles.initial_position[i] = particles.position[i];
        if (path_lengths) particles.path_length[i] = 0;
    }
    for (Clump& c : clumps) c.initial_position = c.position;
}

int Solver::remove_wall(const std::string& name) {
    int removed = 0;
    for (auto& w : planes)
        if (w.active && (w.name == name || w.name.rfind(name + ".", 0) == 0)) w.active = false, ++removed;
    for (auto& m : meshes)
        if (m.active && m.name == name) m.active = false, ++removed;
    return removed;
}

}  // namespace talus::dem
