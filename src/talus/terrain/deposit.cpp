#include "talus/terrain/deposit.hpp"

#include "talus/geometry/solid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace talus::terrain {

DepositMaps deposit_maps(const Raster& terrain, const std::vector<Vec3>& positions, const std::vector<Real>& radii, double porosity, int dimension,
                         const std::vector<Real>& bulk) {
    DepositMaps maps;
    Raster top = terrain;  // highest particle top per cell; starts below everything
    std::fill(top.values.begin(), top.values.end(), -std::numeric_limits<double>::infinity());
    maps.volume = terrain;
    std::fill(maps.volume.values.begin(), maps.volume.values.end(), 0.0);
    const double cell_area = dimension == 2 ? terrain.dx * 1.0 : terrain.dx * std::fabs(terrain.dy);
    const double ady = std::fabs(terrain.dy);
    const int row0 = static_cast<int>(std::floor((terrain.y0 - 0.0) / ady));  // the row through y = 0 (2D)
    struct Hit {
        int col, row;
        double chord;
    };
    std::vector<Hit> hits;
    for (std::size_t p = 0; p < positions.size(); ++p) {
        const Vec3& x = positions[p];
        const double r = radii[p];
        const double solid = geometry::ball_volume(r, dimension);
        hits.clear();
        const int c0 = std::max(0, static_cast<int>(std::floor((x.x - r - terrain.x0) / terrain.dx)));
        const int c1 = std::min(terrain.cols - 1, static_cast<int>(std::floor((x.x + r - terrain.x0) / terrain.dx)));
        int r0 = std::max(0, static_cast<int>(std::floor((terrain.y0 - (x.y + r)) / ady)));
        int r1 = std::min(terrain.rows - 1, static_cast<int>(std::floor((terrain.y0 - (x.y - r)) / ady)));
        if (dimension == 2) r0 = r1 = row0;
        if (r0 < 0 || r0 >= terrain.rows) continue;
        double chord_sum = 0;
        for (int row = r0; row <= r1; ++row)
            for (int col = c0; col <= c1; ++col) {
                const double dxc = terrain.x_center(col) - x.x, dyc = dimension == 2 ? 0 : terrain.y_center(row) - x.y;
                const double d2 = dxc * dxc + dyc * dyc;
                if (d2 > r * r) continue;
                const double half = std::sqrt(r * r - d2);
                hits.push_back({col, row, 2 * half});
                chord_sum += 2 * half;
                double& t = top.at(col, row);
                t = std::max(t, x.z + half);
            }
        if (hits.empty()) {  // smaller than a cell: all of it in the cell under the centre
            const int col = static_cast<int>(std::floor((x.x - terrain.x0) / terrain.dx));
            const int row = dimension == 2 ? row0 : static_cast<int>(std::floor((terrain.y0 - x.y) / ady));
            if (col < 0 || col >= terrain.cols || row < 0 || row >= terrain.rows) continue;
            hits.push_back({col, row, 1});
            chord_sum = 1;
            double& t = top.at(col, row);
            t = std::max(t, x.z + r);
        }
        for (const Hit& h : hits)
            maps.volume.at(h.col, h.row) += bulk.empty() ? solid * (h.chord / chord_sum) / (1 - porosity) / cell_area : bulk[p] * (h.chord / chord_sum) / cell_area;
    }
    maps.surface = terrain;
    for (std::size_t k = 0; k < top.values.size(); ++k) {
        const double z = terrain.values[k];
        if (terrain.is_nodata(z)) {
            maps.surface.values[k] = maps.volume.values[k] = terrain.nodata.value_or(std::nan(""));
            continue;
        }
        maps.surface.values[k] = std::isfinite(top.values[k]) ? std::max(0.0, top.values[k] - z) : 0.0;
    }
    return maps;
}

DepositFigures deposit_figures(const Raster& thickness, double threshold, int dimension) {
    DepositFigures f;
    f.threshold = threshold;
    const double cell_area = dimension == 2 ? thickness.dx : thickness.dx * std::fabs(thickness.dy);
    int cells = 0;
    double sum = 0;
    for (double h : thickness.values) {
        if (thickness.is_nodata(h)) continue;
        f.volume += h * cell_area;
        f.max_thickness = std::max(f.max_thickness, h);
        if (h > threshold) {
            ++cells;
            sum += h;
        }
    }
    f.area = cells * cell_area;
    f.mean_thickness = cells ? sum / cells : 0;
    return f;
}

}  // namespace talus::terrain
