#pragma once
// What a finished run did (docs/analysis.md, "talus analyze"): runout, deposit extent, run-up,
// the apparent and equivalent friction of seed 003's Table 2, entrainment, mass in zones, and
// each group's kinematics. Written against a run directory's engine-neutral files
// (final_particles.csv, kinematics.csv, summary.json), never against an engine.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "talus/core/json.hpp"
#include "talus/core/vec3.hpp"
#include "talus/terrain/polygon.hpp"

namespace talus::analysis {

/// A particle of final_particles.csv.
struct ParticleRecord {
    std::int64_t id = 0;
    Vec3 position, initial_position, velocity;
    double radius = 0, mass = 0;
    std::string group;
    bool fixed = false;
};

/// A row of kinematics.csv: one group at one time.
struct KinematicsRow {
    double time = 0;
    std::string group;
    double particles = 0, mean_speed = 0, max_speed = 0;
    Vec3 centre;  // of mass
    double mean_displacement = 0, max_displacement = 0;
};

/// A run directory as analyze reads it.
struct RunRecord {
    std::filesystem::path dir;
    std::vector<ParticleRecord> particles;
    bool masses = true;  // final_particles.csv had masses (an older run's: taken as proportional to r^3)
    std::vector<KinematicsRow> kinematics;  // empty when the run wrote no kinematics.csv
    int dimension = 3;
    double simulated_time = 0;
    std::string stopped_by;
};

/// Reads dir's final_particles.csv (required), kinematics.csv and summary.json; throws
/// InputError naming the file and line of anything malformed.
RunRecord read_run(const std::filesystem::path& dir);

struct RunoutOptions {
    std::vector<std::string> groups;  // the moving mass; empty: every free particle not in `bed`
    std::vector<std::string> bed;     // groups of erodible bed: entrained where they moved
    std::optional<double> min_travel;  // moved = displaced farther [m]; default 2 mean radii
    double stop_fraction = 0.05;       // stop time: mean speed below this x its peak, for good
    std::vector<terrain::NamedPolygon> zones;
};

struct GroupKinematics {
    std::string group;
    double peak_mean_speed = 0, time_of_peak_mean_speed = 0;
    double peak_max_speed = 0, time_of_peak_max_speed = 0;
    std::optional<double> stop_time;  // none: still moving at the end (or never moved)
};

struct RunoutReport {
    bool complete = true;  // the run reached its end (not interrupted or failed)
    double min_travel = 0;
    std::size_t source_particles = 0, moved_particles = 0, entrained_particles = 0;
    double source_mass = 0, moved_mass = 0, entrained_mass = 0;  // [kg]
    std::optional<Vec3> direction;  // main travel direction, horizontal unit; none: nothing moved
    // Along `direction` [m]; 0 when nothing moved.
    double runout = 0;                 // rear of the source to the distal edge of the deposit
    double front_travel = 0;           // the source's distal edge to the deposit's
    double max_horizontal_travel = 0;  // the largest horizontal displacement of a particle
    double deposit_length = 0, deposit_width = 0;
    double runup = 0;  // how far the deposit climbs beyond its lowest point (an opposite slope)
    Vec3 highest_source_point, distal_deposit_point, source_centre, deposit_centre;  // P_h, P_d, C_s, C_d
    std::optional<double> apparent_friction, equivalent_friction;                    // Phi_a = H/L, Phi_e
    std::optional<double> volume_amplification;  // (source + entrained) / source, with bed groups
    std::vector<GroupKinematics> groups;
    std::vector<std::pair<std::string, double>> zone_fractions;  // deposit mass fraction in each zone
    std::vector<std::string> notes;                              // what the reader should know
};

/// Throws std::invalid_argument for options that name no particle.
RunoutReport analyze_runout(const RunRecord& run, const RunoutOptions& options);

/// Kinematics of each group in the rows (first appearance order), with the stop rule above.
std::vector<GroupKinematics> group_kinematics(const std::vector<KinematicsRow>& rows, double stop_fraction);

Json to_json(const RunoutReport& r);

}  // namespace talus::analysis
