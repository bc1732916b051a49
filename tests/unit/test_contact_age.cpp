// Friction by contact age (seed 003: "the friction angle of new contacts generated in the
// subsequent sliding are set to 22 deg"): a stage's new_contact_friction. A sphere that slides
// without turning decelerates at mu g, so each contact's friction is read off its slider's
// speed: one already touching its support when the stage begins keeps the pair's 0.5, one that
// lands on it after takes the new 0.1.
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <string>

#include "talus/run/run.hpp"
#include "talus/scenario/scenario.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

constexpr double g = 9.81;

/// Two sliders at 2 m/s along x, turning frozen: "rest" (id 0) touches its support from the
/// start, "drop" (id 1) falls 0.1 m onto its own (lands at about 0.14 s). The supports are a
/// plane wall (`pairs` false) or fixed spheres 200 m in radius (true, the sliders 1 km apart). Stage "settle" lasts 0.01 s, then "slide" with `rule` (TOML, or empty).
std::string sliders(bool pairs, const std::string& rule, const std::string& extra = "") {
    std::string supports;
    if (pairs) {
        for (const double y : {0.0, 1000.0})
            supports += fmt::format("[[particle]]\nposition = [0, {}, -200]\nradius = 200\nmaterial = \"rock\"\ngroup = \"ground\"\nfixed = true\n", y);
    } else {
        supports = "[[wall]]\nname = \"floor\"\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\nmaterial = \"rock\"\n";
    }
    return fmt::format(R"(
[simulation]
dt = "1e-4 s"
gravity = [0, 0, -9.81]
threads = 1
[output]
every = "0.1 s"
[[material]]
name = "rock"
density = 2000
normal_stiffness = 1e7
normal_damping = 0.9
friction = 0.5
[[particle]]
position = [0, 0, 0.09999]
radius = 0.1
velocity = [2, 0, 0]
material = "rock"
group = "rest"
[[particle]]
position = [0, {}, 0.2]
radius = 0.1
velocity = [2, 0, 0]
material = "rock"
group = "drop"
{}
[[monitor]]
name = "rest"
target = {{ id = 0 }}
every = "0.01 s"
[[monitor]]
name = "drop"
target = {{ id = 1 }}
every = "0.01 s"
[[stage]]
name = "settle"
duration = "0.01 s"
fix_rotation = true
[[stage]]
name = "slide"
duration = "0.44 s"
fix_rotation = true
{}
{}
)",
                       pairs ? 1000.0 : 1.0, supports, rule, extra);
}

struct Decelerations {
    double rest = 0, drop = 0;  // / g, from the speed between two times of steady sliding
};

/// The run's sliders' decelerations over t = 0.2 .. 0.35 s (both slide then: "rest" stops at
/// about 0.41 s at 0.5, "drop" has landed).
Decelerations decelerations(const std::string& toml, const std::string& name) {
    const auto dir = test::temp_dir("contact_age_" + name);
    std::ofstream(dir / "s.toml") << toml;
    auto sc = scenario::parse_scenario_file(dir / "s.toml");
    sc.output.dir = (dir / "out").string();
    run::RunOptions opt;
    opt.progress = false;
    run::run_scenario(sc, opt);
    auto decel = [&](const char* m) {
        const auto rows = test::csv_numbers(dir / "out" / fmt::format("monitor_{}.csv", m));
        double v0 = 0, v1 = 0;
        for (const auto& r : rows) {
            if (std::fabs(r[0] - 0.2) < 1e-6) v0 = r[4];
            if (std::fabs(r[0] - 0.35) < 1e-6) v1 = r[4];
        }
        return (v0 - v1) / (0.15 * g);
    };
    return {decel("rest"), decel("drop")};
}

}  // namespace

TEST(ContactAge, WallContactsMadeAfterTheStageStartTakeTheNewFriction) {
    const auto without = decelerations(sliders(false, ""), "wall_without");
    EXPECT_NEAR(without.rest, 0.5, 0.01);
    EXPECT_NEAR(without.drop, 0.5, 0.01);
    const auto with = decelerations(sliders(false, "new_contact_friction = 0.1"), "wall_with");
    EXPECT_NEAR(with.rest, 0.5, 0.01);  // touching when the rule began: the pair's
    EXPECT_NEAR(with.drop, 0.1, 0.01);  // landed after: the new contacts'
}

TEST(ContactAge, ParticleContactsMadeAfterTheStageStartTakeTheNewFriction) {
    // The supports' tops fall 0.3 mm over the 0.6 m slid: 0.1 % of g along the path.
    const auto without = decelerations(sliders(true, ""), "pair_without");
    EXPECT_NEAR(without.rest, 0.5, 0.01);
    EXPECT_NEAR(without.drop, 0.5, 0.01);
    const auto with = decelerations(sliders(true, "new_contact_friction = 0.1"), "pair_with");
    EXPECT_NEAR(with.rest, 0.5, 0.01);
    EXPECT_NEAR(with.drop, 0.1, 0.01);
}

TEST(ContactAge, AStageWithoutTheRuleEndsIt) {
    // A third stage without the key: the dropped slider's contact takes its pair's 0.5 again.
    const std::string third = "[[stage]]\nname = \"after\"\nduration = \"0.1 s\"\nfix_rotation = true\n";
    const auto dir = test::temp_dir("contact_age_ends");
    std::ofstream(dir / "s.toml") << sliders(false, "new_contact_friction = 0.1", third);
    auto sc = scenario::parse_scenario_file(dir / "s.toml");
    sc.output.dir = (dir / "out").string();
    run::RunOptions opt;
    opt.progress = false;
    run::run_scenario(sc, opt);
    const auto rows = test::csv_numbers(dir / "out" / "monitor_drop.csv");
    double v0 = 0, v1 = 0;
    for (const auto& r : rows) {
        if (std::fabs(r[0] - 0.47) < 1e-6) v0 = r[4];
        if (std::fabs(r[0] - 0.52) < 1e-6) v1 = r[4];
    }
    EXPECT_NEAR((v0 - v1) / (0.05 * g), 0.5, 0.02);
}

TEST(ContactAge, ARunUnderTheRuleResumesBitForBit) {
    const auto dir = test::temp_dir("contact_age_resume");
    std::ofstream(dir / "s.toml") << sliders(false, "new_contact_friction = 0.1", "[checkpoint]\nevery = \"0.1 s\"\n");
    auto sc = scenario::parse_scenario_file(dir / "s.toml");
    run::RunOptions opt;
    opt.progress = false;
    sc.output.dir = (dir / "whole").string();
    const auto whole = run::run_scenario(sc, opt);
    const auto resumed = test::run_stopped_and_resumed(sc, dir / "resumed", opt, 0.25);
    EXPECT_EQ(resumed.state_checksum, whole.state_checksum);
}

TEST(ContactAge, FlagsSurviveRebuildsReordersAndThreads) {
    // A packing settled on a floor under gravity tilted 15 deg (tan 15 = 0.27 < friction 0.6),
    // then a stage whose new contacts have no friction at all: its held contacts keep 0.6, and
    // only what touches anew slides (grains of the still-settling top). Run once on one thread
    // with the list rebuilt 48 times, and once on two threads with a tiny skin that rebuilds it
    // (and reorders the particles) at almost every step: a flag lost on the way would free its
    // contact, and the two would part. Without the rule, friction 0 everywhere, it slides off.
    auto scenario = [](const std::string& stage, int threads, bool tiny_skin) {
        return std::string(R"(
[simulation]
dt = "1e-4 s"
gravity = [2.539, 0, -9.476]
threads = )") + std::to_string(threads) + (tiny_skin ? "\nskin = \"1e-6 m\"" : "") + R"(
[output]
every = "0.5 s"
[[material]]
name = "rock"
density = 2000
normal_stiffness = 1e6
normal_damping = 0.5
friction = 0.6
[[wall]]
name = "floor"
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "rock"
[[body]]
name = "pack"
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [1.2, 0.8, 0.6] }
fill = { kind = "lattice", packing = "hexagonal", radius = 0.05 }
[[stage]]
name = "settle"
duration = "0.4 s"
fix_rotation = true
local_damping = 0.7
[[stage]]
name = "rest"
duration = "0.4 s"
fix_rotation = true
reset_displacement = true
)" + stage;
    };
    auto mean_displacement = [](const std::string& toml, const std::string& name, double min_rebuilds) {
        const auto dir = test::temp_dir("contact_age_" + name);
        std::ofstream(dir / "s.toml") << toml;
        auto sc = scenario::parse_scenario_file(dir / "s.toml");
        sc.output.dir = (dir / "out").string();
        run::RunOptions opt;
        opt.progress = false;
        run::run_scenario(sc, opt);
        const Json s = test::read_json(dir / "out" / "summary.json");
        EXPECT_GT(s["neighbour_rebuilds"].get<double>(), min_rebuilds);
        return test::read_json(dir / "out" / "summary.json")["stages"][1]["mean_displacement_m"].get<double>();
    };
    const double once = mean_displacement(scenario("new_contact_friction = 0\n", 1, false), "held_pack_1", 10);
    const double often = mean_displacement(scenario("new_contact_friction = 0\n", 2, true), "held_pack_2", 5000);
    const double sliding = mean_displacement(scenario("friction = 0\n", 1, false), "sliding_pack", 10);
    std::printf("resting pack: %.6g m (1 thread), %.6g m (2 threads, rebuilt every step), %.3g m without friction\n", once, often, sliding);
    EXPECT_NEAR(often, once, 1e-6 * once);  // measured: 1e-11 apart (0.06386 m)
    EXPECT_LT(once, 0.3 * sliding);
}
