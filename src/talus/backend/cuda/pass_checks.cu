// The DEM contact passes (dem/pair_pass.hpp, dem/wall_pass.hpp) on the device, for comparison
// with the host (tests/unit/test_cuda_backend.cpp): one Out for both sides, which adds with
// atomics on the device and in place on the host.
#include <cuda_runtime.h>

#include <memory>

#include "talus/backend/cuda.hpp"
#include "talus/backend/device.cuh"

namespace talus::cuda {

namespace {

TALUS_HD inline void add_to(Real& to, Real x) {
#ifdef __CUDA_ARCH__
    atomicAdd(&to, x);
#else
    to += x;
#endif
}
TALUS_HD inline void add_to(Vec3& to, const Vec3& x) {
    add_to(to.x, x.x);
    add_to(to.y, x.y);
    add_to(to.z, x.z);
}
TALUS_HD inline void count(int& to) {
#ifdef __CUDA_ARCH__
    atomicAdd(&to, 1);
#else
    ++to;
#endif
}

/// Sums for the whole pass: [0] damping work, [1] friction work; counts of breaks, queued laws
/// and parked wall contacts.
struct Totals {
    Real work[2];
    int breaks, queued, parked;
};

/// Both passes' Out: shared results go through add_to.
struct AtomicOut {
    Vec3* force;
    Vec3* torque;
    dem::WallLoad* wall_loads;
    Totals* totals;
    Real damping_work = 0, friction_work = 0;  // this particle's, added to the totals at its end

    TALUS_HD void add(std::int32_t p, const Vec3& f, const Vec3& t, Real) {
        add_to(force[p], f);
        add_to(torque[p], t);
    }
    TALUS_HD void queue_law(std::size_t, std::int32_t, Real, const Vec3&, Real, Real) { count(totals->queued); }
    TALUS_HD void evaluate_law(std::int32_t, Real, const Vec3&, Real, Real, Real&, Real&) { count(totals->queued); }
    TALUS_HD void bond_broke(const dem::Bond&, const Vec3&, int) { count(totals->breaks); }
    TALUS_HD void excess_overlap(Real, std::int32_t, std::int32_t) {}
    TALUS_HD void wall_load(int wall, const Vec3& f, const Vec3& point) {
        add_to(wall_loads[wall].force, -1.0 * f);
        add_to(wall_loads[wall].moment, -1.0 * cross(point, f));
    }
    TALUS_HD void park(std::int32_t, int, const dem::WallSlot&) { count(totals->parked); }
    TALUS_HD void finish() {
        add_to(totals->work[0], damping_work);
        add_to(totals->work[1], friction_work);
    }
};

/// Particle i's pair row, then its walls: as the host step does, one after the other.
struct ContactRow {
    dem::PairPass<AtomicOut> pair;
    dem::WallPass<AtomicOut> wall;
    AtomicOut out;
    dem::WallScratch* scratch;  // one a particle on the device (a thread's would do; this is a check)
    bool walls;
    TALUS_HD void operator()(std::int32_t i) const {
        AtomicOut o = out;
        pair(i, o);
        if (walls) wall(i, o, scratch[i]);
        o.finish();
    }
};

/// The arrays' views: on the host the vectors' own, on the device copies.
struct Views {
    Vec3 *x, *v, *w, *shear, *rolling, *vertices, *force, *torque, *slot_shear, *slot_rolling;
    Real *radius, *mass, *mu, *slot_overlap, *slot_slip, *slot_mu;
    std::int32_t *cls, *offsets, *partners, *entry_bond, *cand_offsets, *candidates;
    dem::ContactParams* table;
    dem::Bond* bonds;
    dem::ParallelBond::Params* bond_params;
    dem::PlaneView* planes;
    dem::MeshView* mesh;
    std::array<int, 3>*triangles, *edges;
    std::int64_t* slot_key;
    std::uint8_t* slot_count;
    dem::WallLoad* wall_loads;
    Totals* totals;
};

ContactRow row_of(const ContactPassArrays& a, const Views& d, dem::WallScratch* scratch) {
    const dem::ContactBodies body{d.x, d.v, d.w, d.radius, d.mass, d.cls, d.mu};
    const dem::PairArrays pair{.body = body,
                               .offsets = d.offsets,
                               .partners = d.partners,
                               .shear = d.shear,
                               .contact_law = nullptr,
                               .rolling = d.rolling,
                               .contact_table = d.table,
                               .classes = a.classes,
                               .entry_bond = a.entry_bond.empty() ? nullptr : d.entry_bond,
                               .bonds = d.bonds,
                               .bond_params = d.bond_params,
                               .pair_law = nullptr,
                               .dt = a.dt,
                               .time = a.time,
                               .dimension = a.dimension,
                               .pass = 1,
                               .rolling_enabled = a.rolling_enabled,
                               .advance_bonds = true,
                               .normal_sums = false};
    dem::WallArrays wall{.body = body,
                         .force = d.force,
                         .torque = d.torque,
                         .normal_sum = nullptr,
                         .planes = d.planes,
                         .plane_count = static_cast<int>(a.planes.size()),
                         .meshes = d.mesh,
                         .mesh_count = a.triangles.empty() ? 0 : 1,
                         .mesh_cand_offsets = d.cand_offsets,
                         .mesh_candidates = d.candidates,
                         .slot_key = d.slot_key,
                         .slot_shear = d.slot_shear,
                         .slot_rolling = d.slot_rolling,
                         .slot_overlap = d.slot_overlap,
                         .slot_slip = d.slot_slip,
                         .slot_mu = d.slot_mu,
                         .slot_count = d.slot_count,
                         .slots = a.slots,
                         .contact_table = d.table,
                         .classes = a.classes,
                         .pair_law = nullptr,
                         .dt = a.dt,
                         .rolling_enabled = a.rolling_enabled,
                         .contact_laws = false,
                         .particle_laws = false};
    dem::set_fast_planes(wall);
    return {{pair}, {wall}, {d.force, d.torque, d.wall_loads, d.totals}, scratch, !a.slot_key.empty()};
}

void prepare_outputs(ContactPassArrays& a) {
    a.force.assign(a.position.size(), Vec3{});
    a.torque.assign(a.position.size(), Vec3{});
    a.wall_loads.assign(a.planes.size() + (a.triangles.empty() ? 0 : 1), dem::WallLoad{});
}

void store(ContactPassArrays& a, const Totals& t) {
    a.damping_work = t.work[0];
    a.friction_work = t.work[1];
    a.breaks = t.breaks;
    a.queued = t.queued;
    a.parked = t.parked;
}

}  // namespace

using backend::download;
using backend::upload;

void contact_passes_on_host(ContactPassArrays& a) {
    prepare_outputs(a);
    std::vector<Real> slip(a.slot_key.size()), mu(a.slot_key.size());
    dem::MeshView mesh{a.vertices.data(), a.triangles.data(), a.triangle_edges.data(), a.mesh_class, true};
    Totals totals{};
    const Views d{a.position.data(),
                  a.velocity.data(),
                  a.angular_velocity.data(),
                  a.shear.data(),
                  a.rolling.data(),
                  a.vertices.data(),
                  a.force.data(),
                  a.torque.data(),
                  a.slot_shear.data(),
                  a.slot_rolling.data(),
                  a.radius.data(),
                  a.mass.data(),
                  a.particle_mu.data(),
                  a.slot_overlap.data(),
                  slip.data(),
                  mu.data(),
                  a.contact_class.data(),
                  a.offsets.data(),
                  a.partners.data(),
                  a.entry_bond.data(),
                  a.cand_offsets.data(),
                  a.candidates.data(),
                  a.contact_table.data(),
                  a.bonds.data(),
                  a.bond_params.data(),
                  a.planes.data(),
                  &mesh,
                  a.triangles.data(),
                  a.triangle_edges.data(),
                  a.slot_key.data(),
                  a.slot_count.data(),
                  a.wall_loads.data(),
                  &totals};
    auto scratch = std::make_unique<dem::WallScratch>();
    const ContactRow row = row_of(a, d, nullptr);
    for (std::int32_t i = 0; i < static_cast<std::int32_t>(a.position.size()); ++i) {
        AtomicOut o = row.out;
        row.pair(i, o);
        if (row.walls) row.wall(i, o, *scratch);
        o.finish();
    }
    store(a, totals);
}

bool contact_passes_on_device(ContactPassArrays& a) {
    if (device_count() == 0 || a.position.empty()) return false;
    prepare_outputs(a);
    const std::size_t n = a.position.size();
    bool ok = true;
    Views d{};
    d.x = upload(a.position, ok), d.v = upload(a.velocity, ok), d.w = upload(a.angular_velocity, ok);
    d.shear = upload(a.shear, ok), d.rolling = upload(a.rolling, ok), d.vertices = upload(a.vertices, ok);
    d.force = upload(a.force, ok), d.torque = upload(a.torque, ok);
    d.slot_shear = upload(a.slot_shear, ok), d.slot_rolling = upload(a.slot_rolling, ok);
    d.radius = upload(a.radius, ok), d.mass = upload(a.mass, ok), d.mu = upload(a.particle_mu, ok);
    d.slot_overlap = upload(a.slot_overlap, ok);
    d.slot_slip = upload(std::vector<Real>(a.slot_key.size()), ok), d.slot_mu = upload(std::vector<Real>(a.slot_key.size()), ok);
    d.cls = upload(a.contact_class, ok), d.offsets = upload(a.offsets, ok), d.partners = upload(a.partners, ok);
    d.entry_bond = upload(a.entry_bond, ok), d.cand_offsets = upload(a.cand_offsets, ok), d.candidates = upload(a.candidates, ok);
    d.table = upload(a.contact_table, ok), d.bonds = upload(a.bonds, ok), d.bond_params = upload(a.bond_params, ok);
    d.planes = upload(a.planes, ok);
    d.triangles = upload(a.triangles, ok), d.edges = upload(a.triangle_edges, ok);
    d.mesh = upload(std::vector<dem::MeshView>{{d.vertices, d.triangles, d.edges, a.mesh_class, true}}, ok);
    d.slot_key = upload(a.slot_key, ok), d.slot_count = upload(a.slot_count, ok);
    d.wall_loads = upload(a.wall_loads, ok);
    std::vector<Totals> totals(1, Totals{});
    d.totals = upload(totals, ok);
    dem::WallScratch* scratch = nullptr;
    ok = ok && cudaMalloc(&scratch, sizeof(dem::WallScratch) * n) == cudaSuccess;
    if (ok) ok = backend::for_each(backend::Device{64}, static_cast<std::int32_t>(n), row_of(a, d, scratch)) == cudaSuccess;
    cudaFree(scratch);
    download(d.shear, a.shear, ok), download(d.rolling, a.rolling, ok), download(d.force, a.force, ok), download(d.torque, a.torque, ok);
    download(d.slot_shear, a.slot_shear, ok), download(d.slot_rolling, a.slot_rolling, ok), download(d.slot_overlap, a.slot_overlap, ok);
    download(d.slot_key, a.slot_key, ok), download(d.slot_count, a.slot_count, ok), download(d.bonds, a.bonds, ok);
    download(d.wall_loads, a.wall_loads, ok), download(d.totals, totals, ok);
    for (void* p : {static_cast<void*>(d.x),           static_cast<void*>(d.v),
                    static_cast<void*>(d.w),           static_cast<void*>(d.vertices),
                    static_cast<void*>(d.radius),      static_cast<void*>(d.mass),
                    static_cast<void*>(d.mu),          static_cast<void*>(d.slot_slip),
                    static_cast<void*>(d.slot_mu),     static_cast<void*>(d.cls),
                    static_cast<void*>(d.offsets),     static_cast<void*>(d.partners),
                    static_cast<void*>(d.entry_bond),  static_cast<void*>(d.cand_offsets),
                    static_cast<void*>(d.candidates),  static_cast<void*>(d.table),
                    static_cast<void*>(d.bond_params), static_cast<void*>(d.planes),
                    static_cast<void*>(d.triangles),   static_cast<void*>(d.edges),
                    static_cast<void*>(d.mesh)})
        cudaFree(p);
    if (ok) store(a, totals[0]);
    if (!ok) cudaGetLastError();
    return ok;
}

}  // namespace talus::cuda
