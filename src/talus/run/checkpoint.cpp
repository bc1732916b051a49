#include "talus/run/checkpoint.hpp"

#include <algorithm>
#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <sstream>
#include <spdlog/spdlog.h>

#include "talus/core/error.hpp"
#include "talus/core/hash.hpp"
#include "talus/core/files.hpp"
#include "talus/scenario/scenario.hpp"
#include "talus/terrain/raster.hpp"

namespace talus::run {

namespace fs = std::filesystem;

namespace {

// Format 3: the engine writes its own time step; stage reports field by field, with the
// engine's figures by name (format 2 wrote the report struct, padding included).
// Format 4: a class pair's contact carries its model and the Hertz moduli.
// Format 5: forces.csv's schedule and last sample.
constexpr std::uint64_t checkpoint_magic = 0x74616c7573434b35ULL;        // "talusCK5"
constexpr std::uint64_t checkpoint_magic_older = 0x74616c7573434b30ULL;  // "talusCK" and a digit below 5

[[noreturn]] void corrupt(const fs::path& file, const std::string& why) {
    throw InputError(Diagnostic{file.string(), 0, 0, "",
                                fmt::format("{}; expected a whole checkpoint: point checkpoints/latest at an older "
                                            "one that is whole, or rerun from the start",
                                            why)});
}

/// Appends values to a checkpoint's bytes.
class Writer {
public:
    template <class T>
    void pod(const T& x) {
        static_assert(std::is_arithmetic_v<T>, "write fields one by one: a struct's padding is not data");
        m_out.write(reinterpret_cast<const char*>(&x), sizeof x);
    }
    void str(const std::string& t) {
        pod(static_cast<std::uint64_t>(t.size()));
        m_out.write(t.data(), static_cast<std::streamsize>(t.size()));
    }
    std::ostream& stream() { return m_out; }
    std::string bytes() const { return m_out.str(); }

private:
    std::ostringstream m_out{std::ios::binary};
};

/// Bounds-checked reads from a checkpoint's bytes (the trailing checksum excluded).
class Reader {
public:
    Reader(const Checkpoint& c, std::size_t at) : m_c(c), m_at(at) {}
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

}  // namespace

const char* stage_end_name(std::int32_t e) { return e == stage_equilibrium ? "equilibrium" : e == stage_duration ? "duration" : "stop_rule"; }

std::uint64_t scenario_hash(const scenario::Scenario& sc) { return fnv1a(sc.source_text.data(), sc.source_text.size()); }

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

std::string write_checkpoint(const fs::path& dir, const scenario::Scenario& sc, const Engine& engine, const Schedule& schedule,
                             const StageProgress& stages, int keep) {
    const fs::path cdir = dir / "checkpoints";
    std::error_code ec;
    fs::create_directories(cdir, ec);
    if (ec) throw OutputError(cdir.string(), ec.message());
    const std::string name = fmt::format("checkpoint_{:012}.bin", engine.steps());
    Writer w;
    w.pod(checkpoint_magic);
    w.pod(scenario_hash(sc));
    w.str(sc.file.string());
    w.pod(static_cast<std::int32_t>(engine.threads()));
    const auto inputs = input_digests(sc);
    w.pod(static_cast<std::uint64_t>(inputs.size()));
    for (const auto& [file, digest] : inputs) {
        w.str(file);
        w.pod(digest);
    }
    w.pod(schedule.next_frame);
    w.pod(schedule.next_history);
    w.pod(schedule.next_checkpoint);
    w.pod(schedule.frame);
    w.pod(static_cast<std::uint64_t>(schedule.pvd.size()));
    for (const auto& e : schedule.pvd) {
        w.pod(e.time);
        w.str(e.file);
    }
    w.pod(static_cast<std::uint64_t>(schedule.monitor_next.size()));
    for (double t : schedule.monitor_next) w.pod(t);
    w.pod(schedule.next_forces);
    w.pod(schedule.forces_last.time);
    for (const Vec3* v : {&schedule.forces_last.impulse, &schedule.forces_last.momentum})
        for (double x : {v->x, v->y, v->z}) w.pod(x);
    w.pod(stages.current);
    w.pod(stages.start);
    w.pod(stages.start_steps);
    w.pod(static_cast<std::uint64_t>(stages.done.size()));
    for (const StageReport& r : stages.done) {
        for (double x : {r.start, r.end}) w.pod(x);
        w.pod(r.steps);
        w.pod(r.ended_by);
        for (double x : {r.unbalanced_ratio, r.mean_displacement, r.max_displacement, r.mean_speed, r.max_speed}) w.pod(x);
        w.pod(static_cast<std::uint64_t>(r.figures.size()));
        for (const Scalar& f : r.figures) {
            w.str(f.name);
            w.pod(f.value);
        }
    }
    engine.save(w.stream());
    std::string bytes = w.bytes();
    const std::uint64_t checksum = fnv1a(bytes.data(), bytes.size());
    bytes.append(reinterpret_cast<const char*>(&checksum), sizeof checksum);
    // The checkpoint whole first, then `latest` names it, then older ones go: a failure at any
    // point leaves `latest` naming a whole checkpoint.
    write_file_atomically(cdir / name, bytes, Durability::synced);
    write_file_atomically(cdir / "latest", name + "\n", Durability::synced);
    std::vector<fs::path> all;
    for (const auto& e : fs::directory_iterator(cdir))
        if (e.path().extension() == ".bin") all.push_back(e.path());
    std::sort(all.begin(), all.end());
    const auto kept = static_cast<std::size_t>(std::max(1, keep));
    for (std::size_t i = 0; i + kept < all.size(); ++i) fs::remove(all[i], ec);
    spdlog::debug("checkpoint {} at t = {:.6g} s", name, engine.time());
    return name;
}

Checkpoint read_latest_checkpoint(const fs::path& dir) {
    std::ifstream latest(dir / "checkpoints" / "latest");
    std::string name;
    if (!latest || !(latest >> name))
        throw InputError(Diagnostic{dir.string(), 0, 0, "", "no checkpoint to resume from (checkpoints/latest is missing)"});
    Checkpoint c;
    c.file = dir / "checkpoints" / name;
    if (!fs::exists(c.file)) corrupt(c.file, "checkpoints/latest names this file, and it does not exist");
    try {
        c.bytes = read_file(c.file);
    } catch (const InputError&) { corrupt(c.file, "cannot read the checkpoint"); }
    std::uint64_t magic = 0, checksum = 0;
    if (c.bytes.size() >= 8) std::memcpy(&magic, c.bytes.data(), 8);
    if (magic >= checkpoint_magic_older && magic < checkpoint_magic)
        corrupt(c.file, fmt::format("the checkpoint was written by an older talus (checkpoint format {}; this one reads format 4)",
                                    static_cast<char>(magic & 0xff)));
    if (magic != checkpoint_magic) corrupt(c.file, c.bytes.empty() ? "the checkpoint is empty" : "not a talus checkpoint");
    if (c.bytes.size() < 16) corrupt(c.file, "the checkpoint is truncated");
    std::memcpy(&checksum, c.bytes.data() + c.bytes.size() - 8, 8);
    if (checksum != fnv1a(c.bytes.data(), c.bytes.size() - 8))
        corrupt(c.file, "the checkpoint is truncated or corrupt (its checksum does not match its content)");
    Reader in(c, 8);
    in.pod(c.scenario_hash);
    c.scenario_file = in.str();
    in.pod(c.threads);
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

void check_resumable(const Checkpoint& c, const scenario::Scenario& sc, int threads) {
    if (c.scenario_hash != scenario_hash(sc))
        throw InputError(Diagnostic{sc.display_name, 0, 0, "",
                                    "the scenario changed since the checkpoint was written; resume needs the same scenario "
                                    "(start a new run for the changed one)"});
    const auto now = input_digests(sc);
    for (const auto& [file, digest] : c.inputs) {
        const auto it = std::find_if(now.begin(), now.end(), [&](const auto& e) { return e.first == file; });
        if (it == now.end() || it->second != digest)
            throw InputError(Diagnostic{file, 0, 0, "",
                                        "changed since the checkpoint was written (its content differs, or it is gone); resume needs the "
                                        "inputs the run started with: restore it, or start a new run"});
    }
    if (now.size() != c.inputs.size())
        throw InputError(
            Diagnostic{sc.display_name, 0, 0, "", "reads other input files than when the checkpoint was written; resume needs the same inputs"});
    if (c.threads != threads)
        throw InputError(
            Diagnostic{c.file.string(), 0, 0, "threads",
                       fmt::format("the checkpoint was written with {} threads; resume with --threads {} (results depend on the thread count)",
                                   c.threads, c.threads)});
}

void load_checkpoint(const Checkpoint& c, const scenario::Scenario& sc, Engine& engine, Schedule& schedule, StageProgress& stages) {
    Reader in(c, c.body);
    in.pod(schedule.next_frame);
    in.pod(schedule.next_history);
    in.pod(schedule.next_checkpoint);
    in.pod(schedule.frame);
    std::uint64_t n = 0;
    in.pod(n);
    schedule.pvd.clear();
    for (std::uint64_t k = 0; k < n; ++k) {
        io::PvdEntry e{};
        in.pod(e.time);
        e.file = in.str();
        schedule.pvd.push_back(e);
    }
    in.pod(n);
    if (n != sc.monitors.size()) corrupt(c.file, "the checkpoint's monitors do not match the scenario's");
    schedule.monitor_next.assign(n, 0);
    for (auto& t : schedule.monitor_next) in.pod(t);
    in.pod(schedule.next_forces);
    in.pod(schedule.forces_last.time);
    for (Vec3* v : {&schedule.forces_last.impulse, &schedule.forces_last.momentum})
        for (double* x : {&v->x, &v->y, &v->z}) in.pod(*x);
    in.pod(stages.current);
    in.pod(stages.start);
    in.pod(stages.start_steps);
    in.pod(n);
    if (n > sc.stages.size() || stages.current >= static_cast<std::int32_t>(sc.stages.size()))
        corrupt(c.file, "the checkpoint's stages do not match the scenario's");
    stages.done.assign(n, StageReport{});
    for (StageReport& r : stages.done) {
        in.pod(r.start);
        in.pod(r.end);
        in.pod(r.steps);
        in.pod(r.ended_by);
        for (double* x : {&r.unbalanced_ratio, &r.mean_displacement, &r.max_displacement, &r.mean_speed, &r.max_speed}) in.pod(*x);
        std::uint64_t figures = 0;
        in.pod(figures);
        for (std::uint64_t k = 0; k < figures; ++k) {
            Scalar f;
            f.name = in.str();
            in.pod(f.value);
            r.figures.push_back(f);
        }
    }
    // The engine's state straight from the checkpoint's bytes (no second copy of a large state).
    struct View : std::streambuf {
        View(const char* begin, const char* end) { setg(const_cast<char*>(begin), const_cast<char*>(begin), const_cast<char*>(end)); }
    } view(c.bytes.data() + in.at(), c.bytes.data() + c.bytes.size() - 8);
    std::istream state(&view);
    try {
        engine.load(state);
    } catch (const std::exception& e) {  // the engine's own checks: a state that does not fit this scenario
        corrupt(c.file, e.what());
    }
    engine.resume_stages(sc, stages.current);
}

}  // namespace talus::run
