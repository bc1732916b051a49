// Micro-benchmarks: cost of one contact-law evaluation, of whole DEM steps on a settling
// column (per particle-step), of a bonded block against the same block unbonded, and of sphere-terrain contact queries and steps on heightfields
// of 10^4 to 10^6 facets. Run: build/bench/talus_micro_bench
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "talus/core/rng.hpp"
#include "talus/dem/linear_contact.hpp"
#include "talus/dem/solver.hpp"
#include "talus/geometry/triangle.hpp"
#include "talus/terrain/heightfield.hpp"
#include "talus/scenario/build.hpp"
#include "talus/scenario/scenario.hpp"

using namespace talus;

static void BM_LinearContact(benchmark::State& state) {
    dem::LinearContact::Params p;
    p.normal_stiffness = 2e4;
    p.shear_stiffness = 5714.3;
    p.friction = 0.5;
    p.normal_damping = 825.8;
    p.shear_damping = 412.9;
    p.damping_is_rate = true;
    p.slip_rule = state.range(0) ? dem::LinearContact::SlipRule::lammps : dem::LinearContact::SlipRule::pfc;
    Vec3 shear{1e-6, 0, 0};
    double overlap = 1e-5;
    for (auto _ : state) {
        auto r = dem::LinearContact::evaluate(p, overlap, Vec3{0, 0, 1}, -0.01, Vec3{0.01, 0.002, 0}, 5e-3, shear, 8e-5);
        benchmark::DoNotOptimize(r);
        overlap += 1e-12;
    }
}
BENCHMARK(BM_LinearContact)->Arg(0)->Arg(1);

/// The column collapse benchmark's glass beads and time step (bench/column_collapse).
static const std::string glass_beads = R"(
[simulation]
duration = "1 s"
dt = "8e-5 s"
[[material]]
name = "glass"
density = 2600
contact_normal_stiffness = 2e4
contact_shear_stiffness = 5714.285714
normal_damping_rate = 825.8156
shear_damping_rate = 412.9078
friction = 0.5
)";

static void BM_ColumnSteps(benchmark::State& state) {
    const auto sc = scenario::parse_scenario_text(glass_beads + R"([[wall]]
kind = "box"
min = [0, 0, 0]
max = [0.352, 0.44, 1]
material = "glass"
[[body]]
material = "glass"
region = { kind = "box", min = [0, 0, 0], max = [0.352, 0.44, 0.704] }
fill = { kind = "lattice", packing = "cubic", radius = 0.01, spacing = 0.022, jitter = 0.001, jitter_generator = "lcg64", jitter_seed = 12345 }
)",
                                                  "bench.toml", ".");
    auto sim = scenario::build_simulation(sc, static_cast<int>(state.range(0)));
    sim.solver.initialize();
    for (int k = 0; k < 1500; ++k) sim.solver.step();  // into the dense part of the settling
    for (auto _ : state) sim.solver.step();
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(sim.solver.particles.size()));
    state.counters["particle_steps_per_s"] = benchmark::Counter(
        static_cast<double>(state.iterations() * static_cast<std::int64_t>(sim.solver.particles.size())), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ColumnSteps)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

/// A resting hexagonal block of 4,000 touching spheres, bonded (arg 1) or not (arg 0): the
/// bonds' cost per particle-step next to the same packing's contacts alone.
static void BM_BondedBlockSteps(benchmark::State& state) {
    const bool bonded = state.range(0) != 0;
    const auto sc = scenario::parse_scenario_text(std::string(R"(
[simulation]
duration = "1 s"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e8
shear_stiffness = 5e7
friction = 0.5
normal_damping = 0.2
local_damping = 0.3
[[wall]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "rock"
[[body]]
name = "block"
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [4, 4, 1.7] }
fill = { kind = "lattice", packing = "hexagonal", radius = 0.1 }
)") + (bonded ? R"(
[[bond]]
groups = ["block"]
gap = 1e-6
normal_stiffness = "1e10 Pa/m"
shear_stiffness = "5e9 Pa/m"
tensile_strength = "10 MPa"
shear_strength = "10 MPa"
)"
              : ""),
                                                  "bench.toml", ".");
    auto sim = scenario::build_simulation(sc, static_cast<int>(state.range(1)));
    sim.solver.initialize();
    for (int k = 0; k < 200; ++k) sim.solver.step();
    for (auto _ : state) sim.solver.step();
    state.counters["particles"] = static_cast<double>(sim.solver.particles.size());
    state.counters["bonds"] = static_cast<double>(sim.solver.bonds.size());
    state.counters["particle_steps_per_s"] = benchmark::Counter(
        static_cast<double>(state.iterations() * static_cast<std::int64_t>(sim.solver.particles.size())), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BondedBlockSteps)->Args({0, 1})->Args({1, 1})->Args({0, 2})->Args({1, 2})->Unit(benchmark::kMillisecond)->UseRealTime();

/// The bonded-packing benchmarks' timing: a copy of the shared packing, bonded (arg 0 = 1) or
/// not, on arg 1 threads, 200 steps in, then one step an iteration.
static void step_packing(benchmark::State& state, const scenario::BuiltSimulation& packing, const scenario::Scenario& sc) {
    scenario::BuiltSimulation sim = packing;
    sim.solver.settings.threads = static_cast<int>(state.range(1));
    if (state.range(0) != 0) scenario::install_bonds_and_anchors(sim, sc);
    sim.solver.initialize();
    for (int k = 0; k < 200; ++k) sim.solver.step();
    for (auto _ : state) sim.solver.step();
    state.counters["particles"] = static_cast<double>(sim.solver.particles.size());
    state.counters["bonds"] = static_cast<double>(sim.solver.bonds.size());
    state.counters["contacts"] = static_cast<double>(sim.solver.contact_count());
    state.counters["particle_steps_per_s"] = benchmark::Counter(
        static_cast<double>(state.iterations() * static_cast<std::int64_t>(sim.solver.particles.size())), benchmark::Counter::kIsRate);
}

/// A random packing poured and settled in a box (the deposit fill), then bonded where particles
/// touch (arg 1) or left unbonded (arg 0): the usual bonded rock mass, about half as many
/// bonds per particle as the lattice above. The pour is made once and shared.
static void BM_BondedRandomPackingSteps(benchmark::State& state) {
    static const scenario::Scenario sc = scenario::parse_scenario_text(R"(
[simulation]
gravity = [0, 0, -9.81]
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e8
shear_stiffness = 5e7
friction = 0.5
normal_damping = 0.2
local_damping = 0.3
[[wall]]
kind = "box"
min = [0, 0, 0]
max = [2.4, 2.4, 3]
material = "rock"
[[body]]
name = "block"
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [2.4, 2.4, 1.2] }
fill = { kind = "deposit", radius_min = 0.06, radius_max = 0.09 }
[[bond]]
groups = ["block"]
gap = 1e-3
normal_stiffness = "1e10 Pa/m"
shear_stiffness = "5e9 Pa/m"
tensile_strength = "10 MPa"
shear_strength = "10 MPa"
[[stage]]
name = "bond"
duration = 1
install = true
)",
                                                                       "bench.toml", ".");
    static const scenario::BuiltSimulation poured = scenario::build_simulation(sc, 1);  // bonds deferred to the stage
    step_packing(state, poured, sc);
}
BENCHMARK(BM_BondedRandomPackingSteps)->Args({0, 1})->Args({1, 1})->Args({0, 2})->Args({1, 2})->Unit(benchmark::kMillisecond)->UseRealTime();

/// The retrogressive example's 2D bonded path (examples/retrogressive, issue 21): a random packing
/// of about 20,000 disks of its full model's sizes (0.08-0.13 m) and properties (k_n = k_s, contact
/// dashpots 0.3, local damping 0.7, bonds from a modulus) in a box under gravity, bonded where
/// the disks touch (arg 0 = 1) or not (0); arg 1 = threads. The bonds are strong enough not to
/// break, so every step does the same work. The packing is made once and shared.
static void BM_Bonded2DPackingSteps(benchmark::State& state) {
    static const scenario::Scenario sc = scenario::parse_scenario_text(R"(
[simulation]
dimension = 2
dt_safety = 0.3
[[material]]
name = "rock"
density = 2600
contact_normal_stiffness = 2.0e9
friction = 0.3839
local_damping = 0.7
normal_damping = 0.3
shear_damping = 0.3
[[wall]]
kind = "box"
min = [0, -1, 0]
max = [60, 1, 20]
material = "rock"
[[body]]
name = "slope"
material = "rock"
region = { kind = "box", min = [0, -0.5, 0], max = [60, 0.5, 15] }
fill = { kind = "random", radius_min = 0.08, radius_max = 0.13, porosity = 0.2 }
[[bond]]
groups = ["slope"]
gap = 0.015
effective_modulus = "0.5 GPa"
tensile_strength = "100 MPa"
cohesion = "100 MPa"
friction_angle = "30 deg"
[[stage]]
name = "bond"
duration = 1
install = true
)",
                                                                       "bench.toml", ".");
    static const scenario::BuiltSimulation packed = [] {
        scenario::BuiltSimulation sim = scenario::build_simulation(sc, 1);  // bonds deferred to the stage
        sim.solver.initialize();
        for (int k = 0; k < 2000; ++k) sim.solver.step();  // the fill's overlaps relaxed under gravity
        return sim;
    }();
    step_packing(state, packed, sc);
}
BENCHMARK(BM_Bonded2DPackingSteps)->Args({0, 1})->Args({1, 1})->Args({1, 2})->Unit(benchmark::kMillisecond)->UseRealTime();

namespace {

/// The column collapse of size S (10,240 spheres, bench/column_collapse/collapse.toml.in, read
/// from the source tree) 0.1 s after its gate opened, run with constant friction 0.5, with the
/// friction of `variant`: constant 0.5 (0), or the Yigong law (seed Eq. 8, mu_p 0.5) switched on
/// for every pair the column takes part in, in particle mode (1) or in contact mode (2). Every
/// variant starts from the same state, so the difference is what evaluating the law costs, not
/// the other flow that a weaker friction makes (friction_cost.sh measures the two together over
/// the whole collapse).
scenario::BuiltSimulation flowing_collapse(std::int64_t variant, int threads) {
    auto scenario_text = [](std::int64_t v) {
        std::ifstream in(std::string(TALUS_SOURCE_DIR) + "/bench/column_collapse/collapse.toml.in");
        std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        for (const auto& [key, value] :
             {std::pair<std::string, std::string>{"@NY@", "20"}, {"@W@", "0.440000000"}, {"@DURATION@", "1.6"}, {"@EVERY@", "0.32"}})
            for (auto at = text.find(key); at != std::string::npos; at = text.find(key)) text.replace(at, key.size(), value);
        if (v != 0) {  // as bench/column_collapse/friction_cost.sh
            text += "[[friction_law]]\nname = \"weakening\"\nlaw = \"yigong\"\nmu_p = 0.5\n";
            text += v == 1 ? "mode = \"particle\"\n" : "mode = \"contact\"\n";
            for (const char* g : {"column", "floor", "back", "side_y0", "side_yW", "end", "gate"})
                text += fmt::format("[[contact]]\ngroups = [\"column\", \"{}\"]\nfriction = \"weakening\"\n", g);
        }
        return scenario::parse_scenario_text(text, "collapse.toml", ".");
    };
    static const scenario::BuiltSimulation flowing = [&] {
        scenario::BuiltSimulation sim = scenario::build_simulation(scenario_text(0), 2);
        sim.solver.initialize();
        while (sim.solver.time() < 0.42) sim.solver.step();  // settled behind the gate, then 0.1 s of collapse
        return sim;
    }();
    static std::map<std::int64_t, dem::Solver> laws;  // the variants' friction models and pair tables
    if (variant != 0 && !laws.count(variant)) laws.emplace(variant, scenario::build_simulation(scenario_text(variant), 2).solver);
    scenario::BuiltSimulation sim = flowing;
    if (variant != 0) {
        sim.solver.friction_models = laws.at(variant).friction_models;
        sim.solver.friction_model_of_pair = laws.at(variant).friction_model_of_pair;
    }
    sim.solver.settings.threads = threads;
    sim.solver.initialize();
    return sim;
}

}  // namespace

/// What a friction law costs per step (issue 5: less than 10 %), as time per step of each
/// variant of flowing_collapse (arg 0; arg 1 = threads). With
/// --benchmark_enable_random_interleaving the variants also see the same machine, but on a
/// shared VM the load still moves between repetitions: BM_CollapseFrictionLawPaired below is the
/// sharper measure of the ratio.
static void BM_CollapseFrictionLaw(benchmark::State& state) {
    scenario::BuiltSimulation sim = flowing_collapse(state.range(0), static_cast<int>(state.range(1)));
    for (auto _ : state) sim.solver.step();
    state.counters["contacts"] = static_cast<double>(sim.solver.contact_count());
    state.counters["particle_steps_per_s"] = benchmark::Counter(
        static_cast<double>(state.iterations() * static_cast<std::int64_t>(sim.solver.particles.size())), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CollapseFrictionLaw)->ArgsProduct({{0, 1, 2}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();

/// The same cost as a paired measurement: constant friction and the law (arg 0: 1 particle mode,
/// 2 contact mode; arg 1 = threads) step side by side in blocks of 10 steps, A B B A A B ..., each
/// block timed; law_cost_pct is the median over pairs of (law block / its constant block) - 1.
/// Both see the same machine within tens of milliseconds, so a neighbour's load, which on a
/// shared VM changes the ratio of separate runs by +-5 %, largely cancels.
static void BM_CollapseFrictionLawPaired(benchmark::State& state) {
    const int threads = static_cast<int>(state.range(1));
    scenario::BuiltSimulation constant = flowing_collapse(0, threads);
    scenario::BuiltSimulation law = flowing_collapse(state.range(0), threads);
    constexpr int block = 10;
    auto time_block = [](dem::Solver& solver) {
        const auto t0 = std::chrono::steady_clock::now();
        for (int k = 0; k < block; ++k) solver.step();
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    std::vector<double> ratio, constant_s, law_s;
    bool law_first = false;  // A B, then B A: neither side always runs on the caches the other left
    for (auto _ : state) {
        if (law_first) law_s.push_back(time_block(law.solver));
        constant_s.push_back(time_block(constant.solver));
        if (!law_first) law_s.push_back(time_block(law.solver));
        law_first = !law_first;
        ratio.push_back(law_s.back() / constant_s.back());
        state.SetIterationTime(constant_s.back() + law_s.back());
    }
    auto median = [](std::vector<double> v) {
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
        return v[v.size() / 2];
    };
    state.counters["law_cost_pct"] = 100 * (median(ratio) - 1);
    state.counters["constant_ms_per_step"] = 1e3 * median(constant_s) / block;
    state.counters["law_ms_per_step"] = 1e3 * median(law_s) / block;
}
BENCHMARK(BM_CollapseFrictionLawPaired)->ArgsProduct({{1, 2}, {1, 2}})->Unit(benchmark::kMillisecond)->UseManualTime();

namespace {

/// A bumpy terrain of about `facets` triangles on a 10 m grid (two per cell quad).
terrain::Raster bumpy_terrain(std::int64_t facets) {
    terrain::Raster dem;
    dem.cols = dem.rows = static_cast<int>(std::lround(std::sqrt(static_cast<double>(facets) / 2))) + 1;
    dem.dx = 10;
    dem.dy = -10;
    dem.values.resize(static_cast<std::size_t>(dem.cols) * static_cast<std::size_t>(dem.rows));
    for (int row = 0; row < dem.rows; ++row)
        for (int col = 0; col < dem.cols; ++col) dem.at(col, row) = 20 * std::sin(0.05 * col) * std::cos(0.07 * row) + 0.3 * 10 * col;
    return dem;
}

}  // namespace

// One broad- plus narrow-phase query of a sphere (radius 5 m, reach 6 m) resting on the terrain:
// the candidate facets under it and their closest points. Arg 1: heightfield lookup (the
// default for terrain); 0: the generic uniform grid of triangle boxes, for comparison.
// Arg 2: 1 = spheres within a 1 km x 1 km window (a landslide's footprint: the facets it
// touches stay in cache), 0 = anywhere on the terrain (cache-cold lookups on big terrains).
static void BM_TerrainQuery(benchmark::State& state) {
    const terrain::Raster dem = bumpy_terrain(state.range(0));
    dem::MeshWall wall;
    wall.mesh = terrain::heightfield_mesh(dem, "bench");
    if (!state.range(1)) {
        wall.mesh.grid.reset();
        wall.build_grid(4 * 5 + 1);
    }
    Rng rng(1);
    std::vector<Vec3> points(4096);
    const double x0 = dem.x_center(1), x1 = dem.x_center(dem.cols - 2), y0 = dem.y_center(dem.rows - 2), y1 = dem.y_center(1);
    const double half = state.range(2) ? 500.0 : 1e30;
    const double xc = 0.5 * (x0 + x1), yc = 0.5 * (y0 + y1);
    for (auto& p : points) {
        const double x = rng.uniform(std::max(x0, xc - half), std::min(x1, xc + half));
        const double y = rng.uniform(std::max(y0, yc - half), std::min(y1, yc + half));
        p = {x, y, dem.sample(x, y) + 5};
    }
    const Real reach = 6;
    std::size_t k = 0, touching = 0;
    for (auto _ : state) {
        const Vec3& c = points[k++ & 4095];
        const Vec3 r3{reach, reach, reach};
        wall.for_each_candidate(c - r3, c + r3, [&](int t) {
            const auto& tri = wall.mesh.triangles[static_cast<std::size_t>(t)];
            const auto cp = geometry::closest_point_on_triangle(c, wall.mesh.vertices[static_cast<std::size_t>(tri[0])],
                                                                wall.mesh.vertices[static_cast<std::size_t>(tri[1])],
                                                                wall.mesh.vertices[static_cast<std::size_t>(tri[2])]);
            touching += norm2(cp.point - c) <= reach * reach;
        });
    }
    benchmark::DoNotOptimize(touching);
    state.counters["facets"] = static_cast<double>(wall.mesh.triangles.size());
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TerrainQuery)->ArgsProduct({{10'000, 100'000, 1'000'000}, {1, 0}, {1, 0}});

// Whole steps of 2,000 spheres (radius 4 m) sliding on the same terrains: the per-step cost
// must not grow with the terrain's size.
static void BM_TerrainSteps(benchmark::State& state) {
    const terrain::Raster dem = bumpy_terrain(state.range(0));
    dem::Solver s;
    dem::MeshWall wall;
    wall.mesh = terrain::heightfield_mesh(dem, "bench");
    s.meshes.push_back(std::move(wall));
    dem::LinearContact::Params p;
    p.normal_stiffness = 5e8;
    p.shear_stiffness = 2.5e8;
    p.friction = 0.3;
    p.normal_damping = 0.3;
    s.contact_table = {p};
    s.classes = {dem::ClassProperties{}};
    const int n = 2000;
    s.particles.resize(n);
    const double xc = dem.x_center(dem.cols / 2), yc = dem.y_center(dem.rows / 2);
    for (int i = 0; i < n; ++i) {
        const double x = xc + 9 * (i % 20), y = yc + 9 * ((i / 20) % 10);
        const int layer = i / 200;
        s.particles.position[static_cast<std::size_t>(i)] =
            s.particles.initial_position[static_cast<std::size_t>(i)] = {x, y, dem.sample(x, y) + 4.5 + 9 * layer};
        s.particles.set_solid(static_cast<std::size_t>(i), 4, 2600, 3, false);
        s.particles.id[static_cast<std::size_t>(i)] = i;
    }
    s.settings.threads = 1;
    s.settings.dt = 0.2 * s.critical_time_step();
    s.initialize();
    for (int k = 0; k < 500; ++k) s.step();  // land on the terrain
    for (auto _ : state) s.step();
    state.counters["facets"] = static_cast<double>(s.meshes[0].mesh.triangles.size());
    state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_TerrainSteps)->Arg(10'000)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();

/// Clumps against plain spheres: 8,000 spheres of radius 1 cm falling into a box and settling,
/// as 4,000 dumbbell clumps of two touching spheres (arg 1) or as the same spheres free (arg 0);
/// timed over 500 steps after 1,500, per sphere-step.
static void BM_ClumpSteps(benchmark::State& state) {
    const bool clumps = state.range(0) != 0;
    std::string text = glass_beads + R"([[wall]]
kind = "box"
min = [0, 0, 0]
max = [0.5, 0.5, 2]
material = "glass"
)";
    Rng rng(7);
    for (int i = 0; i < 10; ++i)
        for (int j = 0; j < 20; ++j)
            for (int k = 0; k < 20; ++k) {
                const double x = 0.025 + 0.05 * i + rng.uniform(-0.002, 0.002), y = 0.0125 + 0.025 * j, z = 0.0125 + 0.025 * k;
                if (clumps)
                    text += fmt::format("[[clump]]\nmaterial = \"glass\"\nmembers = [{{ position = [{}, {}, {}], radius = 0.01 }}, {{ position = [{}, {}, {}], radius = 0.01 }}]\n",
                                        x - 0.01, y, z, x + 0.01, y, z);
                else
                    for (double s : {-0.01, 0.01}) text += fmt::format("[[particle]]\nposition = [{}, {}, {}]\nradius = 0.01\nmaterial = \"glass\"\n", x + s, y, z);
            }
    const auto sc = scenario::parse_scenario_text(text, "bench.toml", ".");
    auto sim = scenario::build_simulation(sc, static_cast<int>(state.range(1)));
    sim.solver.initialize();
    for (int k = 0; k < 1500; ++k) sim.solver.step();
    for (auto _ : state) sim.solver.step();
    const auto spheres = static_cast<std::int64_t>(sim.solver.particles.size());
    state.counters["sphere_steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations() * spheres), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClumpSteps)->Args({0, 1})->Args({1, 1})->Args({0, 2})->Args({1, 2})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(500);
