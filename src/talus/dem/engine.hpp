#pragma once
// The DEM engine behind the engine seam (run/engine.hpp): a built scenario (the solver and the
// tables its stages scale) answering the run loop's and the observers' questions.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "talus/run/engine.hpp"
#include "talus/scenario/build.hpp"

namespace talus::dem {

class Engine final : public run::Engine {
public:
    /// `sc` must outlive the engine (stages read it).
    Engine(const scenario::Scenario& sc, scenario::BuiltSimulation built) : m_sc(sc), m_built(std::move(built)) {}

    const run::Scene& scene() const override { return m_built.scene; }
    std::string resolved_scenario() const override;
    void initialize() override {
        solver().initialize();  // the first rebuild reorders the particles
        ++m_generation;
    }
    void step() override { solver().step(); }
    double time() const override { return solver().time(); }
    double dt() const override { return solver().settings.dt; }
    std::int64_t steps() const override { return solver().steps(); }
    int threads() const override { return solver().settings.threads; }

    run::ParticleView particles() const override;
    std::size_t particle_count() const override { return solver().particles.size(); }  // every step: not the clump views
    run::ParticleView bodies() const override;
    std::int64_t body_index_of(std::int64_t id) const override;
    run::Field body_field(const std::string& name) const override;
    std::vector<std::string> frame_fields(const std::vector<std::string>& asked) const override;
    run::Field field(const std::string& name) const override;
    std::vector<std::string> monitor_fields() const override;
    std::int64_t index_of(std::int64_t id) const override { return solver().index_of_id(id); }

    std::vector<run::Scalar> energy() const override;
    std::vector<std::string> counter_names() const override;
    std::vector<double> counters() const override;
    std::optional<double> equilibrium() const override;

    std::vector<run::GroupContact> contacts_between(const std::vector<int>& a, const std::vector<int>& b) const override;
    std::vector<run::Boundary> boundaries() const override;
    run::GroundLoad ground_load() const override;
    std::vector<run::LineSeries> line_series() const override;
    std::vector<run::Table> tables() const override;
    std::vector<run::Scalar> stage_figures() const override;
    void describe(run::Json& summary) const override;

    void begin_stage(const scenario::StageSpec& stage) override;
    void resume_stages(const scenario::Scenario& sc, int current) override;

    void save(std::ostream& out) const override;
    void load(std::istream& in) override;

    const Solver& solver() const { return m_built.solver; }
    Solver& solver() { return m_built.solver; }
    const scenario::BuiltSimulation& built() const { return m_built; }

private:
    const scenario::Scenario& m_sc;
    Real m_unscaled_dt = 0;  // a density-scaled stage's dt before its scaling
    scenario::BuiltSimulation m_built;
    // The unbalanced force ratio costs a pass over the contacts: computed once a step, however
    // many observers ask (history, stop rules, stages).
    mutable std::optional<std::pair<std::int64_t, double>> m_ratio;

    // With clumps: what the particle view adds (members' clump ids and mass shares) and the
    // bodies view, built when asked after the state changed (a step, a stage, a load).
    struct ClumpViews {
        std::int64_t steps = -1;
        std::uint64_t generation = 0;
        std::vector<std::int64_t> clump;    // per particle: its clump's id, or -1
        std::vector<Real> mass;             // per particle: a member's share of its clump's mass
        std::vector<std::int64_t> body_of;  // per particle: its body's index in the bodies view
        std::vector<Vec3> position, velocity, initial_position, spin, force;  // per body
        std::vector<Real> body_mass, radius;
        std::vector<std::int64_t> id;
        std::vector<std::int32_t> group;
        std::vector<std::uint8_t> fixed;
    };
    mutable ClumpViews m_views;
    std::uint64_t m_generation = 0;  // raised where the state changes other than by a step
    const ClumpViews& clump_views() const;
};

}  // namespace talus::dem
