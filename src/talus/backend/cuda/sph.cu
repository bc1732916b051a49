// The SPH step's passes (sph/passes.hpp) on the device, for comparison with the host
// (tests/unit/test_cuda_backend.cpp). Each pass runs once on each side from the same input:
// the solver's arrays are copied to the device through Solver::view's place callback, the pass
// runs there one thread a particle, the arrays it may write come back and are compared with the
// host's run of the same functor.
#include <cuda_runtime.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "talus/backend/cuda.hpp"
#include "talus/backend/device.cuh"

namespace talus::cuda {

namespace {

/// One array of a view: its host memory, its device copy (none for the host's record), and how
/// to compare it.
struct Placed {
    std::string name;
    void* host = nullptr;
    void* device = nullptr;
    std::size_t bytes = 0;
    bool writable = false;  // a pass may write it (the solver's own arrays; not the cell list)
    bool integral = false;  // compared exactly; else as doubles
};

template <class V>
Placed placed_of(const char* name, V& v) {
    using T = typename std::remove_const_t<V>::value_type;
    static_assert(std::is_integral_v<T> || sizeof(T) % sizeof(double) == 0, "an SPH array of doubles or integers");
    Placed p;
    p.name = name;
    p.host = const_cast<void*>(static_cast<const void*>(v.data()));
    p.bytes = v.size() * sizeof(T);
    p.writable = !std::is_const_v<V>;
    p.integral = std::is_integral_v<T>;
    return p;
}

/// Solver::view's place for the device: each array uploaded, its device pointer returned.
struct DevicePlace {
    std::vector<Placed>* placed;
    bool* ok;
    template <class V>
    auto operator()(const char* name, V& v) const -> decltype(v.data()) {
        Placed p = placed_of(name, v);
        if (*ok && p.bytes > 0) {
            *ok = cudaMalloc(&p.device, p.bytes) == cudaSuccess && cudaMemcpy(p.device, p.host, p.bytes, cudaMemcpyHostToDevice) == cudaSuccess;
            if (!*ok) p.device = nullptr;
        }
        placed->push_back(p);
        return static_cast<decltype(v.data())>(p.device);
    }
};

/// Solver::view's place for the host: the arrays themselves, recorded for the comparison.
struct HostPlace {
    std::vector<Placed>* placed;
    template <class V>
    auto operator()(const char* name, V& v) const -> decltype(v.data()) {
        placed->push_back(placed_of(name, v));
        return v.data();
    }
};

/// The cell-key pass: CellOfParticle into an array.
struct CellKeys {
    sph::CellOfParticle of;
    std::int32_t* out;
    TALUS_HD void operator()(std::size_t i) const { out[i] = static_cast<std::int32_t>(of(i)); }
};

class Checker {
public:
    Checker(const sph::Solver& solver, double tolerance, SphPassCheck& out) : m_host(solver), m_tolerance(tolerance), m_out(out) {}

    /// make(view) gives the pass's functor; it runs over [0, n) on both sides.
    template <class Make>
    void pass(const char* name, std::size_t n, Make make) {
        sph::Solver device_side = m_host;  // the same input
        std::vector<Placed> on_device, on_host;
        bool ok = true;
        const sph::StepView dv = device_side.view(DevicePlace{&on_device, &ok});
        std::int32_t* device_keys = nullptr;
        std::vector<std::int32_t> keys_device(n), keys_host(n);
        if (ok && is_keys(name)) ok = (device_keys = backend::to_device(keys_device)) != nullptr || n == 0;
        if (ok) ok = launch(dv, n, make, device_keys) == cudaSuccess;
        for (Placed& p : on_device) {
            if (ok && p.writable && p.bytes > 0) ok = cudaMemcpy(p.host, p.device, p.bytes, cudaMemcpyDeviceToHost) == cudaSuccess;
            cudaFree(p.device);
        }
        if (ok && device_keys) ok = cudaMemcpy(keys_device.data(), device_keys, n * sizeof(std::int32_t), cudaMemcpyDeviceToHost) == cudaSuccess;
        cudaFree(device_keys);
        if (!ok) {
            cudaGetLastError();
            m_out.mismatches.push_back(std::string(name) + ": the device run failed");
            return;
        }
        const sph::StepView hv = m_host.view(HostPlace{&on_host});
        run_on_host(hv, n, make, keys_host.data());
        ++m_out.passes;
        if (is_keys(name)) {
            if (keys_device != keys_host) m_out.mismatches.push_back(std::string(name) + ": the cell keys differ");
            return;
        }
        for (std::size_t a = 0; a < on_host.size(); ++a) {
            const Placed &h = on_host[a], &d = on_device[a];
            if (!h.writable || h.bytes == 0) continue;
            if (h.integral) {
                if (std::memcmp(h.host, d.host, h.bytes) != 0) m_out.mismatches.push_back(std::string(name) + ": " + h.name + " differs");
                continue;
            }
            const auto* x = static_cast<const double*>(h.host);
            const auto* y = static_cast<const double*>(d.host);
            const std::size_t count = h.bytes / sizeof(double);
            double scale = 0, diff = 0;
            for (std::size_t k = 0; k < count; ++k) {
                scale = std::max(scale, std::fabs(x[k]));
                diff = std::max(diff, std::fabs(x[k] - y[k]));
                if (std::isnan(x[k]) != std::isnan(y[k])) diff = INFINITY;
            }
            const double relative = scale > 0 ? diff / scale : diff;
            m_out.worst = std::max(m_out.worst, relative);
            if (!(relative <= m_tolerance))
                m_out.mismatches.push_back(std::string(name) + ": " + h.name + " differs by " + std::to_string(relative) + " of its largest magnitude");
        }
    }

    sph::Solver& host() { return m_host; }

private:
    static bool is_keys(const char* name) { return std::strcmp(name, "cell keys") == 0; }
    template <class Make>
    static cudaError_t launch(const sph::StepView& v, std::size_t n, Make make, std::int32_t* keys) {
        const auto f = make(v);
        if constexpr (std::is_same_v<decltype(f), const sph::CellOfParticle>)
            return backend::for_each(backend::Device{}, n, CellKeys{f, keys});
        else
            return backend::for_each(backend::Device{}, n, f);
    }
    template <class Make>
    static void run_on_host(const sph::StepView& v, std::size_t n, Make make, std::int32_t* keys) {
        const auto f = make(v);
        if constexpr (std::is_same_v<decltype(f), const sph::CellOfParticle>)
            backend::for_each(backend::Serial{}, n, CellKeys{f, keys});
        else
            backend::for_each(backend::Serial{}, n, f);
    }

    sph::Solver m_host;
    double m_tolerance;
    SphPassCheck& m_out;
};

template <class K>
void check_passes(Checker& c, const K& kernel) {
    const sph::Settings& s = c.host().settings;
    const sph::StepView probe = c.host().view([](const char*, auto& a) { return a.data(); });
    const std::size_t fluid = probe.fluid, boundary = probe.count - probe.fluid, all = probe.count;
    c.pass("cell keys", all, [](const sph::StepView& v) { return sph::CellOfParticle{v}; });
    if (s.gradient_correction) c.pass("Correction", fluid, [&](const sph::StepView& v) { return sph::Correction<K>{v, kernel}; });
    c.pass("Boundary", boundary, [&](const sph::StepView& v) { return sph::Boundary<K>{v, kernel}; });
    if (probe.artificial) c.pass("ArtificialStress", all, [](const sph::StepView& v) { return sph::ArtificialStress{v}; });
    c.pass("Rates", fluid, [&](const sph::StepView& v) { return sph::Rates<K>{v, kernel}; });
    c.pass("Corrector", fluid, [](const sph::StepView& v) { return sph::Corrector{v}; });
    if (s.dynamic_boundary) c.pass("BoundaryDensity", boundary, [](const sph::StepView& v) { return sph::BoundaryDensity{v, v.dt}; });
    c.pass("Predictor", fluid, [](const sph::StepView& v) { return sph::Predictor{v}; });
}

}  // namespace

SphPassCheck check_sph_passes_on_device(const sph::Solver& solver, double tolerance) {
    SphPassCheck out;
    if (device_count() == 0) return out;
    out.ran = true;
    if (solver.steps() == 0) {
        out.mismatches.push_back("the solver has not taken a step: its arrays are not sized yet");
        return out;
    }
    Checker c(solver, tolerance, out);
    const sph::Settings& s = solver.settings;
    if (s.cubic_spline)
        check_passes(c, sph::CubicSpline{s.h(), s.dimension});
    else
        check_passes(c, sph::WendlandC2{s.h(), s.dimension});
    return out;
}

}  // namespace talus::cuda

// ---- The device step ----------------------------------------------------------------------

namespace talus::cuda {

namespace {

void check(cudaError_t e, const char* what) {
    if (e == cudaSuccess) return;
    cudaGetLastError();
    throw std::runtime_error(std::string("CUDA, ") + what + ": " + cudaGetErrorString(e));
}

/// Device memory that only grows (the cell arrays, whose size follows the material's box).
template <class T>
struct Buffer {
    T* data = nullptr;
    std::size_t capacity = 0;
    Buffer() = default;
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;
    ~Buffer() { cudaFree(data); }
    void reserve(std::size_t n) {
        if (n <= capacity) return;
        cudaFree(data);
        data = nullptr;
        capacity = 0;
        check(cudaMalloc(&data, n * sizeof(T)), "device memory for the cells");
        capacity = n;
    }
};

struct Iota32 {
    std::int32_t* out;
    TALUS_HD void operator()(std::size_t i) const { out[i] = static_cast<std::int32_t>(i); }
};
struct WallForceOf {
    const Vec3* wall_force;
    std::size_t tags, tag;
    TALUS_HD Vec3 operator()(std::size_t i) const { return wall_force[i * tags + tag]; }
};
struct Vec3Sum {
    TALUS_HD Vec3 operator()(const Vec3& a, const Vec3& b) const { return a + b; }
};
struct EscapedCount {
    sph::Escaped escaped;
    TALUS_HD std::size_t operator()(std::size_t i) const { return escaped(i) != 0 ? 1 : 0; }
};
struct CountSum {
    TALUS_HD std::size_t operator()(std::size_t a, std::size_t b) const { return a + b; }
};

}  // namespace

struct SphDevice::Impl {
    explicit Impl(const sph::Solver& s) : shadow(s) {}
    ~Impl() {
        for (Placed& p : arrays) cudaFree(p.device);
    }
    sph::Solver shadow;          // the constants, the clock and the grid; its arrays are the device's start
    std::vector<Placed> arrays;  // the solver's arrays on the device, in Solver::view's order
    sph::StepView v{};           // over them
    Buffer<std::int32_t> sorted_cell, items, start;
    Buffer<std::uint8_t> fluid_cell;

    template <class K>
    void step(const K& kernel);
};

template <class K>
void SphDevice::Impl::step(const K& kernel) {
    // Solver::step and Solver::neighbours, pass for pass, on the device.
    sph::Solver& s = shadow;
    const backend::Device dev{};
    const Real dt = s.m_dt, half = 0.5 * dt;
    const bool dbc = s.settings.dynamic_boundary;
    const std::size_t n = v.count, fluid = v.fluid, boundary = n - fluid, evolving = dbc ? n : fluid;
    if (evolving > 0) check(cudaMemcpy(v.start_density, v.density, evolving * sizeof(Real), cudaMemcpyDeviceToDevice), "the step's start");
    if (dbc) check(backend::for_each(dev, boundary, sph::BoundaryDensity{v, half}), "BoundaryDensity");
    if (s.m_plastic && fluid > 0) check(cudaMemcpy(v.start_stress, v.stress, fluid * sizeof(sph::Sym3), cudaMemcpyDeviceToDevice), "the step's start");
    check(backend::for_each(dev, fluid, sph::Predictor{v}), "Predictor");

    const std::size_t boxed = s.covers_everything() ? n : fluid;
    s.set_cells_box(backend::reduce(dev, boxed, sph::Box::empty(), sph::PointBox{v.position}, sph::BoxUnion{}));
    const geometry::CellGrid grid = s.m_cells.grid();
    const std::size_t cells = grid.cell_count();
    sorted_cell.reserve(n);
    items.reserve(n);
    start.reserve(cells + 1);
    fluid_cell.reserve(cells);
    v.cells = {grid, start.data, items.data};
    v.cells_lo = s.m_cells_lo;
    v.cells_hi = s.m_cells_hi;
    v.fluid_cell = fluid_cell.data;
    check(backend::for_each(dev, n, CellKeys{sph::CellOfParticle{v}, sorted_cell.data}), "the cell keys");
    check(backend::for_each(dev, n, Iota32{items.data}), "the cell items");
    backend::sort_by_key(dev, sorted_cell.data, items.data, n);
    check(backend::for_each(dev, n + 1, geometry::CellStarts{sorted_cell.data, n, cells, start.data}), "the cell starts");
    check(cudaMemset(fluid_cell.data, 0, cells), "the material cells");
    check(backend::for_each(dev, fluid, sph::MarkMaterialCells{grid, v.position, fluid_cell.data}), "the material cells");

    if (s.settings.gradient_correction) check(backend::for_each(dev, fluid, sph::Correction<K>{v, kernel}), "Correction");
    check(backend::for_each(dev, boundary, sph::Boundary<K>{v, kernel}), "Boundary");
    if (v.artificial) check(backend::for_each(dev, n, sph::ArtificialStress{v}), "ArtificialStress");
    check(backend::for_each(dev, fluid, sph::Rates<K>{v, kernel}), "Rates");
    check(backend::for_each(dev, fluid, sph::Corrector{v}), "Corrector");
    if (dbc) check(backend::for_each(dev, boundary, sph::BoundaryDensity{v, dt}), "BoundaryDensity");
    s.m_time += dt;
    ++s.m_steps;
}

SphDevice::SphDevice(const sph::Solver& solver) {
    if (device_count() == 0) throw std::runtime_error("no CUDA device found");
    m = std::make_unique<Impl>(solver);
    sph::Solver& s = m->shadow;
    s.size_step_arrays();
    bool ok = true;
    m->v = s.view(DevicePlace{&m->arrays, &ok});
    if (!ok) {
        cudaGetLastError();
        throw std::runtime_error("CUDA: the SPH state does not fit in the device's memory");
    }
}

SphDevice::~SphDevice() = default;

void SphDevice::step() {
    const sph::Settings& s = m->shadow.settings;
    if (s.cubic_spline)
        m->step(sph::CubicSpline{s.h(), s.dimension});
    else
        m->step(sph::WendlandC2{s.h(), s.dimension});
}

Real SphDevice::time() const { return m->shadow.m_time; }
std::int64_t SphDevice::steps() const { return m->shadow.m_steps; }

void SphDevice::download(sph::Solver& solver) const {
    const sph::Solver& s = m->shadow;
    solver.size_step_arrays();
    std::vector<Placed> host;
    solver.view(HostPlace{&host});
    if (host.size() != m->arrays.size()) throw std::logic_error("SphDevice::download: not the solver it was made from");
    for (std::size_t a = 0; a < host.size(); ++a) {
        const Placed& d = m->arrays[a];
        if (!d.writable || d.bytes == 0) continue;
        if (host[a].bytes != d.bytes) throw std::logic_error("SphDevice::download: " + d.name + " has another size on the host");
        check(cudaMemcpy(host[a].host, d.device, d.bytes, cudaMemcpyDeviceToHost), "copying the state back");
    }
    solver.m_time = s.m_time;
    solver.m_steps = s.m_steps;
}

Vec3 SphDevice::wall_force(int tag) const {
    const sph::StepView& v = m->v;
    if (tag < 0 || tag >= v.tags) return {};
    return backend::reduce(backend::Device{}, v.fluid, Vec3{},
                           WallForceOf{v.wall_force, static_cast<std::size_t>(v.tags), static_cast<std::size_t>(tag)}, Vec3Sum{});
}

std::size_t SphDevice::escaped(const Vec3& lo, const Vec3& hi) const {
    const sph::StepView& v = m->v;
    const sph::Escaped e{lo, hi, v.dimension == 2, v.position, v.density, v.material, v.materials};
    return backend::reduce(backend::Device{}, v.fluid, std::size_t{0}, EscapedCount{e}, CountSum{});
}

}  // namespace talus::cuda
