// The wall pass: contacts with planes and mesh features (terrain), their history in per-particle slots that grow when needed.
#include "talus/dem/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "talus/core/error.hpp"
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include "talus/dem/solver_internal.hpp"
#include "talus/geometry/triangle.hpp"

namespace talus::dem {

using detail::mesh_key;

void Solver::wall_forces(std::int32_t lo, std::int32_t hi, int thread, Real& damping_work, Real& friction_work) {
    const Real dt = settings.dt;
    const int nc = class_count();
    const auto n_planes = static_cast<int>(planes.size());
    auto& plane_loads = m_thread_plane_loads[static_cast<std::size_t>(thread)];
    auto& mesh_loads = m_thread_mesh_loads[static_cast<std::size_t>(thread)];
    // A particle's new contacts. Scratch declared once per call: zero-filling it per particle
    // cost more than the contacts. (Plain arrays: a vector of WallSlot here changed how the
    // compiler fused the contact arithmetic, and the results in the last bits.)
    std::int64_t new_key[max_wall_slots];
    Vec3 new_shear[max_wall_slots], new_rolling[max_wall_slots];
    Real new_overlap[max_wall_slots], new_slip[max_wall_slots];
    Real new_mu[max_wall_slots];
    auto& overflow = m_thread_wall_overflow[static_cast<std::size_t>(thread)];
    const auto slots = static_cast<std::size_t>(m_wall_slots);
    const PairLaw* pair_law = m_pair_law.empty() ? nullptr : m_pair_law.data();
    LawBatch& law_batch = m_thread_law_batch[2 * static_cast<std::size_t>(thread) + 1];
    auto evaluate_queued = [&] {
        evaluate_law_batch(law_batch);
        for (std::size_t q = 0; q < law_batch.size; ++q) {
            m_wall_slip[static_cast<std::size_t>(law_batch.entry[q])] = law_batch.slip[q];
            m_wall_mu[static_cast<std::size_t>(law_batch.entry[q])] = law_batch.mu[q];
        }
        law_batch.size = 0;
    };
    struct Touch {
        int wall, tri;
        geometry::Feature kind;
        int feature;
        int v0, v1;  // vertices of an edge, or v0 the vertex
        Vec3 point;
        Real dist2;
    };
    std::vector<Touch> touches;  // the touching mesh features of one particle
    touches.reserve(32);
    // The first max_planes_fast planes as plain arrays of their active members.
    constexpr int max_planes_fast = 16;
    Real plane_nx[max_planes_fast], plane_ny[max_planes_fast], plane_nz[max_planes_fast], plane_d[max_planes_fast];
    int plane_index[max_planes_fast];
    int n_fast = 0;
    for (int w = 0; w < std::min(n_planes, max_planes_fast); ++w) {
        const PlaneWall& wall = planes[static_cast<std::size_t>(w)];
        if (!wall.active) continue;
        plane_nx[n_fast] = wall.normal.x;
        plane_ny[n_fast] = wall.normal.y;
        plane_nz[n_fast] = wall.normal.z;
        plane_d[n_fast] = dot(wall.point, wall.normal);
        plane_index[n_fast++] = w;
    }
    for (std::int32_t ii = lo; ii < hi; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        const Vec3 xi = particles.position[i];
        const Real ri = particles.radius[i];
        const std::size_t base = i * slots;
        const int old_count = m_wall_count[i];
        int nn = 0;
        // One contact with a body of infinite mass at rest: history looked up by key.
        const int ci = particles.contact_class[i];
        auto wall_contact = [&](std::int64_t key, int wall_class, Real overlap, const Vec3& nrm, WallLoad& load) {
            if (nn >= max_wall_slots) {  // more than a particle can hold: grow_wall_slots() stops the run
                if (overflow.empty() || overflow.back().particle != ii || overflow.back().slot < max_wall_slots)
                    overflow.push_back({ii, max_wall_slots, {}});
                return;
            }
            const bool in_slot = static_cast<std::size_t>(nn) < slots;  // else parked until the slots grow
            Vec3 shear{}, rolling{};
            Real slip = 0, prior_mu = std::numeric_limits<Real>::quiet_NaN();
            for (int s = 0; s < old_count; ++s)
                if (m_wall_key[base + static_cast<std::size_t>(s)] == key) {
                    shear = m_wall_shear[base + static_cast<std::size_t>(s)];
                    if (m_rolling_enabled) rolling = m_wall_rolling[base + static_cast<std::size_t>(s)];
                    if (m_contact_laws) {
                        slip = m_wall_slip[base + static_cast<std::size_t>(s)];
                        prior_mu = m_wall_mu[base + static_cast<std::size_t>(s)];
                    }
                    break;
                }
            const Vec3 vi = particles.velocity[i], wi = particles.angular_velocity[i];
            const Real vn = dot(vi, nrm);
            const Vec3 vt = vi - vn * nrm - cross(ri * wi, nrm);
            const auto pair = static_cast<std::size_t>(ci * nc + wall_class);
            const LinearContact::Params& p = contact_table[pair];
            Real mu = p.friction;
            const PairLaw law = pair_law ? pair_law[pair] : PairLaw{};
            if (law.model >= 0) {
                if (law.contact) {  // as in the pair pass; the slot is this contact's after the copy below
                    mu = prior_mu == prior_mu ? prior_mu : law.rest_mu;
                    // A parked contact's law waits for its slot: slip and mu stay as they were for this step.
                    if (in_slot) queue_law(law_batch, base + static_cast<std::size_t>(nn), law.model, slip, vt, p.normal_stiffness * overlap, ri);
                } else {
                    mu = particles.friction[i];
                }
            }
            const auto res = LinearContact::evaluate(p, mu, overlap, nrm, vn, vt, particles.mass[i], shear, dt);
            damping_work += res.damping_work;
            friction_work += res.friction_work;
            const Vec3 fc = res.normal_force * nrm + res.tangential_force;
            particles.force[i] += fc;
            particles.torque[i] -= ri * cross(nrm, res.tangential_force);
            if (m_particle_laws && res.normal_force > 0) m_normal_sum[i] += res.normal_force;
            if (m_rolling_enabled && p.rolling_friction > 0) {
                friction_work += RollingResistance::evaluate(p.rolling_friction, p.normal_stiffness, ri, res.normal_force, nrm, wi, rolling, dt);
                particles.torque[i] += rolling;
            }
            const Vec3 cp = xi - (ri - overlap) * nrm;
            load.force -= fc;
            load.moment -= cross(cp, fc);
            new_key[nn] = key;
            new_shear[nn] = shear;
            new_rolling[nn] = rolling;
            new_overlap[nn] = overlap;
            new_slip[nn] = slip;
            new_mu[nn] = prior_mu;
            ++nn;
        };
        // Distances to all planes first (a tight loop on local copies), contacts after.
        const Real px = xi.x, py = xi.y, pz = xi.z;
        int touching[max_planes_fast];
        Real gap[max_planes_fast];
        int nt_planes = 0;
        for (int w = 0; w < n_fast; ++w) {
            const Real h = plane_nx[w] * px + plane_ny[w] * py + plane_nz[w] * pz - plane_d[w];
            if (h < ri && h > -ri) {
                touching[nt_planes] = plane_index[w];
                gap[nt_planes++] = h;
            }
        }
        for (int w = max_planes_fast; w < n_planes; ++w) {  // beyond the fast set: the plain loop
            const PlaneWall& wall = planes[static_cast<std::size_t>(w)];
            if (!wall.active) continue;
            const Real h = dot(xi - wall.point, wall.normal);
            if (h >= ri || h <= -ri) continue;
            wall_contact(mesh_key(w, geometry::Feature::face, 0), wall.contact_class, ri - h, wall.normal, plane_loads[static_cast<std::size_t>(w)]);
        }
        for (int k = 0; k < nt_planes; ++k) {
            const int w = touching[k];
            const PlaneWall& wall = planes[static_cast<std::size_t>(w)];
            wall_contact(mesh_key(w, geometry::Feature::face, 0), wall.contact_class, ri - gap[k], wall.normal,
                         plane_loads[static_cast<std::size_t>(w)]);
        }
        if (!meshes.empty() && m_mesh_cand_offsets[i] < m_mesh_cand_offsets[i + 1]) {
            // Gather touching features, then keep one contact per feature: faces first, an edge only
            // if no touching face owns it, a vertex only if no touching face or edge owns it, so a
            // sphere rolling over a flat seam between facets feels one contact, not two.
            touches.clear();
            for (std::int32_t c = m_mesh_cand_offsets[i]; c < m_mesh_cand_offsets[i + 1]; ++c) {
                const std::int32_t code = m_mesh_candidates[static_cast<std::size_t>(c)];
                const int wdx = code >> 24, t = code & 0xFFFFFF;
                const MeshWall& m = meshes[static_cast<std::size_t>(wdx)];
                if (!m.active) continue;
                const auto& tri = m.mesh.triangles[static_cast<std::size_t>(t)];
                const auto cp = geometry::closest_point_on_triangle(xi, m.mesh.vertices[static_cast<std::size_t>(tri[0])],
                                                                    m.mesh.vertices[static_cast<std::size_t>(tri[1])],
                                                                    m.mesh.vertices[static_cast<std::size_t>(tri[2])]);
                const Real d2 = norm2(xi - cp.point);
                if (d2 >= ri * ri) continue;
                Touch tc{wdx, t, cp.feature, t, tri[0], tri[1], cp.point, d2};
                if (cp.feature == geometry::Feature::edge) {
                    tc.feature = m.mesh.triangle_edges[static_cast<std::size_t>(t)][static_cast<std::size_t>(cp.local)];
                    tc.v0 = tri[static_cast<std::size_t>(cp.local)];
                    tc.v1 = tri[static_cast<std::size_t>((cp.local + 1) % 3)];
                } else if (cp.feature == geometry::Feature::vertex) {
                    tc.feature = tri[static_cast<std::size_t>(cp.local)];
                    tc.v0 = tc.v1 = tc.feature;
                }
                touches.push_back(tc);
            }
            const auto nt = static_cast<int>(touches.size());
            auto owned = [&](const Touch& e) {
                for (int a = 0; a < nt; ++a) {
                    const Touch& o = touches[a];
                    if (o.wall != e.wall || &o == &e) continue;
                    const auto& tri = meshes[static_cast<std::size_t>(o.wall)].mesh.triangles[static_cast<std::size_t>(o.tri)];
                    const bool has0 = tri[0] == e.v0 || tri[1] == e.v0 || tri[2] == e.v0;
                    const bool has1 = tri[0] == e.v1 || tri[1] == e.v1 || tri[2] == e.v1;
                    if (o.kind == geometry::Feature::face && has0 && has1) return true;
                    if (e.kind == geometry::Feature::vertex && o.kind == geometry::Feature::edge && (o.v0 == e.v0 || o.v1 == e.v0)) return true;
                }
                return false;
            };
            for (int a = 0; a < nt; ++a) {
                const Touch& e = touches[a];
                if (e.kind != geometry::Feature::face && owned(e)) continue;
                const std::int64_t key = mesh_key(n_planes + e.wall, e.kind, e.feature);
                bool duplicate = false;
                for (int s = 0; s < nn; ++s) duplicate = duplicate || new_key[s] == key;
                if (duplicate) continue;
                const MeshWall& m = meshes[static_cast<std::size_t>(e.wall)];
                const Real dist = std::sqrt(e.dist2);
                Vec3 nrm;
                if (dist > 1e-12 * ri) {
                    nrm = (xi - e.point) / dist;
                } else {  // centre on the surface: push along the face normal
                    const auto& tri = m.mesh.triangles[static_cast<std::size_t>(e.tri)];
                    const Vec3& a0 = m.mesh.vertices[static_cast<std::size_t>(tri[0])];
                    nrm = normalized(
                        cross(m.mesh.vertices[static_cast<std::size_t>(tri[1])] - a0, m.mesh.vertices[static_cast<std::size_t>(tri[2])] - a0));
                }
                wall_contact(key, m.contact_class, ri - dist, nrm, mesh_loads[static_cast<std::size_t>(e.wall)]);
            }
        }
        if (old_count == 0 && nn == 0) continue;
        const int kept = std::min(nn, m_wall_slots);
        for (int s = 0; s < kept; ++s) {
            const WallSlot c{new_key[s], new_shear[s], new_rolling[s], new_overlap[s], new_slip[s], new_mu[s]};
            const std::size_t slot = base + static_cast<std::size_t>(s);
            m_wall_key[slot] = c.key;
            m_wall_shear[slot] = c.shear;
            m_wall_overlap[slot] = c.overlap;
            if (m_contact_laws) {
                m_wall_slip[slot] = c.slip;
                m_wall_mu[slot] = c.mu;
            }
            if (m_rolling_enabled) m_wall_rolling[slot] = c.rolling;
        }
        for (int s = kept; s < nn; ++s)
            overflow.push_back({ii, s, WallSlot{new_key[s], new_shear[s], new_rolling[s], new_overlap[s], new_slip[s], new_mu[s]}});  // rare
        for (int s = kept; s < old_count; ++s) m_wall_key[base + static_cast<std::size_t>(s)] = -1;
        m_wall_count[i] = static_cast<std::uint8_t>(kept);
        // Between particles, once this one's slots are in place; room for the next one's.
        if (law_batch.size + slots > LawBatch::capacity) evaluate_queued();
    }
    if (law_batch.size > 0) evaluate_queued();
}

void Solver::grow_wall_slots() {
    int needed = m_wall_slots;
    const WallOverflow* worst = nullptr;
    for (const auto& parked : m_thread_wall_overflow)
        for (const WallOverflow& o : parked)
            if (o.slot + 1 > needed) {
                needed = o.slot + 1;
                worst = &o;
            }
    if (needed > max_wall_slots) {
        const std::int64_t id = particles.id[static_cast<std::size_t>(worst->particle)];
        for (auto& parked : m_thread_wall_overflow) parked.clear();
        throw SimulationError(
            fmt::format("at t = {:.6g} s particle {} touches more than {} wall features at once, the most a particle can hold: "
                        "the mesh or terrain is much finer than the particles; expected facets at least about a radius across "
                        "(terrain.cell_size, a coarser STL) or smaller particles",
                        m_time, id, max_wall_slots));
    }
    const auto old_w = static_cast<std::size_t>(m_wall_slots);
    const auto new_w = static_cast<std::size_t>(std::min(max_wall_slots, std::max(needed, 2 * m_wall_slots)));
    const std::size_t n = particles.size();
    auto widen = [&](auto& v, auto fill) {
        if (v.empty()) return;
        std::remove_reference_t<decltype(v)> wide(n * new_w, fill);
        for (std::size_t i = 0; i < n; ++i)
            std::copy_n(v.begin() + static_cast<std::ptrdiff_t>(i * old_w), old_w, wide.begin() + static_cast<std::ptrdiff_t>(i * new_w));
        v.swap(wide);
    };
    widen(m_wall_key, std::int64_t{-1});
    widen(m_wall_shear, Vec3{});
    widen(m_wall_rolling, Vec3{});
    widen(m_wall_overlap, Real{0});
    widen(m_wall_slip, Real{0});
    widen(m_wall_mu, std::numeric_limits<Real>::quiet_NaN());
    m_wall_slots = static_cast<int>(new_w);
    for (auto& parked : m_thread_wall_overflow) {
        for (const WallOverflow& o : parked) {
            const std::size_t slot = static_cast<std::size_t>(o.particle) * new_w + static_cast<std::size_t>(o.slot);
            m_wall_key[slot] = o.contact.key;
            m_wall_shear[slot] = o.contact.shear;
            m_wall_overlap[slot] = o.contact.overlap;
            if (!m_wall_slip.empty()) m_wall_slip[slot] = o.contact.slip;
            if (!m_wall_mu.empty()) m_wall_mu[slot] = o.contact.mu;
            if (!m_wall_rolling.empty()) m_wall_rolling[slot] = o.contact.rolling;
            auto& count = m_wall_count[static_cast<std::size_t>(o.particle)];
            count = static_cast<std::uint8_t>(std::max<int>(count, o.slot + 1));
        }
        parked.clear();
    }
    spdlog::debug("wall contacts: {} slots per particle (a particle touched {} features)", new_w, needed);
}

}  // namespace talus::dem
