#pragma once
// The neighbour build's kernels, TALUS_HD functors over plain views as the contact passes are
// (pair_pass.hpp): neighbour_list.cpp runs them through backend/ with for_each, reduce,
// exclusive_scan and sort_by_key, so that a device policy can run the same build. A list is
// built in two passes, count then fill, between which a scan gives each row its place.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "talus/core/hd.hpp"
#include "talus/core/small_sort.hpp"
#include "talus/core/vec3.hpp"
#include "talus/dem/pair_pass.hpp"
#include "talus/dem/parallel_bond.hpp"
#include "talus/dem/walls.hpp"
#include "talus/geometry/cell_list.hpp"
#include "talus/geometry/triangle.hpp"

namespace talus::dem {

/// The particles' box and largest radius, and whether every position is finite (a reduction).
struct ParticleExtent {
    Vec3 lo{std::numeric_limits<Real>::infinity(), std::numeric_limits<Real>::infinity(), std::numeric_limits<Real>::infinity()};
    Vec3 hi{-std::numeric_limits<Real>::infinity(), -std::numeric_limits<Real>::infinity(), -std::numeric_limits<Real>::infinity()};
    Real rmax = 0;
    bool finite = true;
};
struct ExtentOf {
    const Vec3* x;
    const Real* radius;
    TALUS_HD ParticleExtent operator()(std::size_t i) const {
        const Vec3 p = x[i];
        return {p, p, radius[i], std::isfinite(p.x + p.y + p.z)};
    }
};
struct ExtentUnion {
    TALUS_HD ParticleExtent operator()(const ParticleExtent& a, const ParticleExtent& b) const {
        auto lo = [](Real u, Real v) { return u < v ? u : v; };
        auto hi = [](Real u, Real v) { return u > v ? u : v; };
        return {{lo(a.lo.x, b.lo.x), lo(a.lo.y, b.lo.y), lo(a.lo.z, b.lo.z)},
                {hi(a.hi.x, b.hi.x), hi(a.hi.y, b.hi.y), hi(a.hi.z, b.hi.z)},
                hi(a.rmax, b.rmax),
                a.finite && b.finite};
    }
};

/// cell[i]: the cell of particle i.
struct CellOfParticle {
    geometry::CellGrid grid;
    const Vec3* x;
    std::int32_t* cell;
    TALUS_HD void operator()(std::size_t i) const { cell[i] = static_cast<std::int32_t>(grid.index_of(x[i])); }
};

/// The half list's search: visit(j) for each partner j > i within r_i + r_j + skin of i, in
/// the cells' order.
struct NeighbourSearch {
    geometry::CellView cells;
    const std::int32_t* cell_of;  // per particle
    const Vec3* x;
    const Real* radius;
    Real skin;
    const std::int32_t* body = nullptr;  // with clumps: members of one clump never touch each other

    template <class Visit>
    TALUS_HD void operator()(std::int32_t i, Visit&& visit) const {
        const Vec3 xi = x[i];
        const Real ri = radius[i];
        const std::int32_t bi = body ? body[i] : -1;
        cells.for_each_around(cells.grid.coordinates(static_cast<std::size_t>(cell_of[i])), [&](std::int32_t j) {
            if (j <= i || (bi >= 0 && body[j] == bi)) return;
            const Real cut = ri + radius[j] + skin;
            if (norm2(xi - x[j]) < cut * cut) visit(j);
        });
    }
};

/// count[i]: the length of row i.
struct CountNeighbours {
    NeighbourSearch search;
    std::int32_t* count;
    TALUS_HD void operator()(std::size_t i) const {
        std::int32_t c = 0;
        search(static_cast<std::int32_t>(i), [&c](std::int32_t) { ++c; });
        count[i] = c;
    }
};

/// The previous list, whose contact history the new one takes over pair by pair.
struct ListHistory {
    const std::int32_t* offsets;  // null: no previous list
    const std::int32_t* partners;
    const Vec3* shear;              // when contact_law is null
    const ContactLaw* contact_law;  // while a contact-mode law is in use
    const Vec3* rolling;            // with rolling resistance
    const std::int32_t* old_index;  // new particle index -> index in the previous list; null: the same
    const std::uint8_t* held = nullptr;  // with a new-contact friction rule (PairArrays::held)
};

/// Row i of the new list: its partners, each with the pair's history from the previous list
/// (zero for a new pair).
struct FillNeighbours {
    NeighbourSearch search;
    const std::int32_t* offsets;
    std::int32_t* partners;
    Vec3* shear;              // when contact_law is null
    ContactLaw* contact_law;  // while a contact-mode law is in use
    Vec3* rolling;            // with rolling resistance, else null
    ListHistory old;
    std::uint8_t* held = nullptr;  // with a new-contact friction rule: carried by pair, 0 for a new pair

    TALUS_HD void operator()(std::size_t ii) const {
        const auto i = static_cast<std::int32_t>(ii);
        std::int32_t k = offsets[i];
        const std::int32_t oi = old.old_index ? old.old_index[i] : i;
        search(i, [&](std::int32_t j) {
            partners[k] = j;
            if (contact_law)
                contact_law[k] = ContactLaw{};
            else
                shear[k] = Vec3{};
            if (rolling) rolling[k] = Vec3{};
            if (held) held[k] = 0;
            if (old.offsets) {
                const std::int32_t oj = old.old_index ? old.old_index[j] : j;
                const std::int32_t owner = oi < oj ? oi : oj, other = oi < oj ? oj : oi;
                for (std::int32_t e = old.offsets[owner]; e < old.offsets[owner + 1]; ++e) {
                    if (old.partners[e] != other) continue;
                    // The spring was stored from the lower old index's side; flip it if the
                    // pair's orientation (which body is i) changed.
                    const Real sign = (owner == oi) ? 1 : -1;
                    if (contact_law) {
                        contact_law[k] = old.contact_law[e];
                        contact_law[k].shear = sign * contact_law[k].shear;
                    } else {
                        shear[k] = sign * old.shear[e];
                    }
                    if (rolling) rolling[k] = sign * old.rolling[e];
                    if (held) held[k] = old.held[e];
                    break;
                }
            }
            ++k;
        });
    }
};

/// The wall-contact slots, `slots` a particle (wall_pass.hpp).
struct WallSlotArrays {
    std::int64_t* key;
    Vec3* shear;
    Vec3* rolling;  // with rolling resistance
    Real* overlap;
    Real* slip;  // with contact-mode laws
    Real* mu;    // with contact-mode laws
    std::uint8_t* count;
    std::uint8_t* held = nullptr;  // with a new-contact friction rule
};

/// Particle i's wall slots from those of particle order[i] (only the slots in use).
struct GatherWallSlots {
    WallSlotArrays from, to;
    const std::int32_t* order;
    std::size_t slots;
    bool laws, rolling;
    TALUS_HD void operator()(std::size_t i) const {
        const auto o = static_cast<std::size_t>(order[i]);
        to.count[i] = from.count[o];
        for (std::size_t k = 0; k < from.count[o]; ++k) {
            to.key[i * slots + k] = from.key[o * slots + k];
            to.shear[i * slots + k] = from.shear[o * slots + k];
            to.overlap[i * slots + k] = from.overlap[o * slots + k];
            if (laws) {
                to.slip[i * slots + k] = from.slip[o * slots + k];
                to.mu[i * slots + k] = from.mu[o * slots + k];
            }
            if (rolling) to.rolling[i * slots + k] = from.rolling[o * slots + k];
            if (to.held) to.held[i * slots + k] = from.held[o * slots + k];
        }
    }
};

/// inverse[order[k]] = k: a permutation's inverse.
struct InvertPermutation {
    const std::int32_t* order;
    std::int32_t* inverse;
    TALUS_HD void operator()(std::size_t k) const { inverse[order[k]] = static_cast<std::int32_t>(k); }
};

/// Bonds and anchors follow their particles: old index -> new index.
struct RenumberBonds {
    const std::int32_t* new_index;
    Bond* bonds;
    TALUS_HD void operator()(std::size_t q) const {
        bonds[q].i = new_index[bonds[q].i];
        bonds[q].j = new_index[bonds[q].j];
    }
};
template <class WithParticle>
struct RenumberParticle {  // anything with a particle index `i`
    const std::int32_t* new_index;
    WithParticle* items;
    TALUS_HD void operator()(std::size_t q) const { items[q].i = new_index[items[q].i]; }
};

/// index_of[id[i]] = i.
struct IndexIds {
    const std::int64_t* id;
    std::int64_t* index_of;
    TALUS_HD void operator()(std::size_t i) const { index_of[id[i]] = static_cast<std::int64_t>(i); }
};

/// A mesh wall as the candidate search sees it.
struct MeshSource {
    MeshSearch search;
    bool active;
};

/// Each particle's candidate triangles: those within reach (radius + skin) of it, as keys
/// (wall << 24 | triangle), sorted and distinct. count() is an upper bound (every triangle the
/// broad phase offers, repeats included), fill() writes the row and gives its length.
struct MeshCandidates {
    const Vec3* x;
    const Real* radius;
    Real skin;
    const MeshSource* meshes;
    int mesh_count;

    TALUS_HD std::int32_t count(std::size_t i) const {
        std::int32_t c = 0;
        const Real reach = radius[i] + skin;
        const Vec3 r3{reach, reach, reach};
        for (int w = 0; w < mesh_count; ++w)
            if (meshes[w].active) meshes[w].search.for_each_candidate(x[i] - r3, x[i] + r3, [&c](int) { ++c; });
        return c;
    }
    TALUS_HD std::int32_t fill(std::size_t i, std::int32_t* row) const {
        int c = 0;
        const Vec3 xi = x[i];
        const Real reach = radius[i] + skin;
        const Vec3 r3{reach, reach, reach};
        for (int w = 0; w < mesh_count; ++w) {
            if (!meshes[w].active) continue;
            const MeshSearch& m = meshes[w].search;
            m.for_each_candidate(xi - r3, xi + r3, [&](int t) {
                const std::array<int, 3>& tri = m.triangles[t];
                const auto cp = geometry::closest_point_on_triangle(xi, m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]]);
                if (norm2(cp.point - xi) <= reach * reach) row[c++] = static_cast<std::int32_t>((w << 24) | t);
            });
        }
        heap_sort(row, c);
        return unique_sorted(row, c);
    }
};
struct CountMeshCandidates {
    MeshCandidates search;
    std::int32_t* count;
    TALUS_HD void operator()(std::size_t i) const { count[i] = search.count(i); }
};
struct FillMeshCandidates {
    MeshCandidates search;
    const std::int32_t* row_start;  // the upper bounds' offsets
    std::int32_t* rows;
    std::int32_t* count;  // each row's length
    TALUS_HD void operator()(std::size_t i) const { count[i] = search.fill(i, rows + row_start[i]); }
};

/// Row i of `from` (CSR with offsets from_start) copied to its place to_start[i] in `to`; the
/// rows' lengths are to_start's differences (a compaction of rows that were bounded above).
struct CompactRows {
    const std::int32_t* from_start;
    const std::int32_t* from;
    const std::int32_t* to_start;
    std::int32_t* to;
    TALUS_HD void operator()(std::size_t i) const {
        for (std::int32_t k = 0; k < to_start[i + 1] - to_start[i]; ++k) to[to_start[i] + k] = from[from_start[i] + k];
    }
};

/// A bond's entry in the half list (its pair's), or `unlisted` when the pair is not listed
/// (stretched beyond the skin).
struct FindBondEntry {
    const Bond* bonds;
    const std::int32_t* offsets;
    const std::int32_t* partners;
    std::int32_t unlisted;
    std::int32_t* entry;
    TALUS_HD void operator()(std::size_t q) const {
        const Bond& b = bonds[q];
        const std::int32_t lo = b.i < b.j ? b.i : b.j, hi = b.i < b.j ? b.j : b.i;
        entry[q] = unlisted;
        for (std::int32_t k = offsets[lo]; k < offsets[lo + 1]; ++k)
            if (partners[k] == hi) {
                entry[q] = k;
                return;
            }
    }
};

/// After the bonds are sorted by entry: entry_bond[entry] = bond for the listed ones, and a flag
/// for the unlisted ones still intact (the serial pass's list, by a scan of the flags).
struct MarkBondEntries {
    const Bond* bonds;
    const std::int32_t* sorted_entry;
    std::int32_t unlisted;
    std::int32_t* entry_bond;
    std::int32_t* unlisted_flag;
    TALUS_HD void operator()(std::size_t q) const {
        const std::int32_t e = sorted_entry[q];
        if (e < unlisted) entry_bond[e] = static_cast<std::int32_t>(q);
        unlisted_flag[q] = e == unlisted && !bonds[q].broken ? 1 : 0;
    }
};

/// out[place[q]] = q where flag[q]: a compaction by the flags' exclusive scan `place`.
struct CompactFlagged {
    const std::int32_t* flag;
    const std::int32_t* place;
    std::int32_t* out;
    TALUS_HD void operator()(std::size_t q) const {
        if (flag[q]) out[place[q]] = static_cast<std::int32_t>(q);
    }
};

/// The thread partition's cost model for row i (deterministic, never timings): candidate pairs,
/// touching pairs and wall contacts cost differently.
struct RowCost {
    const std::int32_t* offsets;
    const std::int32_t* partners;
    const Vec3* x;
    const Real* radius;
    const std::uint8_t* wall_count;
    std::int64_t* cost;
    TALUS_HD void operator()(std::size_t i) const {
        std::int64_t c = 4 + 6 * wall_count[i] + (offsets[i + 1] - offsets[i]);
        for (std::int32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
            const auto j = static_cast<std::size_t>(partners[k]);
            const Real rs = radius[i] + radius[j];
            if (norm2(x[i] - x[j]) < rs * rs) c += 12;
        }
        cost[i] = c;
    }
};

}  // namespace talus::dem
