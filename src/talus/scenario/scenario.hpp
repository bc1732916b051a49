#pragma once
// The scenario: a validated, SI-unit description of a run (see docs/scenario.md).
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "talus/core/error.hpp"
#include "talus/core/vec3.hpp"
#include "talus/dem/linear_contact.hpp"
#include "talus/dem/parallel_bond.hpp"
#include "talus/friction/law.hpp"

namespace talus::scenario {

constexpr Real never = std::numeric_limits<Real>::infinity();

struct SimulationSpec {
    std::string method = "dem";
    int dimension = 3;
    Real duration = 0;               // [s]; with [[stage]]s, the sum of the stages' durations
    std::optional<Real> dt;          // [s]; empty = auto
    int dt_line = 0, dt_column = 0;  // where dt was given, for errors found later
    Real dt_safety = 0.2;
    Vec3 gravity{0, 0, -9.81};
    std::int64_t seed = 1;
    int threads = 0;                          // 0 = all cores
    std::int64_t max_particles = 50'000'000;  // a scene estimated larger is refused before it is filled (a typo'd radius)
    std::optional<Real> skin;                 // neighbour skin [m]
    std::optional<Vec3> domain_min, domain_max;  // DEM: particles leaving the box are parked (default with a terrain: its box, widened)
};

/// [sph]: the SPH engine's discretisation (docs/sph.md); with method = "sph" only.
struct SphSpec {
    Real dx = 0;                        // particle spacing [m]
    bool cubic_spline = false;          // kernel = "cubic_spline"; else "wendland_c2"
    Real h_over_dx = 1.35;
    Real delta = 0.1;                   // delta-SPH
    std::optional<Real> sound_speed;    // [m/s]; empty: "auto"
    Real cfl = 0.2;
    Real artificial_viscosity = 0.1;    // Monaghan's alpha
    Real artificial_stress = 0.3;       // Gray et al.'s epsilon (drucker_prager)
    bool no_slip = true;                // boundary = "no_slip" | "free_slip"
    bool linear_eos = false;            // equation_of_state = "linear" | "tait"
    bool dynamic_boundary = false;      // boundary_model = "dynamic" (DBC) | "extrapolated"
    bool gradient_correction = true;
    int boundary_layers = 0;            // 0: enough for the kernel's support
    std::optional<Real> periodic_x_min, periodic_x_max;  // x periodic over [min, max)
    std::optional<Vec3> domain_min, domain_max;  // particles leaving it are removed; default: the scene's box, widened
};

struct OutputSpec {
    std::string dir = "out";
    Real every = 0;  // VTK frame and history interval [s]; 0 = duration / 20
    std::optional<Real> history_every;
    std::optional<Real> forces_every;
    std::optional<Real> slope_angle, slope_azimuth;  // forces.csv's apparent basal friction (seed 004 Eq. 2)
    std::vector<std::string> fields;
    bool overwrite = false;
    bool frames = true;
};

struct MaterialSpec {
    std::string name;
    int line = 0;
    Real density = 0;
    std::uint8_t contact_model = 0;  // dem::ContactModels tag ("linear", "hertz")
    dem::ElasticConstants elastic;   // the model's constants (linear: per-body stiffnesses; hertz: E, nu)
    Real friction = 0;
    Real normal_damping = 0;  // ratio, or rate [1/s] when damping_is_rate
    Real shear_damping = 0;
    bool damping_is_rate = false;
    Real local_damping = 0;
    Real rolling_friction = 0;
    dem::LinearContact::NormalMode normal_mode = dem::LinearContact::NormalMode::full;
    dem::LinearContact::SlipRule slip_rule = dem::LinearContact::SlipRule::pfc;
    // SPH (method = "sph"): the rheology and its constants (docs/sph.md).
    std::string model;  // newtonian | drucker_prager | rheological_dp
    Real viscosity = 0;  // newtonian [Pa s]
    Real cohesion = 0, friction_angle = 0, dilatancy_angle = 0;  // [Pa], [rad], [rad]
    Real youngs_modulus = 0, poisson_ratio = 0.3;                 // drucker_prager [Pa]
    Real regularization = 100;                                    // rheological_dp: m [1/s]
    std::optional<Real> k0;                                       // the initial horizontal / vertical stress; default 1 - sin(phi)
};

/// [[friction_law]]: a named friction law (docs/friction.md) and how contacts evaluate it.
/// [[contact]] and stage `contacts` tables use it with friction = "NAME".
struct FrictionLawSpec {
    std::string name;
    int line = 0;
    friction::Model model;
};

struct ContactSpec {
    std::string group_a, group_b;
    int line = 0;
    std::optional<std::string> friction_law;  // friction = "NAME": that [[friction_law]] ...
    std::int32_t friction_model = -1;         // ... at this index of Scenario::friction_laws
    std::optional<Real> friction, normal_stiffness, shear_stiffness, normal_damping, shear_damping, rolling_friction;
    std::optional<bool> damping_is_rate;
};

struct WallSpec {
    std::string name;
    std::string kind;  // plane | box | mesh
    Vec3 point, normal{0, 0, 1};
    Vec3 min, max;
    std::filesystem::path file;  // mesh: STL
    std::string material, group;
    Real until = never;
};

struct TerrainSpec {
    std::filesystem::path file;  // any GDAL raster
    std::string material, group = "terrain";
    std::optional<Real> cell_size;  // bilinear resampling to this cell size [m]
};

struct RegionSpec {
    std::string kind;  // box | sphere | between_surfaces | polygon
    int line = 0;
    Vec3 min, max, center;
    Real radius = 0;
    std::filesystem::path top, bottom;  // rasters (between_surfaces; polygon between surfaces)
    std::filesystem::path polygon;      // OGR polygon file (polygon: `file`; between_surfaces: `polygon`)
    std::optional<Real> zmin, zmax;     // polygon: the z range
};

struct FillSpec {
    std::string kind;                   // lattice | random | deposit
    std::string packing = "hexagonal";  // lattice: cubic | hexagonal
    Real radius = 0;
    std::optional<Real> spacing;
    Real jitter = 0;                                      // lattice: uniform jitter half-width per coordinate [m]
    std::string jitter_generator = "xoshiro";             // or "lcg64" (the DEM peer benchmark's generator)
    std::int64_t jitter_seed = 0;                         // 0 = simulation seed
    Real radius_min = 0, radius_max = 0, porosity = 0.4;  // random (porosity: the target)
    std::optional<std::int64_t> count;
    // deposit (fill-and-remove): the rain settles under `gravity` (default the scenario's, may be
    // tilted) with high local damping until the fastest particle is below rest_speed.
    std::optional<Vec3> gravity;
    Real local_damping = 0.7;
    std::optional<Real> friction;  // during the fill; default the material's
    Real rest_speed = 0;           // [m/s]; 0 = 1e-3 sqrt(g x mean diameter)
    Real max_time = 0;             // [s] of settling; 0 = 20 x the free-fall time of the rain
};

struct BodySpec {
    std::string name, group, material;
    RegionSpec region;
    FillSpec fill;
    Vec3 velocity;
    bool fixed = false;  // every particle keeps `velocity` and no spin (a clamp, a moving grip)
    std::vector<std::string> cut_by;  // [[joint_set]]s cutting it into rigid blocks (clumps)
    bool fix_rotation = false;        // its particles never turn
    int line = 0;
};

/// [[zone]]: particles of the bodies built so far whose centres lie in a region take another
/// group (and material): layers, strips and other parts of one dense fill (PFC's "ball group
/// ... range"). Zones apply in order, after every body is filled.
struct ZoneSpec {
    std::string group, material;  // material empty: unchanged
    std::vector<std::string> of;  // only particles of these groups (empty: any)
    RegionSpec region;
    int line = 0;
};

/// [[bond]]: parallel bonds between touching (or nearly touching) particles of a group or
/// between two groups, made when the scene is built.
struct BondSpec {
    std::string group_a, group_b;  // the same group for bonds within one
    int line = 0;
    Real gap = 0;  // bond pairs whose surfaces are at most this far apart [m]
    dem::ParallelBond::Params params;
};

/// [[joint_set]]: planes of weakness; every bond whose particles lie on opposite sides of one
/// of the set's planes takes the joint's strengths (and stiffness, if given).
struct JointSetSpec {
    std::string name;
    int line = 0;
    Vec3 normal{0, 0, 1};             // unit, from the attitude
    Vec3 origin;                      // a point on one of the planes
    std::optional<Real> spacing;      // planes every `spacing` along the normal; none = one plane
    std::vector<std::string> groups;  // bonds of these groups (empty = all bonds)
    Real tensile_strength = 0;
    Real cohesion = 0, shear_friction = 0;                  // shear strength = cohesion + compression x tan(friction angle)
    std::optional<Real> normal_stiffness, shear_stiffness;  // per area; default the bond's
    std::optional<Real> friction;                           // of the contacts between particles across the joint; default the pair table's
};

/// [[anchor]]: a row (or grid) of ground anchors from particles of a group into fixed ground.
struct AnchorSpec {
    std::string name, group;
    int line = 0;
    Vec3 start, end;  // heads evenly from start to end (count of them)
    int count = 1, rows = 1;
    Vec3 row_offset;       // each further row is shifted by this
    Real azimuth = 0;      // horizontal direction of the tendon into the slope [rad from north]
    Real inclination = 0;  // below horizontal [rad]
    Real length = 0;       // [m]
    Real capacity = 0;     // tension at failure [N] ("60 t")
    Real stiffness = 0;    // axial [N/m]
};

/// Strengths of a stage (or a strength-reduction trial), always relative to the scenario's own
/// values, so stages do not compound.
struct StrengthScaling {
    Real anchor_capacity = 1;            // factor on every anchor's capacity
    Real bond_strength = 1;              // factor on bond and joint tensile strength and cohesion / shear strength
    Real friction = 1;                   // factor on every contact friction coefficient and tan(bond friction angle)
    std::optional<Real> joint_friction;  // contacts across joints: this coefficient
    struct Pair {
        std::string group_a, group_b;
        int line = 0;
        Real friction = 0;                        // this coefficient for the pair (after `friction`) ...
        std::optional<std::string> friction_law;  // ... or this [[friction_law]] (friction = "NAME")
        std::int32_t friction_model = -1;         // its index in Scenario::friction_laws
    };
    std::vector<Pair> contacts;
};

/// [[stage]]: one step of a staged run (PFC's "cycle to equilibrium, change, cycle again").
struct StageSpec {
    std::string name;
    int line = 0;
    Real duration = 0;                      // the longest the stage runs [s]
    std::optional<Real> ratio_below;        // ends early (equilibrium) once the unbalanced ratio is below this
    Real min_time = 0;                      // ... but not before this much of the stage [s]
    bool install = false;                   // make the [[bond]]s and [[anchor]]s at the stage start
    bool reset_displacement = false;        // displacements count from the stage start (implied by install)
    std::vector<std::string> remove_walls;  // [[wall]] names removed at the stage start (PFC's "delete the constraint wall")
    std::optional<Real> local_damping;      // every particle's local damping in this stage (else its material's)
    bool fix_rotation = false;              // no particle turns in this stage: unbonded disks then settle where they would roll
    std::optional<Real> density_scaling;    // the stage steps at this factor x dt with scaled inertia (quasi-static stages)
    std::optional<Real> new_contact_friction;  // contacts made in this stage have this friction; those touching at its start keep theirs
    StrengthScaling strengths;
};

struct ParticleSpec {
    Vec3 position, velocity, angular_velocity;
    Real radius = 0;
    std::string material, group;
    bool fixed = false;
};

/// A rigid body of member spheres ([[clump]]).
struct ClumpSpec {
    struct Member {
        Vec3 position;
        Real radius = 0;
    };
    std::vector<Member> members;
    std::string material, group;
    Vec3 velocity;
    int line = 0;
};

struct MonitorSpec {
    std::string name;
    std::optional<std::int64_t> id;
    std::optional<Vec3> near;
    std::optional<std::string> group;
    std::vector<std::string> fields;
    Real every = 0;  // 0 = output.every
};

struct StopSpec {
    std::optional<Real> max_speed_below;
    std::optional<Real> ratio_below;  // unbalanced force ratio (PFC's equilibrium measure)
    Real after = 0;
    std::optional<Real> time;
};

struct DepositSpec {
    std::optional<Real> threshold;  // [m]; default: the mean particle radius
    std::optional<Real> porosity;   // default: the bodies' porosity (volume-weighted)
    std::string method = "volume";  // which map is deposit_thickness.tif: volume | surface
};

/// [entrainment]: how much of an erodible bed the moving mass takes along, and how (seed 003):
/// entrainment.csv at each history time, figures in summary.json (docs/analysis.md).
struct EntrainmentSpec {
    std::vector<std::string> bed;     // the erodible bed's groups
    std::vector<std::string> source;  // the moving mass's; empty: every group with free particles not in `bed`
    std::optional<Real> threshold;    // bed material displaced farther is entrained [m]; default 2 mean bed radii
    std::optional<Vec3> direction;    // of travel (unit); default: the source's mean velocity at each time
    std::optional<Vec3> section_point;  // the failure surface is measured in a vertical strip through here, along `direction`
    Real section_width = 0;             // [m]
    std::optional<Real> failed_speed;   // bed material faster than this has failed [m/s]; default a tenth of the source's mean speed
    int line = 0;
};

struct CheckpointSpec {
    Real every = 0;  // 0 = no checkpoints [s of simulated time]
    int keep = 2;
};

struct Scenario {
    std::filesystem::path file;                       // where it was read from ("<embedded>" for the default)
    std::string display_name;                         // the file as the user named it (errors start with it)
    std::string source_text;                          // the TOML as given
    std::map<std::string, SourcePosition> positions;  // key path (as in errors) -> where it was given
    SimulationSpec simulation;
    SphSpec sph;
    OutputSpec output;
    std::vector<MaterialSpec> materials;
    std::vector<ContactSpec> contacts;
    std::vector<FrictionLawSpec> friction_laws;
    std::vector<WallSpec> walls;
    std::optional<TerrainSpec> terrain;
    std::vector<BodySpec> bodies;
    std::vector<ZoneSpec> zones;
    std::vector<ParticleSpec> particles;
    std::vector<ClumpSpec> clumps;
    std::vector<BondSpec> bonds;
    std::vector<JointSetSpec> joint_sets;
    std::vector<AnchorSpec> anchors;
    std::vector<MonitorSpec> monitors;
    std::vector<StopSpec> stops;
    std::vector<StageSpec> stages;  // empty: one run of simulation.duration
    CheckpointSpec checkpoint;
    DepositSpec deposit;
    std::optional<EntrainmentSpec> entrainment;

    std::filesystem::path resolve(const std::filesystem::path& p) const;  // relative to the file
    /// An error about `key` found after parsing (in the built model), located where the key was
    /// given, or where the nearest enclosing table was: "slope.toml:41:10: monitor[0].target.id: ...".
    Diagnostic locate(const std::string& key, std::string message) const;
    /// Every file the scenario reads: the scenario itself (unless embedded), rasters, polygons, meshes.
    std::vector<std::filesystem::path> input_files() const;
    const MaterialSpec* material(const std::string& name) const;
};

/// Parses and validates; throws InputError with every problem found.
Scenario parse_scenario_file(const std::filesystem::path& file);
Scenario parse_scenario_text(const std::string& text, const std::string& display_name, const std::filesystem::path& base_dir);

/// The fields a run can write to VTK frames and monitors (used by validation and docs).
const std::vector<std::string>& known_frame_fields();
const std::vector<std::string>& known_monitor_fields();

}  // namespace talus::scenario
