#include "talus/scenario/region.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>
#include <ogr_spatialref.h>

#include "talus/core/error.hpp"
#include "talus/geometry/solid.hpp"

namespace talus::scenario {

namespace {
constexpr Real nan = std::numeric_limits<Real>::quiet_NaN();
}

Region::Region(const RegionSpec& spec, int dimension, const Locator& locate) : m_spec(spec), m_dim(dimension) {
    auto fail = [&](const std::string& key, const std::string& what) { throw InputError(locate(key, what)); };
    if (spec.kind == "box") {
        m_lower = spec.min;
        m_upper = spec.max;
    } else if (spec.kind == "sphere") {
        m_lower = spec.center - Vec3{spec.radius, spec.radius, spec.radius};
        m_upper = spec.center + Vec3{spec.radius, spec.radius, spec.radius};
    } else {
        if (!spec.top.empty()) m_top = terrain::read_raster(spec.top);
        if (!spec.bottom.empty()) m_bottom = terrain::read_raster(spec.bottom);
        if (m_top && m_bottom) terrain::require_same_grid(*m_top, spec.top.string(), *m_bottom, spec.bottom.string());
        if (!spec.polygon.empty()) {
            m_polygon = terrain::read_polygon(spec.polygon);
            const terrain::Raster* grid = m_top ? &*m_top : (m_bottom ? &*m_bottom : nullptr);
            if (grid && !grid->projection.empty() && !m_polygon->projection.empty()) {
                OGRSpatialReference a, b;
                a.importFromWkt(grid->projection.c_str());
                b.importFromWkt(m_polygon->projection.c_str());
                if (!a.IsSame(&b))
                    fail(
                        "polygon",
                        fmt::format("\"{}\" is in another coordinate system than the rasters; expected both in {}; reproject it, e.g. ogr2ogr -t_srs",
                                    spec.polygon.string(), a.GetName() ? a.GetName() : "the rasters' system"));
            }
        }
        // Map-view extent: the rasters' cell centres, cut to the polygon.
        Real xlo = -std::numeric_limits<Real>::infinity(), xhi = -xlo, ylo = xlo, yhi = xhi;
        for (const auto* r : {m_top ? &*m_top : nullptr, m_bottom ? &*m_bottom : nullptr}) {
            if (!r) continue;
            xlo = std::max(xlo, r->x_center(0));
            xhi = std::min(xhi, r->x_center(r->cols - 1));
            ylo = std::max(ylo, r->y_center(r->rows - 1));
            yhi = std::min(yhi, r->y_center(0));
        }
        if (m_polygon) {
            xlo = std::max(xlo, m_polygon->xmin);
            xhi = std::min(xhi, m_polygon->xmax);
            ylo = std::max(ylo, m_polygon->ymin);
            yhi = std::min(yhi, m_polygon->ymax);
        }
        if (!(xlo < xhi) || !(ylo < yhi) || (m_dim == 2 && !(ylo <= 0 && 0 <= yhi)))
            fail(m_polygon ? "polygon" : "top", m_dim == 2
                                                    ? "the rasters and polygon do not cross the profile y = 0; expected a 2D region on the line y = 0"
                                                    : "the polygon does not overlap the rasters; expected them to share an area");
        // Nodata inside the area used is an error: the body's surfaces must be known everywhere.
        for (const auto* r : {m_top ? &*m_top : nullptr, m_bottom ? &*m_bottom : nullptr}) {
            if (!r) continue;
            const std::string& name = r == (m_top ? &*m_top : nullptr) ? spec.top.string() : spec.bottom.string();
            for (int row = 0; row < r->rows; ++row)
                for (int col = 0; col < r->cols; ++col) {
                    const double x = r->x_center(col), y = r->y_center(row);
                    if (!r->is_nodata(r->at(col, row))) continue;
                    if (m_polygon && !m_polygon->contains(x, y)) continue;
                    if (m_dim == 2 && std::fabs(y) > std::fabs(r->dy)) continue;
                    throw InputError(
                        Diagnostic{name, 0, 0, "",
                                   fmt::format("has nodata at cell (col {}, row {}), x = {:.2f}, y = {:.2f}, inside the body's area; "
                                               "expected values everywhere the body lies (restrict it with region.polygon, or fill the gap)",
                                               col, row, x, y)});
                }
        }
        if (m_dim == 2) ylo = yhi = 0;
        // Map extent first (floor_at and top_at look it up), then the body's box below.
        m_lower = {xlo, ylo, std::numeric_limits<Real>::infinity()};
        m_upper = {xhi, yhi, -std::numeric_limits<Real>::infinity()};
        m_map_lower = m_lower;
        m_map_upper = m_upper;
        // The body's box: where the top stands above the floor (on the grid, or the z range),
        // grown by one sampling step so that the edges' cells are inside.
        const terrain::Raster* grid = m_top ? &*m_top : (m_bottom ? &*m_bottom : nullptr);
        const int n = 256;
        const Real sx = grid ? grid->dx / 2 : (xhi - xlo) / n, sy = m_dim == 2 ? 1 : (grid ? std::fabs(grid->dy) / 2 : (yhi - ylo) / n);
        Vec3 lo{std::numeric_limits<Real>::infinity(), std::numeric_limits<Real>::infinity(), std::numeric_limits<Real>::infinity()};
        Vec3 hi = -1 * lo;
        const int nx = static_cast<int>(std::ceil((xhi - xlo) / sx)), ny = m_dim == 2 ? 0 : static_cast<int>(std::ceil((yhi - ylo) / sy));
        long covered = 0;
        for (int j = 0; j <= ny; ++j)
            for (int i = 0; i <= nx; ++i) {
                const Real x = std::min(xhi, xlo + i * sx), y = m_dim == 2 ? 0 : std::min(yhi, ylo + j * sy);
                const Real f = floor_at(x, y), t = top_at(x, y);
                if (!(t > f)) continue;  // also skips NaN
                ++covered;
                lo = {std::min(lo.x, x), std::min(lo.y, y), std::min(lo.z, f)};
                hi = {std::max(hi.x, x), std::max(hi.y, y), std::max(hi.z, t)};
            }
        m_map_area = static_cast<Real>(covered) * sx * (m_dim == 2 ? 1 : sy);
        if (lo.x <= hi.x) {
            m_lower = {std::max(xlo, lo.x - sx), m_dim == 2 ? 0 : std::max(ylo, lo.y - sy), lo.z};
            m_upper = {std::min(xhi, hi.x + sx), m_dim == 2 ? 0 : std::min(yhi, hi.y + sy), hi.z};
        }
        if (!(m_lower.z < m_upper.z) || volume() <= 0)
            fail("top", "the body has no volume: the top surface is nowhere above the floor; expected top above bottom somewhere");
    }
}

bool Region::in_map(Real x, Real y) const {
    if (m_dim == 2) y = 0;
    if (m_polygon && !m_polygon->contains(x, y)) return false;
    return x >= m_map_lower.x && x <= m_map_upper.x && (m_dim == 2 || (y >= m_map_lower.y && y <= m_map_upper.y));
}

bool Region::map_holds(Real x, Real y, Real r) const {
    if (!in_map(x, y) || x - r < m_map_lower.x || x + r > m_map_upper.x) return false;
    if (m_dim == 2) return true;
    if (y - r < m_map_lower.y || y + r > m_map_upper.y) return false;
    if (!m_polygon) return true;
    for (int k = 0; k < 8; ++k) {  // the disk's rim, at 45 deg steps
        const Real a = k * std::numbers::pi / 4;
        if (!m_polygon->contains(x + r * std::cos(a), y + r * std::sin(a))) return false;
    }
    return true;
}

Real Region::top_at(Real x, Real y) const {
    if (m_dim == 2) y = 0;
    if (!in_map(x, y)) return nan;
    return m_top ? m_top->sample(x, y) : m_spec.zmax.value_or(nan);
}

Real Region::floor_at(Real x, Real y) const {
    if (m_dim == 2) y = 0;
    if (!in_map(x, y)) return nan;
    const Real f = m_bottom ? m_bottom->sample(x, y) : m_spec.zmin.value_or(nan);
    return m_top ? std::min(f, m_top->sample(x, y)) : f;
}

std::optional<terrain::Raster> Region::floor_surface() const {
    if (!m_bottom) return std::nullopt;
    terrain::Raster f = *m_bottom;
    if (m_top)
        for (std::size_t k = 0; k < f.values.size(); ++k) f.values[k] = std::min(f.values[k], m_top->values[k]);
    return f;
}

Real Region::slope_factor(const terrain::Raster* r, Real x, Real y) const {
    if (!r) return 1;
    const Real hx = r->dx / 2, hy = std::fabs(r->dy) / 2;
    const Real gx = (r->sample(x + hx, y) - r->sample(x - hx, y)) / (2 * hx);
    const Real gy = m_dim == 2 ? 0 : (r->sample(x, y + hy) - r->sample(x, y - hy)) / (2 * hy);
    const Real s = std::sqrt(1 + gx * gx + gy * gy);
    return std::isnan(s) ? 1 : s;
}

bool Region::contains(const Vec3& p) const {
    if (m_spec.kind == "box") {
        return p.x >= m_lower.x && p.x <= m_upper.x && p.z >= m_lower.z && p.z <= m_upper.z && (m_dim == 2 || (p.y >= m_lower.y && p.y <= m_upper.y));
    }
    if (m_spec.kind == "sphere") {
        Vec3 d = p - m_spec.center;
        if (m_dim == 2) d.y = 0;
        return norm(d) <= m_spec.radius;
    }
    const Real f = floor_at(p.x, p.y), t = top_at(p.x, p.y);
    return p.z >= f && p.z <= t;  // false for NaN
}

bool Region::holds(const Vec3& p, Real r) const {
    const Real eps = 1e-9 * std::max<Real>(1, norm(m_upper - m_lower));
    if (m_spec.kind == "box") {
        return p.x - r >= m_lower.x - eps && p.x + r <= m_upper.x + eps && p.z - r >= m_lower.z - eps && p.z + r <= m_upper.z + eps &&
               (m_dim == 2 || (p.y - r >= m_lower.y - eps && p.y + r <= m_upper.y + eps));
    }
    if (m_spec.kind == "sphere") {
        Vec3 d = p - m_spec.center;
        if (m_dim == 2) d.y = 0;
        return norm(d) + r <= m_spec.radius * (1 + 1e-12);
    }
    if (!map_holds(p.x, p.y, r)) return false;
    const Real f = floor_at(p.x, p.y), t = top_at(p.x, p.y);
    if (std::isnan(f) || std::isnan(t)) return false;
    return p.z - r * slope_factor(m_bottom ? &*m_bottom : nullptr, p.x, p.y) >= f - eps &&
           p.z + r * slope_factor(m_top ? &*m_top : nullptr, p.x, p.y) <= t + eps;
}

std::optional<Vec3> Region::project(const Vec3& p, Real r) const {
    Vec3 q = p;
    if (m_dim == 2) q.y = 0;
    if (m_spec.kind == "box") {
        for (int a = 0; a < 3; ++a) {
            if (m_dim == 2 && a == 1) continue;
            const Real lo = m_lower[a] + r, hi = m_upper[a] - r;
            if (lo > hi) return std::nullopt;
            q[a] = std::clamp(q[a], lo, hi);
        }
        return q;
    }
    if (m_spec.kind == "sphere") {
        Vec3 d = q - m_spec.center;
        if (m_dim == 2) d.y = 0;
        const Real reach = m_spec.radius - r, len = norm(d);
        if (reach < 0) return std::nullopt;
        if (len > reach) q = m_spec.center + (reach / len) * d;
        if (m_dim == 2) q.y = 0;
        return q;
    }
    q.x = std::clamp(q.x, m_lower.x + r, std::max(m_lower.x + r, m_upper.x - r));
    if (m_dim == 3) q.y = std::clamp(q.y, m_lower.y + r, std::max(m_lower.y + r, m_upper.y - r));
    if (!map_holds(q.x, q.y, r)) return std::nullopt;
    const Real f = floor_at(q.x, q.y), t = top_at(q.x, q.y);
    if (std::isnan(f) || std::isnan(t)) return std::nullopt;
    const Real lo = f + r * slope_factor(m_bottom ? &*m_bottom : nullptr, q.x, q.y);
    const Real hi = t - r * slope_factor(m_top ? &*m_top : nullptr, q.x, q.y);
    if (lo > hi) return std::nullopt;
    q.z = std::clamp(q.z, lo, hi);
    return q;
}

Real Region::map_area() const {
    if (m_spec.kind == "box") return m_dim == 2 ? m_upper.x - m_lower.x : (m_upper.x - m_lower.x) * (m_upper.y - m_lower.y);
    if (m_spec.kind == "sphere") return m_dim == 2 ? 2 * m_spec.radius : std::numbers::pi * m_spec.radius * m_spec.radius;
    return m_map_area;
}

Real Region::volume() const {
    if (m_spec.kind == "box") {
        const Vec3 e = m_upper - m_lower;
        return m_dim == 2 ? e.x * e.z : e.x * e.y * e.z;
    }
    if (m_spec.kind == "sphere") { return geometry::ball_volume(m_spec.radius, m_dim); }
    if (!m_top && !m_bottom && m_dim == 3) return m_polygon->area() * (*m_spec.zmax - *m_spec.zmin);
    // Midpoint rule over the grid's cell quads (between centres), subdivided where a polygon
    // cuts them so its boundary is followed to a quarter cell.
    const terrain::Raster* grid = m_top ? &*m_top : (m_bottom ? &*m_bottom : nullptr);
    const int sub = m_polygon ? 4 : 1;
    auto thickness = [&](Real x, Real y) {
        const Real h = top_at(x, y) - floor_at(x, y);
        return std::isnan(h) ? 0 : std::max<Real>(0, h);
    };
    // On the map's extent (aligned with the grid's cell quads), not the body's box.
    const Vec3 lo = m_map_lower, hi = m_map_upper;
    auto steps = [](Real extent, Real cell) { return std::max(1, static_cast<int>(std::lround(extent / cell))); };
    const int nx = steps(hi.x - lo.x, grid ? grid->dx / sub : (hi.x - lo.x) / 1024);
    const Real hx = (hi.x - lo.x) / nx;
    Real total = 0;
    if (m_dim == 2) {
        for (int i = 0; i < nx; ++i) total += thickness(lo.x + (i + 0.5) * hx, 0) * hx;
        return total;
    }
    const int ny = steps(hi.y - lo.y, grid ? std::fabs(grid->dy) / sub : (hi.y - lo.y) / 1024);
    const Real hy = (hi.y - lo.y) / ny;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) total += thickness(lo.x + (i + 0.5) * hx, lo.y + (j + 0.5) * hy) * hx * hy;
    return total;
}

}  // namespace talus::scenario
