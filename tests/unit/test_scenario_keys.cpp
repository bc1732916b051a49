// The scenario's declared keys (scenario/keys.cpp) are the one list: the parser reads through
// them, the reference in docs/scenario.md is generated from them, and the resolved scenario
// uses their names. These tests hold the three together.
#include <gtest/gtest.h>

#include <algorithm>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "talus/core/error.hpp"
#include "talus/scenario/build.hpp"
#include "talus/scenario/default_scenario.hpp"
#include "talus/scenario/keys.hpp"
#include "talus/scenario/resolved.hpp"
#include "talus/scenario/scenario.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

std::string read(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

std::string first_error(const std::string& text) {
    try {
        scenario::parse_scenario_text(text, "t.toml", ".");
    } catch (const InputError& e) { return e.diagnostics().front().format(); }
    return "";
}

const char* minimal = R"(
[simulation]
duration = 1.0
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e7
[[body]]
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [1, 1, 1] }
fill = { kind = "random", radius_min = 0.1, radius_max = 0.12 }
)";

}  // namespace

TEST(ScenarioKeys, TheReferenceInTheDocsIsTheDeclaredOne) {
    const std::string doc = read(std::string(TALUS_SOURCE_DIR) + "/docs/scenario.md");
    ASSERT_FALSE(doc.empty());
    const std::regex block(R"(<!-- keys: (\S+) -->\n([\s\S]*?)<!-- end keys -->)");
    std::set<std::string> documented;
    for (auto it = std::sregex_iterator(doc.begin(), doc.end(), block); it != std::sregex_iterator(); ++it) {
        const std::string table = (*it)[1];
        documented.insert(table);
        EXPECT_EQ((*it)[2].str(), scenario::key_reference(table))
            << "docs/scenario.md's keys of [" << table << "] differ from scenario/keys.cpp: run scripts/update_key_reference.py";
    }
    for (const auto& t : scenario::key_tables()) EXPECT_TRUE(documented.count(t.path)) << "[" << t.path << "] has no key table in docs/scenario.md";
}

TEST(ScenarioKeys, EveryKeyHasAMeaningAndOneDeclaration) {
    for (const auto& t : scenario::key_tables()) {
        std::set<std::string> names;
        for (const auto& k : t.keys) {
            EXPECT_FALSE(k.meaning.empty()) << t.path << "." << k.name;
            EXPECT_TRUE(names.insert(k.name).second) << t.path << "." << k.name << " is declared twice";
            if (k.type == KeyType::choice) { EXPECT_FALSE(k.choices.empty()) << t.path << "." << k.name; }
            // A default text is one the key may take (the parser returns it for a missing key).
            if (k.type == KeyType::choice && k.text_fallback) {
                EXPECT_NE(std::find(k.choices.begin(), k.choices.end(), *k.text_fallback), k.choices.end()) << t.path << "." << k.name;
            }
        }
    }
}

TEST(ScenarioKeys, DeclaredDefaultsAreTheParsersDefaults) {
    const auto sc = scenario::parse_scenario_text(minimal, "t.toml", ".");
    auto fallback = [](const char* table, const char* key) {
        for (const auto& k : scenario::keys_of(table))
            if (k.name == key) return *k.fallback;
        ADD_FAILURE() << table << "." << key << " not declared";
        return 0.0;
    };
    EXPECT_EQ(sc.simulation.dt_safety, fallback("simulation", "dt_safety"));
    EXPECT_EQ(sc.simulation.max_particles, fallback("simulation", "max_particles"));
    EXPECT_EQ(sc.materials[0].friction, fallback("material", "friction"));
    EXPECT_EQ(sc.materials[0].local_damping, fallback("material", "local_damping"));
    EXPECT_EQ(sc.bodies[0].fill.porosity, fallback("fill", "porosity"));
    EXPECT_EQ(sc.bodies[0].fill.local_damping, fallback("fill", "local_damping"));
    EXPECT_EQ(sc.checkpoint.keep, fallback("checkpoint", "keep"));
    // Texts: declared once, as the shown default, and read from there.
    auto text = [](const char* table, const char* key) {
        for (const auto& k : scenario::keys_of(table))
            if (k.name == key && k.text_fallback) return *k.text_fallback;
        ADD_FAILURE() << table << "." << key << " has no declared default text";
        return std::string();
    };
    EXPECT_EQ(text("material", "contact_model"), "linear");
    EXPECT_EQ(sc.materials[0].contact_model, 0);
    EXPECT_EQ(sc.simulation.method, text("simulation", "method"));
    EXPECT_EQ(sc.output.dir, text("output", "dir"));
}

TEST(ScenarioKeys, BoundsAndHintsComeFromTheDeclaration) {
    // The declared bounds' words are the error's, and a typo is matched against every declared
    // key of its table, not only the keys this scenario happened to give.
    std::string bad = minimal;
    bad.replace(bad.find("duration = 1.0"), 14, "duration = 1.0\ndt_safety = 1.5");
    EXPECT_NE(first_error(bad).find("a safety factor in (0, 1]"), std::string::npos) << first_error(bad);
    std::string typo = minimal;
    typo.replace(typo.find("duration = 1.0"), 14, "duration = 1.0\nmax_particle = 10");
    EXPECT_NE(first_error(typo).find("did you mean \"max_particles\""), std::string::npos) << first_error(typo);
}

TEST(ScenarioKeys, TheResolvedScenarioUsesOnlyDeclaredNames) {
    const auto sc = scenario::parse_scenario_text(scenario::embedded_scenario_text(), "<embedded>", ".");
    const auto built = scenario::build_simulation(sc, 1);
    const std::string resolved = scenario::resolved_scenario_toml(sc, built);  // checks its names itself
    EXPECT_NO_THROW(scenario::check_declared(toml::parse(resolved)));
    EXPECT_THROW(scenario::check_declared(toml::parse("[simulation]\ntime_step = 1\n")), std::logic_error);
    EXPECT_THROW(scenario::check_declared(toml::parse("[[body]]\nregion = { kind = \"box\", corner = [0, 0, 0] }\n")), std::logic_error);
}

TEST(ScenarioKeys, TheKeysCommandPrintsATableOrRefusesAnUnknownOne) {
    const auto dir = test::temp_dir("keys_command");
    EXPECT_EQ(test::run_cli("keys fill", dir / "ok.txt"), 0);
    const std::string ok = test::read_file(dir / "ok.txt");
    EXPECT_NE(ok.find("| `porosity` | `0.4` |"), std::string::npos) << ok;
    EXPECT_EQ(test::run_cli("keys fil", dir / "bad.txt"), 2);
    const std::string bad = test::read_file(dir / "bad.txt");
    EXPECT_NE(bad.find("did you mean \"fill\""), std::string::npos) << bad;
}

TEST(ScenarioKeys, ADurationBesideStagesIsReportedOnceNotAlsoAsUnknown) {
    std::string staged = minimal;
    staged += "[[stage]]\nduration = 1.0\n";
    try {
        scenario::parse_scenario_text(staged, "t.toml", ".");
        FAIL() << "a simulation.duration beside [[stage]] tables is an error";
    } catch (const InputError& e) {
        ASSERT_EQ(e.diagnostics().size(), 1u) << e.diagnostics().back().format();
        EXPECT_NE(e.diagnostics()[0].format().find("is given together with [[stage]] tables"), std::string::npos);
    }
}

TEST(ScenarioKeys, AKeyOfAnotherLawSaysSoInsteadOfSuggestingItself) {
    std::string text = minimal;
    text += "[[friction_law]]\nname = \"c\"\nlaw = \"constant\"\nmu = 0.3\nmu_s = 0.6\n";
    const std::string e = first_error(text);
    EXPECT_NE(e.find("friction_law[0].mu_s: does not apply here"), std::string::npos) << e;
    EXPECT_EQ(e.find("did you mean \"mu_s\""), std::string::npos) << e;
    EXPECT_NE(e.find("mu"), std::string::npos) << e;
}
