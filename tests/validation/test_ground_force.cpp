// forces.csv: the force of the moving material on the ground. A bonded block sliding down a
// 30 deg plane with Coulomb friction 0.3: the wall force and the momentum balance m g - dP/dt
// agree (the issue asks 2 %; velocity Verlet's momentum changes by the trapezoid of the forces,
// which the engine's impulse uses too, so they agree to round-off, and the test holds them to
// 1e-6 of the weight), and the apparent basal friction of seed 004 Eq. 2 is the contact
// friction once the block slides (1 %: the normal dashpot's start transient is gone by then).
// Fixed particles and anchors are ground too; a resumed run writes the same file.
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <fstream>

#include "talus/io/table.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

constexpr double g = 9.81;

/// 3 x 3 x 2 spheres (r = 0.1 m) bonded into a block, resting on a plane inclined by theta
/// about y (falling toward +x), with contact friction mu.
std::string sliding_block(double theta_deg, double mu, const std::string& output_extra) {
    const double th = theta_deg * std::numbers::pi / 180, r = 0.1;
    const Vec3 n{std::sin(th), 0, std::cos(th)}, down{std::cos(th), 0, -std::sin(th)}, across{0, 1, 0};
    std::string particles;
    for (int u = 0; u < 3; ++u)
        for (int v = 0; v < 3; ++v)
            for (int w = 0; w < 2; ++w) {
                const Vec3 p = (2 * r * u) * down + (2 * r * (v - 1)) * across + (r * 0.999 + 2 * r * w) * n;
                particles += fmt::format("[[particle]]\nposition = [{:.12g}, {:.12g}, {:.12g}]\nradius = {}\nmaterial = \"rock\"\ngroup = \"block\"\n",
                                         p.x, p.y, p.z, r);
            }
    return fmt::format(R"(
[simulation]
duration = "0.6 s"
dt_safety = 0.2
[output]
every = "0.6 s"
history_every = "0.05 s"
frames = false
{}
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e7
friction = {}
normal_damping = 0.7
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [{:.12g}, 0, {:.12g}]
material = "rock"
group = "slope"
[[bond]]
groups = ["block"]
normal_stiffness = "1e10 Pa/m"
shear_stiffness = "1e10 Pa/m"
tensile_strength = "1000 MPa"
shear_strength = "1000 MPa"
{})",
                       output_extra, mu, n.x, n.z, particles);
}

/// forces.csv as rows: time, fx, fy, fz, fx_momentum, fy_momentum, fz_momentum[, apparent_friction].
struct ForceRows {
    std::vector<std::string> columns;
    std::vector<std::vector<double>> rows;
};

ForceRows read_forces(const std::filesystem::path& file) {
    const auto t = io::read_numeric_table(file, {"time", "fx", "fy", "fz", "fx_momentum", "fy_momentum", "fz_momentum"});
    ForceRows out{t.names, std::vector<std::vector<double>>(t.rows())};
    for (std::size_t r = 0; r < t.rows(); ++r)
        for (const auto& c : t.columns) out.rows[r].push_back(c[r]);
    return out;
}

run::RunResult run_in(const std::string& toml, const std::filesystem::path& dir) {
    auto sc = test::parse(toml, dir);
    sc.output.dir = (dir / "out").string();
    run::RunOptions opt;
    opt.threads = 1;
    opt.progress = false;
    return run::run_scenario(sc, opt);
}

double block_mass() { return 18 * 2600 * 4.0 / 3 * std::numbers::pi * 1e-3; }

}  // namespace

TEST(GroundForce, SlidingBlockWallForceIsTheMomentumBalance) {
    const auto dir = test::temp_dir("ground_force_block");
    run_in(sliding_block(30, 0.3, "slope_angle = \"30 deg\"\nslope_azimuth = \"90 deg\""), dir);
    const ForceRows f = read_forces(dir / "out" / "forces.csv");
    ASSERT_EQ(f.columns, (std::vector<std::string>{"time", "fx", "fy", "fz", "fx_momentum", "fy_momentum", "fz_momentum", "apparent_friction"}));
    ASSERT_EQ(f.rows.size(), 13u);  // t = 0, then every 0.05 s to 0.6 s
    const double weight = block_mass() * g;
    const double th = std::numbers::pi / 6;
    for (const auto& row : f.rows) {
        for (int k = 0; k < 3; ++k) {
            EXPECT_NEAR(row[1 + k], row[4 + k], 1e-6 * weight) << "t = " << row[0] << " component " << k;
            EXPECT_NEAR(row[1 + k], row[4 + k], 0.02 * std::hypot(row[1], row[3])) << "t = " << row[0];
        }
        if (row[0] < 0.2) continue;
        // Sliding: the plane carries the normal weight component, and mu of it along the slope.
        EXPECT_NEAR(row[1] * std::sin(th) + row[3] * std::cos(th), -weight * std::cos(th), 0.01 * weight) << "t = " << row[0];
        EXPECT_NEAR(row[7], 0.3, 0.003) << "t = " << row[0];
    }
    // It slid as one block.
    const Json summary = test::read_json(dir / "out" / "summary.json");
    EXPECT_EQ(summary["bonds"]["made"], 33) << summary.dump(2);
    EXPECT_EQ(summary["bonds"]["broken_tension"], 0);
    EXPECT_EQ(summary["bonds"]["broken_shear"], 0);
}

TEST(GroundForce, ResumedRunWritesTheSameRows) {
    const auto dir = test::temp_dir("ground_force_resume");
    const std::string toml = sliding_block(30, 0.3, "forces_every = \"0.03 s\"\nslope_angle = \"30 deg\"\nslope_azimuth = \"90 deg\"");
    { std::ofstream(dir / "block.toml") << toml; }  // a resume reads the scenario from its file
    auto sc = scenario::parse_scenario_file(dir / "block.toml");
    run::RunOptions opt;
    opt.threads = 1;
    opt.progress = false;
    sc.output.dir = (dir / "whole").string();
    const auto whole = run::run_scenario(sc, opt);
    const auto rest = test::run_stopped_and_resumed(sc, dir / "split", opt, 0.37);  // between two rows
    EXPECT_EQ(rest.state_checksum, whole.state_checksum);
    const std::string a = test::read_file(dir / "whole" / "forces.csv"), b = test::read_file(dir / "split" / "forces.csv");
    EXPECT_EQ(a, b);
    EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 22);  // header, t = 0, 20 intervals of 0.03 s
}

TEST(GroundForce, FixedParticlesAndAnchorsAreGround) {
    // A sphere at rest on a fixed 3 x 3 floor of spheres, and another hanging on an anchor from
    // a point 20 m up: the ground carries both weights (and no wall exists).
    const auto dir = test::temp_dir("ground_force_fixed");
    std::string floor;
    for (int a = -1; a <= 1; ++a)
        for (int b = -1; b <= 1; ++b)
            floor += fmt::format("[[particle]]\nposition = [{}, {}, 0]\nradius = 0.1\nmaterial = \"rock\"\ngroup = \"floor\"\nfixed = true\n", 0.2 * a,
                                 0.2 * b);
    run_in(fmt::format(R"(
[simulation]
duration = "4 s"
[output]
every = "4 s"
history_every = "0.5 s"
frames = false
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e7
normal_damping = 0.7
friction = 0.5
{}
[[particle]]
position = [0, 0, 0.1999]
radius = 0.1
material = "rock"
group = "ball"
[[particle]]
position = [5, 0, 0]
radius = 0.1
material = "rock"
group = "hung"
[[anchor]]
group = "hung"
start = [5, 0, 0]
azimuth = "0 deg"
inclination = "-90 deg"
length = "20 m"
capacity = "60 t"
stiffness = "1e7 N/m"
)",
                       floor),
           dir);
    const ForceRows f = read_forces(dir / "out" / "forces.csv");
    ASSERT_EQ(f.rows.size(), 9u);
    const double weight = 2 * 2600 * 4.0 / 3 * std::numbers::pi * 1e-3 * g;
    for (const auto& row : f.rows) {
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(row[1 + k], row[4 + k], 1e-6 * weight) << "t = " << row[0];
        if (row[0] == 0) continue;
        // The undamped anchor swings about its stretch (period 6.5 ms): a 0.5 s mean is its weight.
        EXPECT_NEAR(row[3], -weight, 0.01 * weight) << "t = " << row[0];
        EXPECT_NEAR(row[1], 0, 1e-6 * weight);
    }
}
