#include "talus/terrain/raster.hpp"

#include <algorithm>
#include <cmath>
#include <cpl_conv.h>
#include <fmt/format.h>
#include <gdal_priv.h>
#include <atomic>
#include <cpl_vsi.h>
#include <mutex>

#include "talus/core/error.hpp"
#include "talus/core/files.hpp"

namespace talus::terrain {

namespace {

void register_drivers() {
    static std::once_flag once;
    std::call_once(once, [] {
        GDALAllRegister();
        CPLSetErrorHandler(CPLQuietErrorHandler);  // errors reach the user through InputError
    });
}

[[noreturn]] void fail(const std::string& file, const std::string& what) { throw InputError(Diagnostic{file, 0, 0, "", what}); }

}  // namespace

bool Raster::is_nodata(double v) const {
    if (std::isnan(v)) return true;
    return nodata && (v == *nodata || (std::isnan(*nodata) && std::isnan(v)));
}

double Raster::sample(double x, double y) const {
    const double fc = (x - x0) / dx - 0.5, fr = (y - y0) / dy - 0.5;
    if (fc < 0 || fr < 0 || fc > cols - 1 || fr > rows - 1) return std::nan("");
    const int c = std::min(static_cast<int>(fc), cols - 2 < 0 ? 0 : cols - 2);
    const int r = std::min(static_cast<int>(fr), rows - 2 < 0 ? 0 : rows - 2);
    const int c1 = std::min(c + 1, cols - 1), r1 = std::min(r + 1, rows - 1);
    const double tc = fc - c, tr = fr - r;
    const double a = at(c, r), b = at(c1, r), d = at(c, r1), e = at(c1, r1);
    if (is_nodata(a) || is_nodata(b) || is_nodata(d) || is_nodata(e)) return std::nan("");
    return (1 - tr) * ((1 - tc) * a + tc * b) + tr * ((1 - tc) * d + tc * e);
}

Raster read_raster(const std::filesystem::path& file, int band, std::optional<double> cell_size) {
    register_drivers();
    const std::string name = file.string();
    if (!std::filesystem::exists(file)) fail(name, "the raster file does not exist");
    GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(name.c_str(), GA_ReadOnly));
    if (!ds) fail(name, fmt::format("GDAL cannot read this file as a raster ({})", CPLGetLastErrorMsg()));
    struct Closer {
        GDALDataset* d;
        ~Closer() { GDALClose(d); }
    } closer{ds};
    Raster r;
    r.cols = ds->GetRasterXSize();
    r.rows = ds->GetRasterYSize();
    if (band < 1 || band > ds->GetRasterCount()) fail(name, fmt::format("has {} band(s); band {} was asked for", ds->GetRasterCount(), band));
    double gt[6];
    if (ds->GetGeoTransform(gt) != CE_None) {
        // GDAL's default would be 1 m pixels: a silent guess at the scale of the whole landslide.
        if (!cell_size)
            fail(name,
                 "has no georeference (no geotransform), so its cell size is unknown; expected a georeferenced raster (a GeoTIFF with "
                 "its geotransform, an ESRI ASCII grid), or terrain.cell_size to give the cell size (its lower-left corner is then at x = 0, y = 0)");
        gt[0] = 0;
        gt[1] = *cell_size;
        gt[2] = 0;
        gt[3] = r.rows * *cell_size;
        gt[4] = 0;
        gt[5] = -*cell_size;
        r.georeferenced = false;
    }
    if (gt[2] != 0 || gt[4] != 0)
        fail(name, fmt::format("has a rotated geotransform (terms {}, {}); expected a north-up grid: warp it first, e.g. gdalwarp", gt[2], gt[4]));
    if (gt[1] <= 0 || gt[5] >= 0) fail(name, fmt::format("has cell size ({}, {}); expected positive x and negative y (north-up)", gt[1], gt[5]));
    r.x0 = gt[0];
    r.dx = gt[1];
    r.y0 = gt[3];
    r.dy = gt[5];
    if (const char* wkt = ds->GetProjectionRef()) r.projection = wkt;
    GDALRasterBand* b = ds->GetRasterBand(band);
    int has_nodata = 0;
    const double nd = b->GetNoDataValue(&has_nodata);
    if (has_nodata) r.nodata = nd;
    r.values.resize(static_cast<std::size_t>(r.cols) * static_cast<std::size_t>(r.rows));
    if (b->RasterIO(GF_Read, 0, 0, r.cols, r.rows, r.values.data(), r.cols, r.rows, GDT_Float64, 0, 0) != CE_None)
        fail(name, fmt::format("reading the raster values failed ({})", CPLGetLastErrorMsg()));
    return r;
}

std::vector<std::filesystem::path> dataset_files(const std::filesystem::path& file) {
    register_drivers();
    std::vector<std::filesystem::path> out{file};
    GDALDataset* ds =
        static_cast<GDALDataset*>(GDALOpenEx(file.c_str(), GDAL_OF_RASTER | GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
    if (!ds) return out;
    char** list = ds->GetFileList();
    for (char** f = list; f && *f; ++f)
        if (std::filesystem::path(*f) != file) out.emplace_back(*f);
    CSLDestroy(list);
    GDALClose(ds);
    return out;
}

void write_geotiff(const std::filesystem::path& file, const Raster& raster) {
    register_drivers();
    GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
    if (!drv) throw OutputError(file.string(), "GDAL has no GTiff driver");
    // Encoded in memory, then written through the checked writer: a full disk or an I/O error
    // is reported, and the file is whole or absent.
    static std::atomic<unsigned> serial{0};
    const std::string mem = fmt::format("/vsimem/talus_{}_{}.tif", reinterpret_cast<std::uintptr_t>(&raster), serial++);
    char** options = nullptr;
    options = CSLSetNameValue(options, "COMPRESS", "DEFLATE");
    CPLErrorReset();
    GDALDataset* ds = drv->Create(mem.c_str(), raster.cols, raster.rows, 1, GDT_Float64, options);
    CSLDestroy(options);
    if (!ds) throw OutputError(file.string(), fmt::format("GDAL cannot create the GeoTIFF ({})", CPLGetLastErrorMsg()));
    double gt[6] = {raster.x0, raster.dx, 0, raster.y0, 0, raster.dy};
    ds->SetGeoTransform(gt);
    if (!raster.projection.empty()) ds->SetProjection(raster.projection.c_str());
    GDALRasterBand* b = ds->GetRasterBand(1);
    if (raster.nodata) b->SetNoDataValue(*raster.nodata);
    const CPLErr err =
        b->RasterIO(GF_Write, 0, 0, raster.cols, raster.rows, const_cast<double*>(raster.values.data()), raster.cols, raster.rows, GDT_Float64, 0, 0);
    GDALClose(ds);
    vsi_l_offset size = 0;
    GByte* bytes = VSIGetMemFileBuffer(mem.c_str(), &size, FALSE);
    struct Unlink {
        const std::string& f;
        ~Unlink() { VSIUnlink(f.c_str()); }
    } unlink{mem};
    if (err != CE_None || CPLGetLastErrorType() >= CE_Failure || !bytes || size == 0)
        throw OutputError(file.string(), fmt::format("encoding the GeoTIFF failed ({})", CPLGetLastErrorMsg()));
    write_file_atomically(file, std::string_view(reinterpret_cast<const char*>(bytes), static_cast<std::size_t>(size)));
}

Raster resample(const Raster& in, double cell) {
    Raster out;
    out.projection = in.projection;
    out.nodata = in.nodata;
    const double width = in.xmax() - in.xmin(), height = in.ymax() - in.ymin();
    out.cols = std::max(1, static_cast<int>(std::round(width / cell)));
    out.rows = std::max(1, static_cast<int>(std::round(height / cell)));
    out.dx = width / out.cols;
    out.dy = -height / out.rows;
    out.x0 = in.x0;
    out.y0 = in.y0;
    out.values.resize(static_cast<std::size_t>(out.cols) * static_cast<std::size_t>(out.rows));
    const double xlo = in.x_center(0), xhi = in.x_center(in.cols - 1);
    const double yhi = in.y_center(0), ylo = in.y_center(in.rows - 1);
    for (int r = 0; r < out.rows; ++r)
        for (int c = 0; c < out.cols; ++c) {
            const double x = std::clamp(out.x_center(c), xlo, xhi), y = std::clamp(out.y_center(r), ylo, yhi);
            const double v = in.sample(x, y);
            out.at(c, r) = std::isnan(v) ? (in.nodata ? *in.nodata : v) : v;
        }
    return out;
}

Raster crop(const Raster& in, double xmin, double ymin, double xmax, double ymax, const std::string& what) {
    int c0 = in.cols, c1 = -1, r0 = in.rows, r1 = -1;
    for (int c = 0; c < in.cols; ++c)
        if (in.x_center(c) >= xmin && in.x_center(c) <= xmax) {
            c0 = std::min(c0, c);
            c1 = std::max(c1, c);
        }
    for (int r = 0; r < in.rows; ++r)
        if (in.y_center(r) >= ymin && in.y_center(r) <= ymax) {
            r0 = std::min(r0, r);
            r1 = std::max(r1, r);
        }
    if (c1 < c0 || r1 < r0)
        throw InputError(Diagnostic{what, 0, 0, "",
                                    fmt::format("the box x {}..{}, y {}..{} does not overlap the raster (x {}..{}, y {}..{})", xmin, xmax, ymin, ymax,
                                                in.xmin(), in.xmax(), in.ymin(), in.ymax())});
    Raster out = in;
    out.cols = c1 - c0 + 1;
    out.rows = r1 - r0 + 1;
    out.x0 = in.x0 + c0 * in.dx;
    out.y0 = in.y0 + r0 * in.dy;
    out.values.assign(static_cast<std::size_t>(out.cols) * static_cast<std::size_t>(out.rows), 0);
    for (int r = 0; r < out.rows; ++r)
        for (int c = 0; c < out.cols; ++c) out.at(c, r) = in.at(c0 + c, r0 + r);
    return out;
}

void require_same_grid(const Raster& a, const std::string& name_a, const Raster& b, const std::string& name_b) {
    const double tol = 1e-6 * std::max(std::fabs(a.dx), 1.0);
    if (a.cols != b.cols || a.rows != b.rows || std::fabs(a.x0 - b.x0) > tol || std::fabs(a.y0 - b.y0) > tol || std::fabs(a.dx - b.dx) > tol ||
        std::fabs(a.dy - b.dy) > tol) {
        throw InputError(Diagnostic{
            name_b, 0, 0, "",
            fmt::format("its grid ({} x {} cells of {} x {} m from ({}, {})) differs from {}'s ({} x {} cells of {} x {} m from ({}, {})); "
                        "expected the same grid: resample one onto the other",
                        b.cols, b.rows, b.dx, -b.dy, b.x0, b.y0, name_a, a.cols, a.rows, a.dx, -a.dy, a.x0, a.y0)});
    }
}

void require_no_nodata(const Raster& r, const std::string& name) {
    for (int row = 0; row < r.rows; ++row)
        for (int col = 0; col < r.cols; ++col)
            if (r.is_nodata(r.at(col, row)))
                throw InputError(Diagnostic{name, 0, 0, "",
                                            fmt::format("nodata at cell (column {}, row {}), x = {}, y = {}, inside the area used; "
                                                        "expected elevations everywhere there: crop or fill the raster",
                                                        col, row, r.x_center(col), r.y_center(row))});
}

std::string gdal_version() { return GDALVersionInfo("RELEASE_NAME"); }

}  // namespace talus::terrain
