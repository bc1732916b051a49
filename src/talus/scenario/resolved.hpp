#pragma once
// The scenario as run: defaults filled in and derived values (chosen dt, damping ratios from
// restitution, skin, threads) written out, so a user can see exactly what was simulated.
#include <string>

#include "talus/scenario/build.hpp"

namespace talus::scenario {
std::string resolved_scenario_toml(const Scenario& sc, const BuiltSimulation& built);
}  // namespace talus::scenario
