#include "talus/analysis/runout.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>

#include "talus/core/error.hpp"
#include "talus/io/table.hpp"

namespace fs = std::filesystem;

namespace talus::analysis {

namespace {

[[noreturn]] void bad(const fs::path& file, int line, const std::string& what) { throw InputError(Diagnostic{file.string(), line, 0, "", what}); }

double horizontal_distance(const Vec3& a, const Vec3& b) { return std::hypot(a.x - b.x, a.y - b.y); }

bool in(const std::vector<std::string>& names, const std::string& name) { return std::find(names.begin(), names.end(), name) != names.end(); }

}  // namespace

RunRecord read_run(const fs::path& dir) {
    RunRecord run;
    run.dir = dir;
    const fs::path final_file = dir / "final_particles.csv";
    if (!fs::exists(final_file)) bad(final_file, 0, "does not exist; expected the output directory of a talus run that has ended");
    const io::TextTable t = io::read_text_table(final_file);
    const int id = t.column("id", true), x = t.column("x", true), y = t.column("y", true), z = t.column("z", true);
    const int vx = t.column("vx", true), vy = t.column("vy", true), vz = t.column("vz", true), r = t.column("radius", true);
    const int group = t.column("group", true), x0 = t.column("x0", true), y0 = t.column("y0", true), z0 = t.column("z0", true);
    const int mass = t.column("mass", false), fixed = t.column("fixed", false), clump = t.column("clump", false);
    run.masses = mass >= 0;
    // A clump is one particle here: its members (rows with its id in `clump`) are merged, by
    // their masses (their shares of the clump's), into one record at their centre of mass, with
    // the clump's id and the radius of a sphere of their spheres' volume (overlaps twice).
    struct Merge {
        ParticleRecord p;
        double r3 = 0;
    };
    std::map<std::int64_t, Merge> clumps;
    std::vector<std::int64_t> clump_order;
    for (std::size_t k = 0; k < t.rows.size(); ++k) {
        ParticleRecord p;
        p.id = static_cast<std::int64_t>(t.number(k, id));
        p.position = {t.number(k, x), t.number(k, y), t.number(k, z)};
        p.velocity = {t.number(k, vx), t.number(k, vy), t.number(k, vz)};
        p.initial_position = {t.number(k, x0), t.number(k, y0), t.number(k, z0)};
        p.radius = t.number(k, r);
        p.mass = mass >= 0 ? t.number(k, mass) : p.radius * p.radius * p.radius;
        p.group = t.rows[k][static_cast<std::size_t>(group)];
        p.fixed = fixed >= 0 && t.number(k, fixed) != 0;
        const auto body = clump >= 0 ? static_cast<std::int64_t>(t.number(k, clump)) : -1;
        if (body < 0) {
            run.particles.push_back(std::move(p));
            continue;
        }
        auto [it, fresh] = clumps.try_emplace(body);
        Merge& m = it->second;
        if (fresh) {
            clump_order.push_back(body);
            m.p.id = body;
            m.p.group = p.group;
        }
        m.p.position += p.mass * p.position;
        m.p.initial_position += p.mass * p.initial_position;
        m.p.velocity += p.mass * p.velocity;
        m.p.mass += p.mass;
        m.p.fixed = m.p.fixed || p.fixed;
        m.r3 += p.radius * p.radius * p.radius;
    }
    for (const std::int64_t body : clump_order) {
        Merge& m = clumps[body];
        const double inv = m.p.mass > 0 ? 1 / m.p.mass : 0.0;
        m.p.position *= inv;
        m.p.initial_position *= inv;
        m.p.velocity *= inv;
        m.p.radius = std::cbrt(m.r3);
        run.particles.push_back(std::move(m.p));
    }
    if (run.particles.empty()) bad(final_file, 0, "has no particles");
    const fs::path kin_file = dir / "kinematics.csv";
    if (fs::exists(kin_file)) {
        const io::TextTable k = io::read_text_table(kin_file);
        const int time = k.column("time", true), g = k.column("group", true), n = k.column("particles", true);
        const int mean = k.column("mean_speed", true), max = k.column("max_speed", true);
        const int cx = k.column("x", true), cy = k.column("y", true), cz = k.column("z", true);
        const int md = k.column("mean_displacement", true), xd = k.column("max_displacement", true);
        for (std::size_t row = 0; row < k.rows.size(); ++row)
            run.kinematics.push_back({k.number(row, time), k.rows[row][static_cast<std::size_t>(g)], k.number(row, n), k.number(row, mean),
                                      k.number(row, max), Vec3{k.number(row, cx), k.number(row, cy), k.number(row, cz)}, k.number(row, md),
                                      k.number(row, xd)});
    }
    const fs::path summary_file = dir / "summary.json";
    if (fs::exists(summary_file)) {
        std::ifstream in(summary_file);
        const Json s = Json::parse(in, nullptr, false);
        if (s.is_discarded() || !s.is_object()) bad(summary_file, 0, "is not valid JSON; expected a talus run's summary");
        run.dimension = s.value("dimension", 3);
        run.simulated_time = s.value("simulated_time", 0.0);
        run.stopped_by = s.value("stopped_by", std::string());
    }
    return run;
}

std::vector<GroupKinematics> group_kinematics(const std::vector<KinematicsRow>& rows, double stop_fraction) {
    std::vector<std::string> order;
    std::map<std::string, std::vector<const KinematicsRow*>> by;
    for (const KinematicsRow& r : rows) {
        if (!by.count(r.group)) order.push_back(r.group);
        by[r.group].push_back(&r);
    }
    std::vector<GroupKinematics> out;
    for (const std::string& name : order) {
        const auto& series = by[name];
        GroupKinematics g;
        g.group = name;
        std::size_t peak = 0;
        for (std::size_t k = 0; k < series.size(); ++k) {
            if (series[k]->mean_speed > g.peak_mean_speed) {
                g.peak_mean_speed = series[k]->mean_speed;
                g.time_of_peak_mean_speed = series[k]->time;
                peak = k;
            }
            if (series[k]->max_speed > g.peak_max_speed) {
                g.peak_max_speed = series[k]->max_speed;
                g.time_of_peak_max_speed = series[k]->time;
            }
        }
        // The first time after the peak from which the mean speed stays below the threshold.
        if (g.peak_mean_speed > 0) {
            const double below = stop_fraction * g.peak_mean_speed;
            std::optional<double> since;
            for (std::size_t k = peak; k < series.size(); ++k) {
                if (series[k]->mean_speed < below) {
                    if (!since) since = series[k]->time;
                } else {
                    since.reset();
                }
            }
            g.stop_time = since;
        }
        out.push_back(g);
    }
    return out;
}

RunoutReport analyze_runout(const RunRecord& run, const RunoutOptions& o) {
    RunoutReport rep;
    rep.complete = run.stopped_by.empty() || (run.stopped_by != "interrupted" && run.stopped_by != "failed" && run.stopped_by != "write_failed");
    if (!rep.complete)
        rep.notes.push_back(fmt::format("the run stopped by \"{}\" at t = {:g} s, before its end: the figures are of that moment", run.stopped_by,
                                        run.simulated_time));
    if (!run.masses) rep.notes.push_back("final_particles.csv has no masses (an older run): masses are taken as proportional to r^3");
    std::set<std::string> present;
    for (const auto& p : run.particles) present.insert(p.group);
    for (const auto* list : {&o.groups, &o.bed})
        for (const std::string& g : *list)
            if (!present.count(g))
                throw std::invalid_argument(fmt::format("no particle of the run is in group \"{}\" (its groups: {})", g, fmt::join(present, ", ")));
    std::vector<const ParticleRecord*> source, bed;
    for (const auto& p : run.particles) {
        if (p.fixed) continue;
        if (in(o.bed, p.group))
            bed.push_back(&p);
        else if (o.groups.empty() || in(o.groups, p.group))
            source.push_back(&p);
    }
    if (source.empty()) throw std::invalid_argument("no free particle forms the moving mass (every particle is fixed or in a bed group)");
    double mean_r = 0;
    for (const auto* p : source) mean_r += p->radius;
    mean_r /= static_cast<double>(source.size());
    rep.min_travel = o.min_travel.value_or(2 * mean_r);
    auto moved = [&](const ParticleRecord* p) { return norm(p->position - p->initial_position) > rep.min_travel; };

    // Source: the moving mass where it started; deposit: where it ended, with the bed it entrained.
    std::vector<const ParticleRecord*> deposit;  // particles that moved: the deposit's extent
    Vec3 cs, cd;
    double top = -std::numeric_limits<double>::infinity();
    for (const auto* p : source) {
        rep.source_particles += 1;
        rep.source_mass += p->mass;
        cs += p->mass * p->initial_position;
        cd += p->mass * p->position;
        if (p->initial_position.z + p->radius > top) {
            top = p->initial_position.z + p->radius;
            rep.highest_source_point = p->initial_position + Vec3{0, 0, p->radius};
        }
        if (moved(p)) {
            deposit.push_back(p);
            rep.moved_particles += 1;
            rep.moved_mass += p->mass;
        }
    }
    for (const auto* p : bed)
        if (moved(p)) {
            deposit.push_back(p);
            rep.entrained_particles += 1;
            rep.entrained_mass += p->mass;
            cd += p->mass * p->position;
        }
    rep.source_centre = (1 / rep.source_mass) * cs;
    rep.deposit_centre = (1 / (rep.source_mass + rep.entrained_mass)) * cd;
    if (!o.bed.empty()) rep.volume_amplification = (rep.source_mass + rep.entrained_mass) / rep.source_mass;

    // The main travel direction: horizontal, from the source's centre of mass to the deposit's;
    // where those coincide (a mass that spread evenly), the mean displacement of what moved.
    Vec3 d = rep.deposit_centre - rep.source_centre;
    d.z = 0;
    if (norm(d) <= 1e-9 * std::max(1.0, mean_r)) {
        d = Vec3{};
        for (const auto* p : deposit) d += p->mass * (p->position - p->initial_position);
        d.z = 0;
    }
    if (!deposit.empty() && norm(d) > 0) {
        const Vec3 s = (1 / norm(d)) * d;
        const Vec3 across{-s.y, s.x, 0};
        rep.direction = s;
        auto along = [&](const Vec3& x) { return dot(x, s); };
        double rear = std::numeric_limits<double>::infinity(), source_front = -rear, front = -rear, back = rear, left = rear, right = -rear;
        for (const auto* p : source) {
            rear = std::min(rear, along(p->initial_position) - p->radius);
            source_front = std::max(source_front, along(p->initial_position) + p->radius);
        }
        const ParticleRecord* distal = nullptr;
        for (const auto* p : deposit) {
            const double a = along(p->position);
            if (a + p->radius > front) {
                front = a + p->radius;
                distal = p;
            }
            back = std::min(back, a - p->radius);
            left = std::min(left, dot(p->position, across) - p->radius);
            right = std::max(right, dot(p->position, across) + p->radius);
            const Vec3 h = p->position - p->initial_position;
            rep.max_horizontal_travel = std::max(rep.max_horizontal_travel, std::hypot(h.x, h.y));
        }
        rep.runout = front - rear;
        rep.front_travel = front - source_front;
        rep.deposit_length = front - back;
        rep.deposit_width = run.dimension == 2 ? 0.0 : right - left;
        rep.distal_deposit_point = distal->position + distal->radius * s;
        // Run-up: the ground under the deposit, as the lowest particle base in each strip 10 mean
        // radii wide across the travel direction; how far it rises beyond its lowest strip (0
        // when the deposit does not climb past its low point, as on a plain slope). Strips of
        // several diameters keep a deposit's slanted front, whose top layer juts out farther
        // than its base, from reading as a rise.
        const double strip = 10 * mean_r;
        std::map<long long, double> ground;
        for (const auto* p : deposit) {
            const auto k = static_cast<long long>(std::floor(along(p->position) / strip));
            const double base = p->position.z - p->radius;
            const auto it = ground.find(k);
            if (it == ground.end() || base < it->second) ground[k] = base;
        }
        const auto low = std::min_element(ground.begin(), ground.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
        for (auto it = std::next(low); it != ground.end(); ++it) rep.runup = std::max(rep.runup, it->second - low->second);
        const double la = horizontal_distance(rep.highest_source_point, rep.distal_deposit_point);
        if (la > 0) rep.apparent_friction = (rep.highest_source_point.z - rep.distal_deposit_point.z) / la;
        const double le = horizontal_distance(rep.source_centre, rep.deposit_centre);
        if (le > 0) rep.equivalent_friction = (rep.source_centre.z - rep.deposit_centre.z) / le;
    } else {
        rep.notes.push_back(fmt::format("no particle of the moving mass moved farther than {:g} m: runout, deposit extent and the friction "
                                        "ratios are 0 or undefined",
                                        rep.min_travel));
    }
    if (!o.zones.empty()) {
        const double total = rep.source_mass + rep.entrained_mass;
        for (const auto& zone : o.zones) {
            double inside = 0;
            for (const auto* p : source)
                if (zone.polygon.contains(p->position.x, p->position.y)) inside += p->mass;
            for (const auto* p : bed)
                if (moved(p) && zone.polygon.contains(p->position.x, p->position.y)) inside += p->mass;
            rep.zone_fractions.emplace_back(zone.name, inside / total);
        }
    }
    rep.groups = group_kinematics(run.kinematics, o.stop_fraction);
    if (run.kinematics.empty()) rep.notes.push_back("the run wrote no kinematics.csv (an older run): no speeds or stop times");
    return rep;
}

Json to_json(const RunoutReport& r) {
    auto vec = [](const Vec3& v) { return Json::array({v.x, v.y, v.z}); };
    auto opt = [](const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); };
    Json j;
    j["complete"] = r.complete;
    j["min_travel_m"] = r.min_travel;
    j["source"] = {{"particles", r.source_particles}, {"mass_kg", r.source_mass}, {"centre_of_mass", vec(r.source_centre)},
                   {"highest_point", vec(r.highest_source_point)}};
    j["deposit"] = {{"moved_particles", r.moved_particles},
                    {"moved_mass_kg", r.moved_mass},
                    {"centre_of_mass", vec(r.deposit_centre)},
                    {"distal_point", vec(r.distal_deposit_point)},
                    {"length_m", r.deposit_length},
                    {"width_m", r.deposit_width}};
    if (r.direction) {
        const double az = std::atan2(r.direction->x, r.direction->y) * 180 / std::numbers::pi;
        j["direction"] = {{"unit", vec(*r.direction)}, {"azimuth_deg", az < 0 ? az + 360 : az}};
    } else {
        j["direction"] = nullptr;
    }
    j["runout_m"] = r.runout;
    j["front_travel_m"] = r.front_travel;
    j["max_horizontal_travel_m"] = r.max_horizontal_travel;
    j["runup_m"] = r.runup;
    j["apparent_friction"] = opt(r.apparent_friction);
    j["equivalent_friction"] = opt(r.equivalent_friction);
    j["P_h"] = vec(r.highest_source_point);
    j["P_d"] = vec(r.distal_deposit_point);
    j["C_s"] = vec(r.source_centre);
    j["C_d"] = vec(r.deposit_centre);
    if (r.volume_amplification) {
        j["entrained"] = {{"particles", r.entrained_particles}, {"mass_kg", r.entrained_mass}};
        j["volume_amplification"] = *r.volume_amplification;
    }
    Json groups = Json::array();
    for (const auto& g : r.groups)
        groups.push_back({{"group", g.group},
                          {"peak_mean_speed", g.peak_mean_speed},
                          {"time_of_peak_mean_speed", g.time_of_peak_mean_speed},
                          {"peak_max_speed", g.peak_max_speed},
                          {"time_of_peak_max_speed", g.time_of_peak_max_speed},
                          {"stop_time", opt(g.stop_time)}});
    j["groups"] = groups;
    if (!r.zone_fractions.empty()) {
        Json zones = Json::object();
        for (const auto& [name, f] : r.zone_fractions) zones[name] = f;
        j["zone_mass_fractions"] = zones;
    }
    j["notes"] = r.notes;
    return j;
}

}  // namespace talus::analysis
