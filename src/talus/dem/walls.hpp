#pragma once
// Walls: infinite planes and triangle meshes. Walls have infinite mass, their own contact
// class (material and group) and accumulate the force they receive.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "talus/core/hd.hpp"
#include "talus/geometry/cell_list.hpp"
#include "talus/geometry/mesh.hpp"

namespace talus::dem {

struct PlaneWall {
    std::string name;
    Vec3 point;
    Vec3 normal;  // unit, pointing to the side where particles live
    int contact_class = 0;
    int group = 0;
    Real until = std::numeric_limits<Real>::infinity();  // removed at this simulated time [s]
    bool active = true;
};

/// A mesh wall's broad phase as kernels read it (plain pointers): the triangles that may touch
/// a box, a heightfield's by arithmetic on its grid layout, other meshes' from a uniform grid of
/// their bounding boxes.
struct MeshSearch {
    const Vec3* vertices;
    const std::array<int, 3>* triangles;
    const int* first_triangle;  // a heightfield's, per quad (GridLayout); null for other meshes
    Real x0, y0, dx, dy;
    int cols, rows;
    geometry::CellView cells;  // the other meshes' triangles by the cells their boxes meet

    /// Calls f(t) for the triangles that may touch the box [lo, hi] (a heightfield's quads under
    /// it whose z range meets it; the grid cells' triangles otherwise, possibly repeated).
    template <class F>
    TALUS_HD void for_each_candidate(const Vec3& lo, const Vec3& hi, F&& f) const {
        if (!first_triangle) {
            cells.for_each_in_cells(cells.grid.coordinates(lo), cells.grid.coordinates(hi), f);
            return;
        }
        const int qx = cols - 1, qy = rows - 1;
        // Quad index of a coordinate, clamped before the cast so that far-away points are safe.
        auto quad = [](Real u, int n) { return static_cast<int>(std::clamp<Real>(std::floor(u), -1, n)); };
        const int i0 = std::max(0, quad((lo.x - x0) / dx, qx)), i1 = std::min(qx - 1, quad((hi.x - x0) / dx, qx));
        const int j0 = std::max(0, quad((hi.y - y0) / dy, qy)), j1 = std::min(qy - 1, quad((lo.y - y0) / dy, qy));  // dy < 0
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i) {
                const int t = first_triangle[static_cast<std::size_t>(j) * static_cast<std::size_t>(qx) + static_cast<std::size_t>(i)];
                if (t < 0) continue;
                // The quad's four corners are the two triangles' vertices: skip it when its z range misses the box.
                const std::array<int, 3>& a = triangles[t];
                const std::array<int, 3>& b = triangles[t + 1];
                const Real z[4] = {vertices[a[0]].z, vertices[a[1]].z, vertices[a[2]].z, vertices[b[2]].z};
                Real zlo = z[0], zhi = z[0];
                for (int v = 1; v < 4; ++v) {
                    zlo = std::min(zlo, z[v]);
                    zhi = std::max(zhi, z[v]);
                }
                if (zlo > hi.z || zhi < lo.z) continue;
                f(t);
                f(t + 1);
            }
    }
};

struct MeshWall {
    std::string name;
    geometry::TriangleMesh mesh;
    int contact_class = 0;
    int group = 0;
    Real until = std::numeric_limits<Real>::infinity();
    bool active = true;

    // Broad phase, so that a query costs the triangles near a particle, not the size of the
    // mesh (MeshSearch): heightfields by their grid layout, other meshes by this grid.
    geometry::CellList cells;  // triangles by the cells their bounding boxes meet
    bool has_cells = false;

    void build_grid(Real target_cell_size);
    MeshSearch search() const {
        const geometry::GridLayout* g = mesh.grid ? &*mesh.grid : nullptr;
        return {mesh.vertices.data(),
                mesh.triangles.data(),
                g ? g->first_triangle.data() : nullptr,
                g ? g->x0 : 0,
                g ? g->y0 : 0,
                g ? g->dx : 1,
                g ? g->dy : -1,
                g ? g->cols : 0,
                g ? g->rows : 0,
                cells.view()};
    }
    /// The triangles that may touch the box [lo, hi], as MeshSearch's.
    template <class F>
    void for_each_candidate(const Vec3& lo, const Vec3& hi, F&& f) const {
        search().for_each_candidate(lo, hi, f);
    }
};

/// Force and moment (about the origin) that particles exert on a wall, accumulated each step.
struct WallLoad {
    Vec3 force;
    Vec3 moment;
};

}  // namespace talus::dem
