#pragma once
// The DEM solver: particles, walls, contact table, neighbour list with contact history,
// velocity-Verlet integration. Observers read its state through the const accessors.
#include <array>
#include <cstdint>
#include <iosfwd>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "talus/dem/anchor.hpp"
#include "talus/dem/clump.hpp"
#include "talus/dem/contact_models.hpp"
#include "talus/dem/diagnostics_pass.hpp"
#include "talus/dem/integrator.hpp"
#include "talus/dem/linear_contact.hpp"
#include "talus/dem/pair_pass.hpp"
#include "talus/dem/parallel_bond.hpp"
#include "talus/dem/particles.hpp"
#include "talus/dem/wall_pass.hpp"
#include "talus/dem/walls.hpp"
#include "talus/friction/law.hpp"
#include "talus/geometry/cell_list.hpp"

namespace talus::dem {

struct Settings {
    int dimension = 3;             // 3, or 2: disks of unit thickness moving in the x-z plane
    Real dt = 0;                   // time step [s]
    Vec3 gravity{0, 0, -9.81};     // [m/s2]
    Real skin = 0;                 // neighbour-list skin [m]; 0 = 0.2 x the mean diameter
    int threads = 1;               // OpenMP threads used by the step
    bool rotation_frozen = false;  // no particle turns (a stage's fix_rotation)
    bool density_scaled = false;   // a quasi-static stage's density scaling: scale_inertia() at every rebuild
    // The domain: a free particle (or clump) whose centre leaves the box is parked where it is,
    // at rest and fixed, out of the results (Solver::park_escapees).
    bool domain = false;
    Vec3 domain_lo, domain_hi;
};

/// Energy figures [J]. Dissipated terms are cumulative since the start of the run.
struct Energy {
    Real kinetic = 0, potential = 0, elastic = 0, friction_dissipated = 0, damping_dissipated = 0;
    Real total() const { return kinetic + potential + elastic + friction_dissipated + damping_dissipated; }
};

/// A bond that broke, where and when: the crack events that analysis/cracks.hpp clusters into
/// crack traces (PFC's crack logging).
struct BondBreak {
    Real time = 0;                    // [s]
    Vec3 position;                    // the bond section's centre when it broke [m]
    std::int64_t id_i = 0, id_j = 0;  // particle ids
    std::int32_t mode = 0;            // ParallelBond::Break: tension or shear
};

class Solver {
public:
    Particles particles;
    std::vector<PlaneWall> planes;
    std::vector<MeshWall> meshes;
    /// Contact properties for every pair of contact classes, row-major [a * classes + b].
    std::vector<ContactParams> contact_table;
    std::vector<ClassProperties> classes;
    std::vector<ParallelBond::Params> bond_params;
    std::vector<Bond> bonds;
    std::vector<Anchor> anchors;
    std::vector<Clump> clumps;
    std::vector<friction::Model> friction_models;
    /// Per class pair, as contact_table: index into friction_models, or -1 for the table's
    /// constant friction. Empty: no pair uses a law. A class may take part in pairs of at most
    /// one particle-mode model (its particles carry one mu).
    std::vector<std::int32_t> friction_model_of_pair;
    Settings settings;

    /// Builds neighbour structures and the first forces. Call once after filling the state.
    void initialize();
    void step();

    Real time() const { return m_time; }
    std::int64_t steps() const { return m_steps; }
    std::int64_t rebuilds() const { return m_rebuilds; }
    int class_count() const { return static_cast<int>(classes.size()); }
    const ContactParams& contact_params(int a, int b) const { return contact_table[static_cast<std::size_t>(a * class_count() + b)]; }

    /// Largest stable step: min over contact pairs of sqrt(m / k) (translation and rotation); a
    /// Hertz pair's k at an overlap of HertzMindlinContact::reference_overlap of the radius.
    Real critical_time_step() const;
    /// PFC's density scaling, for stages that only seek equilibrium: each free particle's inertia
    /// (inv_mass, inv_inertia; mass and inertia stay, and gravity uses them) raised to what the
    /// step settings.dt needs against the sum of its contacts' stiffnesses (the listed pairs within
    /// half their radii or closing within density_scaling_interval steps, its wall contacts,
    /// bonds and anchors): m' = max(m, dt^2 sum k / (2 (f d)^2)), f = density_scaling_safety, d
    /// the contact dashpots' reduction sqrt(1 + beta^2) - beta (the Gershgorin bound of velocity
    /// Verlet's stable step is sqrt(2 m / sum k)). Recomputed every
    /// density_scaling_interval steps and at rebuilds while settings.density_scaled;
    /// restore_inertia() undoes it.
    void scale_inertia();
    void restore_inertia();
    static constexpr Real density_scaling_safety = 0.8;
    static constexpr std::int64_t density_scaling_interval = 10;
    Energy energy() const;
    const std::vector<WallLoad>& plane_loads() const { return m_plane_loads; }
    const std::vector<WallLoad>& mesh_loads() const { return m_mesh_loads; }
    /// The force of the free particles on the ground (walls, fixed particles, anchors' ground
    /// ends) at the last force pass [N], and its integral over the run by the trapezoid rule of
    /// velocity Verlet [N s]: the free particles' momentum changes by (m g - this) dt to round-off.
    const Vec3& ground_force() const { return m_ground_force; }
    const Vec3& ground_impulse() const { return m_ground_impulse; }
    /// Index of the particle with this id, or -1.
    std::int64_t index_of_id(std::int64_t id) const;
    std::size_t contact_count() const;  // particle-particle contacts with overlap
    /// PFC's equilibrium measure: the mean unbalanced force on free particles (after local
    /// damping) over the mean normal force of particle contacts (k_n x overlap) and bonds
    /// (|normal force|). Infinite when nothing touches and a free particle is pushed (falling).
    Real unbalanced_force_ratio() const;
    /// Bonds broken so far, in tension and in shear.
    std::int64_t bonds_broken_tension() const { return m_broken_tension; }
    std::int64_t bonds_broken_shear() const { return m_broken_shear; }
    std::int64_t anchors_broken() const { return m_anchors_broken; }
    /// Every bond break so far, in the order they happened (within a step: pair pass by thread,
    /// then bonds outside the neighbour list).
    const std::vector<BondBreak>& bond_breaks() const { return m_bond_breaks; }

    // Editing the model before initialize (the lab tests' specimens, talus lab).
    /// Keeps the particles where keep[i] is true, in their order, with ids renumbered 0..n-1 in
    /// that order; bonds and anchors follow their particles, and those of a removed one go.
    void keep_particles(const std::vector<char>& keep);
    /// A new contact class with the properties of class `like`, and its row and column of the
    /// pair tables (contacts and friction laws); returns its index.
    int add_contact_class(int like);
    /// The contact between classes a and b (both orders).
    void set_contact_params(int a, int b, const ContactParams& p);
    /// Every particle at rest where it is, which becomes its initial position (displacements
    /// are measured from here).
    void rest_here();
    /// Parks every free particle and clump whose centre is outside settings' domain: at rest,
    /// fixed (fixed_left_domain), so that it neither falls forever nor stretches the neighbour
    /// grid. Returns how many particles it parked now. At each rebuild.
    std::size_t park_escapees();
    /// Particles parked so far, and their mass (a clump's own).
    std::size_t parked_particles() const;
    Real parked_mass() const;
    /// Displacements count from here: every particle's and clump's initial position is where it
    /// is now (and, with `path_lengths`, the path lengths start again).
    void displacements_from_here(bool path_lengths);
    /// A clump of member spheres (3D), before initialize: its members become particles of
    /// `material`, `group` and contact class `contact_class` at rest but for `velocity`; its
    /// mass and inertia are `density` times the union's (clump_properties). Returns its index.
    /// `volume`: what the clump stands for, where not its members' union (a joint-cut block's):
    /// its mass is density x volume, its inertia the union's scaled to that mass.
    std::size_t add_clump(const std::vector<ClumpMember>& members, Real density, const Vec3& velocity, std::int32_t material, std::int32_t group,
                          std::int32_t contact_class, std::optional<Real> volume = std::nullopt);

    /// Removes the wall of this name now (a box's planes are "name.xmin" ...), with its contact
    /// history, as `until` would: a stage releasing a constraint. Returns the planes and meshes removed.
    int remove_wall(const std::string& name);

    /// Call after changing `bonds` or the contact_friction of `bond_params` outside the solver:
    /// contacts across jointed bonds take the joint's friction.
    void refresh_bonds();

    /// Call after changing friction_models or friction_model_of_pair outside the solver. A
    /// particle that starts using a particle-mode law takes the law's value now.
    void refresh_friction();
    /// Seed 003's rule for contacts made after the release: from now, a contact that begins
    /// (a pair or a wall feature that starts to touch, or touches again) has friction `mu`,
    /// whatever its pair's; those touching now keep their pair's as long as they touch (a
    /// contact across a joint keeps the joint's). None: no such rule, every contact its pair's.
    void set_new_contact_friction(std::optional<Real> mu);
    /// Starts the friction laws' memory afresh (with a displacement reset): particle mu is the
    /// law's value now, not the smallest so far, and contacts' accumulated slip is zero.
    void reset_friction_history();
    /// Each particle's mean normal stress [Pa] (docs/friction.md): with a particle-mode law, the
    /// law's input from the last force pass (normal forces with their dashpot part); otherwise
    /// computed now from the contacts' elastic normal forces k_n x overlap (the pass keeps no
    /// sums then, which would cost every step).
    std::vector<Real> normal_stress_field() const;
    /// Each particle's friction coefficient: its law's mu (particle mode), the mean mu of its
    /// contacts under a contact-mode law, else the constant friction of its class with itself.
    std::vector<Real> friction_field() const;
    /// The touching pairs between a particle whose group is flagged in `a` and one flagged in `b`
    /// (flags by group index): the contact point, the unit normal from the a particle towards the
    /// b particle, and the contact's elastic force on the b particle (k_n x overlap along the
    /// normal and k_t x the shear spring; the dashpots' part, which the step does not keep, left out).
    struct GroupContact {
        Vec3 point, normal, force;
    };
    std::vector<GroupContact> contacts_between(const std::vector<char>& a, const std::vector<char>& b) const;

    /// Binary state for checkpoints: everything the next step depends on, bit for bit.
    void save_state(std::ostream& out) const;
    void load_state(std::istream& in);
    /// The state's fields in their one order, for the writer and the reader (state_io.cpp).
    template <class V>
    friend void visit_state(Solver& s, V& v, std::vector<std::int32_t>& thread_begin, std::vector<std::uint8_t>& active);

private:
    void prepare();  // derived flags and mesh grids, from the tables and particles; the shear springs' place
    /// The list's shear springs in m_contact_law while a contact-mode law is in use, else in m_shear.
    void place_shear_springs();
    void rebuild();
    void compute_forces(bool kick);  // kick: also apply the second half kick
    ContactBodies contact_bodies() const {
        return {particles.position.data(), particles.velocity.data(),      particles.angular_velocity.data(), particles.radius.data(),
                particles.mass.data(),     particles.contact_class.data(), particles.friction.data()};
    }
    void pair_forces(int thread, std::int32_t lo, std::int32_t hi, bool advance_bonds, Real& damping_work, Real& friction_work);
    void wall_forces(std::int32_t lo, std::int32_t hi, int thread, Real& damping_work, Real& friction_work);
    void update_walls();
    void refresh_wall_views();  // m_plane_views and m_mesh_views from the walls (whose active flags change in time)
    void update_thread_reach();
    struct SerialForceOut;           // the Out of the serial passes below (step.cpp)
    void bond_forces(bool advance);  // bonds whose pair is not in the neighbour list (serial, in bond order)
    void anchor_forces();
    /// The clumps' first half kick and drift (velocity Verlet, the rotation by rotate_freely),
    /// their members placed and given the body's velocity; whether a member moved more than
    /// half the skin since the last rebuild (`trigger` = (skin / 2)^2).
    bool advance_clumps(Real trigger);
    /// The clumps' forces from their members', gravity, local damping, the second half kick
    /// (with `kick`), and the members' velocities from the body's. Adds local damping's work.
    void finish_clumps(bool kick);
    std::vector<Real> m_clump_damping;      // per clump: local damping's work this pass
    std::vector<std::int32_t> m_clump_order;  // the clumps by their first member's index: a thread's clumps' members lie together
    void order_clumps();
    void move_members(const Clump& c, bool place);  // the members' velocities (and, with place, positions) from the body's
    void map_bond_contacts();     // m_entry_bond and m_unlisted_bonds from the bonds and the neighbour list
    void find_mesh_candidates();  // m_mesh_cand_offsets and m_mesh_candidates: the triangles within reach of each particle
    /// The contacts as the diagnostics read them (diagnostics_pass.hpp); wall_class: the walls'
    /// classes, planes first, which the view points into.
    ContactState contact_state(std::vector<std::int32_t>& wall_class) const;
    /// refresh_friction without forgetting the contacts' last mu (a checkpoint's laws are the
    /// ones that made it): flags, array sizes, the first mu of particles new to a law.
    void fit_friction_state();
    /// Particle-mode laws: the particles' normal stress from this pass's sums and their new mu.
    void update_particle_friction(std::size_t lo, std::size_t hi, bool fresh);

    Real m_time = 0;
    std::int64_t m_steps = 0;
    std::int64_t m_rebuilds = 0;
    Real m_friction_work = 0, m_damping_work = 0;
    std::int64_t m_broken_tension = 0, m_broken_shear = 0, m_anchors_broken = 0;

    // Half neighbour list in CSR form over particle indices (j > i), with contact history.
    std::vector<std::int32_t> m_offsets, m_partners;
    std::vector<Vec3> m_shear;    // tangential history spring per list entry [m] (in m_contact_law instead while a contact-mode law is in use)
    std::vector<Vec3> m_rolling;  // rolling moment per list entry [N m] (only with rolling)
    std::vector<Vec3> m_reference_position;  // positions at the last rebuild
    bool m_rolling_enabled = false;
    // Per list entry: the index of the pair's bond (-1 = none; empty = no bonds). Bonds are
    // evaluated with their pair's contact, in the same parallel pass; the few whose pair is not
    // in the list (stretched beyond the skin) in a serial pass over m_unlisted_bonds.
    std::vector<std::int32_t> m_entry_bond, m_unlisted_bonds;
    std::vector<std::vector<BondBreak>> m_thread_breaks;  // per thread, this pass
    std::vector<BondBreak> m_bond_breaks;
    std::size_t m_counted_breaks = 0;  // breaks already in m_broken_tension / m_broken_shear
    void record_break(std::vector<BondBreak>& to, const Bond& b, const Vec3& where, int mode) const;
    // Friction laws (prepare() derives these from friction_models and friction_model_of_pair).
    std::vector<std::int32_t> m_particle_model_of_class;  // per class: its particle-mode model, or -1
    std::vector<PairLaw> m_pair_law;                      // per class pair, as contact_table; empty when no pair has a law
    bool m_contact_laws = false;                          // some pair uses a contact-mode law: m_contact_law and the wall slips are kept
    bool m_particle_laws = false;                         // some model is particle-mode: normal force sums are kept
    // Contact-mode laws (pair_pass.hpp, ContactLaw): per list entry, with the shear spring.
    std::vector<ContactLaw> m_contact_law, m_old_contact_law;
    std::uint64_t m_force_pass = 0;  // force passes so far
    struct LawBatch {
        static constexpr std::size_t capacity = 256;  // 9 KB: stays in L1 between filling and evaluating
        std::size_t size = 0;
        std::array<std::int32_t, capacity> entry, model;
        std::array<Real, capacity> slip, mu;
        // The law's inputs in float, as its transcendentals are (fast_math.hpp): 16 lanes a vector.
        std::array<float, capacity> rate2, normal_force, r_min;  // rate2: |v_t|^2
    };
    std::vector<LawBatch> m_thread_law_batch;  // per thread: [2t] pair contacts, [2t + 1] wall contacts
    /// Queues a contact (its entry in the contact-law arrays) with its slip so far, its normal
    /// force and the smaller radius of its two bodies.
    static void queue_law(LawBatch& batch, std::size_t entry, std::int32_t model, Real slip, const Vec3& vt, Real normal_force, Real r_min);
    /// Advances the queued contacts' slip and evaluates their laws (batch.slip, batch.mu).
    void evaluate_law_batch(LawBatch& batch) const;
    std::vector<Real> m_normal_sum;                  // per particle: the sum of its contacts' normal forces this pass [N]
    std::vector<std::vector<Real>> m_thread_normal;  // per thread, as m_thread_force

    // Wall contacts (planes and mesh features): m_wall_slots per particle, keyed by (wall,
    // feature kind, feature index); m_wall_count[i] slots are in use. A particle that touches
    // more features than there are slots keeps them all: the pass parks the extra contacts in
    // m_thread_wall_overflow and grow_wall_slots() widens every particle's slots after it.
    // Two to start: most particles touch no wall and few touch more than two features, and each
    // slot costs 56 B a particle twice over (the slots and the reorder's scratch). At 8 the
    // slots were 0.9 kB of the column collapse's 2.3 kB a particle.
    static constexpr int initial_wall_slots = 2;  // up to max_wall_slots (wall_pass.hpp)
    int m_wall_slots = initial_wall_slots;
    struct WallOverflow {
        std::int32_t particle = 0, slot = 0;  // slot >= m_wall_slots
        WallSlot contact;
    };
    std::vector<std::vector<WallOverflow>> m_thread_wall_overflow;
    std::vector<WallScratch> m_thread_wall_scratch;  // per thread: a particle's new wall contacts (53 KB, made once)
    void grow_wall_slots();                          // after a pass that overflowed: wider slots, the parked contacts in them
    std::vector<std::uint8_t> m_wall_count;
    std::vector<std::int64_t> m_wall_key;
    std::vector<Vec3> m_wall_shear, m_wall_rolling;
    std::vector<Real> m_wall_overlap, m_wall_slip, m_wall_mu;
    // set_new_contact_friction: per list entry and per wall slot, 1 while the contact has touched
    // since the rule began (PairArrays::held); empty without the rule.
    bool m_hold = false;
    Real m_new_mu = 0;
    std::vector<std::uint8_t> m_held, m_old_held, m_wall_held, m_scratch_held;
    std::vector<std::int32_t> m_mesh_cand_offsets, m_mesh_candidates;  // (wall << 24 | triangle)
    std::vector<PlaneView> m_plane_views;                              // the walls as the wall pass sees them, refreshed every pass
    std::vector<MeshView> m_mesh_views;

    // Threads: static partition of particles balanced on list entries; buffers for forces on j
    // particles owned by later threads (deterministic reduction, no atomics).
    std::vector<std::int32_t> m_thread_begin, m_thread_reach;
    struct Trouble {  // the worst excessive overlap a thread saw this step (kernels flag, the host throws)
        Real overlap = 0;
        std::int32_t i = 0, j = 0;
    };
    std::vector<Trouble> m_thread_trouble;
    std::vector<std::vector<Vec3>> m_thread_force, m_thread_torque;
    std::vector<WallLoad> m_plane_loads, m_mesh_loads;
    Vec3 m_ground_force, m_ground_impulse;
    int m_fixed_count = -1;  // particles with fixed translation; -1: not counted yet (derived, not state)
    Vec3 ground_reaction();  // ground_force() from this pass's loads and forces
    std::vector<std::vector<WallLoad>> m_thread_plane_loads, m_thread_mesh_loads;
    std::vector<std::int64_t> m_index_of_id;
    geometry::CellList m_cells;          // the neighbour grid, kept so that its memory is reused
    std::vector<std::int32_t> m_cell_of;  // per particle: its cell at the last rebuild
    std::vector<std::int32_t> m_history_map;
    // Buffers kept between rebuilds so that rebuilding allocates and zero-fills nothing.
    std::vector<std::int32_t> m_old_offsets, m_old_partners;
    std::vector<Vec3> m_old_shear, m_old_rolling;
    std::vector<std::int64_t> m_scratch_key;
    std::vector<Vec3> m_scratch_shear, m_scratch_rolling;
    std::vector<Real> m_scratch_overlap, m_scratch_slip, m_scratch_mu;
    std::vector<std::uint8_t> m_scratch_count;
};

}  // namespace talus::dem
