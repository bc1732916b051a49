// Micro-benchmarks: cost of one contact-law evaluation and of whole DEM steps on a settling
// column, per particle-step. Run: build/bench/talus_micro_bench
#include <benchmark/benchmark.h>

#include "talus/dem/linear_contact.hpp"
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

static void BM_ColumnSteps(benchmark::State& state) {
    const auto sc = scenario::parse_scenario_text(R"(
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
[[wall]]
kind = "box"
min = [0, 0, 0]
max = [0.352, 0.44, 1]
material = "glass"
[[body]]
material = "glass"
region = { kind = "box", min = [0, 0, 0], max = [0.352, 0.44, 0.704] }
fill = { kind = "lattice", packing = "cubic", radius = 0.01, spacing = 0.022, jitter = 0.001, jitter_generator = "lcg64", jitter_seed = 12345 }
)", "bench.toml", ".");
    auto sim = scenario::build_simulation(sc, static_cast<int>(state.range(0)));
    sim.solver.initialize();
    for (int k = 0; k < 1500; ++k) sim.solver.step();  // into the dense part of the settling
    for (auto _ : state) sim.solver.step();
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(sim.solver.particles.size()));
    state.counters["particle_steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations() * static_cast<std::int64_t>(sim.solver.particles.size())), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ColumnSteps)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
