#include "talus/scenario/build.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <map>
#include <numbers>
#include <omp.h>
#include <unordered_map>

#include "talus/core/error.hpp"
#include "talus/core/rng.hpp"
#include "talus/geometry/mesh.hpp"
#include "talus/terrain/heightfield.hpp"
#include "talus/terrain/raster.hpp"

namespace talus::scenario {

using dem::LinearContact;

int resolve_threads(int cli_threads, int scenario_threads) {
    if (cli_threads > 0) return cli_threads;
    if (scenario_threads > 0) return scenario_threads;
    return std::max(1, omp_get_num_procs());
}

namespace {

struct NewParticle {
    Vec3 position, velocity, angular_velocity;
    Real radius;
    int material, group;
    bool fixed;
};

Real sphere_volume(Real r, int dim) {
    return dim == 2 ? std::numbers::pi * r * r : 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

/// Whether a particle lies inside the region; in 2D only x and z count (disks in the x-z plane).
bool inside(const RegionSpec& g, const Vec3& p, Real r, int dim) {
    if (dim == 3) return g.contains(p, r);
    RegionSpec flat = g;
    if (g.kind == "sphere") flat.center.y = p.y;
    else { flat.min.y = p.y - r; flat.max.y = p.y + r; }
    return flat.contains(p, r);
}

/// Lattice sites inside the region, x fastest, then y, then z (the benchmark's id order).
void fill_lattice(const BodySpec& b, int dim, std::uint64_t seed, std::vector<NewParticle>& out, int mat, int grp) {
    const FillSpec& f = b.fill;
    const Real r = f.radius;
    const Vec3 lo = b.region.lower(), hi = b.region.upper();
    std::vector<Vec3> sites;
    const auto count = [](Real extent, Real step) { return std::max(0, static_cast<int>(std::floor(extent / step + 1e-9))); };
    if (f.packing == "cubic") {
        const Real s = f.spacing.value_or(2 * r);
        const int nx = count(hi.x - lo.x, s), ny = dim == 2 ? 1 : count(hi.y - lo.y, s), nz = count(hi.z - lo.z, s);
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i)
                    sites.push_back({lo.x + (i + 0.5) * s, dim == 2 ? 0.0 : lo.y + (j + 0.5) * s, lo.z + (k + 0.5) * s});
    } else {
        // Hexagonal close packing (ABAB layers); in 2D a hexagonal arrangement of disks in x-z.
        const Real d = f.spacing.value_or(2 * r);
        const Real a = d / 2;
        if (dim == 2) {
            const Real dz = std::sqrt(3.0) * a;
            const int nz = count(hi.z - lo.z - d, dz) + 1;
            for (int k = 0; k < nz; ++k) {
                const Real off = (k % 2) * a;
                const int nx = count(hi.x - lo.x - off, d);
                for (int i = 0; i < nx; ++i) sites.push_back({lo.x + a + off + i * d, 0.0, lo.z + a + k * dz});
            }
        } else {
            const Real dy = std::sqrt(3.0) * a, layer = std::sqrt(2.0 / 3.0) * d;
            const int nz = count(hi.z - lo.z - d, layer) + 1;
            for (int k = 0; k < nz; ++k) {
                const Real yoff = (k % 2) * dy / 3, xoff_layer = (k % 2) * a;
                const int ny = count(hi.y - lo.y - d - yoff, dy) + 1;
                for (int j = 0; j < ny; ++j) {
                    const Real xoff = std::fmod(xoff_layer + (j % 2) * a, d);
                    const int nx = count(hi.x - lo.x - xoff, d);
                    for (int i = 0; i < nx; ++i)
                        sites.push_back({lo.x + a + xoff + i * d, lo.y + a + yoff + j * dy, lo.z + a + k * layer});
                }
            }
        }
    }
    Rng rng(seed);
    Lcg64 lcg(seed);
    const bool use_lcg = f.jitter_generator == "lcg64";
    for (const Vec3& s : sites) {
        if (!inside(b.region, s, r, dim)) continue;
        Vec3 p = s;
        if (f.jitter > 0) {
            for (int k = 0; k < 3; ++k) {
                const double u = use_lcg ? lcg.uniform() : rng.uniform();
                p[k] += (2 * u - 1) * f.jitter;
            }
            if (dim == 2) p.y = 0;
        }
        out.push_back({p, b.velocity, {}, r, mat, grp, false});
    }
}

/// Random sequential addition of non-overlapping spheres, largest first, until the target solid
/// fraction (1 - porosity) or count is reached or the region is jammed.
void fill_random(const BodySpec& b, int dim, std::uint64_t seed, std::vector<NewParticle>& out, int mat, int grp) {
    const FillSpec& f = b.fill;
    Rng rng(seed);
    const Vec3 lo = b.region.lower(), hi = b.region.upper();
    Real region_volume = b.region.volume();
    if (dim == 2) region_volume = (hi.x - lo.x) * (hi.z - lo.z);
    const Real target_volume = (1 - f.porosity) * region_volume;
    std::vector<Real> radii;
    const Real mean_r = 0.5 * (f.radius_min + f.radius_max);
    const auto target_count = f.count ? static_cast<std::size_t>(*f.count)
                                      : static_cast<std::size_t>(1.2 * target_volume / sphere_volume(mean_r, dim)) + 1;
    Real vol = 0;
    while (radii.size() < target_count && (f.count || vol < target_volume)) {
        radii.push_back(rng.uniform(f.radius_min, f.radius_max));
        vol += sphere_volume(radii.back(), dim);
    }
    std::sort(radii.begin(), radii.end(), std::greater<>());
    const Real cell = 2 * f.radius_max;
    std::unordered_map<std::int64_t, std::vector<std::size_t>> grid;
    auto key = [&](int i, int j, int k) { return (static_cast<std::int64_t>(i) * 1000003 + j) * 1000003 + k; };
    for (Real r : radii) {
        for (int attempt = 0; attempt < 2000; ++attempt) {
            Vec3 p{rng.uniform(lo.x + r, hi.x - r), dim == 2 ? 0.0 : rng.uniform(lo.y + r, hi.y - r), rng.uniform(lo.z + r, hi.z - r)};
            if (!inside(b.region, p, r, dim)) continue;
            const int ci = static_cast<int>(std::floor(p.x / cell)), cj = static_cast<int>(std::floor(p.y / cell)),
                      ck = static_cast<int>(std::floor(p.z / cell));
            bool free = true;
            for (int di = -1; di <= 1 && free; ++di)
                for (int dj = -1; dj <= 1 && free; ++dj)
                    for (int dk = -1; dk <= 1 && free; ++dk) {
                        auto it = grid.find(key(ci + di, cj + dj, ck + dk));
                        if (it == grid.end()) continue;
                        for (std::size_t q : it->second) {
                            const Real rs = r + out[q].radius;
                            if (norm2(out[q].position - p) < rs * rs) { free = false; break; }
                        }
                    }
            if (!free) continue;
            grid[key(ci, cj, ck)].push_back(out.size());
            out.push_back({p, b.velocity, {}, r, mat, grp, false});
            break;
        }
    }
}

Real series(Real a, Real b) { return a * b / (a + b); }

}  // namespace

BuiltSimulation build_simulation(const Scenario& sc, int threads) {
    BuiltSimulation built;
    dem::Solver& solver = built.solver;
    const int dim = sc.simulation.dimension;
    solver.settings.dimension = dim;
    solver.settings.gravity = sc.simulation.gravity;
    if (dim == 2) solver.settings.gravity.y = 0;
    solver.settings.threads = threads;
    solver.settings.skin = sc.simulation.skin.value_or(0);

    std::map<std::string, int> material_index, group_index;
    for (const auto& m : sc.materials) {
        material_index[m.name] = static_cast<int>(built.material_names.size());
        built.material_names.push_back(m.name);
    }
    auto group_of = [&](const std::string& g) {
        auto [it, inserted] = group_index.try_emplace(g, static_cast<int>(built.group_names.size()));
        if (inserted) built.group_names.push_back(g);
        return it->second;
    };
    // Contact classes: one per (material, group) in use.
    std::map<std::pair<int, int>, int> class_index;
    std::vector<std::pair<int, int>> class_key;
    auto class_of = [&](int mat, int grp) {
        auto [it, inserted] = class_index.try_emplace({mat, grp}, static_cast<int>(class_key.size()));
        if (inserted) class_key.push_back({mat, grp});
        return it->second;
    };

    // Particles.
    std::vector<NewParticle> created;
    for (std::size_t bi = 0; bi < sc.bodies.size(); ++bi) {
        const BodySpec& b = sc.bodies[bi];
        const int mat = material_index.at(b.material), grp = group_of(b.group);
        const std::size_t before = created.size();
        const auto seed = static_cast<std::uint64_t>(b.fill.jitter_seed ? b.fill.jitter_seed : sc.simulation.seed * 1000003 + static_cast<std::int64_t>(bi));
        if (b.fill.kind == "lattice") fill_lattice(b, dim, seed, created, mat, grp);
        else fill_random(b, dim, seed, created, mat, grp);
        BodyReport rep;
        rep.name = b.name;
        rep.particles = created.size() - before;
        const Vec3 lo = b.region.lower(), hi = b.region.upper();
        rep.region_volume = dim == 2 ? (b.region.kind == "sphere" ? std::numbers::pi * b.region.radius * b.region.radius
                                                                   : (hi.x - lo.x) * (hi.z - lo.z))
                                     : b.region.volume();
        for (std::size_t i = before; i < created.size(); ++i) rep.particle_volume += sphere_volume(created[i].radius, dim);
        rep.porosity = rep.region_volume > 0 ? 1 - rep.particle_volume / rep.region_volume : 0;
        if (rep.particles == 0) {
            throw InputError(Diagnostic{sc.file.string(), b.line, 1, fmt::format("body[{}]", bi),
                                        "the fill placed no particles in the region; expected a region larger than one particle"});
        }
        built.bodies.push_back(rep);
    }
    for (const auto& p : sc.particles) {
        Vec3 pos = p.position;
        if (dim == 2) pos.y = 0;
        created.push_back({pos, p.velocity, p.angular_velocity, p.radius, material_index.at(p.material), group_of(p.group), p.fixed});
    }

    dem::Particles& P = solver.particles;
    P.resize(created.size());
    for (std::size_t i = 0; i < created.size(); ++i) {
        const NewParticle& c = created[i];
        const MaterialSpec& m = sc.materials[static_cast<std::size_t>(c.material)];
        const Real r = c.radius;
        const Real mass = m.density * sphere_volume(r, dim);
        const Real inertia = (dim == 2 ? 0.5 : 0.4) * mass * r * r;
        P.position[i] = P.initial_position[i] = c.position;
        P.velocity[i] = c.velocity;
        P.angular_velocity[i] = c.angular_velocity;
        if (dim == 2) {
            P.velocity[i].y = 0;
            P.angular_velocity[i].x = P.angular_velocity[i].z = 0;
        }
        P.radius[i] = r;
        P.mass[i] = mass;
        P.inertia[i] = inertia;
        P.fixed[i] = c.fixed ? (dem::fixed_translation | dem::fixed_rotation) : dem::fixed_none;
        P.inv_mass[i] = c.fixed ? 0 : 1 / mass;
        P.inv_inertia[i] = c.fixed ? 0 : 1 / inertia;
        P.material[i] = c.material;
        P.group[i] = c.group;
        P.contact_class[i] = class_of(c.material, c.group);
        P.id[i] = static_cast<std::int64_t>(i);
    }

    // Walls.
    for (const auto& w : sc.walls) {
        const int mat = material_index.at(w.material), grp = group_of(w.group);
        const int cls = class_of(mat, grp);
        if (w.kind == "plane") {
            solver.planes.push_back({w.name, w.point, w.normal, cls, grp, w.until, true});
        } else if (w.kind == "box") {
            const Vec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
            const char* names[3] = {"x", "y", "z"};
            for (int a = 0; a < 3; ++a) {
                if (dim == 2 && a == 1) continue;
                solver.planes.push_back({fmt::format("{}.{}min", w.name, names[a]), w.min, axes[a], cls, grp, w.until, true});
                solver.planes.push_back({fmt::format("{}.{}max", w.name, names[a]), w.max, -axes[a], cls, grp, w.until, true});
            }
        } else {
            dem::MeshWall m;
            m.name = w.name;
            m.mesh = geometry::read_stl(w.file);
            m.contact_class = cls;
            m.group = grp;
            m.until = w.until;
            solver.meshes.push_back(std::move(m));
        }
    }

    // Terrain: the raster's surface as a mesh wall (resampled first if asked).
    if (sc.terrain) {
        const auto& t = *sc.terrain;
        terrain::Raster dem = terrain::read_raster(t.file);
        if (t.cell_size) dem = terrain::resample(dem, *t.cell_size);
        const int mat = material_index.at(t.material), grp = group_of(t.group);
        dem::MeshWall m;
        m.name = "terrain";
        m.mesh = terrain::heightfield_mesh(dem, t.file.string());
        m.contact_class = class_of(mat, grp);
        m.group = grp;
        solver.meshes.push_back(std::move(m));
    }

    // Pair table: stiffness in series (seed 000 Eq. 1), friction the smaller, damping the mean.
    const int nc = static_cast<int>(class_key.size());
    solver.contact_table.assign(static_cast<std::size_t>(nc * nc), {});
    solver.classes.assign(static_cast<std::size_t>(nc), {});
    for (int a = 0; a < nc; ++a) {
        const MaterialSpec& ma = sc.materials[static_cast<std::size_t>(class_key[static_cast<std::size_t>(a)].first)];
        solver.classes[static_cast<std::size_t>(a)].local_damping = ma.local_damping;
        for (int b = 0; b < nc; ++b) {
            const MaterialSpec& mb = sc.materials[static_cast<std::size_t>(class_key[static_cast<std::size_t>(b)].first)];
            if (ma.damping_is_rate != mb.damping_is_rate) {
                throw InputError(Diagnostic{sc.file.string(), mb.line, 1, fmt::format("material.{}", mb.name),
                                            fmt::format("damping is given as a rate in one of \"{}\" and \"{}\" and as a ratio in the other; "
                                                        "expected the same style for materials that touch", ma.name, mb.name)});
            }
            LinearContact::Params p;
            p.normal_stiffness = series(ma.normal_stiffness, mb.normal_stiffness);
            p.shear_stiffness = series(ma.shear_stiffness, mb.shear_stiffness);
            p.friction = std::min(ma.friction, mb.friction);
            p.normal_damping = 0.5 * (ma.normal_damping + mb.normal_damping);
            p.shear_damping = 0.5 * (ma.shear_damping + mb.shear_damping);
            p.damping_is_rate = ma.damping_is_rate;
            p.normal_mode = (ma.normal_mode == LinearContact::NormalMode::no_tension || mb.normal_mode == LinearContact::NormalMode::no_tension)
                                ? LinearContact::NormalMode::no_tension : LinearContact::NormalMode::full;
            p.slip_rule = (ma.slip_rule == LinearContact::SlipRule::lammps || mb.slip_rule == LinearContact::SlipRule::lammps)
                              ? LinearContact::SlipRule::lammps : LinearContact::SlipRule::pfc;
            p.rolling_friction = std::min(ma.rolling_friction, mb.rolling_friction);
            const std::string& ga = built.group_names[static_cast<std::size_t>(class_key[static_cast<std::size_t>(a)].second)];
            const std::string& gb = built.group_names[static_cast<std::size_t>(class_key[static_cast<std::size_t>(b)].second)];
            for (const auto& c : sc.contacts) {
                if (!((c.group_a == ga && c.group_b == gb) || (c.group_a == gb && c.group_b == ga))) continue;
                if (c.friction) p.friction = *c.friction;
                if (c.normal_stiffness) p.normal_stiffness = *c.normal_stiffness;
                if (c.shear_stiffness) p.shear_stiffness = *c.shear_stiffness;
                if (c.normal_damping) { p.normal_damping = *c.normal_damping; p.damping_is_rate = false; }
                if (c.shear_damping) { p.shear_damping = *c.shear_damping; p.damping_is_rate = false; }
                if (c.rolling_friction) p.rolling_friction = *c.rolling_friction;
            }
            solver.contact_table[static_cast<std::size_t>(a * nc + b)] = p;
        }
    }

    built.critical_dt = solver.critical_time_step();
    built.dt_auto = !sc.simulation.dt.has_value();
    if (sc.simulation.dt) {
        if (*sc.simulation.dt > built.critical_dt) {
            throw InputError(Diagnostic{sc.file.string(), sc.simulation.dt_line, sc.simulation.dt_column, "simulation.dt",
                                        fmt::format("{:.4g} s is above the critical time step {:.4g} s (sqrt(m/k) of the stiffest contact); "
                                                    "expected dt <= {:.4g} s, or dt = \"auto\"", *sc.simulation.dt, built.critical_dt, built.critical_dt)});
        }
        solver.settings.dt = *sc.simulation.dt;
    } else {
        solver.settings.dt = sc.simulation.dt_safety * built.critical_dt;
    }
    return built;
}

}  // namespace talus::scenario
