// The scene's tables: simulation, outputs, checkpoints, deposit maps, terrain, friction laws,
// materials, walls, bodies (regions, fills), particles, zones and contacts.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "talus/dem/contact_models.hpp"
#include "talus/dem/damping.hpp"
#include "talus/scenario/parse.hpp"

namespace talus::scenario::parse {

namespace fs = std::filesystem;
using dem::LinearContact;

void Context::check_material(const toml::node* n, const std::string& key) const {
    if (!n || !n->is_string()) return;
    const std::string name = *n->value<std::string>();
    if (sc.material(name)) return;
    std::vector<std::string> names;
    for (const auto& m : sc.materials) names.push_back(m.name);
    d.error(n->source(), key, fmt::format("no material named \"{}\"; {}", name, known_names_hint(name, names)));
}

void Context::check_group(TableReader& r, std::string_view key, const std::string& g) const {
    if (std::find(groups.begin(), groups.end(), g) == groups.end())
        d.error(r.where(key), r.key_path(key), fmt::format("no group named \"{}\"; {}", g, known_names_hint(g, groups)));
}

bool Context::is_law_name(const toml::node* n) {
    return n && n->is_string() && !parse_quantity(*n->value<std::string>(), Dimension::dimensionless).value;
}

std::pair<std::string, std::int32_t> Context::law_named(TableReader& r, std::string_view key) const {
    const std::string name = *r.node(key)->value<std::string>();
    std::vector<std::string> names;
    for (const auto& f : sc.friction_laws) names.push_back(f.name);
    const auto at = std::find(names.begin(), names.end(), name);
    if (at == names.end())
        d.error(r.where(key), r.key_path(key),
                fmt::format("\"{}\" is not a number or a [[friction_law]] name; {}", name,
                            names.empty() ? std::string("the scenario defines no [[friction_law]]") : known_names_hint(name, names)));
    return {name, at == names.end() ? -1 : static_cast<std::int32_t>(at - names.begin())};
}

bool Context::group_pair(TableReader& r, std::string& a, std::string& b) const {
    const auto gs = r.strings("groups");
    if (!gs) return false;
    if (gs->size() != 2) {
        d.error(r.where("groups"), r.key_path("groups"), fmt::format("has {} names; expected two groups [\"a\", \"b\"]", gs->size()));
        return false;
    }
    a = (*gs)[0];
    b = (*gs)[1];
    check_group(r, "groups", a);
    check_group(r, "groups", b);
    return true;
}

void Context::collect_groups() {
    groups.clear();
    for (const auto& b : sc.bodies) groups.push_back(b.group);
    for (const auto& z : sc.zones) groups.push_back(z.group);
    for (const auto& p : sc.particles) groups.push_back(p.group);
    for (const auto& k : sc.clumps) groups.push_back(k.group);
    for (const auto& w : sc.walls) groups.push_back(w.group);
    if (sc.terrain) groups.push_back(sc.terrain->group);
    std::sort(groups.begin(), groups.end());
    groups.erase(std::unique(groups.begin(), groups.end()), groups.end());
}

namespace {

/// A path key: resolved against the scenario's folder; a file that does not exist is reported.
void input_file(TableReader& r, std::string_view key, const Scenario& sc, fs::path& out) {
    if (auto f = r.string(key)) {
        out = sc.resolve(*f);
        if (!fs::exists(out))
            r.diagnostics().error(r.where(key), r.key_path(key), fmt::format("\"{}\" does not exist (looked for {})", *f, out.string()));
    }
}

/// Damping from a ratio, a LAMMPS-style rate, or a restitution coefficient (one of the three).
void damping(TableReader& r, std::string_view ratio_key, std::string_view rate_key, std::string_view e_key, LinearContact::NormalMode mode,
             std::uint8_t model, Real& value, bool& is_rate) {
    const auto ratio = r.quantity(ratio_key), rate = r.quantity(rate_key), e = r.quantity(e_key);
    if ((ratio ? 1 : 0) + (rate ? 1 : 0) + (e ? 1 : 0) > 1) {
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
        const Real beta = dem::damping_from_restitution(*e, mode, model);
        if (beta < 0) {
            r.diagnostics().error(r.where(e_key), r.key_path(e_key),
                                  fmt::format("{} cannot be reached in this normal_damping_mode; expected a restitution above {:.3f}", *e,
                                              dem::minimum_restitution(mode, model)));
        } else {
            value = beta;
            is_rate = false;
        }
    }
}

void region(TableReader& r, RegionSpec& g, const Scenario& sc) {
    g.line = static_cast<int>(r.where().begin.line);
    g.kind = r.choice("kind").value_or("");
    // Which keys are required depends on the kind: those are read with required = true.
    auto file = [&](std::string_view key, bool required, fs::path& out) {
        if (required && !r.has(key)) r.string(key, true);  // reports it missing
        input_file(r, key, sc, out);
    };
    if (g.kind == "box") {
        g.min = r.vec3("min", Dimension::length, true).value_or(Vec3{});
        g.max = r.vec3("max", Dimension::length, true).value_or(Vec3{});
        if (r.has("min") && r.has("max") && (g.max.x <= g.min.x || g.max.y < g.min.y || g.max.z <= g.min.z))
            r.diagnostics().error(r.where("max"), r.key_path("max"), "must exceed min in x and z (and not be below it in y); expected max > min");
    } else if (g.kind == "sphere") {
        g.center = r.vec3("center", Dimension::length, true).value_or(Vec3{});
        g.radius = r.quantity("radius", Dimension::length, true, r.declared("radius").bounds).value_or(0);
    } else if (g.kind == "between_surfaces") {
        file("top", true, g.top);
        file("bottom", true, g.bottom);
        file("polygon", false, g.polygon);
    } else if (g.kind == "polygon") {
        file("file", true, g.polygon);
        file("top", false, g.top);
        file("bottom", false, g.bottom);
        g.zmin = r.quantity("zmin");
        g.zmax = r.quantity("zmax");
        if (g.top.empty() == !g.zmax.has_value())
            r.diagnostics().error(r.where(), r.key_path("zmax"), "a polygon region needs its top as zmax or as a raster `top` (one of the two)");
        if (g.bottom.empty() == !g.zmin.has_value())
            r.diagnostics().error(r.where(), r.key_path("zmin"), "a polygon region needs its floor as zmin or as a raster `bottom` (one of the two)");
        if (g.zmin && g.zmax && *g.zmax <= *g.zmin)
            r.diagnostics().error(r.where("zmax"), r.key_path("zmax"),
                                  fmt::format("{} is not above zmin {}; expected zmax > zmin", *g.zmax, *g.zmin));
    }
    for (const Key& k : keys_of("region")) r.node(k.name);  // keys of the other kinds: not unknown
    r.check_unknown();
}

void fill(TableReader& r, FillSpec& f, bool sph) {
    f.kind = r.choice("kind").value_or("");
    if (sph) {  // the lattice at [sph] dx; nothing else to say
        if (!f.kind.empty() && f.kind != "lattice")
            r.diagnostics().error(r.where("kind"), r.key_path("kind"),
                                  fmt::format("\"{}\" is a DEM fill; an SPH body is filled on the lattice: expected kind = \"lattice\"", f.kind));
        for (const Key& k : keys_of("fill"))
            if (k.name != "kind" && r.has(k.name)) {
                r.node(k.name);
                r.diagnostics().error(r.where(k.name), r.key_path(k.name),
                                      "is a DEM key; an SPH body's particles are on the lattice at [sph] dx: expected fill = { kind = \"lattice\" }");
            }
        r.check_unknown();
        return;
    }
    f.packing = r.text("packing");
    f.radius = r.number("radius");
    f.spacing = r.quantity("spacing");
    f.jitter = r.number("jitter");
    f.jitter_generator = r.text("jitter_generator");
    f.jitter_seed = r.integer("jitter_seed").value_or(0);
    f.radius_min = r.number("radius_min");
    f.radius_max = r.number("radius_max");
    f.porosity = r.number("porosity");
    f.count = r.integer("count");
    f.gravity = r.vec3("gravity");
    f.local_damping = r.number("local_damping");
    f.friction = r.quantity("friction");
    f.rest_speed = r.number("rest_speed");
    f.max_time = r.number("max_time");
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

}  // namespace

void simulation(TableReader& r, SimulationSpec& s, bool staged) {
    s.method = r.text("method");
    if (auto d = r.integer("dimension")) {
        if (*d != 2 && *d != 3)
            r.diagnostics().error(r.where("dimension"), r.key_path("dimension"),
                                  fmt::format("{} is not a dimension; expected 3, or 2 (disks in the x-z plane)", *d));
        else
            s.dimension = static_cast<int>(*d);
    }
    if (staged && r.node("duration"))  // read, so that it is not also reported as unknown
        r.diagnostics().error(r.where("duration"), r.key_path("duration"),
                              "is given together with [[stage]] tables; a staged run lasts as long as its stages: expected no simulation.duration");
    else if (!staged)
        s.duration = r.quantity("duration").value_or(0);
    if (const toml::node* n = r.node("dt")) {
        if (n->value<std::string>() == std::optional<std::string>("auto"))
            s.dt.reset();
        else
            s.dt = r.quantity("dt", Dimension::time, false, positive("a time step > 0, or \"auto\""));
        s.dt_line = static_cast<int>(n->source().begin.line);
        s.dt_column = static_cast<int>(n->source().begin.column);
    }
    s.dt_safety = r.number("dt_safety");
    s.gravity = r.vec3("gravity").value_or(s.gravity);
    s.seed = r.integer("seed").value_or(1);
    s.threads = static_cast<int>(r.integer("threads").value_or(0));
    s.max_particles = r.integer("max_particles").value_or(s.max_particles);
    s.skin = r.quantity("skin");
    if (s.method == "sph" && s.skin)
        r.diagnostics().error(r.where("skin"), r.key_path("skin"), "is a DEM key (the neighbour list's skin), and this scenario's method is \"sph\"");
    s.domain_min = r.vec3("domain_min");
    s.domain_max = r.vec3("domain_max");
    if (s.method == "sph" && (s.domain_min || s.domain_max))
        r.diagnostics().error(r.where(s.domain_min ? "domain_min" : "domain_max"), r.key_path(s.domain_min ? "domain_min" : "domain_max"),
                              "is the DEM's; an SPH scenario's domain is [sph] domain_min and domain_max");
    else if (s.domain_min.has_value() != s.domain_max.has_value())
        r.diagnostics().error(r.where(), r.key_path(s.domain_min ? "domain_max" : "domain_min"),
                              "missing; the domain is a box: expected both domain_min and domain_max");
    else if (s.domain_min && !(s.domain_max->x > s.domain_min->x && s.domain_max->y > s.domain_min->y && s.domain_max->z > s.domain_min->z))
        r.diagnostics().error(r.where("domain_max"), r.key_path("domain_max"), "must exceed domain_min in x, y and z");
    r.check_unknown();
}

void output(TableReader& r, OutputSpec& o) {
    o.dir = r.text("dir");
    o.every = r.quantity("every").value_or(0);
    o.history_every = r.quantity("history_every");
    o.forces_every = r.quantity("forces_every");
    o.slope_angle = r.quantity("slope_angle");
    o.slope_azimuth = r.quantity("slope_azimuth");
    for (const auto& [given, missing] : {std::pair{"slope_angle", "slope_azimuth"}, std::pair{"slope_azimuth", "slope_angle"}})
        if (r.has(given) && !r.has(missing))
            r.diagnostics().error(r.where(given), r.key_path(given),
                                  fmt::format("is given without `{}`; expected both: the apparent basal friction needs the slope's angle "
                                              "and the direction it falls toward",
                                              missing));
    o.overwrite = r.boolean("overwrite").value_or(false);
    o.frames = r.boolean("frames").value_or(true);
    if (auto f = r.strings("fields")) {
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

void checkpoint(TableReader& r, CheckpointSpec& c) {
    c.every = r.number("every");
    c.keep = static_cast<int>(r.integer("keep").value_or(2));
    r.check_unknown();
}

void deposit(TableReader& r, DepositSpec& s) {
    s.threshold = r.quantity("threshold");
    s.porosity = r.quantity("porosity");
    s.method = r.text("method");
    r.check_unknown();
}

void entrainment(TableReader& r, Context& c) {
    EntrainmentSpec e;
    e.line = static_cast<int>(r.where().begin.line);
    if (c.sc.simulation.method == "sph") {
        c.d.error(r.where(), "entrainment", "[entrainment] measures contacts between DEM particles; expected none with method = \"sph\"");
        return;
    }
    e.bed = r.strings("bed").value_or(std::vector<std::string>{});
    e.source = r.strings("source").value_or(std::vector<std::string>{});
    for (const auto& g : e.bed) c.check_group(r, "bed", g);
    for (const auto& g : e.source) {
        c.check_group(r, "source", g);
        if (std::find(e.bed.begin(), e.bed.end(), g) != e.bed.end())
            c.d.error(r.where("source"), r.key_path("source"), fmt::format("group \"{}\" is in both bed and source; expected one or the other", g));
    }
    if (r.has("bed") && e.bed.empty()) c.d.error(r.where("bed"), r.key_path("bed"), "is empty; expected the bed's groups");
    e.threshold = r.quantity("threshold");
    if (auto d = r.vec3("direction")) {
        if (!(norm(*d) > 0))
            c.d.error(r.where("direction"), r.key_path("direction"), "is the zero vector; expected a direction of travel");
        else
            e.direction = normalized(*d);
    }
    e.section_point = r.vec3("section_point");
    e.section_width = r.quantity("section_width").value_or(0);
    if (e.section_point && !e.direction)
        c.d.error(r.where("section_point"), r.key_path("section_point"), "needs `direction`: the section runs along the direction of travel");
    if (e.section_point && e.direction && std::fabs(e.direction->z) > 0.999)
        c.d.error(r.where("direction"), r.key_path("direction"), "is vertical: a vertical section along it is not defined; expected a direction of travel along the slope");
    if (!e.section_point && r.has("section_width"))
        c.d.error(r.where("section_width"), r.key_path("section_width"), "is given without section_point; expected both or neither");
    e.failed_speed = r.quantity("failed_speed");
    r.check_unknown();
    c.sc.entrainment = e;
}

void terrain(TableReader& r, Context& c) {
    TerrainSpec t;
    input_file(r, "file", c.sc, t.file);
    // Checked once the materials are read; SPH boundaries take the material's stress, not their own.
    t.material = r.string("material", c.sc.simulation.method != "sph").value_or("");
    t.group = r.text("group");
    t.cell_size = r.quantity("cell_size");
    r.check_unknown();
    c.sc.terrain = t;
}

void friction_law(TableReader& r, std::size_t i, Context& c) {
    FrictionLawSpec f;
    f.line = static_cast<int>(r.where().begin.line);
    f.name = r.string("name").value_or(fmt::format("law{}", i));
    for (const auto& other : c.sc.friction_laws)
        if (other.name == f.name)
            c.d.error(r.where("name"), r.key_path("name"),
                      fmt::format("friction law \"{}\" is defined twice (first on line {})", f.name, other.line));
    // The law by name (friction/law.hpp's list): its parameters are read by the law itself.
    if (const auto kind = r.choice("law")) f.model.law = *friction::law_from_toml(*kind, r);
    const auto mode = r.text("mode");
    f.model.mode = mode == "contact" ? friction::Model::Mode::contact : friction::Model::Mode::particle;
    const auto monotonic = r.boolean("monotonic");
    const auto distance = r.choice("distance");
    if (f.model.mode == friction::Model::Mode::contact && monotonic)
        c.d.error(r.where("monotonic"), r.key_path("monotonic"),
                  "applies to mode = \"particle\" only; expected no monotonic with mode = \"contact\" (a contact's law follows its own slip)");
    if (f.model.mode == friction::Model::Mode::contact && distance)
        c.d.error(r.where("distance"), r.key_path("distance"),
                  "applies to mode = \"particle\" only; expected no distance with mode = \"contact\" (a contact uses its accumulated slip)");
    f.model.monotonic = monotonic.value_or(false);
    f.model.path_length = distance.value_or("displacement") == "path";
    r.check_unknown();
    c.sc.friction_laws.push_back(f);
}

void material(TableReader& r, Context& c) {
    MaterialSpec m;
    m.name = r.string("name").value_or("");
    if (r.has("name") && m.name.empty()) c.d.error(r.where("name"), r.key_path("name"), "is empty; expected a material name");
    m.line = static_cast<int>(r.where().begin.line);
    m.density = r.quantity("density").value_or(0);
    for (const auto& other : c.sc.materials)
        if (other.name == m.name && !m.name.empty())
            c.d.error(r.where("name"), r.key_path("name"), fmt::format("material \"{}\" is defined twice (first on line {})", m.name, other.line));
    if (c.sc.simulation.method == "sph") {
        sph_material(r, m, c.d);
        c.sc.materials.push_back(m);
        return;
    }
    report_sph_keys_in_dem(r, c.d);
    const std::string model = r.text("contact_model");
    m.contact_model = dem::contact_model_tag(model).value_or(0);
    // The model's elastic constants (its own keys), and none of another model's.
    std::vector<std::string> own;
    dem::for_each_contact_model([&](auto each, std::uint8_t tag) {
        if (tag != m.contact_model) return;
        decltype(each)::read_material(r, m.elastic);
        for (const Key& k : decltype(each)::material_keys()) own.push_back(k.name);
    });
    dem::for_each_contact_model([&](auto each, std::uint8_t tag) {
        if (tag == m.contact_model) return;
        for (const Key& k : decltype(each)::material_keys())
            if (r.has(k.name) && std::find(own.begin(), own.end(), k.name) == own.end()) {
                r.node(k.name);  // reported here, not again as unknown
                c.d.error(r.where(k.name), r.key_path(k.name),
                          fmt::format("is for contact_model = \"{}\"; a \"{}\" material takes {}", decltype(each)::name, model, fmt::join(own, ", ")));
            }
    });
    m.friction = r.number("friction");
    m.normal_mode =
        r.text("normal_damping_mode") == "no_tension" ? LinearContact::NormalMode::no_tension : LinearContact::NormalMode::full;
    bool is_rate_n = false, is_rate_t = false;
    damping(r, "normal_damping", "normal_damping_rate", "restitution", m.normal_mode, m.contact_model, m.normal_damping, is_rate_n);
    damping(r, "shear_damping", "shear_damping_rate", "shear_restitution", LinearContact::NormalMode::full, m.contact_model, m.shear_damping,
            is_rate_t);
    if ((r.has("normal_damping_rate") || r.has("shear_damping_rate")) &&
        (r.has("normal_damping") || r.has("restitution") || r.has("shear_damping") || r.has("shear_restitution"))) {
        c.d.error(r.where("normal_damping_rate"), r.key_path("normal_damping_rate"),
                  "damping rates (LAMMPS style) and damping ratios (PFC style) cannot be mixed in one material");
    }
    m.damping_is_rate = is_rate_n || is_rate_t;
    m.local_damping = r.number("local_damping");
    m.rolling_friction = r.number("rolling_friction");
    const auto slip = r.choice("slip_rule");
    m.slip_rule = slip ? (*slip == "lammps" ? LinearContact::SlipRule::lammps : LinearContact::SlipRule::pfc)
                       : (m.damping_is_rate ? LinearContact::SlipRule::lammps : LinearContact::SlipRule::pfc);
    r.check_unknown();
    c.sc.materials.push_back(m);
}

void wall(TableReader& r, std::size_t i, Context& c) {
    WallSpec w;
    w.kind = r.choice("kind").value_or("");
    w.name = r.string("name").value_or(fmt::format("wall{}", i));
    const bool sph = c.sc.simulation.method == "sph";
    w.material = r.string("material", !sph).value_or("");
    c.check_material(r);
    w.group = r.string("group").value_or(w.name);
    w.until = r.quantity("until").value_or(never);
    if (sph && r.has("until"))
        c.d.error(r.where("until"), r.key_path("until"), "SPH walls stay for the whole run in this build; expected no `until` with method = \"sph\"");
    // Which keys are required depends on the kind: those are read with required = true.
    if (w.kind == "plane") {
        w.point = r.vec3("point", Dimension::length, true).value_or(Vec3{});
        w.normal = r.vec3("normal", Dimension::dimensionless, true).value_or(Vec3{0, 0, 1});
        if (norm(w.normal) == 0)
            c.d.error(r.where("normal"), r.key_path("normal"), "is the zero vector; expected a direction pointing to the particles' side");
        else
            w.normal = normalized(w.normal);
    } else if (w.kind == "box") {
        w.min = r.vec3("min", Dimension::length, true).value_or(Vec3{});
        w.max = r.vec3("max", Dimension::length, true).value_or(Vec3{});
        if (w.max.x <= w.min.x || w.max.y <= w.min.y || w.max.z <= w.min.z)
            c.d.error(r.where("max"), r.key_path("max"), "must exceed min on every axis");
    } else if (w.kind == "mesh") {
        if (!r.has("file")) r.string("file", true);  // reports it missing
        input_file(r, "file", c.sc, w.file);
    }
    for (const char* k : {"point", "normal", "min", "max", "file"}) r.node(k);  // keys of the other kinds: not unknown
    r.check_unknown();
    c.sc.walls.push_back(w);
}

void body(TableReader& r, std::size_t i, Context& c) {
    BodySpec b;
    b.line = static_cast<int>(r.where().begin.line);
    b.name = r.string("name").value_or(fmt::format("body{}", i));
    b.group = r.string("group").value_or(b.name);
    b.material = r.string("material").value_or("");
    c.check_material(r);
    if (auto g = r.table("region", keys_of("region"))) region(*g, b.region, c.sc);
    if (auto f = r.table("fill", keys_of("fill"))) fill(*f, b.fill, c.sc.simulation.method == "sph");
    b.velocity = r.vec3("velocity").value_or(Vec3{});
    b.fixed = r.boolean("fixed").value_or(false);
    if (b.fixed && c.sc.simulation.method == "sph")
        c.d.error(r.where("fixed"), r.key_path("fixed"), "is a DEM key; an SPH scenario's fixed ground is a [[wall]] or the [terrain]");
    b.fix_rotation = r.boolean("fix_rotation").value_or(false);
    if (b.fix_rotation && c.sc.simulation.method == "sph")
        c.d.error(r.where("fix_rotation"), r.key_path("fix_rotation"), "is a DEM key: SPH particles do not turn");
    b.cut_by = r.strings("cut_by").value_or(std::vector<std::string>{});
    if (b.fix_rotation && !b.cut_by.empty())
        c.d.error(r.where("fix_rotation"), r.key_path("fix_rotation"), "is given with cut_by; blocks turn as bodies: expected one or the other");
    c.cut_by_where.push_back(r.where("cut_by"));
    if (!b.cut_by.empty()) {
        if (c.sc.simulation.method == "sph")
            c.d.error(r.where("cut_by"), r.key_path("cut_by"), "is a DEM key: SPH has no rigid blocks");
        else if (c.sc.simulation.dimension == 2)
            c.d.error(r.where("cut_by"), r.key_path("cut_by"), "rigid blocks are clumps, which are 3D; a 2D model takes bonded disks with joints instead");
        else if (b.fixed)
            c.d.error(r.where("cut_by"), r.key_path("cut_by"), "is given with fixed = true; expected one or the other (fixed blocks are fixed particles)");
    }
    r.check_unknown();
    c.body_groups.push_back(b.group);
    c.sc.bodies.push_back(b);
}

void particle(TableReader& r, Context& c) {
    ParticleSpec p;
    p.position = r.vec3("position").value_or(Vec3{});
    p.radius = r.quantity("radius").value_or(1);
    p.material = r.string("material").value_or("");
    c.check_material(r);
    p.group = r.text("group");
    p.velocity = r.vec3("velocity").value_or(Vec3{});
    p.angular_velocity = r.vec3("angular_velocity").value_or(Vec3{});
    p.fixed = r.boolean("fixed").value_or(false);
    r.check_unknown();
    c.sc.particles.push_back(p);
}

void clump(TableReader& r, std::size_t index, Context& c) {
    ClumpSpec k;
    k.line = static_cast<int>(r.where().begin.line);
    k.material = r.string("material").value_or("");
    c.check_material(r);
    k.group = r.text("group");
    k.velocity = r.vec3("velocity").value_or(Vec3{});
    if (c.sc.simulation.dimension == 2)
        r.diagnostics().error(r.where(), fmt::format("clump[{}]", index), "clumps are 3D; a 2D model (simulation.dimension = 2) takes bonded disks instead");
    const char* example = "[{ position = [0, 0, 1], radius = 0.5 }]";
    if (!r.node("members")) r.diagnostics().error(r.where(), r.key_path("members"), fmt::format("missing; expected the member spheres, e.g. {}", example));
    const toml::array* a = for_each_listed_table(r, "members", "clump.members", example, "{ position = [x, y, z], radius = r }", [&](TableReader& mr) {
        ClumpSpec::Member m;
        m.position = mr.vec3("position").value_or(Vec3{});
        m.radius = mr.quantity("radius").value_or(1);
        mr.check_unknown();
        k.members.push_back(m);
    });
    if (a && a->empty()) r.diagnostics().error(a->source(), r.key_path("members"), "a clump needs at least one member sphere");
    r.check_unknown();
    c.sc.clumps.push_back(k);
}

void zone(TableReader& r, Context& c) {
    ZoneSpec z;
    z.line = static_cast<int>(r.where().begin.line);
    z.group = r.string("group").value_or("");
    z.material = r.string("material").value_or("");
    c.check_material(r);
    z.of = r.strings("of").value_or(std::vector<std::string>{});
    for (const auto& g : z.of)
        if (std::find(c.body_groups.begin(), c.body_groups.end(), g) == c.body_groups.end())
            c.d.error(r.where("of"), r.key_path("of"), fmt::format("no body or zone group named \"{}\"; {}", g, known_names_hint(g, c.body_groups)));
    if (auto g = r.table("region", keys_of("region"))) region(*g, z.region, c.sc);
    r.check_unknown();
    c.body_groups.push_back(z.group);
    c.sc.zones.push_back(z);
}

void contact(TableReader& r, Context& c) {
    ContactSpec s;
    c.group_pair(r, s.group_a, s.group_b);
    s.line = static_cast<int>(r.where().begin.line);
    if (Context::is_law_name(r.node("friction")))
        std::tie(s.friction_law, s.friction_model) = c.law_named(r, "friction");
    else
        s.friction = r.quantity("friction", Dimension::dimensionless, false, non_negative("a friction coefficient >= 0"));
    s.normal_stiffness = r.quantity("normal_stiffness");
    s.shear_stiffness = r.quantity("shear_stiffness");
    s.normal_damping = r.quantity("normal_damping");
    s.shear_damping = r.quantity("shear_damping");
    s.rolling_friction = r.quantity("rolling_friction");
    r.check_unknown();
    c.sc.contacts.push_back(s);
}

}  // namespace talus::scenario::parse
