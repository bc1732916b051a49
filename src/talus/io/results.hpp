#pragma once
// What a run leaves at its end besides its series and frames: final_particles.csv, the
// engine's tables (bond_breaks.csv) and the deposit thickness maps on the terrain's grid.
#include <filesystem>
#include <optional>

#include "talus/run/engine.hpp"
#include "talus/run/scene.hpp"

namespace talus::scenario {
struct Scenario;
}

namespace talus::io {

/// The last state as a table, in id order (for scripts, QGIS, and the peer benchmark): id, x, y,
/// z, vx, vy, vz, radius, group, x0, y0, z0.
void write_final_particles(const std::filesystem::path& dir, const run::Engine& engine, const run::Scene& scene);

/// The engine's tables, each as its file in `dir`.
void write_tables(const std::filesystem::path& dir, const run::Engine& engine);

/// deposit_thickness.tif (by [deposit] method) and the other method's map, on the terrain's
/// grid, from the free particles; returns their figures for summary.json (none without a
/// terrain or without free particles).
std::optional<run::Json> write_deposit_maps(const std::filesystem::path& dir, const run::Engine& engine, const run::Scene& scene,
                                            const scenario::Scenario& sc);

}  // namespace talus::io
