// Friction laws (seed 001): the Yigong presets against the seed's equations at hand-computed
// points, and every law at the edges of its domain (V -> 0, sigma -> 0, d = 0: finite, no NaN).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include "talus/core/error.hpp"

#include "talus/friction/law.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {
friction::FrictionLaw preset(const char* name) {
    friction::FrictionLaw law;
    EXPECT_TRUE(friction::preset(name, law));
    return law;
}
// Seed 001 Eq. 8, written out here independently: sigma in MPa.
double eq8(double d, double v, double sigma_mpa) {
    return 0.1 + 0.54 * std::exp(std::log(0.05) * d / (0.52 * std::pow(v, -0.84) + 2.5 * std::pow(sigma_mpa, -1.1)));
}
// Eqs. 6 and 7 in Eq. 1.
double eq1_6_7(double d, double v, double sigma_mpa) {
    const double ss = 0.10 + 0.64 * (std::exp(-6.4 * v) + std::exp(-1.6 * sigma_mpa));
    const double dc = 0.52 * std::pow(v, -0.84) + 2.5 * std::pow(sigma_mpa, -1.1);
    return ss + (0.64 - ss) * std::exp(std::log(0.05) * d / dc);
}
}  // namespace

TEST(FrictionLaws, YigongPresetIsEquation8) {
    const auto law = preset("yigong");
    // By hand: d = 0.5 m, V = 1 m/s, sigma = 1 MPa: D_c = 0.52 + 2.5 = 3.02 m, the exponent
    // ln(0.05) x 0.5 / 3.02 = -0.49598, mu = 0.1 + 0.54 x 0.60897 = 0.42884.
    EXPECT_NEAR(friction::mu(law, 0.5, 1.0, 1e6), 0.42884, 1e-4);
    // d = 1 m, V = 5 m/s, sigma = 2 MPa: D_c = 0.52 x 0.25873 + 2.5 x 0.46652 = 1.3008 m, mu = 0.15398.
    EXPECT_NEAR(friction::mu(law, 1.0, 5.0, 2e6), 0.15398, 1e-4);
    // Against libm in double: the law's exp and log are single precision (fast_math.hpp), so
    // within 1e-6 of a mu of order 0.1-0.6.
    for (double d : {0.0, 0.1, 1.0, 10.0, 100.0})
        for (double v : {0.01, 0.5, 3.0, 30.0})
            for (double s : {0.05, 0.5, 2.0, 20.0}) EXPECT_NEAR(friction::mu(law, d, v, s * 1e6), eq8(d, v, s), 1e-6) << d << " " << v << " " << s;
    // From the peak 0.64 to the steady 0.1.
    EXPECT_DOUBLE_EQ(friction::mu(law, 0, 1, 1e6), 0.64);
    EXPECT_NEAR(friction::mu(law, 1e4, 1, 1e6), 0.1, 1e-6);
}

TEST(FrictionLaws, YigongFullIsEquations6And7CappedAtThePeak) {
    const auto law = preset("yigong_full");
    for (double d : {0.0, 0.3, 3.0, 30.0})
        for (double v : {0.5, 3.0, 30.0})
            for (double s : {1.0, 2.0, 20.0}) {
                const double ss = 0.10 + 0.64 * (std::exp(-6.4 * v) + std::exp(-1.6 * s));
                if (ss > 0.64) continue;  // below: capped
                EXPECT_NEAR(friction::mu(law, d, v, s * 1e6), eq1_6_7(d, v, s), 1e-6);
            }
    // At low V and sigma Eq. 6 exceeds the peak (0.1 + 0.64 x (1 + 1) = 1.38 at rest): capped,
    // the law neither strengthens with slip nor exceeds mu_p.
    for (double d : {0.0, 1.0, 100.0}) EXPECT_DOUBLE_EQ(friction::mu(law, d, 0.01, 0.01e6), 0.64);
}

TEST(FrictionLaws, EveryLawIsFiniteAtTheEdgesOfItsDomain) {
    std::vector<friction::FrictionLaw> laws{preset("yigong"),          preset("yigong_full"),
                                            friction::Constant{0.4},   friction::VelocityWeakening{},
                                            friction::SlipWeakening{}, friction::SlipWeakening{0.6, 0.1, 1.0, true}};
    friction::Mizoguchi no_terms;  // D_c = 0: instant weakening
    no_terms.dc_a = no_terms.dc_c = 0;
    laws.push_back(no_terms);
    const double big = 1e12;
    for (const auto& law : laws)
        for (double d : {0.0, 1e-300, 1.0, -2.0, big})
            for (double v : {0.0, 1e-300, 1.0, -3.0, big})
                for (double s : {0.0, 1e-300, 1e6, -1e6, big}) {
                    const double m = friction::mu(law, d, v, s);
                    EXPECT_TRUE(std::isfinite(m)) << friction::describe(law) << " at d " << d << " v " << v << " sigma " << s;
                    EXPECT_GE(m, 0);
                    EXPECT_LE(m, 0.64 + 1e-12);
                }
    // The limits: Eq. 8 at rest or without normal stress does not weaken (D_c infinite).
    EXPECT_DOUBLE_EQ(friction::mu(laws[0], 5.0, 0.0, 1e6), 0.64);
    EXPECT_DOUBLE_EQ(friction::mu(laws[0], 5.0, 1.0, 0.0), 0.64);
    EXPECT_DOUBLE_EQ(friction::mu(no_terms, 1e-9, 1.0, 1e6), no_terms.steady(1.0, 1.0));
    EXPECT_DOUBLE_EQ(friction::mu(friction::VelocityWeakening{}, 0, 0, 0), 0.6);
    EXPECT_NEAR(friction::mu(friction::VelocityWeakening{}, 0, 1.0, 0), 0.35, 1e-12);  // 0.1 + 0.5 / 2
    EXPECT_DOUBLE_EQ(friction::mu(friction::SlipWeakening{}, 0.5, 0, 0), 0.35);        // linear, half way
    EXPECT_DOUBLE_EQ(friction::mu(friction::SlipWeakening{}, 2.0, 0, 0), 0.1);
}

TEST(FrictionLaws, CommandPrintsMuOrACsv) {
    const auto dir = test::temp_dir("friction_cli");
    ASSERT_EQ(test::run_cli("friction yigong --d 0.5 --v 1 --sigma 1", dir / "one.txt"), 0);
    EXPECT_NEAR(std::stod(test::read_file(dir / "one.txt")), eq8(0.5, 1, 1), 1e-5);
    ASSERT_EQ(test::run_cli("friction yigong --d 0.5 --v 1 --sigma \"1000 kPa\"", dir / "unit.txt"), 0);
    EXPECT_EQ(test::read_file(dir / "unit.txt"), test::read_file(dir / "one.txt"));
    ASSERT_EQ(test::run_cli("friction yigong_full --d 0:2:0.5 --v 1 --sigma 2", dir / "table.txt"), 0);
    const std::string csv = test::read_file(dir / "table.txt");
    EXPECT_EQ(csv.substr(0, csv.find('\n')), "d,v,sigma,mu");
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 6);  // header + d = 0, 0.5, 1, 1.5, 2
    EXPECT_NE(csv.find("\n1,1,2,"), std::string::npos) << csv;
    EXPECT_EQ(test::run_cli("friction nope", dir / "bad.txt"), 2);
    EXPECT_NE(test::read_file(dir / "bad.txt").find("no friction law preset named \"nope\""), std::string::npos);
    EXPECT_EQ(test::run_cli("friction yigong --d 2:1:0.5", dir / "range.txt"), 2);
}

TEST(FrictionLaws, Equation8ShortcutGivesTheSameBits) {
    // The particle pass evaluates Eq. 8 without its (zero) steady-state exponentials.
    const auto m = std::get<friction::Mizoguchi>(preset("yigong"));
    ASSERT_TRUE(m.steady_is_constant());
    EXPECT_FALSE(std::get<friction::Mizoguchi>(preset("yigong_full")).steady_is_constant());
    for (double d : {0.0, 0.01, 0.5, 3.0, 40.0})
        for (double v : {0.0, 0.05, 1.0, 30.0})
            for (double s : {0.0, 1e4, 1.5e6, 2e7}) EXPECT_EQ(m.mu<true>(d, v, s), m.mu(d, v, s)) << d << " " << v << " " << s;
}

TEST(FrictionLaws, FloatInputsAgreeWithDoubleWithinFloatPrecision) {
    // The contact-mode batch evaluates the laws with float inputs (Mizoguchi then computes in
    // float throughout). Its transcendentals are float either way, so the two may differ by
    // the rounding of the inputs and of the final combination: a few 1e-7, far below the 1e-3
    // that separates the laws' curves in seed 001's Fig. 7. At the domain's limits (d = 0,
    // V = 0, sigma = 0) the float path must be as finite as the double one.
    for (const char* name : {"yigong", "yigong_full"}) {
        const auto m = std::get<friction::Mizoguchi>(preset(name));
        for (double d : {0.0, 1e-7, 0.01, 0.5, 3.0, 40.0})
            for (double v : {0.0, 1e-9, 0.05, 1.0, 30.0})
                for (double s : {0.0, 1.0, 1e4, 1.5e6, 2e7}) {
                    const Real in_float = m.mu(static_cast<float>(d), static_cast<float>(v), static_cast<float>(s));
                    ASSERT_TRUE(std::isfinite(in_float)) << name << " " << d << " " << v << " " << s;
                    EXPECT_NEAR(in_float, m.mu(d, v, s), 1e-6) << name << " " << d << " " << v << " " << s;
                    if (m.steady_is_constant()) {
                        const Real shortcut = m.mu<true>(static_cast<float>(d), static_cast<float>(v), static_cast<float>(s));
                        EXPECT_EQ(shortcut, in_float);
                    }
                }
    }
}

TEST(FrictionLaws, FastExpAndLogAreWithinFourUlp) {
    // The laws' single-precision exp and log (friction/fast_math.hpp) against the C library in
    // float, across the range.
    auto ulps = [](float a, float b) {
        if (a == b) return 0.0;
        return static_cast<double>(std::fabs(a - b)) / (std::nextafter(std::fabs(b), INFINITY) - std::fabs(b));
    };
    double worst_exp = 0, worst_log = 0;
    for (float x = -86.9f; x < 88; x += 0.0012345f) worst_exp = std::max(worst_exp, ulps(friction::exp_fast(x), std::exp(x)));
    for (float x = -1e-3f; x < 1e-3f; x += 1.234567e-7f) worst_exp = std::max(worst_exp, ulps(friction::exp_fast(x), std::exp(x)));
    for (float x = 1.2e-38f; x < 3e38f; x *= 1.0012345f) worst_log = std::max(worst_log, ulps(friction::log_fast(x), std::log(x)));
    for (float x = 0.9f; x < 1.1f; x += 1.234567e-6f) worst_log = std::max(worst_log, ulps(friction::log_fast(x), std::log(x)));
    EXPECT_LE(worst_exp, 4) << "exp";
    EXPECT_LE(worst_log, 4) << "log";
    // The edges.
    const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(friction::exp_fast(0.0f), 1.0f);
    EXPECT_EQ(friction::exp_fast(-100.0f), 0.0f);
    EXPECT_EQ(friction::exp_fast(-inf), 0.0f);
    EXPECT_EQ(friction::exp_fast(100.0f), inf);
    EXPECT_EQ(friction::exp_fast(inf), inf);
    EXPECT_TRUE(std::isnan(friction::exp_fast(nan)));
    EXPECT_EQ(friction::log_fast(1.0f), 0.0f);
    EXPECT_EQ(friction::log_fast(0.0f), -inf);
    EXPECT_EQ(friction::log_fast(inf), inf);
    EXPECT_TRUE(std::isnan(friction::log_fast(-1.0f)));
    EXPECT_TRUE(std::isnan(friction::log_fast(nan)));
}

TEST(FrictionLaws, CommandPlotsMuAgainstSlip) {
    const auto dir = test::temp_dir("friction_plot");
    const auto png = dir / "yigong.png";
    const int rc = test::run_cli("friction yigong --plot " + png.string(), dir / "log.txt");
    if (rc != 0 && test::read_file(dir / "log.txt").find("need python3 with matplotlib") != std::string::npos)
        GTEST_SKIP() << "no matplotlib here (scripts/install-deps.sh installs python3-matplotlib)";
    ASSERT_EQ(rc, 0) << test::read_file(dir / "log.txt");
    const std::string image = test::read_file(png);
    ASSERT_GT(image.size(), 10000u);
    EXPECT_EQ(image.substr(1, 3), "PNG");
    // Too many curves is refused before anything is drawn.
    EXPECT_EQ(test::run_cli("friction yigong --plot " + (dir / "many.png").string() + " --v 1:30:1 --sigma 1:3:1", dir / "many.txt"), 2);
    EXPECT_FALSE(std::filesystem::exists(dir / "many.png"));
}

TEST(FrictionLaws, ScenarioTablesDefineLawsTheCommandReads) {
    const auto dir = test::temp_dir("friction_table");
    std::ofstream(dir / "laws.toml") << R"(
[simulation]
duration = 1
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
[[particle]]
position = [0, 0, 0]
radius = 0.1
material = "rock"
[[friction_law]]
name = "eq8"
law = "yigong"
[[friction_law]]
name = "softer"
law = "mizoguchi"
mu_p = 0.5
sigma_c = "2 MPa"
[[friction_law]]
name = "lucas"
law = "velocity_weakening"
mu_s = 0.6
mu_w = 0.2
v_w = "2 m/s"
[[friction_law]]
name = "slip"
law = "slip_weakening"
mu_s = 0.6
mu_d = 0.2
d_c = "50 cm"
shape = "exponential"
)";
    const auto sc = scenario::parse_scenario_file(dir / "laws.toml");
    ASSERT_EQ(sc.friction_laws.size(), 4u);
    EXPECT_NEAR(friction::mu(sc.friction_laws[0].model.law, 0.5, 1, 1e6), eq8(0.5, 1, 1), 1e-6);
    const auto& m = std::get<friction::Mizoguchi>(sc.friction_laws[1].model.law);
    EXPECT_DOUBLE_EQ(m.mu_p, 0.5);
    EXPECT_DOUBLE_EQ(m.sigma_c, 2.0);  // kept in MPa
    EXPECT_DOUBLE_EQ(m.v_c, 1 / 6.4);  // the rest from yigong_full
    EXPECT_NEAR(friction::mu(sc.friction_laws[2].model.law, 0, 2.0, 0), 0.4, 1e-12);
    EXPECT_NEAR(friction::mu(sc.friction_laws[3].model.law, 0.5, 0, 0), 0.2 + 0.4 * std::exp(-1.0), 1e-6);
    ASSERT_EQ(test::run_cli("friction " + (dir / "laws.toml").string() + ":eq8 --d 0.5 --v 1 --sigma 1", dir / "out.txt"), 0)
        << test::read_file(dir / "out.txt");
    EXPECT_NEAR(std::stod(test::read_file(dir / "out.txt")), eq8(0.5, 1, 1), 1e-5);
    EXPECT_EQ(test::run_cli("friction " + (dir / "laws.toml").string() + ":nope", dir / "bad.txt"), 2);
    EXPECT_NE(test::read_file(dir / "bad.txt").find("no [[friction_law]] named \"nope\"; the scenario has: eq8, softer, lucas, slip"),
              std::string::npos)
        << test::read_file(dir / "bad.txt");
    // A bad constant names its key.
    std::ofstream(dir / "bad.toml")
        << "[simulation]\nduration = 1\n[[material]]\nname = \"r\"\ndensity = 1\nnormal_stiffness = 1\n"
           "[[particle]]\nposition = [0, 0, 0]\nradius = 1\nmaterial = \"r\"\n[[friction_law]]\nlaw = \"velocity_weakening\"\nv_w = 0\n";
    try {
        scenario::parse_scenario_file(dir / "bad.toml");
        ADD_FAILURE() << "v_w = 0 accepted";
    } catch (const InputError& e) { EXPECT_NE(std::string(e.what()).find("friction_law[0].v_w"), std::string::npos) << e.what(); }
    std::ofstream(dir / "bad2.toml")
        << "[simulation]\nduration = 1\n[[material]]\nname = \"r\"\ndensity = 1\nnormal_stiffness = 1\n"
           "[[particle]]\nposition = [0, 0, 0]\nradius = 1\nmaterial = \"r\"\n[[friction_law]]\nlaw = \"yigong_full\"\nsigma_c = -1\n";
    try {
        scenario::parse_scenario_file(dir / "bad2.toml");
        ADD_FAILURE() << "sigma_c = -1 accepted";
    } catch (const InputError& e) { EXPECT_NE(std::string(e.what()).find("friction_law[0].sigma_c: -1 is negative"), std::string::npos) << e.what(); }
}
