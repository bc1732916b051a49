// The tables that act on the scene: bonds, joint sets, anchors, monitors, stop rules and stages.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cctype>
#include <cmath>

#include "talus/geometry/attitude.hpp"
#include "talus/scenario/parse.hpp"

namespace talus::scenario::parse {

namespace {

/// Bond strengths ([[bond]], [[joint_set]]): tensile_strength, and shear_strength (PFC's bond
/// strength) or cohesion with friction_angle (kept as its tangent, shear_friction).
void bond_strength(TableReader& r, Real& tensile, Real& cohesion, Real& shear_friction) {
    tensile = r.quantity("tensile_strength").value_or(0);
    const auto shear = r.quantity("shear_strength"), c = r.quantity("cohesion"), phi = r.quantity("friction_angle");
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

void bond(TableReader& r, Context& c) {
    BondSpec b;
    b.line = static_cast<int>(r.where().begin.line);
    if (auto gs = r.strings("groups")) {
        if (gs->empty() || gs->size() > 2)
            c.d.error(r.where("groups"), r.key_path("groups"),
                      fmt::format("has {} names; expected [\"group\"] (bonds within it) or [\"a\", \"b\"] (between two)", gs->size()));
        else {
            b.group_a = (*gs)[0];
            b.group_b = gs->size() == 2 ? (*gs)[1] : (*gs)[0];
            c.check_group(r, "groups", b.group_a);
            c.check_group(r, "groups", b.group_b);
        }
    }
    b.gap = r.number("gap");
    auto& p = b.params;
    p.radius_multiplier = r.number("radius_multiplier");
    const auto kn = r.quantity("normal_stiffness"), ks = r.quantity("shear_stiffness"), modulus = r.quantity("effective_modulus");
    p.stiffness_ratio = r.number("stiffness_ratio");
    if (modulus && (kn || ks))
        c.d.error(r.where("effective_modulus"), r.key_path("effective_modulus"),
                  "given together with normal_stiffness / shear_stiffness; expected one of the two ways");
    else if (modulus)
        p.effective_modulus = *modulus;
    else if (kn && ks) {
        p.normal_stiffness = *kn;
        p.shear_stiffness = *ks;
    } else
        c.d.error(r.where(), r.key_path("normal_stiffness"),
                  "missing; a bond needs normal_stiffness and shear_stiffness (per area, Pa/m), or effective_modulus with stiffness_ratio");
    bond_strength(r, p.tensile_strength, p.cohesion, p.shear_friction);
    r.check_unknown();
    c.sc.bonds.push_back(b);
}

void joint_set(TableReader& r, std::size_t i, Context& c) {
    JointSetSpec j;
    j.line = static_cast<int>(r.where().begin.line);
    j.name = r.string("name").value_or(fmt::format("joint{}", i));
    const auto sd = r.string("strike_dip"), dd = r.string("dip_direction");
    if (sd.has_value() == dd.has_value()) {
        c.d.error(r.where(), r.key_path("strike_dip"),
                  "expected the attitude as strike_dip = \"N45E/15E\" or dip_direction = \"135/15\" (one of the two)");
    } else {
        const auto a = sd ? geometry::parse_strike_dip(*sd) : geometry::parse_dip_direction(*dd);
        const char* key = sd ? "strike_dip" : "dip_direction";
        if (!a.value)
            c.d.error(r.where(key), r.key_path(key), a.error);
        else
            j.normal = geometry::plane_normal(*a.value);
    }
    j.origin = r.vec3("origin").value_or(Vec3{});
    j.spacing = r.quantity("spacing");
    j.groups = r.strings("groups").value_or(std::vector<std::string>{});
    for (const auto& g : j.groups) c.check_group(r, "groups", g);
    if (!c.sc.bonds.empty()) {  // the set weakens bonds: their strengths are needed
        bond_strength(r, j.tensile_strength, j.cohesion, j.shear_friction);
        if (!r.has("tensile_strength"))
            c.d.error(r.where(), r.key_path("tensile_strength"), "missing; a joint set in a scenario with [[bond]]s gives its bonds' tensile strength");
    } else {  // only cuts blocks (cut_by): residual joints, no strength
        for (const char* key : {"tensile_strength", "shear_strength", "cohesion", "friction_angle", "normal_stiffness", "shear_stiffness", "friction"})
            if (r.has(key)) {
                r.quantity(key);
                c.d.error(r.where(key), r.key_path(key),
                          "is a strength or stiffness of the joint's bonds, and the scenario has no [[bond]]; a set that cuts blocks "
                          "(body.cut_by) takes none: blocks touch by their materials' contacts");
            }
    }
    j.normal_stiffness = r.quantity("normal_stiffness");
    j.shear_stiffness = r.quantity("shear_stiffness");
    j.friction = r.quantity("friction");
    r.check_unknown();
    c.sc.joint_sets.push_back(j);
}

void anchor(TableReader& r, std::size_t i, Context& c) {
    AnchorSpec a;
    a.line = static_cast<int>(r.where().begin.line);
    a.name = r.string("name").value_or(fmt::format("anchor{}", i));
    a.group = r.string("group").value_or("");
    if (!a.group.empty()) c.check_group(r, "group", a.group);
    a.start = r.vec3("start").value_or(Vec3{});
    a.count = static_cast<int>(r.integer("count").value_or(1));
    a.end = r.vec3("end", Dimension::length, a.count > 1).value_or(a.start);
    a.rows = static_cast<int>(r.integer("rows").value_or(1));
    a.row_offset = r.vec3("row_offset", Dimension::length, a.rows > 1).value_or(Vec3{});
    a.azimuth = r.quantity("azimuth").value_or(0);
    a.inclination = r.quantity("inclination").value_or(0);
    a.length = r.quantity("length").value_or(1);
    a.capacity = r.quantity("capacity").value_or(1);
    a.stiffness = r.quantity("stiffness").value_or(1);
    r.check_unknown();
    c.sc.anchors.push_back(a);
}

void monitor(TableReader& r, std::size_t i, Context& c) {
    MonitorSpec m;
    m.name = r.string("name").value_or(fmt::format("monitor{}", i));
    for (char ch : m.name)
        if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-')) {
            c.d.error(r.where("name"), r.key_path("name"),
                      fmt::format("\"{}\" is not usable in a file name; expected letters, digits, '_' or '-'", m.name));
            break;
        }
    if (auto t = r.table("target", keys_of("target"))) {
        m.id = t->integer("id");
        m.near = t->vec3("near");
        m.group = t->string("group");
        if (m.group) c.check_group(*t, "group", *m.group);
        if (!m.id && !m.near && !m.group)
            c.d.error(t->where(), t->key_path("id"), "empty target; expected { id = N }, { near = [x, y, z] } or { group = \"name\" }");
        if (m.id && (m.near || m.group)) c.d.error(t->where("id"), t->key_path("id"), "an id target cannot also have near or group");
        t->check_unknown();
    }
    m.fields = r.strings("fields").value_or(known_monitor_fields());
    for (const auto& f : m.fields)
        if (std::find(known_monitor_fields().begin(), known_monitor_fields().end(), f) == known_monitor_fields().end())
            c.d.error(r.where("fields"), r.key_path("fields"),
                      fmt::format("unknown or not yet available monitor field \"{}\"; {}", f, known_names_hint(f, known_monitor_fields())));
    m.every = r.number("every");
    r.check_unknown();
    c.sc.monitors.push_back(m);
}

void stop(TableReader& r, Context& c) {
    StopSpec s;
    s.max_speed_below = r.quantity("max_speed_below");
    s.ratio_below = r.quantity("ratio_below");
    s.after = r.number("after");
    s.time = r.quantity("time");
    if (!s.max_speed_below && !s.ratio_below && !s.time)
        c.d.error(r.where(), r.path(), "a stop rule needs max_speed_below or ratio_below (with after), or time");
    if (s.ratio_below && c.sc.simulation.method == "sph")
        c.d.error(r.where("ratio_below"), r.key_path("ratio_below"),
                  "the unbalanced force ratio is the DEM's measure of equilibrium, and this scenario's method is \"sph\"; expected "
                  "max_speed_below (with after) or time");
    r.check_unknown();
    c.sc.stops.push_back(s);
}

namespace {

/// A stage's `contacts`: friction for pairs of groups, a coefficient or a [[friction_law]].
void stage_contacts(TableReader& r, StrengthScaling& k, Context& c) {
    for_each_listed_table(r, "contacts", "stage.contacts", "[{ groups = [\"slab\", \"terrain\"], friction = 0.1 }]",
                          "{ groups = [\"a\", \"b\"], friction = ... }", [&](TableReader& cr) {
        StrengthScaling::Pair pair;
        c.group_pair(cr, pair.group_a, pair.group_b);
        pair.line = static_cast<int>(cr.where().begin.line);
        if (Context::is_law_name(cr.node("friction")))
            std::tie(pair.friction_law, pair.friction_model) = c.law_named(cr, "friction");
        else
            pair.friction =
                cr.quantity("friction", Dimension::dimensionless, true, non_negative("a friction coefficient >= 0 or a [[friction_law]] name"))
                    .value_or(0);
        cr.check_unknown();
        k.contacts.push_back(pair);
    });
}

}  // namespace

void stage(TableReader& r, std::size_t i, Context& c) {
    StageSpec st;
    st.line = static_cast<int>(r.where().begin.line);
    st.name = r.string("name").value_or(fmt::format("stage{}", i));
    for (const auto& other : c.sc.stages)
        if (other.name == st.name)
            c.d.error(r.where("name"), r.key_path("name"), fmt::format("stage \"{}\" is defined twice (first on line {})", st.name, other.line));
    st.duration = r.quantity("duration").value_or(0);
    st.ratio_below = r.quantity("ratio_below");
    st.min_time = r.number("min_time");
    if (st.min_time >= st.duration && st.ratio_below)
        c.d.error(r.where("min_time"), r.key_path("min_time"), "is not below the stage's duration; expected min_time < duration");
    st.install = r.boolean("install").value_or(false);
    st.reset_displacement = r.boolean("reset_displacement").value_or(st.install);
    if (auto walls = r.strings("remove_walls")) {
        std::vector<std::string> names;
        for (const auto& w : c.sc.walls) names.push_back(w.name);
        for (const auto& name : *walls)
            if (std::find(names.begin(), names.end(), name) == names.end())
                c.d.error(r.where("remove_walls"), r.key_path("remove_walls"),
                          fmt::format("no [[wall]] named \"{}\"; the walls are: {}", name,
                                      names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", "))));
        st.remove_walls = *walls;
    }
    st.local_damping = r.quantity("local_damping");
    st.fix_rotation = r.boolean("fix_rotation").value_or(false);
    st.density_scaling = r.quantity("density_scaling");
    const bool clumps = !c.sc.clumps.empty() || std::any_of(c.sc.bodies.begin(), c.sc.bodies.end(), [](const BodySpec& b) { return !b.cut_by.empty(); });
    if (st.density_scaling && *st.density_scaling != 1 && clumps)
        c.d.error(r.where("density_scaling"), r.key_path("density_scaling"),
                  "density scaling does not scale clumps yet, and a clump at the scaled time step would be unstable; "
                  "expected no density_scaling (or 1) in a scenario with [[clump]]s or blocks (body.cut_by)");
    st.new_contact_friction = r.quantity("new_contact_friction");
    auto& k = st.strengths;
    k.anchor_capacity = r.number("anchor_capacity");
    k.bond_strength = r.number("bond_strength");
    k.friction = r.number("friction");
    k.joint_friction = r.quantity("joint_friction");
    if (k.joint_friction && c.sc.joint_sets.empty())
        c.d.error(r.where("joint_friction"), r.key_path("joint_friction"),
                  "is given, and the scenario has no [[joint_set]]; expected joint sets to apply it to");
    stage_contacts(r, k, c);
    r.check_unknown();
    c.sc.simulation.duration += st.duration;
    c.sc.stages.push_back(st);
}

}  // namespace talus::scenario::parse
