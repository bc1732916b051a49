#pragma once
// Reading TOML tables with validation: every error names file:line:column, the key, the value
// and what was expected; unknown keys get a "did you mean" hint. Errors are collected, so a
// user sees all of them at once.
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <toml++/toml.h>
#include <vector>

#include "talus/core/error.hpp"
#include "talus/core/units.hpp"
#include "talus/core/vec3.hpp"

namespace talus {

class Diagnostics {
public:
    explicit Diagnostics(std::string file) : m_file(std::move(file)) {}
    /// Records where `key_path` was given, for errors found after parsing (Scenario::locate).
    void record(const std::string& key_path, const toml::source_region& where);
    const std::map<std::string, SourcePosition>& positions() const { return m_positions; }
    void error(const toml::source_region& where, std::string key, std::string message);
    void error(std::string key, std::string message);  // no position known
    bool empty() const { return m_list.empty(); }
    const std::string& file() const { return m_file; }
    /// Throws InputError with everything collected, if anything was.
    void throw_if_any() const;

private:
    std::string m_file;
    std::vector<Diagnostic> m_list;
    std::map<std::string, SourcePosition> m_positions;
};

/// Closest of `known` to `word` (edit distance <= 2 or a shared prefix), or "".
std::string suggest(std::string_view word, const std::vector<std::string>& known);
/// "did you mean \"x\"? " or "", followed by the list of known names.
std::string known_names_hint(std::string_view word, const std::vector<std::string>& known);

struct Bounds {
    std::optional<double> min, max;
    bool min_exclusive = false;
    std::string expected;  // e.g. "a radius > 0"
};
inline Bounds positive(std::string what) { return {0.0, std::nullopt, true, std::move(what)}; }
inline Bounds non_negative(std::string what) { return {0.0, std::nullopt, false, std::move(what)}; }
/// PFC's local damping coefficient: 0 <= alpha < 1 (at 1 a particle could not accelerate).
inline Bounds local_damping_bounds() { return {0.0, 1.0, false, "a local damping coefficient in [0, 1)"}; }
inline Bounds unbounded() { return {}; }

/// A declared key: what a reader checks and what the reference documents (scenario/keys.cpp).
enum class KeyType { quantity, integer, boolean, string, choice, vec3, strings, table, other };
struct Key {
    std::string name;
    KeyType type = KeyType::quantity;
    Dimension dimension = Dimension::dimensionless;  // quantity, vec3
    Bounds bounds;                                   // quantity, integer
    std::optional<double> fallback;                  // a number's default
    std::string shown_default;                       // the default as the reference shows it, where it is not `fallback`
    std::optional<std::string> text_fallback;        // a string's or choice's default, where it is a fixed text
    std::vector<std::string> choices;                // choice
    std::string meaning;
    bool required = false;
};
using KeyList = std::vector<Key>;

class TableReader {
public:
    /// With `keys`, the table's keys are declared: the one-argument accessors take type, bounds,
    /// default and whether it is required from the declaration, and reading a key that is not
    /// declared throws std::logic_error (a programming error, never the user's).
    TableReader(const toml::table& table, std::string path, Diagnostics& diags, const KeyList* keys = nullptr);

    const std::string& path() const { return m_path; }
    std::string key_path(std::string_view key) const;
    bool has(std::string_view key) const { return m_table->contains(key); }
    const toml::node* node(std::string_view key);  // marks the key as used
    toml::source_region where(std::string_view key) const;
    toml::source_region where() const { return m_table->source(); }
    Diagnostics& diagnostics() { return *m_diags; }

    /// A number or a string with a unit. `required` reports a missing key.
    std::optional<double> quantity(std::string_view key, Dimension dim, bool required, const Bounds& bounds = {});
    double quantity_or(std::string_view key, Dimension dim, double fallback, const Bounds& bounds = {});
    std::optional<std::string> string(std::string_view key, bool required);
    std::optional<std::string> choice(std::string_view key, const std::vector<std::string>& allowed, bool required);
    std::optional<std::int64_t> integer(std::string_view key, bool required, const Bounds& bounds = {});
    std::optional<bool> boolean(std::string_view key, bool required);
    std::optional<Vec3> vec3(std::string_view key, Dimension dim, bool required);
    std::optional<std::vector<std::string>> strings(std::string_view key, bool required);
    /// A sub-table (inline or not); reports a missing or non-table value.
    std::optional<TableReader> table(std::string_view key, bool required);

    /// The declared accessors (see the constructor).
    const Key& declared(std::string_view key) const;
    std::optional<double> quantity(std::string_view key);
    double number(std::string_view key);  // a quantity or its declared default
    std::optional<std::int64_t> integer(std::string_view key);
    std::optional<std::string> string(std::string_view key);
    std::optional<std::string> choice(std::string_view key);
    /// A string or choice, or its declared default (text_fallback, which it must have).
    std::string text(std::string_view key);
    std::optional<bool> boolean(std::string_view key);
    std::optional<Vec3> vec3(std::string_view key);
    std::optional<std::vector<std::string>> strings(std::string_view key);
    /// A declared sub-table, read with its own declared keys.
    std::optional<TableReader> table(std::string_view key, const KeyList& keys);

    /// Reports every key that no accessor asked for.
    void check_unknown(const std::vector<std::string>& known_extra = {});

private:
    std::optional<double> number_of(const toml::node& n, std::string_view key, Dimension dim, const Bounds& bounds);
    const toml::table* m_table;
    std::string m_path;
    Diagnostics* m_diags;
    std::set<std::string, std::less<>> m_used;
    const KeyList* m_keys = nullptr;
};

}  // namespace talus
