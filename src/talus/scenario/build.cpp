#include "talus/scenario/build.hpp"
#include "talus/scenario/scene_checks.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <array>
#include <limits>
#include <map>
#include <spdlog/spdlog.h>

#include "talus/backend/backend.hpp"
#include "talus/core/error.hpp"
#include "talus/core/resources.hpp"
#include "talus/core/rng.hpp"
#include "talus/geometry/mesh.hpp"
#include "talus/geometry/solid.hpp"
#include "talus/scenario/fill.hpp"
#include "talus/scenario/region.hpp"
#include "talus/terrain/heightfield.hpp"
#include "talus/terrain/raster.hpp"

namespace talus::scenario {

using dem::LinearContact;

int resolve_threads(int cli_threads, int scenario_threads) {
    if (cli_threads > 0) return cli_threads;
    if (scenario_threads > 0) return scenario_threads;
    return std::max(1, backend::core_count());
}

namespace {

struct NewParticle {
    Vec3 position, velocity, angular_velocity;
    Real radius;
    int material, group;
    bool fixed;
    bool no_spin = false;  // body.fix_rotation
};

/// Body bi's spheres cut into blocks by its cut_by joint sets: each block the spheres whose
/// centres lie between the same two planes of every set (a set without spacing: on the same
/// side of its plane), in order of their first sphere. A set all of whose spheres lie between
/// the same two planes cuts nothing: a located error.
std::vector<std::vector<std::size_t>> cut_into_blocks(const Scenario& sc, std::size_t bi, const std::vector<Sphere>& spheres) {
    const BodySpec& body = sc.bodies[bi];
    std::vector<std::vector<std::int64_t>> slab(spheres.size());
    for (const std::string& name : body.cut_by) {
        const auto it = std::find_if(sc.joint_sets.begin(), sc.joint_sets.end(), [&](const JointSetSpec& j) { return j.name == name; });
        const JointSetSpec& j = *it;  // the parse checked the names
        Real lo = std::numeric_limits<Real>::infinity(), hi = -lo;
        std::int64_t first = 0;
        bool cuts = false;
        for (std::size_t k = 0; k < spheres.size(); ++k) {
            const Real h = dot(j.normal, spheres[k].position - j.origin);
            const std::int64_t s = j.spacing ? static_cast<std::int64_t>(std::floor(h / *j.spacing)) : (h >= 0 ? 1 : 0);
            if (k == 0) first = s;
            cuts = cuts || s != first;
            lo = std::min(lo, h);
            hi = std::max(hi, h);
            slab[k].push_back(s);
        }
        if (!cuts) {
            const auto k = static_cast<std::size_t>(it - sc.joint_sets.begin());
            throw InputError(sc.locate(
                fmt::format("joint_set[{}].{}", k, j.spacing ? "spacing" : "origin"),
                j.spacing ? fmt::format("joint set \"{}\" cuts no block of body \"{}\": the body's particles span {:.4g} m along the set's "
                                        "normal, all between two of its planes {:.4g} m apart; expected a smaller spacing, or an origin "
                                        "that puts a plane through the body",
                                        j.name, body.name, hi - lo, *j.spacing)
                          : fmt::format("joint set \"{}\" cuts no block of body \"{}\": its one plane (no spacing) misses the body, "
                                        "whose particles lie {:.4g} to {:.4g} m from it along its normal; expected an origin (a point on "
                                        "the plane) within the body, or a spacing",
                                        j.name, body.name, lo, hi)));
        }
    }
    std::map<std::vector<std::int64_t>, std::size_t> block_of;
    std::vector<std::vector<std::size_t>> blocks;
    for (std::size_t k = 0; k < spheres.size(); ++k) {
        const auto [it, fresh] = block_of.try_emplace(slab[k], blocks.size());
        if (fresh) blocks.emplace_back();
        blocks[it->second].push_back(k);
    }
    return blocks;
}


/// Mesh contacts pack (wall, triangle) into 32 bits: 24 bits for the triangle.
void require_indexable(const geometry::TriangleMesh& mesh, const std::string& file, const std::string& remedy) {
    constexpr std::size_t limit = (1u << 24) - 1;
    if (mesh.triangles.size() > limit)
        throw InputError(Diagnostic{
            file, 0, 0, "",
            fmt::format("has {} facets; a wall may have at most {}; expected fewer, e.g. through {}", mesh.triangles.size(), limit, remedy)});
}

}  // namespace

dem::ContactParams mixed_contact(const MaterialSpec& ma, const MaterialSpec& mb) {
    dem::ContactParams p;
    p.model = ma.contact_model;
    dem::mix_elastic(ma.elastic, mb.elastic, p);
    p.friction = std::min(ma.friction, mb.friction);
    p.normal_damping = 0.5 * (ma.normal_damping + mb.normal_damping);
    p.shear_damping = 0.5 * (ma.shear_damping + mb.shear_damping);
    p.damping_is_rate = ma.damping_is_rate;
    p.normal_mode = (ma.normal_mode == LinearContact::NormalMode::no_tension || mb.normal_mode == LinearContact::NormalMode::no_tension)
                        ? LinearContact::NormalMode::no_tension
                        : LinearContact::NormalMode::full;
    p.slip_rule = (ma.slip_rule == LinearContact::SlipRule::lammps || mb.slip_rule == LinearContact::SlipRule::lammps)
                      ? LinearContact::SlipRule::lammps
                      : LinearContact::SlipRule::pfc;
    p.rolling_friction = std::min(ma.rolling_friction, mb.rolling_friction);
    return p;
}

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
        material_index[m.name] = static_cast<int>(built.scene.material_names.size());
        built.scene.material_names.push_back(m.name);
    }
    auto group_of = [&](const std::string& g) {
        auto [it, inserted] = group_index.try_emplace(g, static_cast<int>(built.scene.group_names.size()));
        if (inserted) built.scene.group_names.push_back(g);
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
    struct NewBlock {  // a body's block (cut_by): its spheres as one clump
        std::vector<dem::ClumpMember> members;
        Real volume = 0;  // its share of the region's
        Vec3 velocity;
        int material = 0, group = 0;
    };
    std::vector<NewBlock> blocks;
    for (std::size_t bi = 0; bi < sc.bodies.size(); ++bi) {
        const BodySpec& b = sc.bodies[bi];
        const int mat = material_index.at(b.material), grp = group_of(b.group);
        const auto seed =
            static_cast<std::uint64_t>(b.fill.jitter_seed ? b.fill.jitter_seed : sc.simulation.seed * 1000003 + static_cast<std::int64_t>(bi));
        const Region& region = regions[bi];
        const MaterialSpec& material = sc.materials[static_cast<std::size_t>(mat)];
        FillResult fill;
        try {
            if (b.fill.kind == "lattice")
                fill = fill_lattice(b.fill, region, seed);
            else if (b.fill.kind == "random")
                fill = fill_random(b.fill, region, seed);
            else
                fill = fill_deposit(b.fill, region, seed, material.density, mixed_contact(material, material),
                                    b.fill.gravity.value_or(sc.simulation.gravity), threads);
        } catch (const InputError& e) {  // the fills do not know where the body was given
            std::vector<Diagnostic> located;
            for (const Diagnostic& d : e.diagnostics())
                located.push_back(d.file.empty() ? sc.locate(fmt::format("body[{}].fill", bi), d.message) : d);
            throw InputError(located);
        }
        if (fill.spheres.empty())
            throw InputError(sc.locate(fmt::format("body[{}].fill", bi),
                                       "the fill placed no particles in the region; expected a region larger than one particle"));
        BodyReport rep;
        rep.name = b.name;
        rep.fill = b.fill.kind;
        rep.particles = fill.spheres.size();
        rep.region_volume = region.volume();
        for (const Sphere& s : fill.spheres) rep.particle_volume += geometry::ball_volume(s.radius, dim);
        if (b.cut_by.empty()) {
            for (const Sphere& s : fill.spheres) created.push_back({s.position, b.velocity, {}, s.radius, mat, grp, b.fixed, b.fix_rotation});
        } else {
            auto cut = cut_into_blocks(sc, bi, fill.spheres);
            for (const auto& members : cut) {
                NewBlock blk{{}, 0, b.velocity, mat, grp};
                Real spheres = 0;
                for (const std::size_t k : members) {
                    blk.members.push_back({fill.spheres[k].position, fill.spheres[k].radius});
                    spheres += geometry::ball_volume(fill.spheres[k].radius, dim);
                }
                blk.volume = rep.region_volume * spheres / rep.particle_volume;
                rep.block_spheres_min = rep.blocks ? std::min(rep.block_spheres_min, members.size()) : members.size();
                rep.block_spheres_max = std::max(rep.block_spheres_max, members.size());
                ++rep.blocks;
                blocks.push_back(std::move(blk));
            }
        }
        rep.porosity = sampled_porosity(region, fill.spheres, seed ^ 0x5eedULL);
        if (b.fill.kind == "random") rep.porosity_target = b.fill.porosity;
        rep.volume_from_particles = rep.particle_volume / (1 - rep.porosity);
        rep.max_overlap = fill.max_overlap;
        rep.removed = fill.removed;
        rep.settle_time = fill.settle_time;
        rep.settled = fill.settled;
        if (b.fill.kind == "random" && fill.removed > 0)
            spdlog::warn(
                "body \"{}\": the packing jammed and {} particles ({:.1f} %) were dropped; the body is only a few particles thick "
                "for porosity {:.2f}: use smaller particles, a higher porosity or a deposit fill",
                b.name, fill.removed, 100.0 * static_cast<double>(fill.removed) / static_cast<double>(fill.removed + fill.spheres.size()),
                b.fill.porosity);
        if (b.fill.kind == "random" && std::fabs(rep.porosity - b.fill.porosity) > 0.02)
            spdlog::warn(
                "body \"{}\": porosity {:.3f} reached, target {:.3f} (overlaps up to {:.1f} % of a radius remain); "
                "random packings of {} jam near porosity {}",
                b.name, rep.porosity, b.fill.porosity, 100 * fill.max_overlap, dim == 3 ? "spheres" : "disks", dim == 3 ? "0.36" : "0.16");
        const Real mismatch = std::fabs(rep.volume_from_particles - rep.region_volume) / rep.region_volume;
        if (mismatch > 0.02)
            spdlog::warn("body \"{}\": particle volume / (1 - porosity) = {:.4g} m3 differs from the region's {:.4g} m3 by {:.1f} %", b.name,
                         rep.volume_from_particles, rep.region_volume, 100 * mismatch);
        built.scene.bodies.push_back(rep);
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
                                                   "expected a region over the bodies' particles",
                                                   z.of.empty() ? "" : " of the groups in `of`", z.group)));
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
        if (c.no_spin) {
            P.fixed[i] |= dem::fixed_rotation;
            P.set_inverse_inertia(i, P.mass[i], P.inertia[i]);
        }
        if (!(std::isfinite(P.mass[i]) && P.mass[i] > 0 && std::isfinite(P.inertia[i]) && P.inertia[i] > 0))
            throw InputError(
                sc.locate(fmt::format("material[{}].density", c.material),
                          fmt::format("{:g} kg/m3 gives a particle of radius {:g} m a mass of {:g} kg and a moment of inertia of {:g} kg m2; "
                                      "expected a density that gives finite, positive values",
                                      m.density, c.radius, P.mass[i], P.inertia[i])));
        P.material[i] = c.material;
        P.group[i] = c.group;
        P.contact_class[i] = class_of(c.material, c.group);
        P.id[i] = static_cast<std::int64_t>(i);
    }
    // Clumps: their members are particles after the others.
    for (std::size_t k = 0; k < sc.clumps.size(); ++k) {
        const ClumpSpec& spec = sc.clumps[k];
        std::vector<dem::ClumpMember> members;
        for (const auto& m : spec.members) members.push_back({m.position, m.radius});
        const int mat = material_index.at(spec.material), grp = group_of(spec.group);
        try {
            solver.add_clump(members, sc.materials[static_cast<std::size_t>(mat)].density, spec.velocity, mat, grp, class_of(mat, grp));
        } catch (const std::invalid_argument& e) {
            throw InputError(sc.locate(fmt::format("clump[{}].members", k), e.what()));
        }
    }
    for (const NewBlock& blk : blocks)
        solver.add_clump(blk.members, sc.materials[static_cast<std::size_t>(blk.material)].density, blk.velocity, blk.material, blk.group,
                         class_of(blk.material, blk.group), blk.volume);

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
                throw InputError(
                    sc.locate("terrain.cell_size",
                              fmt::format("{:g} m would make the terrain {:.3g} cells (about {} as facets), more than {}; "
                                          "expected a cell size nearer the raster's {:g} m",
                                          *t.cell_size, cells, format_bytes(needed),
                                          cells > 2e9 ? std::string("a grid can index") : format_bytes(memory) + " of memory available", dem.dx)));
            dem = terrain::resample(dem, *t.cell_size);
        }
        const int mat = material_index.at(t.material), grp = group_of(t.group);
        dem::MeshWall m;
        m.name = "terrain";
        m.mesh = terrain::heightfield_mesh(dem, t.file.string());
        built.scene.terrain = dem;
        require_indexable(m.mesh, t.file.string(), "terrain.cell_size");
        m.contact_class = class_of(mat, grp);
        m.group = grp;
        solver.meshes.push_back(std::move(m));
    }

    // The domain: given, or with a terrain its box (and the particles') widened by a tenth of its
    // size, and by its whole size upward; a particle that leaves it has fallen off the terrain.
    if (sc.simulation.domain_min) {
        solver.settings.domain = true;
        solver.settings.domain_lo = *sc.simulation.domain_min;
        solver.settings.domain_hi = *sc.simulation.domain_max;
    } else if (built.scene.terrain) {
        const terrain::Raster& t = *built.scene.terrain;
        Vec3 lo{t.xmin(), t.ymin(), std::numeric_limits<Real>::infinity()}, hi{t.xmax(), t.ymax(), -std::numeric_limits<Real>::infinity()};
        for (const double z : t.values)
            if (!t.is_nodata(z)) {
                lo.z = std::min(lo.z, z);
                hi.z = std::max(hi.z, z);
            }
        for (const Vec3& x : solver.particles.position)
            for (int a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], x[a]);
                hi[a] = std::max(hi[a], x[a]);
            }
        const Vec3 size = hi - lo;
        const Real margin = 0.1 * std::max({size.x, size.y, size.z});
        solver.settings.domain = std::isfinite(margin);
        solver.settings.domain_lo = lo - Vec3{margin, margin, margin};
        solver.settings.domain_hi = hi + Vec3{margin, margin, margin + size.z};
        if (dim == 2) {  // disks stay on y = 0
            solver.settings.domain_lo.y = -std::numeric_limits<Real>::infinity();
            solver.settings.domain_hi.y = std::numeric_limits<Real>::infinity();
        }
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
                                                       "expected the same style for materials that touch",
                                                       ma.name, mb.name)));
            }
            if (ma.contact_model != mb.contact_model) {
                const auto names = dem::contact_model_names();
                throw InputError(sc.locate(fmt::format("material[{}]", class_key[static_cast<std::size_t>(b)].first),
                                           fmt::format("\"{}\" uses the {} contact model and \"{}\" the {} one; expected the same "
                                                       "contact_model for materials that touch",
                                                       ma.name, names[ma.contact_model], mb.name, names[mb.contact_model])));
            }
            dem::ContactParams p = mixed_contact(ma, mb);
            const bool linear = p.model == 0;  // the constant springs that [[contact]] may set
            const std::string& ga = built.scene.group_names[static_cast<std::size_t>(class_key[static_cast<std::size_t>(a)].second)];
            const std::string& gb = built.scene.group_names[static_cast<std::size_t>(class_key[static_cast<std::size_t>(b)].second)];
            for (const auto& c : sc.contacts) {
                if (!((c.group_a == ga && c.group_b == gb) || (c.group_a == gb && c.group_b == ga))) continue;
                if (c.friction) p.friction = *c.friction;
                if ((c.normal_stiffness || c.shear_stiffness) && !linear)
                    throw InputError(sc.locate(fmt::format("contact[{}].{}", &c - sc.contacts.data(), c.normal_stiffness ? "normal_stiffness" : "shear_stiffness"),
                                               fmt::format("sets a stiffness for the contact of \"{}\" and \"{}\", whose materials use the hertz "
                                                           "contact model; expected no stiffness there (hertz springs follow from youngs_modulus "
                                                           "and poisson_ratio)",
                                                           ma.name, mb.name)));
                if (c.normal_stiffness) p.normal_stiffness = *c.normal_stiffness;
                if (c.shear_stiffness) p.shear_stiffness = *c.shear_stiffness;
                if (c.normal_damping) {
                    p.normal_damping = *c.normal_damping;
                    p.damping_is_rate = false;
                }
                if (c.shear_damping) {
                    p.shear_damping = *c.shear_damping;
                    p.damping_is_rate = false;
                }
                if (c.rolling_friction) p.rolling_friction = *c.rolling_friction;
            }
            if (linear && !(std::isfinite(p.normal_stiffness) && p.normal_stiffness > 0 && std::isfinite(p.shear_stiffness)))
                throw InputError(
                    sc.locate(fmt::format("material[{}].normal_stiffness", class_key[static_cast<std::size_t>(a)].first),
                              fmt::format("the contact of \"{}\" and \"{}\" gets a normal stiffness of {:g} N/m and a shear stiffness of {:g} N/m "
                                          "(the two bodies' springs in series); expected stiffnesses that give finite values",
                                          ma.name, mb.name, p.normal_stiffness, p.shear_stiffness)));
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
            if (js.normal_stiffness) {
                jp.normal_stiffness = *js.normal_stiffness;
                jp.effective_modulus = 0;
            }
            if (js.shear_stiffness) {
                jp.shear_stiffness = *js.shear_stiffness;
                jp.effective_modulus = 0;
            }
            if (js.friction) jp.contact_friction = *js.friction;
            solver.bond_params.push_back(jp);
        }
    built.base_bond_params = solver.bond_params;
    built.own_bond_params = sc.bonds.size();
    for (const auto& a : sc.anchors)
        built.base_anchor_capacity.insert(built.base_anchor_capacity.end(), static_cast<std::size_t>(a.count * a.rows), a.capacity);
    // Bonds and anchors are made now, also when a stage installs them later: the time step
    // must be stable for them (the stage checks again once it has made them).
    const bool deferred = std::any_of(sc.stages.begin(), sc.stages.end(), [](const StageSpec& st) { return st.install; });
    install_bonds_and_anchors(built, sc, !deferred);

    built.scene.critical_dt = solver.critical_time_step();
    built.scene.dt_auto = !sc.simulation.dt.has_value();
    built.scene.dt_rule = built.scene.dt_auto ? fmt::format("auto, safety {}", sc.simulation.dt_safety) : "given";
    if (!(std::isfinite(built.scene.critical_dt) && built.scene.critical_dt > 0))
        throw InputError(
            sc.locate("simulation", fmt::format("the critical time step sqrt(m/k) of the stiffest contact is {:g} s; expected a finite, positive "
                                                "time step: check the materials' densities and stiffnesses",
                                                built.scene.critical_dt)));
    if (sc.simulation.dt) {
        if (*sc.simulation.dt > built.scene.critical_dt) {
            throw InputError(
                sc.locate("simulation.dt", fmt::format("{:.4g} s is above the critical time step {:.4g} s (sqrt(m/k) of the stiffest contact); "
                                                       "expected dt <= {:.4g} s, or dt = \"auto\"",
                                                       *sc.simulation.dt, built.scene.critical_dt, built.scene.critical_dt)));
        }
        solver.settings.dt = *sc.simulation.dt;
    } else {
        solver.settings.dt = sc.simulation.dt_safety * built.scene.critical_dt;
    }
    built.scene.intervals = output_intervals(sc, solver.settings.dt);
    built.scene.gravity = solver.settings.gravity;
    {
        const dem::Particles& p = solver.particles;
        run::ParticleView view;
        view.count = p.size();
        view.initial_position = p.initial_position.data();
        view.id = p.id.data();
        view.group = p.group.data();
        built.scene.monitors = monitor_targets(sc, built.scene, view, solver.settings.dt);
    }
    if (sc.entrainment)  // an empty bed (a group of walls, or of fixed particles) would measure nothing
        for (const std::string& name : sc.entrainment->bed) {
            const int g = group_of(name);
            bool free = false;
            for (std::size_t i = 0; i < solver.particles.size() && !free; ++i)
                free = solver.particles.group[i] == g && !(solver.particles.fixed[i] & dem::fixed_translation);
            if (!free)
                throw InputError(sc.locate("entrainment.bed", fmt::format("group \"{}\" has no free particle: the bed would be empty; expected "
                                                                          "the groups of the erodible bed's particles (a [[body]]'s group)",
                                                                          name)));
        }
    if (deferred) {
        solver.bonds.clear();
        solver.anchors.clear();
        built.installed = false;
    }
    return built;
}

}  // namespace talus::scenario
