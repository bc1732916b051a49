#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <numeric>
#include <spdlog/spdlog.h>

#include "talus/build_info.hpp"
#include "talus/core/error.hpp"
#include "talus/core/files.hpp"
#include "talus/core/interrupt.hpp"
#include "talus/core/progress.hpp"
#include "talus/dem/engine.hpp"
#include "talus/sph/engine.hpp"
#include "talus/io/entrainment.hpp"
#include "talus/io/frames.hpp"
#include "talus/io/results.hpp"
#include "talus/io/run_directory.hpp"
#include "talus/io/series.hpp"
#include "talus/run/checkpoint.hpp"
#include "talus/run/run.hpp"
#include "talus/run/scene.hpp"
#include "talus/scenario/build.hpp"
#include "talus/scenario/default_scenario.hpp"
#include "talus/scenario/scenario.hpp"

namespace talus::run {

namespace fs = std::filesystem;

namespace {

class Runner {
public:
    Runner(const scenario::Scenario& sc, const RunOptions& opt, io::RunDirectory dir, std::unique_ptr<Engine> engine, std::optional<Checkpoint> from)
            : m_sc(sc),
              m_opt(opt),
              m_held(std::move(dir)),
              m_dir(m_held.path()),
              m_engine(std::move(engine)),
              m_scene(m_engine->scene()),
              m_from(std::move(from)) {}

    RunResult run();

private:
    void write_frame();
    void write_history();  // history.csv and kinematics.csv
    void write_checkpoint();
    void write_summary(const std::string& stopped_by, double wall);
    void write_stages_csv() const;
    void begin_stage(int k);
    void finish_stage(std::int32_t ended_by);

    const scenario::Scenario& m_sc;
    RunOptions m_opt;
    io::RunDirectory m_held;  // the lock on the output directory, for the whole run
    fs::path m_dir;
    std::unique_ptr<Engine> m_engine;
    const Scene& m_scene;
    std::optional<Checkpoint> m_from;  // the checkpoint a resumed run continues; released once loaded
    Schedule m_sched;
    StageProgress m_stages;
    io::HistoryWriter m_history;
    io::MonitorWriter m_monitors;
    io::ForceWriter m_forces;
    io::KinematicsWriter m_kinematics;
    io::EntrainmentWriter m_entrainment;
    std::string m_last_checkpoint;  // the newest whole checkpoint's file name, for messages
    double m_resumed_from = -1;
    std::optional<Json> m_deposit;  // deposit figures, once the maps are written
};

void Runner::write_frame() {
    if (!m_sc.output.frames) return;
    io::write_frame(m_dir, *m_engine, m_sc.output.fields, m_sched.frame, m_sched.pvd);
    ++m_sched.frame;
}

void Runner::write_history() {
    m_history.write(*m_engine, m_stages.current);
    m_kinematics.write(*m_engine);
    m_entrainment.write(*m_engine);
}

void Runner::write_checkpoint() { m_last_checkpoint = run::write_checkpoint(m_dir, m_sc, *m_engine, m_sched, m_stages, m_sc.checkpoint.keep); }

void Runner::begin_stage(int k) {
    const scenario::StageSpec& st = m_sc.stages[static_cast<std::size_t>(k)];
    m_stages.current = k;
    m_stages.start = m_engine->time();
    m_stages.start_steps = m_engine->steps();
    m_engine->begin_stage(st);
    spdlog::info("stage {} \"{}\" begins at t = {:.6g} s (at most {:.6g} s{})", k + 1, st.name, m_engine->time(), st.duration,
                 st.ratio_below ? fmt::format(", until the unbalanced ratio is below {:.3g}", *st.ratio_below) : "");
}

void Runner::finish_stage(std::int32_t ended_by) {
    const ParticleView p = m_engine->bodies();
    StageReport r;
    r.start = m_stages.start;
    r.end = m_engine->time();
    r.steps = m_engine->steps() - m_stages.start_steps;
    r.ended_by = ended_by;
    r.unbalanced_ratio = m_engine->equilibrium().value_or(0);
    double free = 0;
    for (std::size_t i = 0; i < p.count; ++i) {
        if (p.translation_fixed(i)) continue;
        const double d = norm(p.position[i] - p.initial_position[i]), v = norm(p.velocity[i]);
        r.mean_displacement += d;
        r.max_displacement = std::max(r.max_displacement, d);
        r.mean_speed += v;
        r.max_speed = std::max(r.max_speed, v);
        ++free;
    }
    if (free > 0) {
        r.mean_displacement /= free;
        r.mean_speed /= free;
    }
    r.figures = m_engine->stage_figures();
    m_stages.done.push_back(r);
    write_history();
    write_stages_csv();
    std::string figures;
    for (const Scalar& f : r.figures) figures += fmt::format(", {} {:.4g}", f.name, f.value);
    const scenario::StageSpec& st = m_sc.stages[static_cast<std::size_t>(m_stages.current)];
    spdlog::info("stage {} \"{}\" ended by {} at t = {:.6g} s: unbalanced ratio {:.3g}, displacement mean {:.4g} m, max {:.4g} m{}",
                 m_stages.current + 1, st.name, stage_end_name(ended_by), r.end, r.unbalanced_ratio, r.mean_displacement, r.max_displacement,
                 figures);
}

void Runner::write_stages_csv() const {
    fmt::memory_buffer out;
    fmt::format_to(std::back_inserter(out),
                   "stage,name,start_s,end_s,steps,ended_by,unbalanced_ratio,mean_displacement_m,max_displacement_m,mean_speed,max_speed");
    if (!m_stages.done.empty())
        for (const Scalar& f : m_stages.done.front().figures) fmt::format_to(std::back_inserter(out), ",{}", f.name);
    out.push_back('\n');
    for (std::size_t k = 0; k < m_stages.done.size(); ++k) {
        const StageReport& r = m_stages.done[k];
        fmt::format_to(std::back_inserter(out), "{},\"{}\",{:.10g},{:.10g},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}", k + 1, m_sc.stages[k].name,
                       r.start, r.end, r.steps, stage_end_name(r.ended_by), r.unbalanced_ratio, r.mean_displacement, r.max_displacement, r.mean_speed,
                       r.max_speed);
        for (const Scalar& f : r.figures) {
            // Counts as integers, percentages to four places.
            if (f.name.size() > 8 && f.name.compare(f.name.size() - 8, 8, "_percent") == 0)
                fmt::format_to(std::back_inserter(out), ",{:.4f}", f.value);
            else
                fmt::format_to(std::back_inserter(out), ",{}", static_cast<long long>(f.value));
        }
        out.push_back('\n');
    }
    write_file_atomically(m_dir / "stages.csv", fmt::to_string(out));
}

void Runner::write_summary(const std::string& stopped_by, double wall) {
    const Engine& e = *m_engine;
    const ParticleView p = e.particles();
    Json j;
    j["talus_version"] = TALUS_VERSION;
    j["scenario"] = m_sc.file.string();
    j["method"] = m_sc.simulation.method;
    j["dimension"] = m_sc.simulation.dimension;
    j["particles"] = p.count;
    j["steps"] = e.steps();
    j["dt"] = e.dt();
    j["dt_auto"] = m_scene.dt_auto;
    j["dt_critical"] = m_scene.critical_dt;
    j["simulated_time"] = e.time();
    j["wall_seconds"] = wall;
    j["threads"] = e.threads();
    const double steps_run = static_cast<double>(e.steps()) - (m_resumed_from >= 0 ? m_resumed_from / e.dt() : 0);
    j["particle_steps_per_second"] = wall > 0 ? steps_run * static_cast<double>(p.count) / wall : 0.0;
    j["stopped_by"] = stopped_by;
    j["state_checksum"] = state_checksum(p);
    if (m_resumed_from >= 0) j["resumed_from_time"] = m_resumed_from;
    Json energy;
    double total = 0;
    for (const Scalar& s : e.energy()) {  // as history.csv's columns, without "_energy": kinetic, potential, ...
        const std::string suffix = "_energy";
        const bool strip = s.name.size() > suffix.size() && s.name.compare(s.name.size() - suffix.size(), suffix.size(), suffix) == 0;
        energy[strip ? s.name.substr(0, s.name.size() - suffix.size()) : s.name] = s.value;
        total += s.value;
    }
    energy["total"] = total;
    j["energy_J"] = energy;
    Json bodies = Json::array();
    for (const auto& b : m_scene.bodies) {
        Json bj{{"name", b.name},
                {"fill", b.fill},
                {"particles", b.particles},
                {"region_volume_m3", b.region_volume},
                {"particle_volume_m3", b.particle_volume},
                {"porosity", b.porosity},
                {"volume_from_particles_m3", b.volume_from_particles},
                {"volume_difference", (b.volume_from_particles - b.region_volume) / b.region_volume},
                {"max_overlap_ratio", b.max_overlap}};
        if (b.porosity_target) bj["porosity_target"] = *b.porosity_target;
        if (b.blocks > 0) {
            // Each block's mass is its share of the region's (by its spheres' volume): what the
            // spheres leave out of the region is lost to the contacts' shape, not to the mass.
            const double lost = b.region_volume - b.particle_volume;
            bj["blocks"] = {{"count", b.blocks},
                            {"spheres_min", b.block_spheres_min},
                            {"spheres_mean", static_cast<double>(b.particles) / static_cast<double>(b.blocks)},
                            {"spheres_max", b.block_spheres_max},
                            {"volume_lost_m3", lost},
                            {"volume_lost_percent", 100 * lost / b.region_volume}};
        }
        if (b.fill != "lattice" || b.removed > 0) bj["removed"] = b.removed;  // SPH lattices drop sites at boundaries
        if (b.fill == "deposit") {
            bj["settle_time_s"] = b.settle_time;
            bj["settled"] = b.settled;
        }
        bodies.push_back(bj);
    }
    j["bodies"] = bodies;
    e.describe(j);
    if (m_deposit) j["deposit"] = *m_deposit;
    if (auto en = m_entrainment.summary(m_dir)) j["entrainment"] = *en;
    if (!m_sc.stages.empty()) {
        Json stages = Json::array();
        for (std::size_t k = 0; k < m_stages.done.size(); ++k) {
            const StageReport& r = m_stages.done[k];
            Json sj{{"name", m_sc.stages[k].name},
                    {"start_s", r.start},
                    {"end_s", r.end},
                    {"steps", r.steps},
                    {"ended_by", stage_end_name(r.ended_by)},
                    {"equilibrium", r.ended_by == stage_equilibrium},
                    {"unbalanced_ratio", r.unbalanced_ratio},
                    {"mean_displacement_m", r.mean_displacement},
                    {"max_displacement_m", r.max_displacement},
                    {"mean_speed", r.mean_speed},
                    {"max_speed", r.max_speed}};
            for (const Scalar& f : r.figures) sj[f.name] = f.value;
            stages.push_back(sj);
        }
        j["stages"] = stages;
    }
    Json walls = Json::array();
    for (const Boundary& b : e.boundaries())
        walls.push_back(Json{{"name", b.name}, {"force_N", {b.force.x, b.force.y, b.force.z}}, {"active", b.active}});
    j["walls"] = walls;
    write_file_atomically(m_dir / "summary.json", j.dump(2) + "\n");
}

RunResult Runner::run() {
    Engine& e = *m_engine;
    const double duration = m_sc.simulation.duration;
    const bool resuming = m_from.has_value();
    if (resuming) {
        e.initialize();  // walls, grids, sizes; the state is then replaced by the checkpoint's
        load_checkpoint(*m_from, m_sc, e, m_sched, m_stages);
        m_resumed_from = e.time();
        m_last_checkpoint = m_from->file.filename().string();
        m_from.reset();  // its bytes are not needed again
    } else {
        write_file_atomically(m_dir / "scenario.toml", m_sc.source_text);
        e.initialize();  // resolves the default skin, written below
        write_file_atomically(m_dir / "scenario.resolved.toml", e.resolved_scenario());
    }
    spdlog::info("{} particles, {} walls, dt = {:.4g} s ({}; critical {:.4g} s), {} thread{}", e.particles().count, e.boundaries().size(), e.dt(),
                 m_scene.dt_rule, m_scene.critical_dt, e.threads(),
                 e.threads() > 1 ? "s" : "");
    if (!resuming) io::write_boundaries(m_dir, e);
    const bool staged = !m_sc.stages.empty();
    m_history.open(m_dir, e, staged, resuming);
    m_monitors.open(m_dir, m_sc.monitors, m_scene, e, resuming);
    m_forces.open(m_dir, m_sc.output, m_scene, e, resuming);
    m_kinematics.open(m_dir, m_scene, e, resuming);
    m_entrainment.open(m_dir, m_sc, m_scene, e, resuming);
    if (m_sched.monitor_next.size() != m_sc.monitors.size()) m_sched.monitor_next.assign(m_sc.monitors.size(), 0);
    const OutputIntervals& every = m_scene.intervals;
    if (staged && !resuming) begin_stage(0);
    if (!resuming) {
        write_history();
        m_monitors.write(e, true, m_sched.monitor_next);
        m_forces.write(e, m_sched.forces_last);
        write_frame();
        m_sched.next_frame = every.frame;
        m_sched.next_history = every.history;
        m_sched.next_forces = every.forces;
        m_sched.next_checkpoint = every.checkpoint;
    }

    const InterruptHandlers handlers;  // Ctrl-C and SIGTERM stop the loop with a checkpoint
    Progress progress(duration, m_opt.progress && Progress::stderr_is_terminal());
    const auto start = std::chrono::steady_clock::now();
    const double eps = 0.5 * e.dt();  // as the loop starts (a stage may lower dt later)
    std::string stopped_by;
    bool interrupted = false;
    double wall = 0;
    try {
        constexpr long long equilibrium_check_every = 50;  // steps between equilibrium checks in a stage
        while (stopped_by.empty()) {
            if (staged) {
                const scenario::StageSpec& st = m_sc.stages[static_cast<std::size_t>(m_stages.current)];
                bool ended = false;
                if (e.time() + eps >= m_stages.start + st.duration) {
                    finish_stage(stage_duration);
                    ended = true;
                } else if (st.ratio_below && (e.steps() - m_stages.start_steps) % equilibrium_check_every == 0 &&
                           e.time() + eps >= m_stages.start + st.min_time && e.steps() > m_stages.start_steps &&
                           e.equilibrium().value_or(0) < *st.ratio_below) {
                    finish_stage(stage_equilibrium);
                    ended = true;
                }
                if (ended) {
                    if (m_stages.current + 1 == static_cast<int>(m_sc.stages.size())) {
                        stopped_by = "stages";
                        break;
                    }
                    begin_stage(m_stages.current + 1);
                }
            } else if (e.time() + eps >= duration) {
                stopped_by = "duration";
                break;
            }
            e.step();
            const double t = e.time();
            if (t + eps >= m_sched.next_history) {
                write_history();
                m_sched.next_history = io::next_after(m_sched.next_history, every.history, t + eps);
                // Stop rules are checked at history intervals.
                const ParticleView p = e.bodies();
                double vmax = 0;
                for (std::size_t i = 0; i < p.count; ++i) vmax = std::max(vmax, norm2(p.velocity[i]));
                vmax = std::sqrt(vmax);
                if (!std::isfinite(vmax)) throw SimulationError(fmt::format("velocities became NaN at t = {:.6g} s; reduce dt or dt_safety", t));
                for (const auto& rule : m_sc.stops) {
                    if (rule.time && t + eps >= *rule.time) stopped_by = "time";
                    if (rule.max_speed_below && t + eps >= rule.after && vmax < *rule.max_speed_below) stopped_by = "max_speed_below";
                    if (rule.ratio_below && t + eps >= rule.after && e.equilibrium().value_or(0) < *rule.ratio_below) stopped_by = "ratio_below";
                }
            }
            m_monitors.write(e, false, m_sched.monitor_next);
            if (t + eps >= m_sched.next_forces) {
                m_forces.write(e, m_sched.forces_last);
                m_sched.next_forces = io::next_after(m_sched.next_forces, every.forces, t + eps);
            }
            if (t + eps >= m_sched.next_frame) {
                write_frame();
                m_sched.next_frame = io::next_after(m_sched.next_frame, every.frame, t + eps);
            }
            if (every.checkpoint > 0 && t + eps >= m_sched.next_checkpoint) {
                m_sched.next_checkpoint = io::next_after(m_sched.next_checkpoint, every.checkpoint, t + eps);
                write_checkpoint();
            }
            if (m_opt.stop_at && t + eps >= *m_opt.stop_at && stopped_by.empty()) stopped_by = "interrupted";
            if (interrupt_requested()) {
                stopped_by = "interrupted";
                interrupted = true;
            }
            progress.update(t, e.steps(), static_cast<double>(e.particle_count()));
        }
        progress.finish();
        clear_interrupt();
        wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (staged && stopped_by != "interrupted" && stopped_by != "stages") finish_stage(stage_stop_rule);
        if (stopped_by == "interrupted") {
            write_checkpoint();
            spdlog::info("stopped at t = {:.6g} s; continue with: talus run --resume {}", e.time(), m_dir.string());
        } else {
            if (m_sched.pvd.empty() || m_sched.pvd.back().time < e.time() - eps) write_frame();
            write_history();
            m_forces.write(e, m_sched.forces_last);
        }
        io::write_final_particles(m_dir, e, m_scene);
        io::write_tables(m_dir, e);
        if (stopped_by != "interrupted") m_deposit = io::write_deposit_maps(m_dir, e, m_scene, m_sc);
        write_summary(stopped_by, wall);
    } catch (const SimulationError&) {
        // Keep what was written (frames, history, the last checkpoint) and say why it ended.
        progress.finish();
        try {
            write_summary("failed", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        } catch (const OutputError&) {  // the blow-up is the error to report
        }
        throw;
    } catch (const OutputError& err) {
        // A file could not be written: stop at once, say which, and where the run can go on from.
        progress.finish();
        try {
            write_summary("write_failed", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        } catch (const OutputError&) {  // the disk that refused the file refuses the summary too: the first error is the one to report
        }
        throw OutputError(err.file(), fmt::format("{}; the run stopped at t = {:.6g} s. {}", err.reason(), e.time(),
                                                  m_last_checkpoint.empty()
                                                      ? std::string("It has no checkpoint to continue from.")
                                                      : fmt::format("Its last whole checkpoint is checkpoints/{}: make room, then continue with "
                                                                    "talus run --resume {}",
                                                                    m_last_checkpoint, m_dir.string())));
    }
    const auto n = static_cast<double>(e.particles().count);
    spdlog::info("{} steps, t = {:.6g} s, stopped by {}, {:.2f} s wall, {:.3g} particle-steps/s", e.steps(), e.time(), stopped_by, wall,
                 wall > 0 ? static_cast<double>(e.steps()) * n / wall : 0.0);
    RunResult res;
    res.dir = m_dir;
    res.stopped_by = stopped_by;
    res.simulated_time = e.time();
    res.steps = e.steps();
    res.state_checksum = state_checksum(e.particles());
    res.interrupted = interrupted;
    return res;
}

fs::path output_dir_for(const scenario::Scenario& sc, const RunOptions& opt) {
    if (opt.output_dir) return *opt.output_dir;
    const fs::path d(sc.output.dir);
    if (d.is_absolute() || sc.file.string().find("<embedded>") != std::string::npos) return d;
    return sc.file.parent_path() / d;
}

}  // namespace

std::unique_ptr<Engine> build_engine(const scenario::Scenario& sc, int threads, Device device) {
    if (sc.simulation.method == "sph") return std::make_unique<sph::Engine>(sc, threads, device == Device::cuda);
    if (device == Device::cuda)
        throw InputError(Diagnostic{"", 0, 0, "--device", "cuda: the DEM step runs on the CPU only (its device step is issue 21's); expected --device cpu"});
    return std::make_unique<dem::Engine>(sc, scenario::build_simulation(sc, threads));
}

RunResult run_scenario(const scenario::Scenario& sc, const RunOptions& opt) {
    const fs::path dir = output_dir_for(sc, opt);
    const bool overwrite = sc.output.overwrite || opt.overwrite;
    const Diagnostic where = opt.output_dir ? Diagnostic{"", 0, 0, "--out", ""} : sc.locate("output.dir", "");
    const auto inputs = sc.input_files();
    // Refused before the build (which can take minutes), and nothing is written or removed until
    // the build and every check on the built model have passed.
    io::RunDirectory::check_new_run(dir, overwrite, inputs, where);
    auto engine = build_engine(sc, scenario::resolve_threads(opt.threads, sc.simulation.threads), opt.device);
    throw_if_interrupted();
    Runner runner(sc, opt, io::RunDirectory::create(dir, overwrite, inputs, where), std::move(engine), std::nullopt);
    return runner.run();
}

RunResult resume_run(const fs::path& dir, const RunOptions& opt) {
    io::RunDirectory held = io::RunDirectory::resume(dir);  // before reading: a run still writing checkpoints there is refused
    Checkpoint from = read_latest_checkpoint(dir);
    const std::string& file = from.scenario_file;
    const scenario::Scenario sc = file.find("<embedded>") != std::string::npos
                                      ? scenario::parse_scenario_text(scenario::embedded_scenario_text(), "<embedded>", fs::current_path())
                                      : scenario::parse_scenario_file(file);
    // The checkpoint's thread count unless told otherwise; both checked before the build, which
    // for a large random fill takes minutes.
    const int threads = opt.threads > 0 ? opt.threads : from.threads;
    check_resumable(from, sc, threads);
    auto engine = build_engine(sc, threads, opt.device);
    throw_if_interrupted();
    Runner runner(sc, opt, std::move(held), std::move(engine), std::move(from));
    return runner.run();
}

}  // namespace talus::run
