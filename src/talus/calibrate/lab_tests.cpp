#include "talus/calibrate/lab_tests.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "talus/core/error.hpp"
#include "talus/scenario/build.hpp"

namespace talus::calibrate {

namespace {

constexpr int sample_every = 20;  // steps between points of a curve

struct Specimen {
    scenario::BuiltSimulation built;
    double diameter = 0;           // mean particle diameter [m]
    double width = 0, height = 0;  // [m]
    double area = 0;               // loaded section: W x W (3D), W x 1 m (2D) [m2]
};

/// A box of the group's body material and fill, bonded by the group's own [[bond]] tables.
Specimen make_specimen(const scenario::Scenario& sc, const LabOptions& o, double height_factor) {
    const scenario::BodySpec* body = nullptr;
    std::vector<std::string> groups;
    for (const auto& b : sc.bodies) {
        groups.push_back(b.group);
        if (b.group == o.group && !body) body = &b;
    }
    if (!body)
        throw InputError(
            Diagnostic{sc.file.string(), 0, 0, "--group",
                       fmt::format("no [[body]] of group \"{}\" to make a specimen of; bodies' groups: {}", o.group, fmt::join(groups, ", "))});
    scenario::Scenario sp;
    sp.file = sc.file;
    sp.simulation = sc.simulation;
    sp.simulation.gravity = Vec3{};
    sp.simulation.dt.reset();
    sp.materials = sc.materials;
    for (const auto& b : sc.bonds)
        if (b.group_a == o.group && b.group_b == o.group) sp.bonds.push_back(b);
    if (sp.bonds.empty())
        throw InputError(
            Diagnostic{sc.file.string(), body->line, 1, "--group",
                       fmt::format("group \"{}\" has no [[bond]] within it; expected groups = [\"{}\"] in a [[bond]]", o.group, o.group)});
    const auto& f = body->fill;
    Specimen s;
    s.diameter = f.kind == "lattice" ? 2 * f.radius : f.radius_min + f.radius_max;
    s.width = o.diameters_across * s.diameter;
    s.height = height_factor * s.width;
    const int dim = sc.simulation.dimension;
    s.area = dim == 3 ? s.width * s.width : s.width;
    scenario::BodySpec b = *body;
    b.fixed = false;
    b.velocity = Vec3{};
    b.region = scenario::RegionSpec{};
    b.region.kind = "box";
    b.region.min = Vec3{-0.5 * s.width, -0.5 * s.width, 0};
    b.region.max = Vec3{0.5 * s.width, 0.5 * s.width, s.height};
    if (b.fill.kind == "deposit" && !b.fill.gravity) b.fill.gravity = Vec3{0, 0, -9.81};  // rained in, then loaded without gravity
    sp.bodies.push_back(b);
    scenario::StageSpec bond_after_relaxing;  // bonds made after the packing relaxed (below)
    bond_after_relaxing.install = true;
    sp.stages.push_back(bond_after_relaxing);
    s.built = scenario::build_simulation(sp, o.threads);
    dem::Solver& solver = s.built.solver;
    for (auto& c : solver.classes) c.local_damping = 0.7;
    // The fill leaves small overlaps, a locked-in pressure that would stretch the bonds: the
    // unbonded packing first relaxes (no gravity, free boundary) until its contacts' strain
    // energy is nearly gone, then the bonds are made.
    solver.initialize();
    const double e0 = solver.energy().elastic;
    for (long long k = 1; k <= 20000 && e0 > 0; ++k) {
        solver.step();
        if (k % 100 == 0 && solver.energy().elastic < 1e-4 * e0) break;
    }
    scenario::install_bonds_and_anchors(s.built, sp);
    // Particles without a bond would be shot off the unconfined specimen by the fill's small
    // overlaps: like PFC's floaters, they are taken out.
    std::vector<char> bonded(solver.particles.size(), 0);
    for (const auto& bond : solver.bonds) bonded[static_cast<std::size_t>(bond.i)] = bonded[static_cast<std::size_t>(bond.j)] = 1;
    if (const auto loose = static_cast<std::size_t>(std::count(bonded.begin(), bonded.end(), 0)))
        spdlog::info("specimen: {} of {} particles have no bond and are left out", loose, bonded.size());
    solver.keep_particles(bonded);
    solver.rest_here();
    return s;
}

/// Makes particle i part of a platen (moved at a prescribed velocity).
void grip(dem::Solver& s, const scenario::Scenario& sc, std::size_t i) {
    const auto& m = sc.materials[static_cast<std::size_t>(s.particles.material[i])];
    s.particles.set_solid(i, s.particles.radius[i], m.density, s.settings.dimension, true);
}

/// Least-squares slope of y against x.
double slope(const std::vector<double>& x, const std::vector<double>& y) {
    const double n = static_cast<double>(x.size());
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
        sx += x[k];
        sy += y[k];
        sxx += x[k] * x[k];
        sxy += x[k] * y[k];
    }
    const double den = n * sxx - sx * sx;
    return den > 0 ? (n * sxy - sx * sy) / den : 0;
}

}  // namespace

UcsResult uniaxial_compression(const scenario::Scenario& sc, const LabOptions& o) {
    Specimen sp = make_specimen(sc, o, 2);
    dem::Solver& s = sp.built.solver;
    dem::Particles& p = s.particles;
    const int dim = s.settings.dimension;
    double zmin = 1e300, zmax = -1e300;
    for (const Vec3& x : p.position) {
        zmin = std::min(zmin, x.z);
        zmax = std::max(zmax, x.z);
    }
    std::vector<int> role(p.size(), 0);  // by particle id (the solver reorders its arrays): +1 top platen, -1 bottom platen
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.position[i].z > zmax - sp.diameter)
            role[static_cast<std::size_t>(p.id[i])] = 1;
        else if (p.position[i].z < zmin + sp.diameter)
            role[static_cast<std::size_t>(p.id[i])] = -1;
        if (role[static_cast<std::size_t>(p.id[i])]) grip(s, sc, i);
    }
    s.initialize();
    const double dt = s.settings.dt;
    // Platen centres' distance: the gauge length of the strain.
    double ztop = 0, zbot = 0, ntop = 0, nbot = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (role[static_cast<std::size_t>(p.id[i])] > 0) {
            ztop += p.position[i].z;
            ++ntop;
        }
        if (role[static_cast<std::size_t>(p.id[i])] < 0) {
            zbot += p.position[i].z;
            ++nbot;
        }
    }
    const double gauge = ztop / ntop - zbot / nbot;
    const double v = 0.5 * o.strain_per_step * gauge / dt;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (role[static_cast<std::size_t>(p.id[i])]) p.velocity[i] = Vec3{0, 0, -role[static_cast<std::size_t>(p.id[i])] * v};
    const double zc = 0.5 * (zmin + zmax);
    UcsResult r;
    r.particles = p.size();
    r.bonds = s.bonds.size();
    r.width = sp.width;
    r.height = sp.height;
    spdlog::info("uniaxial compression: {} particles, {} bonds, specimen {:.4g} x {:.4g} m, platens at {:.3g} m/s (strain {:.2g} per step)",
                 r.particles, r.bonds, sp.width, sp.height, v, o.strain_per_step);
    const long long max_steps = static_cast<long long>(o.max_strain / o.strain_per_step) + 1;
    const double t0 = s.time();
    for (long long k = 1; k <= max_steps; ++k) {
        s.step();
        if (k % sample_every) continue;
        // Platens move with prescribed velocities, so their particles' force is the reaction.
        double ftop = 0, fbot = 0, num = 0, den = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            if (role[static_cast<std::size_t>(p.id[i])] > 0)
                ftop += p.force[i].z;
            else if (role[static_cast<std::size_t>(p.id[i])] < 0)
                fbot += p.force[i].z;
            else if (std::fabs(p.initial_position[i].z - zc) < 0.25 * sp.height) {
                // Lateral strain: least-squares fit of u = e (x0 - xc) over the middle half.
                const Vec3 u = p.position[i] - p.initial_position[i], x0 = p.initial_position[i];
                num += u.x * x0.x + (dim == 3 ? u.y * x0.y : 0);
                den += x0.x * x0.x + (dim == 3 ? x0.y * x0.y : 0);
            }
        }
        const double strain = 2 * v * (s.time() - t0) / gauge;
        const double stress = 0.5 * (ftop - fbot) / sp.area;  // compression positive: the top platen is pushed up
        r.curve.push_back({strain, stress, den > 0 ? num / den : 0});
        if (stress > r.ucs) {
            r.ucs = stress;
            r.peak_strain = strain;
        }
        if (r.ucs > 0 && stress < 0.7 * r.ucs) r.softened = true;
        if (r.ucs > 0 && stress < 0.5 * r.ucs) break;
    }
    std::vector<double> e, sig, lat;
    for (const auto& c : r.curve) {
        if (c[0] > r.peak_strain) break;
        if (c[1] >= 0.1 * r.ucs && c[1] <= 0.5 * r.ucs) {
            e.push_back(c[0]);
            sig.push_back(c[1]);
            lat.push_back(c[2]);
        }
    }
    r.young = slope(e, sig);
    r.poisson = slope(e, lat);  // axial strain counts shortening, lateral strain widening, both positive
    r.broken_tension = s.bonds_broken_tension();
    r.broken_shear = s.bonds_broken_shear();
    return r;
}

ShearResult direct_shear(const scenario::Scenario& sc, const LabOptions& o, double normal_stress) {
    Specimen sp = make_specimen(sc, o, 1);
    dem::Solver& s = sp.built.solver;
    dem::Particles& p = s.particles;
    const int dim = s.settings.dimension;
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (const Vec3& x : p.position)
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], x[a]);
            hi[a] = std::max(hi[a], x[a]);
        }
    const double d = sp.diameter, zc = 0.5 * (lo.z + hi.z);
    // The box: each half is its end layer plus its side walls, one diameter thick, meeting at
    // mid-height, where the specimen shears. The two halves do not touch each other (their
    // contact has no stiffness, bonds between them are cut): the forces on a half are the
    // specimen's alone.
    std::vector<int> role(p.size(), 0);  // by particle id: +1 upper half (moves), -1 lower half (held)
    double upper_mass = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec3& x = p.position[i];
        const bool side = x.x < lo.x + d || x.x > hi.x - d || (dim == 3 && (x.y < lo.y + d || x.y > hi.y - d));
        int& r = role[static_cast<std::size_t>(p.id[i])];
        if (x.z > hi.z - d || (side && x.z >= zc))
            r = 1;
        else if (x.z < lo.z + d || side)
            r = -1;
        if (r) grip(s, sc, i);
        if (r > 0) upper_mass += p.mass[i];
    }
    {
        const int specimen = s.class_count() - 1;  // the specimen's one class, and one per half
        const int up = s.add_contact_class(specimen), low = s.add_contact_class(specimen);
        s.set_contact_params(up, low, dem::LinearContact::Params{});
        for (std::size_t i = 0; i < p.size(); ++i) {
            const int r = role[static_cast<std::size_t>(p.id[i])];
            if (r) p.contact_class[i] = r > 0 ? up : low;
        }
        std::erase_if(s.bonds, [&](const dem::Bond& b) {
            return role[static_cast<std::size_t>(p.id[static_cast<std::size_t>(b.i)])] *
                       role[static_cast<std::size_t>(p.id[static_cast<std::size_t>(b.j)])] <
                   0;
        });
    }
    s.initialize();
    const double dt = s.settings.dt;
    const double target = normal_stress * sp.area;
    // The upper half is a loaded platen in z (a dead load with a dashpot), driven in x.
    double vz = 0, vx = 0;
    auto forces = [&](double& fz_up, double& fx_up, double& fx_low) {
        fz_up = fx_up = fx_low = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            if (role[static_cast<std::size_t>(p.id[i])] > 0) {
                fz_up += p.force[i].z;
                fx_up += p.force[i].x;
            } else if (role[static_cast<std::size_t>(p.id[i])] < 0)
                fx_low += p.force[i].x;
        }
    };
    auto advance = [&]() {
        double fz, fxu, fxl;
        forces(fz, fxu, fxl);
        vz = 0.95 * (vz + dt * (fz - target) / upper_mass);
        for (std::size_t i = 0; i < p.size(); ++i)
            if (role[static_cast<std::size_t>(p.id[i])] > 0) p.velocity[i] = Vec3{vx, 0, vz};
        s.step();
    };
    ShearResult r;
    r.normal_stress = normal_stress;
    // Consolidate under the normal stress before shearing.
    for (long long k = 0; k < 20000; ++k) {
        advance();
        double fz, fxu, fxl;
        forces(fz, fxu, fxl);
        if (k > 500 && std::fabs(fz - target) < 0.01 * target && std::fabs(vz) * dt < 1e-7 * d) break;
    }
    double zref = 0, n_up = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (role[static_cast<std::size_t>(p.id[i])] > 0) {
            zref += p.position[i].z;
            ++n_up;
        }
    zref /= n_up;
    const double shear_limit = 0.1 * sp.width;
    vx = 2 * o.strain_per_step * sp.width / dt;
    spdlog::info("direct shear at {:.4g} Pa: {} particles, {} bonds, box {:.4g} m, shearing at {:.3g} m/s to {:.3g} m", normal_stress, p.size(),
                 s.bonds.size(), sp.width, vx, shear_limit);
    double moved = 0;
    for (long long k = 1; moved < shear_limit; ++k) {
        advance();
        moved += vx * dt;
        if (k % sample_every) continue;
        double fz, fxu, fxl;
        forces(fz, fxu, fxl);
        double z = 0;
        for (std::size_t i = 0; i < p.size(); ++i)
            if (role[static_cast<std::size_t>(p.id[i])] > 0) z += p.position[i].z;
        const double tau = 0.5 * (fxl - fxu) / sp.area;
        r.curve.push_back({moved, tau, z / n_up - zref});
        if (tau > r.peak) {
            r.peak = tau;
            r.peak_displacement = moved;
        }
    }
    double sum = 0, n = 0;
    for (const auto& c : r.curve)
        if (c[0] >= 0.8 * shear_limit) {
            sum += c[1];
            ++n;
        }
    r.residual = n > 0 ? sum / n : 0;
    return r;
}

Json to_json(const UcsResult& r) {
    return {{"particles", r.particles},
            {"bonds", r.bonds},
            {"width_m", r.width},
            {"height_m", r.height},
            {"ucs_Pa", r.ucs},
            {"peak_strain", r.peak_strain},
            {"young_modulus_Pa", r.young},
            {"poisson_ratio", r.poisson},
            {"softened", r.softened},
            {"bonds_broken_tension", r.broken_tension},
            {"bonds_broken_shear", r.broken_shear}};
}

Json to_json(double normal_stress, const ShearResult& r) {
    return {{"normal_stress_Pa", normal_stress}, {"peak_Pa", r.peak}, {"residual_Pa", r.residual}, {"peak_displacement_m", r.peak_displacement}};
}

}  // namespace talus::calibrate
