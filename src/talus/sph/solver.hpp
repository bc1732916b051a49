#pragma once
// The weakly compressible SPH step (docs/sph.md): material particles and fixed dummy boundary
// particles; continuity with delta-SPH density diffusion (seed 004 Eq. 3, Fourtakas et al.'s
// psi); momentum with the full Cauchy stress (Eq. 4), Monaghan's artificial viscosity and, for
// Drucker-Prager, Gray et al.'s artificial stress; each material's stress from its rheology
// (rheology.hpp): the equation of state's pressure for the fluids (inviscid, Newtonian,
// rheological DP with a deviator 2 eta e'), Bui et al.'s (2008) elastoplastic update for DP. The
// boundary particles' stress and velocity are extrapolated from the material (Adami et al.
// 2012); a midpoint predictor-corrector step. The particle passes are TALUS_HD functors
// (passes.hpp), run here on the host; sph::Engine puts the solver behind the engine seam.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iosfwd>
#include <utility>
#include <vector>

#include "talus/core/vec3.hpp"
#include "talus/geometry/cell_list.hpp"
#include "talus/sph/passes.hpp"

namespace talus::cuda {
class SphDevice;
}

namespace talus::sph {

struct Settings {
    int dimension = 3;
    Real dx = 0.1;                    // particle spacing [m]
    Real h_over_dx = 1.35;            // the seed's
    bool cubic_spline = false;        // else Wendland C2
    Real rho0 = 1000;                 // the boundary particles' reference density [kg/m3]
    Real c0 = 20;                     // the equation of state's sound speed [m/s]
    bool linear_eos = false;          // else Tait's (gamma = 7)
    Real delta = 0.1;                 // delta-SPH coefficient
    Real alpha = 0.1;                 // Monaghan's artificial viscosity
    Real artificial_stress = 0.3;     // epsilon of Gray et al. (2001), for drucker_prager (0: none)
    Real cfl = 0.2;                   // dt = cfl h / c, c the fastest wave of any material
    bool no_slip = true;              // boundary particles mirror the material's velocity (free slip: its normal part only)
    bool gradient_correction = true;  // stress divergence and velocity gradient through L_i = (sum_j V_j grad W_ij x_ji^T)^-1
    // Dynamic boundary particles (Crespo et al. 2007, DualSPHysics' DBC): their density follows
    // continuity and their pressure the equation of state, instead of the extrapolation from the
    // material (Adami et al. 2012). For fluids; a wall in DBC carries no shear stress.
    bool dynamic_boundary = false;
    std::vector<Material> materials{Material{}};
    Real periodic_length = 0;  // > 0: x is periodic over [periodic_origin, periodic_origin + periodic_length)
    Real periodic_origin = 0;
    Vec3 gravity{0, 0, -9.81};
    int threads = 1;
    Real h() const { return h_over_dx * dx; }
};

/// Keeps the entries of v (`per` values each) whose flag in `keep` is set, in order. A vector not
/// yet sized for keep (a rate array before initialize()) is left alone.
template <class T>
void keep_where(std::vector<T>& v, const std::vector<std::uint8_t>& keep, std::size_t per = 1) {
    if (v.size() != keep.size() * per) return;
    std::size_t out = 0;
    for (std::size_t i = 0; i < keep.size(); ++i)
        if (keep[i]) {
            for (std::size_t k = 0; k < per; ++k) v[out * per + k] = v[i * per + k];
            ++out;
        }
    v.resize(out * per);
}

class Solver {
public:
    explicit Solver(const Settings& s) : settings(s) {}

    Settings settings;
    // Particles: material first, then boundary (fixed), in the order added.
    std::vector<Vec3> position, velocity;
    std::vector<Real> density, mass, pressure;
    std::vector<Sym3> stress;          // Cauchy stress, positive in tension [Pa]
    std::vector<Real> plastic_strain;  // DP: accumulated plastic multiplier
    std::vector<std::uint8_t> material;
    std::vector<std::uint8_t> boundary_tag;  // per boundary particle: which wall or terrain it makes
    std::size_t fluid_count() const { return m_fluid; }
    static constexpr int max_boundary_tags = sph::max_boundary_tags;

    /// A fluid particle at rest whose density holds pressure p (a hydrostatic start), material 0.
    void add_fluid(const Vec3& x, Real p = 0);
    /// A material particle at rest with initial stress sigma (geostatic starts): for a fluid its
    /// density is the equation of state's at p = -tr(sigma) / 3, and its deviator is dropped.
    void add_particle(const Vec3& x, std::uint8_t mat, const Sym3& sigma);
    /// A fixed dummy boundary particle (its stress follows the material's each step); `normal`,
    /// the wall's unit normal there (toward the material), is needed for free slip; `tag` says
    /// which boundary it makes (for the force on each); `slip` overrides settings.no_slip for it
    /// (1: no-slip, 0: free slip, -1: the setting).
    void add_boundary(const Vec3& x, const Vec3& normal = {}, std::uint8_t tag = 0, int slip = -1);

    void initialize();
    void step();
    Real time() const { return m_time; }
    Real dt() const { return m_dt; }
    std::int64_t steps() const { return m_steps; }
    /// The fastest wave the step resolves [m/s]: c0 for fluids, sqrt((K + 4G/3) / rho0) for DP.
    Real wave_speed() const { return m_wave; }
    /// The force the boundary particles of `tag` put on the material in the last rate
    /// evaluation (the step's midpoint) [N], summed in a fixed order.
    Vec3 wall_force(int tag) const;
    /// Each material particle's acceleration in the last rate evaluation [m/s2].
    const std::vector<Vec3>& acceleration() const { return m_accel; }
    /// Removes the material particles with keep[i] == 0, from every per-particle array (before
    /// initialize() too, while the scene is built).
    void remove(const std::vector<std::uint8_t>& keep);
    /// Everything the next step depends on, bit for bit; load() after initialize().
    void save(std::ostream& out) const;
    void load(std::istream& in);

    /// The passes' view (passes.hpp) of this solver's constants and arrays, each array's pointer
    /// from place(name, vector): its own memory for the host step (view()), a device copy's for
    /// the CUDA step and check (backend/cuda/sph.cu). Sized as the last step left them.
    template <class Place>
    StepView view(Place&& place) {
        StepView v{};
        v.materials = place("materials", std::as_const(settings.materials));
        v.dimension = settings.dimension;
        v.dx = settings.dx;
        v.h = settings.h();
        v.support = m_support;
        v.c0 = settings.c0;
        v.wave = m_wave;
        v.delta = settings.delta;
        v.alpha = settings.alpha;
        v.artificial_epsilon = settings.artificial_stress;
        v.rho0 = settings.rho0;
        v.dt = m_dt;
        v.gravity = settings.gravity;
        v.linear_eos = settings.linear_eos;
        v.dynamic_boundary = settings.dynamic_boundary;
        v.gradient_correction = settings.gradient_correction;
        v.deviatoric = m_deviatoric;
        v.artificial = m_artificial_stress;
        v.tags = m_tags;
        v.periodic_length = settings.periodic_length;
        v.periodic_origin = settings.periodic_origin;
        v.cells = {m_cells.grid(), place("cell_start", m_cells.starts()), place("cell_items", m_cells.items())};
        v.cells_lo = m_cells_lo;
        v.cells_hi = m_cells_hi;
        v.fluid_cell = place("fluid_cell", std::as_const(m_fluid_cell));
        v.fluid = m_fluid;
        v.count = position.size();
        v.position = place("position", position);
        v.velocity = place("velocity", velocity);
        v.density = place("density", density);
        v.mass = place("mass", std::as_const(mass));
        v.pressure = place("pressure", pressure);
        v.stress = place("stress", stress);
        v.plastic_strain = place("plastic_strain", plastic_strain);
        v.material = place("material", std::as_const(material));
        v.drho = place("drho", m_drho);
        v.start_density = place("start_density", m_start_density);
        v.artificial_stress_over_rho2 = place("artificial_stress_over_rho2", m_artificial);
        v.accel = place("accel", m_accel);
        v.mid_velocity = place("mid_velocity", m_mid_velocity);
        v.wall_force = place("wall_force", m_wall_force);
        v.strain_rate = place("strain_rate", m_strain_rate);
        v.spin = place("spin", m_spin);
        v.start_stress = place("start_stress", m_start_stress);
        v.stress_rate = place("stress_rate", m_stress_rate);
        v.correction = place("correction", m_correction);
        v.boundary_tag = place("boundary_tag", std::as_const(boundary_tag));
        v.wall_normal = place("wall_normal", std::as_const(m_wall_normal));
        v.wall_no_slip = place("wall_no_slip", std::as_const(m_wall_no_slip));
        v.boundary_active = place("boundary_active", m_boundary_active);
        v.wall_velocity = place("wall_velocity", m_wall_velocity);
        return v;
    }

private:
    friend class cuda::SphDevice;  // steps this solver's state on a CUDA device
    template <class K>
    void evaluate(const K& kernel);  // boundary state and rates at the current state
    StepView view() {  // over this solver's own arrays
        return view([](const char*, auto& a) { return a.data(); });
    }
    void neighbours();
    /// The cells over the box of the points filed (the material, or everything where
    /// covers_everything()) and a support around it.
    void set_cells_box(Box box);
    bool covers_everything() const { return m_fluid == 0 || settings.periodic_length > 0; }
    void size_step_arrays();  // the step's start and L_i, as a step leaves them (the device step's upload)
    void size_rate_arrays();  // strain rate, spin and artificial stress, for the materials that use them
    void boundary_density(Real dt);  // DBC: from the step's start by the last density rates

    std::size_t m_fluid = 0;
    bool m_adding_boundary = false;
    Real m_time = 0, m_dt = 0, m_wave = 0;
    std::int64_t m_steps = 0;
    bool m_plastic = false;            // a drucker_prager material is present
    bool m_deviatoric = false;         // a material with a deviatoric stress (anything but inviscid)
    bool m_artificial_stress = false;  // Gray et al.'s term is on (drucker_prager)
    int m_tags = 1;
    Real m_support = 0;
    geometry::CellList m_cells;
    Vec3 m_cells_lo, m_cells_hi;                  // the box the cells cover: the material and a support around it
    std::vector<Real> m_drho, m_start_density;    // density rates of every particle; the step's start (material, and boundary with DBC)
    std::vector<std::uint8_t> m_boundary_active;  // per boundary particle: material in the cells around it this step
    std::vector<std::uint8_t> m_fluid_cell;       // per cell: material particles in it (boundary particles far from any are skipped)
    std::vector<Vec3> m_accel;
    std::vector<Vec3> m_wall_force;     // per material particle and boundary tag
    std::vector<Vec3> m_mid_velocity;   // the velocity the rates see: v + dt/2 a of the last rates
    std::vector<Vec3> m_wall_velocity;  // boundary particles: the velocity the velocity gradient sees
    std::vector<Vec3> m_wall_normal;
    std::vector<std::uint8_t> m_wall_no_slip;
    std::vector<Sym3> m_strain_rate, m_start_stress, m_stress_rate, m_artificial;
    std::vector<Spin> m_spin;
    std::vector<std::array<Real, 9>> m_correction;  // row-major L_i
};

}  // namespace talus::sph
