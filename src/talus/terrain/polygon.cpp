#include "talus/terrain/polygon.hpp"

#include <algorithm>
#include <cmath>
#include <cpl_conv.h>
#include <fmt/format.h>
#include <gdal_priv.h>
#include <limits>
#include <ogrsf_frmts.h>

#include "talus/core/error.hpp"

namespace talus::terrain {

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& what) { throw InputError(Diagnostic{file, 0, 0, "", what}); }

void add_ring(Polygon& poly, const OGRLinearRing* ring) {
    if (!ring || ring->getNumPoints() < 3) return;
    std::vector<Polygon::Point> pts;
    for (int i = 0; i < ring->getNumPoints(); ++i) pts.push_back({ring->getX(i), ring->getY(i)});
    if (pts.front().x == pts.back().x && pts.front().y == pts.back().y) pts.pop_back();
    poly.rings.push_back(std::move(pts));
}

void add_polygon(Polygon& poly, const OGRPolygon* p) {
    add_ring(poly, p->getExteriorRing());
    for (int i = 0; i < p->getNumInteriorRings(); ++i) add_ring(poly, p->getInteriorRing(i));
}

}  // namespace

namespace {

bool ring_contains(const std::vector<Polygon::Point>& ring, double x, double y) {
    bool inside = false;
    for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
        const Polygon::Point& a = ring[i];
        const Polygon::Point& b = ring[j];
        if ((a.y > y) != (b.y > y) && x < (b.x - a.x) * (y - a.y) / (b.y - a.y) + a.x) inside = !inside;
    }
    return inside;
}

}  // namespace

bool Polygon::contains(double x, double y) const {
    if (x < xmin || x > xmax || y < ymin || y > ymax) return false;
    bool inside = false;
    for (const auto& ring : rings)
        if (ring_contains(ring, x, y)) inside = !inside;
    return inside;
}

double Polygon::area() const {
    // Under the even-odd rule a ring nested in an odd number of others is a hole.
    double total = 0;
    for (std::size_t i = 0; i < rings.size(); ++i) {
        const auto& ring = rings[i];
        double s = 0;
        for (std::size_t a = 0, b = ring.size() - 1; a < ring.size(); b = a++) s += ring[b].x * ring[a].y - ring[a].x * ring[b].y;
        int depth = 0;
        for (std::size_t j = 0; j < rings.size(); ++j)
            if (j != i && ring_contains(rings[j], ring[0].x, ring[0].y)) ++depth;
        total += (depth % 2 ? -1.0 : 1.0) * std::fabs(0.5 * s);
    }
    return total;
}

namespace {

void set_bounds(Polygon& poly) {
    poly.xmin = poly.ymin = std::numeric_limits<double>::infinity();
    poly.xmax = poly.ymax = -std::numeric_limits<double>::infinity();
    for (const auto& ring : poly.rings)
        for (const auto& p : ring) {
            poly.xmin = std::min(poly.xmin, p.x);
            poly.xmax = std::max(poly.xmax, p.x);
            poly.ymin = std::min(poly.ymin, p.y);
            poly.ymax = std::max(poly.ymax, p.y);
        }
}

/// Each polygon feature of the file's first layer, with its `name_field` (empty when the
/// layer has no such field or the feature leaves it unset), in the layer's order.
std::vector<NamedPolygon> read_features(const std::filesystem::path& file, const std::string& name_field) {
    GDALAllRegister();
    const std::string name = file.string();
    if (!std::filesystem::exists(file)) fail(name, "the polygon file does not exist");
    GDALDataset* ds = static_cast<GDALDataset*>(GDALOpenEx(name.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
    if (!ds)
        fail(name,
             fmt::format("OGR cannot read this file as vector data ({}); expected GeoJSON, a Shapefile or another OGR format", CPLGetLastErrorMsg()));
    struct Closer {
        GDALDataset* d;
        ~Closer() { GDALClose(d); }
    } closer{ds};
    if (ds->GetLayerCount() < 1) fail(name, "has no layer; expected one layer of polygons");
    OGRLayer* layer = ds->GetLayer(0);
    std::string projection;
    if (const OGRSpatialReference* srs = layer->GetSpatialRef()) {
        char* wkt = nullptr;
        srs->exportToWkt(&wkt);
        if (wkt) projection = wkt;
        CPLFree(wkt);
    }
    std::vector<NamedPolygon> out;
    layer->ResetReading();
    while (OGRFeature* feature = layer->GetNextFeature()) {
        NamedPolygon f;
        f.polygon.projection = projection;
        const int field = name_field.empty() ? -1 : feature->GetFieldIndex(name_field.c_str());
        if (field >= 0 && feature->IsFieldSetAndNotNull(field)) f.name = feature->GetFieldAsString(field);
        if (const OGRGeometry* g = feature->GetGeometryRef()) {
            const auto type = wkbFlatten(g->getGeometryType());
            if (type == wkbPolygon)
                add_polygon(f.polygon, g->toPolygon());
            else if (type == wkbMultiPolygon)
                for (const OGRPolygon* p : *g->toMultiPolygon()) add_polygon(f.polygon, p);
        }
        OGRFeature::DestroyFeature(feature);
        if (f.polygon.rings.empty()) continue;
        set_bounds(f.polygon);
        out.push_back(std::move(f));
    }
    if (out.empty()) fail(name, "holds no polygon feature; expected Polygon or MultiPolygon geometries");
    return out;
}

}  // namespace

Polygon read_polygon(const std::filesystem::path& file) {
    Polygon poly;
    for (NamedPolygon& f : read_features(file, "")) {
        poly.projection = f.polygon.projection;
        for (auto& ring : f.polygon.rings) poly.rings.push_back(std::move(ring));
    }
    set_bounds(poly);
    return poly;
}

std::vector<NamedPolygon> read_zones(const std::filesystem::path& file, const std::string& name_field) {
    std::vector<NamedPolygon> zones = read_features(file, name_field);
    for (std::size_t k = 0; k < zones.size(); ++k) {
        if (zones[k].name.empty()) zones[k].name = fmt::format("zone{}", k + 1);
        for (std::size_t j = 0; j < k; ++j)
            if (zones[j].name == zones[k].name)
                fail(file.string(), fmt::format("has two features named \"{}\" (property \"{}\"); expected one name per zone", zones[k].name, name_field));
    }
    return zones;
}

}  // namespace talus::terrain
