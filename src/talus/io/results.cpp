#include "talus/io/results.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <map>
#include <numeric>
#include <stdexcept>

#include "talus/core/files.hpp"
#include "talus/geometry/solid.hpp"
#include "talus/scenario/scenario.hpp"
#include "talus/terrain/deposit.hpp"

namespace talus::io {

namespace fs = std::filesystem;

void write_final_particles(const fs::path& dir, const run::Engine& engine, const run::Scene& scene) {
    const run::ParticleView p = engine.particles();
    std::vector<std::size_t> order(p.count);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
    // A continuum's state after the motion (SPH): the fields the engine has of these.
    std::vector<run::Field> extra;
    const auto fields = engine.frame_fields({});
    for (const char* name : {"pressure", "density", "stress", "plastic_strain"})
        if (std::find(fields.begin(), fields.end(), name) != fields.end()) extra.push_back(engine.field(name));
    AtomicFile file(dir / "final_particles.csv");  // streamed a chunk of rows at a time: never whole in memory
    fmt::memory_buffer out;
    fmt::format_to(std::back_inserter(out), "id,x,y,z,vx,vy,vz,radius,group,x0,y0,z0,mass,fixed{}", p.clump ? ",clump" : "");
    for (const run::Field& f : extra) {
        if (f.components == 6)
            for (const char* c : {"xx", "yy", "zz", "xy", "yz", "xz"}) fmt::format_to(std::back_inserter(out), ",{}_{}", f.name, c);
        else
            fmt::format_to(std::back_inserter(out), ",{}", f.name);
    }
    out.push_back('\n');
    for (std::size_t i : order) {
        fmt::format_to(std::back_inserter(out), "{},{:.9g},{:.9g},{:.9g},{:.6g},{:.6g},{:.6g},{:.6g},{},{:.9g},{:.9g},{:.9g},{:.9g},{}", p.id[i],
                       p.position[i].x, p.position[i].y, p.position[i].z, p.velocity[i].x, p.velocity[i].y, p.velocity[i].z, p.radius[i],
                       scene.group_names[static_cast<std::size_t>(p.group[i])], p.initial_position[i].x, p.initial_position[i].y,
                       p.initial_position[i].z, p.mass[i], p.translation_fixed(i) ? 1 : 0);
        if (p.clump) fmt::format_to(std::back_inserter(out), ",{}", p.clump[i]);
        for (const run::Field& f : extra)
            for (int c = 0; c < f.components; ++c)
                fmt::format_to(std::back_inserter(out), ",{:.9g}", f.real[i * static_cast<std::size_t>(f.components) + static_cast<std::size_t>(c)]);
        out.push_back('\n');
        if (out.size() > (1u << 20)) {
            file.append(std::string_view(out.data(), out.size()));
            out.clear();
        }
    }
    file.append(std::string_view(out.data(), out.size()));
    file.commit();
}

void write_tables(const fs::path& dir, const run::Engine& engine) {
    for (const run::Table& t : engine.tables()) write_file_atomically(dir / t.file, t.text);
}

std::optional<run::Json> write_deposit_maps(const fs::path& dir, const run::Engine& engine, const run::Scene& scene, const scenario::Scenario& sc) {
    if (!scene.terrain) return std::nullopt;
    const int dim = sc.simulation.dimension;
    const run::ParticleView p = engine.particles();
    // Porosity: as given, or the bodies' (weighted by region volume; a body cut into blocks is
    // solid rock block by block, and has none).
    double porosity = 0, weight = 0;
    for (const auto& b : scene.bodies) {
        if (b.blocks > 0) continue;
        porosity += b.porosity * b.region_volume;
        weight += b.region_volume;
    }
    porosity = sc.deposit.porosity.value_or(weight > 0 ? porosity / weight : 0);
    // A clump is solid and counts once: its own volume (bodies() gives it as the radius of a
    // sphere of that volume), shared among its members by their spheres' volume, not divided by
    // the porosity; the members' spheres, which may overlap, give the surface.
    std::map<std::int64_t, double> spheres;  // per clump: the sum of its members' r^3
    if (p.clump)
        for (std::size_t i = 0; i < p.count; ++i)
            if (p.clump[i] >= 0) spheres[p.clump[i]] += std::pow(p.radius[i], 3);
    std::map<std::int64_t, double> per_r3;  // per clump: its volume over that sum
    if (!spheres.empty()) {
        const run::ParticleView b = engine.bodies();
        for (const auto& [id, sum] : spheres) {
            const std::int64_t k = engine.body_index_of(id);
            if (k < 0) throw std::logic_error("write_deposit_maps: a clump without its body");
            per_r3[id] = geometry::ball_volume(b.radius[static_cast<std::size_t>(k)], dim) / sum;
        }
    }
    std::vector<Vec3> pos;
    std::vector<Real> rad, bulk;
    double mean_r = 0;
    for (std::size_t i = 0; i < p.count; ++i) {
        if (p.translation_fixed(i)) continue;
        pos.push_back(p.position[i]);
        rad.push_back(p.radius[i]);
        if (p.clump)  // else none: the balls' volumes over (1 - porosity)
            bulk.push_back(p.clump[i] >= 0 ? per_r3[p.clump[i]] * std::pow(p.radius[i], 3) : geometry::ball_volume(p.radius[i], dim) / (1 - porosity));
        mean_r += p.radius[i];
    }
    if (pos.empty()) return std::nullopt;
    mean_r /= static_cast<double>(pos.size());
    const double threshold = sc.deposit.threshold.value_or(mean_r);
    const auto maps = terrain::deposit_maps(*scene.terrain, pos, rad, porosity, dim, bulk);
    const bool by_volume = sc.deposit.method == "volume";
    terrain::write_geotiff(dir / "deposit_thickness.tif", by_volume ? maps.volume : maps.surface);
    terrain::write_geotiff(dir / (by_volume ? "deposit_thickness_surface.tif" : "deposit_thickness_volume.tif"),
                           by_volume ? maps.surface : maps.volume);
    auto figures = [&](const terrain::Raster& r) {
        const auto f = terrain::deposit_figures(r, threshold, dim);
        return run::Json{{dim == 2 ? "length_m" : "area_m2", f.area},
                         {"max_thickness_m", f.max_thickness},
                         {"mean_thickness_m", f.mean_thickness},
                         {dim == 2 ? "volume_m2_per_m" : "volume_m3", f.volume}};
    };
    return run::Json{{"file", "deposit_thickness.tif"},
                     {"method", sc.deposit.method},
                     {"threshold_m", threshold},
                     {"porosity", porosity},
                     {"volume_method", figures(maps.volume)},
                     {"surface_method", figures(maps.surface)}};
}

}  // namespace talus::io
