#include "talus/calibrate/calibration.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <spdlog/spdlog.h>
#include <csignal>
#include <sys/file.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#if defined(TALUS_MPI)
#include <mpi.h>
#endif

#include "talus/analysis/compare.hpp"
#include "talus/analysis/runout.hpp"
#include "talus/core/error.hpp"
#include "talus/core/files.hpp"
#include "talus/core/hash.hpp"
#include "talus/core/interrupt.hpp"
#include "talus/io/plot.hpp"
#include "talus/run/run.hpp"
#include "talus/scenario/scenario.hpp"
#include "talus/terrain/raster.hpp"

namespace fs = std::filesystem;

namespace talus::calibrate {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

std::string point_name(std::size_t k) { return fmt::format("point_{:04}", k); }

Json read_json_file(const fs::path& file) {
    std::ifstream in(file);
    Json j = Json::parse(in, nullptr, false);
    return j.is_discarded() ? Json() : j;
}

/// The scenario text with each relative path that names a file beside the scenario made
/// absolute, so that a point's scenario file in DIR (and best.toml) reads the same inputs.
std::string with_absolute_inputs(const std::string& text, const fs::path& base) {
    toml::table root = toml::parse(text);
    auto fix = [&](auto&& self, toml::node& n) -> void {
        if (auto* t = n.as_table()) {
            for (auto&& [k, v] : *t) self(self, v);
        } else if (auto* a = n.as_array()) {
            for (auto& v : *a) self(self, v);
        } else if (auto* str = n.as_string()) {
            const fs::path p(str->get());
            std::error_code ec;
            if (!str->get().empty() && p.is_relative() && fs::is_regular_file(base / p, ec)) *str = fs::absolute(base / p).lexically_normal().string();
        }
    };
    fix(fix, root);
    std::ostringstream out;
    out << root << "\n";
    return out.str();
}

/// The calibration as every worker sees it: the points' scenarios, checked.
struct Plan {
    Grid grid;
    fs::path scenario_dir;
    std::vector<std::string> texts;  // per point, input paths absolute (DIR/point_NNNN.toml)
    std::string signature;
    int threads = 1;
};

Plan make_plan(const CalibrateOptions& o) {
    Plan plan;
    const scenario::Scenario base = scenario::parse_scenario_file(o.scenario);
    plan.grid = read_grid(o.grid);
    plan.scenario_dir = base.file.parent_path();
    plan.threads = o.threads > 0 ? o.threads : (base.simulation.threads > 0 ? base.simulation.threads : 1);
    std::uint64_t h = fnv1a(fmt::format("threads={}", plan.threads));
    // Each point's scenario is checked now, so that a value the scenario refuses stops the
    // calibration before its first run (at the grid's line, with the scenario's reason).
    std::vector<Diagnostic> errors;
    for (std::size_t k = 0; k < plan.grid.points(); ++k) {
        plan.texts.push_back(with_absolute_inputs(point_scenario(base.source_text, plan.grid, k), plan.scenario_dir));
        h = fnv1a(plan.texts.back(), h);
        try {
            scenario::parse_scenario_text(plan.texts.back(), (o.out / (point_name(k) + ".toml")).string(), plan.scenario_dir);
        } catch (const InputError& e) {
            const auto idx = plan.grid.indices(k);
            std::vector<std::string> values;
            for (std::size_t q = 0; q < idx.size(); ++q) values.push_back(fmt::format("{} = {}", plan.grid.parameters[q].key, plan.grid.parameters[q].shown[idx[q]]));
            for (const Diagnostic& d : e.diagnostics()) {
                const Parameter* culprit = &plan.grid.parameters.front();
                for (const Parameter& p : plan.grid.parameters)
                    for (const std::string& key : p.keys)
                        if (!d.key.empty() && d.key.find(key.substr(key.rfind('.') + 1)) != std::string::npos) culprit = &p;
                errors.push_back(Diagnostic{o.grid.string(), culprit->line, 0, "", fmt::format("point {} ({}): the scenario refuses it: {}{}", k, fmt::join(values, ", "),
                                                                                                d.key.empty() ? "" : d.key + ": ", d.message)});
            }
            if (errors.size() >= 20) break;  // enough to see the pattern
        }
    }
    if (!errors.empty()) throw InputError(errors);
    for (const Objective& obj : plan.grid.objectives) {
        h = fnv1a(fmt::format("{}|{}|{}|{}|{}|{}|{}", obj.metric, obj.observed.string(), obj.target.value_or(0), obj.weight, obj.min_thickness,
                              obj.band ? (*obj.band)[0] : 0, obj.band ? (*obj.band)[1] : 0),
                  h);
        if (!obj.observed.empty()) h = fnv1a(read_file(obj.observed), h);  // an observation that changed is another calibration
    }
    plan.signature = fmt::format("{:016x}", h);
    return plan;
}

/// The calibration's lock on its directory: a second `talus calibrate` there is refused while
/// this one runs (it would take the running points' claims for stale ones).
class DirectoryLock {
public:
    explicit DirectoryLock(const fs::path& dir) {
        const fs::path file = dir / "calibration.lock";
        m_fd = ::open(file.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
        if (m_fd < 0) throw OutputError(file.string(), "cannot be created");
        if (::flock(m_fd, LOCK_EX | LOCK_NB) != 0) {
            ::close(m_fd);
            throw InputError(Diagnostic{dir.string(), 0, 0, "--out", "another talus calibrate is running in this directory; wait for it, or choose another"});
        }
    }
    ~DirectoryLock() { ::close(m_fd); }
    DirectoryLock(const DirectoryLock&) = delete;
    DirectoryLock& operator=(const DirectoryLock&) = delete;

private:
    int m_fd = -1;
};

/// Creates DIR, or checks that it holds this calibration, and takes its lock.
std::unique_ptr<DirectoryLock> prepare_directory(const CalibrateOptions& o, const Plan& plan) {
    const fs::path marker = o.out / "calibration.json";
    if (fs::exists(o.out) && !fs::is_directory(o.out))
        throw InputError(Diagnostic{o.out.string(), 0, 0, "--out", "exists and is not a directory; expected a new directory or one this calibration wrote"});
    if (fs::exists(o.out) && !fs::is_empty(o.out)) {
        if (!fs::exists(marker))
            throw InputError(Diagnostic{o.out.string(), 0, 0, "--out", "is not empty and holds no calibration.json: talus did not write it; expected a new directory"});
        const Json j = read_json_file(marker);
        if (j.value("signature", std::string()) != plan.signature)
            throw InputError(Diagnostic{o.out.string(), 0, 0, "--out",
                                        "holds a calibration of another scenario, grid or thread count; expected a new directory (or the same inputs to continue it)"});
        spdlog::info("{}: continuing the calibration there", o.out.string());
    }
    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec) throw OutputError(o.out.string(), ec.message());
    auto lock = std::make_unique<DirectoryLock>(o.out);
    Json j;
    j["scenario"] = fs::absolute(o.scenario).string();
    j["grid"] = fs::absolute(o.grid).string();
    j["signature"] = plan.signature;
    j["threads_per_point"] = plan.threads;
    Json params = Json::array();
    for (const auto& p : plan.grid.parameters) params.push_back({{"name", p.key}, {"keys", p.keys}, {"values", p.shown}});
    j["parameters"] = params;
    j["points"] = plan.grid.points();
    write_file_atomically(marker, j.dump(2) + "\n");
    // Claims of points left unfinished by an earlier session are stale: those points run again.
    for (std::size_t k = 0; k < plan.grid.points(); ++k)
        if (!fs::exists(o.out / point_name(k) / "metrics.json")) fs::remove(o.out / (point_name(k) + ".claim"), ec);
    return lock;
}

/// Takes point k for this worker; false when another has it. Throws OutputError when the
/// directory refuses the claim file (a full disk, no permission): the worker would skip every point.
bool claim(const fs::path& out, std::size_t k) {
    const fs::path file = out / (point_name(k) + ".claim");
    const int fd = ::open(file.c_str(), O_CREAT | O_EXCL | O_WRONLY, 0644);
    if (fd < 0) {
        if (errno == EEXIST) return false;
        throw OutputError(file.string(), std::strerror(errno));
    }
    const std::string who = fmt::format("{}\n", ::getpid());
    [[maybe_unused]] const auto w = ::write(fd, who.data(), who.size());
    ::close(fd);
    return true;
}

/// The points' own run logs are not the calibration's: warnings and errors only, while it lives.
struct QuietRun {
    spdlog::level::level_enum level = spdlog::get_level();
    QuietRun() { spdlog::set_level(std::max(level, spdlog::level::warn)); }
    ~QuietRun() { spdlog::set_level(level); }
    QuietRun(const QuietRun&) = delete;
    QuietRun& operator=(const QuietRun&) = delete;
};

/// Runs point k and writes its metrics.json; false when interrupted (metrics not written).
bool run_point(const CalibrateOptions& o, const Plan& plan, std::size_t k) {
    const fs::path dir = o.out / point_name(k);
    Json m;
    m["point"] = k;
    Json params = Json::object();
    const auto idx = plan.grid.indices(k);
    for (std::size_t q = 0; q < idx.size(); ++q) params[plan.grid.parameters[q].key] = plan.grid.parameters[q].shown[idx[q]];
    m["parameters"] = params;
    const auto start = std::chrono::steady_clock::now();
    try {
        // The point's scenario as a file, so that its run's checkpoints name it and an
        // interrupted point continues from its last checkpoint, bit for bit.
        const fs::path file = o.out / (point_name(k) + ".toml");
        if (!fs::exists(file) || read_file(file) != plan.texts[k]) write_file_atomically(file, plan.texts[k]);
        const scenario::Scenario sc = scenario::parse_scenario_file(file);
        run::RunOptions ro;
        ro.threads = plan.threads;
        ro.output_dir = dir;
        ro.overwrite = true;  // a point left half-run without a checkpoint starts again
        ro.progress = false;
        run::RunResult r;
        bool resumed = false;
        if (fs::exists(dir / "checkpoints" / "latest")) {
            try {
                const QuietRun quiet;
                r = run::resume_run(dir, ro);
                resumed = true;
            } catch (const InputError& e) {  // a checkpoint it cannot continue (damaged, of an older talus): start again
                spdlog::warn("point {}: {}; running it from the start", k, e.what());
            }
        }
        if (!resumed) {
            const QuietRun quiet;
            r = run::run_scenario(sc, ro);
        }
        if (r.interrupted) return false;
        m["status"] = "done";
        m["stopped_by"] = r.stopped_by;
        const Json metrics = point_metrics(dir, plan.grid);
        m.update(metrics);
    } catch (const Interrupted&) {
        return false;
    } catch (const SimulationError& e) {
        m["status"] = "failed";
        m["error"] = e.what();
    } catch (const InputError& e) {  // what only the build can find (a fill too large, a body outside the terrain)
        m["status"] = "failed";
        m["error"] = e.what();
    }
    if (interrupt_requested()) return false;
    m["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    write_file_atomically(dir / "metrics.json", m.dump(2) + "\n");
    spdlog::info("point {} {}{}", k, m.value("status", std::string()),
                 m.contains("score") && m["score"].is_number() ? fmt::format(", score {:.4g}", m["score"].get<double>()) : std::string());
    fs::remove(o.out / (point_name(k) + ".claim"));
    return true;
}

/// Claims and runs points until none is left; false when interrupted.
bool work(const CalibrateOptions& o, const Plan& plan, std::size_t& ran) {
    for (std::size_t k = 0; k < plan.grid.points(); ++k) {
        if (interrupt_requested()) return false;
        if (fs::exists(o.out / point_name(k) / "metrics.json") || !claim(o.out, k)) continue;
        if (fs::exists(o.out / point_name(k) / "metrics.json")) {  // finished by another worker between the check and the claim
            fs::remove(o.out / (point_name(k) + ".claim"));
            continue;
        }
        if (!run_point(o, plan, k)) return false;
        ++ran;
    }
    return true;
}

std::size_t finished(const CalibrateOptions& o, const Plan& plan) {
    std::size_t n = 0;
    for (std::size_t k = 0; k < plan.grid.points(); ++k) n += fs::exists(o.out / point_name(k) / "metrics.json");
    return n;
}

std::string csv_field(const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q(1, '"');
    for (char c : s) {
        q += c;
        if (c == '"') q += c;
    }
    q += '"';
    return q;
}

std::string number_or_empty(const Json& j, const std::string& key) {
    if (!j.contains(key) || !j[key].is_number()) return "";
    return fmt::format("{:.10g}", j[key].get<double>());
}

std::string plot_name(const std::string& key) {
    std::string s;
    for (char c : key) s += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    return s;
}

/// results.csv, best.toml and the plots, from the points' metrics.json.
CalibrationSummary assemble(const CalibrateOptions& o, const Plan& plan) {
    CalibrationSummary s;
    s.points = plan.grid.points();
    std::vector<std::string> metrics = analyze_metrics();
    for (const Objective& obj : plan.grid.objectives)
        if (std::find(metrics.begin(), metrics.end(), obj.metric) == metrics.end()) metrics.push_back(obj.metric);
    std::vector<Json> rows(s.points);
    for (std::size_t k = 0; k < s.points; ++k) {
        const fs::path f = o.out / point_name(k) / "metrics.json";
        if (fs::exists(f)) rows[k] = read_json_file(f);
    }
    std::string csv = "point";
    for (const auto& p : plan.grid.parameters) csv += fmt::format(",{}", csv_field(p.key));
    csv += ",status,score";
    for (const auto& m : metrics) csv += fmt::format(",{}", m);
    csv += "\n";
    for (std::size_t k = 0; k < s.points; ++k) {
        const Json& r = rows[k];
        const std::string status = r.is_object() ? r.value("status", std::string("pending")) : "pending";
        if (status == "done") ++s.done;
        if (status == "failed") ++s.failed;
        csv += fmt::format("{}", k);
        const auto idx = plan.grid.indices(k);
        for (std::size_t q = 0; q < idx.size(); ++q) csv += fmt::format(",{}", csv_field(plan.grid.parameters[q].shown[idx[q]]));
        const Json values = r.is_object() && r.contains("metrics") ? r["metrics"] : Json::object();
        csv += fmt::format(",{},{}", status, r.is_object() ? number_or_empty(r, "score") : "");
        for (const auto& m : metrics) csv += fmt::format(",{}", number_or_empty(values, m));
        csv += "\n";
        if (status == "done" && r.contains("score") && r["score"].is_number()) {
            const double score = r["score"].get<double>();
            if (!s.best || score < s.best_score) {
                s.best = k;
                s.best_score = score;
            }
        }
    }
    write_file_atomically(o.out / "results.csv", csv);
    if (s.best)
        write_file_atomically(o.out / "best.toml", fmt::format("# talus calibrate: point {} of {}, score {:.6g}; input paths made absolute\n", *s.best, s.points,
                                                               s.best_score) +
                                                       plan.texts[*s.best]);
    if (!o.plots || s.done == 0) return s;
    // A curve per metric over each numeric parameter, a map over each pair of them; the
    // parameters not plotted held at the best point's values (or the first point's).
    const auto best_idx = plan.grid.indices(s.best.value_or(0));
    const auto& ps = plan.grid.parameters;
    auto slice = [&](std::size_t a, std::optional<std::size_t> b, const std::string& metric) {
        std::string table = b ? "x,y,value,best\n" : "x,value,best\n";
        for (std::size_t k = 0; k < s.points; ++k) {
            const auto idx = plan.grid.indices(k);
            bool on = true;
            for (std::size_t q = 0; q < ps.size(); ++q)
                if (q != a && (!b || q != *b) && idx[q] != best_idx[q]) on = false;
            if (!on) continue;
            const Json& r = rows[k];
            const Json values = !r.is_object() ? Json::object() : metric == "score" ? r : r.value("metrics", Json::object());
            table += fmt::format("{:.10g}", ps[a].numeric[idx[a]]);
            if (b) table += fmt::format(",{:.10g}", ps[*b].numeric[idx[*b]]);
            table += fmt::format(",{},{}\n", number_or_empty(values, metric), s.best && k == *s.best ? 1 : 0);
        }
        return table;
    };
    // The objectives' metrics and the score: the figures the grid asked about.
    std::vector<std::string> plotted;
    for (const Objective& obj : plan.grid.objectives)
        if (std::find(plotted.begin(), plotted.end(), obj.metric) == plotted.end()) plotted.push_back(obj.metric);
    if (!plotted.empty()) plotted.emplace_back("score");
    try {
        for (const auto& m : plotted) {
            for (std::size_t a = 0; a < ps.size(); ++a) {
                if (ps[a].numeric.empty() || ps[a].values.size() < 2) continue;
                io::run_plot_script("calibration_map", o.out / fmt::format("{}_vs_{}.png", m, plot_name(ps[a].key)), slice(a, std::nullopt, m), {m, ps[a].key});
                for (std::size_t b = a + 1; b < ps.size(); ++b) {
                    if (ps[b].numeric.empty() || ps[b].values.size() < 2) continue;
                    io::run_plot_script("calibration_map", o.out / fmt::format("{}_over_{}_{}.png", m, plot_name(ps[a].key), plot_name(ps[b].key)), slice(a, b, m),
                                        {m, ps[a].key, ps[b].key});
                }
            }
        }
    } catch (const std::runtime_error& e) {
        spdlog::warn("no plots: {}", e.what());
    }
    return s;
}

}  // namespace

double objective_loss(const Objective& o, double v) {
    if (!std::isfinite(v)) return nan;
    if (o.metric == "nse") return 1 - v;
    if (o.metric == "eta") return std::fabs(v);
    if (o.metric == "rmse") return v;
    if (o.metric.rfind("cc_", 0) == 0) return 1 - v;
    if (o.metric.rfind("nr_", 0) == 0) return v;
    return std::fabs(v - *o.target) / std::fabs(*o.target);
}

Json point_metrics(const fs::path& dir, const Grid& grid) {
    Json values = Json::object();
    Json notes = Json::array();
    try {
        const auto report = analysis::analyze_runout(analysis::read_run(dir), {});
        const Json a = analysis::to_json(report);
        for (const auto& name : analyze_metrics()) {
            const Json& v = a.contains(name + "_m") ? a[name + "_m"] : (a.contains(name) ? a[name] : Json());
            if (name == "deposit_length" || name == "deposit_width") {
                values[name] = a["deposit"][name == "deposit_length" ? "length_m" : "width_m"];
            } else {
                values[name] = v.is_number() ? v : Json(nullptr);
            }
        }
    } catch (const std::exception& e) {
        notes.push_back(fmt::format("analyze: {}", e.what()));
    }
    double score = 0;
    Json losses = Json::array();  // one per objective, in the grid's order (a metric may be scored twice)
    for (const Objective& obj : grid.objectives) {
        double v = nan;
        try {
            if (is_deposit_metric(obj.metric)) {
                const fs::path tif = dir / "deposit_thickness.tif";
                if (!fs::exists(tif)) throw std::runtime_error("the run wrote no deposit_thickness.tif (it needs a terrain)");
                const terrain::Raster sim = terrain::read_raster(tif), obs = terrain::read_raster(obj.observed);
                bool resampled = false;
                const auto zs = analysis::on_grid_of(sim, obs, resampled);
                std::vector<double> zo(obs.values.size());
                for (std::size_t c = 0; c < zo.size(); ++c) zo[c] = obs.is_nodata(obs.values[c]) ? nan : obs.values[c];
                const auto c = analysis::compare_deposits(zs, zo, std::fabs(obs.dx * obs.dy), obj.min_thickness);
                v = obj.metric == "eta" ? c.eta : obj.metric == "rmse" ? c.rmse : c.nse;
            } else if (is_force_metric(obj.metric)) {
                const auto c = analysis::compare_forces(analysis::read_force_series(dir / "forces.csv"), analysis::read_force_series(obj.observed), obj.band);
                const auto& fit = c.component[static_cast<std::size_t>(obj.metric[3] - 'x')];
                v = obj.metric[0] == 'c' ? fit.cc : fit.nr;
            } else {
                v = values.contains(obj.metric) && values[obj.metric].is_number() ? values[obj.metric].get<double>() : nan;
            }
        } catch (const std::exception& e) {
            notes.push_back(fmt::format("{}: {}", obj.metric, e.what()));
        }
        values[obj.metric] = std::isfinite(v) ? Json(v) : Json(nullptr);
        const double loss = objective_loss(obj, v);
        losses.push_back({{"metric", obj.metric}, {"loss", std::isfinite(loss) ? Json(loss) : Json(nullptr)}, {"weight", obj.weight}});
        if (obj.weight > 0) score += obj.weight * loss;
    }
    Json out;
    out["metrics"] = values;
    out["losses"] = losses;
    out["score"] = grid.objectives.empty() || !std::isfinite(score) ? Json(nullptr) : Json(score);
    out["notes"] = notes;
    return out;
}

CalibrationSummary calibrate(const CalibrateOptions& o, int rank, int ranks) {
    // Every rank plans (the checks are cheap and the same everywhere); rank 0 alone writes.
    const Plan plan = make_plan(o);
#if defined(TALUS_MPI)
    if (ranks > 1) {
        int ok = 1;
        std::unique_ptr<DirectoryLock> lock;
        if (rank == 0) {
            try {
                lock = prepare_directory(o, plan);
            } catch (...) {
                ok = 0;
                MPI_Bcast(&ok, 1, MPI_INT, 0, MPI_COMM_WORLD);
                throw;
            }
        }
        MPI_Bcast(&ok, 1, MPI_INT, 0, MPI_COMM_WORLD);
        if (!ok) throw InputError(Diagnostic{o.out.string(), 0, 0, "--out", "refused by rank 0 (see its message)"});
        std::size_t ran = 0;
        int state = 0, any = 0;  // 1: interrupted, 2: failed
        std::exception_ptr failure;
        try {
            state = work(o, plan, ran) ? 0 : 1;
        } catch (...) {  // every rank must still reach the collectives below, or the others wait for ever
            failure = std::current_exception();
            state = 2;
        }
        MPI_Allreduce(&state, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
        unsigned long long mine = ran, total = 0;
        MPI_Reduce(&mine, &total, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, 0, MPI_COMM_WORLD);
        if (failure) std::rethrow_exception(failure);
        CalibrationSummary s;
        if (rank == 0) s = assemble(o, plan);
        s.ran_now = total;
        s.interrupted = any == 1;
        if (any == 2 && rank == 0) spdlog::error("a rank failed (see its message): its point is left pending");
        return s;
    }
#else
    (void)rank;
    (void)ranks;
#endif
    const auto lock = prepare_directory(o, plan);
    const std::size_t before = finished(o, plan);
    const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(plan.grid.points() - before)));
    bool interrupted = false;
    if (before < plan.grid.points()) {
        spdlog::info("{} points ({} finished before), {} worker{}, {} thread{} a run", plan.grid.points(), before, jobs, jobs > 1 ? "s" : "", plan.threads,
                     plan.threads > 1 ? "s" : "");
        // Workers are child processes: a run that crashes or runs out of memory loses its point,
        // not the calibration, and OpenMP never meets fork (the parent starts no threads).
        std::vector<pid_t> children;
        for (int w = 0; w < jobs; ++w) {
            const pid_t pid = ::fork();
            if (pid < 0) {
                for (pid_t c : children) ::kill(c, SIGINT);  // they stop with their checkpoints
                for (pid_t c : children) ::waitpid(c, nullptr, 0);
                throw OutputError(o.out.string(), "cannot start a worker process (fork failed)");
            }
            if (pid == 0) {
                spdlog::set_level(spdlog::level::warn);
                int code = 0;
                try {
                    std::size_t ran = 0;
                    code = work(o, plan, ran) ? 0 : 130;
                } catch (const std::exception& e) {
                    spdlog::error("worker: {}", e.what());
                    code = 1;
                }
                std::fflush(nullptr);
                ::_exit(code);
            }
            children.push_back(pid);
        }
        const auto start = std::chrono::steady_clock::now();
        std::size_t reported = before;
        bool forwarded = false;
        while (!children.empty()) {
            std::this_thread::sleep_for(std::chrono::milliseconds(500));
            if (interrupt_requested() && !forwarded) {  // a SIGTERM to the parent alone stops the workers too
                for (pid_t c : children) ::kill(c, SIGINT);
                forwarded = true;
            }
            for (auto it = children.begin(); it != children.end();) {
                int status = 0;
                if (::waitpid(*it, &status, WNOHANG) == *it) {
                    const bool stopped = WIFEXITED(status) && WEXITSTATUS(status) == 130;
                    interrupted = interrupted || stopped || interrupt_requested();
                    if (!stopped && !(WIFEXITED(status) && WEXITSTATUS(status) == 0) && !interrupt_requested())
                        spdlog::error("a worker process {}: the point it was running is left pending",
                                      WIFSIGNALED(status) ? fmt::format("was killed by signal {}", WTERMSIG(status)) : fmt::format("failed (exit code {})", WEXITSTATUS(status)));
                    it = children.erase(it);
                } else {
                    ++it;
                }
            }
            const std::size_t now = finished(o, plan);
            if (now > reported) {
                const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
                const double eta = wall / static_cast<double>(now - before) * static_cast<double>(plan.grid.points() - now);
                spdlog::info("{} of {} points finished ({:.0f} s; about {:.0f} s to go)", now, plan.grid.points(), wall, eta);
                reported = now;
            }
        }
    }
    CalibrationSummary s = assemble(o, plan);
    s.ran_now = s.done + s.failed - before;
    s.interrupted = interrupted || interrupt_requested();
    return s;
}

}  // namespace talus::calibrate
