// [entrainment] (seed 003): a blade ploughing a granular bed and a slab dragging over one. The
// split of the source's force on the bed into thrust (contacts within 45 deg of the travel
// direction: the bed's trailing faces) and shear (the rest: its top) must put a blade's push in
// thrust and a slab's drag in shear; a ploughed bed fails along a surface that rises ahead of
// the blade (passive failure: 45 - phi / 2 to the base by Rankine, seed 003 finds 28 deg).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <fstream>
#include <string>

#include "talus/run/run.hpp"
#include "talus/scenario/scenario.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

/// A bed of spheres (r 15-25 mm, random, porosity 0.42) 2 m x 0.3 m x 0.3 m on a floor between
/// side walls (and `walls`), and `source`.
std::string bed_with(const std::string& source, const std::string& section, const std::string& walls = "") {
    return fmt::format(R"(
[simulation]
duration = "0.8 s"
threads = 2
[output]
every = "0.2 s"
history_every = "0.02 s"
[[material]]
name = "sand"
density = 2600
normal_stiffness = 2e5
normal_damping = 0.3
friction = 0.5
[[wall]]
name = "floor"
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "sand"
[[wall]]
name = "left"
kind = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "sand"
[[wall]]
name = "right"
kind = "plane"
point = [0, 0.3, 0]
normal = [0, -1, 0]
material = "sand"
{}
[[body]]
name = "colluvium"
material = "sand"
region = {{ kind = "box", min = [0, 0, 0], max = [2, 0.3, 0.3] }}
fill = {{ kind = "random", radius_min = 0.015, radius_max = 0.025, porosity = 0.42 }}
{}
[entrainment]
bed = ["colluvium"]
source = ["source"]
direction = [1, 0, 0]
threshold = "0.02 m"
{}
)",
                       walls, source, section);
}

/// The source of the ploughing tests: a blade of fixed spheres driven along x at 0.5 m/s.
const char* const blade = R"(
[[body]]
name = "blade"
group = "source"
material = "sand"
region = { kind = "box", min = [-0.08, 0, 0], max = [-0.04, 0.3, 0.45] }
fill = { kind = "lattice", packing = "cubic", radius = 0.01 }
fixed = true
velocity = [0.5, 0, 0]
)";

struct Series {
    std::vector<std::vector<double>> rows;  // entrainment.csv
    Json summary;
};

Series run_case(const std::string& toml, const std::string& name) {
    const auto dir = test::temp_dir("entrainment_" + name);
    std::ofstream(dir / "s.toml") << toml;
    auto sc = scenario::parse_scenario_file(dir / "s.toml");
    sc.output.dir = (dir / "out").string();
    run::RunOptions opt;
    opt.progress = false;
    run::run_scenario(sc, opt);
    return {test::csv_numbers(dir / "out" / "entrainment.csv"), test::read_json(dir / "out" / "summary.json")};
}

}  // namespace

TEST(Entrainment, ABladeThrustsAndTheBedFailsAlongARisingSurface) {
    // An end wall: the bed's far end would slump, and fail, without it.
    const std::string end = "[[wall]]\nname = \"end\"\nkind = \"plane\"\npoint = [2, 0, 0]\nnormal = [-1, 0, 0]\nmaterial = \"sand\"\n";
    const auto s =
        run_case(bed_with(blade, "section_point = [0, 0.15, 0]\nsection_width = \"0.3 m\"\nfailed_speed = \"0.05 m/s\"", end), "blade");
    ASSERT_GT(s.rows.size(), 20u);
    double thrust = 0, shear = 0, surfaces = 0, surface_sum = 0;
    for (const auto& r : s.rows) {
        if (r[0] < 0.2) continue;  // the blade has met the bed's face and the heap has formed
        thrust += r[4];
        shear += r[5];
        if (!std::isnan(r[9])) {
            surface_sum += r[9];
            surfaces += 1;
        }
    }
    const double mean_surface = surfaces > 0 ? surface_sum / surfaces : 0;
    std::printf("blade: thrust %.4g N s, shear %.4g N s, failure surface %.1f deg (%g rows), entrained %.4g m3\n", thrust, shear, mean_surface,
                surfaces, s.rows.back()[1]);
    EXPECT_GT(thrust, 5 * std::fabs(shear));
    // The blade sweeps 0.3 x 0.3 m over the 0.4 m it has moved into the bed: at least that much
    // bed, at its solid fraction 0.58, has moved.
    EXPECT_GT(s.rows.back()[1], 0.3 * 0.3 * 0.4 * 0.58);
    // Once the blade is in the bed the entrained volume only grows (before, a grain or two of
    // the settling bed may cross the threshold and come back).
    for (std::size_t k = 1; k < s.rows.size(); ++k) {
        if (s.rows[k - 1][0] >= 0.2) {
            EXPECT_GE(s.rows[k][1], 0.98 * s.rows[k - 1][1]) << "t = " << s.rows[k][0];
        }
    }
    ASSERT_GT(surfaces, 5);
    // Rankine's passive wedge: 45 - phi / 2, some 30 deg for a packing's phi of 25-35 deg; a
    // random packing only 7 layers deep has a rough front: 15 to 50 deg (measured 38.5 deg).
    EXPECT_GT(mean_surface, 15);
    EXPECT_LT(mean_surface, 50);
    EXPECT_TRUE(s.summary["entrainment"].contains("peak_thrust_N"));
}

TEST(Entrainment, ASlabDraggedOverTheBedShears) {
    // A rigid slab (two blocks: one joint plane cuts it) set down on the bed's top (0.3 m) and
    // thrown along it at 0.5 m/s, longer than the bed: it drags on the top and meets no face.
    const std::string slab = R"(
[[body]]
name = "slab"
group = "source"
material = "sand"
region = { kind = "box", min = [-0.2, 0, 0.301], max = [2.2, 0.3, 0.321] }
fill = { kind = "lattice", packing = "cubic", radius = 0.01 }
velocity = [0.5, 0, 0]
cut_by = ["middle"]
[[joint_set]]
name = "middle"
dip_direction = "090/90"
origin = [1, 0, 0]
)";
    const auto s = run_case(bed_with(slab, ""), "slab");
    double thrust = 0, shear = 0;
    for (const auto& r : s.rows) {
        thrust += r[4];
        shear += r[5];
    }
    std::printf("slab: thrust %.4g N s, shear %.4g N s, amplification %.4g\n", thrust, shear, s.rows.back()[3]);
    EXPECT_GT(shear, 0);
    EXPECT_GT(shear, 3 * std::fabs(thrust));
    EXPECT_GT(s.rows.back()[3], 1.0);  // the slab is a free source: its mass counts
}

TEST(Entrainment, AResumedRunWritesTheSameSeries) {
    const auto dir = test::temp_dir("entrainment_resume");
    std::string toml = bed_with(std::string(blade) + "[checkpoint]\nevery = \"0.1 s\"\n", "section_point = [0, 0.15, 0]\nfailed_speed = \"0.05 m/s\"");
    toml.replace(toml.find("duration = \"0.8 s\""), 18, "duration = \"0.3 s\"");  // in the text: a resume reads the run's copy
    std::ofstream(dir / "s.toml") << toml;
    auto sc = scenario::parse_scenario_file(dir / "s.toml");
    run::RunOptions opt;
    opt.progress = false;
    sc.output.dir = (dir / "whole").string();
    run::run_scenario(sc, opt);
    test::run_stopped_and_resumed(sc, dir / "resumed", opt, 0.15);
    EXPECT_EQ(test::read_file(dir / "resumed" / "entrainment.csv"), test::read_file(dir / "whole" / "entrainment.csv"));
    EXPECT_EQ(test::read_json(dir / "resumed" / "summary.json")["entrainment"], test::read_json(dir / "whole" / "summary.json")["entrainment"]);
}
