#pragma once
// Checks and derived values of the build (scene_checks.cpp), for build_simulation.
#include <vector>

#include "talus/run/engine.hpp"
#include "talus/scenario/build.hpp"
#include "talus/scenario/region.hpp"

namespace talus::scenario {

/// Refuses, before anything is filled, a scene larger than simulation.max_particles or than the
/// memory available, naming (at its size key) the body that asks for the most.
void check_scene_size(const Scenario& sc, const std::vector<Region>& regions);

/// The output intervals in force for the time step `dt` (shorter ones raised to it, with a warning).
OutputIntervals output_intervals(const Scenario& sc, Real dt);

/// Each [[monitor]]'s particle or group, checked against the built model (located errors):
/// the scene's groups and intervals, the particles as built, the time step.
std::vector<MonitorTarget> monitor_targets(const Scenario& sc, const run::Scene& scene, const run::ParticleView& p, Real dt);

}  // namespace talus::scenario
