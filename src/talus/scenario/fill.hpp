#pragma once
// Filling a region with particles: a regular lattice, a random packing at a target porosity,
// or the fill-and-remove deposit of the Xinmo study (rain under gravity, settle, cut).
#include <cstdint>
#include <vector>

#include "talus/dem/linear_contact.hpp"
#include "talus/scenario/region.hpp"

namespace talus::scenario {

struct Sphere {
    Vec3 position;
    Real radius;
};

struct FillResult {
    std::vector<Sphere> spheres;
    Real max_overlap = 0;     // largest overlap / smaller radius left between particles
    Real settle_time = 0;     // deposit: simulated settling time [s]
    bool settled = true;      // deposit: reached rest_speed before max_time
    std::size_t removed = 0;  // deposit: particles cut away (outside or above the top); random: jammed ones dropped
};

/// About how many particles the fill will make in the region, computed without making them
/// (the region's volume over the space a particle takes in the packing), so that a scene too
/// large for the machine is refused before it is allocated.
Real estimated_particle_count(const FillSpec& f, const Region& region);

/// Lattice sites where the region holds a particle, x fastest, then y, then z.
FillResult fill_lattice(const FillSpec& f, const Region& region, std::uint64_t seed);

/// Random packing at the target porosity: as many particles (radii uniform in the range) as
/// make the solid volume (1 - porosity) x the region's volume (or `count`), placed at random
/// and pushed apart until no overlap exceeds 0.1 % of a radius; where that jams (bodies only a
/// few particles thick), the smaller particle of each pair still overlapping by over 1 % is
/// dropped and counted.
FillResult fill_random(const FillSpec& f, const Region& region, std::uint64_t seed);

/// Fill-and-remove: particles rain into a column over the region, settle under gravity with
/// local damping on the region's floor inside its bounding walls, and those whose centres end
/// outside the region (or above its top) are removed.
FillResult fill_deposit(const FillSpec& f, const Region& region, std::uint64_t seed, Real density, const dem::LinearContact::Params& contact,
                        const Vec3& gravity, int threads);

/// Porosity measured by sampling: 1 - the fraction of random points inside the region that
/// lie inside a particle (overlaps count once; parts outside the region do not count).
Real sampled_porosity(const Region& region, const std::vector<Sphere>& spheres, std::uint64_t seed, int samples = 200000);

}  // namespace talus::scenario
