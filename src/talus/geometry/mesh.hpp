#pragma once
// Triangle meshes (walls, terrain): welded vertices, edges shared between faces, STL I/O.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "talus/core/vec3.hpp"

namespace talus::geometry {

struct TriangleMesh {
    std::vector<Vec3> vertices;
    std::vector<std::array<int, 3>> triangles;      // vertex indices
    std::vector<std::array<int, 3>> triangle_edges;  // edge indices: (a,b), (b,c), (c,a)
    int edge_count = 0;

    /// Builds triangle_edges from triangles (edges shared by faces get one index).
    void build_edges();
    Vec3 lower() const;
    Vec3 upper() const;
};

/// Reads an ASCII or binary STL file; vertices closer than `weld_tolerance` are merged so that
/// neighbouring faces share edges. Throws InputError naming the file on bad content.
TriangleMesh read_stl(const std::filesystem::path& file, Real weld_tolerance = 1e-9);

/// Writes a binary STL.
void write_stl(const std::filesystem::path& file, const TriangleMesh& mesh);

}  // namespace talus::geometry
