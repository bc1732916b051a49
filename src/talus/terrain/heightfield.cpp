#include "talus/terrain/heightfield.hpp"

#include "talus/core/error.hpp"

namespace talus::terrain {

geometry::TriangleMesh heightfield_mesh(const Raster& dem, const std::string& name) {
    geometry::TriangleMesh mesh;
    std::vector<int> index(dem.values.size(), -1);
    for (int row = 0; row < dem.rows; ++row)
        for (int col = 0; col < dem.cols; ++col) {
            const double z = dem.at(col, row);
            if (dem.is_nodata(z)) continue;
            index[static_cast<std::size_t>(row) * static_cast<std::size_t>(dem.cols) + static_cast<std::size_t>(col)] =
                static_cast<int>(mesh.vertices.size());
            mesh.vertices.push_back({dem.x_center(col), dem.y_center(row), z});
        }
    geometry::GridLayout layout;
    layout.x0 = dem.x_center(0);
    layout.y0 = dem.y_center(0);
    layout.dx = dem.dx;
    layout.dy = dem.dy;
    layout.cols = dem.cols;
    layout.rows = dem.rows;
    layout.first_triangle.assign(static_cast<std::size_t>(std::max(0, dem.cols - 1)) * static_cast<std::size_t>(std::max(0, dem.rows - 1)), -1);
    auto id = [&](int col, int row) {
        return index[static_cast<std::size_t>(row) * static_cast<std::size_t>(dem.cols) + static_cast<std::size_t>(col)];
    };
    for (int row = 0; row + 1 < dem.rows; ++row)
        for (int col = 0; col + 1 < dem.cols; ++col) {
            // Rows run north to south (y decreases), so (col, row+1) is south of (col, row).
            const int nw = id(col, row), ne = id(col + 1, row), sw = id(col, row + 1), se = id(col + 1, row + 1);
            if (nw < 0 || ne < 0 || sw < 0 || se < 0) continue;
            layout.first_triangle[static_cast<std::size_t>(row) * static_cast<std::size_t>(dem.cols - 1) + static_cast<std::size_t>(col)] =
                static_cast<int>(mesh.triangles.size());
            mesh.triangles.push_back({sw, se, ne});  // counter-clockwise seen from above: normal up
            mesh.triangles.push_back({sw, ne, nw});
        }
    if (mesh.triangles.empty()) throw InputError(Diagnostic{name, 0, 0, "", "has no 2 x 2 block of valid cells; expected an elevation raster"});
    mesh.build_edges();
    mesh.grid = std::move(layout);
    return mesh;
}

}  // namespace talus::terrain
