#include "talus/sph/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "talus/backend/backend.hpp"
#include "talus/core/binary_io.hpp"

namespace talus::sph {

void Solver::add_fluid(const Vec3& x, Real p) { add_particle(x, 0, isotropic(-p)); }

void Solver::add_particle(const Vec3& x, std::uint8_t mat, const Sym3& sigma) {
    if (m_adding_boundary) throw std::logic_error("sph::Solver: add the material particles before the boundary ones");
    if (mat >= settings.materials.size()) throw std::logic_error("sph::Solver: no such material");
    const Material& m = settings.materials[mat];
    const Real volume = settings.dimension == 2 ? settings.dx * settings.dx : settings.dx * settings.dx * settings.dx;
    const Real p = -sigma.trace() / 3;
    // A fluid gets the density its pressure needs and the mass that density has in a lattice
    // cell: a compressed column on the lattice is then already at its own density and does not
    // settle (rho0 x volume would sink by p / (rho c0^2)). A DP particle's stress does not come
    // from its density: rho0.
    const Real rho = m.has_eos() ? EquationOfState{m.density, settings.c0, settings.linear_eos}.density(p) : m.density;
    position.push_back(x);
    velocity.push_back({});
    density.push_back(rho);
    mass.push_back(rho * volume);
    pressure.push_back(p);
    stress.push_back(m.has_eos() ? isotropic(-p) : sigma);
    plastic_strain.push_back(0);
    material.push_back(mat);
    ++m_fluid;
}

void Solver::add_boundary(const Vec3& x, const Vec3& normal, std::uint8_t tag, int slip) {
    if (tag >= max_boundary_tags) throw std::logic_error("sph::Solver: too many boundaries");
    const bool no_slip = slip < 0 ? settings.no_slip : slip == 1;
    m_wall_no_slip.push_back(no_slip ? 1 : 0);
    boundary_tag.push_back(tag);
    m_tags = std::max(m_tags, tag + 1);
    if (!no_slip && !(norm2(normal) > 0)) throw std::logic_error("sph::Solver: a free-slip boundary particle needs its wall's normal");
    m_adding_boundary = true;
    m_wall_normal.push_back(norm2(normal) > 0 ? (1 / norm(normal)) * normal : normal);
    const Real volume = settings.dimension == 2 ? settings.dx * settings.dx : settings.dx * settings.dx * settings.dx;
    position.push_back(x);
    velocity.push_back({});
    density.push_back(settings.rho0);
    mass.push_back(settings.rho0 * volume);
    pressure.push_back(0);
    stress.push_back({});
    plastic_strain.push_back(0);
    material.push_back(0);
}

void Solver::initialize() {
    const Real h = settings.h();
    m_support = 2 * h;
    if (settings.periodic_length > 0 && settings.periodic_length < 3 * m_support)
        throw std::logic_error("sph::Solver: the periodic length must be at least three kernel supports");
    m_wave = 0;
    m_plastic = m_deviatoric = m_artificial_stress = false;
    for (const Material& m : settings.materials) {
        m_plastic = m_plastic || m.model == Model::drucker_prager;
        m_deviatoric = m_deviatoric || m.model != Model::inviscid;
        m_artificial_stress = m_artificial_stress || (m.model == Model::drucker_prager && settings.artificial_stress > 0);
        if (m.has_eos())
            m_wave = std::max(m_wave, settings.c0);
        else
            m_wave = std::max(m_wave, std::sqrt((m.dp.bulk_modulus + Real(4) / 3 * m.dp.shear_modulus) / m.density));
    }
    m_dt = settings.cfl * h / m_wave;
    // The viscous bound dt <= h^2 / (8 nu) (Morris et al. 1997). A rheological DP fluid's
    // viscosity is capped at the largest the acoustic step resolves unless given: near rest its
    // apparent viscosity tends to (c + p tan phi) m, which would otherwise set the step.
    for (Material& m : settings.materials) {
        if (m.model == Model::newtonian && m.viscosity > 0) m_dt = std::min(m_dt, Real(0.125) * h * h * m.density / m.viscosity);
        if (m.model == Model::rheological_dp) {
            if (m.rdp.max_viscosity <= 0) m.rdp.max_viscosity = Real(0.125) * h * h * m.density / m_dt;
            m_dt = std::min(m_dt, Real(0.125) * h * h * m.density / m.rdp.max_viscosity);
        }
    }
    const std::size_t n = position.size();
    m_drho.assign(n, 0);
    m_accel.assign(m_fluid, Vec3{});
    m_mid_velocity.assign(velocity.begin(), velocity.begin() + static_cast<std::ptrdiff_t>(m_fluid));
    m_wall_force.assign(m_fluid * static_cast<std::size_t>(m_tags), Vec3{});
    m_wall_velocity.assign(n - m_fluid, Vec3{});
    m_boundary_active.assign(n - m_fluid, 0);
    m_stress_rate.assign(m_fluid, Sym3{});
    size_rate_arrays();
    neighbours();
    if (settings.cubic_spline)
        evaluate(CubicSpline{h, settings.dimension});
    else
        evaluate(WendlandC2{h, settings.dimension});
}

void Solver::size_rate_arrays() {
    // Only what the materials use: an inviscid fluid has no deviator and no artificial stress
    // (120 bytes a particle saved).
    m_strain_rate.assign(m_deviatoric ? m_fluid : 0, Sym3{});
    m_spin.assign(m_deviatoric ? m_fluid : 0, Spin{});
    m_artificial.assign(m_artificial_stress ? position.size() : 0, Sym3{});
}

void Solver::size_step_arrays() {
    m_start_density.resize(settings.dynamic_boundary ? position.size() : m_fluid);
    if (m_plastic) m_start_stress.resize(m_fluid);
    if (settings.gradient_correction) m_correction.resize(m_fluid);
}

void Solver::neighbours() {
    // The cells cover the material and a support around it: a boundary particle beyond that
    // cannot be a neighbour of anything and is left out of the cells (a terrain's boundary is
    // mostly such particles, and a grid over all of it would be mostly empty cells). With a
    // periodic x the images need the whole scene.
    const bool all = covers_everything();
    const backend::Host host{settings.threads};
    set_cells_box(backend::reduce(host, all ? position.size() : m_fluid, Box::empty(), PointBox{position.data()}, BoxUnion{}));
    m_cells.file(host, position.size(), CellOfParticle{view()});
    const geometry::CellGrid grid = m_cells.grid();
    m_fluid_cell.assign(grid.cell_count(), 0);
    backend::for_each(backend::Serial{}, m_fluid, MarkMaterialCells{grid, position.data(), m_fluid_cell.data()});
}

void Solver::set_cells_box(Box box) {
    if (!covers_everything()) {
        const Vec3 margin{m_support, m_support, m_support};
        box.lo -= margin;
        box.hi += margin;
    }
    m_cells_lo = box.lo;
    m_cells_hi = box.hi;
    m_cells.set_grid(geometry::grid_for_points(box.lo, box.hi, m_support / cell_reach, position.size(), settings.dimension));
}

template <class K>
void Solver::evaluate(const K& kernel) {
    const backend::Host host{settings.threads};
    if (settings.gradient_correction) m_correction.resize(m_fluid);
    const StepView v = view();
    if (settings.gradient_correction) backend::for_each(host, m_fluid, Correction<K>{v, kernel});
    backend::for_each(host, position.size() - m_fluid, Boundary<K>{v, kernel});
    if (m_artificial_stress) backend::for_each(host, position.size(), ArtificialStress{v});
    backend::for_each(host, m_fluid, Rates<K>{v, kernel});
}

void Solver::step() {
    // Midpoint predictor-corrector with one evaluation a step: half drift of the positions, and
    // half steps of velocity, density and DP stress by the last rates; the rates there (the
    // velocity gradient from the mid-step velocity: from v_n, the stress-velocity coupling of an
    // elastic solid is forward Euler, which amplifies its waves); kick, half drift; then each
    // material's stress for the step's end.
    const Real dt = m_dt, half = 0.5 * dt;
    const backend::Host host{settings.threads};
    const bool dbc = settings.dynamic_boundary;
    const std::size_t evolving = dbc ? position.size() : m_fluid;                                      // particles whose density follows continuity
    m_start_density.assign(density.begin(), density.begin() + static_cast<std::ptrdiff_t>(evolving));  // kept: no allocation a step
    if (dbc) boundary_density(half);
    if (m_plastic)  // only Drucker-Prager integrates its stress from the step's start
        m_start_stress.assign(stress.begin(), stress.begin() + static_cast<std::ptrdiff_t>(m_fluid));
    backend::for_each(host, m_fluid, Predictor{view()});
    neighbours();
    if (settings.cubic_spline)
        evaluate(CubicSpline{settings.h(), settings.dimension});
    else
        evaluate(WendlandC2{settings.h(), settings.dimension});
    backend::for_each(host, m_fluid, Corrector{view()});
    if (dbc) boundary_density(dt);
    m_time += dt;
    ++m_steps;
}

void Solver::boundary_density(Real dt) {
    backend::for_each(backend::Host{settings.threads}, position.size() - m_fluid, BoundaryDensity{view(), dt});
}

Vec3 Solver::wall_force(int tag) const {
    const std::size_t tags = static_cast<std::size_t>(m_tags);
    if (tag >= m_tags) return {};
    return backend::reduce(
        backend::Host{settings.threads}, m_fluid, Vec3{}, [&](std::size_t i) { return m_wall_force[i * tags + static_cast<std::size_t>(tag)]; },
        [](const Vec3& a, const Vec3& b) { return a + b; });
}

namespace {

constexpr char state_magic[8] = {'t', 'a', 'l', 'u', 's', 'S', 'P', 'A'};

}  // namespace

void Solver::remove(const std::vector<std::uint8_t>& keep) {
    if (keep.size() != m_fluid) throw std::logic_error("sph::Solver::remove: one flag per material particle");
    // The arrays of every particle hold the boundary ones after the material: those stay.
    std::vector<std::uint8_t> all(keep);
    all.resize(position.size(), 1);
    keep_where(position, all);
    keep_where(velocity, all);
    keep_where(density, all);
    keep_where(mass, all);
    keep_where(pressure, all);
    keep_where(stress, all);
    keep_where(plastic_strain, all);
    keep_where(material, all);
    keep_where(m_drho, all);
    keep_where(m_artificial, all);
    keep_where(m_accel, keep);
    keep_where(m_mid_velocity, keep);
    keep_where(m_strain_rate, keep);
    keep_where(m_stress_rate, keep);
    keep_where(m_spin, keep);
    keep_where(m_wall_force, keep, static_cast<std::size_t>(m_tags));
    keep_where(m_correction, keep);
    m_fluid = static_cast<std::size_t>(std::count(keep.begin(), keep.end(), std::uint8_t{1}));
}

void Solver::save(std::ostream& out) const {
    out.write(state_magic, sizeof state_magic);
    write_value(out, static_cast<std::uint64_t>(m_fluid));
    write_value(out, m_time);
    write_value(out, m_dt);
    write_value(out, m_steps);
    write_vector(out, position);
    write_vector(out, velocity);
    write_vector(out, density);
    write_vector(out, mass);
    write_vector(out, pressure);
    write_vector(out, stress);
    write_vector(out, plastic_strain);
    write_vector(out, material);
    write_vector(out, m_drho);
    write_vector(out, m_accel);
    write_vector(out, m_stress_rate);
    write_vector(out, m_wall_force);
}

void Solver::load(std::istream& in) {
    char magic[sizeof state_magic] = {};
    in.read(magic, sizeof magic);
    if (!in || !std::equal(magic, magic + sizeof magic, state_magic)) throw std::runtime_error("not an SPH state (talusSPA)");
    std::uint64_t fluid = 0;
    const std::string header = "the SPH state's header";
    read_value(in, fluid, header);
    read_value(in, m_time, header);
    read_value(in, m_dt, header);
    read_value(in, m_steps, header);
    if (!(m_dt > 0)) throw std::runtime_error("the SPH state's time step is not positive");
    const std::size_t boundary = position.size() - m_fluid;
    read_vector(in, position, "the SPH state\'s positions");
    read_vector(in, velocity, "the SPH state\'s velocities");
    read_vector(in, density, "the SPH state\'s densities");
    read_vector(in, mass, "the SPH state\'s masses");
    read_vector(in, pressure, "the SPH state\'s pressures");
    read_vector(in, stress, "the SPH state\'s stresses");
    read_vector(in, plastic_strain, "the SPH state\'s plastic strains");
    read_vector(in, material, "the SPH state\'s materials");
    read_vector(in, m_drho, "the SPH state\'s density rates");
    read_vector(in, m_accel, "the SPH state\'s accelerations");
    read_vector(in, m_stress_rate, "the SPH state\'s stress rates");
    read_vector(in, m_wall_force, "the SPH state\'s boundary forces");
    m_fluid = fluid;
    const std::size_t n = m_fluid + boundary;
    if (position.size() != n || velocity.size() != n || density.size() != n || mass.size() != n || pressure.size() != n || stress.size() != n ||
        plastic_strain.size() != n || material.size() != n || m_drho.size() != n || m_accel.size() != m_fluid || m_stress_rate.size() != m_fluid ||
        m_wall_force.size() != m_fluid * static_cast<std::size_t>(m_tags))
        throw std::runtime_error("the SPH state does not match the scenario's boundaries");
    m_mid_velocity.assign(m_fluid, Vec3{});
    size_rate_arrays();
    m_correction.clear();
}

}  // namespace talus::sph
