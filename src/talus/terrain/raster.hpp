#pragma once
// Elevation and thickness rasters through GDAL: any format GDAL reads (GeoTIFF, ESRI ASCII
// grid, ...), with georeference and nodata; bilinear resampling, cropping, GeoTIFF output.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace talus::terrain {

/// A north-up grid. Cell (col, row) covers [x0 + col dx, x0 + (col+1) dx] in x and
/// [y0 - (row+1) |dy|, y0 - row |dy|] in y: row 0 is the northern (top) row, as in GDAL.
struct Raster {
    int cols = 0, rows = 0;
    double x0 = 0, y0 = 0;   // top-left corner of the top-left cell [m]
    double dx = 1, dy = -1;  // cell size; dy < 0 for north-up
    std::string projection;  // WKT, may be empty
    std::optional<double> nodata;
    bool georeferenced = true;   // false: the file had no geotransform, and the cell size was given
    std::vector<double> values;  // row-major, rows * cols

    double& at(int col, int row) { return values[static_cast<std::size_t>(row) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(col)]; }
    double at(int col, int row) const {
        return values[static_cast<std::size_t>(row) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(col)];
    }
    double x_center(int col) const { return x0 + (col + 0.5) * dx; }
    double y_center(int row) const { return y0 + (row + 0.5) * dy; }
    bool is_nodata(double v) const;
    /// Bilinear interpolation between cell centres; NaN outside the centres' hull or next to nodata.
    double sample(double x, double y) const;
    double xmin() const { return x0; }
    double xmax() const { return x0 + cols * dx; }
    double ymax() const { return y0; }
    double ymin() const { return y0 + rows * dy; }
};

/// Reads band `band` (1-based). Throws InputError naming the file for an unreadable file, a
/// rotated or south-up geotransform, a missing band, or no geotransform at all: a raster without
/// georeference is read only when `cell_size` is given, with its lower-left corner at (0, 0).
Raster read_raster(const std::filesystem::path& file, int band = 1, std::optional<double> cell_size = std::nullopt);

/// Memory a terrain grid cell takes as a heightfield wall (the value, a vertex, two facets and
/// their edges, the deposit maps), for refusing a resampling that would not fit.
inline constexpr double bytes_per_terrain_cell = 160;

/// The files a GDAL dataset consists of (a shapefile's .shp, .shx, .dbf, .prj; a grid's .prj or
/// .aux.xml), the named file first; just the file where GDAL cannot open it.
std::vector<std::filesystem::path> dataset_files(const std::filesystem::path& file);

/// Writes a single-band Float64 GeoTIFF with the raster's georeference and nodata (atomically:
/// a temporary file renamed into place).
void write_geotiff(const std::filesystem::path& file, const Raster& raster);

/// Bilinear resampling to square cells of `cell` metres over the same extent (e.g. the Baige
/// study's 10 m to 3.3 m). Cells whose centre falls outside the input's centres take the
/// nearest edge value.
Raster resample(const Raster& in, double cell);

/// The cells whose centres lie inside [xmin, xmax] x [ymin, ymax]. Throws InputError (naming
/// `what`) when the box misses the raster.
Raster crop(const Raster& in, double xmin, double ymin, double xmax, double ymax, const std::string& what);

/// Throws InputError naming both rasters when their grids (size, origin, cell size) differ.
void require_same_grid(const Raster& a, const std::string& name_a, const Raster& b, const std::string& name_b);

/// Throws InputError with the first nodata cell's coordinates when any cell is nodata.
void require_no_nodata(const Raster& r, const std::string& name);

/// GDAL's version string, for `talus info`.
std::string gdal_version();

}  // namespace talus::terrain
