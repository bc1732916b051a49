// The scenario: parsing it (each table in parse_model.cpp or parse_mechanics.cpp, with the
// keys declared in keys.cpp), and what the rest of talus asks of it.
#include "talus/scenario/scenario.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "talus/core/toml_reader.hpp"
#include "talus/scenario/parse.hpp"

namespace talus::scenario {

namespace fs = std::filesystem;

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

const std::vector<std::string> top_level{"simulation", "sph",       "output", "material", "contact", "friction_law", "terrain",    "wall",
                                         "body",       "zone",      "particle", "bond",    "joint_set", "anchor",      "monitor",    "stop",
                                         "stage",      "checkpoint", "deposit", "clump",   "entrainment"};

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
    // A single table [name], read with its declared keys.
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
        return TableReader(*n->as_table(), std::string(name), d, &keys_of(name));
    };
    parse::Context c{sc, d, {}, {}, {}};
    using parse::for_each_table;
    // In this order: a table's checks need the names of those before it (materials, groups, laws).
    if (auto r = single("simulation", true)) parse::simulation(*r, sc.simulation, root.contains("stage"));
    const bool sph = sc.simulation.method == "sph";
    if (sph) {
        if (auto r = single("sph", true)) parse::sph(*r, sc.sph);
        for (const std::string& name : parse::dem_only_tables())
            if (const toml::node* n = root.get(name))
                d.error(n->source(), name,
                        fmt::format("[[{}]] is for the DEM engine, and this scenario's method is \"sph\"; expected none with method = \"sph\"", name));
    } else if (const toml::node* n = root.get("sph")) {
        d.error(n->source(), "sph", "[sph] is for method = \"sph\", and this scenario's method is \"dem\"; expected simulation.method = \"sph\" with it");
    }
    if (auto r = single("output", false)) parse::output(*r, sc.output);
    if (auto r = single("checkpoint", false)) parse::checkpoint(*r, sc.checkpoint);
    if (auto r = single("deposit", false)) parse::deposit(*r, sc.deposit);
    if (auto r = single("terrain", false)) parse::terrain(*r, c);
    if (!sph) for_each_table(root, "friction_law", d, [&](TableReader& r, std::size_t i) { parse::friction_law(r, i, c); });
    for_each_table(root, "material", d, [&](TableReader& r, std::size_t) { parse::material(r, c); });
    if (sc.terrain) c.check_material(root["terrain"]["material"].node(), "terrain.material");
    for_each_table(root, "wall", d, [&](TableReader& r, std::size_t i) { parse::wall(r, i, c); });
    for_each_table(root, "body", d, [&](TableReader& r, std::size_t i) { parse::body(r, i, c); });
    if (!sph) {
        for_each_table(root, "particle", d, [&](TableReader& r, std::size_t) { parse::particle(r, c); });
        for_each_table(root, "clump", d, [&](TableReader& r, std::size_t i) { parse::clump(r, i, c); });
        for_each_table(root, "zone", d, [&](TableReader& r, std::size_t) { parse::zone(r, c); });
    }
    c.collect_groups();
    if (!sph) {
        for_each_table(root, "contact", d, [&](TableReader& r, std::size_t) { parse::contact(r, c); });
        for_each_table(root, "bond", d, [&](TableReader& r, std::size_t) { parse::bond(r, c); });
        for_each_table(root, "joint_set", d, [&](TableReader& r, std::size_t i) { parse::joint_set(r, i, c); });
    }
    for (std::size_t bi = 0; bi < sc.bodies.size() && !sph; ++bi)  // (SPH reports cut_by itself)
        for (const std::string& name : sc.bodies[bi].cut_by)
            if (std::none_of(sc.joint_sets.begin(), sc.joint_sets.end(), [&](const JointSetSpec& j) { return j.name == name; }))
                d.error(c.cut_by_where[bi], fmt::format("body[{}].cut_by", bi),
                        fmt::format("no [[joint_set]] named \"{}\"; expected the names of the joint sets that cut the body", name));
    if (sc.bonds.empty())
        for (std::size_t k = 0; k < sc.joint_sets.size(); ++k) {
            const std::string& name = sc.joint_sets[k].name;
            const bool cuts = std::any_of(sc.bodies.begin(), sc.bodies.end(),
                                          [&](const BodySpec& b) { return std::find(b.cut_by.begin(), b.cut_by.end(), name) != b.cut_by.end(); });
            if (!cuts)
                d.error(root.get("joint_set")->source(), fmt::format("joint_set[{}]", k),
                        fmt::format("joint set \"{}\" weakens no bond (the scenario has no [[bond]]) and cuts no body (no body.cut_by names it); "
                                    "expected [[bond]] tables, or its name in a body's cut_by",
                                    name));
        }
    if (!sph) for_each_table(root, "anchor", d, [&](TableReader& r, std::size_t i) { parse::anchor(r, i, c); });
    for_each_table(root, "monitor", d, [&](TableReader& r, std::size_t i) { parse::monitor(r, i, c); });
    if (auto r = single("entrainment", false)) parse::entrainment(*r, c);
    for_each_table(root, "stop", d, [&](TableReader& r, std::size_t) { parse::stop(r, c); });
    if (!sph) for_each_table(root, "stage", d, [&](TableReader& r, std::size_t i) { parse::stage(r, i, c); });
    if (!sc.stages.empty()) {
        const auto installs = std::count_if(sc.stages.begin(), sc.stages.end(), [](const StageSpec& st) { return st.install; });
        if (installs && sc.bonds.empty() && sc.anchors.empty())
            d.error(root.get("stage")->source(), "stage",
                    "a stage installs bonds and anchors, and the scenario has no [[bond]] or [[anchor]]; expected some, or no install");
        if (installs > 1)
            d.error(root.get("stage")->source(), "stage", "more than one stage has install = true; bonds and anchors are installed once");
    }
    if (sc.bodies.empty() && sc.particles.empty() && sc.clumps.empty() && d.empty())
        d.error("body", "the scenario has no particles; expected at least one [[body]], [[particle]] or [[clump]]");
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
