#include "talus/scenario/build.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <array>
#include <limits>
#include <map>
#include <omp.h>
#include <spdlog/spdlog.h>

#include "talus/core/error.hpp"
#include "talus/core/resources.hpp"
#include "talus/core/rng.hpp"
#include "talus/geometry/mesh.hpp"
#include "talus/geometry/solid.hpp"
#include "talus/scenario/fill.hpp"
#include "talus/scenario/region.hpp"
#include "talus/scenario/sphere_grid.hpp"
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

Real series(Real a, Real b) { return a * b / (a + b); }

/// Mesh contacts pack (wall, triangle) into 32 bits: 24 bits for the triangle.
void require_indexable(const geometry::TriangleMesh& mesh, const std::string& file, const std::string& remedy) {
    constexpr std::size_t limit = (1u << 24) - 1;
    if (mesh.triangles.size() > limit)
        throw InputError(Diagnostic{file, 0, 0, "", fmt::format("has {} facets; a wall may have at most {}; expected fewer, e.g. through {}",
                                                                mesh.triangles.size(), limit, remedy)});
}

}  // namespace

LinearContact::Params mixed_contact(const MaterialSpec& ma, const MaterialSpec& mb) {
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
    return p;
}

namespace {

/// Calls visit(pair index, item) for every class pair whose groups are the item's two groups
/// (either way round), item by item in order, as `groups = ["a", "b"]` tables apply.
template <class Item, class Visit>
void for_group_pairs(const BuiltSimulation& built, const std::vector<Item>& items, Visit&& visit) {
    const auto nc = static_cast<int>(built.class_group.size());
    auto group_of = [&](int cls) -> const std::string& { return built.group_names[static_cast<std::size_t>(built.class_group[static_cast<std::size_t>(cls)])]; };
    for (int a = 0; a < nc; ++a)
        for (int b = 0; b < nc; ++b)
            for (const Item& item : items)
                if ((group_of(a) == item.group_a && group_of(b) == item.group_b) || (group_of(a) == item.group_b && group_of(b) == item.group_a))
                    visit(static_cast<std::size_t>(a * nc + b), item);
}

}  // namespace

std::vector<std::int32_t> friction_models_of_pairs(const BuiltSimulation& built, const Scenario& sc, const std::vector<StrengthScaling::Pair>& stage) {
    const auto nc = static_cast<int>(built.class_group.size());
    auto group_of = [&](int cls) -> const std::string& { return built.group_names[static_cast<std::size_t>(built.class_group[static_cast<std::size_t>(cls)])]; };
    std::vector<std::int32_t> out(static_cast<std::size_t>(nc * nc), -1);
    std::vector<int> line(out.size(), 0);  // the table that set the pair's law
    for_group_pairs(built, sc.contacts, [&](std::size_t idx, const ContactSpec& c) {
        if (c.friction_law) { out[idx] = c.friction_model; line[idx] = c.line; }
        else if (c.friction) out[idx] = -1;
    });
    for_group_pairs(built, stage, [&](std::size_t idx, const StrengthScaling::Pair& c) {
        out[idx] = c.friction_model;
        line[idx] = c.line;
    });
    // A particle carries one mu: its class may be in pairs of one particle-mode law only.
    for (int a = 0; a < nc; ++a) {
        std::int32_t own = -1;
        int own_line = 0;
        for (int b = 0; b < nc; ++b) {
            const auto idx = static_cast<std::size_t>(a * nc + b);
            const std::int32_t m = out[idx];
            if (m < 0 || sc.friction_laws[static_cast<std::size_t>(m)].model.mode != friction::Model::Mode::particle) continue;
            if (own >= 0 && own != m)
                throw InputError(Diagnostic{sc.file.string(), line[idx], 1, "contact.friction",
                                            fmt::format("group \"{}\" would use two particle-mode friction laws, \"{}\" (line {}) and \"{}\"; a particle carries one mu: "
                                                        "expected one particle-mode law per group, or mode = \"contact\" for one of them",
                                                        group_of(a), sc.friction_laws[static_cast<std::size_t>(own)].name, own_line,
                                                        sc.friction_laws[static_cast<std::size_t>(m)].name)});
            own = m;
            own_line = line[idx];
        }
    }
    return out;
}

namespace {

/// Refuses, before anything is filled, a scene larger than simulation.max_particles or than the
/// memory available, naming the body that asks for the most.
void check_scene_size(const Scenario& sc, const std::vector<Region>& regions) {
    double total = static_cast<double>(sc.particles.size()), largest = -1;
    std::size_t worst = 0;
    for (std::size_t bi = 0; bi < regions.size(); ++bi) {
        const double n = estimated_particle_count(sc.bodies[bi].fill, regions[bi]);
        total += n;
        if (n > largest) { largest = n; worst = bi; }
    }
    const double memory = static_cast<double>(available_memory_bytes()), needed = total * bytes_per_particle;
    const bool too_many = total > static_cast<double>(sc.simulation.max_particles), too_large = memory > 0 && needed > memory;
    if (!too_many && !too_large) return;
    std::string key = fmt::format("body[{}].fill", worst);  // at the key that sets the particles' size, as given
    for (const char* k : {"count", "spacing", "radius", "radius_min"})
        if (sc.positions.count(fmt::format("{}.{}", key, k))) { key += fmt::format(".{}", k); break; }
    const std::string limit = too_large ? fmt::format("more than the {} of memory available", format_bytes(memory))
                                        : fmt::format("more than simulation.max_particles = {}", sc.simulation.max_particles);
    throw InputError(sc.locate(key,
                               fmt::format("body \"{}\" would be filled with about {:.3g} particles ({:.3g} in the scene, about {} at {} each), {}; "
                                           "expected larger particles or a smaller body{}", sc.bodies[worst].name, largest, total, format_bytes(needed),
                                           format_bytes(bytes_per_particle), limit, too_large ? "" : ", or a larger simulation.max_particles")));
}

Real at_least(Real every, Real dt, const std::string& key) {
    if (every >= dt) return every;
    spdlog::warn("{} = {:.4g} s is below the time step {:.4g} s: written every step instead", key, every, dt);
    return dt;
}

OutputIntervals output_intervals(const Scenario& sc, Real dt) {
    OutputIntervals o;
    o.frame = at_least(sc.output.every > 0 ? sc.output.every : sc.simulation.duration / 20, dt, "output.every");
    o.history = sc.output.history_every ? at_least(*sc.output.history_every, dt, "output.history_every") : o.frame;
    o.checkpoint = sc.checkpoint.every > 0 ? at_least(sc.checkpoint.every, dt, "checkpoint.every") : 0;
    return o;
}

/// Each [[monitor]]'s particle or group, checked against the built model.
std::vector<MonitorTarget> monitor_targets(const Scenario& sc, const BuiltSimulation& built) {
    const dem::Particles& p = built.solver.particles;
    auto group_index = [&](const std::string& name) {
        const auto it = std::find(built.group_names.begin(), built.group_names.end(), name);
        const int g = it == built.group_names.end() ? -1 : static_cast<int>(it - built.group_names.begin());
        return std::find(p.group.begin(), p.group.end(), g) == p.group.end() ? -1 : g;  // -1: no particle in it (a wall's group)
    };
    std::vector<MonitorTarget> out;
    for (std::size_t k = 0; k < sc.monitors.size(); ++k) {
        const MonitorSpec& m = sc.monitors[k];
        MonitorTarget t;
        if (m.id) {
            t.id = *m.id;
            if (t.id >= static_cast<std::int64_t>(p.size()))
                throw InputError(sc.locate(fmt::format("monitor[{}].target.id", k),
                                           fmt::format("{} is not a particle id; the scene has particles 0..{}", t.id, p.size() - 1)));
        } else if (m.near) {
            const int group = m.group ? group_index(*m.group) : -1;
            if (m.group && group < 0)
                throw InputError(sc.locate(fmt::format("monitor[{}].target.group", k), fmt::format("group \"{}\" has no particle to monitor", *m.group)));
            // The particle nearest the point at the start of the run (by initial position, so a
            // resumed run picks the same one).
            double best = std::numeric_limits<double>::infinity();
            for (std::size_t i = 0; i < p.size(); ++i) {
                if (group >= 0 && p.group[i] != group) continue;
                const double d = norm2(p.initial_position[i] - *m.near);
                if (d < best || (d == best && p.id[i] < t.id)) { best = d; t.id = p.id[i]; }
            }
        } else {
            t.group = group_index(*m.group);
            if (t.group < 0)
                throw InputError(sc.locate(fmt::format("monitor[{}].target.group", k),
                                           fmt::format("group \"{}\" has no particle to monitor (a wall's or the terrain's group has none)", *m.group)));
        }
        t.every = m.every > 0 ? at_least(m.every, built.solver.settings.dt, fmt::format("monitor[{}].every", k)) : built.intervals.history;
        out.push_back(t);
    }
    return out;
}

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

    // Particles. The regions first, and the scene's size from them before any fill runs: a
    // typo'd radius must be refused, not take the machine's memory.
    std::vector<Region> regions;
    for (std::size_t bi = 0; bi < sc.bodies.size(); ++bi)
        regions.emplace_back(sc.bodies[bi].region, dim, [&](const std::string& key, std::string message) {
            return sc.locate(fmt::format("body[{}].region.{}", bi, key), std::move(message));
        });
    check_scene_size(sc, regions);
    std::vector<NewParticle> created;
    for (std::size_t bi = 0; bi < sc.bodies.size(); ++bi) {
        const BodySpec& b = sc.bodies[bi];
        const int mat = material_index.at(b.material), grp = group_of(b.group);
        const auto seed = static_cast<std::uint64_t>(b.fill.jitter_seed ? b.fill.jitter_seed : sc.simulation.seed * 1000003 + static_cast<std::int64_t>(bi));
        const Region& region = regions[bi];
        const MaterialSpec& material = sc.materials[static_cast<std::size_t>(mat)];
        FillResult fill;
        try {
            if (b.fill.kind == "lattice") fill = fill_lattice(b.fill, region, seed);
            else if (b.fill.kind == "random") fill = fill_random(b.fill, region, seed);
            else fill = fill_deposit(b.fill, region, seed, material.density, mixed_contact(material, material),
                                     b.fill.gravity.value_or(sc.simulation.gravity), threads);
        } catch (const InputError& e) {  // the fills do not know where the body was given
            std::vector<Diagnostic> located;
            for (const Diagnostic& d : e.diagnostics())
                located.push_back(d.file.empty() ? sc.locate(fmt::format("body[{}].fill", bi), d.message) : d);
            throw InputError(located);
        }
        if (fill.spheres.empty())
            throw InputError(sc.locate(fmt::format("body[{}].fill", bi), "the fill placed no particles in the region; expected a region larger than one particle"));
        BodyReport rep;
        rep.name = b.name;
        rep.fill = b.fill.kind;
        rep.particles = fill.spheres.size();
        rep.region_volume = region.volume();
        for (const Sphere& s : fill.spheres) {
            rep.particle_volume += geometry::ball_volume(s.radius, dim);
            created.push_back({s.position, b.velocity, {}, s.radius, mat, grp, b.fixed});
        }
        rep.porosity = sampled_porosity(region, fill.spheres, seed ^ 0x5eedULL);
        if (b.fill.kind == "random") rep.porosity_target = b.fill.porosity;
        rep.volume_from_particles = rep.particle_volume / (1 - rep.porosity);
        rep.max_overlap = fill.max_overlap;
        rep.removed = fill.removed;
        rep.settle_time = fill.settle_time;
        rep.settled = fill.settled;
        if (b.fill.kind == "random" && fill.removed > 0)
            spdlog::warn("body \"{}\": the packing jammed and {} particles ({:.1f} %) were dropped; the body is only a few particles thick "
                         "for porosity {:.2f}: use smaller particles, a higher porosity or a deposit fill",
                         b.name, fill.removed, 100.0 * static_cast<double>(fill.removed) / static_cast<double>(fill.removed + fill.spheres.size()),
                         b.fill.porosity);
        if (b.fill.kind == "random" && std::fabs(rep.porosity - b.fill.porosity) > 0.02)
            spdlog::warn("body \"{}\": porosity {:.3f} reached, target {:.3f} (overlaps up to {:.1f} % of a radius remain); "
                         "random packings of {} jam near porosity {}", b.name, rep.porosity, b.fill.porosity, 100 * fill.max_overlap,
                         dim == 3 ? "spheres" : "disks", dim == 3 ? "0.36" : "0.16");
        const Real mismatch = std::fabs(rep.volume_from_particles - rep.region_volume) / rep.region_volume;
        if (mismatch > 0.02)
            spdlog::warn("body \"{}\": particle volume / (1 - porosity) = {:.4g} m3 differs from the region's {:.4g} m3 by {:.1f} %",
                         b.name, rep.volume_from_particles, rep.region_volume, 100 * mismatch);
        built.bodies.push_back(rep);
    }
    // Zones: parts of the bodies regrouped by where their particles' centres lie.
    for (std::size_t zi = 0; zi < sc.zones.size(); ++zi) {
        const ZoneSpec& z = sc.zones[zi];
        const Region region(z.region, dim, [&](const std::string& key, std::string message) {
            return sc.locate(fmt::format("zone[{}].region.{}", zi, key), std::move(message));
        });
        std::vector<int> of;
        for (const auto& g : z.of) of.push_back(group_of(g));
        const int grp = group_of(z.group);
        const int mat = z.material.empty() ? -1 : material_index.at(z.material);
        std::size_t moved = 0;
        for (NewParticle& c : created) {
            if (!of.empty() && std::find(of.begin(), of.end(), c.group) == of.end()) continue;
            if (!region.contains(c.position)) continue;
            c.group = grp;
            if (mat >= 0) c.material = mat;
            ++moved;
        }
        if (moved == 0)
            throw InputError(sc.locate(fmt::format("zone[{}].region", zi),
                                       fmt::format("no particle{} has its centre in this region, so group \"{}\" would be empty; "
                                                   "expected a region over the bodies' particles", z.of.empty() ? "" : " of the groups in `of`", z.group)));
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
        P.position[i] = P.initial_position[i] = c.position;
        P.velocity[i] = c.velocity;
        P.angular_velocity[i] = c.angular_velocity;
        if (dim == 2) {
            P.velocity[i].y = 0;
            P.angular_velocity[i].x = P.angular_velocity[i].z = 0;
        }
        P.set_solid(i, c.radius, m.density, dim, c.fixed);
        if (!(std::isfinite(P.mass[i]) && P.mass[i] > 0 && std::isfinite(P.inertia[i]) && P.inertia[i] > 0))
            throw InputError(sc.locate(fmt::format("material[{}].density", c.material),
                                       fmt::format("{:g} kg/m3 gives a particle of radius {:g} m a mass of {:g} kg and a moment of inertia of {:g} kg m2; "
                                                   "expected a density that gives finite, positive values", m.density, c.radius, P.mass[i], P.inertia[i])));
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
            require_indexable(m.mesh, w.file.string(), "a coarser mesh");
            m.contact_class = cls;
            m.group = grp;
            m.until = w.until;
            solver.meshes.push_back(std::move(m));
        }
    }

    // Terrain: the raster's surface as a mesh wall (resampled first if asked).
    if (sc.terrain) {
        const auto& t = *sc.terrain;
        // A raster without georeference takes cell_size as its cell size; one with it is resampled.
        terrain::Raster dem = terrain::read_raster(t.file, 1, t.cell_size);
        if (t.cell_size && dem.georeferenced) {
            const double cells = std::round((dem.xmax() - dem.xmin()) / *t.cell_size) * std::round((dem.ymax() - dem.ymin()) / *t.cell_size);
            const double memory = static_cast<double>(available_memory_bytes()), needed = cells * terrain::bytes_per_terrain_cell;
            if (cells > 2e9 || (memory > 0 && needed > memory))
                throw InputError(sc.locate("terrain.cell_size", fmt::format("{:g} m would make the terrain {:.3g} cells (about {} as facets), more than {}; "
                                                                             "expected a cell size nearer the raster's {:g} m",
                                                                             *t.cell_size, cells, format_bytes(needed),
                                                                             cells > 2e9 ? std::string("a grid can index") : format_bytes(memory) + " of memory available", dem.dx)));
            dem = terrain::resample(dem, *t.cell_size);
        }
        const int mat = material_index.at(t.material), grp = group_of(t.group);
        dem::MeshWall m;
        m.name = "terrain";
        m.mesh = terrain::heightfield_mesh(dem, t.file.string());
        built.terrain = dem;
        require_indexable(m.mesh, t.file.string(), "terrain.cell_size");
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
        built.base_local_damping.push_back(ma.local_damping);
        for (int b = 0; b < nc; ++b) {
            const MaterialSpec& mb = sc.materials[static_cast<std::size_t>(class_key[static_cast<std::size_t>(b)].first)];
            if (ma.damping_is_rate != mb.damping_is_rate) {
                throw InputError(sc.locate(fmt::format("material[{}]", class_key[static_cast<std::size_t>(b)].first),
                                       fmt::format("damping is given as a rate in one of \"{}\" and \"{}\" and as a ratio in the other; "
                                                   "expected the same style for materials that touch", ma.name, mb.name)));
            }
            LinearContact::Params p = mixed_contact(ma, mb);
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
            if (!(std::isfinite(p.normal_stiffness) && p.normal_stiffness > 0 && std::isfinite(p.shear_stiffness)))
                throw InputError(sc.locate(fmt::format("material[{}].normal_stiffness", class_key[static_cast<std::size_t>(a)].first),
                                           fmt::format("the contact of \"{}\" and \"{}\" gets a normal stiffness of {:g} N/m and a shear stiffness of {:g} N/m "
                                                       "(the two bodies' springs in series); expected stiffnesses that give finite values", ma.name, mb.name,
                                                       p.normal_stiffness, p.shear_stiffness)));
            solver.contact_table[static_cast<std::size_t>(a * nc + b)] = p;
        }
    }

    built.class_group.resize(class_key.size());
    for (std::size_t c = 0; c < class_key.size(); ++c) built.class_group[c] = class_key[c].second;
    built.base_contact_table = solver.contact_table;
    // Friction laws: every [[friction_law]] is a model; pairs given friction = "NAME" use it.
    for (const auto& f : sc.friction_laws) solver.friction_models.push_back(f.model);
    built.base_friction_model_of_pair = friction_models_of_pairs(built, sc, {});
    for (const auto& st : sc.stages) friction_models_of_pairs(built, sc, st.strengths.contacts);  // checks each stage
    if (std::any_of(built.base_friction_model_of_pair.begin(), built.base_friction_model_of_pair.end(), [](std::int32_t m) { return m >= 0; }))
        solver.friction_model_of_pair = built.base_friction_model_of_pair;
    // Bond parameter sets: each [[bond]], then each (bond, joint set) pair: a fixed list, so that
    // bonds installed later by a stage index the same sets.
    for (const auto& b : sc.bonds) solver.bond_params.push_back(b.params);
    for (const auto& b : sc.bonds)
        for (const auto& js : sc.joint_sets) {
            dem::ParallelBond::Params jp = b.params;
            jp.tensile_strength = js.tensile_strength;
            jp.cohesion = js.cohesion;
            jp.shear_friction = js.shear_friction;
            if (js.normal_stiffness) { jp.normal_stiffness = *js.normal_stiffness; jp.effective_modulus = 0; }
            if (js.shear_stiffness) { jp.shear_stiffness = *js.shear_stiffness; jp.effective_modulus = 0; }
            if (js.friction) jp.contact_friction = *js.friction;
            solver.bond_params.push_back(jp);
        }
    built.base_bond_params = solver.bond_params;
    built.own_bond_params = sc.bonds.size();
    for (const auto& a : sc.anchors) built.base_anchor_capacity.insert(built.base_anchor_capacity.end(), static_cast<std::size_t>(a.count * a.rows), a.capacity);
    // Bonds and anchors are made now, also when a stage installs them later: the time step
    // must be stable for them (the stage checks again once it has made them).
    const bool deferred = std::any_of(sc.stages.begin(), sc.stages.end(), [](const StageSpec& st) { return st.install; });
    install_bonds_and_anchors(built, sc, !deferred);

    built.critical_dt = solver.critical_time_step();
    built.dt_auto = !sc.simulation.dt.has_value();
    if (!(std::isfinite(built.critical_dt) && built.critical_dt > 0))
        throw InputError(sc.locate("simulation", fmt::format("the critical time step sqrt(m/k) of the stiffest contact is {:g} s; expected a finite, positive "
                                                              "time step: check the materials' densities and stiffnesses", built.critical_dt)));
    if (sc.simulation.dt) {
        if (*sc.simulation.dt > built.critical_dt) {
            throw InputError(sc.locate("simulation.dt",
                                       fmt::format("{:.4g} s is above the critical time step {:.4g} s (sqrt(m/k) of the stiffest contact); "
                                                   "expected dt <= {:.4g} s, or dt = \"auto\"", *sc.simulation.dt, built.critical_dt, built.critical_dt)));
        }
        solver.settings.dt = *sc.simulation.dt;
    } else {
        solver.settings.dt = sc.simulation.dt_safety * built.critical_dt;
    }
    built.intervals = output_intervals(sc, solver.settings.dt);
    built.monitors = monitor_targets(sc, built);
    if (deferred) {
        solver.bonds.clear();
        solver.anchors.clear();
        built.installed = false;
    }
    return built;
}

void install_bonds_and_anchors(BuiltSimulation& built, const Scenario& sc, bool warn_if_none) {
    dem::Solver& solver = built.solver;
    dem::Particles& P = solver.particles;
    solver.bonds.clear();
    solver.anchors.clear();
    built.installed = true;
    std::map<std::string, int> group_index;
    for (std::size_t g = 0; g < built.group_names.size(); ++g) group_index[built.group_names[g]] = static_cast<int>(g);
    // Bonds: pairs of the groups whose surfaces are within the gap; the first [[bond]] that
    // matches a pair makes it.
    if (!sc.bonds.empty()) {
        Real rmax = 0, gap = 0;
        Vec3 lo = P.position[0], hi = P.position[0];
        for (std::size_t i = 0; i < P.size(); ++i) {
            rmax = std::max(rmax, P.radius[i]);
            for (int a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], P.position[i][a]);
                hi[a] = std::max(hi[a], P.position[i][a]);
            }
        }
        for (const auto& b : sc.bonds) gap = std::max(gap, b.gap);
        SphereGrid grid(lo, hi, 2 * rmax + gap, 3, P.size());
        grid.build(P.size(), [&](std::size_t i) { return P.position[i]; });
        std::vector<std::array<std::int32_t, 3>> pairs;  // i, j, bond set
        for (std::size_t i = 0; i < P.size(); ++i) {
            const std::string& gi = built.group_names[static_cast<std::size_t>(P.group[i])];
            grid.near(P.position[i], [&](std::size_t jj) {
                if (jj <= i) return;
                const Real surface_gap = norm(P.position[jj] - P.position[i]) - P.radius[i] - P.radius[jj];
                const std::string& gj = built.group_names[static_cast<std::size_t>(P.group[jj])];
                for (std::size_t k = 0; k < sc.bonds.size(); ++k) {
                    const BondSpec& bs = sc.bonds[k];
                    const bool groups_match = (bs.group_a == gi && bs.group_b == gj) || (bs.group_a == gj && bs.group_b == gi);
                    if (!groups_match || surface_gap > bs.gap + 1e-9 * (P.radius[i] + P.radius[jj])) continue;
                    pairs.push_back({static_cast<std::int32_t>(i), static_cast<std::int32_t>(jj), static_cast<std::int32_t>(k)});
                    break;
                }
            });
        }
        std::sort(pairs.begin(), pairs.end());  // in particle order
        // Joint sets: a bond whose particles lie on opposite sides of a plane of the set (the
        // first set that cuts it) takes the joint's properties: the parameter set of its
        // (bond table, joint set) pair.
        auto side = [](const JointSetSpec& js, const Vec3& x) {
            const Real h = dot(js.normal, x - js.origin);
            return js.spacing ? static_cast<std::int64_t>(std::floor(h / *js.spacing)) : static_cast<std::int64_t>(h >= 0);
        };
        for (const auto& q : pairs) {
            dem::Bond bond;
            bond.i = q[0];
            bond.j = q[1];
            bond.params = q[2];
            const auto i = static_cast<std::size_t>(q[0]), j = static_cast<std::size_t>(q[1]);
            for (std::size_t k = 0; k < sc.joint_sets.size(); ++k) {
                const JointSetSpec& js = sc.joint_sets[k];
                auto in_groups = [&](std::size_t p) {
                    const std::string& g = built.group_names[static_cast<std::size_t>(P.group[p])];
                    return js.groups.empty() || std::find(js.groups.begin(), js.groups.end(), g) != js.groups.end();
                };
                if (!in_groups(i) || !in_groups(j) || side(js, P.position[i]) == side(js, P.position[j])) continue;
                bond.params = static_cast<std::int32_t>(sc.bonds.size() + static_cast<std::size_t>(q[2]) * sc.joint_sets.size() + k);
                break;
            }
            solver.bonds.push_back(bond);
        }
        if (solver.bonds.empty() && warn_if_none)
            spdlog::warn("[[bond]]: no pair of particles of the named groups is within the gap; no bonds were made");
    }

    // Anchors: each head on the nearest particle of the group, the tendon running `length`
    // into the ground at the azimuth and inclination; installed without pre-tension.
    for (std::size_t ai = 0; ai < sc.anchors.size(); ++ai) {
        const AnchorSpec& a = sc.anchors[ai];
        const Vec3 dir{std::cos(a.inclination) * std::sin(a.azimuth), std::cos(a.inclination) * std::cos(a.azimuth), -std::sin(a.inclination)};
        const int grp = group_index.count(a.group) ? group_index.at(a.group) : -1;
        for (int row = 0; row < a.rows; ++row)
            for (int k = 0; k < a.count; ++k) {
                const Vec3 head = a.start + (a.count > 1 ? static_cast<Real>(k) / (a.count - 1) : 0.0) * (a.end - a.start) + static_cast<Real>(row) * a.row_offset;
                std::int64_t best = -1;
                Real best_d = std::numeric_limits<Real>::infinity();
                for (std::size_t i = 0; i < P.size(); ++i) {
                    if (P.group[i] != grp) continue;
                    const Real d2 = norm2(P.position[i] - head);
                    if (d2 < best_d) { best_d = d2; best = static_cast<std::int64_t>(i); }
                }
                if (best < 0)
                    throw InputError(sc.locate(fmt::format("anchor[{}].group", ai),
                                               fmt::format("group \"{}\" has no particles to anchor; expected a group of a [[body]] or [[particle]]", a.group)));
                dem::Anchor an;
                an.i = static_cast<std::int32_t>(best);
                an.ground = head + a.length * dir;
                an.rest_length = norm(an.ground - P.position[static_cast<std::size_t>(best)]);
                an.stiffness = a.stiffness;
                an.capacity = a.capacity;
                solver.anchors.push_back(an);
            }
    }

    solver.refresh_bonds();
}

void apply_stage_motion(BuiltSimulation& built, const StageSpec& stage) {
    dem::Solver& solver = built.solver;
    for (std::size_t c = 0; c < solver.classes.size(); ++c)
        solver.classes[c].local_damping = stage.local_damping.value_or(built.base_local_damping[c]);
    solver.settings.rotation_frozen = stage.fix_rotation;
    if (stage.fix_rotation) std::fill(solver.particles.angular_velocity.begin(), solver.particles.angular_velocity.end(), Vec3{});
}

void apply_strengths(BuiltSimulation& built, const StrengthScaling& k) {
    dem::Solver& solver = built.solver;
    for (std::size_t idx = 0; idx < solver.contact_table.size(); ++idx) {
        solver.contact_table[idx] = built.base_contact_table[idx];
        solver.contact_table[idx].friction *= k.friction;
    }
    for_group_pairs(built, k.contacts, [&](std::size_t idx, const StrengthScaling::Pair& pair) { solver.contact_table[idx].friction = pair.friction; });
    const std::size_t bond_tables = built.base_bond_params.size();
    for (std::size_t q = 0; q < bond_tables; ++q) {
        dem::ParallelBond::Params p = built.base_bond_params[q];
        p.tensile_strength *= k.bond_strength;
        p.cohesion *= k.bond_strength;
        p.shear_friction *= k.friction;  // tan(phi) / F
        if (p.contact_friction >= 0) p.contact_friction *= k.friction;
        solver.bond_params[q] = p;
    }
    if (k.joint_friction) {
        // Parameter sets after the [[bond]]s' own are the jointed ones (see build_simulation).
        const std::size_t own = built.own_bond_params;
        for (std::size_t q = own; q < bond_tables; ++q) solver.bond_params[q].contact_friction = *k.joint_friction;
    }
    for (std::size_t a = 0; a < solver.anchors.size(); ++a) solver.anchors[a].capacity = built.base_anchor_capacity[a] * k.anchor_capacity;
    solver.refresh_bonds();
    if (!solver.friction_models.empty()) {
        // The scenario's pairs, then the stage's (build_simulation checked every stage's result).
        std::vector<std::int32_t> laws = built.base_friction_model_of_pair;
        for_group_pairs(built, k.contacts, [&](std::size_t idx, const StrengthScaling::Pair& pair) { laws[idx] = pair.friction_model; });
        const bool any = std::any_of(laws.begin(), laws.end(), [](std::int32_t m) { return m >= 0; });
        if (!any) laws.clear();
        if (laws != solver.friction_model_of_pair) {
            solver.friction_model_of_pair = laws;
            solver.refresh_friction();
        }
    }
}

}  // namespace talus::scenario
