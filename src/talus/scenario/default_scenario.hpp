#pragma once
namespace talus::scenario {
/// The scenario built into the binary, run by `talus run` without a file: a granular slope
/// collapse (a column of rock spheres released by a gate onto a floor) that ends in < 1 min.
const char* embedded_scenario_text();
}  // namespace talus::scenario
