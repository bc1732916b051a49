#include "talus/io/frames.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace talus::io {

namespace fs = std::filesystem;

void write_frame(const fs::path& dir, const run::Engine& engine, const std::vector<std::string>& asked, std::int64_t frame,
                 std::vector<PvdEntry>& pvd) {
    const std::string name = fmt::format("frame_{:05}.vtp", frame);
    std::vector<run::Field> fields;
    for (const auto& f : engine.frame_fields(asked)) fields.push_back(engine.field(f));
    write_particles_vtp(dir / name, engine.particles(), fields);
    pvd.push_back({engine.time(), name});
    write_pvd(dir / "frames.pvd", pvd);
    for (const run::LineSeries& lines : engine.line_series()) {  // a series of its own, same times: open NAME.pvd next to frames.pvd
        std::vector<PvdEntry> series;
        for (const auto& e : pvd) series.push_back({e.time, lines.name + "_" + e.file.substr(6)});
        write_lines_vtp(dir / series.back().file, lines);
        write_pvd(dir / (lines.name + ".pvd"), series);
    }
}

void write_boundaries(const fs::path& dir, const run::Engine& engine) {
    const run::ParticleView p = engine.particles();
    double extent = 1;
    for (std::size_t i = 0; i < p.count; ++i)
        extent = std::max({extent, std::fabs(p.position[i].x), std::fabs(p.position[i].y), std::fabs(p.position[i].z)});
    const auto boundaries = engine.boundaries();
    const bool walls =
        std::any_of(boundaries.begin(), boundaries.end(), [](const run::Boundary& b) { return b.plane_normal || (b.mesh && !b.mesh->grid); });
    if (walls) write_walls_vtp(dir / "walls.vtp", boundaries, 2 * extent);
    for (const auto& b : boundaries)
        if (b.mesh && b.mesh->grid) write_mesh_vtp(dir / "terrain.vtp", *b.mesh);
}

}  // namespace talus::io
