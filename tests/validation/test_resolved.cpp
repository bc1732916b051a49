// scenario.resolved.toml is the input with every default and derived value filled in: parsed
// again, it must give the same model, step for step.
#include <gtest/gtest.h>

#include <fstream>

#include "talus/dem/engine.hpp"
#include "talus/run/run.hpp"
#include "talus/scenario/default_scenario.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace talus;

namespace {

/// The state checksum after `steps` steps of the model built from `sc`.
std::pair<std::string, double> stepped(const scenario::Scenario& sc, int steps) {
    auto engine = run::build_engine(sc, 2);
    engine->initialize();
    for (int k = 0; k < steps; ++k) engine->step();
    return {run::state_checksum(engine->particles()), engine->dt()};
}

void expect_round_trip(const scenario::Scenario& sc, const fs::path& dir, int steps) {
    auto engine = run::build_engine(sc, 2);
    engine->initialize();  // the skin is resolved here
    const std::string resolved = engine->resolved_scenario();
    std::ofstream(dir / "scenario.resolved.toml") << resolved;
    const auto again = scenario::parse_scenario_file(dir / "scenario.resolved.toml");
    const auto [a, dt_a] = stepped(sc, steps);
    const auto [b, dt_b] = stepped(again, steps);
    EXPECT_EQ(dt_a, dt_b);
    EXPECT_EQ(a, b) << "the resolved scenario builds another model:\n" << resolved;
}

}  // namespace

TEST(Resolved, TheDefaultScenarioRebuildsTheSameModel) {
    // Bonds, joint sets, anchors, stages, tilted gravity.
    const auto dir = test::temp_dir("resolved_default");
    expect_round_trip(scenario::parse_scenario_text(scenario::embedded_scenario_text(), "<embedded>", dir), dir, 300);
}

TEST(Resolved, TheRetrogressiveExampleRebuildsTheSameModel) {
    // 2D, random fills between rasters, zones, a mesh wall, joints, contact tables, a friction floor.
    const auto dir = test::temp_dir("resolved_retrogressive");
    expect_round_trip(scenario::parse_scenario_file(fs::path(TALUS_SOURCE_DIR) / "examples" / "retrogressive" / "scenario.toml"), dir, 200);
}

TEST(Resolved, TheYigongProfileRebuildsTheSameModel) {
    // Friction laws by pair of groups, a terrain raster.
    const auto dir = test::temp_dir("resolved_yigong");
    expect_round_trip(scenario::parse_scenario_file(fs::path(TALUS_SOURCE_DIR) / "examples" / "yigong_profile" / "scenario.toml"), dir, 200);
}

TEST(Resolved, AHertzModelRebuildsTheSameModel) {
    // The hertz contact model's moduli and a restitution converted for its springs.
    const auto dir = test::temp_dir("resolved_hertz");
    const std::string text = R"(
[simulation]
duration = "1 s"
[[material]]
name = "glass"
density = 2500
contact_model = "hertz"
youngs_modulus = "60 GPa"
poisson_ratio = 0.23
restitution = 0.7
friction = 0.3
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "glass"
[[body]]
name = "heap"
material = "glass"
region = { kind = "box", min = [0, 0, 0.01], max = [0.2, 0.2, 0.2] }
fill = { kind = "lattice", radius = 0.01 }
)";
    expect_round_trip(scenario::parse_scenario_text(text, "hertz.toml", dir), dir, 300);
}
