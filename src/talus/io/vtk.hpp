#pragma once
// VTK XML PolyData (.vtp) frames and the .pvd series ParaView opens.
#include <filesystem>
#include <string>
#include <vector>

#include "talus/dem/solver.hpp"

namespace talus::io {

/// Writes particles as points with point data: id, radius, velocity, displacement, group and
/// any of the extra fields (see scenario::known_frame_fields()). Binary (base64) arrays.
void write_particles_vtp(const std::filesystem::path& file, const dem::Solver& solver, const std::vector<std::string>& fields);

/// Writes the walls once: planes as quads spanning `extent` around their point, meshes as
/// triangles. Heightfield meshes (the terrain) are left to write_mesh_vtp.
void write_walls_vtp(const std::filesystem::path& file, const dem::Solver& solver, double extent);

/// Writes the bonds as lines between their particles' centres, with cell data `state`
/// (0 intact, 1 broken in tension, 2 in shear), `normal_force` (> 0 tension), `shear_force`
/// and `broken_at` [s] (-1 while intact): cracks show as the broken lines.
void write_bonds_vtp(const std::filesystem::path& file, const dem::Solver& solver);

/// Writes the anchors as lines from their head particle to their ground point, with cell data
/// `state` (0 intact, 1 broken) and `tension` [N].
void write_anchors_vtp(const std::filesystem::path& file, const dem::Solver& solver);

/// Writes one triangle mesh (e.g. the terrain) with its vertices' elevation as point data.
void write_mesh_vtp(const std::filesystem::path& file, const geometry::TriangleMesh& mesh);

struct PvdEntry {
    double time;
    std::string file;
};
void write_pvd(const std::filesystem::path& file, const std::vector<PvdEntry>& entries);

}  // namespace talus::io
