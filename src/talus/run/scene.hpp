#pragma once
// What a built scenario is, whatever engine runs it: groups, the bodies as filled, the terrain
// grid, the monitors' targets and the output intervals. Each engine's builder fills one; the
// run loop and the observers read it.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "talus/core/vec3.hpp"
#include "talus/terrain/raster.hpp"

namespace talus::run {

struct BodyReport {
    std::string name, fill;
    std::size_t particles = 0;
    Real region_volume = 0;               // from the geometry or rasters [m3] (2D: area x unit thickness)
    Real particle_volume = 0;             // solid volume of the particles [m3]
    Real porosity = 0;                    // measured by sampling points of the region
    std::optional<Real> porosity_target;  // random fills
    Real volume_from_particles = 0;       // particle_volume / (1 - porosity) [m3]
    Real max_overlap = 0;                 // largest overlap / smaller radius left by the fill
    std::size_t removed = 0;              // deposit: particles cut away; random: jammed particles dropped
    Real settle_time = 0;                 // deposit fills: settling time [s]
    bool settled = true;                  // deposit fills: came to rest before fill.max_time
    // cut_by: the rigid blocks the joint sets cut the body into, each its particles as one clump.
    std::size_t blocks = 0, block_spheres_min = 0, block_spheres_max = 0;
};

/// What a [[monitor]] follows: one particle (by id) or the mean of a group.
struct MonitorTarget {
    std::int64_t id = -1;  // a particle target
    int group = -1;        // a group target (index into group_names)
    Real every = 0;        // [s], as the output intervals
};

/// The output intervals in force [s]: the scenario's, or their defaults, and never below the
/// time step (a shorter one is raised to it, with a warning: an interval lost in the time's
/// rounding stopped the run before its first step).
struct OutputIntervals {
    Real frame = 0, history = 0, checkpoint = 0;  // checkpoint 0: none
    Real forces = 0;                              // forces.csv
};

struct Scene {
    std::vector<std::string> group_names;     // index = ParticleView::group
    std::vector<std::string> material_names;  // index = the "material" field
    std::vector<BodyReport> bodies;
    std::vector<MonitorTarget> monitors;  // per [[monitor]], resolved and checked at build
    OutputIntervals intervals;
    std::optional<terrain::Raster> terrain;  // the terrain grid as used (resampled), for deposit maps
    Real critical_dt = 0;                    // the engine's stability bound on the step [s]
    Vec3 gravity;                            // [m/s2]
    bool dt_auto = true;
    std::string dt_rule;  // how the engine chose dt, for the log ("auto, safety 0.2", "given", "cfl 0.2")
};

}  // namespace talus::run
