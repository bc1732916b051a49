#include "talus/sph/engine.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <istream>
#include <limits>
#include <memory>
#include <map>
#include <numbers>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "talus/core/binary_io.hpp"
#include "talus/core/error.hpp"
#include "talus/geometry/cell_list.hpp"
#include "talus/geometry/mesh.hpp"
#include "talus/geometry/triangle.hpp"
#include "talus/scenario/region.hpp"
#include "talus/scenario/scene_checks.hpp"
#include "talus/terrain/heightfield.hpp"
#include "talus/terrain/raster.hpp"

#ifdef TALUS_HAVE_CUDA
#include "talus/backend/cuda.hpp"
#endif

namespace talus::sph {

namespace {

using scenario::Scenario;

Settings settings_of(const Scenario& sc, int threads) {
    const scenario::SphSpec& k = sc.sph;
    Settings s;
    s.dimension = sc.simulation.dimension;
    s.dx = k.dx;
    s.h_over_dx = k.h_over_dx;
    s.cubic_spline = k.cubic_spline;
    s.linear_eos = k.linear_eos;
    s.delta = k.delta;
    s.alpha = k.artificial_viscosity;
    s.artificial_stress = k.artificial_stress;
    s.cfl = k.cfl;
    s.no_slip = k.no_slip;
    s.dynamic_boundary = k.dynamic_boundary;
    if (k.periodic_x_min && k.periodic_x_max) {
        s.periodic_origin = *k.periodic_x_min;
        s.periodic_length = *k.periodic_x_max - *k.periodic_x_min;
    }
    s.gradient_correction = k.gradient_correction;
    s.gravity = sc.simulation.gravity;
    s.threads = threads;
    s.materials.clear();
    for (const scenario::MaterialSpec& m : sc.materials) {
        Material mat;
        mat.density = m.density;
        if (m.model == "newtonian") {
            mat.model = m.viscosity > 0 ? Model::newtonian : Model::inviscid;
            mat.viscosity = m.viscosity;
        } else if (m.model == "drucker_prager") {
            mat.model = Model::drucker_prager;
            mat.dp = DruckerPrager::from(m.youngs_modulus, m.poisson_ratio, m.cohesion, m.friction_angle, m.dilatancy_angle);
            mat.wall_friction = std::tan(m.friction_angle);
        } else if (m.model == "rheological_dp") {
            mat.model = Model::rheological_dp;
            mat.rdp = RheologicalDP{m.cohesion, std::tan(m.friction_angle), m.regularization, 0};
        }
        s.materials.push_back(mat);
    }
    // The boundary particles' reference density: the first material's (only their volume counts).
    if (!sc.materials.empty()) s.rho0 = sc.materials.front().density;
    return s;
}

struct Site {
    Vec3 x, normal;
    std::uint8_t tag = 0;
};

// The radius of the sphere (3D) or disk (2D) of a particle's volume dx^3 (dx^2 x 1 m): what
// the observers take as its size, so that deposit volumes come out as the particles' volume.
Real equivalent_radius(Real dx, int dimension) {
    return dimension == 2 ? dx / std::sqrt(std::numbers::pi) : dx * std::cbrt(3 / (4 * std::numbers::pi));
}

// The lattice site (i, j, k): the centre of its cell of the grid of spacing dx anchored at the
// origin, ((i + 1/2) dx, (j + 1/2) dx, (k + 1/2) dx); y = 0 in 2D.
Vec3 lattice_site(long long i, long long j, long long k, Real dx, int dim) {
    return {(static_cast<Real>(i) + 0.5) * dx, dim == 2 ? 0 : (static_cast<Real>(j) + 0.5) * dx, (static_cast<Real>(k) + 0.5) * dx};
}

// The lattice sites behind a triangle mesh, up to `depth` from it: behind is the side its
// faces' normals (counter-clockwise winding, as STL's right-hand rule) point away from, so that
// the normals point to the material. A site's nearest triangle decides; where several are
// nearest (an edge or a corner), the one the site lies most squarely in front of or behind. The
// site's normal points from it to its nearest point on the mesh.
void mesh_sites(const geometry::TriangleMesh& mesh, std::uint8_t tag, int dim, Real dx, Real depth, std::vector<Site>& sites) {
    struct Nearest {
        Real distance2 = std::numeric_limits<Real>::max();
        Real side = 0;  // (x - q) . n over |x - q| of the deciding triangle: < 0 behind
        Vec3 toward;    // from the site to its nearest point
    };
    std::map<std::tuple<long long, long long, long long>, Nearest> nearest;
    auto index = [&](Real v) { return static_cast<long long>(std::floor(v / dx)); };  // lattice site (i + 1/2) dx
    for (const auto& t : mesh.triangles) {
        const Vec3 a = mesh.vertices[static_cast<std::size_t>(t[0])], b = mesh.vertices[static_cast<std::size_t>(t[1])],
                   c = mesh.vertices[static_cast<std::size_t>(t[2])];
        const Vec3 normal = cross(b - a, c - a);
        if (!(norm2(normal) > 0)) continue;  // a degenerate face hides nothing
        const Vec3 n = (1 / norm(normal)) * normal;
        Vec3 lo = a, hi = a;
        for (const Vec3& v : {b, c})
            for (int k = 0; k < 3; ++k) {
                lo[k] = std::min(lo[k], v[k]);
                hi[k] = std::max(hi[k], v[k]);
            }
        const long long j0 = dim == 2 ? 0 : index(lo.y - depth), j1 = dim == 2 ? 0 : index(hi.y + depth);
        if (dim == 2 && (lo.y > depth || hi.y < -depth)) continue;  // the plane y = 0 misses it
        for (long long k = index(lo.z - depth); k <= index(hi.z + depth); ++k)
            for (long long j = j0; j <= j1; ++j)
                for (long long i = index(lo.x - depth); i <= index(hi.x + depth); ++i) {
                    const Vec3 x = lattice_site(i, j, k, dx, dim);
                    const Vec3 q = geometry::closest_point_on_triangle(x, a, b, c).point;
                    const Real d2 = norm2(x - q);
                    if (d2 > depth * depth) continue;
                    const Real side = d2 > 0 ? dot(x - q, n) / std::sqrt(d2) : -1;
                    Nearest& e = nearest[{i, j, k}];
                    const Real tie = 1e-9 * dx * dx;
                    if (d2 < e.distance2 - tie || (d2 <= e.distance2 + tie && std::fabs(side) > std::fabs(e.side))) {
                        e.distance2 = std::min(e.distance2, d2);
                        e.side = side;
                        e.toward = d2 > 0 ? q - x : n;
                    }
                }
    }
    for (const auto& [key, e] : nearest)
        if (e.side < 0) {
            const auto& [i, j, k] = key;
            const Vec3 x = lattice_site(i, j, k, dx, dim);
            sites.push_back({x, normalized(e.toward), tag});
        }
}

}  // namespace

Engine::Engine(const Scenario& sc, int threads, bool on_device) : m_sc(sc), m_solver(settings_of(sc, threads)) {
    Settings& s = m_solver.settings;
#ifdef TALUS_HAVE_CUDA
    if (on_device && cuda::device_count() == 0)
        throw InputError(Diagnostic{"", 0, 0, "--device", "cuda: no CUDA device found (talus info lists them); expected --device cpu"});
#else
    if (on_device)
        throw InputError(Diagnostic{"", 0, 0, "--device", "cuda: this build has no CUDA backend (configure with -DTALUS_CUDA=ON: make cuda); expected --device cpu"});
#endif
    if (sc.simulation.dt)
        throw InputError(sc.locate("simulation.dt", "the SPH engine sets its step from [sph] cfl and the fastest wave; expected no dt with method = \"sph\""));
    for (const std::string& f : sc.output.fields)
        if (f != "material" && f != "force" && f != "speed")
            throw InputError(sc.locate("output.fields", fmt::format("\"{}\" is a DEM field; an SPH run's frames carry pressure, density and (for the "
                                                                    "rheologies) stress and plastic_strain, and can add material, force, speed",
                                                                    f)));
    for (std::size_t k = 0; k < sc.walls.size(); ++k)
        if (sc.walls[k].kind == "plane" && !sc.sph.domain_min)
            throw InputError(sc.locate(fmt::format("wall[{}].kind", k),
                                       "a plane wall is infinite, and SPH makes it of particles: expected [sph] domain_min and domain_max, the box it fills"));
    if (s.dynamic_boundary)
        for (const auto& m : sc.materials)
            if (m.model == "drucker_prager")
                throw InputError(sc.locate("sph.boundary_model", fmt::format("dynamic boundary particles carry a pressure only, and material \"{}\" is "
                                                                             "drucker_prager: expected boundary_model = \"extrapolated\"",
                                                                             m.name)));
    if (s.periodic_length > 0) {
        const Real least = 3 * 2 * s.h();
        if (s.periodic_length < least)
            throw InputError(sc.locate("sph.periodic_x_max", fmt::format("the periodic length {:g} m is under three kernel supports ({:g} m at "
                                                                         "h = {:g} m): expected a longer one, or a smaller dx",
                                                                         s.periodic_length, least, s.h())));
        const Real cells = s.periodic_length / s.dx;
        if (std::fabs(cells - std::round(cells)) > 1e-6 * cells)
            spdlog::warn("the periodic length {:g} m is not a multiple of dx = {:g} m: the lattice does not close across the ends", s.periodic_length, s.dx);
    }
    if (sc.materials.size() > 255) throw InputError(sc.locate("material", "more than 255 materials; the SPH engine indexes them in a byte"));
    m_layers = sc.sph.boundary_layers > 0 ? sc.sph.boundary_layers : static_cast<int>(std::ceil(2 * s.h() / s.dx - 1e-9));
    build_bodies();
    build_boundaries();
    m_solver.initialize();
    // The fluids' sound speed c0, and the wave that sets the step (a Drucker-Prager material's
    // elastic wave where it is faster, or alone: then c0 only sets the boundary's equation of state).
    spdlog::info("SPH: {} material particles, {} boundary particles ({} layers), dx = {:g} m, h = {:g} m, c0 = {:.4g} m/s, fastest wave {:.4g} m/s",
                 m_solver.fluid_count(), m_solver.position.size() - m_solver.fluid_count(), m_layers, s.dx, s.h(), m_sound_speed,
                 m_solver.wave_speed());
    m_scene.critical_dt = m_solver.dt() / s.cfl;
    m_scene.dt_auto = true;
    m_scene.dt_rule = fmt::format("cfl {}", s.cfl);
    m_scene.gravity = s.gravity;
    m_scene.intervals = scenario::output_intervals(sc, m_solver.dt());
    m_scene.monitors = scenario::monitor_targets(sc, m_scene, particles(), m_solver.dt());
    update_forces();
    m_ground_force = ground_force();
#ifdef TALUS_HAVE_CUDA
    if (on_device) {
        try {
            m_device = std::make_shared<cuda::SphDevice>(m_solver);
        } catch (const std::runtime_error& e) {
            throw InputError(Diagnostic{"", 0, 0, "--device", fmt::format("cuda: {}; expected --device cpu", e.what())});
        }
        spdlog::info("SPH: the steps run on {}", cuda::device_description(0));
    }
#endif
}

void Engine::build_bodies() {
    const Scenario& sc = m_sc;
    Settings& s = m_solver.settings;
    const int dim = s.dimension;
    const Real dx = s.dx, g = norm(s.gravity);
    std::vector<scenario::Region> regions;
    for (std::size_t bi = 0; bi < sc.bodies.size(); ++bi)
        regions.emplace_back(sc.bodies[bi].region, dim, [&](const std::string& key, std::string message) {
            return sc.locate(fmt::format("body[{}].region.{}", bi, key), std::move(message));
        });
    // The scene's size before anything is filled: a dx typed 100 times too small asks for a million times the particles.
    double sites = 0;
    for (const auto& r : regions) {
        const Vec3 e = r.upper() - r.lower();
        sites += (e.x / dx + 1) * (e.z / dx + 1) * (dim == 2 ? 1 : e.y / dx + 1);
    }
    if (sites > static_cast<double>(sc.simulation.max_particles))
        throw InputError(sc.locate("sph.dx", fmt::format("{:g} m fills the bodies' boxes with about {:.3g} particles, more than simulation.max_particles "
                                                         "({}); expected a larger dx, or a larger max_particles",
                                                         dx, sites, sc.simulation.max_particles)));
    // The sound speed: given, or 10 x the free-fall speed over the scene's height.
    Real top = -1e300, bottom = 1e300;
    for (const auto& r : regions) {
        top = std::max(top, r.upper().z);
        bottom = std::min(bottom, r.lower().z);
    }
    for (const auto& w : sc.walls)
        if (w.kind == "box") bottom = std::min(bottom, w.min.z);
    std::optional<terrain::Raster> dem;
    if (sc.terrain) {
        dem = terrain::read_raster(sc.terrain->file, 1, sc.terrain->cell_size);
        if (sc.terrain->cell_size && dem->georeferenced) dem = terrain::resample(*dem, *sc.terrain->cell_size);
        for (double v : dem->values)
            if (!dem->is_nodata(v)) bottom = std::min(bottom, v);
        m_scene.terrain = dem;
    }
    const Real height = std::max<Real>(top - bottom, dx);
    m_sound_speed = sc.sph.sound_speed ? *sc.sph.sound_speed : 10 * std::sqrt(2 * g * height);
    s.c0 = m_sound_speed;

    // Each body's lattice sites (cell centres of the grid of spacing dx anchored at the origin),
    // the first body that claims a site keeping it.
    std::set<std::tuple<long long, long long, long long>> taken;
    struct BodySites {
        std::vector<Vec3> x;
    };
    std::vector<BodySites> bodies(sc.bodies.size());
    for (std::size_t bi = 0; bi < sc.bodies.size(); ++bi) {
        const auto& r = regions[bi];
        auto range = [&](int a) {
            return std::pair{static_cast<long long>(std::floor(r.lower()[a] / dx)) - 1, static_cast<long long>(std::ceil(r.upper()[a] / dx)) + 1};
        };
        const auto [i0, i1] = range(0);
        const auto [k0, k1] = range(2);
        const auto [j0, j1] = dim == 2 ? std::pair{0LL, 0LL} : range(1);
        for (long long k = k0; k <= k1; ++k)
            for (long long j = j0; j <= j1; ++j)
                for (long long i = i0; i <= i1; ++i) {
                    const Vec3 x = lattice_site(i, j, k, dx, dim);
                    if (!r.contains(x) || !taken.insert({i, j, k}).second) continue;
                    if (s.periodic_length > 0 && (x.x < s.periodic_origin || x.x >= s.periodic_origin + s.periodic_length))
                        throw InputError(sc.locate(fmt::format("body[{}].region", bi),
                                                   fmt::format("has particles at x = {:g} m, outside the periodic range [{:g}, {:g}) m; expected a "
                                                               "body within it",
                                                               x.x, s.periodic_origin, s.periodic_origin + s.periodic_length)));
                    bodies[bi].x.push_back(x);
                }
    }
    // Geostatic stress: the weight of the body's own column above each site; horizontally K0
    // times it for Drucker-Prager (Jaky's 1 - sin phi unless k0 is given), isotropic for fluids.
    m_solver.position.reserve(static_cast<std::size_t>(sites));
    for (std::size_t bi = 0; bi < sc.bodies.size(); ++bi) {
        const scenario::BodySpec& b = sc.bodies[bi];
        const auto mat_it = std::find_if(sc.materials.begin(), sc.materials.end(), [&](const auto& m) { return m.name == b.material; });
        const auto mat = static_cast<std::uint8_t>(mat_it - sc.materials.begin());
        const scenario::MaterialSpec& ms = *mat_it;
        auto column = [&](const Vec3& x) { return std::pair{std::llround(x.x / dx - 0.5), std::llround(x.y / dx - 0.5)}; };
        std::map<std::pair<long long, long long>, Real> column_top;
        for (const Vec3& x : bodies[bi].x) {
            Real& t = column_top.try_emplace(column(x), x.z).first->second;
            t = std::max(t, x.z);
        }
        auto group = std::find(m_scene.group_names.begin(), m_scene.group_names.end(), b.group);
        if (group == m_scene.group_names.end()) group = m_scene.group_names.insert(m_scene.group_names.end(), b.group);
        const auto grp = static_cast<std::int32_t>(group - m_scene.group_names.begin());
        const Real k0 = ms.model == "drucker_prager" ? ms.k0.value_or(1 - std::sin(ms.friction_angle)) : 1;
        run::BodyReport report;
        report.name = b.name;
        report.fill = "lattice";
        report.region_volume = regions[bi].volume();
        for (const Vec3& x : bodies[bi].x) {
            const Real depth = column_top[column(x)] + 0.5 * dx - x.z;
            const Real vertical = -ms.density * g * depth;
            const std::size_t index = m_solver.fluid_count();
            m_solver.add_particle(x, mat, Sym3{k0 * vertical, k0 * vertical, vertical, 0, 0, 0});
            m_solver.velocity[index] = b.velocity;
            if (dim == 2) m_solver.velocity[index].y = 0;
            m_id.push_back(static_cast<std::int64_t>(index));
            m_group.push_back(grp);
            m_initial.push_back(x);
        }
        report.particles = bodies[bi].x.size();
        report.particle_volume = static_cast<Real>(report.particles) * (dim == 2 ? dx * dx : dx * dx * dx);
        report.volume_from_particles = report.particle_volume;
        m_scene.bodies.push_back(report);
    }
    for (const auto& m : sc.materials) m_scene.material_names.push_back(m.name);
    m_radius.assign(m_solver.fluid_count(), equivalent_radius(dx, dim));
    if (m_solver.fluid_count() == 0) throw InputError(sc.locate("body", fmt::format("no lattice site at dx = {:g} m lies inside any body; expected a smaller dx", dx)));
}

void Engine::build_boundaries() {
    const Scenario& sc = m_sc;
    const Settings& s = m_solver.settings;
    const int dim = s.dimension, layers = m_layers;
    const Real dx = s.dx, depth = layers * dx;
    std::vector<Site> sites;
    auto lattice = [&](Real v) { return (std::floor(v / dx) + 0.5) * dx; };  // the lattice coordinate at or below v
    // Walls: the lattice sites behind them, `layers` deep.
    for (std::size_t k = 0; k < sc.walls.size(); ++k) {
        const scenario::WallSpec& w = sc.walls[k];
        const auto tag = static_cast<std::uint8_t>(m_boundaries.size());
        BoundaryInfo info;
        info.name = w.name;
        if (w.kind == "mesh") {
            auto mesh = std::make_shared<geometry::TriangleMesh>(geometry::read_stl(w.file));
            mesh_sites(*mesh, tag, dim, dx, depth, sites);
            info.mesh = std::move(mesh);
            m_boundaries.push_back(info);
            continue;
        }
        Vec3 lo, hi;
        if (w.kind == "box") {
            lo = w.min - Vec3{depth, depth, depth};
            hi = w.max + Vec3{depth, depth, depth};
        } else {
            lo = *sc.sph.domain_min - Vec3{depth, depth, depth};
            hi = *sc.sph.domain_max + Vec3{depth, depth, depth};
            info.plane_point = w.point;
            info.plane_normal = w.normal;
        }
        for (Real z = lattice(lo.z); z < hi.z; z += dx)
            for (Real y = dim == 2 ? 0 : lattice(lo.y); dim == 2 ? y == 0 : y < hi.y; y += dx) {
                for (Real x = lattice(lo.x); x < hi.x; x += dx) {
                    const Vec3 p{x, y, z};
                    Vec3 n;
                    if (w.kind == "box") {
                        for (int a = 0; a < 3; ++a) {
                            if (dim == 2 && a == 1) continue;
                            if (p[a] < w.min[a]) n[a] = 1;
                            if (p[a] > w.max[a]) n[a] = -1;
                        }
                        if (norm2(n) == 0) continue;  // inside the box
                        n = (1 / norm(n)) * n;
                    } else {
                        const Real d = dot(p - w.point, w.normal);
                        if (!(d < 0 && d >= -depth)) continue;
                        n = w.normal;
                    }
                    sites.push_back({p, n, tag});
                }
                if (dim == 2) break;
            }
        m_boundaries.push_back(info);
    }
    // The terrain: at each lattice column, the surface's particles and the layers below it (more
    // on steep slopes, so that the layer is `layers` deep normal to the surface), as the seed's
    // grid points of the DEM with two layers added below. The top one is half a spacing under
    // the surface, so that material on it is one spacing away.
    if (m_scene.terrain) {
        const terrain::Raster& dem = *m_scene.terrain;
        const auto tag = static_cast<std::uint8_t>(m_boundaries.size());
        BoundaryInfo info;
        info.name = "terrain";
        info.terrain = true;
        m_boundaries.push_back(info);
        m_terrain_mesh = terrain::heightfield_mesh(dem, sc.terrain->file.string());
        const Real ylo = dim == 2 ? 0 : lattice(dem.ymin()), yhi = dim == 2 ? 0 : dem.ymax();
        for (Real y = ylo; y <= yhi; y += dx)
            for (Real x = lattice(dem.xmin()); x < dem.xmax(); x += dx) {
                const Real z = dem.sample(x, y);
                if (!std::isfinite(z)) continue;
                auto slope = [&](Real ax, Real ay) {
                    const Real a = dem.sample(x + ax * 0.5 * dx, y + ay * 0.5 * dx), b = dem.sample(x - ax * 0.5 * dx, y - ay * 0.5 * dx);
                    return std::isfinite(a) && std::isfinite(b) ? (a - b) / dx : Real(0);
                };
                const Vec3 n = normalized(Vec3{-slope(1, 0), dim == 2 ? Real(0) : -slope(0, 1), 1});
                const int column = std::min(3 * layers, static_cast<int>(std::ceil(layers / n.z - 1e-9)));
                for (int l = 0; l < column; ++l) sites.push_back({{x, y, z - (l + 0.5) * dx}, n, tag});
            }
    }
    if (m_boundaries.size() > static_cast<std::size_t>(Solver::max_boundary_tags))
        throw InputError(sc.locate("wall", fmt::format("{} walls and terrain; the SPH engine takes at most {}", m_boundaries.size(), Solver::max_boundary_tags)));

    // With a periodic x, the boundary's particles beyond the range are the images of those
    // within it: dropped, or the ends would see the wall twice.
    if (s.periodic_length > 0)
        std::erase_if(sites, [&](const Site& b) { return b.x.x < s.periodic_origin || b.x.x >= s.periodic_origin + s.periodic_length; });
    // Material sites closer than half a spacing to a boundary particle are dropped (a body cut
    // along the terrain would otherwise overlap its top layer).
    const std::size_t n = m_solver.fluid_count();
    std::vector<std::uint8_t> keep(n, 1);
    if (!sites.empty()) {
        Vec3 lo = sites.front().x, hi = lo;
        for (const Site& b : sites)
            for (int a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], b.x[a]);
                hi[a] = std::max(hi[a], b.x[a]);
            }
        geometry::CellList cells(geometry::grid_for_points(lo, hi, dx, sites.size(), dim));
        const geometry::CellGrid grid = cells.grid();
        cells.file(backend::Host{s.threads}, sites.size(), [&](std::size_t i) { return grid.index_of(sites[i].x); });
        const geometry::CellView view = cells.view();
        const Real close2 = 0.25 * dx * dx * (1 - 1e-9);
        for (std::size_t i = 0; i < n; ++i) {
            const Vec3 x = m_solver.position[i];
            bool near = false;
            view.for_each_around(grid.coordinates(x), [&](std::int32_t b) { near = near || norm2(sites[static_cast<std::size_t>(b)].x - x) < close2; });
            if (near) keep[i] = 0;
        }
    }
    const auto dropped = static_cast<std::size_t>(std::count(keep.begin(), keep.end(), std::uint8_t{0}));
    if (dropped > 0) {
        std::size_t at = 0;  // bodies' particles are consecutive, in body order
        for (auto& b : m_scene.bodies) {
            const auto lost = static_cast<std::size_t>(std::count(keep.begin() + static_cast<std::ptrdiff_t>(at),
                                                                  keep.begin() + static_cast<std::ptrdiff_t>(at + b.particles), std::uint8_t{0}));
            at += b.particles;
            if (lost > b.particles / 10)
                spdlog::warn("body \"{}\": {} of its {} lattice sites lie on boundary particles and are dropped; is a mesh wall's winding "
                             "inverted (its faces' normals must point to the material)?",
                             b.name, lost, b.particles);
            b.removed = lost;
            b.particles -= lost;
            b.particle_volume = static_cast<Real>(b.particles) * (dim == 2 ? dx * dx : dx * dx * dx);
            b.volume_from_particles = b.particle_volume;
        }
        remove_particles(keep);
        for (std::size_t i = 0; i < m_id.size(); ++i) m_id[i] = static_cast<std::int64_t>(i);  // ids count the particles that are made
    }
    for (const Site& b : sites) m_solver.add_boundary(b.x, b.normal, b.tag);

    // The domain: given, or every particle's box widened by the boundary's depth and a tenth of
    // its size (and its full height upward, for run-up and splashes).
    if (sc.sph.domain_min) {
        m_domain_lo = *sc.sph.domain_min;
        m_domain_hi = *sc.sph.domain_max;
    } else {
        Vec3 lo = m_solver.position.front(), hi = lo;
        for (const Vec3& x : m_solver.position)
            for (int a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], x[a]);
                hi[a] = std::max(hi[a], x[a]);
            }
        const Vec3 size = hi - lo;
        const Real margin = depth + 0.1 * std::max({size.x, size.y, size.z});
        m_domain_lo = lo - Vec3{margin, margin, margin};
        m_domain_hi = hi + Vec3{margin, margin, margin + size.z};
        if (dim == 2) m_domain_lo.y = m_domain_hi.y = 0;
    }
}

void Engine::initialize() {}  // built and evaluated in the constructor; a resumed run loads over it

void Engine::step() {
#ifdef TALUS_HAVE_CUDA
    if (m_device) {
        m_device->step();
        m_stale = true;
        m_ground_force = ground_force();
        m_impulse += m_solver.dt() * m_ground_force;
        if (m_device->escaped(m_domain_lo, m_domain_hi) > 0) {  // rare: removed on the host, and the state goes over again
            sync();
            remove_escaped();
            m_device.reset();  // the old state's device memory first
            m_device = std::make_shared<cuda::SphDevice>(m_solver);
        }
        return;
    }
#endif
    m_solver.step();
    m_ground_force = ground_force();
    m_impulse += m_solver.dt() * m_ground_force;  // the kick's own rule: the force is the step's midpoint
    remove_escaped();
    update_forces();
}

double Engine::time() const {
#ifdef TALUS_HAVE_CUDA
    if (m_device) return m_device->time();
#endif
    return m_solver.time();
}

std::int64_t Engine::steps() const {
#ifdef TALUS_HAVE_CUDA
    if (m_device) return m_device->steps();
#endif
    return m_solver.steps();
}

void Engine::update_forces() const {
    const std::size_t n = m_solver.fluid_count();
    m_force.resize(n);
    for (std::size_t i = 0; i < n; ++i) m_force[i] = m_solver.mass[i] * m_solver.acceleration()[i];
}

void Engine::sync() const {
#ifdef TALUS_HAVE_CUDA
    if (!m_device || !m_stale) return;
    m_device->download(m_solver);
    update_forces();
    m_stale = false;
#endif
}

Vec3 Engine::ground_force() const {
    Vec3 f;
    for (std::size_t t = 0; t < m_boundaries.size(); ++t) {
#ifdef TALUS_HAVE_CUDA
        if (m_device) {
            f -= m_device->wall_force(static_cast<int>(t));
            continue;
        }
#endif
        f -= m_solver.wall_force(static_cast<int>(t));
    }
    return f;
}

void Engine::remove_escaped() {
    const std::size_t n = m_solver.fluid_count();
    const Escaped escaped{m_domain_lo, m_domain_hi, m_solver.settings.dimension == 2, m_solver.position.data(), m_solver.density.data(),
                          m_solver.material.data(), m_solver.settings.materials.data()};
    std::vector<std::uint8_t> keep;  // made at the first removal: most steps remove nothing
    for (std::size_t i = 0; i < n; ++i) {
        const int why = escaped(i);
        if (why == 0) continue;
        if (keep.empty()) keep.assign(n, 1);
        keep[i] = 0;
        if (why == 1)
            ++m_removed_domain;
        else
            ++m_removed_density;
    }
    if (!keep.empty()) remove_particles(keep);
}

void Engine::remove_particles(const std::vector<std::uint8_t>& keep) {
    m_solver.remove(keep);
    keep_where(m_id, keep);
    keep_where(m_group, keep);
    keep_where(m_initial, keep);
    keep_where(m_radius, keep);
    keep_where(m_force, keep);
}

run::ParticleView Engine::particles() const {
    sync();
    run::ParticleView v;
    v.count = m_solver.fluid_count();
    v.position = m_solver.position.data();
    v.velocity = m_solver.velocity.data();
    v.initial_position = m_initial.data();
    v.force = m_force.data();
    v.mass = m_solver.mass.data();
    v.radius = m_radius.data();
    v.id = m_id.data();
    v.group = m_group.data();
    return v;
}

std::vector<std::string> Engine::frame_fields(const std::vector<std::string>& asked) const {
    std::vector<std::string> out{"pressure", "density"};
    bool rheology = false, plastic = false;
    for (const Material& m : m_solver.settings.materials) {
        rheology = rheology || m.model != Model::inviscid;
        plastic = plastic || m.model == Model::drucker_prager;
    }
    if (rheology) out.emplace_back("stress");
    if (plastic) out.emplace_back("plastic_strain");
    for (const char* f : {"material", "force", "speed"})
        if (std::find(asked.begin(), asked.end(), f) != asked.end()) out.emplace_back(f);
    return out;
}

run::Field Engine::field(const std::string& name) const {
    sync();
    const std::size_t n = m_solver.fluid_count();
    run::Field f;
    f.name = name;
    if (name == "pressure") {
        f.real.assign(m_solver.pressure.begin(), m_solver.pressure.begin() + static_cast<std::ptrdiff_t>(n));
    } else if (name == "density") {
        f.real.assign(m_solver.density.begin(), m_solver.density.begin() + static_cast<std::ptrdiff_t>(n));
    } else if (name == "plastic_strain") {
        f.real.assign(m_solver.plastic_strain.begin(), m_solver.plastic_strain.begin() + static_cast<std::ptrdiff_t>(n));
    } else if (name == "stress") {  // ParaView's symmetric tensor order: xx, yy, zz, xy, yz, xz
        f.components = 6;
        f.real.reserve(6 * n);
        for (std::size_t i = 0; i < n; ++i) {
            const Sym3& s = m_solver.stress[i];
            f.real.insert(f.real.end(), {s.xx, s.yy, s.zz, s.xy, s.yz, s.xz});
        }
    } else if (name == "speed") {
        for (std::size_t i = 0; i < n; ++i) f.real.push_back(norm(m_solver.velocity[i]));
    } else if (name == "force") {
        f.components = 3;
        for (std::size_t i = 0; i < n; ++i) f.real.insert(f.real.end(), {m_force[i].x, m_force[i].y, m_force[i].z});
    } else if (name == "material") {
        f.integral = true;
        for (std::size_t i = 0; i < n; ++i) f.integer.push_back(m_solver.material[i]);
    } else {
        throw std::out_of_range("the SPH engine has no particle field \"" + name + "\"");
    }
    return f;
}

std::int64_t Engine::index_of(std::int64_t id) const {
    const auto it = std::lower_bound(m_id.begin(), m_id.end(), id);  // ids stay sorted: removal keeps the order
    return it != m_id.end() && *it == id ? static_cast<std::int64_t>(it - m_id.begin()) : -1;
}

std::vector<run::Scalar> Engine::energy() const {
    sync();
    double kinetic = 0, potential = 0;
    for (std::size_t i = 0; i < m_solver.fluid_count(); ++i) {
        kinetic += 0.5 * m_solver.mass[i] * norm2(m_solver.velocity[i]);
        potential -= m_solver.mass[i] * dot(m_solver.settings.gravity, m_solver.position[i]);
    }
    return {{"kinetic_energy", kinetic}, {"potential_energy", potential}};
}

std::vector<double> Engine::counters() const {
    return {static_cast<double>(m_solver.fluid_count()), static_cast<double>(m_removed_domain + m_removed_density)};
}

std::vector<run::Boundary> Engine::boundaries() const {
    sync();
    std::vector<run::Boundary> out;
    for (std::size_t t = 0; t < m_boundaries.size(); ++t) {
        const BoundaryInfo& info = m_boundaries[t];
        run::Boundary b;
        b.name = info.name;
        b.plane_point = info.plane_point;
        b.plane_normal = info.plane_normal;
        if (info.terrain && m_terrain_mesh) b.mesh = &*m_terrain_mesh;
        if (info.mesh) b.mesh = info.mesh.get();
        b.force = -1.0 * m_solver.wall_force(static_cast<int>(t));
        out.push_back(b);
    }
    return out;
}

void Engine::describe(run::Json& j) const {
    sync();
    const Settings& s = m_solver.settings;
    j["sph"] = {{"dx", s.dx},
                {"h", s.h()},
                {"kernel", s.cubic_spline ? "cubic_spline" : "wendland_c2"},
                {"sound_speed", m_sound_speed},
                {"wave_speed", m_solver.wave_speed()},
                {"cfl", s.cfl},
                {"boundary", s.no_slip ? "no_slip" : "free_slip"},
                {"boundary_model", s.dynamic_boundary ? "dynamic" : "extrapolated"},
                {"gradient_correction", s.gradient_correction},
                {"device", m_device ? "cuda" : "cpu"},
                {"boundary_particles", m_solver.position.size() - m_solver.fluid_count()},
                {"boundary_layers", m_layers},
                {"domain_min", {m_domain_lo.x, m_domain_lo.y, m_domain_lo.z}},
                {"domain_max", {m_domain_hi.x, m_domain_hi.y, m_domain_hi.z}},
                {"removed_out_of_domain", m_removed_domain},
                {"removed_nonphysical_density", m_removed_density}};
}

std::string Engine::resolved_scenario() const {
    toml::table root = toml::parse(m_sc.source_text, m_sc.display_name);
    toml::table* sph = root["sph"].as_table();
    if (!sph) sph = root.insert("sph", toml::table{}).first->second.as_table();
    sph->insert_or_assign("sound_speed", m_sound_speed);
    sph->insert_or_assign("boundary_layers", m_layers);
    sph->insert_or_assign("domain_min", toml::array{m_domain_lo.x, m_domain_lo.y, m_domain_lo.z});
    sph->insert_or_assign("domain_max", toml::array{m_domain_hi.x, m_domain_hi.y, m_domain_hi.z});
    std::ostringstream out;
    out << "# The scenario as talus ran it, with the SPH engine's derived values filled in.\n"
        << "# dt = " << m_solver.dt() << " s (cfl " << m_solver.settings.cfl << ", fastest wave " << m_solver.wave_speed() << " m/s).\n\n"
        << root << "\n";
    return out.str();
}

void Engine::save(std::ostream& out) const {
    sync();
    write_value(out, m_impulse);
    write_value(out, m_ground_force);
    write_value(out, m_removed_domain);
    write_value(out, m_removed_density);
    write_vector(out, m_id);
    write_vector(out, m_group);
    write_vector(out, m_initial);
    write_vector(out, m_force);
    m_solver.save(out);
}

void Engine::load(std::istream& in) {
    const std::string header = "the SPH checkpoint's header";
    read_value(in, m_impulse, header);
    read_value(in, m_ground_force, header);
    read_value(in, m_removed_domain, header);
    read_value(in, m_removed_density, header);
    read_vector(in, m_id, "the SPH checkpoint's ids");
    read_vector(in, m_group, "the SPH checkpoint's groups");
    read_vector(in, m_initial, "the SPH checkpoint's initial positions");
    read_vector(in, m_force, "the SPH checkpoint's forces");
    m_solver.load(in);
    const std::size_t n = m_solver.fluid_count();
    if (m_id.size() != n || m_group.size() != n || m_initial.size() != n || m_force.size() != n)
        throw std::runtime_error("the SPH checkpoint's particle arrays disagree in length");
    m_radius.assign(n, equivalent_radius(m_solver.settings.dx, m_solver.settings.dimension));
#ifdef TALUS_HAVE_CUDA
    if (m_device) {
        m_device.reset();
        m_device = std::make_shared<cuda::SphDevice>(m_solver);
        m_stale = false;
    }
#endif
}

}  // namespace talus::sph
