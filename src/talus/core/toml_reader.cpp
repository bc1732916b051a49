#include "talus/core/toml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <stdexcept>

namespace talus {

void Diagnostics::error(const toml::source_region& where, std::string key, std::string message) {
    m_list.push_back(
        Diagnostic{m_file, static_cast<int>(where.begin.line), static_cast<int>(where.begin.column), std::move(key), std::move(message)});
}

void Diagnostics::error(std::string key, std::string message) { m_list.push_back(Diagnostic{m_file, 0, 0, std::move(key), std::move(message)}); }

void Diagnostics::record(const std::string& key_path, const toml::source_region& where) {
    m_positions.try_emplace(key_path, SourcePosition{static_cast<int>(where.begin.line), static_cast<int>(where.begin.column)});
}

void Diagnostics::throw_if_any() const {
    if (!m_list.empty()) throw InputError(m_list);
}

namespace {
std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
        prev.swap(cur);
    }
    return prev[b.size()];
}

std::string type_name(const toml::node& n) {
    if (n.is_string()) return "a string";
    if (n.is_integer()) return "an integer";
    if (n.is_floating_point()) return "a number";
    if (n.is_boolean()) return "a boolean";
    if (n.is_array()) return "an array";
    if (n.is_table()) return "a table";
    return "a date/time";
}

std::string show(const toml::node& n) {
    if (auto s = n.value<std::string>()) return fmt::format("\"{}\"", *s);
    if (auto d = n.value<double>()) return fmt::format("{}", *d);
    if (auto b = n.value<bool>()) return *b ? "true" : "false";
    return type_name(n);
}
}  // namespace

std::string suggest(std::string_view word, const std::vector<std::string>& known) {
    std::string best;
    std::size_t best_d = 3;
    for (const auto& k : known) {
        std::size_t d = edit_distance(word, k);
        if (word.size() >= 4 && k.rfind(word, 0) == 0) d = std::min<std::size_t>(d, 1);
        if (d < best_d) {
            best_d = d;
            best = k;
        }
    }
    return best;
}

std::string known_names_hint(std::string_view word, const std::vector<std::string>& known) {
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    const std::string s = suggest(word, known);
    if (!s.empty()) return fmt::format("did you mean \"{}\"? (known: {})", s, list);
    return fmt::format("known: {}", list);
}

TableReader::TableReader(const toml::table& table, std::string path, Diagnostics& diags, const KeyList* keys)
        : m_table(&table), m_path(std::move(path)), m_diags(&diags), m_keys(keys) {
    m_diags->record(m_path, table.source());
}

const Key& TableReader::declared(std::string_view key) const {
    if (m_keys)
        for (const Key& k : *m_keys)
            if (k.name == key) return k;
    throw std::logic_error(fmt::format("[{}] key \"{}\" is read but not declared (scenario/keys.cpp)", m_path, key));
}

std::optional<double> TableReader::quantity(std::string_view key) {
    const Key& k = declared(key);
    return quantity(key, k.dimension, k.required, k.bounds);
}

double TableReader::number(std::string_view key) {
    const Key& k = declared(key);
    if (!k.fallback) throw std::logic_error(fmt::format("[{}] key \"{}\" has no declared default (scenario/keys.cpp)", m_path, key));
    return quantity_or(key, k.dimension, *k.fallback, k.bounds);
}

std::optional<std::int64_t> TableReader::integer(std::string_view key) {
    const Key& k = declared(key);
    auto v = integer(key, k.required, k.bounds);
    if (!v && k.fallback && !has(key)) v = static_cast<std::int64_t>(*k.fallback);
    return v;
}

std::optional<std::string> TableReader::string(std::string_view key) { return string(key, declared(key).required); }

std::optional<std::string> TableReader::choice(std::string_view key) {
    const Key& k = declared(key);
    return choice(key, k.choices, k.required);
}

std::string TableReader::text(std::string_view key) {
    const Key& k = declared(key);
    if (!k.text_fallback) throw std::logic_error(fmt::format("key {} has no declared default text", key_path(key)));
    const auto s = k.type == KeyType::choice ? choice(key) : string(key);
    return s ? *s : *k.text_fallback;
}

std::optional<bool> TableReader::boolean(std::string_view key) { return boolean(key, declared(key).required); }

std::optional<Vec3> TableReader::vec3(std::string_view key) {
    const Key& k = declared(key);
    return vec3(key, k.dimension, k.required);
}

std::optional<std::vector<std::string>> TableReader::strings(std::string_view key) { return strings(key, declared(key).required); }

std::optional<TableReader> TableReader::table(std::string_view key, const KeyList& keys) {
    auto t = table(key, declared(key).required);
    if (t) t->m_keys = &keys;
    return t;
}

std::string TableReader::key_path(std::string_view key) const { return m_path.empty() ? std::string(key) : fmt::format("{}.{}", m_path, key); }

const toml::node* TableReader::node(std::string_view key) {
    if (m_keys) declared(key);
    m_used.emplace(key);
    const toml::node* n = m_table->get(key);
    if (n) m_diags->record(key_path(key), n->source());
    return n;
}

toml::source_region TableReader::where(std::string_view key) const {
    if (const toml::node* n = m_table->get(key)) return n->source();
    return m_table->source();
}

std::optional<double> TableReader::number_of(const toml::node& n, std::string_view key, Dimension dim, const Bounds& bounds) {
    std::optional<double> value;
    if (n.is_number()) {
        if (!bare_number_allowed(dim)) {
            m_diags->error(n.source(), key_path(key), fmt::format("{} has no unit; expected {}", show(n), describe(dim)));
            return std::nullopt;
        }
        value = n.value<double>();
    } else if (auto s = n.value<std::string>()) {
        const QuantityResult q = parse_quantity(*s, dim);
        if (!q.value) {
            m_diags->error(n.source(), key_path(key), q.error);
            return std::nullopt;
        }
        value = q.value;
    } else {
        m_diags->error(n.source(), key_path(key), fmt::format("got {}; expected {}", type_name(n), describe(dim)));
        return std::nullopt;
    }
    const double v = *value;
    const bool below = bounds.min && (bounds.min_exclusive ? v <= *bounds.min : v < *bounds.min);
    const bool above = bounds.max && v > *bounds.max;
    if (!std::isfinite(v) || below || above) {
        std::string what = below ? (v < 0 ? "is negative" : (v == 0 ? "is zero" : "is too small")) : (above ? "is too large" : "is not finite");
        m_diags->error(n.source(), key_path(key),
                       fmt::format("{} {}; expected {}", show(n), what, bounds.expected.empty() ? describe(dim) : bounds.expected));
        return std::nullopt;
    }
    return value;
}

std::optional<double> TableReader::quantity(std::string_view key, Dimension dim, bool required, const Bounds& bounds) {
    const toml::node* n = node(key);
    if (!n) {
        if (required) m_diags->error(where(), key_path(key), fmt::format("missing; expected {}", describe(dim)));
        return std::nullopt;
    }
    return number_of(*n, key, dim, bounds);
}

double TableReader::quantity_or(std::string_view key, Dimension dim, double fallback, const Bounds& bounds) {
    return quantity(key, dim, false, bounds).value_or(fallback);
}

std::optional<std::string> TableReader::string(std::string_view key, bool required) {
    const toml::node* n = node(key);
    if (!n) {
        if (required) m_diags->error(where(), key_path(key), "missing; expected a string");
        return std::nullopt;
    }
    if (auto s = n->value<std::string>()) return s;
    m_diags->error(n->source(), key_path(key), fmt::format("got {}; expected a string", type_name(*n)));
    return std::nullopt;
}

std::optional<std::string> TableReader::choice(std::string_view key, const std::vector<std::string>& allowed, bool required) {
    auto s = string(key, required);
    if (!s) return std::nullopt;
    if (std::find(allowed.begin(), allowed.end(), *s) != allowed.end()) return s;
    m_diags->error(where(key), key_path(key), fmt::format("\"{}\" is not a valid choice; {}", *s, known_names_hint(*s, allowed)));
    return std::nullopt;
}

std::optional<std::int64_t> TableReader::integer(std::string_view key, bool required, const Bounds& bounds) {
    const toml::node* n = node(key);
    if (!n) {
        if (required) m_diags->error(where(), key_path(key), "missing; expected an integer");
        return std::nullopt;
    }
    if (!n->is_integer()) {
        m_diags->error(n->source(), key_path(key), fmt::format("got {}; expected an integer", show(*n)));
        return std::nullopt;
    }
    const auto v = *n->value<std::int64_t>();
    if ((bounds.min && (bounds.min_exclusive ? v <= *bounds.min : v < *bounds.min)) || (bounds.max && v > *bounds.max)) {
        m_diags->error(n->source(), key_path(key), fmt::format("{} is out of range; expected {}", v, bounds.expected));
        return std::nullopt;
    }
    return v;
}

std::optional<bool> TableReader::boolean(std::string_view key, bool required) {
    const toml::node* n = node(key);
    if (!n) {
        if (required) m_diags->error(where(), key_path(key), "missing; expected true or false");
        return std::nullopt;
    }
    if (auto b = n->value<bool>(); b && n->is_boolean()) return b;
    m_diags->error(n->source(), key_path(key), fmt::format("got {}; expected true or false", show(*n)));
    return std::nullopt;
}

std::optional<Vec3> TableReader::vec3(std::string_view key, Dimension dim, bool required) {
    const toml::node* n = node(key);
    if (!n) {
        if (required) m_diags->error(where(), key_path(key), fmt::format("missing; expected [x, y, z], each {}", describe(dim)));
        return std::nullopt;
    }
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) {
        m_diags->error(n->source(), key_path(key),
                       fmt::format("got {}; expected an array [x, y, z]", a ? fmt::format("an array of {}", a->size()) : type_name(*n)));
        return std::nullopt;
    }
    Vec3 out;
    for (int k = 0; k < 3; ++k) {
        auto v = number_of(*a->get(static_cast<std::size_t>(k)), fmt::format("{}[{}]", key, k), dim, {});
        if (!v) return std::nullopt;
        out[k] = *v;
    }
    return out;
}

std::optional<std::vector<std::string>> TableReader::strings(std::string_view key, bool required) {
    const toml::node* n = node(key);
    if (!n) {
        if (required) m_diags->error(where(), key_path(key), "missing; expected an array of strings");
        return std::nullopt;
    }
    const toml::array* a = n->as_array();
    if (!a) {
        m_diags->error(n->source(), key_path(key), fmt::format("got {}; expected an array of strings", type_name(*n)));
        return std::nullopt;
    }
    std::vector<std::string> out;
    for (const auto& e : *a) {
        auto s = e.value<std::string>();
        if (!s || !e.is_string()) {
            m_diags->error(e.source(), key_path(key), fmt::format("got {}; expected a string", show(e)));
            return std::nullopt;
        }
        out.push_back(*s);
    }
    return out;
}

std::optional<TableReader> TableReader::table(std::string_view key, bool required) {
    const toml::node* n = node(key);
    if (!n) {
        if (required) m_diags->error(where(), key_path(key), "missing; expected a table like { kind = \"...\", ... }");
        return std::nullopt;
    }
    if (const toml::table* t = n->as_table()) return TableReader(*t, key_path(key), *m_diags);
    m_diags->error(n->source(), key_path(key), fmt::format("got {}; expected a table like {{ kind = \"...\" }}", type_name(*n)));
    return std::nullopt;
}

void TableReader::check_unknown(const std::vector<std::string>& known_extra) {
    std::vector<std::string> known(m_used.begin(), m_used.end());
    if (m_keys) {  // the hint names every key the table may have, not only those read
        known.clear();
        for (const Key& k : *m_keys) known.push_back(k.name);
    }
    known.insert(known.end(), known_extra.begin(), known_extra.end());
    for (auto&& [k, v] : *m_table) {
        const std::string key(k.str());
        if (m_used.count(key)) continue;
        const bool declared_elsewhere = m_keys && std::any_of(m_keys->begin(), m_keys->end(), [&](const Key& d) { return d.name == key; });
        if (declared_elsewhere) {  // a key of the table that this table's kind or law does not take
            const std::vector<std::string> used(m_used.begin(), m_used.end());
            m_diags->error(
                k.source(), key_path(key),
                fmt::format("does not apply here (another kind or law of this table takes it); the keys that apply here: {}", fmt::join(used, ", ")));
        } else {
            m_diags->error(k.source(), key_path(key), fmt::format("unknown key; {}", known_names_hint(key, known)));
        }
    }
}

}  // namespace talus
