#pragma once
// Linear spring-dashpot contact with tangential history and Coulomb slip.
#include <cmath>
#include <cstdint>
#include <string_view>

#include "talus/core/vec3.hpp"
#include "talus/dem/contact_params.hpp"

namespace talus::dem {

/// Linear contact law, PFC style and LAMMPS `gran/hooke/history` style in one evaluator.
///
///   normal:      F_n = k_n delta - c_n v_n            (full: may be attractive at the end of a contact)
///                F_n = max(0, k_n delta - c_n v_n)    (no_tension)
///   tangential:  xi += v_t dt, projected on the current tangent plane (history spring),
///                F_t = -k_t xi - c_t v_t
///   slip (pfc):    |k_t xi| capped at mu k_n delta; the shear dashpot is off while sliding,
///                  so a sliding contact carries exactly the Coulomb force.
///   slip (lammps): |F_t| (spring + dashpot) capped at mu |F_n|, and xi reset to
///                  xi = -(F_t + c_t v_t) / k_t  (LAMMPS' rule, exact for the peer benchmark).
///   dashpots:    ratio style  c = 2 beta sqrt(m_eff k)   (beta: fraction of critical damping, PFC)
///                rate style   c = gamma m_eff            (gamma [1/s] per unit effective mass, LAMMPS)
///
/// Units: k_n, k_t [N/m] contact stiffness (after springs in series, seed 000 Eq. 1), mu [-],
/// beta [-] in [0, 1), gamma [1/s], delta [m], v [m/s], m_eff [kg]. Valid for small overlaps
/// (delta << radius); the time step must resolve sqrt(m_eff / k_n).
/// Citations: Cundall & Strack (1979); Itasca PFC linear model; seed 000_5b4a8e1c8e19d35b.txt;
/// LAMMPS pair gran/hooke/history (Brilliantov et al. 1996, Silbert et al. 2001).
struct LinearContact {
    static constexpr std::string_view name = "linear";

    using NormalMode = dem::NormalMode;
    using SlipRule = dem::SlipRule;
    using Params = ContactParams;

    struct Result {
        Real normal_force;      // F_n [N], along n (positive = repulsive)
        Vec3 tangential_force;  // F_t [N] on body i
        Real damping_work;      // energy the dashpots took this step [J]
        Real friction_work;     // energy the slider took this step [J]
        bool sliding;
    };

    /// The model's springs: constant.
    TALUS_HD static Springs springs(const ContactParams& p, Real /*overlap*/, Real /*ri*/, Real /*rj*/) {
        return {p.normal_stiffness, p.normal_stiffness, p.shear_stiffness, 0.5};
    }
    /// The restitution of a normal impact with damping ratio beta (damping.hpp).
    static Real restitution(Real beta, NormalMode mode);
    // Scenario keys (contact_params.hpp; defined in scenario/contact_model_keys.cpp).
    static std::vector<Key> material_keys();
    static void read_material(TableReader& r, ElasticConstants& e);
    static std::vector<std::pair<std::string, double>> material_values(const ElasticConstants& e);
    /// The contact of two materials: the bodies' springs in series (seed 000 Eq. 1).
    static void mix(const ElasticConstants& a, const ElasticConstants& b, ContactParams& p) {
        p.normal_stiffness = a.normal_stiffness * b.normal_stiffness / (a.normal_stiffness + b.normal_stiffness);
        p.shear_stiffness = a.shear_stiffness * b.shear_stiffness / (a.shear_stiffness + b.shear_stiffness);
    }

    TALUS_HD static Real dashpot(Real damping, bool is_rate, Real m_eff, Real k) {
        return is_rate ? damping * m_eff : 2.0 * damping * std::sqrt(m_eff * k);
    }

    /// One contact update with the linear springs of p. n points from body j to body i;
    /// v_n = (v_i - v_j).n; v_t = tangential relative velocity at the contact point (i relative
    /// to j); shear = history spring xi [m], updated in place.
    TALUS_HD TALUS_INLINE static Result evaluate(const Params& p, Real overlap, const Vec3& n, Real v_n, const Vec3& v_t, Real m_eff, Vec3& shear,
                                                 Real dt) {
        return evaluate(p, springs(p, overlap, 0, 0), p.friction, overlap, n, v_n, v_t, m_eff, shear, dt);
    }

    /// The same update with the friction coefficient mu in place of p.friction (a joint's, or a
    /// friction law's).
    TALUS_HD TALUS_INLINE static Result evaluate(const Params& p, Real mu, Real overlap, const Vec3& n, Real v_n, const Vec3& v_t, Real m_eff,
                                                 Vec3& shear, Real dt) {
        return evaluate(p, springs(p, overlap, 0, 0), mu, overlap, n, v_n, v_t, m_eff, shear, dt);
    }

    /// The update with any model's springs k at this overlap (contact_models.hpp): the spring
    /// force is k.normal x overlap, the dashpots are fractions of critical for k.tangent and
    /// k.shear, the history spring's stiffness is k.shear.
    TALUS_HD TALUS_INLINE static Result evaluate(const Params& p, const Springs& k, Real mu, Real overlap, const Vec3& n, Real v_n, const Vec3& v_t,
                                                 Real m_eff, Vec3& shear, Real dt) {
        const Real c_n = dashpot(p.normal_damping, p.damping_is_rate, m_eff, k.tangent);
        const Real c_t = dashpot(p.shear_damping, p.damping_is_rate, m_eff, k.shear);
        const Real f_spring = k.normal * overlap;
        Real f_n = f_spring - c_n * v_n;
        if (p.normal_mode == NormalMode::no_tension && f_n < 0) f_n = 0;
        Real damping_work = -(f_n - f_spring) * v_n * dt;

        // Increment the history spring, then keep it in the current tangent plane.
        shear += v_t * dt;
        const Real shear_len2_before = norm2(shear);
        shear -= dot(shear, n) * n;
        if (p.slip_rule == SlipRule::pfc && shear_len2_before > 0) {
            // PFC rotates the shear force with the contact plane: keep its magnitude.
            const Real len2 = norm2(shear);
            if (len2 > 0) shear *= std::sqrt(shear_len2_before / len2);
        }
        const Real k_t = k.shear;
        Vec3 f_t;
        bool sliding = false;
        Real friction_work = 0;
        if (p.slip_rule == SlipRule::lammps) {
            f_t = -(k_t * shear + c_t * v_t);
            const Real f_max = mu * std::fabs(f_n);
            const Real f_t_len2 = norm2(f_t);
            if (f_t_len2 > f_max * f_max) {  // squares: no square root for a sticking contact
                sliding = true;
                const Real f_t_len = std::sqrt(f_t_len2);
                const Vec3 trial = shear;
                if (shear_len2_before != 0) {
                    const Real s = f_max / f_t_len;
                    const Vec3 damp_disp = (c_t / k_t) * v_t;
                    shear = s * (shear + damp_disp) - damp_disp;
                    f_t *= s;
                } else {
                    f_t = Vec3{};
                }
                // Work of the slider: spring force times the slip (the part of the relative
                // displacement the spring did not keep).
                friction_work = k_t * norm(shear) * norm(trial - shear);
            }
            // The reset keeps the dashpot part whole: F_t = -k_t xi_new - c_t v_t.
            damping_work += c_t * norm2(v_t) * dt;
        } else {
            f_t = -k_t * shear;
            const Real f_normal = f_spring > 0 ? f_spring : 0;
            const Real f_max = mu * f_normal;
            const Real f_t_len2 = norm2(f_t);
            if (f_t_len2 > f_max * f_max) {
                sliding = true;
                const Real f_t_len = std::sqrt(f_t_len2);
                const Real s = f_max / f_t_len;
                // Work of the slider: the Coulomb force times the slip it allowed.
                friction_work = f_max * (f_t_len - f_max) / k_t;
                shear *= s;
                f_t *= s;
            } else {
                f_t -= c_t * v_t;
                damping_work += c_t * norm2(v_t) * dt;
            }
        }
        return {f_n, f_t, damping_work, friction_work, sliding};
    }

    /// Elastic energy stored in a contact's springs [J], for any model's springs.
    TALUS_HD static Real elastic_energy(const Springs& s, Real overlap, const Vec3& shear) {
        return s.energy * s.normal * overlap * overlap + 0.5 * s.shear * norm2(shear);
    }
};

/// Rolling resistance, elastic-plastic spring (Ai et al. 2011, type C without viscous part).
///   M_r += -k_r omega_rel dt, |M_r| <= mu_r R_eff |F_n|,  k_r = 2.25 k_n mu_r^2 R_eff^2
/// Units: mu_r [-], R_eff = r_i r_j / (r_i + r_j) [m], F_n [N], omega [rad/s], M_r [N m].
/// Valid for mu_r small (< 0.3); resists rolling of a contact, not twisting.
/// Citation: Ai, Chen, Rotter & Ooi (2011), Powder Technology 206, 269-282.
struct RollingResistance {
    static constexpr std::string_view name = "rolling_epsd";

    /// Updates the rolling moment history `moment` (acting on body i) in place and returns the
    /// energy the plastic limit dissipated this step [J].
    TALUS_HD static Real evaluate(Real rolling_friction, Real normal_stiffness, Real r_eff, Real f_n, const Vec3& n, const Vec3& omega_rel,
                                  Vec3& moment, Real dt) {
        const Real k_r = 2.25 * normal_stiffness * rolling_friction * rolling_friction * r_eff * r_eff;
        Vec3 w = omega_rel - dot(omega_rel, n) * n;  // rolling part only
        moment -= dot(moment, n) * n;
        moment -= (k_r * dt) * w;
        const Real m_max = rolling_friction * r_eff * (f_n > 0 ? f_n : 0);
        const Real len2 = norm2(moment);
        if (len2 > m_max * m_max && len2 > 0) {
            const Real e_before = 0.5 * len2 / k_r;
            moment *= m_max / std::sqrt(len2);
            return e_before - 0.5 * m_max * m_max / k_r;
        }
        return 0;
    }
};

}  // namespace talus::dem
