// The commands about a scenario and its terrain: run, check, terrain, info.
#include <cstdio>
#include <CLI/Version.hpp>
#include <spdlog/version.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <limits>
#include <numbers>
#include <sstream>
#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "talus/core/error.hpp"
#include "talus/core/files.hpp"
#include "talus/backend/backend.hpp"
#include "talus/build_info.hpp"
#ifdef TALUS_HAVE_CUDA
#include "talus/backend/cuda.hpp"
#endif
#include "talus/geometry/mesh.hpp"
#include "talus/io/vtk.hpp"
#include "talus/run/scene.hpp"
#include "talus/scenario/build.hpp"
#include "talus/scenario/default_scenario.hpp"
#include "talus/scenario/keys.hpp"
#include "talus/terrain/heightfield.hpp"
#include "talus/terrain/raster.hpp"

namespace fs = std::filesystem;

namespace talus::cli {

scenario::Scenario load(const std::string& file) {
    if (file.empty()) {
        spdlog::info(
            "no scenario given: running the embedded default scenario (a small Cidu-like dip-slope slide in stages; see `talus run "
            "--print-default`)");
        return scenario::parse_scenario_text(scenario::embedded_scenario_text(), "<embedded>", fs::current_path());
    }
    return scenario::parse_scenario_file(file);
}

int keys_command(const std::string& table) {
    std::vector<std::string> names;
    for (const auto& t : scenario::key_tables()) names.push_back(t.path);
    if (!table.empty() && std::find(names.begin(), names.end(), table) == names.end()) {
        fmt::print(stderr, "error: TABLE: no scenario table \"{}\"; {}\n", table, known_names_hint(table, names));
        return exit_code::bad_input;
    }
    for (const auto& t : scenario::key_tables()) {
        if (!table.empty() && t.path != table) continue;
        if (table.empty()) fmt::print("### {}\n", t.path);
        fmt::print("{}", scenario::key_reference(t.path));
        if (table.empty()) fmt::print("\n");
    }
    return 0;
}

int info_command() {
    fmt::print("talus {} (commit {}, {} build, {})\n", TALUS_VERSION, TALUS_GIT_COMMIT, TALUS_BUILD_TYPE, TALUS_COMPILER);
#ifdef TALUS_HAVE_CUDA
    fmt::print("backends: cpu (OpenMP {}), cuda (compiled for sm_90)\n", _OPENMP);
    const int devices = cuda::device_count();
    if (devices == 0) fmt::print("CUDA devices: none found\n");
    for (int d = 0; d < devices; ++d) fmt::print("CUDA device {}: {}\n", d, cuda::device_description(d));
#else
    fmt::print("backends: cpu (OpenMP {}); cuda not compiled (configure with -DTALUS_CUDA=ON)\n", _OPENMP);
#endif
    fmt::print("OpenMP threads available: {} (cores: {})\n", backend::default_threads(), backend::core_count());
    fmt::print("methods: dem (3D spheres, 2D disks)\n");
    fmt::print("dependencies: toml++ {}.{}.{}, CLI11 {}, spdlog {}.{}.{}, fmt {}.{}.{}, GDAL {}\n", TOML_LIB_MAJOR, TOML_LIB_MINOR, TOML_LIB_PATCH,
               CLI11_VERSION, SPDLOG_VER_MAJOR, SPDLOG_VER_MINOR, SPDLOG_VER_PATCH, FMT_VERSION / 10000, FMT_VERSION / 100 % 100, FMT_VERSION % 100,
               terrain::gdal_version());
    return 0;
}

int check_command(const std::string& file, int threads) {
    const auto sc = scenario::parse_scenario_file(file);
    const auto engine = run::build_engine(sc, scenario::resolve_threads(threads, sc.simulation.threads));
    const run::Scene& scene = engine->scene();
    fmt::print("{}: ok\n  {} particles in {} bodies, {} walls\n  dt = {:.4g} s ({}, critical {:.4g} s), duration {} s\n", file,
               engine->particles().count, scene.bodies.size(), engine->boundaries().size(), engine->dt(), scene.dt_auto ? "auto" : "given",
               scene.critical_dt, sc.simulation.duration);
    for (const auto& b : scene.bodies)
        fmt::print(
            "  body {}: {} fill, {} particles, porosity {:.3f}{}; volume {:.4g} m3 from the region, {:.4g} m3 from the particles "
            "(solid {:.4g} m3 / (1 - porosity)); largest overlap {:.2g} % of a radius; {} particles removed by the fill\n",
            b.name, b.fill, b.particles, b.porosity, b.porosity_target ? fmt::format(" (target {:.3f})", *b.porosity_target) : "", b.region_volume,
            b.volume_from_particles, b.particle_volume, 100 * b.max_overlap, b.removed);
    return 0;
}

int run_command(const std::string& scenario_file, const std::string& resume_dir, const run::RunOptions& options) {
    const run::RunResult res = resume_dir.empty() ? run::run_scenario(load(scenario_file), options) : run::resume_run(resume_dir, options);
    spdlog::info("results in {}", res.dir.string());
    return res.interrupted ? exit_code::interrupted : exit_code::ok;
}

/// `talus terrain`: what talus makes of a raster, optionally exported for inspection.
int terrain_command(const std::string& file, double cell, const std::string& stl, const std::string& vtk) {
    // As terrain.cell_size: the cell size of a raster without georeference, else a resampling.
    terrain::Raster dem = terrain::read_raster(file, 1, cell > 0 ? std::optional<double>(cell) : std::nullopt);
    if (cell > 0 && dem.georeferenced) dem = terrain::resample(dem, cell);
    const auto mesh = terrain::heightfield_mesh(dem, file);
    double zmin = 1e300, zmax = -1e300, steepest = 0;
    long nodata = 0;
    for (double z : dem.values) {
        if (dem.is_nodata(z)) {
            ++nodata;
            continue;
        }
        zmin = std::min(zmin, z);
        zmax = std::max(zmax, z);
    }
    for (const auto& t : mesh.triangles) {
        const Vec3 n = normalized(cross(mesh.vertices[static_cast<std::size_t>(t[1])] - mesh.vertices[static_cast<std::size_t>(t[0])],
                                        mesh.vertices[static_cast<std::size_t>(t[2])] - mesh.vertices[static_cast<std::size_t>(t[0])]));
        steepest = std::max(steepest, std::acos(std::clamp(n.z, -1.0, 1.0)) * 180 / 3.14159265358979);
    }
    fmt::print("{}: {} x {} cells of {:.4g} x {:.4g} m, x {:.2f} .. {:.2f}, y {:.2f} .. {:.2f}\n", file, dem.cols, dem.rows, dem.dx, -dem.dy,
               dem.xmin(), dem.xmax(), dem.ymin(), dem.ymax());
    fmt::print("  elevation {:.2f} .. {:.2f} m, {} nodata cells, {} facets, steepest facet {:.1f} deg\n", zmin, zmax, nodata, mesh.triangles.size(),
               steepest);
    if (!stl.empty()) {
        geometry::write_stl(stl, mesh);
        fmt::print("  wrote {}\n", stl);
    }
    if (!vtk.empty()) {
        io::write_mesh_vtp(vtk, mesh);
        fmt::print("  wrote {}\n", vtk);
    }
    return 0;
}

}  // namespace talus::cli
