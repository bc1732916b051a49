#pragma once
// The scenario's keys, declared once (keys.cpp): the parser reads through them, the resolved
// scenario is written under their names, and `talus keys` and docs/scenario.md show them.
#include <string>
#include <string_view>
#include <vector>

#include "talus/core/toml_reader.hpp"

namespace talus::scenario {

/// A table's declared keys: "simulation", "material", ...; sub-tables by their own name
/// ("region", "fill", "target") or their path ("stage.contacts").
struct KeyTable {
    std::string path;
    KeyList keys;
};

/// Every table, in the order of the reference.
const std::vector<KeyTable>& key_tables();
/// The keys of one table; throws std::logic_error for a table that is not declared.
const KeyList& keys_of(std::string_view table_path);

/// Throws std::logic_error if a scenario document (scenario.resolved.toml as written) has a
/// key that is not declared: the resolved file uses the parser's names, so it parses again.
void check_declared(const toml::table& root);

/// The default as the reference shows it: "required", the declared text, or the number.
std::string shown_default(const Key& k);
/// A table's keys as a Markdown table: key, default, value (type, bounds, unit), meaning.
std::string key_reference(std::string_view table_path);

}  // namespace talus::scenario
