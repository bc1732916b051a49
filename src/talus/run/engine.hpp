#pragma once
// The engine seam (docs/architecture.md): what the run loop, the observers and `talus run` need
// of a simulation engine, and nothing of how it computes. DEM (dem::Engine) implements it; SPH
// is the second implementation. An observer never includes an engine header: it asks for views
// and named values. An engine never writes files: it fills views and answers questions.
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "talus/core/json.hpp"
#include "talus/core/vec3.hpp"
#include "talus/geometry/mesh.hpp"

namespace talus::scenario {
struct Scenario;
struct StageSpec;
}  // namespace talus::scenario

namespace talus::run {

using talus::Json;

/// The particles as the observers see them: read-only arrays of `count` entries, valid until
/// the engine next steps. Size is the radius (DEM spheres and disks; SPH: the sphere's, or in 2D
/// the disk's, of the particle's volume dx^3 or dx^2, so that volumes from radii are right).
struct ParticleView {
    std::size_t count = 0;
    const Vec3* position = nullptr;
    const Vec3* velocity = nullptr;
    const Vec3* initial_position = nullptr;
    const Vec3* spin = nullptr;   // angular velocity [rad/s]; null where particles do not turn
    const Vec3* force = nullptr;  // the force on each in the last step [N]
    const Real* mass = nullptr;
    const Real* radius = nullptr;
    const std::int64_t* id = nullptr;
    const std::int32_t* group = nullptr;  // index into Scene::group_names
    const std::uint8_t* fixed = nullptr;  // bit 1: the particle's translation is prescribed
    /// With clumps (DEM rigid bodies): the id of the clump each particle is a member of, -1 for a
    /// free particle; null where there are none. A member's mass is its share of the clump's
    /// (split by member volume), so that masses sum to the model's.
    const std::int64_t* clump = nullptr;

    bool translation_fixed(std::size_t i) const { return fixed && (fixed[i] & 1u); }
};

/// A named per-particle field, in the particles' current order: `components` values each,
/// real or integer (VTK Float64 or Int32).
struct Field {
    std::string name;
    int components = 1;
    bool integral = false;  // the values are in `integer` (Int32), else in `real` (Float64)
    std::vector<double> real;
    std::vector<std::int32_t> integer;
};

/// A named figure: an energy term [J], a counter, a stage's result.
struct Scalar {
    std::string name;
    double value = 0;
};

/// A wall, the terrain or another fixed boundary: its shape for walls.vtp and terrain.vtp, and
/// the load the particles put on it.
struct Boundary {
    std::string name;
    std::optional<Vec3> plane_point, plane_normal;  // an infinite plane ...
    const geometry::TriangleMesh* mesh = nullptr;   // ... or a mesh (a heightfield: the terrain)
    bool active = true;
    Vec3 force, moment;  // on the boundary from the particles [N], [N m] about the origin
};

/// The force the moving material puts on the ground: every wall and the terrain, the particles
/// held fixed, and the ground ends of anchors (forces among these cancel).
struct GroundLoad {
    Vec3 force;    // at the last force evaluation [N]
    Vec3 impulse;  // its integral over the run so far, by the engine's own time rule [N s]
};

/// A set of lines drawn in each frame (bonds, anchors): a series of its own, NAME_NNNNN.vtp and
/// NAME.pvd, with per-line data.
struct LineSeries {
    std::string name;
    std::vector<Vec3> ends;  // two points a line
    std::vector<Field> cell_data;
    std::string scalars;  // the default cell array
};

/// A table the engine adds to a run's results (bond_breaks.csv): a header line and rows.
struct Table {
    std::string file, text;
};

/// A contact between a particle of one set of groups (a) and one of another (b): where, its
/// unit normal from the a particle towards the b particle, and the force on the b particle.
struct GroupContact {
    Vec3 point, normal, force;
};

struct Scene;

class Engine {
public:
    virtual ~Engine() = default;

    /// The built scenario, engine-neutral: groups, bodies, terrain, monitors, intervals.
    virtual const Scene& scene() const = 0;
    /// The input with every default and derived value filled in (scenario.resolved.toml).
    virtual std::string resolved_scenario() const = 0;

    /// Neighbour structures and the first forces; once, after the scene is built.
    virtual void initialize() = 0;
    virtual void step() = 0;
    virtual double time() const = 0;
    virtual double dt() const = 0;
    virtual std::int64_t steps() const = 0;
    virtual int threads() const = 0;

    virtual ParticleView particles() const = 0;
    /// The moving units as the observers count them (history, monitors, kinematics, forces, stop
    /// rules, stages): a clump is one entry (its centroid, velocity, angular velocity, mass, the
    /// total force on it, the radius of a sphere of its volume, its id) after the free particles.
    /// Without clumps, particles().
    virtual ParticleView bodies() const { return particles(); }
    /// The current index in bodies() of the body with this id (a clump member's id gives its
    /// clump), or -1.
    virtual std::int64_t body_index_of(std::int64_t id) const { return index_of(id); }
    /// A field over bodies(): a clump's is its members' mean (an integer field: its first member's).
    virtual Field body_field(const std::string& name) const { return field(name); }
    /// particles().count, for callers that need only it (every step's progress line): an engine
    /// whose state is elsewhere (a device) answers without bringing it back.
    virtual std::size_t particle_count() const { return particles().count; }
    /// The extra fields frames carry (after id, radius, velocity, displacement, group), in
    /// order, given output.fields; the engine adds those it always writes.
    virtual std::vector<std::string> frame_fields(const std::vector<std::string>& asked) const = 0;
    /// A per-particle field by name; throws std::out_of_range for one the engine does not have.
    virtual Field field(const std::string& name) const = 0;
    /// The fields monitors add after their motion columns (e.g. a friction law's input and value).
    virtual std::vector<std::string> monitor_fields() const = 0;
    /// The current index of the particle with this id, or -1.
    virtual std::int64_t index_of(std::int64_t id) const = 0;

    /// Energy terms [J] in history.csv's order; their sum is total_energy.
    virtual std::vector<Scalar> energy() const = 0;
    /// The history columns after total_energy (contacts, the equilibrium ratio, bonds, ...).
    virtual std::vector<std::string> counter_names() const = 0;
    virtual std::vector<double> counters() const = 0;
    /// A measure of how far from static equilibrium (PFC's unbalanced force ratio), for stages
    /// and stop rules; none where the engine has no such measure.
    virtual std::optional<double> equilibrium() const = 0;

    /// The contacts now between particles of groups `a` and of groups `b` (indices into
    /// Scene::group_names); none where the engine has no contacts (SPH).
    virtual std::vector<GroupContact> contacts_between(const std::vector<int>& a, const std::vector<int>& b) const {
        (void)a;
        (void)b;
        return {};
    }
    virtual std::vector<Boundary> boundaries() const = 0;
    /// forces.csv takes differences of the impulse: the mean force over each interval, which
    /// (for a constant mass) the momentum balance m g - dP/dt reproduces to round-off.
    virtual GroundLoad ground_load() const = 0;
    virtual std::vector<LineSeries> line_series() const = 0;
    virtual std::vector<Table> tables() const = 0;
    /// What a finished stage reports besides the particles' motion (bonds and anchors broken).
    virtual std::vector<Scalar> stage_figures() const = 0;
    /// The engine's own keys in summary.json.
    virtual void describe(Json& summary) const = 0;

    /// A stage begins: its installs, removed walls, strengths, damping and rotation.
    virtual void begin_stage(const scenario::StageSpec& stage) = 0;
    /// After load(): what the stages up to and including `current` set that is not state.
    virtual void resume_stages(const scenario::Scenario& sc, int current) = 0;

    /// Everything the next step depends on, bit for bit (the time step included).
    virtual void save(std::ostream& out) const = 0;
    virtual void load(std::istream& in) = 0;
};

/// Digest of the particle state (positions, velocities and spins, in id order): the same
/// scenario, seed and thread count give the same digest.
std::string state_checksum(const ParticleView& p);

}  // namespace talus::run
