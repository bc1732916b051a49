#include "talus/scenario/fill.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <spdlog/spdlog.h>

#include "talus/backend/backend.hpp"
#include "talus/core/error.hpp"
#include "talus/core/interrupt.hpp"
#include "talus/core/rng.hpp"
#include "talus/dem/solver.hpp"
#include "talus/geometry/solid.hpp"
#include "talus/geometry/cell_list.hpp"
#include "talus/terrain/heightfield.hpp"

namespace talus::scenario {

namespace {

using Projection = std::function<std::optional<Vec3>(const Vec3&, Real)>;

/// The fills' neighbour grid (geometry/cell_list.hpp) over spheres, each cell's spheres visited
/// newest first: the order in which the fills have always summed their pushes, so that a fill
/// gives the same packing bit for bit (another order moves it in the last bits).
class SphereCells {
public:
    SphereCells(const Vec3& lo, const Vec3& hi, Real range, const std::vector<Sphere>& spheres, int dim)
            : m_cells(geometry::grid_for_points(lo, hi, range, spheres.size(), dim)) {
        file(spheres);
    }
    void file(const std::vector<Sphere>& spheres) {
        m_count = spheres.size();
        m_cells.file_points(m_count, [&](std::size_t k) { return spheres[m_count - 1 - k].position; });
    }
    /// f(j) for every sphere j in the cells around p.
    template <class F>
    void near(const Vec3& p, F&& f) const {
        m_cells.for_each_near(p, [&](std::int32_t k) { f(m_count - 1 - static_cast<std::size_t>(k)); });
    }

private:
    geometry::CellList m_cells;
    std::size_t m_count = 0;
};

/// Radii uniform in [rmin, rmax] until their solid volume reaches `volume` (or `count` of them).
std::vector<Real> draw_radii(const FillSpec& f, Real volume, int dim, Rng& rng) {
    std::vector<Real> radii;
    Real total = 0;
    while (f.count ? radii.size() < static_cast<std::size_t>(*f.count) : total < volume) {
        radii.push_back(f.radius_min == f.radius_max ? f.radius_min : rng.uniform(f.radius_min, f.radius_max));
        total += geometry::ball_volume(radii.back(), dim);
    }
    return radii;
}

/// The mean volume of a ball with radius uniform in [rmin, rmax] (the mean of r^3, or r^2 in 2D).
Real mean_ball_volume(Real rmin, Real rmax, int dim) {
    if (rmax <= rmin) return geometry::ball_volume(rmin, dim);
    const int k = dim + 1;  // the integral of r^dim is r^(dim+1) / (dim+1)
    const Real mean_power = (std::pow(rmax, k) - std::pow(rmin, k)) / (k * (rmax - rmin));
    return geometry::ball_volume(1, dim) * mean_power;
}

/// Share of the box around the region that the deposit fill rains into (the cut removes the rest).
Real deposit_footprint(const Region& region) {
    const Vec3 lo = region.lower(), hi = region.upper();
    const Real box_area = region.dimension() == 2 ? hi.x - lo.x : (hi.x - lo.x) * (hi.y - lo.y);
    return std::clamp(region.map_area() / box_area, 0.05, 1.0);
}
constexpr Real deposit_overfill = 1.3;                                 // rain 30 % more than a loose packing of the region holds
Real deposit_rain_porosity(int dim) { return dim == 3 ? 0.42 : 0.2; }  // a loose random packing

/// Random centres where `place` accepts the particle, in the box [lo, hi].
void scatter(std::vector<Sphere>& out, const std::vector<Real>& radii, Vec3 lo, Vec3 hi, int dim, Rng& rng, const Projection& place) {
    for (Real r : radii) {
        throw_if_interrupted();
        for (int attempt = 0;; ++attempt) {
            if (attempt == 20000)
                throw InputError(Diagnostic{"", 0, 0, "fill",
                                            fmt::format("found no place for a particle of radius {:.3g} m in 20000 tries; "
                                                        "expected a region thicker than one particle",
                                                        r)});
            Vec3 p{rng.uniform(lo.x, hi.x), dim == 2 ? 0.0 : rng.uniform(lo.y, hi.y), rng.uniform(lo.z, hi.z)};
            if (auto q = place(p, r); q && norm(*q - p) <= r) {
                out.push_back({*q, r});
                break;
            }
        }
    }
}

/// Pushes overlapping particles apart (each pair by its overlap, shared equally; Jacobi
/// sweeps) and projects them back where `place` allows, until no overlap exceeds `tolerance`
/// x the smaller radius. The radii grow to their size over the first sweeps (from 80 %), which
/// lets crowded places spread out before they jam. Returns the largest overlap left (over the
/// smaller radius).
Real relax(std::vector<Sphere>& s, Vec3 lo, Vec3 hi, int dim, Real tolerance, int max_sweeps, const Projection& place) {
    Real rmax = 0;
    for (const auto& p : s) rmax = std::max(rmax, p.radius);
    SphereCells grid(lo, hi, 2 * rmax, s, dim);
    std::vector<Vec3> push(s.size());
    std::vector<Real> worst_overlap(s.size());
    const int growth_sweeps = std::min(200, max_sweeps / 4);
    Real max_overlap = 0;
    for (int sweep = 0;; ++sweep) {
        throw_if_interrupted();
        const Real scale = sweep < growth_sweeps ? 0.8 + 0.2 * sweep / growth_sweeps : 1.0;
        if (sweep > 0) grid.file(s);
        // Each particle's push (Jacobi: from the positions before the sweep) and worst overlap.
        backend::for_each(backend::Host{}, s.size(), [&](std::size_t i) {
            Vec3 d_i;
            Real worst = 0;
            grid.near(s[i].position, [&](std::size_t j) {
                if (j == i) return;
                Vec3 d = s[i].position - s[j].position;
                const Real dist = norm(d), ov = scale * (s[i].radius + s[j].radius) - dist;
                if (ov <= 0) return;
                d = dist < 1e-12 ? Vec3{i < j ? 1.0 : -1.0, 0, 0} : (1 / dist) * d;  // coincident: split along x
                d_i += (0.5 * ov) * d;
                worst = std::max(worst, ov / (scale * std::min(s[i].radius, s[j].radius)));
            });
            push[i] = d_i;
            worst_overlap[i] = worst;
        });
        max_overlap = backend::reduce(
            backend::Host{}, s.size(), Real{0}, [&](std::size_t i) { return worst_overlap[i]; }, [](Real a, Real b) { return std::max(a, b); });
        if ((scale == 1.0 && max_overlap <= tolerance) || sweep >= max_sweeps) break;
        backend::for_each(backend::Host{}, s.size(), [&](std::size_t i) {
            // Where the full push leaves the region, half of it may not.
            for (Real part : {1.0, 0.5, 0.25}) {
                if (auto q = place(s[i].position + part * push[i], s[i].radius)) {
                    s[i].position = *q;
                    break;
                }
            }
        });
    }
    return max_overlap;
}

}  // namespace

Real estimated_particle_count(const FillSpec& f, const Region& region) {
    const int dim = region.dimension();
    const Real volume = region.volume();
    if (f.kind == "lattice") {
        const Real s = f.spacing.value_or(2 * f.radius);
        // The space one site takes: s^3 cubic, s^3 / sqrt(2) hexagonal close packed (2D: s^2, s^2 sqrt(3) / 2).
        const Real cell = f.packing == "cubic" ? std::pow(s, dim) : (dim == 3 ? s * s * s / std::sqrt(2.0) : s * s * std::sqrt(3.0) / 2);
        return volume / cell;
    }
    if (f.count) return static_cast<Real>(*f.count);
    const Real ball = mean_ball_volume(f.radius_min, f.radius_max, dim);
    if (f.kind == "random") return (1 - f.porosity) * volume / ball;
    return deposit_overfill * (1 - deposit_rain_porosity(dim)) * volume / deposit_footprint(region) / ball;
}

FillResult fill_lattice(const FillSpec& f, const Region& region, std::uint64_t seed) {
    const int dim = region.dimension();
    const Real r = f.radius;
    const Vec3 lo = region.lower(), hi = region.upper();
    std::vector<Vec3> sites;
    const auto count = [](Real extent, Real step) { return std::max(0, static_cast<int>(std::floor(extent / step + 1e-9))); };
    if (f.packing == "cubic") {
        const Real s = f.spacing.value_or(2 * r);
        const int nx = count(hi.x - lo.x, s), ny = dim == 2 ? 1 : count(hi.y - lo.y, s), nz = count(hi.z - lo.z, s);
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) sites.push_back({lo.x + (i + 0.5) * s, dim == 2 ? 0.0 : lo.y + (j + 0.5) * s, lo.z + (k + 0.5) * s});
    } else {
        // Hexagonal close packing (ABAB layers); in 2D a hexagonal arrangement of disks in x-z.
        const Real d = f.spacing.value_or(2 * r);
        const Real a = d / 2;
        if (dim == 2) {
            const Real dz = std::sqrt(3.0) * a;
            const int nz = count(hi.z - lo.z - d, dz) + 1;
            for (int k = 0; k < nz; ++k) {
                const Real off = (k % 2) * a;
                const int nx = count(hi.x - lo.x - off, d);
                for (int i = 0; i < nx; ++i) sites.push_back({lo.x + a + off + i * d, 0.0, lo.z + a + k * dz});
            }
        } else {
            const Real dy = std::sqrt(3.0) * a, layer = std::sqrt(2.0 / 3.0) * d;
            const int nz = count(hi.z - lo.z - d, layer) + 1;
            for (int k = 0; k < nz; ++k) {
                const Real yoff = (k % 2) * dy / 3, xoff_layer = (k % 2) * a;
                const int ny = count(hi.y - lo.y - d - yoff, dy) + 1;
                for (int j = 0; j < ny; ++j) {
                    const Real xoff = std::fmod(xoff_layer + (j % 2) * a, d);
                    const int nx = count(hi.x - lo.x - xoff, d);
                    for (int i = 0; i < nx; ++i) sites.push_back({lo.x + a + xoff + i * d, lo.y + a + yoff + j * dy, lo.z + a + k * layer});
                }
            }
        }
    }
    Rng rng(seed);
    Lcg64 lcg(seed);
    const bool use_lcg = f.jitter_generator == "lcg64";
    FillResult out;
    for (const Vec3& s : sites) {
        if (!region.holds(s, r)) continue;
        Vec3 p = s;
        if (f.jitter > 0) {
            for (int k = 0; k < 3; ++k) {
                const double u = use_lcg ? lcg.uniform() : rng.uniform();
                p[k] += (2 * u - 1) * f.jitter;
            }
            if (dim == 2) p.y = 0;
        }
        out.spheres.push_back({p, r});
    }
    return out;
}

FillResult fill_random(const FillSpec& f, const Region& region, std::uint64_t seed) {
    const int dim = region.dimension();
    Rng rng(seed);
    std::vector<Real> radii = draw_radii(f, (1 - f.porosity) * region.volume(), dim, rng);
    std::sort(radii.begin(), radii.end(), std::greater<>());
    const Projection place = [&](const Vec3& p, Real r) { return region.project(p, r); };
    FillResult out;
    scatter(out.spheres, radii, region.lower(), region.upper(), dim, rng, place);
    const Vec3 lo = region.lower(), hi = region.upper();
    out.max_overlap = relax(out.spheres, lo, hi, dim, 1e-3, 4000, place);
    // Where the body is only a few particles thick the packing can jam before it reaches the
    // target (a thin layer packs looser than the bulk). Particles left overlapping by more than
    // 1 % of a radius would start the run with large forces: drop the smaller of each such
    // pair (counted in `removed`), and relax once more.
    for (int round = 0; round < 3 && out.max_overlap > 5e-2; ++round) {
        std::vector<char> drop(out.spheres.size(), 0);
        Real rmax = 0;
        for (const auto& p : out.spheres) rmax = std::max(rmax, p.radius);
        const SphereCells grid(lo, hi, 2 * rmax, out.spheres, dim);
        for (std::size_t i = 0; i < out.spheres.size(); ++i) {
            if (drop[i]) continue;
            const Sphere& a = out.spheres[i];
            grid.near(a.position, [&](std::size_t j) {
                if (j <= i || drop[j] || drop[i]) return;
                const Sphere& b = out.spheres[j];
                if (a.radius + b.radius - norm(a.position - b.position) > 5e-2 * std::min(a.radius, b.radius)) drop[a.radius < b.radius ? i : j] = 1;
            });
        }
        std::vector<Sphere> kept;
        for (std::size_t i = 0; i < out.spheres.size(); ++i)
            if (!drop[i]) kept.push_back(out.spheres[i]);
        out.removed += out.spheres.size() - kept.size();
        out.spheres = std::move(kept);
        out.max_overlap = relax(out.spheres, lo, hi, dim, 1e-3, 1000, place);
    }
    return out;
}

FillResult fill_deposit(const FillSpec& f, const Region& region, std::uint64_t seed, Real density, const dem::LinearContact::Params& contact,
                        const Vec3& gravity, int threads) {
    const int dim = region.dimension();
    Rng rng(seed);
    const Vec3 lo = region.lower(), hi = region.upper();
    // Enough rain to overfill the region at a loose random packing, in a column over its box's
    // floor: the part falling outside the body's footprint is cut away, so it is added.
    const Real box_area = dim == 2 ? hi.x - lo.x : (hi.x - lo.x) * (hi.y - lo.y);
    std::vector<Real> radii =
        draw_radii(f, deposit_overfill * (1 - deposit_rain_porosity(dim)) * region.volume() / deposit_footprint(region), dim, rng);
    Real solid = 0;
    for (Real r : radii) solid += geometry::ball_volume(r, dim);
    const Real rain_height = solid / (0.3 * box_area) + 4 * f.radius_max;
    auto floor_at = [&](Real x, Real y) {
        const bool flat = region.kind() == "box" || region.kind() == "sphere";
        return flat ? lo.z : region.floor_at(x, y);
    };
    const Vec3 box_lo = lo, box_hi{hi.x, hi.y, std::max(hi.z, lo.z) + rain_height};
    const Projection in_column = [&](const Vec3& p, Real r) -> std::optional<Vec3> {
        Vec3 q = p;
        q.x = std::clamp(q.x, box_lo.x + r, box_hi.x - r);
        if (dim == 3) q.y = std::clamp(q.y, box_lo.y + r, box_hi.y - r);
        const Real z0 = floor_at(q.x, q.y);
        if (std::isnan(z0)) return std::nullopt;
        q.z = std::clamp(q.z, z0 + 1.5 * r, z0 + rain_height);
        return q;
    };
    std::sort(radii.begin(), radii.end(), std::greater<>());
    std::vector<Sphere> rain;
    scatter(rain, radii, box_lo, box_hi, dim, rng, in_column);
    relax(rain, box_lo, box_hi, dim, 1e-2, 2000, in_column);  // the settling removes what is left

    // Settle: one contact class for particles and walls; the box's sides and the floor.
    dem::ContactParams p = contact;
    if (f.friction) p.friction = *f.friction;
    auto make_solver = [&](const std::vector<Sphere>& spheres) {
        dem::Solver solver;
        solver.settings.dimension = dim;
        solver.settings.threads = threads;
        solver.settings.gravity = gravity;
        if (dim == 2) solver.settings.gravity.y = 0;
        solver.contact_table = {p};
        solver.classes = {dem::ClassProperties{f.local_damping}};
        dem::Particles& P = solver.particles;
        P.resize(spheres.size());
        for (std::size_t i = 0; i < spheres.size(); ++i) {
            P.position[i] = P.initial_position[i] = spheres[i].position;
            P.set_solid(i, spheres[i].radius, density, dim, false);
            P.id[i] = static_cast<std::int64_t>(i);
        }
        const Vec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        for (int a = 0; a < 2; ++a) {
            if (dim == 2 && a == 1) continue;
            solver.planes.push_back({"fill.min", box_lo, axes[a], 0, 0, scenario::never, true});
            solver.planes.push_back({"fill.max", box_hi, -axes[a], 0, 0, scenario::never, true});
        }
        if (auto surface = region.floor_surface()) {
            dem::MeshWall m;
            m.name = "fill.floor";
            m.mesh = terrain::heightfield_mesh(*surface, "fill floor");
            solver.meshes.push_back(std::move(m));
        } else {
            solver.planes.push_back({"fill.floor", box_lo, axes[2], 0, 0, scenario::never, true});
        }
        solver.settings.dt = 0.2 * solver.critical_time_step();
        solver.initialize();
        return solver;
    };
    const Real g = std::max<Real>(1e-6, norm(gravity));
    Real mean_r = 0;
    for (Real r : radii) mean_r += r;
    mean_r /= static_cast<Real>(radii.size());
    const Real rest_speed = f.rest_speed > 0 ? f.rest_speed : 1e-3 * std::sqrt(g * 2 * mean_r);
    const Real max_time = f.max_time > 0 ? f.max_time : 20 * std::sqrt(2 * (rain_height + hi.z - lo.z) / g);
    // Steps until the fastest particle is below rest_speed (after min_time) or max_time passes.
    auto settle = [&](dem::Solver& solver, Real min_time) {
        while (solver.time() < max_time) {
            throw_if_interrupted();
            for (int k = 0; k < 200; ++k) solver.step();
            if (solver.time() < min_time) continue;
            Real vmax = 0;
            for (const Vec3& v : solver.particles.velocity) vmax = std::max(vmax, norm(v));
            if (vmax < rest_speed) return true;
        }
        return false;
    };
    // Rain, settle, cut; then settle once more, since grains the cut uncovered may roll, and
    // cut again whatever that moved out.
    FillResult out;
    std::vector<Sphere> kept = std::move(rain);
    for (int pass = 0; pass < 2; ++pass) {
        dem::Solver solver = make_solver(kept);
        out.settled = settle(solver, pass == 0 ? std::sqrt(2 * rain_height / g) : 0);
        out.settle_time += solver.time();
        kept.clear();
        const dem::Particles& P = solver.particles;
        for (std::size_t i = 0; i < P.size(); ++i) {
            if (region.contains(P.position[i]))
                kept.push_back({P.position[i], P.radius[i]});
            else
                ++out.removed;
        }
    }
    if (!out.settled)
        spdlog::warn(
            "deposit fill: still moving after {:.3g} s of settling (rest_speed {:.3g} m/s); the cut is made anyway, raise fill.max_time to settle "
            "further",
            max_time, rest_speed);
    out.spheres = std::move(kept);
    return out;
}

Real sampled_porosity(const Region& region, const std::vector<Sphere>& spheres, std::uint64_t seed, int samples) {
    if (spheres.empty()) return 1;
    const int dim = region.dimension();
    Real rmax = 0;
    for (const auto& p : spheres) rmax = std::max(rmax, p.radius);
    const Vec3 lo = region.lower(), hi = region.upper();
    const SphereCells grid(lo - Vec3{rmax, rmax, rmax}, hi + Vec3{rmax, rmax, rmax}, 2 * rmax, spheres, dim);
    Rng rng(seed);
    long inside = 0, covered = 0;
    for (long tries = 0; inside < samples && tries < 100L * samples; ++tries) {
        const Vec3 p{rng.uniform(lo.x, hi.x), dim == 2 ? 0.0 : rng.uniform(lo.y, hi.y), rng.uniform(lo.z, hi.z)};
        if (!region.contains(p)) continue;
        ++inside;
        bool hit = false;
        grid.near(p, [&](std::size_t j) { hit = hit || norm2(p - spheres[j].position) <= spheres[j].radius * spheres[j].radius; });
        covered += hit;
    }
    return inside ? 1 - static_cast<Real>(covered) / static_cast<Real>(inside) : 1;
}

}  // namespace talus::scenario
