#pragma once
// JSON for summaries and --json outputs: nlohmann's, with keys in the order they are added (a
// summary reads top-down). Non-finite numbers are written as null.
#include <nlohmann/json.hpp>

namespace talus {

using Json = nlohmann::ordered_json;

}  // namespace talus
