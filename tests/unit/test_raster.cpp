#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <fstream>
#include <functional>
#include <fmt/format.h>
#include <gdal_priv.h>

#include "talus/core/error.hpp"
#include "talus/terrain/raster.hpp"
#include "test_support.hpp"

using namespace talus;
namespace fs = std::filesystem;

namespace {
/// z = 100 + 0.5 x - 0.25 y on a 20 x 10 grid of 5 m cells, origin (1000, 2050) top-left.
terrain::Raster plane() {
    terrain::Raster r;
    r.cols = 20;
    r.rows = 10;
    r.x0 = 1000;
    r.y0 = 2050;
    r.dx = 5;
    r.dy = -5;
    r.nodata = -9999;
    r.values.resize(200);
    for (int row = 0; row < r.rows; ++row)
        for (int col = 0; col < r.cols; ++col) r.at(col, row) = 100 + 0.5 * r.x_center(col) - 0.25 * r.y_center(row);
    return r;
}
std::string error_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) { return e.what(); }
    return "";
}
}  // namespace

TEST(Raster, GeoTiffRoundTripKeepsGeoreferenceAndNodata) {
    const auto dir = test::temp_dir("raster_tif");
    auto r = plane();
    r.at(3, 4) = -9999;
    terrain::write_geotiff(dir / "p.tif", r);
    const auto back = terrain::read_raster(dir / "p.tif");
    EXPECT_EQ(back.cols, 20);
    EXPECT_EQ(back.rows, 10);
    EXPECT_DOUBLE_EQ(back.x0, 1000);
    EXPECT_DOUBLE_EQ(back.y0, 2050);
    EXPECT_DOUBLE_EQ(back.dx, 5);
    EXPECT_DOUBLE_EQ(back.dy, -5);
    ASSERT_TRUE(back.nodata);
    EXPECT_TRUE(back.is_nodata(back.at(3, 4)));
    EXPECT_DOUBLE_EQ(back.at(7, 2), r.at(7, 2));
    EXPECT_FALSE(fs::exists(dir / "p.tif.tmp.tif"));
}

TEST(Raster, ReadsEsriAsciiGridNorthUp) {
    const auto dir = test::temp_dir("raster_asc");
    std::ofstream(dir / "g.asc") << "ncols 3\nnrows 2\nxllcorner 100\nyllcorner 200\ncellsize 10\nNODATA_value -9999\n1 2 3\n4 5 -9999\n";
    const auto g = terrain::read_raster(dir / "g.asc");
    EXPECT_EQ(g.cols, 3);
    EXPECT_EQ(g.rows, 2);
    EXPECT_DOUBLE_EQ(g.x0, 100);
    EXPECT_DOUBLE_EQ(g.y0, 220);      // top edge = yllcorner + nrows * cellsize
    EXPECT_DOUBLE_EQ(g.at(0, 0), 1);  // first line is the northern row
    EXPECT_DOUBLE_EQ(g.at(1, 1), 5);
    EXPECT_TRUE(g.is_nodata(g.at(2, 1)));
    EXPECT_DOUBLE_EQ(g.y_center(1), 205);
}

TEST(Raster, ReadsTheRealMaungaWhauGrid) {
    const auto r = terrain::read_raster(fs::path(TALUS_SOURCE_DIR) / "data/maunga_whau_10m.asc");
    EXPECT_EQ(r.cols, 87);
    EXPECT_EQ(r.rows, 61);
    EXPECT_DOUBLE_EQ(r.dx, 10);
    const auto [lo, hi] = std::minmax_element(r.values.begin(), r.values.end());
    EXPECT_DOUBLE_EQ(*lo, 94);
    EXPECT_DOUBLE_EQ(*hi, 195);
    EXPECT_NO_THROW(terrain::require_no_nodata(r, "maunga_whau_10m.asc"));
}

TEST(Raster, BilinearResamplingIsExactOnAPlane) {
    const auto r = plane();
    const auto fine = terrain::resample(r, 5.0 / 3.0);  // as the Baige study went from 10 m to 3.3 m
    EXPECT_EQ(fine.cols, 60);
    EXPECT_EQ(fine.rows, 30);
    const double xlo = r.x_center(0), xhi = r.x_center(r.cols - 1), ylo = r.y_center(r.rows - 1), yhi = r.y_center(0);
    for (int row = 0; row < fine.rows; ++row)
        for (int col = 0; col < fine.cols; ++col) {
            const double x = std::clamp(fine.x_center(col), xlo, xhi), y = std::clamp(fine.y_center(row), ylo, yhi);
            EXPECT_NEAR(fine.at(col, row), 100 + 0.5 * x - 0.25 * y, 1e-9);
        }
    EXPECT_TRUE(std::isnan(r.sample(r.xmin() - 1, 2000)));
}

TEST(Raster, CropKeepsCellsWhoseCentresAreInside) {
    const auto r = plane();
    const auto c = terrain::crop(r, 1010, 2010, 1030, 2040, "dem.tif");
    EXPECT_EQ(c.cols, 4);  // centres 1012.5 .. 1027.5
    EXPECT_EQ(c.rows, 6);  // centres 2037.5 .. 2012.5
    EXPECT_DOUBLE_EQ(c.x0, 1010);
    EXPECT_DOUBLE_EQ(c.at(0, 0), r.at(2, 2));
    EXPECT_NE(error_of([&] { terrain::crop(r, 0, 0, 10, 10, "dem.tif"); }).find("does not overlap"), std::string::npos);
}

TEST(Raster, ClearErrors) {
    const auto dir = test::temp_dir("raster_err");
    EXPECT_NE(error_of([&] { terrain::read_raster(dir / "missing.tif"); }).find("does not exist"), std::string::npos);
    std::ofstream(dir / "junk.tif") << "not a raster";
    EXPECT_NE(error_of([&] { terrain::read_raster(dir / "junk.tif"); }).find("GDAL cannot read"), std::string::npos);
    // A rotated geotransform, written with GDAL directly.
    {
        GDALAllRegister();
        GDALDataset* ds = GetGDALDriverManager()->GetDriverByName("GTiff")->Create((dir / "rot.tif").string().c_str(), 4, 4, 1, GDT_Float64, nullptr);
        double gt[6] = {0, 1, 0.2, 10, 0.1, -1};
        ds->SetGeoTransform(gt);
        GDALClose(ds);
    }
    EXPECT_NE(error_of([&] { terrain::read_raster(dir / "rot.tif"); }).find("rotated geotransform"), std::string::npos);
    auto a = plane(), b = plane();
    b.x0 += 5;
    const std::string mismatch = error_of([&] { terrain::require_same_grid(a, "pre.tif", b, "post.tif"); });
    EXPECT_NE(mismatch.find("post.tif: its grid"), std::string::npos) << mismatch;
    EXPECT_NE(mismatch.find("differs from pre.tif's"), std::string::npos);
    a.at(5, 6) = -9999;
    const std::string nd = error_of([&] { terrain::require_no_nodata(a, "pre.tif"); });
    EXPECT_NE(nd.find("nodata at cell (column 5, row 6), x = 1027.5, y = 2017.5"), std::string::npos) << nd;
}

TEST(Raster, AGridWithoutGeoreferenceNeedsItsCellSize) {
    // A TIFF with no geotransform: GDAL would report 1 m pixels, a silent guess at the scale of
    // the whole landslide.
    const auto dir = talus::test::temp_dir("raster_nogeo");
    const std::string file = (dir / "plain.tif").string();
    GDALAllRegister();
    GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
    GDALDataset* ds = drv->Create(file.c_str(), 4, 3, 1, GDT_Float64, nullptr);
    std::vector<double> z(12, 7.0);
    ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, 4, 3, z.data(), 4, 3, GDT_Float64, 0, 0), CE_None);
    GDALClose(ds);
    try {
        talus::terrain::read_raster(file);
        FAIL() << "a raster without georeference was read";
    } catch (const talus::InputError& e) { EXPECT_NE(std::string(e.what()).find("has no georeference"), std::string::npos) << e.what(); }
    const auto r = talus::terrain::read_raster(file, 1, 2.5);  // terrain.cell_size
    EXPECT_FALSE(r.georeferenced);
    EXPECT_DOUBLE_EQ(r.dx, 2.5);
    EXPECT_DOUBLE_EQ(r.xmin(), 0);
    EXPECT_DOUBLE_EQ(r.ymin(), 0);
    EXPECT_DOUBLE_EQ(r.ymax(), 7.5);
    // Through a scenario: refused with the raster named, accepted with the cell size.
    const std::string sc =
        "[simulation]\nduration = \"0.01 s\"\n[[material]]\nname = \"rock\"\ndensity = 2600\nnormal_stiffness = 1e6\n"
        "[terrain]\nfile = \"plain.tif\"\nmaterial = \"rock\"\n{}\n[[particle]]\nposition = [5, 3, 7.2]\nradius = 0.1\nmaterial = \"rock\"\n";
    std::ofstream(dir / "a.toml") << fmt::format(fmt::runtime(sc), "");
    EXPECT_EQ(talus::test::run_cli("check " + (dir / "a.toml").string(), dir / "a.log"), 2);
    EXPECT_NE(talus::test::read_file(dir / "a.log").find("plain.tif: has no georeference"), std::string::npos)
        << talus::test::read_file(dir / "a.log");
    std::ofstream(dir / "b.toml") << fmt::format(fmt::runtime(sc), "cell_size = \"2.5 m\"");
    EXPECT_EQ(talus::test::run_cli("check " + (dir / "b.toml").string(), dir / "b.log"), 0) << talus::test::read_file(dir / "b.log");
}
