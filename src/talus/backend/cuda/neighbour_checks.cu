// The DEM neighbour build (dem/neighbour_pass.hpp) on the device, for comparison with the host
// (tests/unit/test_cuda_backend.cpp): the same kernels and the same sequence as
// Solver::rebuild, with the Device policy's primitives (Thrust's stable sort and scan).
#include <cuda_runtime.h>

#include <numeric>

#include "talus/backend/cuda.hpp"
#include "talus/backend/device.cuh"
#include "talus/dem/neighbour_pass.hpp"

namespace talus::cuda {

namespace {

struct Iota {
    std::int32_t* out;
    __device__ void operator()(std::size_t i) const { out[i] = static_cast<std::int32_t>(i); }
};

/// The grid Solver::rebuild makes for these particles.
geometry::CellGrid grid_of(const dem::ParticleExtent& e, std::size_t n, Real skin) {
    return geometry::CellGrid(e.lo, e.hi, 2 * e.rmax + skin, 2.0 * static_cast<double>(n) + 64, 1.26);
}

}  // namespace

using backend::download;
using backend::upload;

void neighbour_list_on_host(NeighbourListArrays& a) {
    const std::size_t n = a.position.size();
    const backend::Host exec{2};
    const auto e = backend::reduce(exec, n, dem::ParticleExtent{}, dem::ExtentOf{a.position.data(), a.radius.data()}, dem::ExtentUnion{});
    geometry::CellList cells(grid_of(e, n, a.skin));
    std::vector<std::int32_t> cell(n);
    backend::for_each(exec, n, dem::CellOfParticle{cells.grid(), a.position.data(), cell.data()});
    cells.file(exec, n, [&](std::size_t i) { return cell[i]; });
    const dem::NeighbourSearch search{cells.view(), cell.data(), a.position.data(), a.radius.data(), a.skin};
    a.offsets.assign(n + 1, 0);
    backend::for_each(exec, n, dem::CountNeighbours{search, a.offsets.data()});
    backend::exclusive_scan(exec, a.offsets.data(), n + 1, a.offsets.data(), std::int32_t{0});
    a.partners.resize(static_cast<std::size_t>(a.offsets[n]));
    std::vector<Vec3> shear(a.partners.size());
    backend::for_each(exec, n, dem::FillNeighbours{search, a.offsets.data(), a.partners.data(), shear.data(), nullptr, nullptr, dem::ListHistory{}});
}

bool neighbour_list_on_device(NeighbourListArrays& a) {
    if (device_count() == 0 || a.position.empty()) return false;
    const std::size_t n = a.position.size();
    const backend::Device exec{};
    bool ok = true;
    Vec3* x = upload(a.position, ok);
    Real* r = upload(a.radius, ok);
    if (!ok) {
        cudaFree(x);
        cudaFree(r);
        return false;
    }
    const auto e = backend::reduce(exec, n, dem::ParticleExtent{}, dem::ExtentOf{x, r}, dem::ExtentUnion{});
    const geometry::CellGrid grid = grid_of(e, n, a.skin);
    const std::size_t cells = grid.cell_count();
    std::int32_t* cell = upload(std::vector<std::int32_t>(n), ok);
    std::int32_t* sorted = upload(std::vector<std::int32_t>(n), ok);
    std::int32_t* items = upload(std::vector<std::int32_t>(n), ok);
    std::int32_t* start = upload(std::vector<std::int32_t>(cells + 1), ok);
    std::int32_t* offsets = upload(std::vector<std::int32_t>(n + 1, 0), ok);
    std::int32_t* partners = nullptr;
    Vec3* shear = nullptr;
    if (ok) ok = backend::for_each(exec, n, dem::CellOfParticle{grid, x, cell}) == cudaSuccess;
    if (ok) ok = cudaMemcpy(sorted, cell, n * sizeof(std::int32_t), cudaMemcpyDeviceToDevice) == cudaSuccess;
    if (ok) ok = backend::for_each(exec, n, Iota{items}) == cudaSuccess;
    if (ok) backend::sort_by_key(exec, sorted, items, n);
    if (ok) ok = backend::for_each(exec, n + 1, geometry::CellStarts{sorted, n, cells, start}) == cudaSuccess;
    const dem::NeighbourSearch search{geometry::CellView{grid, start, items}, cell, x, r, a.skin};
    if (ok) ok = backend::for_each(exec, n, dem::CountNeighbours{search, offsets}) == cudaSuccess;
    if (ok) backend::exclusive_scan(exec, offsets, n + 1, offsets, std::int32_t{0});
    a.offsets.assign(n + 1, 0);
    download(offsets, a.offsets, ok);
    const std::size_t entries = ok ? static_cast<std::size_t>(a.offsets[n]) : 0;
    a.partners.assign(entries, 0);
    offsets = upload(a.offsets, ok);
    partners = upload(a.partners, ok);
    shear = upload(std::vector<Vec3>(entries), ok);
    if (ok && entries > 0)
        ok = backend::for_each(exec, n, dem::FillNeighbours{search, offsets, partners, shear, nullptr, nullptr, dem::ListHistory{}}) == cudaSuccess;
    download(partners, a.partners, ok);
    for (void* p : {static_cast<void*>(x), static_cast<void*>(r), static_cast<void*>(cell), static_cast<void*>(sorted), static_cast<void*>(items),
                    static_cast<void*>(start), static_cast<void*>(offsets), static_cast<void*>(shear)})
        cudaFree(p);
    if (!ok) cudaGetLastError();
    return ok;
}

}  // namespace talus::cuda
