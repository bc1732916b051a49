// talus analyze's figures on a hand-made run whose answers are known exactly: two source
// particles, an entrained and an untouched bed particle, a fixed one; a zone; kinematics rows
// with a known stop. Then the command on a run directory, and its refusals.
#include <gtest/gtest.h>

#include <fstream>

#include "talus/analysis/runout.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

void expect_point(const Vec3& got, const Vec3& want) {
    EXPECT_DOUBLE_EQ(got.x, want.x);
    EXPECT_DOUBLE_EQ(got.y, want.y);
    EXPECT_DOUBLE_EQ(got.z, want.z);
}

analysis::ParticleRecord particle(std::int64_t id, Vec3 from, Vec3 to, const std::string& group, bool fixed = false) {
    analysis::ParticleRecord p;
    p.id = id;
    p.initial_position = from;
    p.position = to;
    p.radius = 1;
    p.mass = 1;
    p.group = group;
    p.fixed = fixed;
    return p;
}

analysis::RunRecord hand_made() {
    analysis::RunRecord run;
    run.particles = {particle(0, {0, 0, 10}, {10, 0, 0}, "slide"), particle(1, {2, 0, 10}, {14, 0, 3}, "slide"),
                     particle(2, {8, 0, 0}, {16, 0, 5}, "bed"),    particle(3, {20, 0, 0}, {20, 0, 0}, "bed"),
                     particle(4, {-50, 0, -50}, {-50, 0, -50}, "floor", true)};
    run.stopped_by = "duration";
    return run;
}

std::vector<analysis::KinematicsRow> speeds(const std::vector<double>& mean) {
    std::vector<analysis::KinematicsRow> rows;
    for (std::size_t k = 0; k < mean.size(); ++k) {
        analysis::KinematicsRow r;
        r.time = static_cast<double>(k);
        r.group = "slide";
        r.mean_speed = mean[k];
        r.max_speed = 2 * mean[k];
        rows.push_back(r);
    }
    return rows;
}

}  // namespace

TEST(Runout, HandMadeRunGivesItsFigures) {
    analysis::RunoutOptions opt;
    opt.bed = {"bed"};
    terrain::NamedPolygon zone{"road", {}};
    zone.polygon.rings = {{{9, -5}, {15, -5}, {15, 5}, {9, 5}}};
    zone.polygon.xmin = 9, zone.polygon.xmax = 15, zone.polygon.ymin = -5, zone.polygon.ymax = 5;
    opt.zones = {zone};
    const auto r = analysis::analyze_runout(hand_made(), opt);
    EXPECT_TRUE(r.complete);
    EXPECT_DOUBLE_EQ(r.min_travel, 2);  // 2 mean radii of the moving mass
    EXPECT_EQ(r.source_particles, 2u);
    EXPECT_EQ(r.moved_particles, 2u);
    EXPECT_EQ(r.entrained_particles, 1u);  // the bed particle at x = 20 stayed
    ASSERT_TRUE(r.direction);
    EXPECT_DOUBLE_EQ(r.direction->x, 1);
    // Rear of the source at x = -1, the deposit's distal edge at 16 + 1.
    EXPECT_DOUBLE_EQ(r.runout, 18);
    EXPECT_DOUBLE_EQ(r.front_travel, 14);  // from the source's distal edge at 3
    EXPECT_DOUBLE_EQ(r.deposit_length, 8);  // 9 to 17
    EXPECT_DOUBLE_EQ(r.deposit_width, 2);
    EXPECT_DOUBLE_EQ(r.max_horizontal_travel, 12);
    // Strips 10 m wide: particle 0's base (z - r = -1, x = 10) is the lowest, in the strip of
    // particles 1 and 2; the strips beyond hold nothing higher. Then particle 2 climbs 20 m on.
    EXPECT_DOUBLE_EQ(r.runup, 0);
    auto climbed = hand_made();
    climbed.particles[2].position = {36, 0, 9};
    EXPECT_DOUBLE_EQ(analysis::analyze_runout(climbed, opt).runup, 9);  // base 8, from -1
    expect_point(r.highest_source_point, Vec3{0, 0, 11});
    expect_point(r.distal_deposit_point, Vec3{17, 0, 5});
    expect_point(r.source_centre, Vec3{1, 0, 10});
    EXPECT_NEAR(r.deposit_centre.x, 40.0 / 3, 1e-12);
    EXPECT_NEAR(r.deposit_centre.z, 8.0 / 3, 1e-12);
    EXPECT_NEAR(*r.apparent_friction, 6.0 / 17, 1e-12);    // (11 - 5) / 17
    EXPECT_NEAR(*r.equivalent_friction, 22.0 / 37, 1e-12);  // (10 - 8/3) / (40/3 - 1)
    EXPECT_DOUBLE_EQ(*r.volume_amplification, 1.5);
    ASSERT_EQ(r.zone_fractions.size(), 1u);
    EXPECT_NEAR(r.zone_fractions[0].second, 2.0 / 3, 1e-12);  // particles 0 and 1 of the three
}

TEST(Runout, NothingMovedGivesZeroExtentNotTheSource) {
    // Seed 000's Table 4 reports 0 m for the frictions that held the slide.
    auto run = hand_made();
    for (auto& p : run.particles) p.position = p.initial_position + Vec3{0.5, 0, 0};
    const auto r = analysis::analyze_runout(run, {});
    EXPECT_EQ(r.moved_particles, 0u);
    EXPECT_FALSE(r.direction);
    EXPECT_EQ(r.runout, 0);
    EXPECT_EQ(r.deposit_length, 0);
    EXPECT_FALSE(r.apparent_friction);
    EXPECT_FALSE(r.notes.empty());
}

TEST(Runout, GroupsChooseTheMovingMass) {
    analysis::RunoutOptions opt;
    opt.groups = {"slide"};
    const auto r = analysis::analyze_runout(hand_made(), opt);
    EXPECT_EQ(r.source_particles, 2u);
    EXPECT_EQ(r.entrained_particles, 0u);
    EXPECT_FALSE(r.volume_amplification);
    opt.groups = {"slid"};
    EXPECT_THROW(analysis::analyze_runout(hand_made(), opt), std::invalid_argument);
}

TEST(Runout, StopTimeIsWhenTheMeanSpeedStaysLow) {
    // Peak 10 m/s at t = 2; 5 % of it is 0.5 m/s.
    auto g = analysis::group_kinematics(speeds({0, 2, 10, 4, 0.4, 0.3}), 0.05);
    ASSERT_EQ(g.size(), 1u);
    EXPECT_EQ(g[0].peak_mean_speed, 10);
    EXPECT_EQ(g[0].time_of_peak_mean_speed, 2);
    EXPECT_EQ(g[0].peak_max_speed, 20);
    EXPECT_EQ(*g[0].stop_time, 4);
    // A surge after the first halt restarts the clock; a mass still moving has no stop time.
    EXPECT_EQ(*analysis::group_kinematics(speeds({0, 10, 0.4, 0.6, 0.3}), 0.05)[0].stop_time, 4);
    EXPECT_FALSE(analysis::group_kinematics(speeds({0, 10, 4, 2}), 0.05)[0].stop_time);
    EXPECT_FALSE(analysis::group_kinematics(speeds({0, 0, 0}), 0.05)[0].stop_time);
}

TEST(Runout, AnalyzeCommandWritesAnalysisJson) {
    const auto dir = test::temp_dir("analyze_cli");
    const auto run = dir / "run";
    std::filesystem::create_directories(run);
    {
        std::ofstream f(run / "final_particles.csv");
        f << "id,x,y,z,vx,vy,vz,radius,group,x0,y0,z0,mass,fixed\n";
        for (const auto& p : hand_made().particles)
            f << fmt::format("{},{},{},{},0,0,0,{},{},{},{},{},{},{}\n", p.id, p.position.x, p.position.y, p.position.z, p.radius, p.group,
                             p.initial_position.x, p.initial_position.y, p.initial_position.z, p.mass, p.fixed ? 1 : 0);
        std::ofstream k(run / "kinematics.csv");
        k << "time,group,particles,mean_speed,max_speed,x,y,z,mean_displacement,max_displacement\n";
        const double mean[] = {0, 2, 10, 4, 0.4, 0.3};
        for (int t = 0; t < 6; ++t) k << fmt::format("{},slide,2,{},{},0,0,0,0,0\n", t, mean[t], 2 * mean[t]);
        std::ofstream(run / "summary.json") << R"({"dimension": 3, "simulated_time": 5, "stopped_by": "duration"})";
    }
    EXPECT_EQ(test::run_cli(fmt::format("analyze {} --bed bed", run.string()), dir / "log.txt"), 0) << test::read_file(dir / "log.txt");
    const Json j = test::read_json(run / "analysis.json");
    EXPECT_DOUBLE_EQ(j["runout_m"].get<double>(), 18);
    EXPECT_NEAR(j["apparent_friction"].get<double>(), 6.0 / 17, 1e-12);
    EXPECT_DOUBLE_EQ(j["volume_amplification"].get<double>(), 1.5);
    EXPECT_DOUBLE_EQ(j["direction"]["azimuth_deg"].get<double>(), 90);
    EXPECT_EQ(j["groups"][0]["stop_time"], 4);
    const std::string log = test::read_file(dir / "log.txt");
    EXPECT_NE(log.find("runout 18.00 m"), std::string::npos) << log;

    // Refusals, exit 2, naming what is wrong.
    EXPECT_EQ(test::run_cli(fmt::format("analyze {} --groups nosuch", run.string()), dir / "bad1.txt"), 2);
    EXPECT_NE(test::read_file(dir / "bad1.txt").find("no particle of the run is in group \"nosuch\""), std::string::npos)
        << test::read_file(dir / "bad1.txt");
    EXPECT_EQ(test::run_cli(fmt::format("analyze {}", dir.string()), dir / "bad2.txt"), 2);  // not a run directory
    EXPECT_NE(test::read_file(dir / "bad2.txt").find("final_particles.csv: does not exist"), std::string::npos) << test::read_file(dir / "bad2.txt");
    { std::ofstream(run / "final_particles.csv", std::ios::app) << "5,abc,0,0,0,0,0,1,slide,0,0,0,1,0\n"; }
    EXPECT_EQ(test::run_cli(fmt::format("analyze {}", run.string()), dir / "bad3.txt"), 2);
    EXPECT_NE(test::read_file(dir / "bad3.txt").find("final_particles.csv:7:2: x: \"abc\" is not a finite number"), std::string::npos)
        << test::read_file(dir / "bad3.txt");
    EXPECT_EQ(test::run_cli(fmt::format("analyze {} --min-travel \"2 kg\"", run.string()), dir / "bad4.txt"), 2);
}
