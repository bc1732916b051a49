#pragma once
// VTK XML PolyData (.vtp) frames and the .pvd series ParaView opens, from the engine seam's
// views (run/engine.hpp): particles with their fields, line series, boundaries, meshes.
#include <filesystem>
#include <string>
#include <vector>

#include "talus/geometry/mesh.hpp"
#include "talus/run/engine.hpp"

namespace talus::io {

/// Writes particles as points with point data: id, radius, velocity, displacement and group,
/// then `fields` in their order. Binary (base64) arrays with 64-bit byte counts.
void write_particles_vtp(const std::filesystem::path& file, const run::ParticleView& particles, const std::vector<run::Field>& fields);

/// Writes the boundaries once: planes as quads spanning `extent` around their point, meshes as
/// triangles, with cell data `wall` (the boundary's index). Heightfield meshes (the terrain)
/// are left to write_mesh_vtp.
void write_walls_vtp(const std::filesystem::path& file, const std::vector<run::Boundary>& boundaries, double extent);

/// Writes a line series (bonds, anchors) with its cell data.
void write_lines_vtp(const std::filesystem::path& file, const run::LineSeries& lines);

/// Writes one triangle mesh (e.g. the terrain) with its vertices' elevation as point data.
void write_mesh_vtp(const std::filesystem::path& file, const geometry::TriangleMesh& mesh);

struct PvdEntry {
    double time;
    std::string file;
};
void write_pvd(const std::filesystem::path& file, const std::vector<PvdEntry>& entries);

}  // namespace talus::io
