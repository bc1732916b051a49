#pragma once
// The scenario parser's internals, shared by its files: parse_model.cpp (the scene: simulation,
// outputs, materials, contacts, laws, walls, bodies, particles, zones) and parse_mechanics.cpp
// (bonds, joints, anchors, monitors, stops, stages). Every table is read with its declared keys
// (keys.cpp).
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "talus/core/toml_reader.hpp"
#include "talus/scenario/keys.hpp"
#include "talus/scenario/scenario.hpp"

namespace talus::scenario::parse {

/// What the tables' checks need from the rest of the scenario: the names defined so far.
struct Context {
    Scenario& sc;
    Diagnostics& d;
    std::vector<std::string> body_groups;  // bodies' and zones' groups, as they are read
    std::vector<std::string> groups;       // every group, once the scene's tables are read
    std::vector<toml::source_region> cut_by_where;  // per body: where its cut_by is (checked once the joint sets are read)

    /// A material name given under `key` must name a [[material]] (a missing or mistyped key
    /// is the reader's to report).
    void check_material(const toml::node* n, const std::string& key) const;
    void check_material(TableReader& r) const { check_material(r.node("material"), r.key_path("material")); }
    void check_group(TableReader& r, std::string_view key, const std::string& g) const;
    /// friction = "NAME": a [[friction_law]] (a string that is not a number).
    static bool is_law_name(const toml::node* n);
    /// The law's name and its index in sc.friction_laws (-1, reported, if there is none).
    std::pair<std::string, std::int32_t> law_named(TableReader& r, std::string_view key) const;
    /// A pair of groups `groups = ["a", "b"]`; false (reported) when it is not two known groups.
    bool group_pair(TableReader& r, std::string& a, std::string& b) const;
    /// Collects every group (bodies, zones, particles, walls, terrain) into `groups`.
    void collect_groups();
};

/// Runs f(reader, index) for each table of an array of tables [[name]], read with its declared keys.
template <class F>
void for_each_table(const toml::table& root, std::string_view name, Diagnostics& d, F&& f) {
    const toml::node* n = root.get(name);
    if (!n) return;
    const toml::array* a = n->as_array();
    if (!a) {
        d.error(n->source(), std::string(name), "expected an array of tables [[" + std::string(name) + "]]");
        return;
    }
    const KeyList& keys = keys_of(name);
    for (std::size_t i = 0; i < a->size(); ++i) {
        const toml::table* t = a->get(i)->as_table();
        if (!t) {
            d.error(a->get(i)->source(), std::string(name) + "[" + std::to_string(i) + "]", "expected a table");
            continue;
        }
        TableReader r(*t, std::string(name) + "[" + std::to_string(i) + "]", d, &keys);
        f(r, i);
    }
}

/// Runs f(reader) for each table of the array of tables at r's `key` (a stage's `contacts`, a
/// clump's `members`), read with the declared keys of `sub_table`; the errors show
/// `array_example` and `item_example`. Returns the array (null where the key is absent or not
/// an array).
template <class F>
const toml::array* for_each_listed_table(TableReader& r, std::string_view key, std::string_view sub_table, std::string_view array_example,
                                         std::string_view item_example, F&& f) {
    const toml::node* n = r.node(key);
    if (!n) return nullptr;
    const toml::array* a = n->as_array();
    if (!a) {
        r.diagnostics().error(n->source(), r.key_path(key), "expected an array of tables, e.g. " + std::string(array_example));
        return nullptr;
    }
    for (std::size_t i = 0; i < a->size(); ++i) {
        const toml::table* t = a->get(i)->as_table();
        const std::string path = r.key_path(key) + "[" + std::to_string(i) + "]";
        if (!t) {
            r.diagnostics().error(a->get(i)->source(), path, "expected a table " + std::string(item_example));
            continue;
        }
        TableReader item(*t, path, r.diagnostics(), &keys_of(sub_table));
        f(item);
    }
    return a;
}

void simulation(TableReader& r, SimulationSpec& s, bool staged);
void output(TableReader& r, OutputSpec& o);
void checkpoint(TableReader& r, CheckpointSpec& c);
void deposit(TableReader& r, DepositSpec& s);
void entrainment(TableReader& r, Context& c);
void terrain(TableReader& r, Context& c);
void friction_law(TableReader& r, std::size_t i, Context& c);
void material(TableReader& r, Context& c);
void wall(TableReader& r, std::size_t i, Context& c);
void body(TableReader& r, std::size_t i, Context& c);
void particle(TableReader& r, Context& c);
void clump(TableReader& r, std::size_t index, Context& c);
void zone(TableReader& r, Context& c);
void contact(TableReader& r, Context& c);
void bond(TableReader& r, Context& c);
void joint_set(TableReader& r, std::size_t i, Context& c);
void anchor(TableReader& r, std::size_t i, Context& c);
void monitor(TableReader& r, std::size_t i, Context& c);
void stop(TableReader& r, Context& c);
void stage(TableReader& r, std::size_t i, Context& c);
// parse_sph.cpp
void sph(TableReader& r, SphSpec& s);
void sph_material(TableReader& r, MaterialSpec& m, Diagnostics& d);
void report_sph_keys_in_dem(TableReader& r, Diagnostics& d);
/// The tables only the DEM engine reads ([[bond]], [[stage]], ...): an error in an SPH scenario.
const std::vector<std::string>& dem_only_tables();

}  // namespace talus::scenario::parse
