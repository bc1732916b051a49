#pragma once
// Triangle meshes (walls, terrain): welded vertices, edges shared between faces, STL I/O.
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "talus/core/vec3.hpp"

namespace talus::geometry {

/// The layout of a heightfield mesh: vertices on a regular cols x rows grid (row 0 north),
/// each grid quad split into two consecutive triangles, so that a point's quad is found by
/// arithmetic instead of a search.
struct GridLayout {
    Real x0 = 0, y0 = 0;              // the first vertex (north-west corner of the vertex grid)
    Real dx = 1, dy = -1;             // vertex spacing; dy < 0 (rows run south)
    int cols = 0, rows = 0;           // vertices per row and per column
    std::vector<int> first_triangle;  // per quad (cols-1) x (rows-1), row-major; -1 = no quad (nodata)
};

struct TriangleMesh {
    std::vector<Vec3> vertices;
    std::vector<std::array<int, 3>> triangles;       // vertex indices
    std::vector<std::array<int, 3>> triangle_edges;  // edge indices: (a,b), (b,c), (c,a)
    int edge_count = 0;
    std::optional<GridLayout> grid;  // set for heightfields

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
