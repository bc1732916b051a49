#pragma once
// The SPH rheologies' stress updates (docs/sph.md), one particle at a time, as plain TALUS_HD
// structs:
//  - DruckerPrager: the elastic-perfectly plastic soil of seed 004 Eqs. 6-7 as Bui et al.
//    (2008) integrate it: Jaumann stress rate, non-associated flow (dilatancy psi), the plastic
//    multiplier of the consistency condition, then the tension-cracking treatment (a state
//    beyond the cone's apex is moved back to it) and the stress scaling (a state outside the
//    cone is scaled back onto it);
//  - RheologicalDP: seed 004 Eq. 8, the viscoplastic fluid of Drucker-Prager yield stress,
//    apparent viscosity (c + p tan phi) (1 - exp(-m gamma_dot)) / gamma_dot with m the
//    regularization (100 1/s in the seed), capped at max_viscosity.
// Stress is positive in tension; p = -tr(sigma) / 3.
#include <cmath>
#include <cstdint>

#include "talus/core/hd.hpp"

namespace talus::sph {

/// A symmetric 3 x 3 tensor (stress, strain rate).
struct Sym3 {
    Real xx = 0, yy = 0, zz = 0, xy = 0, xz = 0, yz = 0;
    TALUS_HD Real trace() const { return xx + yy + zz; }
    /// s : s / 2 of the deviator s (J2 for a stress).
    TALUS_HD Real j2() const {
        const Real m = trace() / 3, a = xx - m, b = yy - m, c = zz - m;
        return Real(0.5) * (a * a + b * b + c * c) + xy * xy + xz * xz + yz * yz;
    }
    TALUS_HD Sym3 deviator() const {
        const Real m = trace() / 3;
        return {xx - m, yy - m, zz - m, xy, xz, yz};
    }
    /// a : b
    TALUS_HD Real dot(const Sym3& b) const { return xx * b.xx + yy * b.yy + zz * b.zz + 2 * (xy * b.xy + xz * b.xz + yz * b.yz); }
};

/// The antisymmetric spin tensor w_ij = (dv_i/dx_j - dv_j/dx_i) / 2, by its three components.
struct Spin {
    Real xy = 0, xz = 0, yz = 0;
};

/// Drucker-Prager matched to Mohr-Coulomb in plane strain (Bui et al. 2008, Eq. 21):
/// alpha_phi = tan phi / sqrt(9 + 12 tan^2 phi), k_c = 3 c / sqrt(9 + 12 tan^2 phi).
struct DruckerPrager {
    Real shear_modulus = 0, bulk_modulus = 0;
    Real alpha_phi = 0, alpha_psi = 0, k_c = 0;

    static TALUS_HD DruckerPrager from(Real youngs_modulus, Real poisson_ratio, Real cohesion, Real friction_angle, Real dilatancy_angle) {
        DruckerPrager d;
        d.shear_modulus = youngs_modulus / (2 * (1 + poisson_ratio));
        d.bulk_modulus = youngs_modulus / (3 * (1 - 2 * poisson_ratio));
        const Real tf = std::tan(friction_angle), tp = std::tan(dilatancy_angle);
        d.alpha_phi = tf / std::sqrt(9 + 12 * tf * tf);
        d.alpha_psi = tp / std::sqrt(9 + 12 * tp * tp);
        d.k_c = 3 * cohesion / std::sqrt(9 + 12 * tf * tf);
        return d;
    }
    /// f = alpha_phi I1 + sqrt(J2) - k_c: <= 0 inside the cone.
    TALUS_HD Real yield(const Sym3& s) const { return alpha_phi * s.trace() + std::sqrt(s.j2()) - k_c; }

    /// The stress after dt under strain rate e and spin w; `plastic` accumulates the plastic
    /// multiplier lambda_dot dt (the equivalent plastic strain Bui et al. track).
    TALUS_HD Sym3 update(const Sym3& sigma, const Sym3& e, const Spin& w, Real dt, Real& plastic) const {
        const Real G = shear_modulus, K = bulk_modulus;
        const Real ev = e.trace();
        const Sym3 ed = e.deviator();
        // Jaumann terms sigma w^T + w sigma, w antisymmetric (w_yx = -w_xy, ...).
        const Real wxy = w.xy, wxz = w.xz, wyz = w.yz;
        Sym3 jr;
        jr.xx = 2 * (sigma.xy * wxy + sigma.xz * wxz);
        jr.yy = 2 * (-sigma.xy * wxy + sigma.yz * wyz);
        jr.zz = 2 * (-sigma.xz * wxz - sigma.yz * wyz);
        jr.xy = sigma.yy * wxy - sigma.xx * wxy + sigma.xz * wyz + sigma.yz * wxz;
        jr.xz = sigma.zz * wxz - sigma.xx * wxz + sigma.xy * (-wyz) + sigma.yz * wxy;
        jr.yz = sigma.zz * wyz - sigma.yy * wyz - sigma.xy * wxz - sigma.xz * wxy;
        // The plastic multiplier where the state is on the cone and loading (Bui et al. Eq. 30).
        const Sym3 s = sigma.deviator();
        const Real sqrt_j2 = std::sqrt(sigma.j2());
        Real lambda = 0;
        if (sqrt_j2 > 0 && yield(sigma) >= -1e-12 * (k_c + std::fabs(sigma.trace()))) {
            lambda = (3 * alpha_phi * K * ev + (G / sqrt_j2) * s.dot(e)) / (9 * alpha_phi * alpha_psi * K + G);
            if (lambda < 0) lambda = 0;  // unloading: elastic
        }
        const Real vol = K * ev - lambda * 3 * alpha_psi * K;
        const Real dev = sqrt_j2 > 0 ? lambda * G / sqrt_j2 : 0;
        Sym3 out;
        out.xx = sigma.xx + dt * (jr.xx + 2 * G * ed.xx + vol - dev * s.xx);
        out.yy = sigma.yy + dt * (jr.yy + 2 * G * ed.yy + vol - dev * s.yy);
        out.zz = sigma.zz + dt * (jr.zz + 2 * G * ed.zz + vol - dev * s.zz);
        out.xy = sigma.xy + dt * (jr.xy + 2 * G * ed.xy - dev * s.xy);
        out.xz = sigma.xz + dt * (jr.xz + 2 * G * ed.xz - dev * s.xz);
        out.yz = sigma.yz + dt * (jr.yz + 2 * G * ed.yz - dev * s.yz);
        plastic += lambda * dt;
        return return_to_cone(out);
    }

    /// Bui et al.'s corrections: beyond the apex (I1 > k_c / alpha_phi), the hydrostatic part is
    /// moved back to it; outside the cone, the deviator is scaled onto it.
    TALUS_HD Sym3 return_to_cone(Sym3 t) const {
        if (alpha_phi > 0) {
            const Real apex = k_c / alpha_phi, i1 = t.trace();
            if (i1 > apex) {
                const Real shift = (i1 - apex) / 3;
                t.xx -= shift;
                t.yy -= shift;
                t.zz -= shift;
            }
        }
        const Real limit = k_c - alpha_phi * t.trace(), sqrt_j2 = std::sqrt(t.j2());
        if (sqrt_j2 > limit && sqrt_j2 > 0) {
            const Real r = limit > 0 ? limit / sqrt_j2 : 0, m = t.trace() / 3;
            t = {m + r * (t.xx - m), m + r * (t.yy - m), m + r * (t.zz - m), r * t.xy, r * t.xz, r * t.yz};
        }
        return t;
    }
};

/// Seed 004 Eq. 8: the deviatoric stress 2 eta e' with the apparent viscosity
/// eta = (c + p tan phi) (1 - exp(-m gamma_dot)) / gamma_dot, gamma_dot = sqrt(gd : gd / 2),
/// gd = grad v + grad v^T = 2 e; the yield stress counts compression only (p >= 0).
struct RheologicalDP {
    Real cohesion = 0, tan_phi = 0, regularization = 100;  // m [1/s]
    Real max_viscosity = 1e12;                               // [Pa s]: the quasi-static limit's cap

    TALUS_HD Real yield_stress(Real p) const { return cohesion + (p > 0 ? p : 0) * tan_phi; }
    TALUS_HD Real gamma_dot(const Sym3& e) const { return std::sqrt(2 * e.deviator().dot(e.deviator())); }
    TALUS_HD Real viscosity(Real p, Real gd) const {
        const Real m = regularization, tau = yield_stress(p);
        // (1 - exp(-m gd)) / gd -> m as gd -> 0: the series keeps the small-rate limit exact.
        const Real x = m * gd;
        const Real ratio = x < 1e-6 ? m * (1 - Real(0.5) * x) : -std::expm1(-x) / gd;
        const Real eta = tau * ratio;
        return eta < max_viscosity ? eta : max_viscosity;
    }
    /// The deviatoric stress 2 eta e' (the pressure comes from the equation of state).
    TALUS_HD Sym3 deviatoric_stress(const Sym3& e, Real p) const {
        const Sym3 d = e.deviator();
        const Real eta2 = 2 * viscosity(p, gamma_dot(e));
        return {eta2 * d.xx, eta2 * d.yy, eta2 * d.zz, eta2 * d.xy, eta2 * d.xz, eta2 * d.yz};
    }
};

/// The materials the step knows, by how their stress comes about.
enum class Model : std::uint8_t { inviscid, newtonian, drucker_prager, rheological_dp };

struct Material {
    Model model = Model::inviscid;
    Real density = 1000;     // reference density rho0 [kg/m3]
    Real viscosity = 0;      // newtonian [Pa s]
    DruckerPrager dp;        // drucker_prager
    RheologicalDP rdp;       // rheological_dp (max_viscosity 0: the largest the step resolves)
    Real wall_friction = 0;  // Coulomb coefficient against no-slip boundaries (the engine: tan phi for DP)
    TALUS_HD bool has_eos() const { return model != Model::drucker_prager; }
};

}  // namespace talus::sph
