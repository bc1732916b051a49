#include "talus/calibrate/grid.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <set>
#include <sstream>

#include "talus/core/error.hpp"
#include "talus/core/units.hpp"
#include "talus/scenario/scenario.hpp"

namespace fs = std::filesystem;

namespace talus::calibrate {

namespace {

constexpr std::size_t max_points = 100000;

int line_of(const toml::node* n) { return n ? static_cast<int>(n->source().begin.line) : 0; }
int column_of(const toml::node* n) { return n ? static_cast<int>(n->source().begin.column) : 0; }

Diagnostic at(const fs::path& file, const toml::node* n, const std::string& key, const std::string& message) {
    return Diagnostic{file.string(), line_of(n), column_of(n), key, message};
}

/// A quantity given as a number (SI) or a string with a unit of this dimension.
std::optional<double> quantity(const toml::node& n, Dimension dim, std::string& error) {
    if (auto v = n.value<double>()) return *v;
    if (auto s = n.value<std::string>()) {
        const auto q = parse_quantity(*s, dim);
        if (q.value) return *q.value;
        error = q.error;
        return std::nullopt;
    }
    error = fmt::format("expected {}", describe(dim));
    return std::nullopt;
}

std::string shown_value(const toml::node& n) {
    if (auto s = n.value<std::string>()) return *s;
    if (auto b = n.value<bool>()) return *b ? "true" : "false";
    if (auto i = n.value<std::int64_t>()) return fmt::format("{}", *i);
    if (auto d = n.value<double>()) return fmt::format("{:.10g}", *d);
    return "?";
}

/// A value's number for plotting: the number itself, or the number a "26 MPa" string begins with.
std::optional<double> leading_number(const toml::node& n) {
    if (auto d = n.value<double>()) return *d;
    if (auto s = n.value<std::string>()) {
        char* end = nullptr;
        const double v = std::strtod(s->c_str(), &end);
        if (end != s->c_str()) return v;
    }
    return std::nullopt;
}

void check_keys(const toml::table& t, const fs::path& file, const std::string& where, const std::vector<std::string>& known, std::vector<Diagnostic>& errors) {
    for (const auto& [k, v] : t) {
        const std::string name(k.str());
        if (std::find(known.begin(), known.end(), name) == known.end())
            errors.push_back(at(file, &v, fmt::format("{}.{}", where, name), fmt::format("unknown key; expected one of {}", fmt::join(known, ", "))));
    }
}

}  // namespace

const std::vector<std::string>& analyze_metrics() {
    static const std::vector<std::string> names{"runout",         "front_travel",     "max_horizontal_travel", "deposit_length", "deposit_width",
                                                "runup",          "apparent_friction", "equivalent_friction"};
    return names;
}

bool is_deposit_metric(const std::string& m) { return m == "eta" || m == "rmse" || m == "nse"; }
bool is_force_metric(const std::string& m) { return m.size() == 4 && (m.rfind("cc_", 0) == 0 || m.rfind("nr_", 0) == 0) && std::string("xyz").find(m[3]) != std::string::npos; }

std::size_t Grid::points() const {
    std::size_t n = 1;
    for (const auto& p : parameters) n *= p.values.size();
    return n;
}

std::vector<std::size_t> Grid::indices(std::size_t k) const {
    std::vector<std::size_t> idx(parameters.size());
    for (std::size_t q = parameters.size(); q-- > 0;) {
        idx[q] = k % parameters[q].values.size();
        k /= parameters[q].values.size();
    }
    return idx;
}

Grid read_grid(const fs::path& file) {
    toml::table root;
    try {
        root = toml::parse_file(file.string());
    } catch (const toml::parse_error& e) {
        throw InputError(Diagnostic{file.string(), static_cast<int>(e.source().begin.line), static_cast<int>(e.source().begin.column), "",
                                    std::string(e.description())});
    } catch (const std::exception&) {
        throw InputError(Diagnostic{file.string(), 0, 0, "", "cannot be read; expected a calibration grid (TOML)"});
    }
    Grid g;
    g.file = file;
    std::vector<Diagnostic> errors;
    check_keys(root, file, "grid", {"parameter", "objective"}, errors);
    const toml::array* params = root["parameter"].as_array();
    if (!params || params->empty()) errors.push_back(at(file, nullptr, "parameter", "no [[parameter]]; expected at least one key to vary"));
    std::set<std::string> seen;
    for (std::size_t i = 0; params && i < params->size(); ++i) {
        const std::string where = fmt::format("parameter[{}]", i);
        const toml::table* t = (*params)[i].as_table();
        if (!t) {
            errors.push_back(at(file, &(*params)[i], where, "expected a table"));
            continue;
        }
        check_keys(*t, file, where, {"key", "name", "values", "range"}, errors);
        Parameter p;
        p.line = line_of(t);
        if (auto k = (*t)["key"].value<std::string>()) {
            p.keys = {*k};
        } else if (const toml::array* ks = (*t)["key"].as_array()) {
            for (const auto& each : *ks)  // keys that take the same value (a friction in two tables)
                if (auto name = each.value<std::string>()) p.keys.push_back(*name);
            if (p.keys.size() != ks->size() || p.keys.empty()) {
                errors.push_back(at(file, ks, where + ".key", "expected a key, or a list of keys that take the same value"));
                p.keys.clear();
            }
        } else {
            errors.push_back(at(file, t, where + ".key", "missing; expected the scenario key to vary, e.g. \"material.rock.friction\""));
        }
        p.key = (*t)["name"].value<std::string>().value_or(fmt::format("{}", fmt::join(p.keys, "+")));
        for (const std::string& k : p.keys)
            if (!seen.insert(k).second) errors.push_back(at(file, (*t)["key"].node(), where + ".key", fmt::format("\"{}\" is varied twice", k)));
        const toml::array* values = (*t)["values"].as_array();
        const toml::array* range = (*t)["range"].as_array();
        if (values || range) p.line = line_of(values ? static_cast<const toml::node*>(values) : range);
        if (!!values == !!range) {
            errors.push_back(at(file, t, where, "expected one of `values = [...]` or `range = [start, stop, step]`"));
            continue;
        }
        if (values) {
            if (values->empty()) errors.push_back(at(file, values, where + ".values", "is empty; expected at least one value"));
            for (const auto& v : *values) {
                if (v.is_table() || v.is_array()) {
                    errors.push_back(at(file, &v, where + ".values", "expected numbers, strings or booleans"));
                    continue;
                }
                p.values.push_back(v);
            }
        } else {
            double r[3] = {0, 0, 0};
            bool numbers = range->size() == 3;
            for (std::size_t q = 0; numbers && q < 3; ++q) {
                const auto v = (*range)[q].value<double>();
                numbers = v.has_value();
                if (v) r[q] = *v;
            }
            if (!numbers) {
                errors.push_back(at(file, range, where + ".range", "expected [start, stop, step], three numbers (SI units)"));
                continue;
            }
            const double start = r[0], stop = r[1], step = r[2];
            if (!(step > 0) || stop < start) {
                errors.push_back(at(file, range, where + ".range", fmt::format("[{}, {}, {}] is empty; expected start <= stop and step > 0", start, stop, step)));
                continue;
            }
            const double count = std::floor((stop - start) / step * (1 + 1e-12) + 1e-12) + 1;
            if (count > static_cast<double>(max_points)) {
                errors.push_back(at(file, range, where + ".range", fmt::format("has {:.0f} values; expected at most {}", count, max_points)));
                continue;
            }
            for (long k = 0; k < static_cast<long>(count); ++k) p.values.push_back(start + static_cast<double>(k) * step);
        }
        bool numeric = true;
        for (const auto& v : p.values) {
            p.shown.push_back(shown_value(v));
            const auto x = leading_number(v);
            numeric = numeric && x.has_value();
            if (x) p.numeric.push_back(*x);
        }
        if (!numeric) p.numeric.clear();
        g.parameters.push_back(std::move(p));
    }
    if (const toml::array* objs = root["objective"].as_array()) {
        for (std::size_t i = 0; i < objs->size(); ++i) {
            const std::string where = fmt::format("objective[{}]", i);
            const toml::table* t = (*objs)[i].as_table();
            if (!t) {
                errors.push_back(at(file, &(*objs)[i], where, "expected a table"));
                continue;
            }
            check_keys(*t, file, where, {"metric", "observed", "target", "weight", "band", "min_thickness"}, errors);
            Objective o;
            o.line = line_of(t);
            const auto metric = (*t)["metric"].value<std::string>();
            const auto& known = analyze_metrics();
            const bool analyzed = metric && std::find(known.begin(), known.end(), *metric) != known.end();
            if (!metric || !(analyzed || is_deposit_metric(*metric) || is_force_metric(*metric))) {
                errors.push_back(at(file, metric ? (*t)["metric"].node() : t, where + ".metric",
                                    fmt::format("{}; expected eta, rmse, nse (deposit), cc_x, cc_y, cc_z, nr_x, nr_y, nr_z (force) or {}",
                                                metric ? fmt::format("\"{}\" is not a metric", *metric) : std::string("missing"), fmt::join(known, ", "))));
                continue;
            }
            o.metric = *metric;
            if (auto w = (*t)["weight"].value<double>()) {
                o.weight = *w;
                if (!(o.weight >= 0)) errors.push_back(at(file, (*t)["weight"].node(), where + ".weight", "expected a weight >= 0"));
            }
            const toml::node* observed = (*t)["observed"].node();
            if (analyzed) {
                if (observed) errors.push_back(at(file, observed, where + ".observed", fmt::format("{} is a figure of the run; give its observed value as `target`", o.metric)));
                const toml::node* target = (*t)["target"].node();
                std::string why;
                const Dimension dim = o.metric.find("friction") != std::string::npos ? Dimension::dimensionless : Dimension::length;
                if (!target)
                    errors.push_back(at(file, t, where + ".target", fmt::format("missing; expected the observed {} to score against", o.metric)));
                else if (!(o.target = quantity(*target, dim, why)))
                    errors.push_back(at(file, target, where + ".target", why));
                else if (*o.target == 0)
                    errors.push_back(at(file, target, where + ".target", "is 0; expected a non-zero observed value (the loss is relative to it)"));
            } else {
                if (auto s = (*t)["observed"].value<std::string>()) {
                    o.observed = fs::path(*s).is_absolute() ? fs::path(*s) : file.parent_path() / *s;
                    if (!fs::exists(o.observed))
                        errors.push_back(at(file, observed, where + ".observed", fmt::format("\"{}\" does not exist (looked for {})", *s, o.observed.string())));
                } else {
                    errors.push_back(at(file, observed ? observed : t, where + ".observed",
                                        fmt::format("missing; expected the observed {} file", is_deposit_metric(o.metric) ? "thickness raster" : "force history (time,fx,fy,fz)")));
                }
                if ((*t)["target"]) errors.push_back(at(file, (*t)["target"].node(), where + ".target", "only analyze figures take a target"));
            }
            if (const toml::node* band = (*t)["band"].node()) {
                const toml::array* b = band->as_array();
                double lo = 0, hi = 0;
                if (b && b->size() == 2) {
                    lo = (*b)[0].value<double>().value_or(0);
                    hi = (*b)[1].value<double>().value_or(0);
                }
                if (!is_force_metric(o.metric))
                    errors.push_back(at(file, band, where + ".band", "only force metrics take a band"));
                else if (!(lo > 0) || !(hi > lo))
                    errors.push_back(at(file, band, where + ".band", "expected [TMIN, TMAX], periods in s with 0 < TMIN < TMAX"));
                else
                    o.band = std::array<double, 2>{lo, hi};
            }
            if (const toml::node* m = (*t)["min_thickness"].node()) {
                std::string why;
                const auto v = quantity(*m, Dimension::length, why);
                if (!is_deposit_metric(o.metric))
                    errors.push_back(at(file, m, where + ".min_thickness", "only deposit metrics take a min_thickness"));
                else if (!v || *v < 0)
                    errors.push_back(at(file, m, where + ".min_thickness", v ? "expected a thickness >= 0" : why));
                else
                    o.min_thickness = *v;
            }
            g.objectives.push_back(std::move(o));
        }
    }
    if (errors.empty() && g.points() > max_points)
        errors.push_back(at(file, nullptr, "parameter", fmt::format("the grid has {} points; expected at most {}", g.points(), max_points)));
    if (!errors.empty()) throw InputError(errors);
    return g;
}

std::string set_key(toml::table& root, const std::string& key, const toml::node& value) {
    std::vector<std::string> parts;
    std::stringstream ss(key);
    for (std::string part; std::getline(ss, part, '.');) parts.push_back(part);
    if (parts.empty() || std::any_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty(); }))
        return "is not a dotted key; expected e.g. \"material.rock.friction\"";
    toml::table* table = &root;
    std::string path;
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
        std::string name = parts[i];
        std::optional<std::size_t> index;
        if (const auto open = name.find('['); open != std::string::npos && name.back() == ']') {
            index = std::strtoul(name.c_str() + open + 1, nullptr, 10);
            name = name.substr(0, open);
        }
        path += (path.empty() ? "" : ".") + name;
        toml::node* child = table->get(name);
        if (!child) {
            if (index) return fmt::format("\"{}\" is not in the scenario, so it has no entry [{}]", path, *index);
            table = table->insert_or_assign(name, toml::table{}).first->second.as_table();  // a table the scenario left to its defaults
            continue;
        }
        if (toml::array* array = child->as_array()) {
            toml::table* entry = nullptr;
            if (index) {
                if (*index < array->size()) entry = (*array)[*index].as_table();
                if (!entry) return fmt::format("\"{}\" has {} entries; there is no [{}]", path, array->size(), *index);
            } else {
                if (i + 2 >= parts.size()) return fmt::format("\"{}\" is a list of tables: name the entry, e.g. \"{}.NAME.{}\"", path, name, parts.back());
                const std::string& wanted = parts[++i];
                std::vector<std::string> names;
                for (auto& e : *array)
                    if (toml::table* t = e.as_table()) {
                        const auto n = (*t)["name"].value<std::string>();
                        if (n && *n == wanted) entry = t;
                        if (n) names.push_back(*n);
                    }
                if (!entry)
                    return fmt::format("no [[{}]] is named \"{}\"; the scenario's: {}", path, wanted, names.empty() ? std::string("none has a name") : fmt::format("{}", fmt::join(names, ", ")));
                path += "." + wanted;
            }
            table = entry;
        } else if (toml::table* t = child->as_table()) {
            table = t;
        } else {
            return fmt::format("\"{}\" is a value, not a table: it has no key \"{}\"", path, parts[i + 1]);
        }
    }
    if (const toml::node* old = table->get(parts.back()); old && (old->is_table() || old->is_array()))
        return fmt::format("\"{}\" is a {}, not a value: name a key inside it", key, old->is_table() ? "table" : "list");
    value.visit([&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (!std::is_same_v<T, toml::table> && !std::is_same_v<T, toml::array>) table->insert_or_assign(parts.back(), v);
    });
    return "";
}

std::string point_scenario(const std::string& scenario_text, const Grid& grid, std::size_t k) {
    toml::table root = toml::parse(scenario_text);
    const auto idx = grid.indices(k);
    for (std::size_t q = 0; q < grid.parameters.size(); ++q) {
        const Parameter& p = grid.parameters[q];
        for (const std::string& key : p.keys) {
            const std::string why = set_key(root, key, p.values[idx[q]]);
            if (!why.empty()) throw InputError(Diagnostic{grid.file.string(), p.line, 0, fmt::format("parameter[{}].key", q), fmt::format("\"{}\": {}", key, why)});
        }
    }
    std::ostringstream out;
    out << root << "\n";
    return out.str();
}

}  // namespace talus::calibrate
