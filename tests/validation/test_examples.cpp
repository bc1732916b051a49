// The terrain examples: Maunga Whau (real terrain), the synthetic dip slope, Cidu and the Yigong
// profile (run in full: 5 s). The fast case
// builds the Maunga Whau body from its rasters; the *Long* cases run the examples (the first two to rest)
// and check their deposit maps (make test-all).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "talus/analysis/cracks.hpp"
#include "talus/io/table.hpp"
#include "talus/scenario/region.hpp"
#include "talus/terrain/deposit.hpp"
#include "talus/terrain/raster.hpp"
#include "test_support.hpp"

using namespace talus;
namespace fs = std::filesystem;

namespace {
const fs::path examples = fs::path(TALUS_SOURCE_DIR) / "examples";

}  // namespace

TEST(Examples, MaungaWhauBodyFillsTheScarOnTheRealTerrain) {
    const auto sc = scenario::parse_scenario_file(examples / "maunga_whau" / "scenario.toml");
    const auto built = scenario::build_simulation(sc, 2);
    ASSERT_EQ(built.scene.bodies.size(), 1u);
    const auto& b = built.scene.bodies[0];
    // The scar of make_source.py: 69,000 m3 on the 10 m grid.
    EXPECT_NEAR(b.region_volume, 69'300, 1'000);
    EXPECT_GT(b.particles, 1500u);
    // Centre-rule cut of 1.5 m particles in a body 7 m thick on average: the volume from the
    // particles exceeds the scar's by the grains standing proud of the surface (about 3 %).
    EXPECT_LT(std::fabs(b.volume_from_particles - b.region_volume) / b.region_volume, 0.05);
    EXPECT_TRUE(b.settled);
    const scenario::Region scar(sc.bodies[0].region, 3, test::locator());
    for (std::size_t i = 0; i < built.solver.particles.size(); ++i) EXPECT_TRUE(scar.contains(built.solver.particles.position[i]));
    ASSERT_TRUE(built.scene.terrain.has_value());
    EXPECT_EQ(built.scene.terrain->cols, 87);
}

namespace {
void run_example_to_rest(const std::string& name, double min_area) {
    const auto dir = test::temp_dir("example_" + name);
    ASSERT_EQ(test::run_cli(fmt::format("-q run {} --out {} --no-progress", (examples / name / "scenario.toml").string(), (dir / "out").string()),
                            dir / "log.txt"),
              0)
        << test::read_file(dir / "log.txt");
    const Json summary = test::read_json(dir / "out" / "summary.json");
    EXPECT_EQ(summary["stopped_by"], "max_speed_below") << summary.dump(2);
    const auto t = terrain::read_raster(dir / "out" / "deposit_thickness.tif");
    const auto f = terrain::deposit_figures(t, summary["deposit"]["threshold_m"], 3);
    EXPECT_GT(f.area, min_area);
    EXPECT_NEAR(summary["deposit"]["volume_method"]["area_m2"].get<double>(), f.area, 1e-6 * f.area);
}
}  // namespace

TEST(Examples, MaungaWhauRunsToRestLong) { run_example_to_rest("maunga_whau", 5'000); }
TEST(Examples, DipSlopeRunsToRestLong) { run_example_to_rest("dip_slope", 20'000); }

TEST(Examples, CiduAnchorReductionFailsAtHalfStrengthLong) {
    // Seed 000's first part: stable with the anchors at 100 % and reduced by 15 %; the slab
    // slides once they are halved, with 89 % of the anchors failed. (This coarse slab already
    // fails at 70 %, where the seed saw 6 % of the anchors fail: issue 23 rebuilds it at the
    // seed's scale.)
    const auto dir = test::temp_dir("example_cidu");
    ASSERT_EQ(test::run_cli(fmt::format("-q run {} --out {} --no-progress", (examples / "cidu" / "scenario.toml").string(), (dir / "out").string()),
                            dir / "log.txt"),
              0)
        << test::read_file(dir / "log.txt");
    const auto stages = test::read_json(dir / "out" / "summary.json")["stages"];
    ASSERT_EQ(stages.size(), 6u) << stages.dump(2);  // seat, 100, 85, 70, 50 %, slide
    for (int k = 0; k < 3; ++k) EXPECT_EQ(stages[k]["ended_by"], "equilibrium") << stages[k].dump(2);
    EXPECT_EQ(stages[4]["ended_by"], "duration") << stages[4].dump(2);
    EXPECT_GE(stages[4]["anchors_broken_percent"].get<double>(), 89) << stages[4].dump(2);
    EXPECT_GT(stages[5]["max_displacement_m"].get<double>(), 0);
}

TEST(Examples, YigongProfileBuildsWithTheLawOnTheMovingMass) {
    const auto sc = scenario::parse_scenario_file(examples / "yigong_profile" / "scenario.toml");
    const auto built = scenario::build_simulation(sc, 2);
    EXPECT_EQ(built.solver.settings.dimension, 2);
    ASSERT_EQ(built.scene.bodies.size(), 2u);
    for (const auto& b : built.scene.bodies) EXPECT_NEAR(b.porosity, 0.3, 0.01) << b.name;  // the seed's porosity
    ASSERT_EQ(built.solver.friction_models.size(), 1u);
    EXPECT_FALSE(built.solver.friction_model_of_pair.empty());
}

TEST(Examples, YigongProfileRunsAboutTenKilometres) {
    // Seed 001: with its friction law the avalanche ran about 10 km, and friction fell from
    // 0.64 to 0.1 within 5 s of the start.
    const auto dir = test::temp_dir("example_yigong");
    ASSERT_EQ(test::run_cli(
                  fmt::format("-q run {} --out {} --no-progress", (examples / "yigong_profile" / "scenario.toml").string(), (dir / "out").string()),
                  dir / "log.txt"),
              0)
        << test::read_file(dir / "log.txt");
    EXPECT_NE(test::read_file(dir / "out" / "summary.json").find("\"stopped_by\": \"max_speed_below\""), std::string::npos);
    // The farthest disks (final x) beyond the crown at x = 700 m.
    std::ifstream in(dir / "out" / "final_particles.csv");
    std::string line;
    std::getline(in, line);
    std::vector<double> x;
    while (std::getline(in, line)) x.push_back(std::stod(line.substr(line.find(',') + 1)));
    std::sort(x.begin(), x.end());
    const double front = x[static_cast<std::size_t>(0.99 * static_cast<double>(x.size()))];
    EXPECT_GT(front - 700, 9'000);
    EXPECT_LT(front - 700, 13'300);  // not beyond the grid
    std::ifstream mon(dir / "out" / "monitor_source.csv");
    std::getline(mon, line);
    double mu_at_5s = 1;
    while (std::getline(mon, line))
        if (std::stod(line) <= 5.0) mu_at_5s = std::stod(line.substr(line.rfind(',') + 1));
    EXPECT_LT(mu_at_5s, 0.1 + 0.05 * 0.54);
}

TEST(Examples, RetrogressiveSlopeBuildsItsLayersStripsAndJoints) {
    // Seed 002's slope (examples/retrogressive, work in progress): two dense fills split by zones
    // into five layers and the interlayer's three weakened strips, the upper layer's vertical
    // joints (bonds made by the "bond" stage), and a stage that removes the face wall.
    const auto sc = scenario::parse_scenario_file(examples / "retrogressive" / "scenario.toml");
    auto sim = scenario::build_simulation(sc, 2);
    EXPECT_EQ(sim.solver.settings.dimension, 2);
    std::map<std::string, int> count;
    for (std::size_t i = 0; i < sim.solver.particles.size(); ++i)
        ++count[sim.scene.group_names[static_cast<std::size_t>(sim.solver.particles.group[i])]];
    for (const char* g : {"L1", "IL", "IL_w1", "IL_w2", "IL_w3", "L2", "L3", "L4"}) EXPECT_GT(count[g], 3) << g;
    scenario::install_bonds_and_anchors(sim, sc);
    EXPECT_GT(sim.solver.bonds.size(), sim.solver.particles.size());  // more than one bond per disk
    const auto joint_bonds = std::count_if(sim.solver.bonds.begin(), sim.solver.bonds.end(), [&](const dem::Bond& b) {
        return sim.solver.bond_params[static_cast<std::size_t>(b.params)].tensile_strength < 3e3;
    });
    EXPECT_GT(joint_bonds, 100);  // the 2 kPa joints cut the upper layer
    ASSERT_EQ(sc.stages.size(), 3u);
    EXPECT_TRUE(sc.stages[1].install);
    EXPECT_EQ(sc.stages[2].remove_walls, std::vector<std::string>{"face"});
}

TEST(Examples, RetrogressiveSlopeCracksBehindTheFace) {
    // The coarse scenario (about 40 s on 2 cores): once the face wall goes, the upper layer
    // cracks at the face first, within a fraction of a second, the crack reaching down to the
    // sliding surface less than 8 m behind the face (the calculator gives L_H = 3.6 m for the
    // same properties, the seed's PFC model cracked at 4.54 m). Where exactly is not resolved by
    // these disks (0.6-0.9 m across, joints every 1 m): round-off alone moves the first crack's
    // foot between 0.9 and 6.7 m (measured with one and two threads, and with and without fused
    // multiply-adds, 2026-12-18), and its orientation between 23 and 49 degrees. The distance
    // itself is the full-resolution model's to match (examples/retrogressive/README.md).
    const auto dir = test::temp_dir("example_retrogressive");
    ASSERT_EQ(test::run_cli(fmt::format("-q run {} --out {} --overwrite --no-progress --threads 2",
                                        (examples / "retrogressive" / "scenario.toml").string(), (dir / "out").string()),
                            dir / "log.txt"),
              0)
        << test::read_file(dir / "log.txt");
    const Json summary = test::read_json(dir / "out" / "summary.json");
    double release = -1;
    for (const auto& stage : summary["stages"])
        if (stage["name"] == "release") release = stage["start_s"];
    ASSERT_GE(release, 0) << summary.dump(2);
    const auto breaks = analysis::read_bond_breaks((dir / "out" / "bond_breaks.csv").string());
    // As run_example.py: link two diameters of the upper disks, a crack once it spans half the layer.
    const auto report = analysis::find_cracks(breaks, {2 * (0.3 + 0.45), 0.5 * 8 * std::cos(25 * M_PI / 180), true, false, release});
    const double tan_dip = std::tan(25 * M_PI / 180), crest_x = 100 - 20 / std::tan(88 * M_PI / 180);
    auto natural = [&](double x) { return 25 + (crest_x - x) * tan_dip; };
    const double face_x = 99.59;  // where the sliding surface (8 m below the natural ground) daylights
    const analysis::Crack* first = nullptr;  // the first crack in the upper layer, in the slope
    for (const auto& c : report.cracks)
        if (c.centroid.z > natural(c.centroid.x) - 8.5 && c.centroid.x < 100 && (!first || c.formed_at < first->formed_at)) first = &c;
    ASSERT_TRUE(first) << report.cracks.size() << " cracks, none in the upper layer";
    EXPECT_LT(first->formed_at, release + 1.0);
    const Vec3& foot = first->end_a.z < first->end_b.z ? first->end_a : first->end_b;
    const double distance = (face_x - foot.x) / std::cos(25 * M_PI / 180);
    EXPECT_GT(distance, 0);
    EXPECT_LT(distance, 8) << fmt::format("the first crack's foot, {:.2f} m from the face", distance);
}

namespace {

// The Baige-like SPH example (examples/baige_like) at spacing dx for `duration`, with its
// material replaced by `material` when given: a copy of its scenario and rasters in a temporary
// directory. Returns the run's directory.
fs::path run_baige_like(const std::string& name, const std::string& dx, const std::string& duration, const std::string& material = "",
                        const std::string& sph_extra = "") {
    const fs::path src = examples / "baige_like";
    const auto dir = test::temp_dir("example_baige_" + name);
    for (const char* f : {"bed.asc", "top.asc"}) fs::copy_file(src / f, dir / f, fs::copy_options::overwrite_existing);
    std::string toml = test::read_file(src / "scenario.toml");
    auto replace_line = [&](const std::string& key, const std::string& line) {
        const auto at = toml.find("\n" + key);
        ASSERT_NE(at, std::string::npos) << key;
        toml.replace(at + 1, toml.find('\n', at + 1) - at - 1, line);
    };
    replace_line("dx ", "dx = \"" + dx + "\"" + sph_extra);
    replace_line("duration ", "duration = \"" + duration + "\"");
    if (!material.empty()) {
        const auto start = toml.find("[[material]]");
        toml.replace(start, toml.find("\n\n", start) - start, material);
    }
    std::ofstream(dir / "scenario.toml") << toml;
    EXPECT_EQ(test::run_cli(fmt::format("-q run {} --out {} --no-progress", (dir / "scenario.toml").string(), (dir / "out").string()), dir / "log.txt"),
              0)
        << test::read_file(dir / "log.txt");
    return dir / "out";
}

double column_max(const fs::path& csv, const std::string& column) {
    const std::size_t c = test::csv_column(csv, column);
    double best = -1e300;
    for (const auto& row : test::csv_numbers(csv, c + 1)) best = std::max(best, row.at(c));
    return best;
}

}  // namespace

TEST(Examples, BaigeLikeSphSlideReachesTheRiverFast) {
    // The coarse smoke run (30 m, the first 40 s, DP at the seed's best fit): the 24 Mm3 lens
    // on its lattice, sliding at tens of m/s into the river valley, its boundary force balanced
    // by its momentum.
    const fs::path out = run_baige_like("fast", "30 m", "40 s");
    const Json s = test::read_json(out / "summary.json");
    EXPECT_NEAR(s["bodies"][0]["volume_from_particles_m3"].get<double>(), 24e6, 0.1 * 24e6);  // a lens 68 m thick sampled at 30 m
    EXPECT_LT(s["sph"]["removed_out_of_domain"].get<double>(), 0.02 * s["bodies"][0]["particles"].get<double>());
    // Seed 004: peak speeds over 60 m/s; on a 24 deg slope with tan phi = 0.19 the mass gains
    // about 2.3 m/s each second until it meets the valley (the 20 m run: 88 m/s at 40 s).
    const double peak = column_max(out / "history.csv", "max_speed");
    EXPECT_GT(peak, 40);
    EXPECT_LT(peak, 120);
    // forces.csv: the ground's force and the momentum balance agree (1 % of the weight, as in
    // docs/sph.md); the slide presses on the ground with about its weight.
    const double weight = s["bodies"][0]["particles"].get<double>() * 27000 * 2000 * 9.81;
    const auto rows = test::csv_numbers(out / "forces.csv");  // time, fx, fy, fz, then the momentum balance's
    for (const auto& v : rows) {
        ASSERT_GE(v.size(), 7u);
        EXPECT_NEAR(v[3], v[6], 0.02 * weight) << "t = " << v[0];
        EXPECT_LT(std::fabs(v[3]), 1.5 * weight) << "t = " << v[0];
    }
    EXPECT_GE(rows.size(), 39u);
    const auto t = terrain::read_raster(out / "deposit_thickness.tif");
    EXPECT_EQ(t.cols, 360);
}

TEST(Examples, BaigeLikeDruckerPragerRunsFasterWiderAndHigherThanRheologicalLong) {
    // Seed 004's comparison of its two best fits (section 4.3, Figs. 9-10): the DP mass moves
    // faster (peak over 60 m/s), spreads wider and climbs higher on the opposite slope than the
    // RDP one. 20 m, 100 s (about 2 x 2 minutes on 2 cores).
    const fs::path dp = run_baige_like("dp", "20 m", "100 s");
    const fs::path rdp = run_baige_like("rdp", "20 m", "100 s",
                                        "[[material]]\nname = \"debris\"\nmodel = \"rheological_dp\"\ndensity = \"2000 kg/m3\"\n"
                                        "cohesion = \"15 kPa\"\nfriction_angle = \"8.531 deg\"",
                                        "\nsound_speed = \"400 m/s\"");
    const double v_dp = column_max(dp / "history.csv", "max_speed"), v_rdp = column_max(rdp / "history.csv", "max_speed");
    EXPECT_GT(v_dp, 60);
    EXPECT_GT(v_dp, v_rdp);
    // The deposit's extent across the valley and the highest point reached on the far bank
    // (x > 2259 m), from the final state.
    auto extent = [](const fs::path& out) {
        double ylo = 1e300, yhi = -1e300, zfar = 0;
        for (const auto& v : test::csv_numbers(out / "final_particles.csv", 4)) {  // id, x, y, z
            ylo = std::min(ylo, v[2]);
            yhi = std::max(yhi, v[2]);
            if (v[1] > 2259) zfar = std::max(zfar, v[3] - 2900);
        }
        return std::pair{yhi - ylo, zfar};
    };
    const auto [width_dp, up_dp] = extent(dp);
    const auto [width_rdp, up_rdp] = extent(rdp);
    EXPECT_GT(width_dp, width_rdp);
    EXPECT_GT(up_dp, up_rdp);
}

namespace {
/// examples/xinmo_like at run.py's coarse scale (8 m source spheres, 7-9 m colluvium, 25 s of
/// release) in a temporary copy; returns its output directory.
fs::path run_xinmo_coarse(const std::string& scenario, const std::string& name) {
    const auto dir = test::temp_dir("xinmo_" + name);
    for (const char* f : {"bedrock.asc", "pre_event.asc", "rigid_bed.asc", "source.geojson", "apron.geojson"})
        fs::copy_file(examples / "xinmo_like" / f, dir / f, fs::copy_options::overwrite_existing);
    std::string text = test::read_file(examples / "xinmo_like" / scenario);
    auto replace = [&](const std::string& from, const std::string& to) {
        const auto at = text.find(from);
        ASSERT_NE(at, std::string::npos) << from;
        text.replace(at, from.size(), to);
    };
    replace("radius = \"2.5 m\"", "radius = \"8 m\"");
    if (text.find("radius_min = \"2.0 m\"") != std::string::npos) replace("radius_min = \"2.0 m\", radius_max = \"3.2 m\"", "radius_min = \"7 m\", radius_max = \"9 m\"");
    replace("duration = \"120 s\"", "duration = \"25 s\"");
    std::ofstream(dir / "s.toml") << text;
    EXPECT_EQ(test::run_cli(fmt::format("-q run {} --out {} --no-progress", (dir / "s.toml").string(), (dir / "out").string()), dir / "log.txt"), 0)
        << test::read_file(dir / "log.txt");
    return dir / "out";
}
}  // namespace

TEST(Examples, XinmoLikeCoarseSourceEntrainsTheApron) {
    // Seed 003 at a demonstration scale: the trends, not the seed's figures (the README's table
    // is the full-scale run's).
    const fs::path out = run_xinmo_coarse("scenario.toml", "erodible");
    const Json s = test::read_json(out / "summary.json");
    // The source: cut into blocks by the three sets, its mass the region's (4.59 million m3 x 2,600).
    const Json& source = s["bodies"][0];
    EXPECT_GT(source["blocks"]["count"].get<int>(), 100);
    EXPECT_NEAR(s["clumps"]["mass_kg"].get<double>(), 2600 * source["region_volume_m3"].get<double>(), 1e-6 * s["clumps"]["mass_kg"].get<double>());
    // The colluvium is taken along (the seed: entirely), by the source: nothing of it has moved
    // in the first 5 s after the release, before the source reaches it (an apron of spheres
    // free to roll failed on its own within 3 s).
    const Json& e = s["entrainment"];
    const Json& bed = s["bodies"][1];
    EXPECT_GT(e["entrained_volume_m3"].get<double>(), 0.9 * bed["particle_volume_m3"].get<double>());
    EXPECT_GT(e["volume_amplification"].get<double>(), 1.2);
    const auto rows = test::csv_numbers(out / "entrainment.csv");
    double release = 0;
    for (const auto& st : io::read_text_table(out / "stages.csv").rows)
        if (st[1] == "\"release\"" || st[1] == "release") release = std::stod(st[2]);
    ASSERT_GT(release, 0);
    // Their impulses over the first 17 s (peaks are single rows, and at this scale a block's
    // knock can make either the larger): measured 2.4 to 2.7 times.
    for (const auto& r : rows) {
        if (r[0] >= release && r[0] <= release + 5) {
            EXPECT_LT(r[1], 0.01 * bed["particle_volume_m3"].get<double>()) << "t = " << r[0] - release;
        }
    }
    double thrust = 0, shear = 0;
    for (const auto& r : rows)
        if (r[0] >= release && r[0] <= release + 17) {
            thrust += r[4];
            shear += r[5];
        }
    EXPECT_GT(thrust, 1.5 * shear);
    EXPECT_GT(shear, 0);
    // talus analyze: the mass went down and far.
    ASSERT_EQ(test::run_cli(fmt::format("-q analyze {} --groups source --bed colluvium", out.string()), out / "analyze.txt"), 0);
    const Json a = test::read_json(out / "analysis.json");
    EXPECT_GT(a["runout_m"].get<double>(), 1000);
    EXPECT_GT(a["equivalent_friction"].get<double>(), 0.3);
    EXPECT_LT(a["equivalent_friction"].get<double>(), 0.9);
}

TEST(Examples, XinmoLikeCoarseRigidBedEntrainsNothing) {
    const fs::path out = run_xinmo_coarse("scenario_rigid.toml", "rigid");
    const Json s = test::read_json(out / "summary.json");
    EXPECT_FALSE(s.contains("entrainment"));
    EXPECT_FALSE(fs::exists(out / "entrainment.csv"));
    ASSERT_EQ(test::run_cli(fmt::format("-q analyze {} --groups source", out.string()), out / "analyze.txt"), 0);
    EXPECT_GT(test::read_json(out / "analysis.json")["runout_m"].get<double>(), 1000);
}
