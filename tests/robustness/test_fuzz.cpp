// Mutating the shipped scenarios as a fuzzer would, and the inputs that used to hang or take the
// machine's memory (issue 17, items 9 and 12): `talus check` answers every mutant with exit code
// 0 or 2, and a run of those it accepts ends by itself or on SIGTERM.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <functional>
#include <random>
#include <set>
#include <sstream>
#include <toml++/toml.h>
#include <variant>

#include "talus/scenario/default_scenario.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace talus;

namespace {

using Step = std::variant<std::string, std::size_t>;  // a key in a table, an index in an array
using Path = std::vector<Step>;

struct Mutation {
    Path path;
    int op = 0;  // which change (see mutate)
    std::string describe;
};

void collect(const toml::node& n, Path& path, std::vector<Path>& out) {
    out.push_back(path);
    if (const toml::table* t = n.as_table()) {
        for (auto&& [k, v] : *t) {
            path.emplace_back(std::string(k.str()));
            collect(v, path, out);
            path.pop_back();
        }
    } else if (const toml::array* a = n.as_array()) {
        for (std::size_t i = 0; i < a->size(); ++i) {
            path.emplace_back(i);
            collect(*a->get(i), path, out);
            path.pop_back();
        }
    }
}

std::string path_text(const Path& p) {
    std::string s;
    for (const Step& step : p) {
        if (const auto* k = std::get_if<std::string>(&step))
            s += (s.empty() ? "" : ".") + *k;
        else
            s += fmt::format("[{}]", std::get<std::size_t>(step));
    }
    return s;
}

/// The changes a fuzzer tries on a value of each type: limits of the doubles, zero, signs,
/// scale slips of a million, unit typos, missing keys, empty and extended arrays.
std::vector<std::function<void(toml::node&, toml::node* parent, const Step& where)>> operations() {
    using Op = std::function<void(toml::node&, toml::node*, const Step&)>;
    auto set = [](toml::node* parent, const Step& where, auto value) {
        if (auto* t = parent->as_table())
            t->insert_or_assign(std::get<std::string>(where), value);
        else if (auto* a = parent->as_array())
            a->replace(a->cbegin() + static_cast<std::ptrdiff_t>(std::get<std::size_t>(where)), value);
    };
    std::vector<Op> ops;
    for (double x : {0.0, -1.0, 1e308, -1e308, 1e-300, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()})
        ops.push_back([=](toml::node& n, toml::node* parent, const Step& w) {
            if (n.is_number()) set(parent, w, x);
        });
    for (double scale : {1e6, 1e-6})
        ops.push_back([=](toml::node& n, toml::node* parent, const Step& w) {
            if (n.is_number())
                set(parent, w, n.value<double>().value_or(1) * scale);
            else if (auto s = n.value<std::string>()) {
                std::istringstream in(*s);
                double v = 0;
                std::string unit;
                if (in >> v && std::getline(in, unit)) set(parent, w, fmt::format("{:g}{}", v * scale, unit));  // "2 m" -> "2e-06 m"
            }
        });
    ops.push_back([=](toml::node& n, toml::node* parent, const Step& w) {
        if (n.is_integer()) set(parent, w, std::numeric_limits<std::int64_t>::max());
    });
    for (const char* text : {"", "furlongs", "1e308 m", "-3 m", "nan m", "2 mm/s"})
        ops.push_back([=](toml::node& n, toml::node* parent, const Step& w) {
            if (n.is_string() || n.is_number()) set(parent, w, std::string(text));
        });
    ops.push_back([=](toml::node& n, toml::node* parent, const Step& w) {  // a typo: the last letter dropped
        if (auto s = n.value<std::string>(); s && n.is_string() && !s->empty()) set(parent, w, s->substr(0, s->size() - 1));
    });
    ops.push_back([=](toml::node& n, toml::node* parent, const Step& w) {
        if (auto b = n.value<bool>(); b && n.is_boolean()) set(parent, w, !*b);
    });
    ops.push_back([=](toml::node&, toml::node* parent, const Step& w) {  // the key left out
        if (auto* t = parent->as_table()) t->erase(std::get<std::string>(w));
    });
    ops.push_back([=](toml::node& n, toml::node*, const Step&) {  // an array one shorter, or one longer
        if (auto* a = n.as_array(); a && !a->empty()) a->pop_back();
    });
    ops.push_back([=](toml::node& n, toml::node*, const Step&) {
        if (auto* a = n.as_array(); a && !a->empty()) a->push_back(*a->get(0));
    });
    return ops;
}

toml::node* at(toml::node* root, const Path& path, std::size_t upto) {
    toml::node* n = root;
    for (std::size_t k = 0; k < upto && n; ++k) {
        if (const auto* key = std::get_if<std::string>(&path[k]))
            n = n->as_table() ? n->as_table()->get(*key) : nullptr;
        else
            n = n->as_array() ? n->as_array()->get(std::get<std::size_t>(path[k])) : nullptr;
    }
    return n;
}

/// Up to `count` distinct mutants of `text`, chosen by a seeded shuffle; each is the TOML text
/// and what was changed.
std::vector<std::pair<std::string, std::string>> mutants(const std::string& text, std::size_t count, unsigned seed) {
    const toml::table original = toml::parse(text);
    std::vector<Path> paths;
    Path p;
    collect(original, p, paths);
    paths.erase(paths.begin());  // the root itself
    const auto ops = operations();
    std::vector<std::pair<std::size_t, std::size_t>> candidates;
    for (std::size_t i = 0; i < paths.size(); ++i)
        for (std::size_t o = 0; o < ops.size(); ++o) candidates.push_back({i, o});
    std::mt19937 rng(seed);
    std::shuffle(candidates.begin(), candidates.end(), rng);
    std::vector<std::pair<std::string, std::string>> out;
    std::set<std::string> seen;
    std::ostringstream base;
    base << original;
    for (const auto& [i, o] : candidates) {
        if (out.size() == count) break;
        toml::table copy = original;
        toml::node* parent = at(&copy, paths[i], paths[i].size() - 1);
        toml::node* node = at(&copy, paths[i], paths[i].size());
        if (!parent || !node) continue;
        ops[o](*node, parent, paths[i].back());
        std::ostringstream os;
        os << copy;
        if (os.str() == base.str() || !seen.insert(os.str()).second) continue;  // the op did not apply
        out.push_back({os.str(), fmt::format("{} (change {})", path_text(paths[i]), o)});
    }
    return out;
}

/// Checks and, where check accepts it, runs each mutant; a run is sent SIGTERM after
/// `run_seconds` and must end within `grace` seconds of it.
void fuzz(const std::string& label, const std::string& text, const fs::path& base_dir, std::size_t count, unsigned seed, double run_seconds) {
    const auto dir = test::temp_dir("fuzz_" + label);
    // Relative paths in the scenario (rasters, polygons) resolve from where it lives.
    int accepted = 0, refused = 0;
    const auto list = mutants(text, count, seed);
    ASSERT_GE(list.size(), count / 2) << "too few mutants";
    for (std::size_t k = 0; k < list.size(); ++k) {
        const fs::path file = base_dir / fmt::format(".fuzz_{}_{}.toml", label, k);
        std::ofstream(file) << list[k].first;
        struct Remove {
            fs::path f;
            ~Remove() { fs::remove(f); }
        } remove{file};
        const std::string what = fmt::format("mutant {} of {}: {}", k, label, list[k].second);
        // A memory limit, so that a mutant that allocated without bound fails here, not the machine.
        const auto limits = test::memory_limit(6ULL << 30);
        test::Process check({"-q", "check", file.string()}, dir / "check.log", limits);
        if (!check.wait_for(120)) {
            check.signal(SIGKILL);
            ADD_FAILURE() << what << ": `talus check` still running after 120 s";
            continue;
        }
        const std::string check_log = test::read_file(dir / "check.log");
        EXPECT_TRUE(check.exit_code() == 0 || check.exit_code() == 2)
            << what << ": check exit " << check.exit_code() << " signal " << check.signal_number() << "\n"
            << check_log;
        if (check.exit_code() == 2) {
            ++refused;
            EXPECT_NE(check_log.find("error: "), std::string::npos) << what << "\n" << check_log;
            continue;
        }
        ++accepted;
        const fs::path out = dir / "out";
        fs::remove_all(out);
        test::Process run({"-q", "run", "--no-progress", "--out", out.string(), file.string()}, dir / "run.log", limits);
        if (!run.wait_for(run_seconds)) {
            run.signal(SIGTERM);
            if (!run.wait_for(30)) {
                run.signal(SIGKILL);
                ADD_FAILURE() << what << ": the run did not stop within 30 s of SIGTERM\n" << test::read_file(dir / "run.log");
                continue;
            }
        }
        const int rc = run.exit_code();
        EXPECT_TRUE(rc == 0 || rc == 2 || rc == 3 || rc == 130) << what << ": run exit " << rc << " signal " << run.signal_number() << "\n"
                                                                << test::read_file(dir / "run.log");
    }
    std::printf("%s: %zu mutants, %d accepted by check, %d refused\n", label.c_str(), list.size(), accepted, refused);
}

}  // namespace

TEST(Fuzz, MutantsOfTheDefaultScenarioCheckCleanlyAndStopOnSigterm) {
    fuzz("default", scenario::embedded_scenario_text(), test::temp_dir("fuzz_default_base"), 40, 17, 1.5);
}

TEST(Fuzz, LongMutantsOfTheShippedScenarios) {
    fuzz("default_long", scenario::embedded_scenario_text(), test::temp_dir("fuzz_default_long_base"), 300, 1017, 3);
    // A copy of the example, so that mutants (and their rasters, by relative path) live apart from the sources.
    const fs::path retro = test::temp_dir("fuzz_retrogressive_base");
    fs::copy(fs::path(TALUS_SOURCE_DIR) / "examples" / "retrogressive", retro, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    fuzz("retrogressive", test::read_file(retro / "scenario.toml"), retro, 60, 2017, 3);
}

namespace {

std::string default_with(const std::string& from, const std::string& to) {
    std::string text = scenario::embedded_scenario_text();
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
}

int line_of(const std::string& text, const std::string& part) {
    return static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(text.find(part)), '\n')) + 1;
}

}  // namespace

TEST(Robustness, NonFiniteDerivedValuesAreLocatedErrors) {
    // density = 1e308 passed the parser and gave dt = inf: the run hung in stage 2, deaf to SIGTERM.
    const auto dir = test::temp_dir("robust_nonfinite");
    const std::string dense = default_with("density          = 2600", "density          = 1e308");
    std::ofstream(dir / "d.toml") << dense;
    EXPECT_EQ(test::run_cli("check " + (dir / "d.toml").string(), dir / "d.log"), 2);
    const std::string log = test::read_file(dir / "d.log");
    EXPECT_NE(log.find(fmt::format("d.toml:{}:20: material[0].density: 1e+308 kg/m3 gives a particle of radius 1.5 m a mass of inf kg",
                                   line_of(dense, "1e308"))),
              std::string::npos)
        << log;
    // Stiffnesses whose springs in series overflow: 1e308 x 1e308 / 2e308 is not a number.
    std::ofstream(dir / "k.toml") << default_with("1.44e11         # N/m per ball", "1e308         # N/m per ball");
    EXPECT_EQ(test::run_cli("check " + (dir / "k.toml").string(), dir / "k.log"), 2);
    EXPECT_NE(test::read_file(dir / "k.log").find("material[0].normal_stiffness: the contact of \"rock\" and \"rock\" gets a normal stiffness of"),
              std::string::npos)
        << test::read_file(dir / "k.log");
}

TEST(Robustness, AnOutputIntervalBelowTheStepIsRaisedToIt) {
    // every = 1e-300 passed and the run hung before its first step (the next frame time never moved).
    const auto dir = test::temp_dir("robust_every");
    std::ofstream(dir / "e.toml") << default_with("every  = \"1 s\"", "every  = 1e-300");
    test::Process p({"run", "--no-progress", "--stop-at", "0.003", "--out", (dir / "out").string(), (dir / "e.toml").string()}, dir / "e.log");
    ASSERT_TRUE(p.wait_for(60)) << test::read_file(dir / "e.log");
    EXPECT_EQ(p.exit_code(), 0) << test::read_file(dir / "e.log");
    EXPECT_NE(test::read_file(dir / "e.log").find("output.every = 1e-300 s is below the time step"), std::string::npos)
        << test::read_file(dir / "e.log");
    // A frame a step, and the first one.
    const std::string pvd = test::read_file(dir / "out" / "frames.pvd");
    const long steps = test::read_json(dir / "out" / "summary.json")["steps"];
    EXPECT_GT(steps, 20);
    EXPECT_EQ(std::count(pvd.begin(), pvd.end(), '\n'), 5 + steps + 1);  // 5 lines of XML around one line a frame
}

TEST(Robustness, ATypoedRadiusIsRefusedBeforeAnythingIsAllocated) {
    // radius = "0.02 m" for "2 m": 10^8 particles. `talus check` allocated until it died.
    const auto dir = test::temp_dir("robust_radius");
    const std::string typo = default_with("radius = \"1.5 m\"", "radius = \"0.02 m\"");
    std::ofstream(dir / "r.toml") << typo;
    test::Process p({"check", (dir / "r.toml").string()}, dir / "r.log", test::memory_limit(2ULL << 30));
    ASSERT_TRUE(p.wait_for(30)) << "still allocating after 30 s";
    const std::string log = test::read_file(dir / "r.log");
    EXPECT_EQ(p.exit_code(), 2) << log;
    EXPECT_NE(log.find(fmt::format("r.toml:{}:", line_of(typo, "0.02 m"))), std::string::npos) << log;
    EXPECT_NE(log.find("body[0].fill.radius: body \"slab\" would be filled with about 3.58e+08 particles"), std::string::npos) << log;
    EXPECT_NE(log.find("of memory available"), std::string::npos) << log;
    // simulation.max_particles bounds the scene even where memory would hold it.
    std::ofstream(dir / "m.toml") << default_with("seed      = 1", "seed      = 1\nmax_particles = 500");
    EXPECT_EQ(test::run_cli("check " + (dir / "m.toml").string(), dir / "m.log"), 2);
    EXPECT_NE(test::read_file(dir / "m.log").find("more than simulation.max_particles = 500"), std::string::npos) << test::read_file(dir / "m.log");
}

TEST(Robustness, SigtermWhileTheSceneIsBuiltStopsWithNothingWritten) {
    // A fill-and-remove deposit of ~40,000 spheres settles for minutes: SIGTERM must stop it.
    const auto dir = test::temp_dir("robust_build_term");
    std::ofstream(dir / "s.toml") << R"(
[simulation]
duration = "1 s"
[output]
dir = "out"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e7
[[body]]
name = "pile"
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [6, 6, 3] }
fill = { kind = "deposit", radius_min = 0.06, radius_max = 0.08 }
)";
    test::Process p({"run", "--no-progress", (dir / "s.toml").string()}, dir / "s.log");
    EXPECT_FALSE(p.wait_for(2)) << test::read_file(dir / "s.log");
    p.signal(SIGTERM);
    ASSERT_TRUE(p.wait_for(20)) << "still building 20 s after SIGTERM";
    EXPECT_EQ(p.exit_code(), 130) << test::read_file(dir / "s.log");
    EXPECT_NE(test::read_file(dir / "s.log").find("nothing was written"), std::string::npos) << test::read_file(dir / "s.log");
    EXPECT_FALSE(fs::exists(dir / "out"));
}
