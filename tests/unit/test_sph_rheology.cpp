// The SPH rheologies' stress updates against closed forms (src/talus/sph/rheology.hpp):
// Drucker-Prager is Hooke's law inside the cone, holds simple shear at the cone's limit
// sqrt(J2) = k_c - alpha_phi I1 with I1 unchanged when it does not dilate (psi = 0) and the
// confinement growing when it does (dilation held at constant volume), stops a
// pure expansion at the apex I1 = k_c / alpha_phi, and rotates a stress with the material
// (Jaumann: a rigid spin changes no invariant); the rheological DP's shear stress tends to the
// yield stress c + p tan phi at high rates and its viscosity to (c + p tan phi) m at low ones.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "talus/sph/artificial_stress.hpp"
#include "talus/sph/rheology.hpp"

using namespace talus;
using sph::Sym3;

namespace {

const double deg = std::numbers::pi / 180;

}  // namespace

TEST(DruckerPrager, ElasticInsideTheCone) {
    const auto dp = sph::DruckerPrager::from(1e7, 0.3, 1e9, 30 * deg, 0);
    double plastic = 0;
    const Sym3 e{1e-3, -2e-4, 5e-4, 3e-4, 0, -1e-4};
    const Sym3 s = dp.update(Sym3{}, e, {}, 1e-2, plastic);
    const double G = 1e7 / 2.6, K = 1e7 / 1.2, ev = e.trace();
    EXPECT_NEAR(s.xx, 1e-2 * (2 * G * (e.xx - ev / 3) + K * ev), 1e-9);
    EXPECT_NEAR(s.yy, 1e-2 * (2 * G * (e.yy - ev / 3) + K * ev), 1e-9);
    EXPECT_NEAR(s.xy, 1e-2 * 2 * G * e.xy, 1e-9);
    EXPECT_NEAR(s.yz, 1e-2 * 2 * G * e.yz, 1e-9);
    EXPECT_EQ(plastic, 0);
    // Bui et al. (2008) Eq. 21's constants.
    EXPECT_NEAR(dp.alpha_phi, std::tan(30 * deg) / std::sqrt(9 + 12 * std::pow(std::tan(30 * deg), 2)), 1e-15);
}

TEST(DruckerPrager, SimpleShearStopsOnTheCone) {
    // 100 kPa of confinement, c = 10 kPa, phi = 30 deg, sheared at 1 1/s for 0.05 s: elastic
    // until tau = G gamma reaches the cone (about 15 ms), then flowing on it.
    for (double psi : {0.0, 10.0}) {
        SCOPED_TRACE(psi);
        const auto dp = sph::DruckerPrager::from(1e7, 0.3, 1e4, 30 * deg, psi * deg);
        const double p0 = 1e5;
        Sym3 s{-p0, -p0, -p0, 0, 0, 0};
        const Sym3 e{0, 0, 0, 0.5, 0, 0};
        double plastic = 0;
        for (int k = 0; k < 5000; ++k) s = dp.update(s, e, {}, 1e-5, plastic);
        EXPECT_NEAR(dp.yield(s), 0, 1e-6 * dp.k_c);  // on the cone
        EXPECT_GT(plastic, 0);
        if (psi == 0) {
            EXPECT_NEAR(s.trace(), -3 * p0, 1e-6 * p0);                          // no dilation: the mean stress stays
            EXPECT_NEAR(std::sqrt(s.j2()), dp.k_c + 3 * dp.alpha_phi * p0, 1e-4);  // the shear strength at that mean stress
            EXPECT_NEAR(std::fabs(s.xy), std::sqrt(s.j2()), 1e-6 * std::sqrt(s.j2()));
        } else {
            // Dilation held at constant volume compresses the elastic part: the confinement, and
            // with it the strength on the cone, grows.
            EXPECT_LT(s.trace(), -3 * p0);
            EXPECT_GT(std::sqrt(s.j2()), dp.k_c + 3 * dp.alpha_phi * p0);
        }
    }
}

TEST(DruckerPrager, ExpansionStopsAtTheApex) {
    const auto dp = sph::DruckerPrager::from(1e7, 0.3, 1e4, 30 * deg, 0);
    Sym3 s;
    double plastic = 0;
    for (int k = 0; k < 1000; ++k) s = dp.update(s, Sym3{1, 1, 1, 0, 0, 0}, {}, 1e-5, plastic);
    EXPECT_NEAR(s.trace(), dp.k_c / dp.alpha_phi, 1e-9 * dp.k_c / dp.alpha_phi);  // the tension limit
    EXPECT_NEAR(s.j2(), 0, 1e-12);
}

TEST(DruckerPrager, RigidSpinRotatesTheStress) {
    // sigma = diag(1 kPa, 0, 0) spun about z at 1 rad/s for 0.5 s: R sigma R^T.
    const auto dp = sph::DruckerPrager::from(1e7, 0.3, 1e9, 30 * deg, 0);
    Sym3 s{1e3, 0, 0, 0, 0, 0};
    const sph::Spin w{-1.0, 0, 0};  // v = (-y, x, 0): w_xy = (dvx/dy - dvy/dx) / 2 = -1
    double plastic = 0;
    const int n = 100000;
    for (int k = 0; k < n; ++k) s = dp.update(s, {}, w, 0.5 / n, plastic);
    const double c = std::cos(0.5), si = std::sin(0.5);
    EXPECT_NEAR(s.xx, 1e3 * c * c, 0.1);
    EXPECT_NEAR(s.yy, 1e3 * si * si, 0.1);
    EXPECT_NEAR(s.xy, 1e3 * c * si, 0.1);
    EXPECT_NEAR(s.trace(), 1e3, 1e-6);
}

TEST(RheologicalDP, YieldStressAtHighRatesAndFiniteViscosityAtLowOnes) {
    const sph::RheologicalDP rdp{15e3, 0.15, 100, 1e12};
    const double p = 2e5, tau_y = 15e3 + 0.15 * p;
    // Simple shear at rate g: e_xy = g / 2, gamma_dot = g, tau = eta g.
    for (double g : {1.0, 10.0, 100.0}) {
        const Sym3 e{0, 0, 0, 0.5 * g, 0, 0};
        EXPECT_NEAR(rdp.gamma_dot(e), g, 1e-12 * g);
        const double tau = rdp.deviatoric_stress(e, p).xy;
        EXPECT_NEAR(tau, tau_y * (1 - std::exp(-100 * g)), 1e-9 * tau_y) << g;
    }
    EXPECT_NEAR(rdp.viscosity(p, 1e-12), tau_y * 100, 1e-6 * tau_y * 100);  // the regularized limit
    EXPECT_NEAR(rdp.viscosity(p, 1e-3), tau_y * (1 - std::exp(-0.1)) / 1e-3, 1e-9 * tau_y / 1e-3);
    EXPECT_DOUBLE_EQ(rdp.yield_stress(-1e5), 15e3);  // tension adds no friction
    const sph::RheologicalDP capped{15e3, 0.15, 1e6, 1e5};
    EXPECT_DOUBLE_EQ(capped.viscosity(p, 1e-6), 1e5);
}

TEST(ArtificialStress, TensilePrincipalStressesOnlyRotatedBack) {
    // Principal stresses (3, -2, 1) kPa in axes rotated by R (about z by 0.4 rad, then about x by
    // 0.3 rad): R = -epsilon diag(3, 0, 1) kPa in the same axes.
    const double a = 0.4, b = 0.3, eps = 0.3;
    const double rz[3][3] = {{std::cos(a), -std::sin(a), 0}, {std::sin(a), std::cos(a), 0}, {0, 0, 1}};
    const double rx[3][3] = {{1, 0, 0}, {0, std::cos(b), -std::sin(b)}, {0, std::sin(b), std::cos(b)}};
    double q[3][3] = {};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) q[i][j] += rx[i][k] * rz[k][j];
    auto rotated = [&](const double (&d)[3]) {
        auto e = [&](int i, int j) { return q[i][0] * d[0] * q[j][0] + q[i][1] * d[1] * q[j][1] + q[i][2] * d[2] * q[j][2]; };
        return Sym3{e(0, 0), e(1, 1), e(2, 2), e(0, 1), e(0, 2), e(1, 2)};
    };
    const Sym3 s = rotated({3e3, -2e3, 1e3});
    const Sym3 want = rotated({-eps * 3e3, 0, -eps * 1e3});
    const Sym3 r = sph::artificial_stress(s, eps, false);
    for (auto [got, expected] : {std::pair{r.xx, want.xx}, {r.yy, want.yy}, {r.zz, want.zz}, {r.xy, want.xy}, {r.xz, want.xz}, {r.yz, want.yz}})
        EXPECT_NEAR(got, expected, 1e-9 * 3e3);
    // Plane strain: the x-z block's principal axes, yy on its own; all compressive: none.
    const Sym3 planar{1e3, 500, -3e3, 0, 2e3, 0};
    const Sym3 rp = sph::artificial_stress(planar, eps, true), r3 = sph::artificial_stress(planar, eps, false);
    for (auto [got, expected] : {std::pair{rp.xx, r3.xx}, {rp.yy, r3.yy}, {rp.zz, r3.zz}, {rp.xz, r3.xz}}) EXPECT_NEAR(got, expected, 1e-9 * 3e3);
    EXPECT_DOUBLE_EQ(rp.yy, -eps * 500);
    const Sym3 none = sph::artificial_stress(Sym3{-1e3, -2e3, -3e3, 100, 200, 300}, eps, false);
    EXPECT_EQ(none.trace(), 0.0);
    EXPECT_EQ(none.xy, 0.0);
}
