#pragma once
// The SPH engine behind the engine seam (run/engine.hpp): a scenario with method = "sph" built
// into an sph::Solver (bodies on the lattice at [sph] dx, geostatic; walls and the terrain as
// layers of boundary particles) answering the run loop's and the observers' questions.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "talus/run/engine.hpp"
#include "talus/run/scene.hpp"
#include "talus/scenario/scenario.hpp"
#include "talus/sph/solver.hpp"

namespace talus::cuda {
class SphDevice;
}

namespace talus::sph {

class Engine final : public run::Engine {
public:
    /// Builds and checks the scene (errors located in the scenario). `sc` must outlive it.
    /// on_device: the steps run on CUDA device 0 (a CUDA build; an InputError on --device
    /// otherwise), the host's arrays refreshed only when an observer reads them.
    Engine(const scenario::Scenario& sc, int threads, bool on_device = false);

    const run::Scene& scene() const override { return m_scene; }
    std::string resolved_scenario() const override;
    void initialize() override;
    void step() override;
    double time() const override;
    double dt() const override { return m_solver.dt(); }
    std::int64_t steps() const override;
    int threads() const override { return m_solver.settings.threads; }
    run::ParticleView particles() const override;
    std::size_t particle_count() const override { return m_solver.fluid_count(); }
    std::vector<std::string> frame_fields(const std::vector<std::string>& asked) const override;
    run::Field field(const std::string& name) const override;
    std::vector<std::string> monitor_fields() const override { return {"pressure", "density"}; }
    std::int64_t index_of(std::int64_t id) const override;
    std::vector<run::Scalar> energy() const override;
    std::vector<std::string> counter_names() const override { return {"particles", "removed"}; }
    std::vector<double> counters() const override;
    std::optional<double> equilibrium() const override { return std::nullopt; }
    std::vector<run::Boundary> boundaries() const override;
    run::GroundLoad ground_load() const override { return {m_ground_force, m_impulse}; }
    std::vector<run::LineSeries> line_series() const override { return {}; }
    std::vector<run::Table> tables() const override { return {}; }
    std::vector<run::Scalar> stage_figures() const override { return {}; }
    void describe(run::Json& summary) const override;
    void begin_stage(const scenario::StageSpec&) override {}
    void resume_stages(const scenario::Scenario&, int) override {}
    void save(std::ostream& out) const override;
    void load(std::istream& in) override;

    const Solver& solver() const {
        sync();
        return m_solver;
    }

private:
    struct BoundaryInfo {
        std::string name;
        std::optional<Vec3> plane_point, plane_normal;
        bool terrain = false;
        std::shared_ptr<const geometry::TriangleMesh> mesh;  // a mesh wall's (walls.vtp)
    };
    void build_bodies();
    void build_boundaries();
    void remove_escaped();  // particles out of the domain or at a non-physical density
    void remove_particles(const std::vector<std::uint8_t>& keep);  // from the solver and the engine's arrays
    Vec3 ground_force() const;
    void sync() const;           // a device run's state into m_solver and m_force, where a step has moved it
    void update_forces() const;  // m_force from the last rates

    const scenario::Scenario& m_sc;
    run::Scene m_scene;
    mutable Solver m_solver;  // a device run's host copy, refreshed by sync() on reading
    std::shared_ptr<cuda::SphDevice> m_device;  // a device run's state (shared_ptr: the type is complete in CUDA builds only)
    mutable bool m_stale = false;                // m_solver is behind m_device
    int m_layers = 3;
    Real m_sound_speed = 0;  // the equation of state's, as resolved
    std::vector<BoundaryInfo> m_boundaries;
    std::optional<geometry::TriangleMesh> m_terrain_mesh;  // terrain.vtp
    Vec3 m_domain_lo, m_domain_hi;
    // Per material particle, in the solver's order.
    std::vector<std::int64_t> m_id;
    std::vector<std::int32_t> m_group;
    std::vector<Vec3> m_initial;
    mutable std::vector<Vec3> m_force;
    std::vector<Real> m_radius;
    std::int64_t m_removed_domain = 0, m_removed_density = 0;
    Vec3 m_ground_force, m_impulse;
};

}  // namespace talus::sph
