#include "talus/io/json.hpp"

#include <cmath>
#include <fmt/format.h>

namespace talus::io {

std::string json_escape(std::string_view s) {
    std::string out = "\"";
    for (char c : s) {
        switch (c) {
            case '"': out += "\\\""; break;
            case '\\': out += "\\\\"; break;
            case '\n': out += "\\n"; break;
            case '\t': out += "\\t"; break;
            default:
                if (static_cast<unsigned char>(c) < 0x20) out += fmt::format("\\u{:04x}", c);
                else out += c;
        }
    }
    return out + "\"";
}

std::string json_number(double v) {
    if (!std::isfinite(v)) return "null";
    return fmt::format("{:.17g}", v);
}

JsonObject& JsonObject::add(std::string_view key, double value) { m_items.emplace_back(key, json_number(value)); return *this; }
JsonObject& JsonObject::add(std::string_view key, long long value) { m_items.emplace_back(key, fmt::format("{}", value)); return *this; }
JsonObject& JsonObject::add(std::string_view key, bool value) { m_items.emplace_back(key, value ? "true" : "false"); return *this; }
JsonObject& JsonObject::add(std::string_view key, std::string_view value) { m_items.emplace_back(key, json_escape(value)); return *this; }
JsonObject& JsonObject::add(std::string_view key, const JsonObject& value) { m_items.emplace_back(key, value.str(1)); return *this; }
JsonObject& JsonObject::add(std::string_view key, const std::vector<JsonObject>& values) {
    std::string s = "[";
    for (std::size_t i = 0; i < values.size(); ++i) s += (i ? ", " : "") + values[i].str(1);
    m_items.emplace_back(key, s + "]");
    return *this;
}
JsonObject& JsonObject::add(std::string_view key, const std::vector<double>& values) {
    std::string s = "[";
    for (std::size_t i = 0; i < values.size(); ++i) s += (i ? ", " : "") + json_number(values[i]);
    m_items.emplace_back(key, s + "]");
    return *this;
}

std::string JsonObject::str(int indent) const {
    if (indent > 0) {
        std::string s = "{";
        for (std::size_t i = 0; i < m_items.size(); ++i) s += (i ? ", " : "") + json_escape(m_items[i].first) + ": " + m_items[i].second;
        return s + "}";
    }
    std::string s = "{\n";
    for (std::size_t i = 0; i < m_items.size(); ++i)
        s += "  " + json_escape(m_items[i].first) + ": " + m_items[i].second + (i + 1 < m_items.size() ? ",\n" : "\n");
    return s + "}\n";
}

}  // namespace talus::io
