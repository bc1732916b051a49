#pragma once
// Map-view polygons (source areas, erodible zones) from any vector file OGR reads (GeoJSON,
// Shapefile, GeoPackage, ...). Every polygon and multipolygon feature of the first layer counts;
// inner rings are holes.
#include <filesystem>
#include <string>
#include <vector>

namespace talus::terrain {

struct Polygon {
    struct Point {
        double x, y;
    };
    std::vector<std::vector<Point>> rings;  // outer and inner rings of all features, closed implicitly
    std::string projection;                 // WKT of the layer, may be empty
    double xmin = 0, ymin = 0, xmax = 0, ymax = 0;

    /// Even-odd rule over all rings: inside an outer ring and not inside a hole.
    bool contains(double x, double y) const;
    /// Area by the shoelace formula (holes subtracted) [m2].
    double area() const;
};

/// All polygon features of the file as one (their rings together). Throws InputError naming
/// the file when it cannot be read or holds no polygon.
Polygon read_polygon(const std::filesystem::path& file);

struct NamedPolygon {
    std::string name;
    Polygon polygon;
};
/// Each polygon feature on its own, named by its `name_field` property ("zone1", "zone2", ...
/// in the layer's order where a feature has none); two features of one name are an error.
std::vector<NamedPolygon> read_zones(const std::filesystem::path& file, const std::string& name_field = "name");

}  // namespace talus::terrain
