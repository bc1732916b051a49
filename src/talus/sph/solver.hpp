#pragma once
// The weakly compressible SPH step (docs/sph.md): material particles and fixed dummy boundary
// particles; continuity with delta-SPH density diffusion (seed 004 Eq. 3, Fourtakas et al.'s
// psi); momentum with the full Cauchy stress (Eq. 4), Monaghan's artificial viscosity and, for
// Drucker-Prager, Gray et al.'s artificial stress; each material's stress from its rheology
// (rheology.hpp): the equation of state's pressure for the fluids (inviscid, Newtonian,
// rheological DP with a deviator 2 eta e'), Bui et al.'s (2008) elastoplastic update for DP. The
// boundary particles' stress and velocity are extrapolated from the material (Adami et al.
// 2012); a symplectic (position Verlet) step. sph::Engine puts it behind the engine seam.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iosfwd>
#include <vector>

#include "talus/core/vec3.hpp"
#include "talus/geometry/cell_list.hpp"
#include "talus/sph/equation_of_state.hpp"
#include "talus/sph/kernel.hpp"
#include "talus/sph/rheology.hpp"

namespace talus::sph {

enum class Model : std::uint8_t { inviscid, newtonian, drucker_prager, rheological_dp };

struct Material {
    Model model = Model::inviscid;
    Real density = 1000;     // reference density rho0 [kg/m3]
    Real viscosity = 0;      // newtonian [Pa s]
    DruckerPrager dp;        // drucker_prager
    RheologicalDP rdp;       // rheological_dp (max_viscosity 0: the largest the step resolves)
    Real wall_friction = 0;  // Coulomb coefficient against no-slip boundaries (the engine: tan phi for DP)
    bool has_eos() const { return model != Model::drucker_prager; }
};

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

/// A material's equation of state: p(rho) and rho(p) with the shared sound speed.
struct EquationOfState {
    Real rho0 = 1000, c0 = 10;
    bool linear = false;
    TALUS_HD Real pressure(Real rho) const { return linear ? LinearEquation{rho0, c0}.pressure(rho) : TaitEquation{rho0, c0, 7}.pressure(rho); }
    TALUS_HD Real density(Real p) const { return linear ? LinearEquation{rho0, c0}.density(p) : TaitEquation{rho0, c0, 7}.density(p); }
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
    static constexpr int max_boundary_tags = 16;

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

private:
    template <class K>
    void evaluate(const K& kernel);  // boundary state and rates at the current state
    /// The cells are half a support wide (at least): the support around x lies within two of
    /// x's cell on every side. Against cells a support wide and one on every side, that scans
    /// (5/2)^3 = 15.6 instead of 3^3 = 27 support-cubed volumes for the same neighbours.
    static constexpr int cell_reach = 2;
    /// The runs of cell slots around x (and around its periodic images): row q holds the items
    /// cells.items[begin[q], end[q]), at position[j] - image[q] from x.
    struct Rows {
        static constexpr int max = 3 * 25;
        int count = 0;
        std::int32_t begin[max], end[max];
        Vec3 image[max];
    };
    void rows_near(const geometry::CellView& cells, const Vec3& x, Rows& rows) const {
        auto add = [&](const Vec3& at, const Vec3& image) {
            const std::array<int, 3> c = cells.grid.coordinates(at);
            const int r = cell_reach, i0 = std::max(0, c[0] - r), i1 = std::min(cells.grid.cells_along(0) - 1, c[0] + r);
            for (int k = std::max(0, c[2] - r); k <= std::min(cells.grid.cells_along(2) - 1, c[2] + r); ++k)
                for (int j = std::max(0, c[1] - r); j <= std::min(cells.grid.cells_along(1) - 1, c[1] + r); ++j) {
                    rows.begin[rows.count] = cells.start[cells.grid.index(i0, j, k)];
                    rows.end[rows.count] = cells.start[cells.grid.index(i1, j, k) + 1];
                    rows.image[rows.count] = image;
                    ++rows.count;
                }
        };
        rows.count = 0;
        add(x, Vec3{});
        const Real length = settings.periodic_length;
        if (length <= 0) return;
        const Real from_start = x.x - settings.periodic_origin;
        if (from_start < m_support) add(x + Vec3{length, 0, 0}, Vec3{length, 0, 0});
        if (length - from_start < m_support) add(x - Vec3{length, 0, 0}, Vec3{-length, 0, 0});
    }
    void wrap(Vec3& x) const {
        const Real length = settings.periodic_length;
        if (length <= 0) return;
        x.x -= length * std::floor((x.x - settings.periodic_origin) / length);
    }
    void neighbours();
    void size_rate_arrays();  // strain rate, spin and artificial stress, for the materials that use them
    bool near_material(const Vec3& x) const;  // material particles in the cells around x (a support or closer: maybe)
    bool in_cells(const Vec3& x) const {      // within the box the cells cover
        return x.x >= m_cells_lo.x && x.x <= m_cells_hi.x && x.y >= m_cells_lo.y && x.y <= m_cells_hi.y && x.z >= m_cells_lo.z && x.z <= m_cells_hi.z;
    }
    EquationOfState eos(std::uint8_t mat) const { return {settings.materials[mat].density, settings.c0, settings.linear_eos}; }
    void update_stress(std::size_t i, Real dt);  // from the step's strain rate and spin
    void boundary_density(Real dt);              // DBC: from the step's start by the last density rates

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
