#pragma once
// A small JSON writer for run summaries (objects of numbers, strings, arrays and objects).
#include <string>
#include <string_view>
#include <vector>

namespace talus::io {

class JsonObject {
public:
    JsonObject& add(std::string_view key, double value);
    JsonObject& add(std::string_view key, long long value);
    JsonObject& add(std::string_view key, int value) { return add(key, static_cast<long long>(value)); }
    JsonObject& add(std::string_view key, std::size_t value) { return add(key, static_cast<long long>(value)); }
    JsonObject& add(std::string_view key, bool value);
    JsonObject& add(std::string_view key, std::string_view value);
    JsonObject& add(std::string_view key, const char* value) { return add(key, std::string_view(value)); }
    JsonObject& add(std::string_view key, const JsonObject& value);
    JsonObject& add(std::string_view key, const std::vector<JsonObject>& values);
    JsonObject& add(std::string_view key, const std::vector<double>& values);
    std::string str(int indent = 0) const;

private:
    std::vector<std::pair<std::string, std::string>> m_items;  // key, rendered value (JSON)
    std::vector<const JsonObject*> m_nested;
};

std::string json_escape(std::string_view s);
std::string json_number(double v);

}  // namespace talus::io
