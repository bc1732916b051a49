#include "talus/io/run.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <numeric>
#include <sstream>

#include "talus/core/error.hpp"
#include "talus/core/files.hpp"
#include "talus/core/interrupt.hpp"
#include "talus/core/log.hpp"
#include "talus/core/progress.hpp"
#include "talus/io/run_directory.hpp"
#include "talus/io/json.hpp"
#include "talus/io/vtk.hpp"
#include "talus/scenario/build.hpp"
#include "talus/scenario/default_scenario.hpp"
#include "talus/scenario/resolved.hpp"
#include "talus/terrain/deposit.hpp"
#include "talus/terrain/raster.hpp"

namespace talus::io {

namespace fs = std::filesystem;

namespace {

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = 1469598103934665603ULL) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
    return h;
}

std::string csv_row(const std::vector<double>& values) {
    fmt::memory_buffer out;
    for (std::size_t i = 0; i < values.size(); ++i) fmt::format_to(std::back_inserter(out), "{}{:.10g}", i ? "," : "", values[i]);
    out.push_back('\n');
    return fmt::to_string(out);
}

/// Keeps the header and the rows up to time t (first column), for a resumed run.
void truncate_csv(const fs::path& file, double t) {
    std::ifstream in(file);
    if (!in) return;
    std::string line, out;
    bool header = true;
    while (std::getline(in, line)) {
        if (header) { out += line + "\n"; header = false; continue; }
        if (std::strtod(line.c_str(), nullptr) <= t * (1 + 1e-12) + 1e-15) out += line + "\n";
    }
    in.close();
    write_file_atomically(file, out);
}

/// The next time a series is due after t (at least one step on): every > 0, and not below the
/// step (Runner::run raises shorter intervals), so the loop that advanced `next` by `every`
/// until it passed t cannot run forever on an interval lost in t's rounding.
double next_after(double next, double every, double t) {
    if (next > t) return next;
    return next + every * std::floor((t - next) / every + 1);
}

struct Monitor {
    scenario::MonitorSpec spec;
    std::int64_t id = -1;   // particle target
    int group = -1;         // group target (means)
    double every = 0;       // [s], at least the time step
    AppendFile out;
};

struct Schedule {
    double next_frame = 0, next_history = 0, next_checkpoint = 0;
    long long frame = 0;
    std::vector<PvdEntry> pvd;
    std::vector<double> monitor_next;
};

/// What a finished [[stage]] left: the figures of seed 000's anchor-reduction stages.
struct StageReport {
    double start = 0, end = 0;
    long long steps = 0;
    int ended_by = 0;  // StageEnd
    double unbalanced_ratio = 0, mean_displacement = 0, max_displacement = 0, mean_speed = 0, max_speed = 0;
    long long bonds = 0, bonds_broken = 0, anchors = 0, anchors_broken = 0;  // broken: since the run started
};
enum StageEnd : int { stage_equilibrium = 0, stage_duration = 1, stage_stop_rule = 2 };
const char* stage_end_name(int e) { return e == stage_equilibrium ? "equilibrium" : e == stage_duration ? "duration" : "stop_rule"; }

/// Where a staged run is: the stage in progress, and the reports of those finished.
struct StageProgress {
    int current = -1;  // -1: not begun (or no stages)
    double start = 0;
    long long start_steps = 0;
    std::vector<StageReport> done;
};

std::uint64_t scenario_hash(const scenario::Scenario& sc) { return fnv1a(sc.source_text.data(), sc.source_text.size()); }

/// Every file the scenario reads (with a dataset's sidecar files: a shapefile's .dbf, a grid's
/// .prj) and a digest of its content: a resume refuses inputs that changed.
std::vector<std::pair<std::string, std::uint64_t>> input_digests(const scenario::Scenario& sc) {
    std::vector<std::pair<std::string, std::uint64_t>> out;
    for (const auto& input : sc.input_files()) {
        if (input == sc.file) continue;  // the scenario text has its own hash
        const bool gdal = input.extension() != ".stl" && input.extension() != ".STL";
        for (const auto& f : gdal ? terrain::dataset_files(input) : std::vector<fs::path>{input}) {
            std::error_code ec;
            const std::string bytes = fs::exists(f, ec) ? read_file(f) : std::string();
            out.emplace_back(f.string(), fnv1a(bytes.data(), bytes.size()));
        }
    }
    return out;
}

// Checkpoints: a header (what the run needs to match to continue), the schedule and stages, the
// solver's state, and a checksum of all of it, so that a file cut short by a full disk or a
// crash, or damaged later, is refused by name instead of read as garbage.
constexpr std::uint64_t checkpoint_magic = 0x74616c7573434b32ULL;  // "talusCK2"
constexpr std::uint64_t checkpoint_magic_v1 = 0x74616c7573434b31ULL;

struct Checkpoint {
    fs::path file;
    std::uint64_t scenario_hash = 0;
    std::string scenario_file;
    int threads = 0;
    double dt = 0;
    std::vector<std::pair<std::string, std::uint64_t>> inputs;  // input_digests() when it was written
    std::string bytes;     // the whole file
    std::size_t body = 0;  // where the schedule begins
};

[[noreturn]] void corrupt(const fs::path& file, const std::string& why) {
    throw InputError(Diagnostic{file.string(), 0, 0, "", fmt::format("{}; expected a whole checkpoint: point checkpoints/latest at an older "
                                                                     "one that is whole, or rerun from the start", why)});
}

/// Bounds-checked reads from a checkpoint's bytes.
class CheckpointReader {
public:
    CheckpointReader(const Checkpoint& c, std::size_t at) : m_c(c), m_at(at) {}
    template <class T>
    void pod(T& x) {
        need(sizeof x);
        std::memcpy(&x, m_c.bytes.data() + m_at, sizeof x);
        m_at += sizeof x;
    }
    std::string str() {
        std::uint64_t n = 0;
        pod(n);
        need(n);
        std::string t = m_c.bytes.substr(m_at, n);
        m_at += n;
        return t;
    }
    std::size_t at() const { return m_at; }

private:
    void need(std::uint64_t n) const {
        if (n > m_c.bytes.size() - 8 - m_at) corrupt(m_c.file, "the checkpoint ends before its content does");
    }
    const Checkpoint& m_c;
    std::size_t m_at;
};

/// Reads the latest checkpoint of a run directory whole and checks it; its header is read.
Checkpoint read_latest_checkpoint(const fs::path& dir) {
    std::ifstream latest(dir / "checkpoints" / "latest");
    std::string name;
    if (!latest || !(latest >> name)) throw InputError(Diagnostic{dir.string(), 0, 0, "", "no checkpoint to resume from (checkpoints/latest is missing)"});
    Checkpoint c;
    c.file = dir / "checkpoints" / name;
    if (!fs::exists(c.file)) corrupt(c.file, "checkpoints/latest names this file, and it does not exist");
    try {
        c.bytes = read_file(c.file);
    } catch (const InputError&) {
        corrupt(c.file, "cannot read the checkpoint");
    }
    std::uint64_t magic = 0, checksum = 0;
    if (c.bytes.size() >= 8) std::memcpy(&magic, c.bytes.data(), 8);
    if (magic == checkpoint_magic_v1) corrupt(c.file, "the checkpoint was written by an older talus (checkpoint format 1; this one reads format 2)");
    if (magic != checkpoint_magic) corrupt(c.file, c.bytes.empty() ? "the checkpoint is empty" : "not a talus checkpoint");
    if (c.bytes.size() < 16) corrupt(c.file, "the checkpoint is truncated");
    std::memcpy(&checksum, c.bytes.data() + c.bytes.size() - 8, 8);
    if (checksum != fnv1a(c.bytes.data(), c.bytes.size() - 8)) corrupt(c.file, "the checkpoint is truncated or corrupt (its checksum does not match its content)");
    CheckpointReader in(c, 8);
    in.pod(c.scenario_hash);
    c.scenario_file = in.str();
    in.pod(c.threads);
    in.pod(c.dt);
    std::uint64_t n = 0;
    in.pod(n);
    for (std::uint64_t k = 0; k < n; ++k) {
        std::string f = in.str();
        std::uint64_t digest = 0;
        in.pod(digest);
        c.inputs.emplace_back(std::move(f), digest);
    }
    c.body = in.at();
    return c;
}

/// Refuses a checkpoint that this scenario, its inputs and thread count cannot continue bit for bit.
void check_resumable(const Checkpoint& c, const scenario::Scenario& sc, int threads) {
    if (c.scenario_hash != scenario_hash(sc))
        throw InputError(Diagnostic{sc.display_name, 0, 0, "", "the scenario changed since the checkpoint was written; resume needs the same scenario "
                                                               "(start a new run for the changed one)"});
    const auto now = input_digests(sc);
    for (const auto& [file, digest] : c.inputs) {
        const auto it = std::find_if(now.begin(), now.end(), [&](const auto& e) { return e.first == file; });
        if (it == now.end() || it->second != digest)
            throw InputError(Diagnostic{file, 0, 0, "", "changed since the checkpoint was written (its content differs, or it is gone); resume needs the "
                                                        "inputs the run started with: restore it, or start a new run"});
    }
    if (now.size() != c.inputs.size())
        throw InputError(Diagnostic{sc.display_name, 0, 0, "", "reads other input files than when the checkpoint was written; resume needs the same inputs"});
    if (c.threads != threads)
        throw InputError(Diagnostic{c.file.string(), 0, 0, "threads",
                                    fmt::format("the checkpoint was written with {} threads; resume with --threads {} (results depend on the thread count)",
                                                c.threads, c.threads)});
}

class Runner {
public:
    Runner(const scenario::Scenario& sc, const RunOptions& opt, RunDirectory dir, scenario::BuiltSimulation sim, std::optional<Checkpoint> from)
        : m_sc(sc), m_opt(opt), m_held(std::move(dir)), m_dir(m_held.path()), m_resuming(from.has_value()), m_from(std::move(from)), m_sim(std::move(sim)) {}

    RunResult run();

private:
    void open_outputs();
    void write_history();
    void write_monitors(bool force);
    void write_frame();
    void write_checkpoint();
    void write_summary(const std::string& stopped_by, double wall);
    void write_final_particles();
    void write_bond_breaks();
    void write_deposit_maps();
    void begin_stage(int k);
    void finish_stage(int ended_by);
    void write_stages_csv();
    void load_checkpoint();
    std::vector<std::string> monitor_columns(const Monitor& m) const;

    const scenario::Scenario& m_sc;
    RunOptions m_opt;
    RunDirectory m_held;  // the lock on the output directory, for the whole run
    fs::path m_dir;
    bool m_resuming;
    std::optional<Checkpoint> m_from;  // the checkpoint a resumed run continues
    scenario::BuiltSimulation m_sim;
    std::vector<Monitor> m_monitors;
    Schedule m_sched;
    AppendFile m_history;
    std::string m_last_checkpoint;  // the newest whole checkpoint's file name, for messages
    double m_frame_every = 0, m_history_every = 0;
    double m_resumed_from = -1;
    double m_last_history_time = -1;  // a row per time: the final row is not repeated
    std::optional<JsonObject> m_deposit;  // deposit figures, once the maps are written
    double m_last_ratio = 0;              // unbalanced force ratio of the last history row (stop rules read it)
    StageProgress m_stages;
};

std::vector<std::string> Runner::monitor_columns(const Monitor& m) const {
    std::vector<std::string> c{"time", "x", "y", "z", "vx", "vy", "vz", "speed", "dx", "dy", "dz", "wx", "wy", "wz", "fx", "fy", "fz"};
    if (m.group >= 0) c.insert(c.end(), {"max_speed", "max_displacement"});
    if (!m_sc.friction_laws.empty()) c.insert(c.end(), {"normal_stress", "friction"});
    return c;
}

void Runner::open_outputs() {
    if (m_resuming) truncate_csv(m_dir / "history.csv", m_sim.solver.time());
    m_history.open(m_dir / "history.csv", !m_resuming);
    if (!m_resuming)
        m_history.append(fmt::format("time,kinetic_energy,potential_energy,elastic_energy,friction_dissipated,damping_dissipated,mean_speed,max_speed,"
                                     "total_energy,contacts,unbalanced_ratio{}{}{}\n",
                                     m_sc.bonds.empty() ? "" : ",bonds_intact,bonds_broken_tension,bonds_broken_shear",
                                     m_sc.anchors.empty() ? "" : ",anchors_intact,anchors_broken", m_sc.stages.empty() ? "" : ",stage"));
    const dem::Solver& s = m_sim.solver;
    for (std::size_t k = 0; k < m_sc.monitors.size(); ++k) {
        Monitor m;
        m.spec = m_sc.monitors[k];
        m.id = m_sim.monitors[k].id;  // resolved and checked by the build
        m.group = m_sim.monitors[k].group;
        m.every = m_sim.monitors[k].every;
        const fs::path file = m_dir / fmt::format("monitor_{}.csv", m.spec.name);
        if (m_resuming) truncate_csv(file, s.time());
        m.out.open(file, !m_resuming);
        if (!m_resuming) m.out.append(fmt::format("{}\n", fmt::join(monitor_columns(m), ",")));
        m_monitors.push_back(std::move(m));
    }
    if (m_sched.monitor_next.size() != m_monitors.size()) m_sched.monitor_next.assign(m_monitors.size(), 0);
}

void Runner::write_history() {
    const dem::Solver& s = m_sim.solver;
    if (s.time() <= m_last_history_time) return;
    m_last_history_time = s.time();
    const dem::Energy e = s.energy();
    double sum_speed = 0, max_speed = 0;
    for (const auto& v : s.particles.velocity) {
        const double sp = norm(v);
        sum_speed += sp;
        max_speed = std::max(max_speed, sp);
    }
    const double n = std::max<double>(1, static_cast<double>(s.particles.size()));
    m_last_ratio = s.unbalanced_force_ratio();
    std::vector<double> row{s.time(), e.kinetic, e.potential, e.elastic, e.friction_dissipated, e.damping_dissipated, sum_speed / n,
                            max_speed, e.total(), static_cast<double>(s.contact_count()), m_last_ratio};
    if (!m_sc.bonds.empty()) {
        const auto broken = s.bonds_broken_tension() + s.bonds_broken_shear();
        row.insert(row.end(), {static_cast<double>(static_cast<std::int64_t>(s.bonds.size()) - broken), static_cast<double>(s.bonds_broken_tension()),
                               static_cast<double>(s.bonds_broken_shear())});
    }
    if (!m_sc.anchors.empty())
        row.insert(row.end(), {static_cast<double>(static_cast<std::int64_t>(s.anchors.size()) - s.anchors_broken()), static_cast<double>(s.anchors_broken())});
    if (!m_sc.stages.empty()) row.push_back(std::max(0, m_stages.current));
    m_history.append(csv_row(row));
}

void Runner::write_monitors(bool force) {
    const dem::Solver& s = m_sim.solver;
    const dem::Particles& p = s.particles;
    const bool laws = !m_sc.friction_laws.empty();
    std::vector<Real> friction, stress;  // the fields, computed once for all monitors due now
    for (std::size_t k = 0; k < m_monitors.size(); ++k) {
        Monitor& m = m_monitors[k];
        if (!force && s.time() + 0.5 * s.settings.dt < m_sched.monitor_next[k]) continue;
        if (laws && friction.empty()) {
            friction = s.friction_field();
            stress = s.normal_stress_field();
        }
        double sigma = 0, mu = 0;
        m_sched.monitor_next[k] = next_after(m_sched.monitor_next[k] + m.every, m.every, s.time());
        Vec3 x, v, d, w, f;
        double max_speed = 0, max_displacement = 0;
        if (m.group < 0) {
            const auto i = static_cast<std::size_t>(s.index_of_id(m.id));
            x = p.position[i]; v = p.velocity[i]; d = p.position[i] - p.initial_position[i];
            w = p.angular_velocity[i]; f = p.force[i];
            if (laws) { sigma = stress[i]; mu = friction[i]; }
        } else {
            double count = 0;
            for (std::size_t i = 0; i < p.size(); ++i) {
                if (p.group[i] != m.group) continue;
                x += p.position[i]; v += p.velocity[i]; d += p.position[i] - p.initial_position[i];
                w += p.angular_velocity[i]; f += p.force[i];
                max_speed = std::max(max_speed, norm(p.velocity[i]));
                max_displacement = std::max(max_displacement, norm(p.position[i] - p.initial_position[i]));
                if (laws) { sigma += stress[i]; mu += friction[i]; }
                ++count;
            }
            if (count > 0) { x *= 1 / count; v *= 1 / count; d *= 1 / count; w *= 1 / count; f *= 1 / count; sigma /= count; mu /= count; }
        }
        std::vector<double> row{s.time(), x.x, x.y, x.z, v.x, v.y, v.z, norm(v), d.x, d.y, d.z, w.x, w.y, w.z, f.x, f.y, f.z};
        if (m.group >= 0) row.insert(row.end(), {max_speed, max_displacement});
        if (laws) row.insert(row.end(), {sigma, mu});
        m.out.append(csv_row(row));
    }
}

void Runner::write_frame() {
    if (!m_sc.output.frames) return;
    const std::string name = fmt::format("frame_{:05}.vtp", m_sched.frame);
    write_particles_vtp(m_dir / name, m_sim.solver, m_sc.output.fields);
    m_sched.pvd.push_back({m_sim.solver.time(), name});
    write_pvd(m_dir / "frames.pvd", m_sched.pvd);
    if (!m_sc.bonds.empty()) {  // a second series, same times: open bonds.pvd next to frames.pvd
        std::vector<PvdEntry> bonds;
        for (const auto& e : m_sched.pvd) bonds.push_back({e.time, "bonds_" + e.file.substr(6)});
        write_bonds_vtp(m_dir / bonds.back().file, m_sim.solver);
        write_pvd(m_dir / "bonds.pvd", bonds);
    }
    if (!m_sc.anchors.empty()) {
        std::vector<PvdEntry> anchors;
        for (const auto& e : m_sched.pvd) anchors.push_back({e.time, "anchors_" + e.file.substr(6)});
        write_anchors_vtp(m_dir / anchors.back().file, m_sim.solver);
        write_pvd(m_dir / "anchors.pvd", anchors);
    }
    ++m_sched.frame;
}

void Runner::write_checkpoint() {
    const fs::path cdir = m_dir / "checkpoints";
    std::error_code ec;
    fs::create_directories(cdir, ec);
    if (ec) throw OutputError(cdir.string(), ec.message());
    const dem::Solver& s = m_sim.solver;
    const std::string name = fmt::format("checkpoint_{:012}.bin", s.steps());
    std::ostringstream out(std::ios::binary);
    auto pod = [&](const auto& x) { out.write(reinterpret_cast<const char*>(&x), sizeof x); };
    auto str = [&](const std::string& t) { const std::uint64_t n = t.size(); pod(n); out.write(t.data(), static_cast<std::streamsize>(n)); };
    pod(checkpoint_magic);
    const std::uint64_t hash = scenario_hash(m_sc);
    pod(hash);
    str(m_sc.file.string());
    pod(s.settings.threads);
    pod(s.settings.dt);
    const auto inputs = input_digests(m_sc);
    const std::uint64_t ninputs = inputs.size();
    pod(ninputs);
    for (const auto& [file, digest] : inputs) { str(file); pod(digest); }
    pod(m_sched.next_frame); pod(m_sched.next_history); pod(m_sched.next_checkpoint); pod(m_sched.frame);
    const std::uint64_t npvd = m_sched.pvd.size();
    pod(npvd);
    for (const auto& e : m_sched.pvd) { pod(e.time); str(e.file); }
    const std::uint64_t nmon = m_sched.monitor_next.size();
    pod(nmon);
    for (double t : m_sched.monitor_next) pod(t);
    pod(m_stages.current); pod(m_stages.start); pod(m_stages.start_steps);
    const std::uint64_t nstages = m_stages.done.size();
    pod(nstages);
    for (const auto& r : m_stages.done) pod(r);
    s.save_state(out);
    std::string bytes = out.str();
    const std::uint64_t checksum = fnv1a(bytes.data(), bytes.size());
    bytes.append(reinterpret_cast<const char*>(&checksum), sizeof checksum);
    // The checkpoint whole first, then `latest` names it, then older ones go: a failure at any
    // point leaves `latest` naming a whole checkpoint.
    write_file_atomically(cdir / name, bytes, Durability::synced);
    write_file_atomically(cdir / "latest", name + "\n", Durability::synced);
    m_last_checkpoint = name;
    std::vector<fs::path> all;
    for (const auto& e : fs::directory_iterator(cdir))
        if (e.path().extension() == ".bin") all.push_back(e.path());
    std::sort(all.begin(), all.end());
    const auto keep = static_cast<std::size_t>(std::max(1, m_sc.checkpoint.keep));
    for (std::size_t i = 0; i + keep < all.size(); ++i) fs::remove(all[i], ec);
    spdlog::debug("checkpoint {} at t = {:.6g} s", name, s.time());
}

void Runner::load_checkpoint() {
    const Checkpoint& c = *m_from;
    CheckpointReader in(c, c.body);
    m_sim.solver.settings.dt = c.dt;  // scenario, inputs and threads: checked by resume_run, before the build
    in.pod(m_sched.next_frame); in.pod(m_sched.next_history); in.pod(m_sched.next_checkpoint); in.pod(m_sched.frame);
    std::uint64_t npvd = 0;
    in.pod(npvd);
    m_sched.pvd.clear();
    for (std::uint64_t k = 0; k < npvd; ++k) { PvdEntry e; in.pod(e.time); e.file = in.str(); m_sched.pvd.push_back(e); }
    std::uint64_t nmon = 0;
    in.pod(nmon);
    if (nmon != m_sc.monitors.size()) corrupt(c.file, "the checkpoint's monitors do not match the scenario's");
    m_sched.monitor_next.assign(nmon, 0);
    for (auto& t : m_sched.monitor_next) in.pod(t);
    in.pod(m_stages.current); in.pod(m_stages.start); in.pod(m_stages.start_steps);
    std::uint64_t nstages = 0;
    in.pod(nstages);
    if (nstages > m_sc.stages.size() || m_stages.current >= static_cast<int>(m_sc.stages.size()))
        corrupt(c.file, "the checkpoint's stages do not match the scenario's");
    m_stages.done.assign(nstages, StageReport{});
    for (auto& r : m_stages.done) in.pod(r);
    // The solver's state straight from the checkpoint's bytes (no second copy of a large state).
    struct View : std::streambuf {
        View(const char* begin, const char* end) { setg(const_cast<char*>(begin), const_cast<char*>(begin), const_cast<char*>(end)); }
    } view(c.bytes.data() + in.at(), c.bytes.data() + c.bytes.size() - 8);
    std::istream state(&view);
    try {
        m_sim.solver.load_state(state);
    } catch (const std::exception& e) {  // the solver's own checks: a state that does not fit this scenario
        corrupt(c.file, e.what());
    }
    for (int k = 0; k <= m_stages.current && k < static_cast<int>(m_sc.stages.size()); ++k)
        if (m_sc.stages[static_cast<std::size_t>(k)].install) m_sim.installed = true;
    if (m_stages.current >= 0 && m_stages.current < static_cast<int>(m_sc.stages.size()))  // not in the state file
        scenario::apply_stage_motion(m_sim, m_sc.stages[static_cast<std::size_t>(m_stages.current)]);
    m_resumed_from = m_sim.solver.time();
    m_last_checkpoint = c.file.filename().string();
    m_from.reset();  // its bytes are not needed again
}

void Runner::begin_stage(int k) {
    dem::Solver& s = m_sim.solver;
    const scenario::StageSpec& st = m_sc.stages[static_cast<std::size_t>(k)];
    m_stages.current = k;
    m_stages.start = s.time();
    m_stages.start_steps = s.steps();
    if (st.install) {
        scenario::install_bonds_and_anchors(m_sim, m_sc);
        spdlog::info("stage \"{}\": {} bonds and {} anchors installed", st.name, s.bonds.size(), s.anchors.size());
        // The settled packing may bond more pairs than the built one: the step must stay stable.
        const double critical = s.critical_time_step();
        if (m_sim.dt_auto && m_sc.simulation.dt_safety * critical < s.settings.dt) {
            s.settings.dt = m_sc.simulation.dt_safety * critical;
            spdlog::info("dt lowered to {:.4g} s for the installed bonds (critical {:.4g} s)", s.settings.dt, critical);
        } else if (!m_sim.dt_auto && s.settings.dt > critical) {
            throw SimulationError(fmt::format("with the bonds installed by stage \"{}\" the critical time step is {:.4g} s, below simulation.dt = {:.4g} s; "
                                              "expected a smaller dt, or dt = \"auto\"", st.name, critical, s.settings.dt));
        }
    }
    for (const auto& name : st.remove_walls) s.remove_wall(name);
    if (st.reset_displacement) {
        for (std::size_t i = 0; i < s.particles.size(); ++i) {
            s.particles.initial_position[i] = s.particles.position[i];
            s.particles.path_length[i] = 0;
        }
    }
    scenario::apply_strengths(m_sim, st.strengths);
    scenario::apply_stage_motion(m_sim, st);
    if (st.reset_displacement) s.reset_friction_history();  // the laws' d counts from here too
    spdlog::info("stage {} \"{}\" begins at t = {:.6g} s (at most {:.6g} s{})", k + 1, st.name, s.time(), st.duration,
                 st.ratio_below ? fmt::format(", until the unbalanced ratio is below {:.3g}", *st.ratio_below) : "");
}

void Runner::finish_stage(int ended_by) {
    const dem::Solver& s = m_sim.solver;
    const dem::Particles& p = s.particles;
    StageReport r;
    r.start = m_stages.start;
    r.end = s.time();
    r.steps = s.steps() - m_stages.start_steps;
    r.ended_by = ended_by;
    r.unbalanced_ratio = s.unbalanced_force_ratio();
    double free = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.fixed[i] & dem::fixed_translation) continue;
        const double d = norm(p.position[i] - p.initial_position[i]), v = norm(p.velocity[i]);
        r.mean_displacement += d;
        r.max_displacement = std::max(r.max_displacement, d);
        r.mean_speed += v;
        r.max_speed = std::max(r.max_speed, v);
        ++free;
    }
    if (free > 0) { r.mean_displacement /= free; r.mean_speed /= free; }
    r.bonds = static_cast<long long>(s.bonds.size());
    r.bonds_broken = s.bonds_broken_tension() + s.bonds_broken_shear();
    r.anchors = static_cast<long long>(s.anchors.size());
    r.anchors_broken = s.anchors_broken();
    m_stages.done.push_back(r);
    write_history();
    write_stages_csv();
    const scenario::StageSpec& st = m_sc.stages[static_cast<std::size_t>(m_stages.current)];
    spdlog::info("stage {} \"{}\" ended by {} at t = {:.6g} s: unbalanced ratio {:.3g}, displacement mean {:.4g} m, max {:.4g} m{}{}",
                 m_stages.current + 1, st.name, stage_end_name(ended_by), r.end, r.unbalanced_ratio, r.mean_displacement, r.max_displacement,
                 r.bonds ? fmt::format(", bonds broken {:.2f} %", 100.0 * static_cast<double>(r.bonds_broken) / static_cast<double>(r.bonds)) : "",
                 r.anchors ? fmt::format(", anchors broken {:.1f} %", 100.0 * static_cast<double>(r.anchors_broken) / static_cast<double>(r.anchors)) : "");
}

void Runner::write_stages_csv() {
    fmt::memory_buffer out;
    fmt::format_to(std::back_inserter(out), "stage,name,start_s,end_s,steps,ended_by,unbalanced_ratio,mean_displacement_m,max_displacement_m,"
                                            "mean_speed,max_speed,bonds_broken,bonds_broken_percent,anchors_broken,anchors_broken_percent\n");
    for (std::size_t k = 0; k < m_stages.done.size(); ++k) {
        const StageReport& r = m_stages.done[k];
        auto percent = [](long long part, long long whole) { return whole > 0 ? 100.0 * static_cast<double>(part) / static_cast<double>(whole) : 0.0; };
        fmt::format_to(std::back_inserter(out), "{},\"{}\",{:.10g},{:.10g},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},{:.4f},{},{:.4f}\n", k + 1,
                       m_sc.stages[k].name, r.start, r.end, r.steps, stage_end_name(r.ended_by), r.unbalanced_ratio, r.mean_displacement,
                       r.max_displacement, r.mean_speed, r.max_speed, r.bonds_broken, percent(r.bonds_broken, r.bonds), r.anchors_broken,
                       percent(r.anchors_broken, r.anchors));
    }
    write_file_atomically(m_dir / "stages.csv", fmt::to_string(out));
}

void Runner::write_final_particles() {
    // The last state as a table, in id order (for scripts, QGIS, and the peer benchmark).
    const dem::Particles& p = m_sim.solver.particles;
    std::vector<std::size_t> order(p.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
    fmt::memory_buffer out;
    fmt::format_to(std::back_inserter(out), "id,x,y,z,vx,vy,vz,radius,group,x0,y0,z0\n");
    for (std::size_t i : order)
        fmt::format_to(std::back_inserter(out), "{},{:.9g},{:.9g},{:.9g},{:.6g},{:.6g},{:.6g},{:.6g},{},{:.9g},{:.9g},{:.9g}\n", p.id[i], p.position[i].x,
                       p.position[i].y, p.position[i].z, p.velocity[i].x, p.velocity[i].y, p.velocity[i].z, p.radius[i],
                       m_sim.group_names[static_cast<std::size_t>(p.group[i])], p.initial_position[i].x, p.initial_position[i].y,
                       p.initial_position[i].z);
    write_file_atomically(m_dir / "final_particles.csv", fmt::to_string(out));
}

void Runner::write_bond_breaks() {
    // Every bond break, in order: the crack events `talus cracks` clusters into crack traces.
    const dem::Solver& s = m_sim.solver;
    if (s.bonds.empty()) return;
    fmt::memory_buffer out;
    fmt::format_to(std::back_inserter(out), "time,x,y,z,mode,id_i,id_j\n");
    for (const dem::BondBreak& b : s.bond_breaks())
        fmt::format_to(std::back_inserter(out), "{:.9g},{:.9g},{:.9g},{:.9g},{},{},{}\n", b.time, b.position.x, b.position.y, b.position.z,
                       b.mode == static_cast<int>(dem::ParallelBond::Break::tension) ? "tension" : "shear", b.id_i, b.id_j);
    write_file_atomically(m_dir / "bond_breaks.csv", fmt::to_string(out));
}

void Runner::write_deposit_maps() {
    if (!m_sim.terrain) return;
    const dem::Solver& s = m_sim.solver;
    const int dim = s.settings.dimension;
    std::vector<Vec3> pos;
    std::vector<Real> rad;
    double mean_r = 0;
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
        if (s.particles.fixed[i] & dem::fixed_translation) continue;
        pos.push_back(s.particles.position[i]);
        rad.push_back(s.particles.radius[i]);
        mean_r += s.particles.radius[i];
    }
    if (pos.empty()) return;
    mean_r /= static_cast<double>(pos.size());
    // Porosity: as given, or the bodies' (weighted by region volume).
    double porosity = 0, weight = 0;
    for (const auto& b : m_sim.bodies) {
        porosity += b.porosity * b.region_volume;
        weight += b.region_volume;
    }
    porosity = m_sc.deposit.porosity.value_or(weight > 0 ? porosity / weight : 0);
    const double threshold = m_sc.deposit.threshold.value_or(mean_r);
    const auto maps = terrain::deposit_maps(*m_sim.terrain, pos, rad, porosity, dim);
    const bool by_volume = m_sc.deposit.method == "volume";
    terrain::write_geotiff(m_dir / "deposit_thickness.tif", by_volume ? maps.volume : maps.surface);
    terrain::write_geotiff(m_dir / (by_volume ? "deposit_thickness_surface.tif" : "deposit_thickness_volume.tif"), by_volume ? maps.surface : maps.volume);
    auto figures = [&](const terrain::Raster& r) {
        const auto f = terrain::deposit_figures(r, threshold, dim);
        JsonObject o;
        o.add(dim == 2 ? "length_m" : "area_m2", f.area).add("max_thickness_m", f.max_thickness).add("mean_thickness_m", f.mean_thickness)
            .add(dim == 2 ? "volume_m2_per_m" : "volume_m3", f.volume);
        return o;
    };
    JsonObject d;
    d.add("file", "deposit_thickness.tif").add("method", m_sc.deposit.method).add("threshold_m", threshold).add("porosity", porosity)
        .add("volume_method", figures(maps.volume)).add("surface_method", figures(maps.surface));
    m_deposit = d;
}

void Runner::write_summary(const std::string& stopped_by, double wall) {
    const dem::Solver& s = m_sim.solver;
    JsonObject j;
    j.add("talus_version", TALUS_VERSION);
    j.add("scenario", m_sc.file.string());
    j.add("method", m_sc.simulation.method);
    j.add("dimension", m_sc.simulation.dimension);
    j.add("particles", s.particles.size());
    j.add("steps", static_cast<long long>(s.steps()));
    j.add("dt", s.settings.dt);
    j.add("dt_auto", m_sim.dt_auto);
    j.add("dt_critical", m_sim.critical_dt);
    j.add("simulated_time", s.time());
    j.add("wall_seconds", wall);
    j.add("threads", s.settings.threads);
    const double steps_run = static_cast<double>(s.steps()) - (m_resumed_from >= 0 ? m_resumed_from / s.settings.dt : 0);
    j.add("particle_steps_per_second", wall > 0 ? steps_run * static_cast<double>(s.particles.size()) / wall : 0.0);
    j.add("stopped_by", stopped_by);
    j.add("neighbour_rebuilds", static_cast<long long>(s.rebuilds()));
    j.add("skin", s.settings.skin);
    j.add("state_checksum", state_checksum(s));
    if (m_resumed_from >= 0) j.add("resumed_from_time", m_resumed_from);
    const dem::Energy e = s.energy();
    JsonObject ej;
    ej.add("kinetic", e.kinetic).add("potential", e.potential).add("elastic", e.elastic)
      .add("friction_dissipated", e.friction_dissipated).add("damping_dissipated", e.damping_dissipated).add("total", e.total());
    j.add("energy_J", ej);
    std::vector<JsonObject> bodies;
    for (const auto& b : m_sim.bodies) {
        JsonObject bj;
        bj.add("name", b.name).add("fill", b.fill).add("particles", b.particles).add("region_volume_m3", b.region_volume)
          .add("particle_volume_m3", b.particle_volume).add("porosity", b.porosity)
          .add("volume_from_particles_m3", b.volume_from_particles)
          .add("volume_difference", (b.volume_from_particles - b.region_volume) / b.region_volume)
          .add("max_overlap_ratio", b.max_overlap);
        if (b.porosity_target) bj.add("porosity_target", *b.porosity_target);
        if (b.fill != "lattice") bj.add("removed", b.removed);
        if (b.fill == "deposit") bj.add("settle_time_s", b.settle_time).add("settled", b.settled);
        bodies.push_back(bj);
    }
    j.add("bodies", bodies);
    if (!s.anchors.empty()) {
        JsonObject aj;
        double max_tension = 0;
        for (const auto& a : s.anchors) max_tension = std::max(max_tension, a.broken ? 0.0 : a.tension);
        aj.add("installed", s.anchors.size()).add("broken", static_cast<long long>(s.anchors_broken()))
            .add("broken_percent", 100.0 * static_cast<double>(s.anchors_broken()) / static_cast<double>(s.anchors.size()))
            .add("max_tension_N", max_tension);
        j.add("anchors", aj);
    }
    if (!m_sc.bonds.empty()) {
        JsonObject bj;
        bj.add("made", s.bonds.size()).add("broken_tension", static_cast<long long>(s.bonds_broken_tension()))
            .add("broken_shear", static_cast<long long>(s.bonds_broken_shear()));
        // Bonds on a joint use the parameter set of their (bond table, joint set) pair.
        const std::size_t own = m_sim.own_bond_params, joints = m_sc.joint_sets.size();
        std::vector<long long> cut(joints, 0);
        for (const auto& b : s.bonds)
            if (static_cast<std::size_t>(b.params) >= own) ++cut[(static_cast<std::size_t>(b.params) - own) % joints];
        for (std::size_t k = 0; k < joints; ++k) bj.add("cut_by_" + m_sc.joint_sets[k].name, cut[k]);
        j.add("bonds", bj);
    }
    if (m_deposit) j.add("deposit", *m_deposit);
    if (!m_sc.stages.empty()) {
        std::vector<JsonObject> stages;
        for (std::size_t k = 0; k < m_stages.done.size(); ++k) {
            const StageReport& r = m_stages.done[k];
            JsonObject sj;
            sj.add("name", m_sc.stages[k].name).add("start_s", r.start).add("end_s", r.end).add("steps", r.steps)
                .add("ended_by", stage_end_name(r.ended_by)).add("equilibrium", r.ended_by == stage_equilibrium)
                .add("unbalanced_ratio", r.unbalanced_ratio).add("mean_displacement_m", r.mean_displacement)
                .add("max_displacement_m", r.max_displacement).add("mean_speed", r.mean_speed).add("max_speed", r.max_speed);
            if (r.bonds) sj.add("bonds_broken", r.bonds_broken).add("bonds_broken_percent", 100.0 * static_cast<double>(r.bonds_broken) / static_cast<double>(r.bonds));
            if (r.anchors) sj.add("anchors_broken", r.anchors_broken).add("anchors_broken_percent", 100.0 * static_cast<double>(r.anchors_broken) / static_cast<double>(r.anchors));
            stages.push_back(sj);
        }
        j.add("stages", stages);
    }
    std::vector<JsonObject> walls;
    for (std::size_t w = 0; w < s.planes.size(); ++w) {
        JsonObject wj;
        const Vec3 f = s.plane_loads()[w].force;
        wj.add("name", s.planes[w].name).add("force_N", std::vector<double>{f.x, f.y, f.z}).add("active", s.planes[w].active);
        walls.push_back(wj);
    }
    for (std::size_t w = 0; w < s.meshes.size(); ++w) {
        JsonObject wj;
        const Vec3 f = s.mesh_loads()[w].force;
        wj.add("name", s.meshes[w].name).add("force_N", std::vector<double>{f.x, f.y, f.z}).add("active", s.meshes[w].active);
        walls.push_back(wj);
    }
    j.add("walls", walls);
    write_file_atomically(m_dir / "summary.json", j.str());
}


RunResult Runner::run() {
    dem::Solver& s = m_sim.solver;
    const double duration = m_sc.simulation.duration;
    m_frame_every = m_sim.intervals.frame;
    m_history_every = m_sim.intervals.history;
    const double checkpoint_every = m_sim.intervals.checkpoint;
    if (m_resuming) {
        s.initialize();  // walls, grids, sizes; the state is then replaced by the checkpoint's
        load_checkpoint();
    } else {
        write_file_atomically(m_dir / "scenario.toml", m_sc.source_text);
        s.initialize();  // resolves the default skin, written below
        write_file_atomically(m_dir / "scenario.resolved.toml", scenario::resolved_scenario_toml(m_sc, m_sim));
    }
    spdlog::info("{} particles, {} walls, dt = {:.4g} s ({}; critical {:.4g} s), {} thread{}", s.particles.size(),
                 s.planes.size() + s.meshes.size(), s.settings.dt, m_sim.dt_auto ? fmt::format("auto, safety {}", m_sc.simulation.dt_safety) : "given",
                 m_sim.critical_dt, s.settings.threads, s.settings.threads > 1 ? "s" : "");
    double extent = 1;
    for (std::size_t i = 0; i < s.particles.size(); ++i) extent = std::max({extent, std::fabs(s.particles.position[i].x), std::fabs(s.particles.position[i].y), std::fabs(s.particles.position[i].z)});
    if (!m_resuming) {
        const bool other_walls = !s.planes.empty() || std::any_of(s.meshes.begin(), s.meshes.end(), [](const dem::MeshWall& m) { return !m.mesh.grid; });
        if (other_walls) write_walls_vtp(m_dir / "walls.vtp", s, 2 * extent);
        for (const auto& m : s.meshes)
            if (m.mesh.grid) write_mesh_vtp(m_dir / "terrain.vtp", m.mesh);
    }
    open_outputs();
    const bool staged = !m_sc.stages.empty();
    if (staged && !m_resuming) begin_stage(0);
    if (!m_resuming) {
        write_history();
        write_monitors(true);
        write_frame();
        m_sched.next_frame = m_frame_every;
        m_sched.next_history = m_history_every;
        m_sched.next_checkpoint = checkpoint_every;
    }

    const InterruptHandlers handlers;  // Ctrl-C and SIGTERM stop the loop with a checkpoint
    Progress progress(duration, m_opt.progress && Progress::stderr_is_terminal());
    const auto start = std::chrono::steady_clock::now();
    const double dt = s.settings.dt;
    const double eps = 0.5 * dt;
    std::string stopped_by;
    bool interrupted = false;
    double wall = 0;
    try {
        constexpr long long equilibrium_check_every = 50;  // steps between unbalanced-ratio checks in a stage
        while (stopped_by.empty()) {
            if (staged) {
                const scenario::StageSpec& st = m_sc.stages[static_cast<std::size_t>(m_stages.current)];
                bool ended = false;
                if (s.time() + eps >= m_stages.start + st.duration) {
                    finish_stage(stage_duration);
                    ended = true;
                } else if (st.ratio_below && (s.steps() - m_stages.start_steps) % equilibrium_check_every == 0 &&
                           s.time() + eps >= m_stages.start + st.min_time && s.steps() > m_stages.start_steps &&
                           s.unbalanced_force_ratio() < *st.ratio_below) {
                    finish_stage(stage_equilibrium);
                    ended = true;
                }
                if (ended) {
                    if (m_stages.current + 1 == static_cast<int>(m_sc.stages.size())) { stopped_by = "stages"; break; }
                    begin_stage(m_stages.current + 1);
                }
            } else if (s.time() + eps >= duration) {
                stopped_by = "duration";
                break;
            }
            s.step();
            const double t = s.time();
            bool history_now = t + eps >= m_sched.next_history;
            if (history_now) {
                write_history();
                m_sched.next_history = next_after(m_sched.next_history, m_history_every, t + eps);
                // Stop rules are checked at history intervals.
                double vmax = 0;
                for (const auto& v : s.particles.velocity) vmax = std::max(vmax, norm2(v));
                vmax = std::sqrt(vmax);
                if (!std::isfinite(vmax)) throw SimulationError(fmt::format("velocities became NaN at t = {:.6g} s; reduce dt or dt_safety", t));
                for (const auto& rule : m_sc.stops) {
                    if (rule.time && t + eps >= *rule.time) stopped_by = "time";
                    if (rule.max_speed_below && t + eps >= rule.after && vmax < *rule.max_speed_below) stopped_by = "max_speed_below";
                    if (rule.ratio_below && t + eps >= rule.after && m_last_ratio < *rule.ratio_below) stopped_by = "ratio_below";
                }
            }
            write_monitors(false);
            if (t + eps >= m_sched.next_frame) {
                write_frame();
                m_sched.next_frame = next_after(m_sched.next_frame, m_frame_every, t + eps);
            }
            if (checkpoint_every > 0 && t + eps >= m_sched.next_checkpoint) {
                m_sched.next_checkpoint = next_after(m_sched.next_checkpoint, checkpoint_every, t + eps);
                write_checkpoint();
            }
            if (m_opt.stop_at && t + eps >= *m_opt.stop_at && stopped_by.empty()) { stopped_by = "interrupted"; }
            if (interrupt_requested()) { stopped_by = "interrupted"; interrupted = true; }
            progress.update(t, s.steps(), static_cast<double>(s.particles.size()));
        }
        progress.finish();
        clear_interrupt();
        wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (staged && stopped_by != "interrupted" && stopped_by != "stages") finish_stage(stage_stop_rule);
        if (stopped_by == "interrupted") {
            write_checkpoint();
            spdlog::info("stopped at t = {:.6g} s; continue with: talus run --resume {}", s.time(), m_dir.string());
        } else {
            const double t = s.time();
            if (m_sched.pvd.empty() || m_sched.pvd.back().time < t - eps) write_frame();
            write_history();
        }
        write_final_particles();
        write_bond_breaks();
        if (stopped_by != "interrupted") write_deposit_maps();
        write_summary(stopped_by, wall);
    } catch (const SimulationError&) {
        // Keep what was written (frames, history, the last checkpoint) and say why it ended.
        progress.finish();
        try {
            write_summary("failed", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        } catch (const OutputError&) {  // the blow-up is the error to report
        }
        throw;
    } catch (const OutputError& e) {
        // A file could not be written: stop at once, say which, and where the run can go on from.
        progress.finish();
        try {
            write_summary("write_failed", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        } catch (const OutputError&) {  // the disk that refused the file refuses the summary too: the first error is the one to report
        }
        throw OutputError(e.file(), fmt::format("{}; the run stopped at t = {:.6g} s. {}", e.reason(), s.time(),
                                                m_last_checkpoint.empty()
                                                    ? std::string("It has no checkpoint to continue from.")
                                                    : fmt::format("Its last whole checkpoint is checkpoints/{}: make room, then continue with "
                                                                  "talus run --resume {}", m_last_checkpoint, m_dir.string())));
    }
    spdlog::info("{} steps, t = {:.6g} s, stopped by {}, {:.2f} s wall, {:.3g} particle-steps/s", s.steps(), s.time(), stopped_by, wall,
                 wall > 0 ? static_cast<double>(s.steps()) * static_cast<double>(s.particles.size()) / wall : 0.0);
    RunResult res;
    res.dir = m_dir;
    res.stopped_by = stopped_by;
    res.simulated_time = s.time();
    res.steps = s.steps();
    res.state_checksum = state_checksum(s);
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

std::string state_checksum(const dem::Solver& solver) {
    const dem::Particles& p = solver.particles;
    std::vector<std::size_t> order(p.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
    std::uint64_t h = 1469598103934665603ULL;
    for (std::size_t i : order) {
        h = fnv1a(&p.position[i], sizeof(Vec3), h);
        h = fnv1a(&p.velocity[i], sizeof(Vec3), h);
        h = fnv1a(&p.angular_velocity[i], sizeof(Vec3), h);
    }
    return fmt::format("{:016x}", h);
}

RunResult run_scenario(const scenario::Scenario& sc, const RunOptions& opt) {
    const fs::path dir = output_dir_for(sc, opt);
    const bool overwrite = sc.output.overwrite || opt.overwrite;
    const Diagnostic where = opt.output_dir ? Diagnostic{"", 0, 0, "--out", ""} : sc.locate("output.dir", "");
    const auto inputs = sc.input_files();
    // Refused before the build (which can take minutes), and nothing is written or removed until
    // the build and every check on the built model have passed.
    RunDirectory::check_new_run(dir, overwrite, inputs, where);
    auto sim = scenario::build_simulation(sc, scenario::resolve_threads(opt.threads, sc.simulation.threads));
    throw_if_interrupted();
    Runner runner(sc, opt, RunDirectory::create(dir, overwrite, inputs, where), std::move(sim), std::nullopt);
    return runner.run();
}

RunResult resume_run(const fs::path& dir, const RunOptions& opt) {
    RunDirectory held = RunDirectory::resume(dir);  // before reading: a run still writing checkpoints there is refused
    Checkpoint from = read_latest_checkpoint(dir);
    const std::string& file = from.scenario_file;
    scenario::Scenario sc = file.find("<embedded>") != std::string::npos
                                ? scenario::parse_scenario_text(scenario::embedded_scenario_text(), "<embedded>", fs::current_path())
                                : scenario::parse_scenario_file(file);
    // The checkpoint's thread count unless told otherwise; both checked before the build, which
    // for a large random fill takes minutes.
    const int threads = opt.threads > 0 ? opt.threads : from.threads;
    check_resumable(from, sc, threads);
    auto sim = scenario::build_simulation(sc, threads);
    throw_if_interrupted();
    Runner runner(sc, opt, std::move(held), std::move(sim), std::move(from));
    return runner.run();
}

}  // namespace talus::io
