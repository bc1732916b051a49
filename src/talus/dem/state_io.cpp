// The solver's state for checkpoints: everything the next step depends on, bit for bit.
#include "talus/dem/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <istream>
#include <ostream>

#include <fmt/format.h>
#include "talus/dem/solver_internal.hpp"

namespace talus::dem {

// ---- checkpoint state -------------------------------------------------------------------------

namespace {
template <class T>
void write_vec(std::ostream& out, const std::vector<T>& v) {
    const std::uint64_t n = v.size();
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}
template <class T>
void read_vec(std::istream& in, std::vector<T>& v) {
    std::uint64_t n = 0;
    in.read(reinterpret_cast<char*>(&n), sizeof n);
    if (!in || n > (1ULL << 34)) throw std::runtime_error("checkpoint is truncated or corrupt");
    v.resize(n);
    in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}
template <class T>
void write_pod(std::ostream& out, const T& x) {
    out.write(reinterpret_cast<const char*>(&x), sizeof x);
}
template <class T>
void read_pod(std::istream& in, T& x) {
    in.read(reinterpret_cast<char*>(&x), sizeof x);
}
constexpr std::uint64_t state_magic =
    0x74616c7573444538ULL;  // "talusDE8": with bonds and their breaks, the (staged) property tables and friction laws, contacts' lagged mu (with their shear springs), bonds' shear friction as tan(phi)
}  // namespace

void Solver::save_state(std::ostream& out) const {
    write_pod(out, state_magic);
    write_pod(out, m_time);
    write_pod(out, m_steps);
    write_pod(out, m_rebuilds);
    write_pod(out, m_friction_work);
    write_pod(out, m_damping_work);
    const Particles& p = particles;
    write_vec(out, p.position);
    write_vec(out, p.velocity);
    write_vec(out, p.angular_velocity);
    write_vec(out, p.force);
    write_vec(out, p.torque);
    write_vec(out, p.initial_position);
    write_vec(out, p.radius);
    write_vec(out, p.mass);
    write_vec(out, p.inertia);
    write_vec(out, p.inv_mass);
    write_vec(out, p.inv_inertia);
    write_vec(out, p.path_length);
    write_vec(out, p.material);
    write_vec(out, p.group);
    write_vec(out, p.contact_class);
    write_vec(out, p.fixed);
    write_vec(out, p.id);
    write_vec(out, m_offsets);
    write_vec(out, m_partners);
    write_vec(out, m_shear);
    write_vec(out, m_rolling);
    write_vec(out, m_reference_position);
    write_vec(out, m_wall_count);
    write_vec(out, m_wall_key);
    write_vec(out, m_wall_shear);
    write_vec(out, m_wall_overlap);
    write_vec(out, m_wall_rolling);
    write_vec(out, m_mesh_cand_offsets);
    write_vec(out, m_mesh_candidates);
    write_vec(out, m_thread_begin);
    std::vector<std::uint8_t> active;
    for (const auto& w : planes) active.push_back(w.active);
    for (const auto& w : meshes) active.push_back(w.active);
    write_vec(out, active);
    write_vec(out, m_plane_loads);
    write_vec(out, m_mesh_loads);
    write_vec(out, bonds);
    write_pod(out, m_broken_tension);
    write_pod(out, m_broken_shear);
    write_vec(out, anchors);
    write_pod(out, m_anchors_broken);
    write_vec(out, contact_table);  // stages scale strengths: the tables in force are state
    write_vec(out, bond_params);
    write_vec(out, p.friction);
    write_vec(out, p.normal_stress);
    write_pod(out, m_force_pass);
    write_vec(out, m_contact_law);
    write_vec(out, m_wall_slip);
    write_vec(out, m_wall_mu);
    write_vec(out, friction_model_of_pair);
    write_vec(out, m_bond_breaks);
}

void Solver::load_state(std::istream& in) {
    std::uint64_t magic = 0;
    read_pod(in, magic);
    if (magic != state_magic && (magic >> 8) == (state_magic >> 8))
        throw std::runtime_error(
            fmt::format("the checkpoint was written by another version of talus (format {}, this one reads {}); rerun from the start",
                        static_cast<char>(magic & 0xff), static_cast<char>(state_magic & 0xff)));
    if (magic != state_magic) throw std::runtime_error("not a talus DEM checkpoint");
    read_pod(in, m_time);
    read_pod(in, m_steps);
    read_pod(in, m_rebuilds);
    read_pod(in, m_friction_work);
    read_pod(in, m_damping_work);
    Particles& p = particles;
    read_vec(in, p.position);
    read_vec(in, p.velocity);
    read_vec(in, p.angular_velocity);
    read_vec(in, p.force);
    read_vec(in, p.torque);
    read_vec(in, p.initial_position);
    read_vec(in, p.radius);
    read_vec(in, p.mass);
    read_vec(in, p.inertia);
    read_vec(in, p.inv_mass);
    read_vec(in, p.inv_inertia);
    read_vec(in, p.path_length);
    read_vec(in, p.material);
    read_vec(in, p.group);
    read_vec(in, p.contact_class);
    read_vec(in, p.fixed);
    read_vec(in, p.id);
    read_vec(in, m_offsets);
    read_vec(in, m_partners);
    read_vec(in, m_shear);
    read_vec(in, m_rolling);
    read_vec(in, m_reference_position);
    read_vec(in, m_wall_count);
    read_vec(in, m_wall_key);
    read_vec(in, m_wall_shear);
    read_vec(in, m_wall_overlap);
    read_vec(in, m_wall_rolling);
    const std::size_t n_loaded = p.position.size();
    m_wall_slots = n_loaded ? static_cast<int>(m_wall_key.size() / n_loaded) : initial_wall_slots;  // slots may have grown
    for (std::size_t size : {p.velocity.size(), p.radius.size(), p.mass.size(), p.id.size(), m_wall_count.size(), m_reference_position.size()})
        if (size != n_loaded) throw std::runtime_error("checkpoint particle arrays differ in length: it is corrupt");
    if (m_offsets.size() != n_loaded + 1 || m_partners.size() != static_cast<std::size_t>(m_offsets.back()) ||
        m_wall_key.size() != n_loaded * static_cast<std::size_t>(m_wall_slots) || m_wall_slots < 1 || m_wall_slots > max_wall_slots)
        throw std::runtime_error("checkpoint contact lists do not match its particles: it is corrupt");
    read_vec(in, m_mesh_cand_offsets);
    read_vec(in, m_mesh_candidates);
    std::vector<std::int32_t> thread_begin;
    read_vec(in, thread_begin);
    std::vector<std::uint8_t> active;
    read_vec(in, active);
    if (active.size() != planes.size() + meshes.size()) throw std::runtime_error("checkpoint walls do not match the scenario");
    for (std::size_t w = 0; w < planes.size(); ++w) planes[w].active = active[w];
    for (std::size_t w = 0; w < meshes.size(); ++w) meshes[w].active = active[planes.size() + w];
    read_vec(in, m_plane_loads);
    read_vec(in, m_mesh_loads);
    read_vec(in, bonds);
    read_pod(in, m_broken_tension);
    read_pod(in, m_broken_shear);
    read_vec(in, anchors);
    read_pod(in, m_anchors_broken);
    std::vector<LinearContact::Params> table;
    read_vec(in, table);
    if (table.size() != contact_table.size()) throw std::runtime_error("checkpoint contact classes do not match the scenario");
    contact_table = table;
    read_vec(in, bond_params);
    read_vec(in, p.friction);
    read_vec(in, p.normal_stress);
    read_pod(in, m_force_pass);
    read_vec(in, m_contact_law);
    read_vec(in, m_wall_slip);
    read_vec(in, m_wall_mu);
    std::vector<std::int32_t> law_of_pair;
    read_vec(in, law_of_pair);
    if (!law_of_pair.empty() && law_of_pair.size() != contact_table.size())
        throw std::runtime_error("checkpoint friction laws do not match the scenario");
    friction_model_of_pair = law_of_pair;
    read_vec(in, m_bond_breaks);
    m_counted_breaks = m_bond_breaks.size();
    if (!in) throw std::runtime_error("checkpoint is truncated");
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
