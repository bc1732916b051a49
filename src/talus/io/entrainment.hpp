#pragma once
// entrainment.csv ([entrainment], seed 003): how much of an erodible bed the moving mass has
// taken along, and how it pushes the bed, at each history time; its figures for summary.json.
// docs/analysis.md defines each column.
#include <filesystem>
#include <optional>
#include <vector>

#include "talus/core/files.hpp"
#include "talus/core/json.hpp"
#include "talus/run/engine.hpp"
#include "talus/run/scene.hpp"
#include "talus/scenario/scenario.hpp"

namespace talus::io {

/// One row's figures, from the engine's bodies and contacts now.
struct EntrainmentRow {
    double time = 0;
    double entrained_volume = 0, entrained_mass = 0;  // bed bodies displaced beyond the threshold [m3 of solid, kg]
    double source_mass = 0;
    double amplification = 1;     // (source + entrained mass) / source mass
    double thrust = 0, shear = 0;  // the source's force on the bed along the travel direction [N]: on trailing faces, on the top
    Vec3 direction;                // of travel (unit; zero when the source is at rest and none is given)
    std::optional<double> failure_surface;  // the failed bed's front against the section's base [rad]
};

/// The figures at the engine's time. `bed` and `source` are group indices (source: resolved,
/// never empty); `threshold` [m]; volumes per unit thickness in 2D.
EntrainmentRow entrainment_row(const run::Engine& engine, const scenario::EntrainmentSpec& spec, const std::vector<int>& bed,
                               const std::vector<int>& source, double threshold, int dimension);

class EntrainmentWriter {
public:
    /// Resolves the groups and the threshold from the built scene; a no-op without [entrainment].
    void open(const std::filesystem::path& dir, const scenario::Scenario& sc, const run::Scene& scene, const run::Engine& engine, bool resuming);
    void write(const run::Engine& engine);
    /// summary.json's "entrainment", from entrainment.csv as written (so that a resumed run's
    /// figures cover the whole run); none without [entrainment].
    std::optional<Json> summary(const std::filesystem::path& dir) const;

private:
    std::optional<scenario::EntrainmentSpec> m_spec;
    std::vector<int> m_bed, m_source;
    double m_threshold = 0;
    int m_dimension = 3;
    AppendFile m_file;
    double m_last_time = -1;
};

}  // namespace talus::io
