#pragma once
// From a validated scenario to a runnable DEM solver: contact classes, pair table, fills, walls.
#include <string>
#include <vector>

#include "talus/dem/solver.hpp"
#include "talus/scenario/scenario.hpp"

namespace talus::scenario {

struct BodyReport {
    std::string name;
    std::size_t particles = 0;
    Real region_volume = 0;    // [m3]
    Real particle_volume = 0;  // solid volume of the particles [m3] (2D: area x unit thickness)
    Real porosity = 0;         // 1 - particle_volume / region_volume
};

struct BuiltSimulation {
    dem::Solver solver;
    std::vector<std::string> group_names;     // index = particles.group
    std::vector<std::string> material_names;  // index = particles.material
    std::vector<BodyReport> bodies;
    Real critical_dt = 0;
    bool dt_auto = true;
};

/// Builds the solver. threads: 0 = all cores. Throws InputError (e.g. dt above the critical step).
BuiltSimulation build_simulation(const Scenario& sc, int threads);

/// Threads to use: the CLI value if > 0, else the scenario's, else all cores.
int resolve_threads(int cli_threads, int scenario_threads);

}  // namespace talus::scenario
