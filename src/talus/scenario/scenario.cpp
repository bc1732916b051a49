#include "talus/scenario/scenario.hpp"

#include "talus/geometry/attitude.hpp"

#include <algorithm>
#include <tuple>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "talus/dem/damping.hpp"
#include "talus/geometry/attitude.hpp"
#include "talus/core/toml_reader.hpp"

namespace talus::scenario {

namespace fs = std::filesystem;
using dem::LinearContact;

const std::vector<std::string>& known_frame_fields() {
    static const std::vector<std::string> f{"velocity", "displacement", "group",       "id",       "radius",   "angular_velocity",
                                            "force",    "speed",        "path_length", "material", "friction", "normal_stress"};
    return f;
}
const std::vector<std::string>& known_monitor_fields() {
    static const std::vector<std::string> f{"position", "velocity", "displacement", "angular_velocity", "force"};
    return f;
}

fs::path Scenario::resolve(const fs::path& p) const {
    if (p.is_absolute()) return p;
    return file.parent_path() / p;
}

Diagnostic Scenario::locate(const std::string& key, std::string message) const {
    // "a[1].b.c": try it, then "a[1].b", then "a[1]".
    for (std::string k = key; !k.empty();) {
        if (const auto it = positions.find(k); it != positions.end())
            return Diagnostic{display_name, it->second.line, it->second.column, key, std::move(message)};
        const auto dot = k.find_last_of('.');
        k = dot == std::string::npos ? std::string() : k.substr(0, dot);
    }
    return Diagnostic{display_name, 0, 0, key, std::move(message)};
}

std::vector<fs::path> Scenario::input_files() const {
    std::vector<fs::path> out;
    if (file.string().find("<embedded>") == std::string::npos) out.push_back(file);
    if (terrain) out.push_back(terrain->file);
    auto region = [&](const RegionSpec& r) {
        for (const fs::path* f : {&r.top, &r.bottom, &r.polygon})
            if (!f->empty()) out.push_back(*f);
    };
    for (const auto& b : bodies) region(b.region);
    for (const auto& z : zones) region(z.region);
    for (const auto& w : walls)
        if (w.kind == "mesh") out.push_back(w.file);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

const MaterialSpec* Scenario::material(const std::string& name) const {
    for (const auto& m : materials)
        if (m.name == name) return &m;
    return nullptr;
}

namespace {

const std::vector<std::string> top_level{"simulation", "output", "material",  "contact", "friction_law", "terrain", "wall",  "body",       "zone",
                                         "particle",   "bond",   "joint_set", "anchor",  "monitor",      "stop",    "stage", "checkpoint", "deposit"};

/// Runs f(reader, index) for each table of an array of tables [[name]].
template <class F>
void for_each_table(const toml::table& root, std::string_view name, Diagnostics& d, F&& f) {
    const toml::node* n = root.get(name);
    if (!n) return;
    const toml::array* a = n->as_array();
    if (!a) {
        d.error(n->source(), std::string(name), fmt::format("expected an array of tables [[{}]]", name));
        return;
    }
    for (std::size_t i = 0; i < a->size(); ++i) {
        const toml::table* t = a->get(i)->as_table();
        if (!t) {
            d.error(a->get(i)->source(), fmt::format("{}[{}]", name, i), "expected a table");
            continue;
        }
        TableReader r(*t, fmt::format("{}[{}]", name, i), d);
        f(r, i);
    }
}

void parse_simulation(TableReader& r, SimulationSpec& s, bool staged) {
    s.method = r.choice("method", {"dem", "sph"}, false).value_or("dem");
    if (s.method == "sph")
        r.diagnostics().error(r.where("method"), r.key_path("method"), "\"sph\" is not available yet in this build; expected \"dem\"");
    if (auto d = r.integer("dimension", false)) {
        if (*d != 2 && *d != 3)
            r.diagnostics().error(r.where("dimension"), r.key_path("dimension"),
                                  fmt::format("{} is not a dimension; expected 3, or 2 (disks in the x-z plane)", *d));
        else
            s.dimension = static_cast<int>(*d);
    }
    if (staged && r.has("duration"))
        r.diagnostics().error(r.where("duration"), r.key_path("duration"),
                              "is given together with [[stage]] tables; a staged run lasts as long as its stages: expected no simulation.duration");
    else if (!staged)
        s.duration = r.quantity("duration", Dimension::time, true, positive("a duration > 0")).value_or(0);
    if (const toml::node* n = r.node("dt")) {
        if (n->value<std::string>() == std::optional<std::string>("auto"))
            s.dt.reset();
        else
            s.dt = r.quantity("dt", Dimension::time, false, positive("a time step > 0, or \"auto\""));
        s.dt_line = static_cast<int>(n->source().begin.line);
        s.dt_column = static_cast<int>(n->source().begin.column);
    }
    s.dt_safety = r.quantity_or("dt_safety", Dimension::dimensionless, 0.2, {0.0, 1.0, true, "a safety factor in (0, 1]"});
    s.gravity = r.vec3("gravity", Dimension::acceleration, false).value_or(s.gravity);
    s.seed = r.integer("seed", false).value_or(1);
    s.threads = static_cast<int>(r.integer("threads", false, {0.0, 4096.0, false, "a thread count >= 0 (0 = all cores)"}).value_or(0));
    s.max_particles = r.integer("max_particles", false, {1.0, 1e12, false, "a particle count >= 1"}).value_or(s.max_particles);
    s.skin = r.quantity("skin", Dimension::length, false, positive("a neighbour skin > 0"));
    r.check_unknown();
}

void parse_output(TableReader& r, OutputSpec& o) {
    o.dir = r.string("dir", false).value_or("out");
    o.every = r.quantity_or("every", Dimension::time, 0, positive("an output interval > 0"));
    o.history_every = r.quantity("history_every", Dimension::time, false, positive("a history interval > 0"));
    o.overwrite = r.boolean("overwrite", false).value_or(false);
    o.frames = r.boolean("frames", false).value_or(true);
    if (auto f = r.strings("fields", false)) {
        const auto& known = known_frame_fields();
        for (const auto& name : *f) {
            if (name == "stress") {
                r.diagnostics().error(
                    r.where("fields"), r.key_path("fields"),
                    fmt::format("\"stress\" (the stress tensor) is not available yet in this build; {}", known_names_hint(name, known)));
            } else if (std::find(known.begin(), known.end(), name) == known.end()) {
                r.diagnostics().error(r.where("fields"), r.key_path("fields"),
                                      fmt::format("unknown field \"{}\"; {}", name, known_names_hint(name, known)));
            }
        }
        o.fields = *f;
    }
    r.check_unknown();
}

LinearContact::NormalMode parse_normal_mode(TableReader& r) {
    const auto m = r.choice("normal_damping_mode", {"full", "no_tension"}, false).value_or("full");
    return m == "no_tension" ? LinearContact::NormalMode::no_tension : LinearContact::NormalMode::full;
}

/// Damping from a ratio, a LAMMPS-style rate, or a restitution coefficient (one of the three).
void parse_damping(TableReader& r, std::string_view ratio_key, std::string_view rate_key, std::string_view e_key, LinearContact::NormalMode mode,
                   Real& value, bool& is_rate) {
    const auto ratio = r.quantity(ratio_key, Dimension::dimensionless, false, {0.0, 1.0, false, "a damping ratio in [0, 1) (fraction of critical)"});
    const auto rate = r.quantity(rate_key, Dimension::rate, false, non_negative("a damping rate >= 0 [1/s]"));
    const auto e = r.quantity(e_key, Dimension::dimensionless, false, {0.0, 1.0, true, "a restitution coefficient in (0, 1]"});
    const int given = (ratio ? 1 : 0) + (rate ? 1 : 0) + (e ? 1 : 0);
    if (given > 1) {
        r.diagnostics().error(r.where(ratio_key), r.key_path(ratio_key), fmt::format("give only one of {}, {} and {}", ratio_key, rate_key, e_key));
        return;
    }
    if (ratio) {
        value = *ratio;
        is_rate = false;
    }
    if (rate) {
        value = *rate;
        is_rate = true;
    }
    if (e) {
        const Real beta = dem::damping_from_restitution(*e, mode);
        if (beta < 0) {
            r.diagnostics().error(r.where(e_key), r.key_path(e_key),
                                  fmt::format("{} cannot be reached in this normal_damping_mode; expected a restitution above {:.3f}", *e,
                                              dem::minimum_restitution(mode)));
        } else {
            value = beta;
            is_rate = false;
        }
    }
}

void parse_material(TableReader& r, MaterialSpec& m) {
    m.name = r.string("name", true).value_or("");
    if (r.has("name") && m.name.empty()) r.diagnostics().error(r.where("name"), r.key_path("name"), "is empty; expected a material name");
    m.line = static_cast<int>(r.where().begin.line);
    m.density = r.quantity("density", Dimension::density, true, positive("a density > 0")).value_or(0);
    // Stiffness per body (PFC: contact = springs in series) or per contact (LAMMPS style).
    const auto kn = r.quantity("normal_stiffness", Dimension::stiffness, false, positive("a stiffness > 0"));
    const auto ks = r.quantity("shear_stiffness", Dimension::stiffness, false, positive("a stiffness > 0"));
    const auto ckn = r.quantity("contact_normal_stiffness", Dimension::stiffness, false, positive("a stiffness > 0"));
    const auto cks = r.quantity("contact_shear_stiffness", Dimension::stiffness, false, positive("a stiffness > 0"));
    if (kn && ckn)
        r.diagnostics().error(r.where("contact_normal_stiffness"), r.key_path("contact_normal_stiffness"),
                              "give normal_stiffness or contact_normal_stiffness, not both");
    if (!kn && !ckn && !r.has("normal_stiffness") && !r.has("contact_normal_stiffness"))
        r.diagnostics().error(r.where(), r.key_path("normal_stiffness"),
                              "missing; expected a stiffness like \"1e8 N/m\" (per body; the contact takes the two in series)");
    // Equal bodies in series give half the body stiffness; a contact value is stored doubled.
    m.normal_stiffness = kn ? *kn : (ckn ? 2 * *ckn : 0);
    if (ks || cks)
        m.shear_stiffness = ks ? *ks : 2 * *cks;
    else
        m.shear_stiffness = m.normal_stiffness;
    m.friction = r.quantity_or("friction", Dimension::dimensionless, 0.5, non_negative("a friction coefficient >= 0"));
    m.normal_mode = parse_normal_mode(r);
    bool is_rate_n = false, is_rate_t = false;
    parse_damping(r, "normal_damping", "normal_damping_rate", "restitution", m.normal_mode, m.normal_damping, is_rate_n);
    parse_damping(r, "shear_damping", "shear_damping_rate", "shear_restitution", LinearContact::NormalMode::full, m.shear_damping, is_rate_t);
    if ((r.has("normal_damping_rate") || r.has("shear_damping_rate")) &&
        (r.has("normal_damping") || r.has("restitution") || r.has("shear_damping") || r.has("shear_restitution"))) {
        r.diagnostics().error(r.where("normal_damping_rate"), r.key_path("normal_damping_rate"),
                              "damping rates (LAMMPS style) and damping ratios (PFC style) cannot be mixed in one material");
    }
    m.damping_is_rate = is_rate_n || is_rate_t;
    m.local_damping = r.quantity_or("local_damping", Dimension::dimensionless, 0, local_damping_bounds());
    m.rolling_friction = r.quantity_or("rolling_friction", Dimension::dimensionless, 0, non_negative("a rolling friction coefficient >= 0"));
    const auto slip = r.choice("slip_rule", {"pfc", "lammps"}, false);
    m.slip_rule = slip ? (*slip == "lammps" ? LinearContact::SlipRule::lammps : LinearContact::SlipRule::pfc)
                       : (m.damping_is_rate ? LinearContact::SlipRule::lammps : LinearContact::SlipRule::pfc);
    r.check_unknown();
}

void parse_region(TableReader& r, RegionSpec& g, const Scenario& sc) {
    g.line = static_cast<int>(r.where().begin.line);
    g.kind = r.choice("kind", {"box", "sphere", "between_surfaces", "polygon"}, true).value_or("");
    auto file = [&](std::string_view key, bool required, std::filesystem::path& out) {
        if (auto f = r.string(key, required)) {
            out = sc.resolve(*f);
            if (!fs::exists(out))
                r.diagnostics().error(r.where(key), r.key_path(key), fmt::format("\"{}\" does not exist (looked for {})", *f, out.string()));
        }
    };
    if (g.kind == "box") {
        g.min = r.vec3("min", Dimension::length, true).value_or(Vec3{});
        g.max = r.vec3("max", Dimension::length, true).value_or(Vec3{});
        if (r.has("min") && r.has("max") && (g.max.x <= g.min.x || g.max.y < g.min.y || g.max.z <= g.min.z))
            r.diagnostics().error(r.where("max"), r.key_path("max"), "must exceed min in x and z (and not be below it in y); expected max > min");
    } else if (g.kind == "sphere") {
        g.center = r.vec3("center", Dimension::length, true).value_or(Vec3{});
        g.radius = r.quantity("radius", Dimension::length, true, positive("a radius > 0")).value_or(0);
    } else if (g.kind == "between_surfaces") {
        file("top", true, g.top);
        file("bottom", true, g.bottom);
        file("polygon", false, g.polygon);
    } else if (g.kind == "polygon") {
        file("file", true, g.polygon);
        file("top", false, g.top);
        file("bottom", false, g.bottom);
        g.zmin = r.quantity("zmin", Dimension::length, false);
        g.zmax = r.quantity("zmax", Dimension::length, false);
        if (g.top.empty() == !g.zmax.has_value())
            r.diagnostics().error(r.where(), r.key_path("zmax"), "a polygon region needs its top as zmax or as a raster `top` (one of the two)");
        if (g.bottom.empty() == !g.zmin.has_value())
            r.diagnostics().error(r.where(), r.key_path("zmin"), "a polygon region needs its floor as zmin or as a raster `bottom` (one of the two)");
        if (g.zmin && g.zmax && *g.zmax <= *g.zmin)
            r.diagnostics().error(r.where("zmax"), r.key_path("zmax"),
                                  fmt::format("{} is not above zmin {}; expected zmax > zmin", *g.zmax, *g.zmin));
    }
    for (const char* k : {"min", "max", "center", "radius", "top", "bottom", "polygon", "file", "zmin", "zmax"}) r.node(k);
    r.check_unknown();
}

void parse_fill(TableReader& r, FillSpec& f) {
    f.kind = r.choice("kind", {"lattice", "random", "deposit"}, true).value_or("");
    f.packing = r.choice("packing", {"cubic", "hexagonal"}, false).value_or("hexagonal");
    f.radius = r.quantity_or("radius", Dimension::length, 0, positive("a radius > 0"));
    f.spacing = r.quantity("spacing", Dimension::length, false, positive("a spacing > 0"));
    f.jitter = r.quantity_or("jitter", Dimension::length, 0, non_negative("a jitter >= 0"));
    f.jitter_generator = r.choice("jitter_generator", {"xoshiro", "lcg64"}, false).value_or("xoshiro");
    f.jitter_seed = r.integer("jitter_seed", false).value_or(0);
    f.radius_min = r.quantity_or("radius_min", Dimension::length, 0, positive("a radius > 0"));
    f.radius_max = r.quantity_or("radius_max", Dimension::length, 0, positive("a radius > 0"));
    f.porosity = r.quantity_or("porosity", Dimension::dimensionless, 0.4, {0.0, 1.0, true, "a porosity in (0, 1)"});
    f.count = r.integer("count", false, {0.0, 1e10, true, "a particle count > 0"});
    f.gravity = r.vec3("gravity", Dimension::acceleration, false);
    f.local_damping = r.quantity_or("local_damping", Dimension::dimensionless, 0.7, local_damping_bounds());
    f.friction = r.quantity("friction", Dimension::dimensionless, false, non_negative("a friction coefficient >= 0"));
    f.rest_speed = r.quantity_or("rest_speed", Dimension::velocity, 0, positive("a speed > 0"));
    f.max_time = r.quantity_or("max_time", Dimension::time, 0, positive("a time > 0"));
    if (f.kind == "lattice" && f.radius <= 0 && !r.has("radius"))
        r.diagnostics().error(r.where(), r.key_path("radius"), "missing; a lattice fill needs a particle radius");
    if (f.kind == "lattice" && f.spacing && *f.spacing < 2 * f.radius)
        r.diagnostics().error(r.where("spacing"), r.key_path("spacing"),
                              fmt::format("{} is less than the diameter {}; expected a spacing >= 2 x radius", *f.spacing, 2 * f.radius));
    if (f.kind == "random" || f.kind == "deposit") {
        if (f.radius_min <= 0 && f.radius > 0) f.radius_min = f.radius_max = f.radius;
        if (f.radius_max <= 0) f.radius_max = f.radius_min;
        if (f.radius_min <= 0)
            r.diagnostics().error(r.where(), r.key_path("radius_min"),
                                  fmt::format("missing; a {} fill needs radius_min and radius_max (or radius)", f.kind));
        else if (f.radius_max < f.radius_min)
            r.diagnostics().error(r.where("radius_max"), r.key_path("radius_max"), "is below radius_min; expected radius_max >= radius_min");
    }
    r.check_unknown();
}

/// Bond strengths ([[bond]], [[joint_set]]): tensile_strength, and shear_strength (PFC's bond
/// strength) or cohesion with friction_angle (kept as its tangent, shear_friction).
void parse_bond_strength(TableReader& r, Real& tensile, Real& cohesion, Real& shear_friction) {
    tensile = r.quantity("tensile_strength", Dimension::stress, true, positive("a strength > 0")).value_or(0);
    const auto shear = r.quantity("shear_strength", Dimension::stress, false, positive("a strength > 0"));
    const auto c = r.quantity("cohesion", Dimension::stress, false, positive("a cohesion > 0"));
    const auto phi = r.quantity("friction_angle", Dimension::angle, false, {0.0, 1.5707963, false, "an angle in [0, 90) deg"});
    if (shear && (c || phi))
        r.diagnostics().error(r.where("shear_strength"), r.key_path("shear_strength"),
                              "given together with cohesion / friction_angle; expected a shear strength or a cohesion with a friction angle");
    else if (shear)
        cohesion = *shear;
    else if (c) {
        cohesion = *c;
        shear_friction = std::tan(phi.value_or(0));
    } else
        r.diagnostics().error(r.where(), r.key_path("shear_strength"),
                              "missing; expected shear_strength (PFC's bond strength), or cohesion and friction_angle");
}

}  // namespace

Scenario parse_scenario_text(const std::string& text, const std::string& display_name, const fs::path& base_dir) {
    Scenario sc;
    sc.file = base_dir / fs::path(display_name).filename();
    sc.display_name = display_name;
    sc.source_text = text;
    Diagnostics d(display_name);
    toml::table root;
    try {
        root = toml::parse(text, display_name);
    } catch (const toml::parse_error& e) {
        d.error(e.source(), "", fmt::format("TOML syntax error: {}", e.description()));
        d.throw_if_any();
    }
    for (auto&& [k, v] : root) {
        const std::string key(k.str());
        if (std::find(top_level.begin(), top_level.end(), key) == top_level.end())
            d.error(k.source(), key, fmt::format("unknown table; {}", known_names_hint(key, top_level)));
    }
    auto single = [&](std::string_view name, bool required) -> std::optional<TableReader> {
        const toml::node* n = root.get(name);
        if (!n) {
            if (required) d.error(std::string(name), fmt::format("missing table [{}]", name));
            return std::nullopt;
        }
        if (!n->as_table()) {
            d.error(n->source(), std::string(name), fmt::format("expected a table [{}]", name));
            return std::nullopt;
        }
        return TableReader(*n->as_table(), std::string(name), d);
    };
    if (auto r = single("simulation", true)) parse_simulation(*r, sc.simulation, root.contains("stage"));
    if (auto r = single("output", false)) parse_output(*r, sc.output);
    if (auto r = single("checkpoint", false)) {
        sc.checkpoint.every = r->quantity_or("every", Dimension::time, 0, positive("a checkpoint interval > 0"));
        sc.checkpoint.keep = static_cast<int>(r->integer("keep", false, {1.0, 1000.0, false, "a count >= 1"}).value_or(2));
        r->check_unknown();
    }
    if (auto r = single("deposit", false)) {
        sc.deposit.threshold = r->quantity("threshold", Dimension::length, false, non_negative("a thickness >= 0"));
        sc.deposit.porosity = r->quantity("porosity", Dimension::dimensionless, false, {0.0, 1.0, false, "a porosity in [0, 1)"});
        sc.deposit.method = r->choice("method", {"volume", "surface"}, false).value_or("volume");
        r->check_unknown();
    }
    if (auto r = single("terrain", false)) {
        TerrainSpec t;
        if (auto f = r->string("file", true)) {
            t.file = sc.resolve(*f);
            if (!fs::exists(t.file))
                d.error(r->where("file"), r->key_path("file"), fmt::format("\"{}\" does not exist (looked for {})", *f, t.file.string()));
        }
        t.material = r->string("material", true).value_or("");
        t.group = r->string("group", false).value_or("terrain");
        t.cell_size = r->quantity("cell_size", Dimension::length, false, positive("a cell size > 0"));
        r->check_unknown();
        sc.terrain = t;
    }
    for_each_table(root, "friction_law", d, [&](TableReader& r, std::size_t i) {
        FrictionLawSpec f;
        f.line = static_cast<int>(r.where().begin.line);
        f.name = r.string("name", false).value_or(fmt::format("law{}", i));
        for (const auto& other : sc.friction_laws)
            if (other.name == f.name)
                d.error(r.where("name"), r.key_path("name"),
                        fmt::format("friction law \"{}\" is defined twice (first on line {})", f.name, other.line));
        // The law by name (friction/law.hpp's list): its parameters are read by the law itself.
        const auto kind = r.choice("law", friction::law_names(), true);
        if (kind) f.model.law = *friction::law_from_toml(*kind, r);
        const auto mode = r.choice("mode", {"particle", "contact"}, false).value_or("particle");
        f.model.mode = mode == "contact" ? friction::Model::Mode::contact : friction::Model::Mode::particle;
        const auto monotonic = r.boolean("monotonic", false);
        const auto distance = r.choice("distance", {"displacement", "path"}, false);
        if (f.model.mode == friction::Model::Mode::contact && monotonic)
            d.error(r.where("monotonic"), r.key_path("monotonic"),
                    "applies to mode = \"particle\" only; expected no monotonic with mode = \"contact\" (a contact's law follows its own slip)");
        if (f.model.mode == friction::Model::Mode::contact && distance)
            d.error(r.where("distance"), r.key_path("distance"),
                    "applies to mode = \"particle\" only; expected no distance with mode = \"contact\" (a contact uses its accumulated slip)");
        f.model.monotonic = monotonic.value_or(false);
        f.model.path_length = distance.value_or("displacement") == "path";
        r.check_unknown();
        sc.friction_laws.push_back(f);
    });

    for_each_table(root, "material", d, [&](TableReader& r, std::size_t) {
        MaterialSpec m;
        parse_material(r, m);
        for (const auto& other : sc.materials)
            if (other.name == m.name && !m.name.empty())
                d.error(r.where("name"), r.key_path("name"), fmt::format("material \"{}\" is defined twice (first on line {})", m.name, other.line));
        sc.materials.push_back(m);
    });
    std::vector<std::string> material_names;
    for (const auto& m : sc.materials) material_names.push_back(m.name);
    // A material name that is given (a string, empty or not) must name a [[material]]; a missing
    // or mistyped key is reported by the reader.
    auto check_material_node = [&](const toml::node* n, const std::string& key) {
        if (!n || !n->is_string()) return;
        const std::string name = *n->value<std::string>();
        if (!sc.material(name)) d.error(n->source(), key, fmt::format("no material named \"{}\"; {}", name, known_names_hint(name, material_names)));
    };
    auto check_material = [&](TableReader& r) { check_material_node(r.node("material"), r.key_path("material")); };
    if (sc.terrain) check_material_node(root["terrain"]["material"].node(), "terrain.material");
    for_each_table(root, "wall", d, [&](TableReader& r, std::size_t i) {
        WallSpec w;
        w.kind = r.choice("kind", {"plane", "box", "mesh"}, true).value_or("");
        w.name = r.string("name", false).value_or(fmt::format("wall{}", i));
        w.material = r.string("material", true).value_or("");
        check_material(r);
        w.group = r.string("group", false).value_or(w.name);
        w.until = r.quantity_or("until", Dimension::time, never, non_negative("a time >= 0"));
        if (w.kind == "plane") {
            w.point = r.vec3("point", Dimension::length, true).value_or(Vec3{});
            w.normal = r.vec3("normal", Dimension::dimensionless, true).value_or(Vec3{0, 0, 1});
            if (norm(w.normal) == 0)
                d.error(r.where("normal"), r.key_path("normal"), "is the zero vector; expected a direction pointing to the particles' side");
            else
                w.normal = normalized(w.normal);
        } else if (w.kind == "box") {
            w.min = r.vec3("min", Dimension::length, true).value_or(Vec3{});
            w.max = r.vec3("max", Dimension::length, true).value_or(Vec3{});
            if (w.max.x <= w.min.x || w.max.y <= w.min.y || w.max.z <= w.min.z)
                d.error(r.where("max"), r.key_path("max"), "must exceed min on every axis");
        } else if (w.kind == "mesh") {
            if (auto f = r.string("file", true)) {
                w.file = sc.resolve(*f);
                if (!fs::exists(w.file))
                    d.error(r.where("file"), r.key_path("file"), fmt::format("\"{}\" does not exist (looked for {})", *f, w.file.string()));
            }
        }
        r.node("point");
        r.node("normal");
        r.node("min");
        r.node("max");
        r.node("file");
        r.check_unknown();
        sc.walls.push_back(w);
    });

    for_each_table(root, "body", d, [&](TableReader& r, std::size_t i) {
        BodySpec b;
        b.line = static_cast<int>(r.where().begin.line);
        b.name = r.string("name", false).value_or(fmt::format("body{}", i));
        b.group = r.string("group", false).value_or(b.name);
        b.material = r.string("material", true).value_or("");
        check_material(r);
        if (auto g = r.table("region", true)) parse_region(*g, b.region, sc);
        if (auto f = r.table("fill", true)) parse_fill(*f, b.fill);
        b.velocity = r.vec3("velocity", Dimension::velocity, false).value_or(Vec3{});
        b.fixed = r.boolean("fixed", false).value_or(false);
        r.check_unknown();
        sc.bodies.push_back(b);
    });

    for_each_table(root, "particle", d, [&](TableReader& r, std::size_t) {
        ParticleSpec p;
        p.position = r.vec3("position", Dimension::length, true).value_or(Vec3{});
        p.radius = r.quantity("radius", Dimension::length, true, positive("a radius > 0")).value_or(1);
        p.material = r.string("material", true).value_or("");
        check_material(r);
        p.group = r.string("group", false).value_or("particles");
        p.velocity = r.vec3("velocity", Dimension::velocity, false).value_or(Vec3{});
        p.angular_velocity = r.vec3("angular_velocity", Dimension::rate, false).value_or(Vec3{});
        p.fixed = r.boolean("fixed", false).value_or(false);
        r.check_unknown();
        sc.particles.push_back(p);
    });

    std::vector<std::string> body_groups;
    for (const auto& b : sc.bodies) body_groups.push_back(b.group);
    for_each_table(root, "zone", d, [&](TableReader& r, std::size_t) {
        ZoneSpec z;
        z.line = static_cast<int>(r.where().begin.line);
        z.group = r.string("group", true).value_or("");
        z.material = r.string("material", false).value_or("");
        check_material(r);
        z.of = r.strings("of", false).value_or(std::vector<std::string>{});
        for (const auto& g : z.of)
            if (std::find(body_groups.begin(), body_groups.end(), g) == body_groups.end())
                d.error(r.where("of"), r.key_path("of"), fmt::format("no body or zone group named \"{}\"; {}", g, known_names_hint(g, body_groups)));
        if (auto g = r.table("region", true)) parse_region(*g, z.region, sc);
        r.check_unknown();
        body_groups.push_back(z.group);
        sc.zones.push_back(z);
    });

    std::vector<std::string> groups;
    for (const auto& b : sc.bodies) groups.push_back(b.group);
    for (const auto& z : sc.zones) groups.push_back(z.group);
    for (const auto& p : sc.particles) groups.push_back(p.group);
    for (const auto& w : sc.walls) groups.push_back(w.group);
    if (sc.terrain) groups.push_back(sc.terrain->group);
    std::sort(groups.begin(), groups.end());
    groups.erase(std::unique(groups.begin(), groups.end()), groups.end());
    auto check_group = [&](TableReader& r, std::string_view key, const std::string& g) {
        if (std::find(groups.begin(), groups.end(), g) == groups.end())
            d.error(r.where(key), r.key_path(key), fmt::format("no group named \"{}\"; {}", g, known_names_hint(g, groups)));
    };

    // friction = "NAME" in a contact table: a [[friction_law]] (a string that is not a number).
    auto is_law_name = [](const toml::node* n) {
        return n && n->is_string() && !parse_quantity(*n->value<std::string>(), Dimension::dimensionless).value;
    };
    // The law's name and its index in sc.friction_laws (-1, reported, if there is none).
    auto law_named = [&](TableReader& r, std::string_view key) -> std::pair<std::string, std::int32_t> {
        const std::string name = *r.node(key)->value<std::string>();
        std::vector<std::string> names;
        for (const auto& f : sc.friction_laws) names.push_back(f.name);
        const auto at = std::find(names.begin(), names.end(), name);
        if (at == names.end())
            d.error(r.where(key), r.key_path(key),
                    fmt::format("\"{}\" is not a number or a [[friction_law]] name; {}", name,
                                names.empty() ? std::string("the scenario defines no [[friction_law]]") : known_names_hint(name, names)));
        return {name, at == names.end() ? -1 : static_cast<std::int32_t>(at - names.begin())};
    };
    for_each_table(root, "contact", d, [&](TableReader& r, std::size_t) {
        ContactSpec c;
        if (auto gs = r.strings("groups", true)) {
            if (gs->size() != 2)
                d.error(r.where("groups"), r.key_path("groups"), fmt::format("has {} names; expected two groups [\"a\", \"b\"]", gs->size()));
            else {
                c.group_a = (*gs)[0];
                c.group_b = (*gs)[1];
                check_group(r, "groups", c.group_a);
                check_group(r, "groups", c.group_b);
            }
        }
        c.line = static_cast<int>(r.where().begin.line);
        if (is_law_name(r.node("friction")))
            std::tie(c.friction_law, c.friction_model) = law_named(r, "friction");
        else
            c.friction = r.quantity("friction", Dimension::dimensionless, false, non_negative("a friction coefficient >= 0"));
        c.normal_stiffness = r.quantity("normal_stiffness", Dimension::stiffness, false, positive("a contact stiffness > 0"));
        c.shear_stiffness = r.quantity("shear_stiffness", Dimension::stiffness, false, positive("a contact stiffness > 0"));
        c.normal_damping = r.quantity("normal_damping", Dimension::dimensionless, false, {0.0, 1.0, false, "a damping ratio in [0, 1)"});
        c.shear_damping = r.quantity("shear_damping", Dimension::dimensionless, false, {0.0, 1.0, false, "a damping ratio in [0, 1)"});
        c.rolling_friction = r.quantity("rolling_friction", Dimension::dimensionless, false, non_negative("a rolling friction >= 0"));
        r.check_unknown();
        sc.contacts.push_back(c);
    });

    for_each_table(root, "bond", d, [&](TableReader& r, std::size_t) {
        BondSpec b;
        b.line = static_cast<int>(r.where().begin.line);
        if (auto gs = r.strings("groups", true)) {
            if (gs->empty() || gs->size() > 2)
                d.error(r.where("groups"), r.key_path("groups"),
                        fmt::format("has {} names; expected [\"group\"] (bonds within it) or [\"a\", \"b\"] (between two)", gs->size()));
            else {
                b.group_a = (*gs)[0];
                b.group_b = gs->size() == 2 ? (*gs)[1] : (*gs)[0];
                check_group(r, "groups", b.group_a);
                check_group(r, "groups", b.group_b);
            }
        }
        b.gap = r.quantity_or("gap", Dimension::length, 0, non_negative("a gap >= 0"));
        auto& p = b.params;
        p.radius_multiplier = r.quantity_or("radius_multiplier", Dimension::dimensionless, 1, positive("a radius multiplier > 0"));
        const auto kn = r.quantity("normal_stiffness", Dimension::stiffness_per_area, false, positive("a stiffness per area > 0"));
        const auto ks = r.quantity("shear_stiffness", Dimension::stiffness_per_area, false, positive("a stiffness per area > 0"));
        const auto modulus = r.quantity("effective_modulus", Dimension::stress, false, positive("a modulus > 0"));
        p.stiffness_ratio = r.quantity_or("stiffness_ratio", Dimension::dimensionless, 1, positive("a ratio k_n / k_s > 0"));
        if (modulus && (kn || ks))
            d.error(r.where("effective_modulus"), r.key_path("effective_modulus"),
                    "given together with normal_stiffness / shear_stiffness; expected one of the two ways");
        else if (modulus)
            p.effective_modulus = *modulus;
        else if (kn && ks) {
            p.normal_stiffness = *kn;
            p.shear_stiffness = *ks;
        } else
            d.error(r.where(), r.key_path("normal_stiffness"),
                    "missing; a bond needs normal_stiffness and shear_stiffness (per area, Pa/m), or effective_modulus with stiffness_ratio");
        parse_bond_strength(r, p.tensile_strength, p.cohesion, p.shear_friction);
        r.check_unknown();
        sc.bonds.push_back(b);
    });

    for_each_table(root, "joint_set", d, [&](TableReader& r, std::size_t i) {
        JointSetSpec j;
        j.line = static_cast<int>(r.where().begin.line);
        j.name = r.string("name", false).value_or(fmt::format("joint{}", i));
        const auto sd = r.string("strike_dip", false), dd = r.string("dip_direction", false);
        if (sd.has_value() == dd.has_value()) {
            d.error(r.where(), r.key_path("strike_dip"),
                    "expected the attitude as strike_dip = \"N45E/15E\" or dip_direction = \"135/15\" (one of the two)");
        } else {
            const auto a = sd ? geometry::parse_strike_dip(*sd) : geometry::parse_dip_direction(*dd);
            if (!a.value)
                d.error(r.where(sd ? "strike_dip" : "dip_direction"), r.key_path(sd ? "strike_dip" : "dip_direction"), a.error);
            else
                j.normal = geometry::plane_normal(*a.value);
        }
        j.origin = r.vec3("origin", Dimension::length, false).value_or(Vec3{});
        j.spacing = r.quantity("spacing", Dimension::length, false, positive("a spacing > 0"));
        j.groups = r.strings("groups", false).value_or(std::vector<std::string>{});
        for (const auto& g : j.groups) check_group(r, "groups", g);
        parse_bond_strength(r, j.tensile_strength, j.cohesion, j.shear_friction);
        j.normal_stiffness = r.quantity("normal_stiffness", Dimension::stiffness_per_area, false, positive("a stiffness per area > 0"));
        j.shear_stiffness = r.quantity("shear_stiffness", Dimension::stiffness_per_area, false, positive("a stiffness per area > 0"));
        j.friction = r.quantity("friction", Dimension::dimensionless, false, non_negative("a friction coefficient >= 0"));
        r.check_unknown();
        sc.joint_sets.push_back(j);
    });
    if (!sc.joint_sets.empty() && sc.bonds.empty())
        d.error(root.get("joint_set")->source(), "joint_set",
                "joint sets weaken bonds, and the scenario has no [[bond]]; expected [[bond]] tables too");

    for_each_table(root, "anchor", d, [&](TableReader& r, std::size_t i) {
        AnchorSpec a;
        a.line = static_cast<int>(r.where().begin.line);
        a.name = r.string("name", false).value_or(fmt::format("anchor{}", i));
        a.group = r.string("group", true).value_or("");
        if (!a.group.empty()) check_group(r, "group", a.group);
        a.start = r.vec3("start", Dimension::length, true).value_or(Vec3{});
        a.count = static_cast<int>(r.integer("count", false, {1.0, 1e6, false, "a count >= 1"}).value_or(1));
        a.end = r.vec3("end", Dimension::length, a.count > 1).value_or(a.start);
        a.rows = static_cast<int>(r.integer("rows", false, {1.0, 1e6, false, "a count >= 1"}).value_or(1));
        a.row_offset = r.vec3("row_offset", Dimension::length, a.rows > 1).value_or(Vec3{});
        a.azimuth = r.quantity("azimuth", Dimension::angle, true).value_or(0);
        a.inclination =
            r.quantity("inclination", Dimension::angle, true, {-1.5707964, 1.5707964, false, "an angle between -90 and 90 deg below horizontal"})
                .value_or(0);
        a.length = r.quantity("length", Dimension::length, true, positive("a length > 0")).value_or(1);
        a.capacity = r.quantity("capacity", Dimension::force, true, positive("a force > 0")).value_or(1);
        a.stiffness = r.quantity("stiffness", Dimension::stiffness, true, positive("a stiffness > 0")).value_or(1);
        r.check_unknown();
        sc.anchors.push_back(a);
    });

    for_each_table(root, "monitor", d, [&](TableReader& r, std::size_t i) {
        MonitorSpec m;
        m.name = r.string("name", false).value_or(fmt::format("monitor{}", i));
        for (char ch : m.name)
            if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-')) {
                d.error(r.where("name"), r.key_path("name"),
                        fmt::format("\"{}\" is not usable in a file name; expected letters, digits, '_' or '-'", m.name));
                break;
            }
        if (auto t = r.table("target", true)) {
            m.id = t->integer("id", false, non_negative("a particle id >= 0"));
            m.near = t->vec3("near", Dimension::length, false);
            m.group = t->string("group", false);
            if (m.group) check_group(*t, "group", *m.group);
            if (!m.id && !m.near && !m.group)
                d.error(t->where(), t->key_path("id"), "empty target; expected { id = N }, { near = [x, y, z] } or { group = \"name\" }");
            if (m.id && (m.near || m.group)) d.error(t->where("id"), t->key_path("id"), "an id target cannot also have near or group");
            t->check_unknown();
        }
        m.fields = r.strings("fields", false).value_or(std::vector<std::string>{"position", "velocity", "displacement", "angular_velocity", "force"});
        for (const auto& f : m.fields)
            if (std::find(known_monitor_fields().begin(), known_monitor_fields().end(), f) == known_monitor_fields().end())
                d.error(r.where("fields"), r.key_path("fields"),
                        fmt::format("unknown or not yet available monitor field \"{}\"; {}", f, known_names_hint(f, known_monitor_fields())));
        m.every = r.quantity_or("every", Dimension::time, 0, positive("an interval > 0"));
        r.check_unknown();
        sc.monitors.push_back(m);
    });

    for_each_table(root, "stop", d, [&](TableReader& r, std::size_t) {
        StopSpec s;
        s.max_speed_below = r.quantity("max_speed_below", Dimension::velocity, false, positive("a speed > 0"));
        s.ratio_below = r.quantity("ratio_below", Dimension::dimensionless, false, positive("a ratio > 0, e.g. 1e-3"));
        s.after = r.quantity_or("after", Dimension::time, 0, non_negative("a time >= 0"));
        s.time = r.quantity("time", Dimension::time, false, positive("a time > 0"));
        if (!s.max_speed_below && !s.ratio_below && !s.time)
            d.error(r.where(), r.path(), "a stop rule needs max_speed_below or ratio_below (with after), or time");
        r.check_unknown();
        sc.stops.push_back(s);
    });

    for_each_table(root, "stage", d, [&](TableReader& r, std::size_t i) {
        StageSpec st;
        st.line = static_cast<int>(r.where().begin.line);
        st.name = r.string("name", false).value_or(fmt::format("stage{}", i));
        for (const auto& other : sc.stages)
            if (other.name == st.name)
                d.error(r.where("name"), r.key_path("name"), fmt::format("stage \"{}\" is defined twice (first on line {})", st.name, other.line));
        st.duration = r.quantity("duration", Dimension::time, true, positive("the longest the stage runs, > 0")).value_or(0);
        st.ratio_below = r.quantity("ratio_below", Dimension::dimensionless, false, positive("an unbalanced force ratio > 0, e.g. 1e-4"));
        st.min_time = r.quantity_or("min_time", Dimension::time, 0, non_negative("a time >= 0"));
        if (st.min_time >= st.duration && st.ratio_below)
            d.error(r.where("min_time"), r.key_path("min_time"), "is not below the stage's duration; expected min_time < duration");
        st.install = r.boolean("install", false).value_or(false);
        st.reset_displacement = r.boolean("reset_displacement", false).value_or(st.install);
        if (auto walls = r.strings("remove_walls", false)) {
            for (const auto& name : *walls) {
                const bool known = std::any_of(sc.walls.begin(), sc.walls.end(), [&](const WallSpec& w) { return w.name == name; });
                if (!known) {
                    std::vector<std::string> names;
                    for (const auto& w : sc.walls) names.push_back(w.name);
                    d.error(r.where("remove_walls"), r.key_path("remove_walls"),
                            fmt::format("no [[wall]] named \"{}\"; the walls are: {}", name,
                                        names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", "))));
                }
            }
            st.remove_walls = *walls;
        }
        st.local_damping = r.quantity("local_damping", Dimension::dimensionless, false, local_damping_bounds());
        st.fix_rotation = r.boolean("fix_rotation", false).value_or(false);
        auto& k = st.strengths;
        k.anchor_capacity = r.quantity_or("anchor_capacity", Dimension::dimensionless, 1, non_negative("a factor >= 0 on the anchors' capacity"));
        k.bond_strength = r.quantity_or("bond_strength", Dimension::dimensionless, 1, non_negative("a factor >= 0 on the bond strengths"));
        k.friction = r.quantity_or("friction", Dimension::dimensionless, 1, non_negative("a factor >= 0 on the friction coefficients"));
        k.joint_friction = r.quantity("joint_friction", Dimension::dimensionless, false, non_negative("a friction coefficient >= 0"));
        if (k.joint_friction && sc.joint_sets.empty())
            d.error(r.where("joint_friction"), r.key_path("joint_friction"),
                    "is given, and the scenario has no [[joint_set]]; expected joint sets to apply it to");
        if (const toml::node* n = r.node("contacts")) {
            const toml::array* a = n->as_array();
            if (!a)
                d.error(n->source(), r.key_path("contacts"),
                        "expected an array of tables, e.g. [{ groups = [\"slab\", \"terrain\"], friction = 0.1 }]");
            for (std::size_t c = 0; a && c < a->size(); ++c) {
                const toml::table* t = a->get(c)->as_table();
                if (!t) {
                    d.error(a->get(c)->source(), fmt::format("{}[{}]", r.key_path("contacts"), c),
                            "expected a table { groups = [\"a\", \"b\"], friction = ... }");
                    continue;
                }
                TableReader cr(*t, fmt::format("{}[{}]", r.key_path("contacts"), c), d);
                StrengthScaling::Pair pair;
                if (auto gs = cr.strings("groups", true)) {
                    if (gs->size() != 2)
                        d.error(cr.where("groups"), cr.key_path("groups"),
                                fmt::format("has {} names; expected two groups [\"a\", \"b\"]", gs->size()));
                    else {
                        pair.group_a = (*gs)[0];
                        pair.group_b = (*gs)[1];
                        check_group(cr, "groups", pair.group_a);
                        check_group(cr, "groups", pair.group_b);
                    }
                }
                pair.line = static_cast<int>(cr.where().begin.line);
                if (is_law_name(cr.node("friction"))) {
                    std::tie(pair.friction_law, pair.friction_model) = law_named(cr, "friction");
                } else {
                    pair.friction = cr.quantity("friction", Dimension::dimensionless, true,
                                                non_negative("a friction coefficient >= 0 or a [[friction_law]] name"))
                                        .value_or(0);
                }
                cr.check_unknown();
                k.contacts.push_back(pair);
            }
        }
        r.check_unknown();
        sc.simulation.duration += st.duration;
        sc.stages.push_back(st);
    });
    if (!sc.stages.empty()) {
        const bool installs = std::any_of(sc.stages.begin(), sc.stages.end(), [](const StageSpec& st) { return st.install; });
        if (installs && sc.bonds.empty() && sc.anchors.empty())
            d.error(root.get("stage")->source(), "stage",
                    "a stage installs bonds and anchors, and the scenario has no [[bond]] or [[anchor]]; expected some, or no install");
        if (std::count_if(sc.stages.begin(), sc.stages.end(), [](const StageSpec& st) { return st.install; }) > 1)
            d.error(root.get("stage")->source(), "stage", "more than one stage has install = true; bonds and anchors are installed once");
    }

    if (sc.bodies.empty() && sc.particles.empty() && d.empty())
        d.error("body", "the scenario has no particles; expected at least one [[body]] or [[particle]]");
    d.throw_if_any();
    sc.positions = d.positions();
    return sc;
}

Scenario parse_scenario_file(const fs::path& file) {
    std::ifstream in(file);
    if (!in) throw InputError(Diagnostic{file.string(), 0, 0, "", "cannot open the scenario file"});
    std::stringstream ss;
    ss << in.rdbuf();
    Scenario sc = parse_scenario_text(ss.str(), file.string(), fs::absolute(file).parent_path());
    sc.file = fs::absolute(file);
    return sc;
}

}  // namespace talus::scenario
