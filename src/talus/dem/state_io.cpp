// The solver's state for checkpoints: everything the next step depends on, bit for bit.
#include "talus/dem/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <istream>
#include <ostream>

#include <fmt/format.h>
#include "talus/dem/solver_internal.hpp"

namespace talus::dem {

namespace {

constexpr std::uint64_t state_magic = 0x74616c7573444543ULL;
// "talusDEC": format A's content (bonds and their breaks, the staged property tables and friction
// laws, contacts' lagged mu with their shear springs, written field by field: no struct padding;
// the force on the ground with its impulse) and the clumps (with their id, volume and initial
// centroid since format C) with their members' body index, and the new-contact friction rule
// with its per-contact flags.

/// Writes the state (StateVisitor's `loading` is false).
struct StateWriter {
    static constexpr bool loading = false;
    std::ostream& out;
    template <class T>
    void value(const T& x) {
        static_assert(std::is_arithmetic_v<T> || std::is_enum_v<T>);
        out.write(reinterpret_cast<const char*>(&x), sizeof x);
    }
    void value(const Vec3& v) {
        value(v.x);
        value(v.y);
        value(v.z);
    }
    /// A count, then each element: in one write where the elements are plain numbers.
    template <class T, class Each>
    void list(const std::vector<T>& v, Each&& each) {
        value(static_cast<std::uint64_t>(v.size()));
        if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, Vec3>) {
            static_assert(sizeof(Vec3) == 3 * sizeof(Real), "Vec3 is three packed reals");
            out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
        } else {
            for (const T& x : v) each(*this, const_cast<T&>(x));
        }
    }
};

/// Reads the state; every count is checked against what is left before anything is allocated.
struct StateReader {
    static constexpr bool loading = true;
    std::istream& in;
    template <class T>
    void value(T& x) {
        static_assert(std::is_arithmetic_v<T> || std::is_enum_v<T>);
        in.read(reinterpret_cast<char*>(&x), sizeof x);
        if (!in) throw std::runtime_error("the checkpoint's state is truncated");
    }
    void value(Vec3& v) {
        value(v.x);
        value(v.y);
        value(v.z);
    }
    template <class T, class Each>
    void list(std::vector<T>& v, Each&& each) {
        std::uint64_t n = 0;
        value(n);
        if (n > (1ULL << 34)) throw std::runtime_error("the checkpoint's state is corrupt (a list of " + std::to_string(n) + " entries)");
        v.resize(n);
        if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, Vec3>) {
            in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
            if (!in) throw std::runtime_error("the checkpoint's state is truncated");
        } else {
            for (T& x : v) each(*this, x);
        }
    }
};

// Each record field by field, one function for both directions.
template <class V>
void visit(V& v, ParallelBond::State& s) {
    v.value(s.normal_force);
    v.value(s.shear_force);
    v.value(s.bending_moment);
    v.value(s.twisting_moment);
}
template <class V>
void visit(V& v, Bond& b) {
    v.value(b.i);
    v.value(b.j);
    v.value(b.params);
    visit(v, b.state);
    v.value(b.broken);
    v.value(b.broken_at);
}
template <class V>
void visit(V& v, Anchor& a) {
    v.value(a.i);
    v.value(a.ground);
    v.value(a.rest_length);
    v.value(a.stiffness);
    v.value(a.capacity);
    v.value(a.tension);
    v.value(a.broken);
    v.value(a.broken_at);
}
template <class V>
void visit(V& v, WallLoad& w) {
    v.value(w.force);
    v.value(w.moment);
}
template <class V>
void visit(V& v, ContactParams& p) {
    v.value(p.model);
    v.value(p.modulus);
    v.value(p.shear_modulus);
    v.value(p.normal_stiffness);
    v.value(p.shear_stiffness);
    v.value(p.friction);
    v.value(p.normal_damping);
    v.value(p.shear_damping);
    v.value(p.damping_is_rate);
    v.value(p.normal_mode);
    v.value(p.slip_rule);
    v.value(p.rolling_friction);
}
template <class V>
void visit(V& v, ParallelBond::Params& p) {
    for (Real* x : {&p.normal_stiffness, &p.shear_stiffness, &p.effective_modulus, &p.stiffness_ratio, &p.radius_multiplier, &p.tensile_strength,
                    &p.cohesion, &p.shear_friction, &p.contact_friction})
        v.value(*x);
}
template <class V>
void visit(V& v, BondBreak& b) {
    v.value(b.time);
    v.value(b.position);
    v.value(b.id_i);
    v.value(b.id_j);
    v.value(b.mode);
}

template <class V, class T>
void list(V& v, std::vector<T>& items);
template <class V>
void visit(V& v, Clump& c) {
    list(v, c.members);
    list(v, c.offsets);
    v.value(c.id);
    v.value(c.volume);
    v.value(c.mass);
    v.value(c.moments);
    v.value(c.position);
    v.value(c.velocity);
    v.value(c.initial_position);
    for (Real* q : {&c.orientation.w, &c.orientation.x, &c.orientation.y, &c.orientation.z}) v.value(*q);
    v.value(c.momentum);
    v.value(c.force);
    v.value(c.torque);
    v.value(c.contact_class);
}

/// A list of plain numbers, or of records with a visit().
template <class V, class T>
void list(V& v, std::vector<T>& items) {
    v.list(items, [](V& vv, T& x) {
        if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, Vec3>)
            vv.value(x);
        else
            visit(vv, x);
    });
}

}  // namespace

/// Everything the next step depends on, in one order for saving and loading (Solver is const
/// when saving: the writer only reads).
template <class V>
void visit_state(Solver& s, V& v, std::vector<std::int32_t>& thread_begin, std::vector<std::uint8_t>& active) {
    v.value(s.m_time);
    v.value(s.m_steps);
    v.value(s.m_rebuilds);
    v.value(s.m_friction_work);
    v.value(s.m_damping_work);
    Particles& p = s.particles;
    for (std::vector<Vec3>* a : {&p.position, &p.velocity, &p.angular_velocity, &p.force, &p.torque, &p.initial_position}) list(v, *a);
    for (std::vector<Real>* a : {&p.radius, &p.mass, &p.inertia, &p.inv_mass, &p.inv_inertia, &p.path_length}) list(v, *a);
    list(v, p.material);
    list(v, p.group);
    list(v, p.contact_class);
    list(v, p.fixed);
    list(v, p.id);
    list(v, s.m_offsets);
    list(v, s.m_partners);
    list(v, s.m_shear);
    list(v, s.m_rolling);
    list(v, s.m_reference_position);
    list(v, s.m_wall_count);
    list(v, s.m_wall_key);
    list(v, s.m_wall_shear);
    list(v, s.m_wall_overlap);
    list(v, s.m_wall_rolling);
    list(v, s.m_mesh_cand_offsets);
    list(v, s.m_mesh_candidates);
    list(v, thread_begin);
    list(v, active);
    list(v, s.m_plane_loads);
    list(v, s.m_mesh_loads);
    v.value(s.m_ground_force);
    v.value(s.m_ground_impulse);
    list(v, s.bonds);
    v.value(s.m_broken_tension);
    v.value(s.m_broken_shear);
    list(v, s.anchors);
    v.value(s.m_anchors_broken);
    list(v, s.contact_table);  // stages scale strengths: the tables in force are state
    list(v, s.bond_params);
    list(v, p.friction);
    list(v, p.normal_stress);
    v.value(s.m_force_pass);
    v.list(s.m_contact_law, [](V& vv, ContactLaw& c) {
        vv.value(c.shear);
        vv.value(c.slip);
        vv.value(c.mu);
        vv.value(c.pass);
    });
    list(v, s.m_wall_slip);
    list(v, s.m_wall_mu);
    list(v, s.friction_model_of_pair);
    list(v, s.m_bond_breaks);
    list(v, p.body);
    list(v, s.clumps);
    v.value(s.m_hold);
    v.value(s.m_new_mu);
    list(v, s.m_held);
    list(v, s.m_wall_held);
}

void Solver::save_state(std::ostream& out) const {
    StateWriter w{out};
    w.value(state_magic);
    std::vector<std::int32_t> thread_begin = m_thread_begin;
    std::vector<std::uint8_t> active;
    for (const auto& wall : planes) active.push_back(wall.active);
    for (const auto& wall : meshes) active.push_back(wall.active);
    visit_state(const_cast<Solver&>(*this), w, thread_begin, active);  // the writer reads only
}

void Solver::load_state(std::istream& in) {
    StateReader r{in};
    std::uint64_t magic = 0;
    r.value(magic);
    if (magic != state_magic && (magic >> 8) == (state_magic >> 8))
        throw std::runtime_error(
            fmt::format("the checkpoint was written by another version of talus (format {}, this one reads {}); rerun from the start",
                        static_cast<char>(magic & 0xff), static_cast<char>(state_magic & 0xff)));
    if (magic != state_magic) throw std::runtime_error("not a talus DEM checkpoint");
    const std::size_t class_pairs = contact_table.size(), walls = planes.size() + meshes.size();
    std::vector<std::int32_t> thread_begin;
    std::vector<std::uint8_t> active;
    visit_state(*this, r, thread_begin, active);
    Particles& p = particles;
    const std::size_t n_loaded = p.position.size();
    m_wall_slots = n_loaded ? static_cast<int>(m_wall_key.size() / n_loaded) : initial_wall_slots;  // slots may have grown
    for (std::size_t size : {p.velocity.size(), p.radius.size(), p.mass.size(), p.id.size(), p.body.size(), m_wall_count.size(), m_reference_position.size()})
        if (size != n_loaded) throw std::runtime_error("checkpoint particle arrays differ in length: it is corrupt");
    for (const Clump& c : clumps)
        for (const std::int32_t i : c.members)
            if (i < 0 || static_cast<std::size_t>(i) >= n_loaded || c.members.size() != c.offsets.size() || !(c.mass > 0))
                throw std::runtime_error("checkpoint clumps do not match its particles: it is corrupt");
    if (m_offsets.size() != n_loaded + 1 || m_partners.size() != static_cast<std::size_t>(m_offsets.back()) ||
        m_wall_key.size() != n_loaded * static_cast<std::size_t>(m_wall_slots) || m_wall_slots < 1 || m_wall_slots > max_wall_slots)
        throw std::runtime_error("checkpoint contact lists do not match its particles: it is corrupt");
    if (active.size() != walls) throw std::runtime_error("checkpoint walls do not match the scenario");
    if (m_hold && (m_held.size() != m_partners.size() || m_wall_held.size() != m_wall_key.size()))
        throw std::runtime_error("checkpoint contact flags do not match its contact lists: it is corrupt");
    for (std::size_t w = 0; w < planes.size(); ++w) planes[w].active = active[w];
    for (std::size_t w = 0; w < meshes.size(); ++w) meshes[w].active = active[planes.size() + w];
    if (contact_table.size() != class_pairs) throw std::runtime_error("checkpoint contact classes do not match the scenario");
    if (!friction_model_of_pair.empty() && friction_model_of_pair.size() != contact_table.size())
        throw std::runtime_error("checkpoint friction laws do not match the scenario");
    m_counted_breaks = m_bond_breaks.size();
    if (static_cast<int>(thread_begin.size()) != settings.threads + 1) {
        throw std::runtime_error("the checkpoint was written with " + std::to_string(thread_begin.size() - 1) +
                                 " threads; resume with the same thread count for a bit-identical result");
    }
    m_thread_begin = thread_begin;
    update_thread_reach();
    m_thread_normal.assign(static_cast<std::size_t>(settings.threads), {});
    prepare();             // the flags of the loaded tables first, so the loaded slips are kept
    fit_friction_state();  // and the contacts' last mu: the laws are the checkpoint's
    map_bond_contacts();
    m_index_of_id.clear();
    for (std::size_t i = 0; i < p.size(); ++i) {
        const auto id = static_cast<std::size_t>(p.id[i]);
        if (id >= m_index_of_id.size()) m_index_of_id.resize(id + 1, -1);
        m_index_of_id[id] = static_cast<std::int64_t>(i);
    }
    m_thread_force.assign(static_cast<std::size_t>(settings.threads), std::vector<Vec3>(settings.threads > 1 ? p.size() : 0));
    m_thread_trouble.assign(static_cast<std::size_t>(settings.threads), Trouble{});
    m_thread_breaks.assign(static_cast<std::size_t>(settings.threads), {});
    m_thread_torque.assign(static_cast<std::size_t>(settings.threads), std::vector<Vec3>(settings.threads > 1 ? p.size() : 0));
}

}  // namespace talus::dem
