#pragma once
// Walls: infinite planes and triangle meshes. Walls have infinite mass, their own contact
// class (material and group) and accumulate the force they receive.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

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

struct MeshWall {
    std::string name;
    geometry::TriangleMesh mesh;
    int contact_class = 0;
    int group = 0;
    Real until = std::numeric_limits<Real>::infinity();
    bool active = true;

    // Broad phase, so that a query costs the triangles near a particle, not the size of the
    // mesh: heightfields find their quads by arithmetic on the grid layout; other meshes use
    // a uniform grid of triangle bounding boxes.
    geometry::CellList cells;  // triangles by the cells their bounding boxes meet
    bool has_cells = false;

    void build_grid(Real target_cell_size);
    /// Calls f(t) for the triangles that may touch the box [lo, hi] (a heightfield's quads under
    /// it whose z range meets it; the grid cells' triangles otherwise, possibly repeated).
    template <class F>
    void for_each_candidate(const Vec3& lo, const Vec3& hi, F&& f) const;
};

/// Force and moment (about the origin) that particles exert on a wall, accumulated each step.
struct WallLoad {
    Vec3 force;
    Vec3 moment;
};

template <class F>
void MeshWall::for_each_candidate(const Vec3& lo, const Vec3& hi, F&& f) const {
    if (mesh.grid) {
        const geometry::GridLayout& g = *mesh.grid;
        const int qx = g.cols - 1, qy = g.rows - 1;
        // Quad index of a coordinate, clamped before the cast so that far-away points are safe.
        auto quad = [](Real u, int n) { return static_cast<int>(std::clamp<Real>(std::floor(u), -1, n)); };
        const int i0 = std::max(0, quad((lo.x - g.x0) / g.dx, qx)), i1 = std::min(qx - 1, quad((hi.x - g.x0) / g.dx, qx));
        const int j0 = std::max(0, quad((hi.y - g.y0) / g.dy, qy)), j1 = std::min(qy - 1, quad((lo.y - g.y0) / g.dy, qy));  // dy < 0
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i) {
                const int t = g.first_triangle[static_cast<std::size_t>(j) * static_cast<std::size_t>(qx) + static_cast<std::size_t>(i)];
                if (t < 0) continue;
                // The quad's four corners are the two triangles' vertices: skip it when its z range misses the box.
                const auto& a = mesh.triangles[static_cast<std::size_t>(t)];
                const auto& b = mesh.triangles[static_cast<std::size_t>(t) + 1];
                Real zlo = mesh.vertices[static_cast<std::size_t>(a[0])].z, zhi = zlo;
                for (int v : {a[1], a[2], b[2]}) {
                    const Real z = mesh.vertices[static_cast<std::size_t>(v)].z;
                    zlo = std::min(zlo, z);
                    zhi = std::max(zhi, z);
                }
                if (zlo > hi.z || zhi < lo.z) continue;
                f(t);
                f(t + 1);
            }
        return;
    }
    cells.for_each_in_box(lo, hi, f);
}

}  // namespace talus::dem
