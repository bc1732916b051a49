#include <gtest/gtest.h>

#include <cmath>

#include "talus/dem/linear_contact.hpp"

using namespace talus;
using dem::LinearContact;

namespace {
LinearContact::Params params(LinearContact::SlipRule rule) {
    LinearContact::Params p;
    p.normal_stiffness = 1e5;
    p.shear_stiffness = 5e4;
    p.friction = 0.5;
    p.normal_damping = 0.2;
    p.shear_damping = 0.1;
    p.slip_rule = rule;
    return p;
}
const Vec3 nz{0, 0, 1};
}  // namespace

TEST(LinearContact, ZeroForceAtZeroOverlapAndRest) {
    for (auto rule : {LinearContact::SlipRule::pfc, LinearContact::SlipRule::lammps}) {
        Vec3 shear{};
        const auto r = LinearContact::evaluate(params(rule), 0.0, nz, 0.0, Vec3{}, 1.0, shear, 1e-4);
        EXPECT_EQ(r.normal_force, 0);
        EXPECT_EQ(norm(r.tangential_force), 0);
    }
}

TEST(LinearContact, NormalSpringAndDashpot) {
    auto p = params(LinearContact::SlipRule::pfc);
    Vec3 shear{};
    const double m = 2.0, vn = -0.3, overlap = 1e-3;
    const auto r = LinearContact::evaluate(p, overlap, nz, vn, Vec3{}, m, shear, 1e-4);
    const double c = 2 * 0.2 * std::sqrt(m * 1e5);
    EXPECT_NEAR(r.normal_force, 1e5 * overlap - c * vn, 1e-9);
    // no_tension: a separating contact whose dashpot exceeds the spring carries no force.
    p.normal_mode = LinearContact::NormalMode::no_tension;
    const auto s = LinearContact::evaluate(p, 1e-6, nz, 1.0, Vec3{}, m, shear, 1e-4);
    EXPECT_EQ(s.normal_force, 0);
    p.normal_mode = LinearContact::NormalMode::full;
    const auto f = LinearContact::evaluate(p, 1e-6, nz, 1.0, Vec3{}, m, shear, 1e-4);
    EXPECT_LT(f.normal_force, 0);  // full mode: may be attractive
}

TEST(LinearContact, RateStyleDashpotIsGammaTimesEffectiveMass) {
    auto p = params(LinearContact::SlipRule::lammps);
    p.damping_is_rate = true;
    p.normal_damping = 825.8156;
    Vec3 shear{};
    const auto r = LinearContact::evaluate(p, 0.0, nz, -0.1, Vec3{}, 0.5, shear, 1e-4);
    EXPECT_NEAR(r.normal_force, 825.8156 * 0.5 * 0.1, 1e-9);
}

TEST(LinearContact, PfcSlipCapsSpringAtCoulombAndKeepsDirection) {
    const auto p = params(LinearContact::SlipRule::pfc);
    Vec3 shear{0.01, 0, 0};  // far beyond the slip limit
    const double overlap = 1e-3;
    const auto r = LinearContact::evaluate(p, overlap, nz, 0.0, Vec3{}, 1.0, shear, 1e-4);
    EXPECT_TRUE(r.sliding);
    EXPECT_NEAR(norm(r.tangential_force), 0.5 * 1e5 * overlap, 1e-9);
    EXPECT_LT(r.tangential_force.x, 0);
    EXPECT_NEAR(norm(shear) * p.shear_stiffness, 0.5 * 1e5 * overlap, 1e-9);
    EXPECT_GT(r.friction_work, 0);
}

TEST(LinearContact, LammpsSlipCapsSpringPlusDashpotAndResetsHistory) {
    const auto p = params(LinearContact::SlipRule::lammps);
    const Vec3 vt{0.2, 0, 0};
    const double m = 1.0, dt = 1e-4, overlap = 1e-3;
    Vec3 shear{0.01, 0, 0};
    const Vec3 trial = shear + vt * dt;
    const double ct = 2 * 0.1 * std::sqrt(m * p.shear_stiffness), cn = 2 * 0.2 * std::sqrt(m * p.normal_stiffness);
    const auto r = LinearContact::evaluate(p, overlap, nz, 0.0, vt, m, shear, dt);
    const double fmax = 0.5 * std::fabs(1e5 * overlap - cn * 0.0);
    EXPECT_NEAR(norm(r.tangential_force), fmax, 1e-9);
    // xi = (fmax/|F|) (xi_trial + c_t v_t / k_t) - c_t v_t / k_t
    const Vec3 ft_trial = -(p.shear_stiffness * trial + ct * vt);
    const double s = fmax / norm(ft_trial);
    const Vec3 expect = s * (trial + (ct / p.shear_stiffness) * vt) - (ct / p.shear_stiffness) * vt;
    EXPECT_NEAR(shear.x, expect.x, 1e-15);
}

TEST(LinearContact, ShearHistoryIsKeptInTheTangentPlane) {
    const auto p = params(LinearContact::SlipRule::pfc);
    Vec3 shear{1e-6, 0, 1e-6};  // has a normal component after the contact plane rotated
    LinearContact::evaluate(p, 1e-3, nz, 0.0, Vec3{}, 1.0, shear, 1e-4);
    EXPECT_NEAR(shear.z, 0, 1e-20);
    EXPECT_NEAR(norm(shear), std::sqrt(2.0) * 1e-6, 1e-18);  // PFC: magnitude kept
}
