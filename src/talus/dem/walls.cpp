#include "talus/dem/walls.hpp"

#include <algorithm>
#include <cmath>

namespace talus::dem {

void MeshWall::build_grid(Real target_cell_size) {
    const Vec3 lo = mesh.lower(), hi = mesh.upper();
    cell_size = target_cell_size > 0 ? target_cell_size : 1;
    auto count = [&](Real extent) { return std::max(1, static_cast<int>(std::ceil(extent / cell_size))); };
    // Keep the grid to a few cells per triangle even for huge meshes with a tiny target size.
    for (;;) {
        nx = count(hi.x - lo.x);
        ny = count(hi.y - lo.y);
        nz = count(hi.z - lo.z);
        if (static_cast<double>(nx) * ny * nz <= 8.0 * static_cast<double>(mesh.triangles.size()) + 64) break;
        cell_size *= 1.5;
    }
    grid_origin = lo;
    std::vector<int> counts(static_cast<std::size_t>(nx) * ny * nz + 1, 0);
    auto cell_range = [&](const std::array<int, 3>& t, int lo_idx[3], int hi_idx[3]) {
        Vec3 a = mesh.vertices[static_cast<std::size_t>(t[0])], b = mesh.vertices[static_cast<std::size_t>(t[1])],
             c = mesh.vertices[static_cast<std::size_t>(t[2])];
        const Vec3 tlo{std::min({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}), std::min({a.z, b.z, c.z})};
        const Vec3 thi{std::max({a.x, b.x, c.x}), std::max({a.y, b.y, c.y}), std::max({a.z, b.z, c.z})};
        const int n[3] = {nx, ny, nz};
        for (int d = 0; d < 3; ++d) {
            lo_idx[d] = std::clamp(static_cast<int>((tlo[d] - grid_origin[d]) / cell_size), 0, n[d] - 1);
            hi_idx[d] = std::clamp(static_cast<int>((thi[d] - grid_origin[d]) / cell_size), 0, n[d] - 1);
        }
    };
    for (int pass = 0; pass < 2; ++pass) {
        std::vector<int> fill;
        if (pass == 1) {
            cell_start.assign(counts.size(), 0);
            for (std::size_t c = 0; c + 1 < counts.size(); ++c) cell_start[c + 1] = cell_start[c] + counts[c];
            cell_triangles.assign(static_cast<std::size_t>(cell_start.back()), 0);
            fill.assign(cell_start.begin(), cell_start.end() - 1);
        }
        for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
            int l[3], h[3];
            cell_range(mesh.triangles[t], l, h);
            for (int k = l[2]; k <= h[2]; ++k)
                for (int j = l[1]; j <= h[1]; ++j)
                    for (int i = l[0]; i <= h[0]; ++i) {
                        const auto c = static_cast<std::size_t>((k * ny + j) * nx + i);
                        if (pass == 0)
                            ++counts[c];
                        else
                            cell_triangles[static_cast<std::size_t>(fill[c]++)] = static_cast<int>(t);
                    }
        }
    }
}

}  // namespace talus::dem
