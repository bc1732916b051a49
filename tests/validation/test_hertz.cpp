// The Hertz-Mindlin contact model against Hertz's impact solution (Johnson, Contact Mechanics,
// 1985, section 11.4) and Mindlin's tangential stiffness. An elastic sphere hitting a wall or
// another sphere at speed v, with F = K delta^(3/2), K = 4/3 E* sqrt(R*):
//   maximum overlap  delta_max = (5 m* v^2 / (4 K))^(2/5)
//   contact time     t_c = 2 (delta_max / v) I,  I = integral_0^1 (1 - x^(5/2))^(-1/2) dx
//                        = sqrt(pi) Gamma(7/5) / Gamma(9/10) = 1.4716
//   rebound speed    v (no damping); the elastic energy at delta_max is the kinetic energy 1/2 m* v^2.
// Tolerances: about 1000 steps a contact, so velocity Verlet and the step at which the contact
// is seen to begin and end cost ~0.1 %; the bounds are 0.5 %.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <numbers>

#include "talus/dem/contact_models.hpp"
#include "talus/dem/damping.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

constexpr double radius = 0.05, youngs = 70e9, poisson = 0.25, density = 2600;

std::string impact_scene(double v, bool two_spheres, const std::string& damping = "") {
    std::string s = fmt::format(R"(
[simulation]
duration = "1 s"
dt = "2e-7 s"
gravity = [0, 0, 0]
[[material]]
name = "glass"
density = {}
contact_model = "hertz"
youngs_modulus = "{} Pa"
poisson_ratio = {}
friction = 0.0
{}
)",
                                density, youngs, poisson, damping);
    if (two_spheres) {
        s += fmt::format("[[particle]]\nposition = [0, 0, 0]\nradius = {}\nmaterial = \"glass\"\nvelocity = [0, 0, {}]\n", radius, v / 2);
        s += fmt::format("[[particle]]\nposition = [0, 0, {}]\nradius = {}\nmaterial = \"glass\"\nvelocity = [0, 0, {}]\n", 2 * radius + 1e-6, radius,
                         -v / 2);
    } else {
        s += "[[wall]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\nmaterial = \"glass\"\n";
        s += fmt::format("[[particle]]\nposition = [0, 0, {}]\nradius = {}\nmaterial = \"glass\"\nvelocity = [0, 0, {}]\n", radius + 1e-6, radius, -v);
    }
    return s;
}

struct Impact {
    double max_overlap = 0, contact_time = 0, rebound = 0, elastic_at_max = 0;
};

/// Steps through one impact; the overlap is the gap between the centres short of touching.
Impact simulate(double v, bool two_spheres, const std::string& damping = "") {
    auto sim = test::build(impact_scene(v, two_spheres, damping));
    dem::Solver& s = sim.solver;
    auto overlap = [&] {
        const auto& x = s.particles.position;
        return two_spheres ? 2 * radius - std::fabs(x[1].z - x[0].z) : radius - x[0].z;
    };
    Impact out;
    double start = -1;
    for (int step = 0; step < 200000; ++step) {
        s.step();
        const double d = overlap();
        if (d > 0 && start < 0) start = s.time();
        if (d > out.max_overlap) {
            out.max_overlap = d;
            out.elastic_at_max = s.energy().elastic;
        }
        if (start >= 0 && d <= 0) {
            out.contact_time = s.time() - start;
            break;
        }
    }
    const auto& vel = s.particles.velocity;
    out.rebound = two_spheres ? std::fabs(vel[1].z - vel[0].z) : vel[0].z;
    return out;
}

struct Theory {
    double m_eff, r_eff, e_eff;
};
Theory theory(bool two_spheres) {
    const double m = density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
    const double e_one = youngs / (1 - poisson * poisson);  // 1/E* sums over the two bodies
    return two_spheres ? Theory{m / 2, radius / 2, e_one / 2} : Theory{m, radius, e_one / 2};  // the wall: the same glass
}

}  // namespace

TEST(Hertz, ElasticImpactMatchesHertzTheory) {
    const double integral = std::sqrt(std::numbers::pi) * std::tgamma(1.4) / std::tgamma(0.9);
    for (bool two : {false, true})
        for (double v : {0.1, 1.0, 3.0}) {
            const Theory t = theory(two);
            const double k = 4.0 / 3.0 * t.e_eff * std::sqrt(t.r_eff);
            const double delta_max = std::pow(5 * t.m_eff * v * v / (4 * k), 0.4);
            const double t_c = 2 * delta_max / v * integral;
            const Impact m = simulate(v, two);
            const std::string what = fmt::format("{} at {} m/s", two ? "two spheres" : "sphere on a wall", v);
            std::printf("hertz %s: delta_max %.5g (theory %.5g), t_c %.5g s (%.5g), rebound %.5f m/s\n", what.c_str(), m.max_overlap, delta_max,
                        m.contact_time, t_c, m.rebound);
            EXPECT_NEAR(m.max_overlap, delta_max, 0.005 * delta_max) << what;
            EXPECT_NEAR(m.contact_time, t_c, 0.005 * t_c) << what;
            EXPECT_NEAR(m.rebound, v, 0.005 * v) << what;
            // All the kinetic energy is in the Hertz spring at the deepest point (the 2/5 of 2/5 K delta^(5/2)).
            EXPECT_NEAR(m.elastic_at_max, 0.5 * t.m_eff * v * v, 0.005 * 0.5 * t.m_eff * v * v) << what;
        }
}

TEST(Hertz, RestitutionIsReachedAtEverySpeed) {
    // The dashpot is a fraction of critical for the tangent stiffness: the rebound ratio is the
    // same at every speed (damping.hpp), and the converted ratio gives the asked restitution.
    for (const char* mode : {"full", "no_tension"})
        for (double e : {0.3, 0.6, 0.9}) {
            const std::string damping = fmt::format("restitution = {}\nnormal_damping_mode = \"{}\"", e, mode);
            const double slow = simulate(0.1, false, damping).rebound / 0.1, fast = simulate(3.0, false, damping).rebound / 3.0;
            std::printf("hertz restitution %s target %.2f: at 0.1 m/s %.4f, at 3 m/s %.4f\n", mode, e, slow, fast);
            EXPECT_NEAR(slow, e, 0.01 * e) << mode << " e = " << e;
            EXPECT_NEAR(fast, e, 0.01 * e) << mode << " e = " << e;
            EXPECT_NEAR(slow, fast, 0.002) << mode << " e = " << e;
        }
}

TEST(Hertz, MindlinTangentialOverNormalStiffness) {
    // Mindlin (1949): for two bodies of one material, k_t / k_n = 2 (1 - nu) / (2 - nu), with k_n
    // the tangent normal stiffness dF_n/d delta, measured here by finite differences of the
    // evaluator's force, and k_t from a small tangential displacement that does not slip.
    dem::ContactParams p;
    p.model = *dem::contact_model_tag("hertz");
    p.friction = 1;
    const dem::ElasticConstants glass{0, 0, youngs, poisson};
    dem::mix_elastic(glass, glass, p);
    const double r_eff = radius / 2, delta = 1e-5, h = 1e-9, xi = 1e-8;
    auto force = [&](double d, const Vec3& slip) {
        Vec3 shear{};
        const auto k = dem::contact_springs(p, d, radius, radius);  // R* = radius / 2 = r_eff
        return dem::LinearContact::evaluate(p, k, p.friction, d, Vec3{0, 0, 1}, 0.0, slip, 1.0, shear, 1.0);
    };
    const double k_n = (force(delta + h, Vec3{}).normal_force - force(delta - h, Vec3{}).normal_force) / (2 * h);
    const double k_t = -force(delta, Vec3{xi, 0, 0}).tangential_force.x / xi;
    EXPECT_NEAR(k_n, 2 * p.modulus * std::sqrt(r_eff * delta), 1e-6 * k_n);
    EXPECT_NEAR(k_t / k_n, 2 * (1 - poisson) / (2 - poisson), 1e-6);
}

TEST(Hertz, AutomaticTimeStepIsStableForTheImpact) {
    // dt = "auto": the tangent stiffness at 1 % of the radius bounds the stiffest contact of a
    // 3 m/s impact (overlap 0.5 % of the radius), so the rebound is still elastic.
    std::string s = impact_scene(3.0, false);
    s.replace(s.find("dt = \"2e-7 s\""), 13, "dt = \"auto\"");
    auto sim = test::build(s);
    EXPECT_GT(sim.solver.settings.dt, 1e-6);  // far coarser than the analytical runs'
    test::run_for(sim.solver, 0.002);
    EXPECT_NEAR(sim.solver.particles.velocity[0].z, 3.0, 0.06);  // ~25 steps a contact: Verlet within 2 %
}
