#pragma once
// A raster as a terrain surface: a triangle mesh through the cell centres (two triangles per
// cell quad, normals up), used as a wall by the DEM engine and exportable as STL / VTK.
#include "talus/geometry/mesh.hpp"
#include "talus/terrain/raster.hpp"

namespace talus::terrain {

/// Vertices at cell centres (x, y, elevation); quads with a nodata corner are left out.
/// Throws InputError naming `name` when fewer than 2 x 2 valid cells remain.
geometry::TriangleMesh heightfield_mesh(const Raster& dem, const std::string& name);

}  // namespace talus::terrain
