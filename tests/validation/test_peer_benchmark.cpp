// The column-collapse benchmark's contact law (LAMMPS gran/hooke/history written in talus'
// LAMMPS-style keys) reproduces LAMMPS itself: after 1000 steps of size S the translational
// kinetic energy equals LAMMPS' thermo output, 22.343027 J (LAMMPS 20220106, Debian 12, run
// 2026-12-14 with bench/column_collapse/peers/lammps/in.collapse). Until then the loose
// lattice is mostly falling and contacts are few, so the two codes stay in step; tolerance
// 1e-5 relative: LAMMPS prints 8 digits and sums forces in another order (measured: 4e-7).
#include <gtest/gtest.h>

#include <fstream>
#include <regex>

#include "test_support.hpp"

using namespace talus;

TEST(PeerBenchmark, TranslationalEnergyMatchesLammpsAtStep1000) {
    std::string toml = test::read_file(std::filesystem::path(TALUS_SOURCE_DIR) / "bench/column_collapse/collapse.toml.in");
    ASSERT_FALSE(toml.empty());
    toml = std::regex_replace(toml, std::regex("@NY@"), "20");
    toml = std::regex_replace(toml, std::regex("@W@"), "0.440000000");
    toml = std::regex_replace(toml, std::regex("@DURATION@"), "0.08");
    toml = std::regex_replace(toml, std::regex("@EVERY@"), "0.08");
    auto sim = test::build(toml, 1);
    ASSERT_EQ(sim.solver.particles.size(), 10240u);
    ASSERT_DOUBLE_EQ(sim.solver.settings.dt, 8e-5);
    for (int k = 0; k < 1000; ++k) sim.solver.step();
    double ke = 0;
    for (std::size_t i = 0; i < sim.solver.particles.size(); ++i) ke += 0.5 * sim.solver.particles.mass[i] * norm2(sim.solver.particles.velocity[i]);
    EXPECT_NEAR(ke, 22.343027, 1e-5 * 22.343027);
}
