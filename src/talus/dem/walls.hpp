#pragma once
// Walls: infinite planes and triangle meshes. Walls have infinite mass, their own contact
// class (material and group) and accumulate the force they receive.
#include <limits>
#include <string>
#include <vector>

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

    // Broad phase: a uniform grid of triangle bounding boxes, so that a query costs the
    // triangles under a particle, not the size of the mesh.
    Vec3 grid_origin;
    Real cell_size = 1;
    int nx = 1, ny = 1, nz = 1;
    std::vector<int> cell_start;  // CSR over cells
    std::vector<int> cell_triangles;

    void build_grid(Real target_cell_size);
    /// Appends the indices of triangles whose boxes overlap [lo, hi] (may repeat none).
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
    auto clampi = [](int v, int n) { return v < 0 ? 0 : (v >= n ? n - 1 : v); };
    const int i0 = clampi(static_cast<int>((lo.x - grid_origin.x) / cell_size), nx);
    const int i1 = clampi(static_cast<int>((hi.x - grid_origin.x) / cell_size), nx);
    const int j0 = clampi(static_cast<int>((lo.y - grid_origin.y) / cell_size), ny);
    const int j1 = clampi(static_cast<int>((hi.y - grid_origin.y) / cell_size), ny);
    const int k0 = clampi(static_cast<int>((lo.z - grid_origin.z) / cell_size), nz);
    const int k1 = clampi(static_cast<int>((hi.z - grid_origin.z) / cell_size), nz);
    for (int k = k0; k <= k1; ++k)
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i) {
                const int c = (k * ny + j) * nx + i;
                for (int t = cell_start[static_cast<std::size_t>(c)]; t < cell_start[static_cast<std::size_t>(c) + 1]; ++t)
                    f(cell_triangles[static_cast<std::size_t>(t)]);
            }
}

}  // namespace talus::dem
