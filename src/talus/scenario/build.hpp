#pragma once
// From a validated scenario to a runnable DEM solver: contact classes, pair table, fills, walls.
#include <optional>
#include <string>
#include <vector>

#include "talus/dem/solver.hpp"
#include "talus/run/scene.hpp"
#include "talus/scenario/scenario.hpp"
#include "talus/terrain/raster.hpp"

namespace talus::scenario {

using run::BodyReport;
using run::MonitorTarget;
using run::OutputIntervals;

/// A scenario built for the DEM engine: the scene, the solver, and the scenario's own values
/// that stages and strength reduction scale.
struct BuiltSimulation {
    run::Scene scene;
    dem::Solver solver;
    bool installed = false;  // bonds and anchors made (at build, or by the stage that installs them)
    // The scenario's own values, which stages and strength reduction scale.
    std::vector<int> class_group;  // contact class -> group index
    std::vector<dem::LinearContact::Params> base_contact_table;
    std::vector<dem::ParallelBond::Params> base_bond_params;  // [[bond]]s, then each (bond, joint set) pair
    std::size_t own_bond_params = 0;                          // how many are the [[bond]]s' own
    std::vector<Real> base_anchor_capacity;                   // per anchor, in install order
    std::vector<std::int32_t> base_friction_model_of_pair;    // per class pair: [[friction_law]] index or -1
    std::vector<Real> base_local_damping;                     // per contact class: its material's
};

/// The contact of two materials: stiffness in series (seed 000 Eq. 1), the smaller friction
/// and rolling friction, the mean damping ratios.
/// The contact of two materials of the same contact model: its constants mixed by the model's
/// rule, friction the smaller, damping the mean.
dem::ContactParams mixed_contact(const MaterialSpec& a, const MaterialSpec& b);

/// Per class pair: the index of its [[friction_law]], or -1 (constant friction), from the
/// [[contact]] tables and then a stage's `contacts` (later tables win). Throws InputError when
/// a group would carry two particle-mode laws.
std::vector<std::int32_t> friction_models_of_pairs(const BuiltSimulation& built, const Scenario& sc, const std::vector<StrengthScaling::Pair>& stage);

/// Bytes a particle takes in a run, for refusing a scene that would not fit in memory before it
/// is filled: the collapse benchmark measured 2.5 kB a particle (bench/RESULTS.md, d3b5237, one
/// thread); the margin covers the fills' temporaries and a second thread's buffers.
inline constexpr double bytes_per_particle = 3000;

/// Builds the solver and checks everything that needs the built model (monitor targets, finite
/// masses and time step, the scene's size against memory); every error is located in the
/// scenario like the parser's. threads: 0 = all cores.
BuiltSimulation build_simulation(const Scenario& sc, int threads);

/// Makes the [[bond]]s and [[anchor]]s on the particles' current positions: at build, or at the
/// start of the stage that installs them (after settling).
void install_bonds_and_anchors(BuiltSimulation& built, const Scenario& sc, bool warn_if_none = true);

/// Sets the strengths in force to the scenario's values scaled as asked (see StrengthScaling).
/// Broken bonds and anchors stay broken.
void apply_strengths(BuiltSimulation& built, const StrengthScaling& scaling);

/// A stage's `local_damping` and `fix_rotation`: in force for the stage, the materials' own
/// damping and free rotation where it says nothing.
void apply_stage_motion(BuiltSimulation& built, const StageSpec& stage);

/// Threads to use: the CLI value if > 0, else the scenario's, else all cores.
int resolve_threads(int cli_threads, int scenario_threads);

}  // namespace talus::scenario
