#include "talus/scenario/resolved.hpp"

#include "talus/dem/contact_models.hpp"

#include "talus/scenario/keys.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <sstream>
#include <toml++/toml.h>

namespace talus::scenario {

namespace {
toml::array vec(const Vec3& v) { return toml::array{v.x, v.y, v.z}; }

toml::table region_table(const RegionSpec& g) {
    toml::table region{{"kind", g.kind}};
    if (g.kind == "box") {
        region.insert("min", vec(g.min));
        region.insert("max", vec(g.max));
    } else if (g.kind == "sphere") {
        region.insert("center", vec(g.center));
        region.insert("radius", g.radius);
    } else {
        if (!g.polygon.empty()) region.insert(g.kind == "polygon" ? "file" : "polygon", g.polygon.string());
        if (!g.top.empty()) region.insert("top", g.top.string());
        if (!g.bottom.empty()) region.insert("bottom", g.bottom.string());
        if (g.zmin) region.insert("zmin", *g.zmin);
        if (g.zmax) region.insert("zmax", *g.zmax);
    }
    return region;
}
const char* mode_name(dem::LinearContact::NormalMode m) { return m == dem::LinearContact::NormalMode::full ? "full" : "no_tension"; }
const char* slip_name(dem::LinearContact::SlipRule r) { return r == dem::LinearContact::SlipRule::pfc ? "pfc" : "lammps"; }
/// A bond's shear strength as it was given: a strength, or a cohesion with a friction angle.
void insert_shear_strength(toml::table& t, Real cohesion, Real shear_friction) {
    if (shear_friction > 0) {
        t.insert("cohesion", cohesion);
        t.insert("friction_angle", fmt::format("{} rad", std::atan(shear_friction)));
    } else {
        t.insert("shear_strength", cohesion);
    }
}
}  // namespace

std::string resolved_scenario_toml(const Scenario& sc, const BuiltSimulation& built) {
    const dem::Solver& s = built.solver;
    toml::table root;
    toml::table simulation{{"method", sc.simulation.method},       {"dimension", sc.simulation.dimension},         {"dt", s.settings.dt},
                           {"dt_safety", sc.simulation.dt_safety}, {"gravity", vec(s.settings.gravity)},           {"seed", sc.simulation.seed},
                           {"threads", s.settings.threads},        {"max_particles", sc.simulation.max_particles}, {"skin", s.settings.skin}};
    if (sc.stages.empty()) simulation.insert("duration", sc.simulation.duration);  // staged: the stages' sum
    if (s.settings.domain && sc.simulation.method != "sph" && std::isfinite(s.settings.domain_lo.y)) {
        simulation.insert("domain_min", vec(s.settings.domain_lo));
        simulation.insert("domain_max", vec(s.settings.domain_hi));
    }
    root.insert("simulation", simulation);
    toml::array fields;
    for (const auto& f : sc.output.fields) fields.push_back(f);
    toml::table output{{"dir", sc.output.dir},
                       {"every", built.scene.intervals.frame},
                       {"history_every", built.scene.intervals.history},
                       {"forces_every", built.scene.intervals.forces},
                       {"fields", fields},
                       {"frames", sc.output.frames},
                       {"overwrite", sc.output.overwrite}};
    if (sc.output.slope_angle) output.insert("slope_angle", fmt::format("{} rad", *sc.output.slope_angle));
    if (sc.output.slope_azimuth) output.insert("slope_azimuth", fmt::format("{} rad", *sc.output.slope_azimuth));
    root.insert("output", output);
    if (built.scene.intervals.checkpoint > 0)
        root.insert("checkpoint", toml::table{{"every", built.scene.intervals.checkpoint}, {"keep", sc.checkpoint.keep}});
    toml::array materials;
    for (const auto& m : sc.materials) {
        toml::table t{{"name", m.name},
                      {"density", m.density},
                      {"contact_model", dem::contact_model_names()[m.contact_model]},
                      {"friction", m.friction},
                      {"normal_damping_mode", mode_name(m.normal_mode)},
                      {"slip_rule", slip_name(m.slip_rule)},
                      {"local_damping", m.local_damping},
                      {"rolling_friction", m.rolling_friction}};
        dem::for_each_contact_model([&](auto model, std::uint8_t tag) {  // the model's own constants
            if (tag == m.contact_model)
                for (const auto& [key, value] : decltype(model)::material_values(m.elastic)) t.insert(key, value);
        });
        if (m.damping_is_rate) {
            t.insert("normal_damping_rate", m.normal_damping);
            t.insert("shear_damping_rate", m.shear_damping);
        } else {
            t.insert("normal_damping", m.normal_damping);
            t.insert("shear_damping", m.shear_damping);
        }
        materials.push_back(std::move(t));
    }
    root.insert("material", materials);
    if (!sc.friction_laws.empty()) {
        toml::array laws;
        for (const auto& f : sc.friction_laws) {
            toml::table t{{"name", f.name}};
            std::visit(
                [&]<class Law>(const Law& law) {
                    t.insert("law", Law::name);
                    law.parameters([&](std::string_view key, const auto& value, auto&&...) { t.insert(key, value); });
                },
                f.model.law);
            const bool particle = f.model.mode == friction::Model::Mode::particle;
            t.insert("mode", particle ? "particle" : "contact");
            if (particle) {
                t.insert("monotonic", f.model.monotonic);
                t.insert("distance", f.model.path_length ? "path" : "displacement");
            }
            laws.push_back(std::move(t));
        }
        root.insert("friction_law", laws);
    }
    if (!sc.contacts.empty()) {
        toml::array contacts;
        for (const auto& c : sc.contacts) {
            toml::table t{{"groups", toml::array{c.group_a, c.group_b}}};
            if (c.friction) t.insert("friction", *c.friction);
            if (c.friction_law) t.insert("friction", *c.friction_law);
            if (c.normal_stiffness) t.insert("normal_stiffness", *c.normal_stiffness);
            if (c.shear_stiffness) t.insert("shear_stiffness", *c.shear_stiffness);
            if (c.normal_damping) t.insert("normal_damping", *c.normal_damping);
            if (c.shear_damping) t.insert("shear_damping", *c.shear_damping);
            if (c.rolling_friction) t.insert("rolling_friction", *c.rolling_friction);
            contacts.push_back(std::move(t));
        }
        root.insert("contact", contacts);
    }
    if (!sc.walls.empty()) {
        toml::array walls;
        for (const auto& w : sc.walls) {
            toml::table t{{"name", w.name}, {"kind", w.kind}, {"material", w.material}, {"group", w.group}};
            if (w.kind == "plane") {
                t.insert("point", vec(w.point));
                t.insert("normal", vec(w.normal));
            }
            if (w.kind == "box") {
                t.insert("min", vec(w.min));
                t.insert("max", vec(w.max));
            }
            if (w.kind == "mesh") t.insert("file", w.file.string());
            if (w.until < never) t.insert("until", w.until);
            walls.push_back(std::move(t));
        }
        root.insert("wall", walls);
    }
    {
        toml::table d{{"method", sc.deposit.method}};
        if (sc.deposit.threshold) d.insert("threshold", *sc.deposit.threshold);
        if (sc.deposit.porosity) d.insert("porosity", *sc.deposit.porosity);
        if (sc.terrain) root.insert("deposit", d);
    }
    if (sc.entrainment) {
        const EntrainmentSpec& e = *sc.entrainment;
        auto names = [](const std::vector<std::string>& v) {
            toml::array a;
            for (const auto& name : v) a.push_back(name);
            return a;
        };
        toml::table t{{"bed", names(e.bed)}};
        if (!e.source.empty()) t.insert("source", names(e.source));
        if (e.threshold) t.insert("threshold", *e.threshold);
        if (e.direction) t.insert("direction", vec(*e.direction));
        if (e.section_point) {
            t.insert("section_point", vec(*e.section_point));
            if (e.section_width > 0) t.insert("section_width", e.section_width);
        }
        if (e.failed_speed) t.insert("failed_speed", *e.failed_speed);
        root.insert("entrainment", t);
    }
    if (sc.terrain) {
        toml::table t{{"file", sc.terrain->file.string()}, {"material", sc.terrain->material}, {"group", sc.terrain->group}};
        if (sc.terrain->cell_size) t.insert("cell_size", *sc.terrain->cell_size);
        root.insert("terrain", t);
    }
    if (!sc.bodies.empty()) {
        toml::array bodies;
        for (std::size_t b = 0; b < sc.bodies.size(); ++b) {
            const BodySpec& body = sc.bodies[b];
            const toml::table region = region_table(body.region);
            toml::table fill{{"kind", body.fill.kind}};
            if (body.fill.kind == "lattice") {
                fill.insert("packing", body.fill.packing);
                fill.insert("radius", body.fill.radius);
                fill.insert("spacing", body.fill.spacing.value_or(2 * body.fill.radius));
                fill.insert("jitter", body.fill.jitter);
                fill.insert("jitter_generator", body.fill.jitter_generator);
            } else {
                fill.insert("radius_min", body.fill.radius_min);
                fill.insert("radius_max", body.fill.radius_max);
                if (body.fill.count) fill.insert("count", *body.fill.count);
                if (body.fill.kind == "random") fill.insert("porosity", body.fill.porosity);
            }
            if (body.fill.kind == "deposit") {
                if (body.fill.gravity) fill.insert("gravity", vec(*body.fill.gravity));
                fill.insert("local_damping", body.fill.local_damping);
                if (body.fill.friction) fill.insert("friction", *body.fill.friction);
                if (body.fill.rest_speed > 0) fill.insert("rest_speed", body.fill.rest_speed);
                if (body.fill.max_time > 0) fill.insert("max_time", body.fill.max_time);
            }
            toml::table t{{"name", body.name},  {"group", body.group}, {"material", body.material},
                          {"region", region},   {"fill", fill},        {"velocity", vec(body.velocity)},
                          {"fixed", body.fixed}};
            if (body.fix_rotation) t.insert("fix_rotation", true);
            if (!body.cut_by.empty()) {
                toml::array cuts;
                for (const auto& name : body.cut_by) cuts.push_back(name);
                t.insert("cut_by", cuts);
            }
            bodies.push_back(std::move(t));
        }
        root.insert("body", bodies);
    }
    if (!sc.zones.empty()) {
        toml::array zones;
        for (const ZoneSpec& z : sc.zones) {
            toml::table t{{"group", z.group}, {"region", region_table(z.region)}};
            if (!z.material.empty()) t.insert("material", z.material);
            if (!z.of.empty()) {
                toml::array of;
                for (const auto& g : z.of) of.push_back(g);
                t.insert("of", of);
            }
            zones.push_back(std::move(t));
        }
        root.insert("zone", zones);
    }
    if (!sc.bonds.empty()) {
        toml::array bonds;
        for (const BondSpec& b : sc.bonds) {
            const auto& p = b.params;
            toml::array groups{b.group_a};
            if (b.group_b != b.group_a) groups.push_back(b.group_b);
            toml::table t{{"groups", groups}, {"gap", b.gap}, {"radius_multiplier", p.radius_multiplier}, {"tensile_strength", p.tensile_strength}};
            if (p.effective_modulus > 0) {
                t.insert("effective_modulus", p.effective_modulus);
                t.insert("stiffness_ratio", p.stiffness_ratio);
            } else {
                t.insert("normal_stiffness", p.normal_stiffness);
                t.insert("shear_stiffness", p.shear_stiffness);
            }
            insert_shear_strength(t, p.cohesion, p.shear_friction);
            bonds.push_back(std::move(t));
        }
        root.insert("bond", bonds);
    }
    if (!sc.anchors.empty()) {
        toml::array anchors;
        for (const AnchorSpec& a : sc.anchors) {
            toml::table t{{"name", a.name},
                          {"group", a.group},
                          {"start", vec(a.start)},
                          {"end", vec(a.end)},
                          {"count", a.count},
                          {"rows", a.rows},
                          {"row_offset", vec(a.row_offset)},
                          {"azimuth", fmt::format("{} rad", a.azimuth)},
                          {"inclination", fmt::format("{} rad", a.inclination)},
                          {"length", a.length},
                          {"capacity", a.capacity},
                          {"stiffness", a.stiffness}};
            anchors.push_back(std::move(t));
        }
        root.insert("anchor", anchors);
    }
    if (!sc.joint_sets.empty()) {
        toml::array joints;
        for (const JointSetSpec& j : sc.joint_sets) {
            // The attitude as dip direction/dip, from the normal (x east, y north, z up).
            const double dip = std::acos(std::clamp(j.normal.z, -1.0, 1.0)) * 180 / 3.14159265358979323846;
            double dd = std::atan2(j.normal.x, j.normal.y) * 180 / 3.14159265358979323846;
            if (dd < 0) dd += 360;
            toml::table t{{"name", j.name},
                          {"dip_direction", fmt::format("{:.6f}/{:.6f}", dd, dip)},
                          {"origin", vec(j.origin)}};
            if (j.spacing) t.insert("spacing", *j.spacing);
            if (!j.groups.empty()) {
                toml::array g;
                for (const auto& name : j.groups) g.push_back(name);
                t.insert("groups", g);
            }
            if (!sc.bonds.empty()) {  // a set that only cuts blocks takes no strength
                t.insert("tensile_strength", j.tensile_strength);
                insert_shear_strength(t, j.cohesion, j.shear_friction);
                if (j.normal_stiffness) t.insert("normal_stiffness", *j.normal_stiffness);
                if (j.shear_stiffness) t.insert("shear_stiffness", *j.shear_stiffness);
                if (j.friction) t.insert("friction", *j.friction);
            }
            joints.push_back(std::move(t));
        }
        root.insert("joint_set", joints);
    }
    if (!sc.particles.empty()) {
        toml::array particles;
        for (const auto& p : sc.particles)
            particles.push_back(toml::table{{"position", vec(p.position)},
                                            {"radius", p.radius},
                                            {"material", p.material},
                                            {"group", p.group},
                                            {"velocity", vec(p.velocity)},
                                            {"angular_velocity", vec(p.angular_velocity)},
                                            {"fixed", p.fixed}});
        root.insert("particle", particles);
    }
    if (!sc.clumps.empty()) {
        toml::array clumps;
        for (const auto& k : sc.clumps) {
            toml::array members;
            for (const auto& m : k.members) members.push_back(toml::table{{"position", vec(m.position)}, {"radius", m.radius}});
            clumps.push_back(toml::table{{"members", members}, {"material", k.material}, {"group", k.group}, {"velocity", vec(k.velocity)}});
        }
        root.insert("clump", clumps);
    }
    if (!sc.stops.empty()) {
        toml::array stops;
        for (const auto& st : sc.stops) {
            toml::table t;
            if (st.max_speed_below) t.insert("max_speed_below", *st.max_speed_below);
            if (st.ratio_below) t.insert("ratio_below", *st.ratio_below);
            if (st.max_speed_below || st.ratio_below) t.insert("after", st.after);
            if (st.time) t.insert("time", *st.time);
            stops.push_back(std::move(t));
        }
        root.insert("stop", stops);
    }
    if (!sc.stages.empty()) {
        toml::array stages;
        for (const auto& st : sc.stages) {
            const auto& k = st.strengths;
            toml::table t{{"name", st.name},
                          {"duration", st.duration},
                          {"min_time", st.min_time},
                          {"install", st.install},
                          {"reset_displacement", st.reset_displacement},
                          {"anchor_capacity", k.anchor_capacity},
                          {"bond_strength", k.bond_strength},
                          {"friction", k.friction}};
            if (st.ratio_below) t.insert("ratio_below", *st.ratio_below);
            if (!st.remove_walls.empty()) {
                toml::array walls;
                for (const auto& w : st.remove_walls) walls.push_back(w);
                t.insert("remove_walls", walls);
            }
            if (st.local_damping) t.insert("local_damping", *st.local_damping);
            if (st.fix_rotation) t.insert("fix_rotation", true);
            if (st.density_scaling) t.insert("density_scaling", *st.density_scaling);
            if (st.new_contact_friction) t.insert("new_contact_friction", *st.new_contact_friction);
            if (k.joint_friction) t.insert("joint_friction", *k.joint_friction);
            if (!k.contacts.empty()) {
                toml::array contacts;
                for (const auto& c : k.contacts) {
                    toml::table pair{{"groups", toml::array{c.group_a, c.group_b}}};
                    if (c.friction_law)
                        pair.insert("friction", *c.friction_law);
                    else
                        pair.insert("friction", c.friction);
                    contacts.push_back(std::move(pair));
                }
                t.insert("contacts", contacts);
            }
            stages.push_back(std::move(t));
        }
        root.insert("stage", stages);
    }
    check_declared(root);  // every name written is one the parser reads (keys.cpp)
    std::ostringstream out;
    out << "# The scenario as talus ran it: SI units, defaults and derived values filled in.\n"
        << "# dt_critical = " << built.scene.critical_dt << " s; this file can be run as it is.\n\n"
        << root << "\n";
    return out.str();
}

}  // namespace talus::scenario
