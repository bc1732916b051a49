// talus report: a run on terrain gives its PNGs and one self-contained report.html, which
// headless Chromium opens without errors, every image decoded, and renders to a page that is
// not blank; a directory that is not a run's is refused.
#include <gtest/gtest.h>

#include <fstream>

#include "talus/io/report.hpp"
#include "talus/terrain/raster.hpp"
#include "test_support.hpp"

using namespace talus;
namespace fs = std::filesystem;

namespace {

bool have(const char* command) { return std::system(fmt::format("command -v {} > /dev/null 2>&1", command).c_str()) == 0; }

/// A 2 x 2 x 0.6 m block of spheres settling on a flat 5 x 5 m raster for 0.3 s.
fs::path terrain_run(const fs::path& dir) {
    terrain::Raster flat;
    flat.cols = flat.rows = 10;
    flat.x0 = 0;
    flat.y0 = 5;
    flat.dx = 0.5;
    flat.dy = -0.5;
    flat.values.assign(100, 0.0);
    terrain::write_geotiff(dir / "flat.tif", flat);
    std::ofstream(dir / "s.toml") << fmt::format(R"(
[simulation]
duration = "0.3 s"
[output]
dir = "{}"
frames = false
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
normal_damping = 0.5
[terrain]
file = "{}"
material = "rock"
[[body]]
material = "rock"
region = {{ kind = "box", min = [1.5, 1.5, 0.0], max = [3.5, 3.5, 0.6] }}
fill = {{ kind = "lattice", packing = "cubic", radius = 0.1 }}
[[monitor]]
name = "corner"
target = {{ id = 0 }}
)",
                                                 (dir / "out").string(), (dir / "flat.tif").string());
    EXPECT_EQ(test::run_cli("-q run " + (dir / "s.toml").string(), dir / "run.txt"), 0) << test::read_file(dir / "run.txt");
    return dir / "out";
}

}  // namespace

TEST(Report, Base64IsRfc4648) {
    EXPECT_EQ(io::base64(""), "");
    EXPECT_EQ(io::base64("f"), "Zg==");
    EXPECT_EQ(io::base64("fo"), "Zm8=");
    EXPECT_EQ(io::base64("foo"), "Zm9v");
    EXPECT_EQ(io::base64("foobar"), "Zm9vYmFy");
    EXPECT_EQ(io::base64(std::string("\xff\x00\x80", 3)), "/wCA");
}

TEST(Report, RunOnTerrainGivesASelfContainedPage) {
    if (std::system("/usr/bin/python3 -c 'import matplotlib' > /dev/null 2>&1") != 0) GTEST_SKIP() << "no python3 with matplotlib";
    const auto dir = test::temp_dir("report");
    const fs::path run = terrain_run(dir);
    ASSERT_EQ(test::run_cli(fmt::format("report {} --observed {} --min-thickness 0.1", run.string(), (run / "deposit_thickness.tif").string()), dir / "log.txt"), 0)
        << test::read_file(dir / "log.txt");
    for (const char* png : {"report_speed.png", "report_energy.png", "report_forces.png", "report_deposit.png"}) EXPECT_TRUE(fs::exists(run / png)) << png;
    const std::string html = test::read_file(run / "report.html");
    // Self-contained: every image is inline, nothing is fetched.
    EXPECT_EQ(html.find("http://"), std::string::npos);
    EXPECT_EQ(html.find("https://"), std::string::npos);
    std::size_t images = 0;
    for (std::size_t at = html.find("<img"); at != std::string::npos; at = html.find("<img", at + 1)) {
        ++images;
        EXPECT_NE(html.find("src=\"data:image/png;base64,", at), std::string::npos);
    }
    EXPECT_EQ(images, 4u);
    EXPECT_NE(html.find("deposit area, volume, max thickness"), std::string::npos);
    EXPECT_NE(html.find("Not shown"), std::string::npos);  // no friction law, no slope: said so
    if (!have("chromium")) GTEST_SKIP() << "no chromium (scripts/install-deps.sh installs it)";
    // Headless Chromium (as root in CI: --no-sandbox): the DOM after load, with the page's own
    // count of decoded images, and a screenshot.
    const fs::path dom = dir / "dom.html", shot = dir / "shot.png", log = dir / "chromium.txt";
    const std::string flags = "--headless --no-sandbox --disable-gpu --enable-logging=stderr --v=0";
    ASSERT_EQ(std::system(fmt::format("timeout 120 chromium {} --dump-dom file://{} > {} 2> {}", flags, (run / "report.html").string(), dom.string(), log.string()).c_str()), 0)
        << test::read_file(log);
    const std::string loaded = test::read_file(dom);
    EXPECT_NE(loaded.find("data-images-loaded=\"4/4\""), std::string::npos) << loaded.substr(0, 400);
    const std::string console = test::read_file(log);
    EXPECT_EQ(console.find("Uncaught"), std::string::npos) << console;
    EXPECT_EQ(console.find("Failed to load resource"), std::string::npos) << console;
    ASSERT_EQ(std::system(fmt::format("timeout 120 chromium {} --window-size=1200,2400 --screenshot={} file://{} > /dev/null 2>&1", flags, shot.string(),
                                      (run / "report.html").string())
                              .c_str()),
              0);
    // Not blank: the rendered page has dark text and coloured curves on its white.
    const std::string check = fmt::format(
        "/usr/bin/python3 -c \"import matplotlib.image as m, sys; a = m.imread('{}')[..., :3]; sys.exit(0 if a.std() > 0.05 and (a < 0.3).mean() > 0.001 else 1)\"",
        shot.string());
    EXPECT_EQ(std::system(check.c_str()), 0) << "the screenshot is blank";
}

TEST(Report, RefusesWhatIsNotARun) {
    const auto dir = test::temp_dir("report_bad");
    EXPECT_EQ(test::run_cli("report " + dir.string(), dir / "log.txt"), 2);
    EXPECT_NE(test::read_file(dir / "log.txt").find("expected the output directory of a talus run"), std::string::npos) << test::read_file(dir / "log.txt");
    EXPECT_FALSE(fs::exists(dir / "report.html"));
}
