#pragma once
// The wall pass as a TALUS_HD functor over plain views, as the pair pass (pair_pass.hpp):
// WallPass<Out> visits one particle's contacts with the planes and the mesh features (terrain,
// STL walls), each a contact with a body of infinite mass at rest whose history is found by its
// key in the particle's slots. A particle's forces are its own (one visitor a particle); what
// is shared goes to Out:
//   wall_load(wall, force, point)     the force a wall receives (wall: planes first, then meshes)
//   queue_law(slot, model, slip, v_t, normal_force, r_min)   a contact-mode law's inputs
//   evaluate_law(model, slip, v_t, normal_force, r_min, slip_out, mu_out)   the same law at once,
//                                     for a contact beyond the slots (no slot to write back to)
//   park(i, slot, contact)            a contact beyond the particle's slots (they grow after the pass)
//   damping_work, friction_work       Real members the pass adds to
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"
#include "talus/dem/contact_models.hpp"
#include "talus/dem/linear_contact.hpp"
#include "talus/dem/pair_pass.hpp"
#include "talus/geometry/triangle.hpp"

namespace talus::dem {

/// The key of a wall contact: wall (planes first, then meshes), feature kind and index.
TALUS_HD inline std::int64_t wall_key(int wall, geometry::Feature kind, int index) {
    return (static_cast<std::int64_t>(wall) << 40) | (static_cast<std::int64_t>(kind) << 32) |
           static_cast<std::int64_t>(static_cast<std::uint32_t>(index));
}

/// One wall contact's history, as the slot arrays hold it.
struct WallSlot {
    std::int64_t key = -1;
    Vec3 shear, rolling;
    Real overlap = 0, slip = 0, mu = std::numeric_limits<Real>::quiet_NaN();
    std::uint8_t held = 0;
};

/// A wall as the pass sees it.
struct PlaneView {
    Vec3 point, normal;
    int contact_class;
    bool active;
};
struct MeshView {
    const Vec3* vertices;
    const std::array<int, 3>* triangles;       // vertex indices
    const std::array<int, 3>* triangle_edges;  // edge indices: (a,b), (b,c), (c,a)
    int contact_class;
    bool active;
};

constexpr int max_wall_slots = 255;                   // wall contacts a particle can hold (its count is 8-bit)
constexpr int max_wall_touches = 2 * max_wall_slots;  // mesh features a particle may touch before they are sorted out
constexpr int fast_planes = 16;                       // the first planes, as plain arrays of their active members

struct WallArrays {
    ContactBodies body;
    Vec3* force;
    Vec3* torque;
    Real* normal_sum;  // per particle: sum of normal forces (particle-mode laws), else null
    const PlaneView* planes;
    int plane_count;
    // The active planes among the first fast_planes: distances to them in one tight loop.
    // (set_fast_planes fills them: a view's initializer leaves them out.)
    Real plane_nx[fast_planes]{}, plane_ny[fast_planes]{}, plane_nz[fast_planes]{}, plane_d[fast_planes]{};
    int plane_index[fast_planes]{};
    int fast_count = 0;
    const MeshView* meshes;
    int mesh_count;
    const std::int32_t* mesh_cand_offsets;  // per particle: its candidate triangles (wall << 24 | triangle)
    const std::int32_t* mesh_candidates;
    // Slot arrays: particle i's contacts in [i * slots, i * slots + count[i]).
    std::int64_t* slot_key;
    Vec3* slot_shear;
    Vec3* slot_rolling;  // with rolling resistance
    Real* slot_overlap;
    Real* slot_slip;  // with contact-mode laws
    Real* slot_mu;    // with contact-mode laws
    std::uint8_t* slot_count;
    int slots;
    const ContactParams* contact_table;
    std::int32_t classes;
    const PairLaw* pair_law;  // null when no pair uses a law
    Real dt;
    bool rolling_enabled, contact_laws, particle_laws;
    std::uint8_t* slot_held = nullptr;  // a new-contact friction rule, as PairArrays::held
    Real new_mu = 0;
};

/// Fills the fast-plane arrays from a.planes: the active ones among the first fast_planes.
inline void set_fast_planes(WallArrays& a) {
    a.fast_count = 0;
    for (int w = 0; w < a.plane_count && w < fast_planes; ++w) {
        const PlaneView& wall = a.planes[w];
        if (!wall.active) continue;
        const int q = a.fast_count++;
        a.plane_nx[q] = wall.normal.x;
        a.plane_ny[q] = wall.normal.y;
        a.plane_nz[q] = wall.normal.z;
        a.plane_d[q] = dot(wall.point, wall.normal);
        a.plane_index[q] = w;
    }
}

/// A particle's new contacts while the pass sorts them out: the caller's, made once, not per
/// particle (zero-filling it per particle cost more than the contacts).
struct WallScratch {
    struct Touch {  // a touching mesh feature
        int wall, tri;
        geometry::Feature kind;
        int feature;
        int v0, v1;  // vertices of an edge, or v0 the vertex
        Vec3 point;
        Real dist2;
    };
    std::int64_t key[max_wall_slots];
    Vec3 shear[max_wall_slots], rolling[max_wall_slots];
    Real overlap[max_wall_slots], slip[max_wall_slots], mu[max_wall_slots];
    std::uint8_t held[max_wall_slots];
    Touch touches[max_wall_touches];
};

template <class Out>
struct WallPass {
    WallArrays a;

    TALUS_HD TALUS_INLINE void operator()(std::int32_t ii, Out& out, WallScratch& s) const {
        const WallArrays& w = a;
        const auto i = static_cast<std::size_t>(ii);
        const Vec3 xi = w.body.position[i];
        const Real ri = w.body.radius[i];
        const std::size_t base = i * static_cast<std::size_t>(w.slots);
        const int old_count = w.slot_count[i];
        int nn = 0;
        const int ci = w.body.contact_class[i];
        // One contact with a body of infinite mass at rest: history looked up by key.
        auto wall_contact = [&](std::int64_t key, int wall, int wall_class, Real overlap, const Vec3& nrm) {
            if (nn >= max_wall_slots) {  // more than a particle can hold: the host stops the run
                out.park(ii, max_wall_slots, WallSlot{});
                return;
            }
            const bool in_slot = nn < w.slots;  // else parked until the slots grow
            Vec3 shear{}, rolling{};
            Real slip = 0, prior_mu = std::numeric_limits<Real>::quiet_NaN();
            std::uint8_t held = 0;  // a contact not in the slots is new
            for (int q = 0; q < old_count; ++q)
                if (w.slot_key[base + static_cast<std::size_t>(q)] == key) {
                    shear = w.slot_shear[base + static_cast<std::size_t>(q)];
                    if (w.slot_held) held = w.slot_held[base + static_cast<std::size_t>(q)];
                    if (w.rolling_enabled) rolling = w.slot_rolling[base + static_cast<std::size_t>(q)];
                    if (w.contact_laws) {
                        slip = w.slot_slip[base + static_cast<std::size_t>(q)];
                        prior_mu = w.slot_mu[base + static_cast<std::size_t>(q)];
                    }
                    break;
                }
            const Vec3 vi = w.body.velocity[i], wi = w.body.angular_velocity[i];
            const Real vn = dot(vi, nrm);
            const Vec3 vt = vi - vn * nrm - cross(ri * wi, nrm);
            const auto pair = static_cast<std::size_t>(ci * w.classes + wall_class);
            const ContactParams& p = w.contact_table[pair];
            const Springs springs = contact_springs(p, overlap, ri, 0);  // a wall's radius is infinite
            Real mu = p.friction;
            const PairLaw law = w.pair_law ? w.pair_law[pair] : PairLaw{};
            if (law.model >= 0) {
                if (law.contact) {  // as in the pair pass; the slot is this contact's after the copy below
                    mu = prior_mu == prior_mu ? prior_mu : law.rest_mu;
                    // A parked contact has no slot for the batch to write to: its law is evaluated
                    // at once, into what the park keeps (the force below uses the prior mu either way).
                    if (in_slot)
                        out.queue_law(base + static_cast<std::size_t>(nn), law.model, slip, vt, springs.normal * overlap, ri);
                    else
                        out.evaluate_law(law.model, slip, vt, springs.normal * overlap, ri, slip, prior_mu);
                } else {
                    mu = w.body.particle_mu[i];
                }
            }
            if (w.slot_held && !held) mu = w.new_mu;  // a contact made since the rule began
            const auto res = LinearContact::evaluate(p, springs, mu, overlap, nrm, vn, vt, w.body.mass[i], shear, w.dt);
            out.damping_work += res.damping_work;
            out.friction_work += res.friction_work;
            const Vec3 fc = res.normal_force * nrm + res.tangential_force;
            w.force[i] += fc;
            w.torque[i] -= ri * cross(nrm, res.tangential_force);
            if (w.particle_laws && res.normal_force > 0) w.normal_sum[i] += res.normal_force;
            if (w.rolling_enabled && p.rolling_friction > 0) {
                out.friction_work +=
                    RollingResistance::evaluate(p.rolling_friction, springs.tangent, ri, res.normal_force, nrm, wi, rolling, w.dt);
                w.torque[i] += rolling;
            }
            out.wall_load(wall, fc, xi - (ri - overlap) * nrm);
            s.key[nn] = key;
            s.shear[nn] = shear;
            s.rolling[nn] = rolling;
            s.overlap[nn] = overlap;
            s.slip[nn] = slip;
            s.mu[nn] = prior_mu;
            s.held[nn] = held;
            ++nn;
        };
        // Distances to the fast planes first (a tight loop on local copies), contacts after.
        const Real px = xi.x, py = xi.y, pz = xi.z;
        int touching[fast_planes];
        Real gap[fast_planes];
        int nt_planes = 0;
        for (int q = 0; q < w.fast_count; ++q) {
            const Real h = w.plane_nx[q] * px + w.plane_ny[q] * py + w.plane_nz[q] * pz - w.plane_d[q];
            if (h < ri && h > -ri) {
                touching[nt_planes] = w.plane_index[q];
                gap[nt_planes++] = h;
            }
        }
        for (int q = fast_planes; q < w.plane_count; ++q) {  // beyond the fast set: the plain loop
            const PlaneView& wall = w.planes[q];
            if (!wall.active) continue;
            const Real h = dot(xi - wall.point, wall.normal);
            if (h >= ri || h <= -ri) continue;
            wall_contact(wall_key(q, geometry::Feature::face, 0), q, wall.contact_class, ri - h, wall.normal);
        }
        for (int k = 0; k < nt_planes; ++k) {
            const int q = touching[k];
            const PlaneView& wall = w.planes[q];
            wall_contact(wall_key(q, geometry::Feature::face, 0), q, wall.contact_class, ri - gap[k], wall.normal);
        }
        if (w.mesh_count > 0 && w.mesh_cand_offsets[i] < w.mesh_cand_offsets[i + 1]) mesh_contacts(ii, s, out, wall_contact, nn);
        if (old_count == 0 && nn == 0) return;
        const int kept = nn < w.slots ? nn : w.slots;
        for (int q = 0; q < kept; ++q) {
            const std::size_t slot = base + static_cast<std::size_t>(q);
            w.slot_key[slot] = s.key[q];
            w.slot_shear[slot] = s.shear[q];
            w.slot_overlap[slot] = s.overlap[q];
            if (w.contact_laws) {
                w.slot_slip[slot] = s.slip[q];
                w.slot_mu[slot] = s.mu[q];
            }
            if (w.rolling_enabled) w.slot_rolling[slot] = s.rolling[q];
            if (w.slot_held) w.slot_held[slot] = s.held[q];
        }
        for (int q = kept; q < nn; ++q)
            out.park(ii, q, WallSlot{s.key[q], s.shear[q], s.rolling[q], s.overlap[q], s.slip[q], s.mu[q], s.held[q]});  // rare
        for (int q = kept; q < old_count; ++q) w.slot_key[base + static_cast<std::size_t>(q)] = -1;
        w.slot_count[i] = static_cast<std::uint8_t>(kept);
    }

    // Gathers the touching features, then keeps one contact per feature: faces first, an edge
    // only if no touching face owns it, a vertex only if no touching face or edge owns it, so a
    // sphere rolling over a flat seam between facets feels one contact, not two.
    template <class Contact>
    TALUS_HD TALUS_INLINE void mesh_contacts(std::int32_t ii, WallScratch& s, Out& out, Contact& wall_contact, const int& nn) const {
        using geometry::Feature;
        const WallArrays& w = a;
        const auto i = static_cast<std::size_t>(ii);
        const Vec3 xi = w.body.position[i];
        const Real ri = w.body.radius[i];
        int nt = 0;
        for (std::int32_t c = w.mesh_cand_offsets[i]; c < w.mesh_cand_offsets[i + 1]; ++c) {
            const std::int32_t code = w.mesh_candidates[c];
            const int wdx = code >> 24, t = code & 0xFFFFFF;
            const MeshView& m = w.meshes[wdx];
            if (!m.active) continue;
            const auto& tri = m.triangles[t];
            const auto cp = geometry::closest_point_on_triangle(xi, m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]]);
            const Real d2 = norm2(xi - cp.point);
            if (d2 >= ri * ri) continue;
            if (nt == max_wall_touches) {  // the mesh is much finer than the particle: the host stops the run
                out.park(ii, max_wall_slots, WallSlot{});
                break;
            }
            WallScratch::Touch tc{wdx, t, cp.feature, t, tri[0], tri[1], cp.point, d2};
            if (cp.feature == Feature::edge) {
                tc.feature = m.triangle_edges[t][cp.local];
                tc.v0 = tri[cp.local];
                tc.v1 = tri[(cp.local + 1) % 3];
            } else if (cp.feature == Feature::vertex) {
                tc.feature = tri[cp.local];
                tc.v0 = tc.v1 = tc.feature;
            }
            s.touches[nt++] = tc;
        }
        auto owned = [&](const WallScratch::Touch& e) {
            for (int q = 0; q < nt; ++q) {
                const WallScratch::Touch& o = s.touches[q];
                if (o.wall != e.wall || &o == &e) continue;
                const auto& tri = w.meshes[o.wall].triangles[o.tri];
                const bool has0 = tri[0] == e.v0 || tri[1] == e.v0 || tri[2] == e.v0;
                const bool has1 = tri[0] == e.v1 || tri[1] == e.v1 || tri[2] == e.v1;
                if (o.kind == Feature::face && has0 && has1) return true;
                if (e.kind == Feature::vertex && o.kind == Feature::edge && (o.v0 == e.v0 || o.v1 == e.v0)) return true;
            }
            return false;
        };
        for (int q = 0; q < nt; ++q) {
            const WallScratch::Touch& e = s.touches[q];
            if (e.kind != Feature::face && owned(e)) continue;
            const std::int64_t key = wall_key(w.plane_count + e.wall, e.kind, e.feature);
            bool duplicate = false;
            for (int k = 0; k < nn; ++k) duplicate = duplicate || s.key[k] == key;
            if (duplicate) continue;
            const MeshView& m = w.meshes[e.wall];
            const Real dist = std::sqrt(e.dist2);
            Vec3 nrm;
            if (dist > 1e-12 * ri) {
                nrm = (xi - e.point) / dist;
            } else {  // centre on the surface: push along the face normal
                const auto& tri = m.triangles[e.tri];
                const Vec3& a0 = m.vertices[tri[0]];
                nrm = normalized(cross(m.vertices[tri[1]] - a0, m.vertices[tri[2]] - a0));
            }
            wall_contact(key, w.plane_count + e.wall, m.contact_class, ri - dist, nrm);
        }
    }
};

}  // namespace talus::dem
