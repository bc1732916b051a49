#pragma once
// The weakly compressible SPH step (docs/sph.md), for the engine of issue 20 to drive: fluid
// particles and fixed dummy boundary particles, the continuity equation with delta-SPH density
// diffusion (Molteni and Colagrossi 2009), the momentum equation with pressure and Monaghan's
// artificial viscosity, the boundary particles' pressure extrapolated from the fluid (Adami et
// al. 2012), Tait's equation of state and a symplectic (position Verlet) step: the inviscid
// core that the hydrostatic tank validates. The rheologies' stresses (rheology.hpp) join the
// momentum equation next, and sph::Engine puts it behind the engine seam.
#include <array>
#include <cstdint>
#include <vector>

#include "talus/core/vec3.hpp"
#include "talus/geometry/cell_list.hpp"
#include "talus/sph/equation_of_state.hpp"
#include "talus/sph/kernel.hpp"

namespace talus::sph {

struct Settings {
    int dimension = 3;
    Real dx = 0.1;                // particle spacing [m]
    Real h_over_dx = 1.35;        // the seed's
    Real rho0 = 1000;             // reference density [kg/m3]
    Real c0 = 20;                 // reference sound speed [m/s]
    Real delta = 0.1;             // delta-SPH coefficient
    Real alpha = 0.1;             // Monaghan's artificial viscosity
    Real cfl = 0.2;               // dt = cfl h / (c0 + max speed)
    bool gradient_correction = true;  // the pressure gradient through L_i = (sum_j V_j grad W_ij x_ji^T)^-1
    Vec3 gravity{0, 0, -9.81};
    int threads = 1;
    Real h() const { return h_over_dx * dx; }
};

class Solver {
public:
    explicit Solver(const Settings& s) : settings(s) {}

    Settings settings;
    // Particles: fluid first, then boundary (fixed), in the order added.
    std::vector<Vec3> position, velocity;
    std::vector<Real> density, mass, pressure;
    std::size_t fluid_count() const { return m_fluid; }

    /// A fluid particle at rest whose density holds pressure p (a hydrostatic start).
    void add_fluid(const Vec3& x, Real p = 0);
    /// A fixed dummy boundary particle (its pressure follows the fluid's each step).
    void add_boundary(const Vec3& x);

    void initialize();
    void step();
    Real time() const { return m_time; }
    Real dt() const { return m_dt; }

private:
    void neighbours();
    void boundary_pressure();
    void rates();  // drho/dt and dv/dt of the fluid at the current state
    void corrections();  // each fluid particle's L_i

    std::size_t m_fluid = 0;
    bool m_adding_boundary = false;
    Real m_time = 0, m_dt = 0;
    TaitEquation m_eos;
    WendlandC2 m_kernel;
    geometry::CellList m_cells;
    std::vector<Real> m_drho, m_start_density;
    std::vector<Vec3> m_accel;
    std::vector<std::array<Real, 9>> m_correction;  // row-major L_i
};

}  // namespace talus::sph
