// The CUDA build evaluates the same contact law on the device; where a GPU is present the
// results must equal the host's (up to fused multiply-add rounding).
#include <gtest/gtest.h>

#ifdef TALUS_HAVE_CUDA
#include "talus/backend/cuda.hpp"

using namespace talus;

TEST(CudaBackend, ContactLawMatchesHost) {
    if (cuda::device_count() == 0) GTEST_SKIP() << "no CUDA device here; the kernels were compiled";
    std::vector<cuda::ContactCase> cases;
    for (int k = 0; k < 64; ++k) {
        cuda::ContactCase c{};
        c.params.normal_stiffness = 1e5;
        c.params.shear_stiffness = 4e4;
        c.params.friction = 0.3;
        c.params.normal_damping = 0.2;
        c.params.shear_damping = 0.1;
        c.params.slip_rule = k % 2 ? dem::LinearContact::SlipRule::lammps : dem::LinearContact::SlipRule::pfc;
        c.overlap = 1e-4 * (k + 1);
        c.v_n = -0.01 * k;
        c.m_eff = 0.5;
        c.dt = 1e-5;
        c.n = {0, 0, 1};
        c.v_t = {0.02 * k, 0.01, 0};
        c.shear = {1e-5 * k, 0, 0};
        cases.push_back(c);
    }
    std::vector<cuda::ContactOutcome> out;
    ASSERT_TRUE(cuda::evaluate_on_device(cases, out));
    for (std::size_t k = 0; k < cases.size(); ++k) {
        Vec3 shear = cases[k].shear;
        const auto& c = cases[k];
        const auto host = dem::LinearContact::evaluate(c.params, c.overlap, c.n, c.v_n, c.v_t, c.m_eff, shear, c.dt);
        EXPECT_NEAR(out[k].result.normal_force, host.normal_force, 1e-12 * (1 + std::fabs(host.normal_force)));
        EXPECT_NEAR(out[k].result.tangential_force.x, host.tangential_force.x, 1e-12 * (1 + norm(host.tangential_force)));
        EXPECT_NEAR(out[k].shear.x, shear.x, 1e-15);
    }
}

TEST(CudaBackend, PrimitivesMatchTheHost) {
    const auto check = cuda::check_primitives_on_device();
    if (!check.ran) GTEST_SKIP() << "no CUDA device here; the device primitives were compiled";
    for (const auto& m : check.mismatches) ADD_FAILURE() << m;
}
#else
TEST(CudaBackend, NotCompiled) { GTEST_SKIP() << "configure with -DTALUS_CUDA=ON to build the CUDA backend"; }
#endif
