#pragma once
// The CUDA backend's host interface. Compiled only with -DTALUS_CUDA=ON. The kernels are built
// from the same TALUS_HD headers as the CPU code (the contact and rolling laws, the parallel
// bond, the friction laws, the triangle and solid geometry); the checks below evaluate each on
// the device for cases a test gives, so that the test can compare them with the host's.
#include <array>
#include <memory>
#include <cstdint>
#include <string>
#include <vector>

#include "talus/dem/integrator.hpp"
#include "talus/dem/pair_pass.hpp"
#include "talus/dem/wall_pass.hpp"
#include "talus/dem/walls.hpp"
#include "talus/dem/linear_contact.hpp"
#include "talus/dem/parallel_bond.hpp"
#include "talus/friction/law.hpp"
#include "talus/geometry/triangle.hpp"
#include "talus/sph/solver.hpp"

namespace talus::cuda {

/// Number of usable CUDA devices (0 when there is none or no driver).
int device_count();
std::string device_description(int device);

/// One contact-law evaluation, for checking the device code against the host code.
struct ContactCase {
    dem::LinearContact::Params params;
    Real overlap, v_n, m_eff, dt;
    Vec3 n, v_t, shear;
};
struct ContactOutcome {
    dem::LinearContact::Result result;
    Vec3 shear;
};

/// Evaluates every case on device 0. Returns false (and leaves `out` empty) without a device.
bool evaluate_on_device(const std::vector<ContactCase>& cases, std::vector<ContactOutcome>& out);

/// The rolling resistance (dem::RollingResistance::evaluate) of one contact.
struct RollingCase {
    Real rolling_friction, normal_stiffness, r_eff, f_n, dt;
    Vec3 n, omega_rel, moment;
};
struct RollingOutcome {
    Vec3 moment;
    Real dissipated;
};
bool evaluate_on_device(const std::vector<RollingCase>& cases, std::vector<RollingOutcome>& out);

/// One step of a parallel bond: its section from the radii, the update, the shear strength and
/// the elastic energy after it; and the volume of particle i (geometry/solid.hpp).
struct BondCase {
    dem::ParallelBond::Params params;
    dem::ParallelBond::State state;
    Real r_i, r_j, dt;
    int dimension;
    Vec3 n, dv, dw;
};
struct BondOutcome {
    dem::ParallelBond::Section section;
    dem::ParallelBond::State state;
    dem::ParallelBond::Break broke;
    Real shear_strength, elastic_energy, volume_i;
};
bool evaluate_on_device(const std::vector<BondCase>& cases, std::vector<BondOutcome>& out);

/// The closest point of a triangle to p (geometry/triangle.hpp).
struct TriangleCase {
    Vec3 p, a, b, c;
};
bool evaluate_on_device(const std::vector<TriangleCase>& cases, std::vector<geometry::ClosestPoint>& out);

/// A friction law's mu at (d, V, sigma) through friction::with_law, as the DEM loops call it:
/// with double inputs (the particle mode) and with float inputs (the contact-mode batch).
struct LawCase {
    Real d, v, sigma;
};
struct LawOutcome {
    Real mu_double, mu_float;
};
bool evaluate_on_device(const friction::FrictionLaw& law, const std::vector<LawCase>& cases, std::vector<LawOutcome>& out);

/// The integrator's functors (dem/integrator.hpp) over a set of particles on the device: the
/// arrays go over, KickDrift and then FinishForces run on every particle, and the arrays come
/// back with each particle's rebuild flag and local-damping work.
struct IntegratorArrays {
    std::vector<Vec3> position, velocity, angular_velocity, force, torque, reference_position;
    std::vector<Real> path_length, mass, inv_mass, inv_inertia;
    std::vector<dem::ClassProperties> classes;
    std::vector<std::int32_t> contact_class;
    std::vector<std::uint8_t> fixed;
    std::vector<char> moved;         // out: KickDrift's result
    std::vector<Real> damping_work;  // out: FinishForces' work, particle by particle
    Vec3 gravity{0, 0, -9.81};
    Real dt = 1e-4, trigger = 1e-6;
    bool planar = false, rotation_frozen = false;
};
/// The same sequence on the host, for comparison.
void integrate_on_host(IntegratorArrays& a);
bool integrate_on_device(IntegratorArrays& a);

/// The contact passes (dem/pair_pass.hpp, dem/wall_pass.hpp) over given particles: on the host
/// particle by particle, on the device one particle a thread, the forces on a pair's partner and
/// the walls' loads added with atomics (so in another order: equal to round-off). Friction laws
/// are left out (their device check is above: the laws queue nothing here, and `queued` says so).
struct ContactPassArrays {
    std::vector<Vec3> position, velocity, angular_velocity;
    std::vector<Real> radius, mass, particle_mu;
    std::vector<std::int32_t> contact_class;
    std::vector<dem::LinearContact::Params> contact_table;  // classes x classes
    std::int32_t classes = 1;
    // The half neighbour list with its springs, and the bonds of listed pairs.
    std::vector<std::int32_t> offsets, partners, entry_bond;
    std::vector<Vec3> shear, rolling;
    std::vector<dem::Bond> bonds;
    std::vector<dem::ParallelBond::Params> bond_params;
    // Walls: planes, and one mesh with candidate triangles per particle.
    std::vector<dem::PlaneView> planes;
    std::vector<Vec3> vertices;
    std::vector<std::array<int, 3>> triangles, triangle_edges;
    int mesh_class = 0;
    std::vector<std::int32_t> cand_offsets, candidates;
    int slots = 8;
    std::vector<std::int64_t> slot_key;  // particles x slots, -1 = free
    std::vector<Vec3> slot_shear, slot_rolling;
    std::vector<Real> slot_overlap;
    std::vector<std::uint8_t> slot_count;
    Real dt = 1e-5, time = 0;
    int dimension = 3;
    bool rolling_enabled = false;
    // Out:
    std::vector<Vec3> force, torque;
    std::vector<dem::WallLoad> wall_loads;  // planes, then the mesh
    Real damping_work = 0, friction_work = 0;
    int breaks = 0, queued = 0, parked = 0;
};
void contact_passes_on_host(ContactPassArrays& a);
bool contact_passes_on_device(ContactPassArrays& a);

/// The neighbour build's kernels (dem/neighbour_pass.hpp) in Solver::rebuild's sequence: the
/// extent, the cells, the cell list by a stable sort, the half list counted, scanned and
/// filled; on the host with the Host policy, on the device with the Device policy. Integer
/// results: equal, entry for entry.
struct NeighbourListArrays {
    std::vector<Vec3> position;
    std::vector<Real> radius;
    Real skin = 0;
    std::vector<std::int32_t> offsets, partners;  // out
};
void neighbour_list_on_host(NeighbourListArrays& a);
bool neighbour_list_on_device(NeighbourListArrays& a);

/// The device policy's for_each, reduce, exclusive_scan and sort_by_key (backend/device.cuh) on
/// known inputs, against the host policies: `ran` is false without a device.
struct PrimitiveCheck {
    bool ran = false;
    std::vector<std::string> mismatches;
};
PrimitiveCheck check_primitives_on_device();

/// The SPH step's passes (sph/passes.hpp) on a solver's state, one after the other in a step's
/// order (the cell keys, Correction, Boundary, ArtificialStress, Rates, Corrector,
/// BoundaryDensity, Predictor; those the settings use): each pass runs on the device and on the
/// host from the same arrays (the host's result is the next pass's input), and every array it
/// may write is compared, integers exactly and reals within `tolerance` of the array's largest
/// magnitude (std::pow, std::exp and the trigonometric functions of the device's math library
/// may differ from the host's in the last place). The solver must have taken a step (its arrays
/// sized). `ran` is false without a device.
struct SphPassCheck {
    bool ran = false;
    int passes = 0;            // passes compared
    double worst = 0;          // the largest difference found, relative as above
    std::vector<std::string> mismatches;
};
SphPassCheck check_sph_passes_on_device(const sph::Solver& solver, double tolerance = 1e-12);

/// An SPH solver's state on device 0, stepped there by the same passes in Solver::step's order,
/// the cells filed on the device too. Results equal the host's to the device math library's
/// last places (then as a flow amplifies them). The host solver is untouched until download().
class SphDevice {
public:
    /// Copies the state over; std::runtime_error without a device or device memory.
    explicit SphDevice(const sph::Solver& solver);
    ~SphDevice();
    SphDevice(const SphDevice&) = delete;
    SphDevice& operator=(const SphDevice&) = delete;

    void step();
    Real time() const;
    std::int64_t steps() const;
    /// Every array a step writes, and the clock, into `solver` (the one this was made from, with
    /// the same particles). Its cell list is not brought back: a host step files its own first.
    void download(sph::Solver& solver) const;
    /// Solver::wall_force on the device (summed in the device's order: equal to round-off).
    Vec3 wall_force(int tag) const;
    /// How many material particles sph::Escaped would remove (the domain [lo, hi]).
    std::size_t escaped(const Vec3& lo, const Vec3& hi) const;

private:
    struct Impl;
    std::unique_ptr<Impl> m;
};

}  // namespace talus::cuda
