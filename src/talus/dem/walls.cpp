#include "talus/dem/walls.hpp"

#include <algorithm>
#include <cmath>

namespace talus::dem {

void MeshWall::build_grid(Real target_cell_size) {
    // A few cells per triangle at most, even for huge meshes with a tiny target size.
    cells.set_grid(geometry::CellGrid(mesh.lower(), mesh.upper(), target_cell_size, 8.0 * static_cast<double>(mesh.triangles.size()) + 64, 1.5));
    cells.file_boxes(mesh.triangles.size(), [&](std::size_t t) {
        const auto& tri = mesh.triangles[t];
        const Vec3 a = mesh.vertices[static_cast<std::size_t>(tri[0])], b = mesh.vertices[static_cast<std::size_t>(tri[1])],
                   c = mesh.vertices[static_cast<std::size_t>(tri[2])];
        return std::pair{Vec3{std::min({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}), std::min({a.z, b.z, c.z})},
                         Vec3{std::max({a.x, b.x, c.x}), std::max({a.y, b.y, c.y}), std::max({a.z, b.z, c.z})}};
    });
    has_cells = true;
}

}  // namespace talus::dem
