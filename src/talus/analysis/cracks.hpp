#pragma once
// Crack traces from bond breaks. Each broken bond is a crack event at its section's centre
// (dem::BondBreak); events closer than a link distance belong to one cluster, and a cluster
// counts as a crack once its trace (the diagonal of its events' bounding box) reaches a minimum
// length. Clusters are grown in the order the bonds broke, so each crack knows when it first
// reached that length: the first crack of a slope is the one that got there first.
#include "talus/core/json.hpp"
#include <cstddef>
#include <string>
#include <filesystem>
#include <vector>

#include "talus/core/vec3.hpp"
#include "talus/dem/solver.hpp"

namespace talus::analysis {

struct CrackOptions {
    Real link_distance = 0;  // [m] > 0: two breaks closer than this are one crack (about 2 particle diameters)
    Real min_length = 0;     // [m] a cluster is a crack once its trace is this long
    bool tension = true;     // which breaks count
    bool shear = false;
    Real after = -1;  // only breaks at or after this time [s] (e.g. leave out a preparation stage)
};

struct Crack {
    Real formed_at = 0;      // when its trace first reached min_length [s]
    Real started_at = 0;     // its first break [s]
    std::size_t breaks = 0;  // bond breaks in it, by the end
    Vec3 centroid;           // of its breaks [m]
    Vec3 direction;          // unit: the principal direction of its breaks, pointing up
    Real dip_deg = 0;        // of that direction, from the horizontal
    Vec3 end_a, end_b;       // the outermost breaks along that direction [m]
    Real length = 0;         // the diagonal of its breaks' bounding box, by the end [m]
};

struct CrackReport {
    std::vector<Crack> cracks;  // in the order they formed
    std::size_t events = 0;     // breaks of the counted modes
    std::size_t isolated = 0;   // clusters that never reached min_length (microcracks)
};

/// Throws std::invalid_argument for a link distance or minimum length that is not > 0.
CrackReport find_cracks(const std::vector<dem::BondBreak>& breaks, const CrackOptions& options);

/// `talus cracks --json`: the counts, the options used and every crack.
Json to_json(const CrackReport& report, const CrackOptions& options);

}  // namespace talus::analysis

namespace talus::analysis {

/// The bond_breaks.csv a run writes (time,x,y,z,mode,id_i,id_j); throws InputError naming the
/// file and line for a malformed one.
std::vector<dem::BondBreak> read_bond_breaks(const std::string& file);

/// The mean particle radius of a run (its final_particles.csv), for lengths that scale with the
/// particles; throws InputError naming the file when it is missing, empty or malformed.
double mean_radius_of_run(const std::filesystem::path& dir);

}  // namespace talus::analysis
