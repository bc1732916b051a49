// Staged runs and strength reduction on a bonded block resting on a plane under gravity tilted
// by theta (the plane is then an incline of theta):
// - strength reduction finds F = mu / tan(theta), the limit-equilibrium factor of safety of a
//   block on an incline;
// - anchor-reduction stages (seed 000's procedure) hold the block while the anchors' share of
//   the driving force is below their capacity and let it slide once it is not;
// - bonds installed by a stage are made on the settled packing, displacements counted from it.
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <numbers>
#include <sstream>

#include "talus/dem/engine.hpp"
#include "talus/run/run.hpp"
#include "talus/scenario/build.hpp"
#include "talus/stability/strength_reduction.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

constexpr double theta_deg = 20;

/// A 2 x 2 x 1 bonded block on the plane z = 0; `extra` adds tables.
std::string block(double friction, const std::string& extra) {
    const double th = theta_deg * std::numbers::pi / 180;
    return fmt::format(R"(
[simulation]
{}
gravity = [{:.9f}, 0, {:.9f}]
[output]
every = 0.05
frames = false
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
shear_stiffness = 1e6
friction = {}
normal_damping = 0.3
shear_damping = 0.3
local_damping = 0.3
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "rock"
[[body]]
name = "block"
material = "rock"
region = {{ kind = "box", min = [0, 0, 0], max = [0.4, 0.4, 0.2] }}
fill = {{ kind = "lattice", packing = "cubic", radius = 0.1 }}
[[bond]]
groups = ["block"]
normal_stiffness = "1e8 Pa/m"
shear_stiffness = "1e8 Pa/m"
tensile_strength = "10 MPa"
shear_strength = "10 MPa"
{}
)",
                       extra.find("[[stage]]") == std::string::npos ? "duration = 1" : "", 9.81 * std::sin(th), -9.81 * std::cos(th), friction,
                       extra);
}

}  // namespace

TEST(StrengthReduction, BlockOnInclineFailsAtMuOverTanTheta) {
    const double mu = 0.6;
    const auto sc = test::parse(block(mu, ""));
    stability::ReductionOptions o;
    o.trial_time = 5;
    o.max_displacement = 0.1;
    o.tolerance = 0.005;
    o.threads = 1;
    const auto r = stability::strength_reduction(sc, o);
    const double exact = mu / std::tan(theta_deg * std::numbers::pi / 180);  // 1.6485
    ASSERT_TRUE(r.bracketed);
    // The bracket is 0.005 wide; a trial counts as stable once the unbalanced ratio is below
    // 1e-4, which lets through a residual slope force of that order: 0.5 % in all.
    EXPECT_NEAR(r.factor_of_safety, exact, 0.005 * exact);
    EXPECT_LE(r.stable_factor, exact * 1.001);
    EXPECT_GE(r.failed_factor, exact * 0.999);
}

TEST(StrengthReduction, ReportsWhenTheSlopeFailsBelowTheRange) {
    const auto sc = test::parse(block(0.2, ""));  // 0.2 < tan 20 deg: fails even unreduced
    stability::ReductionOptions o;
    o.factor_min = 1;
    o.trial_time = 2;
    o.max_displacement = 0.05;
    o.threads = 1;
    const auto r = stability::strength_reduction(sc, o);
    EXPECT_FALSE(r.bracketed);
    ASSERT_EQ(r.trials.size(), 1u);
    EXPECT_FALSE(r.trials[0].stable);
    EXPECT_EQ(r.trials[0].reason, "displacement");
}

namespace {
// Two anchors 20 deg below horizontal, upslope (-x): the block's driving force beyond friction,
// m g (sin theta - mu cos theta) = 43.6 x 9.81 x (0.342 - 0.3 x 0.940) = 25.7 N, is shared by
// two anchors: 13.7 N each along the tendon. 40 N holds, also the first loading's dynamic
// overshoot (up to twice the static load); 85 % (34 N) holds; 25 % (10 N) does not.
const std::string anchor_stages = R"(
[[anchor]]
group = "block"
start = [0.1, 0.1, 0.1]
end = [0.1, 0.3, 0.1]
count = 2
azimuth = "270 deg"
inclination = "20 deg"
length = "2 m"
capacity = "40 N"
stiffness = "1e5 N/m"
[[stage]]
name = "anchors 100 %"
duration = 2
ratio_below = 1e-4
[[stage]]
name = "anchors 85 %"
duration = 2
ratio_below = 1e-4
anchor_capacity = 0.85
[[stage]]
name = "anchors 25 %"
duration = 1
ratio_below = 1e-4
anchor_capacity = 0.25
)";
}  // namespace

TEST(Stages, AnchorReductionHoldsThenFails) {
    const auto dir = test::temp_dir("stages_anchor");
    auto sc = test::parse(block(0.3, anchor_stages), dir);
    sc.output.dir = (dir / "out").string();
    run::RunOptions opt;
    opt.threads = 1;
    opt.progress = false;
    const auto res = run::run_scenario(sc, opt);
    EXPECT_EQ(res.stopped_by, "stages");
    const std::string csv = test::read_file(dir / "out" / "stages.csv");
    const Json summary = test::read_json(dir / "out" / "summary.json");
    // Rows: stage 1 and 2 end in equilibrium, stage 3 by its duration with both anchors broken.
    EXPECT_NE(csv.find("1,\"anchors 100 %\""), std::string::npos);
    std::vector<std::string> rows;
    for (std::size_t a = csv.find('\n') + 1, b; (b = csv.find('\n', a)) != std::string::npos; a = b + 1) rows.push_back(csv.substr(a, b - a));
    ASSERT_EQ(rows.size(), 3u) << csv;
    EXPECT_NE(rows[0].find(",equilibrium,"), std::string::npos) << rows[0];
    EXPECT_NE(rows[1].find(",equilibrium,"), std::string::npos) << rows[1];
    EXPECT_NE(rows[2].find(",duration,"), std::string::npos) << rows[2];
    EXPECT_NE(rows[0].find(",0,0.0000,0,0.0000"), std::string::npos) << rows[0];  // nothing broken
    EXPECT_NE(rows[1].find(",0,0.0000,0,0.0000"), std::string::npos) << rows[1];
    EXPECT_NE(rows[2].find(",2,100.0000"), std::string::npos) << rows[2];  // both anchors
    // After the anchors broke the block slid: a(t) = g (sin - mu cos) (less local damping) for
    // the rest of the stage: far beyond the anchors' elastic stretch.
    EXPECT_EQ(summary["stages"][2]["ended_by"], "duration");
    EXPECT_GT(res.simulated_time, 0.1);
}

TEST(Stages, ResumedStagedRunIsBitIdentical) {
    const auto dir = test::temp_dir("stages_resume");
    { std::ofstream(dir / "staged.toml") << block(0.3, anchor_stages); }
    auto sc = scenario::parse_scenario_file(dir / "staged.toml");
    sc.output.dir = (dir / "full").string();
    run::RunOptions opt;
    opt.threads = 1;
    opt.progress = false;
    const auto full = run::run_scenario(sc, opt);
    const auto rest = test::run_stopped_and_resumed(sc, dir / "split", opt, 0.5 * full.simulated_time);  // inside a later stage
    EXPECT_EQ(rest.state_checksum, full.state_checksum);
    EXPECT_EQ(rest.stopped_by, "stages");
    EXPECT_EQ(test::read_file(dir / "split" / "stages.csv"), test::read_file(dir / "full" / "stages.csv"));
}

TEST(Stages, InstallBondsAfterSettling) {
    // A loose column settles first; the bonds are made on the settled packing, and the
    // displacements of the second stage count from there.
    const auto dir = test::temp_dir("stages_install");
    auto sc = test::parse(R"(
[simulation]
gravity = [0, 0, -9.81]
[output]
frames = false
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.5
normal_damping = 0.3
local_damping = 0.7
[[wall]]
kind = "box"
min = [0, 0, 0]
max = [0.63, 0.63, 2]
material = "rock"
[[body]]
name = "column"
material = "rock"
region = { kind = "box", min = [0, 0, 0.05], max = [0.63, 0.63, 0.68] }
fill = { kind = "lattice", packing = "cubic", spacing = 0.21, radius = 0.1 }
[[bond]]
groups = ["column"]
gap = 0.005
normal_stiffness = "1e8 Pa/m"
shear_stiffness = "1e8 Pa/m"
tensile_strength = "1 MPa"
shear_strength = "1 MPa"
[[stage]]
name = "settle"
duration = 3
ratio_below = 1e-3
[[stage]]
name = "bonded"
duration = 0.2
install = true
)",
                          dir);
    sc.output.dir = (dir / "out").string();
    run::RunOptions opt;
    opt.threads = 1;
    opt.progress = false;
    const auto res = run::run_scenario(sc, opt);
    EXPECT_EQ(res.stopped_by, "stages");
    const Json summary = test::read_json(dir / "out" / "summary.json");
    // 27 spheres 1 cm apart: none within the 5 mm gap when built, so every bond comes from the
    // settled packing: the 9 columns close up as they settle (2 bonds each), the rows stay 1 cm
    // apart side by side.
    auto built = scenario::build_simulation(sc, 1);
    EXPECT_TRUE(built.solver.bonds.empty());
    EXPECT_EQ(summary["bonds"]["made"], 18) << summary.dump(2);
    const std::string csv = test::read_file(dir / "out" / "stages.csv");
    const auto last = csv.rfind("2,\"bonded\"");
    ASSERT_NE(last, std::string::npos) << csv;
    // The bonded column stays put: its displacement from the install is far below the 1 cm
    // that it fell while settling.
    std::vector<double> cols;
    std::string row = csv.substr(last);
    for (std::size_t a = 0, b; (b = row.find(',', a)) != std::string::npos; a = b + 1) cols.push_back(std::atof(row.substr(a, b - a).c_str()));
    ASSERT_GE(cols.size(), 9u);
    EXPECT_LT(cols[8], 1e-3) << row;  // max_displacement_m
}

TEST(JointSets, ContactsAcrossAJointTakeItsFriction) {
    // Two bonded halves of a block cut by a horizontal joint; the upper half is pushed sideways
    // by tilted gravity once the weak joint bond breaks: it stays if the joint's friction holds
    // (0.6 > tan 20 deg), slides if it does not (0.1).
    auto slid = [](double joint_friction) {
        const double th = theta_deg * std::numbers::pi / 180;
        auto sim = test::build(fmt::format(R"(
[simulation]
duration = 1
gravity = [{:.9f}, 0, {:.9f}]
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.6
normal_damping = 0.3
shear_damping = 0.3
[[body]]
name = "base"
group = "rock"
material = "rock"
fixed = true
region = {{ kind = "box", min = [0, 0, 0], max = [0.4, 0.4, 0.2] }}
fill = {{ kind = "lattice", packing = "cubic", radius = 0.1 }}
[[body]]
name = "top"
group = "rock"
material = "rock"
region = {{ kind = "box", min = [0, 0, 0.2], max = [0.4, 0.4, 0.4] }}
fill = {{ kind = "lattice", packing = "cubic", radius = 0.1 }}
[[bond]]
groups = ["rock"]
normal_stiffness = "1e8 Pa/m"
shear_stiffness = "1e8 Pa/m"
tensile_strength = "10 MPa"
shear_strength = "10 MPa"
[[joint_set]]
name = "bedding"
dip_direction = "0/0"
origin = [0, 0, 0.2]
tensile_strength = "1 Pa"
shear_strength = "1 Pa"
friction = {}
)",
                                           9.81 * std::sin(th), -9.81 * std::cos(th), joint_friction));
        test::run_for(sim.solver, 0.5);
        double dx = 0;
        for (std::size_t i = 0; i < sim.solver.particles.size(); ++i)
            dx = std::max(dx, sim.solver.particles.position[i].x - sim.solver.particles.initial_position[i].x);
        return std::pair{dx, sim.solver.bonds_broken_shear() + sim.solver.bonds_broken_tension()};
    };
    const auto [held, broken_held] = slid(0.6);
    const auto [moved, broken_moved] = slid(0.1);
    EXPECT_EQ(broken_held, 4);  // the four bonds across the joint
    EXPECT_EQ(broken_moved, 4);
    EXPECT_LT(held, 1e-3);
    // Sliding on mu = 0.1 for ~0.5 s: a = g (sin - 0.1 cos) = 2.43 m/s2, about 0.3 m.
    EXPECT_GT(moved, 0.1);
}

namespace {

struct Finished {
    Vec3 x;                     // the first particle's final position
    std::filesystem::path out;  // the output directory
};

/// Runs `toml` (written to a temporary directory `name`). split_at_percent > 0: also runs it
/// stopped there and resumed, and expects the same state.
Finished run_to_end(const std::string& name, const std::string& toml, int split_at_percent = 0) {
    const auto dir = test::temp_dir(name);
    std::ofstream(dir / "staged.toml") << toml;
    auto sc = scenario::parse_scenario_file(dir / "staged.toml");
    run::RunOptions opt;
    opt.threads = 1;
    opt.progress = false;
    sc.output.dir = (dir / "out").string();
    const auto whole = run::run_scenario(sc, opt);
    if (split_at_percent > 0) {
        EXPECT_EQ(test::run_stopped_and_resumed(sc, dir / "split", opt, split_at_percent / 100.0 * whole.simulated_time).state_checksum,
                  whole.state_checksum)
            << "resumed at " << split_at_percent << " %";
    }
    std::ifstream in(dir / "out" / "final_particles.csv");
    std::string header, row;
    std::getline(in, header);
    std::getline(in, row);
    std::vector<double> v;
    std::stringstream ss(row);
    for (std::string cell; v.size() < 4 && std::getline(ss, cell, ',');) v.push_back(std::stod(cell));  // id, x, y, z
    return {{v.at(1), v.at(2), v.at(3)}, dir / "out"};
}

/// One sphere (radius 0.1 m, density 2600) at `z`, material local damping 0; with `incline`,
/// resting on the plane z = 0 under gravity tilted by 30 deg, so that the plane is a 30 deg
/// incline down +x, with friction 0.7 > tan 30: the sphere cannot slide, only roll.
std::string one_sphere(bool incline, double z, const std::string& stages) {
    const double th = incline ? 30 * std::numbers::pi / 180 : 0;
    return fmt::format(R"(
[simulation]
gravity = [{:.9f}, 0, {:.9f}]
[output]
frames = false
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.7
normal_damping = 0.3
{}
[[particle]]
position = [0, 0, {}]
radius = 0.1
material = "rock"
{}
)",
                       9.81 * std::sin(th), -9.81 * std::cos(th),
                       incline ? "[[wall]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\nmaterial = \"rock\"" : "", z, stages);
}

}  // namespace

TEST(Stages, FixRotationHoldsASphereThatWouldRoll) {
    // A stage with fix_rotation: the sphere, which cannot slide, stays; the next stage frees it
    // and it rolls without slipping, a = 5/7 g sin 30 = 3.50 m/s2, 0.4375 m in 0.5 s.
    // Tolerance 4 %: the contact's springs and dashpots (the roll starts from the resting overlap).
    const std::string stages = R"(
[[stage]]
name = "hold"
duration = "0.5 s"
fix_rotation = true
[[stage]]
name = "roll"
duration = "0.5 s"
)";
    const Vec3 x = run_to_end("stage_fix_rotation", one_sphere(true, 0.1, stages), 25).x;  // resumed inside "hold"
    const double rolled = 5.0 / 7.0 * 9.81 * 0.5 * 0.5 * 0.5 * 0.5;
    EXPECT_NEAR(x.x, rolled, 0.04 * rolled);
    // Without it the sphere rolls for the whole second: four times as far.
    const Vec3 free =
        run_to_end("stage_free_rotation", one_sphere(true, 0.1, "[[stage]]\nduration = \"0.5 s\"\n[[stage]]\nduration = \"0.5 s\"\n")).x;
    EXPECT_NEAR(free.x, 4 * rolled, 0.04 * 4 * rolled);
}

TEST(Stages, LocalDampingForOneStage) {
    // A sphere in free fall with local damping 0.5 for the first stage (0.4 s) falls at
    // g (1 - 0.5), then at g once the next stage restores its material's 0:
    // 0.5 (g/2) 0.4^2 + (g/2 0.4) 0.2 + 0.5 g 0.2^2 = 0.981 m (damped throughout: 0.883 m;
    // never: 1.766 m). Tolerance 1 %: the first step starts at rest, where local damping does not act.
    const std::string stages = R"(
[[stage]]
name = "damped"
duration = "0.4 s"
local_damping = 0.5
[[stage]]
name = "free"
duration = "0.2 s"
)";
    const Finished run = run_to_end("stage_local_damping", one_sphere(false, 10, stages), 30);  // resumed inside "damped"
    const double g = 9.81, expected = 0.5 * (g / 2) * 0.16 + (g / 2 * 0.4) * 0.2 + 0.5 * g * 0.04;
    EXPECT_NEAR(10 - run.x.z, expected, 0.01 * expected);
    EXPECT_NE(test::read_file(run.out / "scenario.resolved.toml").find("local_damping = 0.5"), std::string::npos);
}

namespace {
// The bonded block twice as tall (2 x 2 x 2 spheres: it stands on four sphere bottoms 0.2 m
// apart with its centre 0.2 m up, tan 20 deg < 0.1 / 0.2, so it does not topple, and friction
// 0.6 holds it), settling on the incline from its lattice: an elastic body whose equilibrium
// under gravity is found by cycling, with and without density scaling.
std::string settle_stages(const std::string& scaling) {
    return R"(
[[stage]]
name = "settle"
duration = 4
ratio_below = 1e-5
)" + scaling + R"(
[[stage]]
name = "hold"
duration = 0.02
)";
}
std::string tall_block(const std::string& extra) {
    std::string toml = block(0.6, extra);  // friction 0.6 > tan 20 deg: it stays
    const std::string box = "max = [0.4, 0.4, 0.2]";
    toml.replace(toml.find(box), box.size(), "max = [0.4, 0.4, 0.4]");
    return toml;
}
}  // namespace

TEST(Stages, DensityScalingSwitchesBackToTheTrueInertiaAndStep) {
    // The engine's stage changes: a density-scaled stage steps at its factor x dt with each free
    // particle's inertia raised (never lowered); the next stage has dt and 1/m, 1/I back exactly.
    auto sc = test::parse(tall_block(settle_stages("density_scaling = 10")));
    dem::Engine engine(sc, scenario::build_simulation(sc, 1));
    engine.initialize();
    dem::Solver& s = engine.solver();
    const double dt = s.settings.dt;
    engine.begin_stage(sc.stages[0]);
    EXPECT_EQ(s.settings.dt, 10 * dt);
    EXPECT_TRUE(s.settings.density_scaled);
    int heavier = 0;
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
        EXPECT_LE(s.particles.inv_mass[i], 1 / s.particles.mass[i]);
        EXPECT_LE(s.particles.inv_inertia[i], 1 / s.particles.inertia[i]);
        heavier += s.particles.inv_mass[i] < 1 / s.particles.mass[i] ? 1 : 0;
    }
    EXPECT_EQ(heavier, static_cast<int>(s.particles.size()));  // at 10 x dt every one needs it
    for (int k = 0; k < 200; ++k) engine.step();                // rescaled every 10 steps, stable at 2 x the critical step
    for (std::size_t i = 0; i < s.particles.size(); ++i) EXPECT_LT(norm(s.particles.velocity[i]), 0.1);
    engine.begin_stage(sc.stages[1]);
    EXPECT_EQ(s.settings.dt, dt);
    EXPECT_FALSE(s.settings.density_scaled);
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
        EXPECT_EQ(s.particles.inv_mass[i], 1 / s.particles.mass[i]);
        EXPECT_EQ(s.particles.inv_inertia[i], 1 / s.particles.inertia[i]);
    }
}

TEST(Stages, DensityScalingReachesTheSameEquilibriumInFewerSteps) {
    // The tall bonded block cycled to an unbalanced ratio of 1e-5 with its true inertia, and at
    // 4 x dt with scaled inertia: both in equilibrium, the scaled one in fewer steps, and the
    // same state: every sphere where the unscaled run left it within 2 % of the largest
    // settlement (the floor's tangential springs remember the path a little).
    const auto dir = test::temp_dir("stages_density_scaling");
    auto run = [&](const std::string& name, const std::string& scaling) {
        auto sc = test::parse(tall_block(settle_stages(scaling)), dir);
        sc.output.dir = (dir / name).string();
        run::RunOptions opt;
        opt.threads = 1;
        opt.progress = false;
        run::run_scenario(sc, opt);
        return test::read_json(dir / name / "summary.json");
    };
    const Json plain = run("plain", ""), scaled = run("scaled", "density_scaling = 4");
    ASSERT_EQ(plain["stages"][0]["ended_by"], "equilibrium");
    ASSERT_EQ(scaled["stages"][0]["ended_by"], "equilibrium");
    const double steps_plain = plain["stages"][0]["steps"], steps_scaled = scaled["stages"][0]["steps"];
    EXPECT_LT(steps_scaled, 0.6 * steps_plain) << steps_scaled << " against " << steps_plain;
    // final_particles.csv: id, x, y, z, ..., group (text), x0, y0, z0, ...: positions now and at the start.
    auto positions = [](const std::filesystem::path& file) {
        std::vector<std::pair<Vec3, Vec3>> out;
        std::istringstream in(test::read_file(file));
        std::string line;
        std::getline(in, line);
        while (std::getline(in, line)) {
            std::vector<std::string> c;
            std::stringstream ss(line);
            for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
            out.push_back({{std::stod(c[1]), std::stod(c[2]), std::stod(c[3])}, {std::stod(c[9]), std::stod(c[10]), std::stod(c[11])}});
        }
        return out;
    };
    const auto a = positions(dir / "plain" / "final_particles.csv"), b = positions(dir / "scaled" / "final_particles.csv");
    ASSERT_EQ(a.size(), b.size());
    ASSERT_EQ(a.size(), 8u);
    double settlement = 0, diff = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const Vec3 xa = a[i].first, xb = b[i].first, x0 = a[i].second;
        settlement = std::max(settlement, norm(xa - x0));
        diff = std::max(diff, norm(xa - xb));
    }
    EXPECT_GT(settlement, 0.0);
    EXPECT_LT(diff, 0.02 * settlement) << "settlement " << settlement << " m";
    std::printf("settle to 1e-5: %.0f steps with the true inertia, %.0f with density scaling at 4 x dt; states within %.2e m (settlement %.2e m)\n",
                steps_plain, steps_scaled, diff, settlement);
    // Stopped inside the scaled stage and resumed: the same run bit for bit (the scaled inertia
    // and dt are in the checkpoint, the true dt beside them).
    { std::ofstream(dir / "scaled.toml") << tall_block(settle_stages("density_scaling = 4")); }
    auto sc = scenario::parse_scenario_file(dir / "scaled.toml");  // a file: the resume reads it again
    sc.output.dir = (dir / "whole").string();
    run::RunOptions opt;
    opt.threads = 1;
    opt.progress = false;
    const auto whole = run::run_scenario(sc, opt);
    const auto split = test::run_stopped_and_resumed(sc, dir / "split", opt, 0.5);
    EXPECT_EQ(split.state_checksum, whole.state_checksum);
    EXPECT_EQ(test::read_file(dir / "split" / "stages.csv"), test::read_file(dir / "whole" / "stages.csv"));
}
