// Friction laws in the solver (issue 5, docs/friction.md):
// - a sphere held from rolling slides down an incline with the mizoguchi law and follows the
//   1-D equation of motion dv/dt = g (sin theta - mu(d, v, sigma) cos theta), integrated here by
//   RK4, within 1 % (contact mode: d = the contact's slip, sigma = the contact stress; particle
//   mode: d = displacement, sigma = the particle's mean stress). The law's constants are chosen
//   so that all three inputs matter over the slide. The contact is stiff (1e10 N/m) and damped:
//   a soft one stretches its shear spring at the start and launches the sphere with ~ omega xi
//   (0.03 m/s at 1e8 N/m), which shows at the small early acceleration. Measured: 0.03 %.
// - a constant law gives the constant-friction engine's result bit for bit, in both modes;
// - monotonic keeps a particle's smallest mu, and without it mu recovers as the particle slows;
// - a stage can switch a pair to a law; a resumed run with laws is bit-identical.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <numbers>

#include "talus/run/run.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

constexpr double theta = 35 * std::numbers::pi / 180;  // tan 35 = 0.70 > mu_p: it starts to slide
constexpr double radius = 0.5, density = 2650, g = 9.81;

// mu_p 0.64, mu_inf 0.1; V_c 0.3 m/s and sigma_c 0.005 MPa (the sphere's contact stress is
// 0.014 MPa, its particle stress 0.0035 MPa); D_c = 0.5 V^-0.5 + 0.01 sigma^-1 m.
const char* law_keys = R"(law = "mizoguchi"
mu_p = 0.64
mu_inf = 0.1
v_c = "0.3 m/s"
sigma_c = 0.005
dc_a = 0.5
dc_b = -0.5
dc_c = 0.01
dc_e = -1.0)";

friction::Mizoguchi test_law() {
    friction::Mizoguchi m;
    m.mu_p = 0.64;
    m.mu_inf = 0.1;
    m.v_c = 0.3;
    m.sigma_c = 0.005;
    m.dc_a = 0.5;
    m.dc_b = -0.5;
    m.dc_c = 0.01;
    m.dc_e = -1.0;
    return m;
}

struct Slide {
    double distance = 0, speed = 0, mu = 0;
    double particle_stress = 0;  // the sphere's mean normal stress [Pa] at the end
};

/// RK4 of d' = v, v' = g (sin - mu(d, v, sigma) cos), from rest.
Slide integrate(double sigma, double seconds) {
    const auto law = test_law();
    auto accel = [&](double d, double v) { return g * (std::sin(theta) - law.mu(d, v, sigma) * std::cos(theta)); };
    double d = 0, v = 0;
    const double h = 1e-4;
    for (int k = 0; k < static_cast<int>(seconds / h + 0.5); ++k) {
        const double k1d = v, k1v = accel(d, v);
        const double k2d = v + 0.5 * h * k1v, k2v = accel(d + 0.5 * h * k1d, v + 0.5 * h * k1v);
        const double k3d = v + 0.5 * h * k2v, k3v = accel(d + 0.5 * h * k2d, v + 0.5 * h * k2v);
        const double k4d = v + h * k3v, k4v = accel(d + h * k3d, v + h * k3v);
        d += h / 6 * (k1d + 2 * k2d + 2 * k3d + k4d);
        v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    return {d, v, law.mu(d, v, sigma), 0};
}

/// What the sphere slides on: the plane z = 0 (a wall contact), or the top of a fixed sphere
/// of radius 10 km (a particle contact; over the 11 m slide its surface turns by 0.06 deg,
/// which changes the acceleration by 0.2 % at the end and the distance by less than 0.1 %).
enum class Bed { plane, sphere };
constexpr double bed_radius = 1e4;

/// The sphere on its bed under gravity tilted by theta, rotation held, law in `mode`.
Slide simulate(const std::string& mode, double seconds, const char* keys = law_keys, Bed bed = Bed::plane) {
    const double m = density * 4.0 / 3 * std::numbers::pi * radius * radius * radius, k = 1e10 / 2;
    const double overlap = m * g * std::cos(theta) / k;  // start at the static overlap
    const std::string bed_keys = bed == Bed::plane ? R"(
[[wall]]
name = "floor"
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "m")"
                                                   : fmt::format(R"(
[[particle]]
position = [0, 0, {}]
radius = {}
material = "m"
group = "floor")",
                                                                 -bed_radius, bed_radius);
    auto sc = test::parse(fmt::format(R"(
[simulation]
duration = "{} s"
dt_safety = 0.1
gravity = [{:.12f}, 0, {:.12f}]
[[material]]
name = "m"
density = {}
normal_stiffness = 1e10
friction = 0.64
normal_damping = 0.7
shear_damping = 0.7
[[friction_law]]
name = "weak"
mode = "{}"
{}
{}
[[particle]]
position = [0, 0, {:.12f}]
radius = {}
material = "m"
group = "ball"
[[contact]]
groups = ["ball", "floor"]
friction = "weak"
)",
                                      seconds, g * std::sin(theta), -g * std::cos(theta), density, mode, keys, bed_keys, radius - overlap, radius));
    auto sim = scenario::build_simulation(sc, 1);
    auto& p = sim.solver.particles;
    const std::size_t ball = bed == Bed::plane ? 0 : 1;  // before initialize: the file's order
    p.fixed[ball] = dem::fixed_rotation;                 // held from rolling: it can only slide
    p.inv_inertia[ball] = 0;
    if (bed == Bed::sphere) {
        p.fixed[0] = dem::fixed_translation | dem::fixed_rotation;
        p.inv_mass[0] = p.inv_inertia[0] = 0;
    }
    sim.solver.initialize();
    test::run_for(sim.solver, seconds);
    const auto field = sim.solver.friction_field();
    const auto at = static_cast<std::size_t>(sim.solver.index_of_id(static_cast<std::int64_t>(ball)));  // ids: the file's order; the solver sorts
    return {p.position[at].x, p.velocity[at].x, field[at], sim.solver.normal_stress_field()[at]};
}

/// The slide with mu_p all the way: a = g (sin - 0.64 cos).
double unweakened_distance(double seconds) { return 0.5 * g * (std::sin(theta) - 0.64 * std::cos(theta)) * seconds * seconds; }

}  // namespace

TEST(FrictionWeakening, SlidingBlockFollowsTheLawInContactMode) {
    const double m = density * 4.0 / 3 * std::numbers::pi * radius * radius * radius;
    const double sigma = m * g * std::cos(theta) / (std::numbers::pi * radius * radius);  // contact stress
    const Slide ode = integrate(sigma, 3.0);
    const Slide dem = simulate("contact", 3.0);
    ASSERT_GT(ode.distance, 1.5 * unweakened_distance(3.0));  // the law matters
    ASSERT_LT(ode.mu, 0.3);
    EXPECT_NEAR(dem.distance, ode.distance, 0.01 * ode.distance);
    EXPECT_NEAR(dem.speed, ode.speed, 0.01 * ode.speed);
    EXPECT_NEAR(dem.mu, ode.mu, 0.01 * ode.mu);
    // No particle-mode law: the frames' stress comes from the contact's elastic force, m g cos theta.
    EXPECT_NEAR(dem.particle_stress, sigma / 4, 0.01 * sigma / 4);  // F / (4 pi r^2), the contact stress F / (pi r^2)
}

TEST(FrictionWeakening, SlidingBlockFollowsTheLawOnAParticleInContactMode) {
    // The same slide on a particle: the pair pass's law (evaluated in batches, one step behind).
    const double m = density * 4.0 / 3 * std::numbers::pi * radius * radius * radius;
    const double sigma = m * g * std::cos(theta) / (std::numbers::pi * radius * radius);  // r_min = the ball's
    const Slide ode = integrate(sigma, 3.0);
    const Slide dem = simulate("contact", 3.0, law_keys, Bed::sphere);
    EXPECT_NEAR(dem.particle_stress, sigma / 4, 0.01 * sigma / 4);
    EXPECT_NEAR(dem.distance, ode.distance, 0.01 * ode.distance);
    EXPECT_NEAR(dem.speed, ode.speed, 0.01 * ode.speed);
    EXPECT_NEAR(dem.mu, ode.mu, 0.01 * ode.mu);
}

TEST(FrictionWeakening, SlidingBlockFollowsTheLawInParticleMode) {
    const double m = density * 4.0 / 3 * std::numbers::pi * radius * radius * radius;
    // The particle's mean stress: r F_n / (3 V) = F_n / (4 pi r^2).
    const double sigma = m * g * std::cos(theta) / (4 * std::numbers::pi * radius * radius);
    const Slide ode = integrate(sigma, 3.0);
    const Slide dem = simulate("particle", 3.0);
    EXPECT_NEAR(dem.particle_stress, sigma, 0.01 * sigma);  // the law's own input
    ASSERT_GT(ode.distance, 1.5 * unweakened_distance(3.0));
    ASSERT_LT(ode.mu, 0.5);
    EXPECT_NEAR(dem.distance, ode.distance, 0.01 * ode.distance);
    EXPECT_NEAR(dem.speed, ode.speed, 0.01 * ode.speed);
    EXPECT_NEAR(dem.mu, ode.mu, 0.01 * ode.mu);
}

namespace {

/// A loose lattice column collapsing in a box: `law` empty = constant friction 0.4 everywhere;
/// duration 0: none (a staged run).
std::string column(const std::string& law, double duration = 0.4) {
    std::string laws;
    if (!law.empty())
        laws = fmt::format(R"(
[[friction_law]]
name = "law"
{}
[[contact]]
groups = ["grains", "grains"]
friction = "law"
[[contact]]
groups = ["grains", "box"]
friction = "law"
)",
                           law);
    return fmt::format(R"(
[simulation]
{}
[output]
every = 0.1
frames = false
[[material]]
name = "m"
density = 2500
normal_stiffness = 1e5
friction = 0.4
normal_damping = 0.3
[[wall]]
name = "box"
kind = "box"
min = [0, 0, 0]
max = [0.6, 0.3, 1.0]
material = "m"
[[body]]
name = "grains"
material = "m"
region = {{ kind = "box", min = [0, 0, 0], max = [0.2, 0.3, 0.5] }}
fill = {{ kind = "lattice", packing = "cubic", radius = 0.02, jitter = 0.002 }}
{}
)",
                       duration > 0 ? fmt::format("duration = {}", duration) : "", laws);
}

bool same_state(const dem::Particles& a, const dem::Particles& b) {
    return a.size() == b.size() && std::memcmp(a.position.data(), b.position.data(), a.size() * sizeof(Vec3)) == 0 &&
           std::memcmp(a.velocity.data(), b.velocity.data(), a.size() * sizeof(Vec3)) == 0 &&
           std::memcmp(a.angular_velocity.data(), b.angular_velocity.data(), a.size() * sizeof(Vec3)) == 0;
}

}  // namespace

TEST(FrictionWeakening, ConstantLawIsBitIdenticalToConstantFriction) {
    for (int threads : {1, 2}) {
        auto plain = test::build(column(""), threads);
        test::run_for(plain.solver, 0.4);
        for (const char* mode : {"contact", "particle"}) {
            auto lawful = test::build(column(fmt::format("law = \"constant\"\nmu = 0.4\nmode = \"{}\"", mode)), threads);
            ASSERT_FALSE(lawful.solver.friction_model_of_pair.empty());
            test::run_for(lawful.solver, 0.4);
            EXPECT_TRUE(same_state(plain.solver.particles, lawful.solver.particles)) << mode << ", " << threads << " threads";
        }
        // The test can tell: a different constant moves the grains elsewhere.
        auto other = test::build(column("law = \"constant\"\nmu = 0.3\nmode = \"contact\""), threads);
        test::run_for(other.solver, 0.4);
        EXPECT_FALSE(same_state(plain.solver.particles, other.solver.particles));
    }
}

TEST(FrictionWeakening, MonotonicKeepsTheSmallestMu) {
    // A sphere launched at 5 m/s on a flat floor with velocity weakening (mu 0.1 + 0.5 / (1 + V)):
    // monotonic keeps the value at launch speed, so it slides the distance of constant 0.1833;
    // without it mu recovers to 0.6 as it stops, and it stops sooner.
    auto run = [](bool monotonic) {
        auto sim = test::build(fmt::format(R"(
[simulation]
duration = 3
dt_safety = 0.1
[[material]]
name = "m"
density = 2650
normal_stiffness = 1e8
friction = 0.6
normal_damping = 0.7
shear_damping = 0.7
[[friction_law]]
name = "vw"
law = "velocity_weakening"
mu_s = 0.6
mu_w = 0.1
v_w = "1 m/s"
monotonic = {}
[[wall]]
name = "floor"
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "m"
[[particle]]
position = [0, 0, {:.12f}]
velocity = [5, 0, 0]
radius = 0.5
material = "m"
group = "ball"
[[contact]]
groups = ["ball", "floor"]
friction = "vw"
)",
                                           monotonic ? "true" : "false", 0.5 - 2650 * 4.0 / 3 * std::numbers::pi * 0.125 * 9.81 / 5e7));
        auto& p = sim.solver.particles;
        p.fixed[0] = dem::fixed_rotation;
        p.inv_inertia[0] = 0;
        test::run_for(sim.solver, 3.0);
        return std::pair{p.position[0].x, p.friction[0]};
    };
    const double mu_launch = 0.1 + 0.5 / (1 + 5.0);
    const auto [x_mono, mu_mono] = run(true);
    const auto [x_free, mu_free] = run(false);
    EXPECT_DOUBLE_EQ(mu_mono, mu_launch);
    EXPECT_NEAR(mu_free, 0.6, 1e-3);  // at rest again
    EXPECT_NEAR(x_mono, 25.0 / (2 * g * mu_launch), 0.02 * 25.0 / (2 * g * mu_launch));
    EXPECT_LT(x_free, 0.9 * x_mono);
}

TEST(FrictionWeakening, StageSwitchesToALawAndResumesBitIdentical) {
    // Settle with constant friction, then slide with the yigong law (particle mode, monotonic;
    // and contact mode, whose contacts carry their last mu in the checkpoint): the monitor
    // reports stress and friction; a run stopped in the second stage and resumed ends
    // bit-identical to the uninterrupted one.
    for (const char* mode_keys : {"monotonic = true", "mode = \"contact\""}) {
        SCOPED_TRACE(mode_keys);
        const auto dir = test::temp_dir("friction_stages");
        const std::string toml = column("", 0) + R"(
[[friction_law]]
name = "yigong"
law = "yigong"
)" + mode_keys + R"(
[[stage]]
name = "settle"
duration = 0.2
[[stage]]
name = "slide"
duration = 0.3
reset_displacement = true
contacts = [{ groups = ["grains", "grains"], friction = "yigong" }, { groups = ["grains", "box"], friction = "yigong" }]
[[monitor]]
name = "all"
target = { group = "grains" }
)";
        std::ofstream(dir / "staged.toml") << toml;
        auto sc = scenario::parse_scenario_file(dir / "staged.toml");
        sc.output.dir = (dir / "full").string();
        run::RunOptions opt;
        opt.threads = 2;
        opt.progress = false;
        const auto full = run::run_scenario(sc, opt);
        EXPECT_EQ(test::run_stopped_and_resumed(sc, dir / "split", opt, 0.35).state_checksum, full.state_checksum);
        // Monitor: friction is the constant 0.4 while settling, and the law's (<= 0.64) after.
        std::ifstream in(dir / "full" / "monitor_all.csv");
        std::string header, line;
        std::getline(in, header);
        ASSERT_NE(header.find(",normal_stress,friction"), std::string::npos) << header;
        double first_mu = -1, last_mu = -1, max_sigma = 0;
        while (std::getline(in, line)) {
            const auto comma = line.rfind(',');
            const double mu = std::stod(line.substr(comma + 1));
            const auto before = line.rfind(',', comma - 1);
            max_sigma = std::max(max_sigma, std::stod(line.substr(before + 1, comma - before - 1)));
            if (first_mu < 0) first_mu = mu;
            last_mu = mu;
        }
        EXPECT_DOUBLE_EQ(first_mu, 0.4);
        EXPECT_LE(last_mu, 0.64);
        EXPECT_GT(last_mu, 0.1);
        EXPECT_GT(max_sigma, 0);
    }
}

TEST(FrictionWeakening, StagesSwitchingAConstantLawOnAndOffKeepTheShearSprings) {
    // While a contact-mode law is in use the pairs' shear springs share a record with the
    // law's state (solver.hpp, ContactLaw); switching the law on moves them there and switching
    // it off moves them back. With the constant law at the pairs' own friction in between, the
    // run must end bit for bit where the run that never switches ends: a spring lost or
    // flipped in either move would show.
    const auto dir = test::temp_dir("friction_switch");
    auto staged = [&](const std::string& middle) {
        const std::string toml = column("", 0) + R"(
[[friction_law]]
name = "same"
law = "constant"
mu = 0.4
mode = "contact"
[[stage]]
name = "settle"
duration = 0.15
[[stage]]
name = "middle"
duration = 0.15
contacts = [{ groups = ["grains", "grains"], friction = )" +
                                 middle + R"( }, { groups = ["grains", "box"], friction = )" + middle + R"( }]
[[stage]]
name = "after"
duration = 0.1
contacts = [{ groups = ["grains", "grains"], friction = 0.4 }, { groups = ["grains", "box"], friction = 0.4 }]
)";
        auto sc = test::parse(toml, dir);
        sc.output.dir = (dir / (middle == "0.4" ? "plain" : "switched")).string();
        run::RunOptions opt;
        opt.threads = 2;
        opt.progress = false;
        return run::run_scenario(sc, opt).state_checksum;
    };
    EXPECT_EQ(staged("\"same\""), staged("0.4"));
}
