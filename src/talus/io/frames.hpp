#pragma once
// The frames of a run: frame_NNNNN.vtp with the particles and the fields asked for, each line
// series of the engine (bonds, anchors) as NAME_NNNNN.vtp, the .pvd files ParaView opens, and
// the boundaries once (walls.vtp, terrain.vtp).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "talus/io/vtk.hpp"
#include "talus/run/engine.hpp"

namespace talus::io {

/// Writes frame number `frame` and the .pvd series listing every frame so far (`pvd`, which it
/// extends).
void write_frame(const std::filesystem::path& dir, const run::Engine& engine, const std::vector<std::string>& fields, std::int64_t frame,
                 std::vector<PvdEntry>& pvd);

/// walls.vtp (planes, as squares twice the particles' extent across, and meshes other than a
/// heightfield) and terrain.vtp (the heightfield), where the engine has them.
void write_boundaries(const std::filesystem::path& dir, const run::Engine& engine);

}  // namespace talus::io
