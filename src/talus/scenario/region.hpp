#pragma once
// The volume of a body, loaded from its RegionSpec: a box, a sphere, the volume between two
// elevation rasters (the pre-event surface and the sliding surface) or a map-view polygon
// extruded between a z range or between surfaces. In 2D (disks in the x-z plane) rasters are
// read along the profile y = 0 and volumes are areas times the unit thickness.
#include <functional>
#include <optional>
#include <string>

#include "talus/scenario/scenario.hpp"
#include "talus/terrain/polygon.hpp"
#include "talus/terrain/raster.hpp"

namespace talus::scenario {

class Region {
public:
    /// Says where an error about one of the region's keys ("top", "polygon") was given.
    using Locator = std::function<Diagnostic(const std::string& key, std::string message)>;
    /// Loads the rasters and polygon the spec names; throws InputError located by `locate` for
    /// mismatched grids, nodata inside the area used, an empty body.
    Region(const RegionSpec& spec, int dimension, const Locator& locate);

    const std::string& kind() const { return m_spec.kind; }
    int dimension() const { return m_dim; }
    Vec3 lower() const { return m_lower; }
    Vec3 upper() const { return m_upper; }

    /// Whether a point (a particle's centre) lies inside.
    bool contains(const Vec3& p) const;
    /// Whether a particle of radius r lies wholly inside (for fills). Against the floor and
    /// the top the clearance r is measured normal to the surface, so that spheres on a slope
    /// do not cut into it.
    bool holds(const Vec3& p, Real r) const;
    /// A place near p where `holds` is true: clamped into the box, the sphere or the map
    /// extent and then moved in z for surface regions; nullopt when there is none nearby
    /// (outside a polygon, or the body is thinner than 2 r there).
    std::optional<Vec3> project(const Vec3& p, Real r) const;
    /// [m3] in 3D; [m2 x 1 m] in 2D. Exact for boxes, spheres and z-range polygons; the midpoint
    /// rule on the rasters' cell quads otherwise (exact for the bilinear surfaces talus uses).
    Real volume() const;
    /// The body's footprint in map view [m2]; in 2D its length along x [m].
    Real map_area() const;

    /// The floor and top elevations at (x, y) (NaN outside the map-view domain). The floor of a
    /// between-surfaces region is the lower of the two surfaces, so thickness is never negative.
    Real floor_at(Real x, Real y) const;
    Real top_at(Real x, Real y) const;
    /// The floor over the bottom raster's whole grid (the lower of the two surfaces per cell),
    /// for the deposit fill's floor wall; nullopt when the floor is flat (box, sphere, zmin).
    std::optional<terrain::Raster> floor_surface() const;

private:
    bool surfaces() const { return m_spec.kind == "between_surfaces" || m_spec.kind == "polygon"; }
    bool in_map(Real x, Real y) const;
    bool map_holds(Real x, Real y, Real r) const;                       // the disk of radius r around (x, y) is in the map
    Real slope_factor(const terrain::Raster* r, Real x, Real y) const;  // 1 / cos(slope)

    RegionSpec m_spec;
    int m_dim = 3;
    std::optional<terrain::Raster> m_top, m_bottom;
    std::optional<terrain::Polygon> m_polygon;
    Vec3 m_lower, m_upper;          // the body's bounding box
    Vec3 m_map_lower, m_map_upper;  // surface regions: the map extent the rasters and polygon share
    Real m_map_area = 0;            // surface regions: where the top is above the floor
};

}  // namespace talus::scenario
