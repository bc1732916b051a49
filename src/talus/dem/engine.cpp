#include "talus/dem/engine.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <istream>
#include <numbers>
#include <ostream>
#include <spdlog/spdlog.h>
#include <stdexcept>

#include "talus/core/error.hpp"
#include "talus/scenario/resolved.hpp"

namespace talus::dem {

static_assert(fixed_translation == 1, "run::ParticleView::translation_fixed reads bit 1");

namespace {

std::vector<double> flat(const std::vector<Vec3>& v) {
    std::vector<double> out(3 * v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
        out[3 * i] = v[i].x;
        out[3 * i + 1] = v[i].y;
        out[3 * i + 2] = v[i].z;
    }
    return out;
}

run::Field real_field(const std::string& name, int components, std::vector<double> values) {
    run::Field f;
    f.name = name;
    f.components = components;
    f.real = std::move(values);
    return f;
}

double percent(double part, double whole) { return whole > 0 ? 100.0 * part / whole : 0.0; }

}  // namespace

std::string Engine::resolved_scenario() const { return scenario::resolved_scenario_toml(m_sc, m_built); }

run::ParticleView Engine::particles() const {
    const Particles& p = solver().particles;
    run::ParticleView v;
    v.count = p.size();
    v.position = p.position.data();
    v.velocity = p.velocity.data();
    v.initial_position = p.initial_position.data();
    v.spin = p.angular_velocity.data();
    v.force = p.force.data();
    v.mass = p.mass.data();
    v.radius = p.radius.data();
    v.id = p.id.data();
    v.group = p.group.data();
    v.fixed = p.fixed.data();
    if (!solver().clumps.empty()) {
        const ClumpViews& c = clump_views();
        v.mass = c.mass.data();
        v.clump = c.clump.data();
    }
    return v;
}

const Engine::ClumpViews& Engine::clump_views() const {
    ClumpViews& c = m_views;
    const Solver& s = solver();
    if (c.steps == s.steps() && c.generation == m_generation) return c;
    c.steps = s.steps();
    c.generation = m_generation;
    const Particles& p = s.particles;
    const std::size_t n = p.size();
    c.clump.assign(n, -1);
    c.mass = p.mass;
    c.body_of.assign(n, -1);
    for (auto* v : {&c.position, &c.velocity, &c.initial_position, &c.spin, &c.force}) v->clear();
    for (auto* v : {&c.body_mass, &c.radius}) v->clear();
    c.id.clear();
    c.group.clear();
    c.fixed.clear();
    auto add = [&](const Vec3& x, const Vec3& v, const Vec3& x0, const Vec3& w, const Vec3& f, Real m, Real r, std::int64_t id, std::int32_t g,
                   std::uint8_t fixed) {
        c.position.push_back(x);
        c.velocity.push_back(v);
        c.initial_position.push_back(x0);
        c.spin.push_back(w);
        c.force.push_back(f);
        c.body_mass.push_back(m);
        c.radius.push_back(r);
        c.id.push_back(id);
        c.group.push_back(g);
        c.fixed.push_back(fixed);
    };
    for (std::size_t i = 0; i < n; ++i) {
        if (p.body[i] >= 0) continue;
        c.body_of[i] = static_cast<std::int64_t>(c.id.size());
        add(p.position[i], p.velocity[i], p.initial_position[i], p.angular_velocity[i], p.force[i], p.mass[i], p.radius[i], p.id[i], p.group[i],
            p.fixed[i]);
    }
    for (const Clump& b : s.clumps) {
        // A member's share of the clump's mass goes by its sphere's volume (overlaps once in the whole).
        Real spheres = 0;
        for (const std::int32_t i : b.members) spheres += std::pow(p.radius[static_cast<std::size_t>(i)], 3);
        const auto body = static_cast<std::int64_t>(c.id.size());
        for (const std::int32_t i : b.members) {
            const auto q = static_cast<std::size_t>(i);
            c.clump[q] = b.id;
            c.mass[q] = b.mass * std::pow(p.radius[q], 3) / spheres;
            c.body_of[q] = body;
        }
        const auto first = static_cast<std::size_t>(b.members.front());
        add(b.position, b.velocity, b.initial_position, b.angular_velocity(), b.force, b.mass, std::cbrt(3 * b.volume / (4 * std::numbers::pi)), b.id, p.group[first],
            p.fixed[first]);  // a parked clump is fixed, as its members
    }
    return c;
}

run::ParticleView Engine::bodies() const {
    if (solver().clumps.empty()) return particles();
    const ClumpViews& c = clump_views();
    run::ParticleView v;
    v.count = c.id.size();
    v.position = c.position.data();
    v.velocity = c.velocity.data();
    v.initial_position = c.initial_position.data();
    v.spin = c.spin.data();
    v.force = c.force.data();
    v.mass = c.body_mass.data();
    v.radius = c.radius.data();
    v.id = c.id.data();
    v.group = c.group.data();
    v.fixed = c.fixed.data();
    return v;
}

std::int64_t Engine::body_index_of(std::int64_t id) const {
    const std::int64_t i = index_of(id);
    if (i < 0 || solver().clumps.empty()) return i;
    return clump_views().body_of[static_cast<std::size_t>(i)];
}

run::Field Engine::body_field(const std::string& name) const {
    run::Field f = field(name);
    if (solver().clumps.empty()) return f;
    const ClumpViews& c = clump_views();
    const Solver& s = solver();
    const auto k = static_cast<std::size_t>(f.components);
    run::Field out;
    out.name = f.name;
    out.components = f.components;
    out.integral = f.integral;
    const std::size_t bodies = c.id.size();
    (f.integral ? out.integer.resize(bodies * k) : out.real.resize(bodies * k));
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
        if (s.particles.body[i] >= 0) continue;
        const auto b = static_cast<std::size_t>(c.body_of[i]);
        for (std::size_t q = 0; q < k; ++q) {
            if (f.integral)
                out.integer[b * k + q] = f.integer[i * k + q];
            else
                out.real[b * k + q] = f.real[i * k + q];
        }
    }
    for (const Clump& cl : s.clumps) {
        const auto first = static_cast<std::size_t>(cl.members.front());
        const auto b = static_cast<std::size_t>(c.body_of[first]);
        for (std::size_t q = 0; q < k; ++q) {
            if (f.integral) {
                out.integer[b * k + q] = f.integer[first * k + q];
                continue;
            }
            double sum = 0;
            for (const std::int32_t i : cl.members) sum += f.real[static_cast<std::size_t>(i) * k + q];
            out.real[b * k + q] = sum / static_cast<double>(cl.members.size());
        }
    }
    return out;
}

std::vector<std::string> Engine::frame_fields(const std::vector<std::string>& asked) const {
    auto wants = [&](const char* f) { return std::find(asked.begin(), asked.end(), f) != asked.end(); };
    const bool laws = !solver().friction_models.empty();  // friction and normal stress always, with laws
    std::vector<std::string> out;
    for (const char* f : {"material", "angular_velocity", "force", "path_length", "speed"})
        if (wants(f)) out.emplace_back(f);
    if (laws || wants("friction")) out.emplace_back("friction");
    if (laws || wants("normal_stress")) out.emplace_back("normal_stress");
    if (!solver().clumps.empty()) out.emplace_back("clump");  // which block a member sphere is of
    return out;
}

run::Field Engine::field(const std::string& name) const {
    const Solver& s = solver();
    const Particles& p = s.particles;
    if (name == "material") {
        run::Field f;
        f.name = name;
        f.integral = true;
        f.integer = p.material;
        return f;
    }
    if (name == "clump") {
        run::Field f;
        f.name = name;
        f.integral = true;
        f.integer.assign(p.size(), -1);
        for (const Clump& c : s.clumps)
            for (const std::int32_t i : c.members) f.integer[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(c.id);
        return f;
    }
    if (name == "angular_velocity") return real_field(name, 3, flat(p.angular_velocity));
    if (name == "force") return real_field(name, 3, flat(p.force));
    if (name == "path_length") return real_field(name, 1, p.path_length);
    if (name == "speed") {
        std::vector<double> v(p.size());
        for (std::size_t i = 0; i < p.size(); ++i) v[i] = norm(p.velocity[i]);
        return real_field(name, 1, std::move(v));
    }
    if (name == "friction") return real_field(name, 1, s.friction_field());
    if (name == "normal_stress") return real_field(name, 1, s.normal_stress_field());
    throw std::out_of_range("the DEM engine has no particle field \"" + name + "\"");
}

std::vector<std::string> Engine::monitor_fields() const {
    if (m_sc.friction_laws.empty()) return {};
    return {"normal_stress", "friction"};
}

std::vector<run::Scalar> Engine::energy() const {
    const Energy e = solver().energy();
    return {{"kinetic_energy", e.kinetic},
            {"potential_energy", e.potential},
            {"elastic_energy", e.elastic},
            {"friction_dissipated", e.friction_dissipated},
            {"damping_dissipated", e.damping_dissipated}};
}

std::vector<std::string> Engine::counter_names() const {
    std::vector<std::string> c{"contacts", "unbalanced_ratio"};
    if (!m_sc.bonds.empty()) c.insert(c.end(), {"bonds_intact", "bonds_broken_tension", "bonds_broken_shear"});
    if (!m_sc.anchors.empty()) c.insert(c.end(), {"anchors_intact", "anchors_broken"});
    return c;
}

std::vector<double> Engine::counters() const {
    const Solver& s = solver();
    std::vector<double> c{static_cast<double>(s.contact_count()), *equilibrium()};
    if (!m_sc.bonds.empty()) {
        const auto broken = s.bonds_broken_tension() + s.bonds_broken_shear();
        c.insert(c.end(), {static_cast<double>(static_cast<std::int64_t>(s.bonds.size()) - broken), static_cast<double>(s.bonds_broken_tension()),
                           static_cast<double>(s.bonds_broken_shear())});
    }
    if (!m_sc.anchors.empty())
        c.insert(c.end(),
                 {static_cast<double>(static_cast<std::int64_t>(s.anchors.size()) - s.anchors_broken()), static_cast<double>(s.anchors_broken())});
    return c;
}

std::optional<double> Engine::equilibrium() const {
    if (!m_ratio || m_ratio->first != solver().steps()) m_ratio = {solver().steps(), solver().unbalanced_force_ratio()};
    return m_ratio->second;
}

std::vector<run::GroupContact> Engine::contacts_between(const std::vector<int>& a, const std::vector<int>& b) const {
    const std::size_t groups = m_built.scene.group_names.size();
    std::vector<char> in_a(groups, 0), in_b(groups, 0);
    for (const int g : a) in_a[static_cast<std::size_t>(g)] = 1;
    for (const int g : b) in_b[static_cast<std::size_t>(g)] = 1;
    std::vector<run::GroupContact> out;
    for (const auto& c : solver().contacts_between(in_a, in_b)) out.push_back({c.point, c.normal, c.force});
    return out;
}

std::vector<run::Boundary> Engine::boundaries() const {
    const Solver& s = solver();
    std::vector<run::Boundary> out;
    for (std::size_t w = 0; w < s.planes.size(); ++w) {
        run::Boundary b;
        b.name = s.planes[w].name;
        b.plane_point = s.planes[w].point;
        b.plane_normal = s.planes[w].normal;
        b.active = s.planes[w].active;
        if (w < s.plane_loads().size()) {  // none before initialize()
            b.force = s.plane_loads()[w].force;
            b.moment = s.plane_loads()[w].moment;
        }
        out.push_back(b);
    }
    for (std::size_t w = 0; w < s.meshes.size(); ++w) {
        run::Boundary b;
        b.name = s.meshes[w].name;
        b.mesh = &s.meshes[w].mesh;
        b.active = s.meshes[w].active;
        if (w < s.mesh_loads().size()) {
            b.force = s.mesh_loads()[w].force;
            b.moment = s.mesh_loads()[w].moment;
        }
        out.push_back(b);
    }
    return out;
}

run::GroundLoad Engine::ground_load() const { return {solver().ground_force(), solver().ground_impulse()}; }

std::vector<run::LineSeries> Engine::line_series() const {
    const Solver& s = solver();
    const Particles& p = s.particles;
    std::vector<run::LineSeries> out;
    if (!m_sc.bonds.empty()) {  // cracks show as the broken lines
        run::LineSeries l;
        l.name = "bonds";
        l.scalars = "state";
        run::Field state, fn, fs, when;
        state.name = "state";
        state.integral = true;
        fn.name = "normal_force";
        fs.name = "shear_force";
        when.name = "broken_at";
        for (const Bond& b : s.bonds) {
            l.ends.push_back(p.position[static_cast<std::size_t>(b.i)]);
            l.ends.push_back(p.position[static_cast<std::size_t>(b.j)]);
            state.integer.push_back(b.broken);
            fn.real.push_back(b.state.normal_force);
            fs.real.push_back(norm(b.state.shear_force));
            when.real.push_back(b.broken ? b.broken_at : -1.0);
        }
        l.cell_data = {state, fn, fs, when};
        out.push_back(std::move(l));
    }
    if (!m_sc.anchors.empty()) {
        run::LineSeries l;
        l.name = "anchors";
        l.scalars = "state";
        run::Field state, tension;
        state.name = "state";
        state.integral = true;
        tension.name = "tension";
        for (const Anchor& a : s.anchors) {
            l.ends.push_back(p.position[static_cast<std::size_t>(a.i)]);
            l.ends.push_back(a.ground);
            state.integer.push_back(a.broken);
            tension.real.push_back(a.broken ? 0.0 : a.tension);
        }
        l.cell_data = {state, tension};
        out.push_back(std::move(l));
    }
    return out;
}

std::vector<run::Table> Engine::tables() const {
    // Every bond break, in order: the crack events `talus cracks` clusters into crack traces.
    const Solver& s = solver();
    if (s.bonds.empty()) return {};
    fmt::memory_buffer out;
    fmt::format_to(std::back_inserter(out), "time,x,y,z,mode,id_i,id_j\n");
    for (const BondBreak& b : s.bond_breaks())
        fmt::format_to(std::back_inserter(out), "{:.9g},{:.9g},{:.9g},{:.9g},{},{},{}\n", b.time, b.position.x, b.position.y, b.position.z,
                       b.mode == static_cast<int>(ParallelBond::Break::tension) ? "tension" : "shear", b.id_i, b.id_j);
    return {{"bond_breaks.csv", fmt::to_string(out)}};
}

std::vector<run::Scalar> Engine::stage_figures() const {
    const Solver& s = solver();
    const auto bonds = static_cast<double>(s.bonds.size()), anchors = static_cast<double>(s.anchors.size());
    const auto bonds_broken = static_cast<double>(s.bonds_broken_tension() + s.bonds_broken_shear()),
               anchors_broken = static_cast<double>(s.anchors_broken());
    return {{"bonds_broken", bonds_broken},
            {"bonds_broken_percent", percent(bonds_broken, bonds)},
            {"anchors_broken", anchors_broken},
            {"anchors_broken_percent", percent(anchors_broken, anchors)}};
}

void Engine::describe(run::Json& j) const {
    const Solver& s = solver();
    j["neighbour_rebuilds"] = s.rebuilds();
    if (s.settings.domain) {
        auto box = [](const Vec3& v) {  // null where unbounded (y in 2D)
            run::Json a = run::Json::array();
            for (int k = 0; k < 3; ++k) a.push_back(std::isfinite(v[k]) ? run::Json(v[k]) : run::Json(nullptr));
            return a;
        };
        j["domain"] = {{"min", box(s.settings.domain_lo)},
                       {"max", box(s.settings.domain_hi)},
                       {"left_particles", s.parked_particles()},
                       {"left_mass_kg", s.parked_mass()}};
    }
    j["skin"] = s.settings.skin;
    if (!s.anchors.empty()) {
        double max_tension = 0;
        for (const auto& a : s.anchors) max_tension = std::max(max_tension, a.broken ? 0.0 : a.tension);
        j["anchors"] = {{"installed", s.anchors.size()},
                        {"broken", s.anchors_broken()},
                        {"broken_percent", percent(static_cast<double>(s.anchors_broken()), static_cast<double>(s.anchors.size()))},
                        {"max_tension_N", max_tension}};
    }
    if (!s.clumps.empty()) {
        // A clump's mass is its union's; the members' spheres together would count overlaps twice.
        std::size_t members = 0;
        double mass = 0, sphere_mass = 0;
        for (const Clump& c : s.clumps) {
            members += c.members.size();
            mass += c.mass;
            for (const std::int32_t i : c.members) sphere_mass += s.particles.mass[static_cast<std::size_t>(i)];
        }
        j["clumps"] = {{"count", s.clumps.size()}, {"member_spheres", members}, {"mass_kg", mass}, {"members_sphere_mass_kg", sphere_mass}};
    }
    if (!m_sc.bonds.empty()) {
        run::Json b = {{"made", s.bonds.size()}, {"broken_tension", s.bonds_broken_tension()}, {"broken_shear", s.bonds_broken_shear()}};
        // Bonds on a joint use the parameter set of their (bond table, joint set) pair.
        const std::size_t own = m_built.own_bond_params, joints = m_sc.joint_sets.size();
        std::vector<long long> cut(joints, 0);
        for (const auto& bond : s.bonds)
            if (static_cast<std::size_t>(bond.params) >= own) ++cut[(static_cast<std::size_t>(bond.params) - own) % joints];
        for (std::size_t k = 0; k < joints; ++k) b["cut_by_" + m_sc.joint_sets[k].name] = cut[k];
        j["bonds"] = b;
    }
}

void Engine::begin_stage(const scenario::StageSpec& st) {
    Solver& s = solver();
    m_ratio.reset();
    ++m_generation;
    if (s.settings.density_scaled) {  // the last stage's density scaling ends: true inertia and dt again
        s.settings.density_scaled = false;
        s.settings.dt = m_unscaled_dt;
        s.restore_inertia();
    }
    if (st.install) {
        scenario::install_bonds_and_anchors(m_built, m_sc);
        spdlog::info("stage \"{}\": {} bonds and {} anchors installed", st.name, s.bonds.size(), s.anchors.size());
        // The settled packing may bond more pairs than the built one: the step must stay stable.
        const double critical = s.critical_time_step();
        if (m_built.scene.dt_auto && m_sc.simulation.dt_safety * critical < s.settings.dt) {
            s.settings.dt = m_sc.simulation.dt_safety * critical;
            spdlog::info("dt lowered to {:.4g} s for the installed bonds (critical {:.4g} s)", s.settings.dt, critical);
        } else if (!m_built.scene.dt_auto && s.settings.dt > critical) {
            throw SimulationError(
                fmt::format("with the bonds installed by stage \"{}\" the critical time step is {:.4g} s, below simulation.dt = {:.4g} s; "
                            "expected a smaller dt, or dt = \"auto\"",
                            st.name, critical, s.settings.dt));
        }
    }
    for (const auto& name : st.remove_walls) s.remove_wall(name);
    if (st.reset_displacement) s.displacements_from_here(true);
    scenario::apply_strengths(m_built, st.strengths);
    s.set_new_contact_friction(st.new_contact_friction);  // on the contacts as they are now; a stage without it ends the rule
    scenario::apply_stage_motion(m_built, st);
    if (st.reset_displacement) s.reset_friction_history();  // the laws' d counts from here too
    if (st.density_scaling) {
        m_unscaled_dt = s.settings.dt;
        s.settings.dt *= *st.density_scaling;
        s.settings.density_scaled = true;
        s.scale_inertia();
        spdlog::info("stage \"{}\": density scaling, dt = {:.4g} s ({} x {:.4g} s)", st.name, s.settings.dt, *st.density_scaling, m_unscaled_dt);
    }
}

void Engine::resume_stages(const scenario::Scenario& sc, int current) {
    ++m_generation;  // a stage's motion may set velocities
    for (int k = 0; k <= current && k < static_cast<int>(sc.stages.size()); ++k)
        if (sc.stages[static_cast<std::size_t>(k)].install) m_built.installed = true;
    if (current >= 0 && current < static_cast<int>(sc.stages.size())) {  // not in the state: the stage's settings
        const scenario::StageSpec& st = sc.stages[static_cast<std::size_t>(current)];
        scenario::apply_stage_motion(m_built, st);
        // The scaled inertia and dt are in the checkpoint, the true dt beside them (save()).
        solver().settings.density_scaled = st.density_scaling.has_value();
    }
}

void Engine::save(std::ostream& out) const {
    const double step = solver().settings.dt;  // a stage may have lowered it, or scaled it
    out.write(reinterpret_cast<const char*>(&step), sizeof step);
    out.write(reinterpret_cast<const char*>(&m_unscaled_dt), sizeof m_unscaled_dt);
    solver().save_state(out);
}

void Engine::load(std::istream& in) {
    m_ratio.reset();
    ++m_generation;
    double step = 0;
    in.read(reinterpret_cast<char*>(&step), sizeof step);
    in.read(reinterpret_cast<char*>(&m_unscaled_dt), sizeof m_unscaled_dt);
    if (!in || !(step > 0)) throw std::runtime_error("the checkpoint's time step is missing or not positive");
    solver().settings.dt = step;
    solver().load_state(in);
}

}  // namespace talus::dem
