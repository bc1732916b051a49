#include "talus/io/series.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "talus/scenario/scenario.hpp"

namespace talus::io {

namespace fs = std::filesystem;

namespace {

std::string csv_row(const std::vector<double>& values) {
    fmt::memory_buffer out;
    for (std::size_t i = 0; i < values.size(); ++i) fmt::format_to(std::back_inserter(out), "{}{:.10g}", i ? "," : "", values[i]);
    out.push_back('\n');
    return fmt::to_string(out);
}

}  // namespace

double next_after(double next, double every, double t) {
    if (next > t) return next;
    return next + every * std::floor((t - next) / every + 1);
}

void truncate_series(const fs::path& file, double t, double dt) {
    std::ifstream in(file);
    if (!in) return;
    std::string line, out;
    bool header = true;
    while (std::getline(in, line)) {
        if (header) {
            out += line + "\n";
            header = false;
            continue;
        }
        if (std::strtod(line.c_str(), nullptr) <= t + 0.5 * dt) out += line + "\n";  // rows are a step apart at least
    }
    in.close();
    write_file_atomically(file, out);
}

void HistoryWriter::open(const fs::path& dir, const run::Engine& engine, bool staged, bool resuming) {
    m_staged = staged;
    const fs::path file = dir / "history.csv";
    if (resuming) truncate_series(file, engine.time(), engine.dt());
    m_file.open(file, !resuming);
    if (resuming) return;
    std::vector<std::string> columns{"time"};
    for (const auto& e : engine.energy()) columns.push_back(e.name);
    columns.insert(columns.end(), {"mean_speed", "max_speed", "total_energy"});
    for (const auto& c : engine.counter_names()) columns.push_back(c);
    if (staged) columns.emplace_back("stage");
    m_file.append(fmt::format("{}\n", fmt::join(columns, ",")));
}

void HistoryWriter::write(const run::Engine& engine, int stage) {
    const double t = engine.time();
    if (t <= m_last_time) return;
    m_last_time = t;
    const run::ParticleView p = engine.bodies();  // a clump counts once
    double sum_speed = 0, max_speed = 0;
    for (std::size_t i = 0; i < p.count; ++i) {
        const double sp = norm(p.velocity[i]);
        sum_speed += sp;
        max_speed = std::max(max_speed, sp);
    }
    const double n = std::max<double>(1, static_cast<double>(p.count));
    std::vector<double> row{t};
    double total = 0;
    for (const auto& e : engine.energy()) {
        row.push_back(e.value);
        total += e.value;
    }
    row.insert(row.end(), {sum_speed / n, max_speed, total});
    for (double c : engine.counters()) row.push_back(c);
    if (m_staged) row.push_back(std::max(0, stage));
    m_file.append(csv_row(row));
}

void MonitorWriter::open(const fs::path& dir, const std::vector<scenario::MonitorSpec>& specs, const run::Scene& scene, const run::Engine& engine,
                         bool resuming) {
    m_fields = engine.monitor_fields();
    for (std::size_t k = 0; k < specs.size(); ++k) {
        Monitor m;
        m.name = specs[k].name;
        m.target = scene.monitors[k];  // resolved and checked by the build
        const fs::path file = dir / fmt::format("monitor_{}.csv", m.name);
        if (resuming) truncate_series(file, engine.time(), engine.dt());
        m.out.open(file, !resuming);
        if (!resuming) {
            std::vector<std::string> c{"time", "x", "y", "z", "vx", "vy", "vz", "speed", "dx", "dy", "dz", "wx", "wy", "wz", "fx", "fy", "fz"};
            if (m.target.group >= 0) c.insert(c.end(), {"max_speed", "max_displacement"});
            c.insert(c.end(), m_fields.begin(), m_fields.end());
            m.out.append(fmt::format("{}\n", fmt::join(c, ",")));
        }
        m_monitors.push_back(std::move(m));
    }
}

void MonitorWriter::write(const run::Engine& engine, bool force, std::vector<double>& next) {
    const double t = engine.time(), dt = engine.dt();
    // The particles and fields once for all monitors due now, and only then: called every step,
    // and on a device run reading them brings the state back from the device.
    run::ParticleView p;
    bool read = false;
    std::vector<run::Field> fields;
    for (std::size_t k = 0; k < m_monitors.size(); ++k) {
        Monitor& m = m_monitors[k];
        if (!force && t + 0.5 * dt < next[k]) continue;
        if (!read) {
            p = engine.bodies();  // a clump is one body: its centroid's motion, its members' mean fields
            for (const auto& name : m_fields) fields.push_back(engine.body_field(name));
            read = true;
        }
        next[k] = next_after(next[k] + m.target.every, m.target.every, t);
        auto spin = [&](std::size_t i) { return p.spin ? p.spin[i] : Vec3{}; };
        auto force_on = [&](std::size_t i) { return p.force ? p.force[i] : Vec3{}; };
        Vec3 x, v, d, w, f;
        std::vector<double> extra(fields.size(), 0.0);
        double max_speed = 0, max_displacement = 0;
        if (m.target.group < 0) {
            const std::int64_t found = engine.body_index_of(m.target.id);
            if (found < 0)
                throw std::logic_error(fmt::format("monitor \"{}\": particle {} is not in the model (the build checks every target)", m.name, m.target.id));
            const auto i = static_cast<std::size_t>(found);
            x = p.position[i];
            v = p.velocity[i];
            d = p.position[i] - p.initial_position[i];
            w = spin(i);
            f = force_on(i);
            for (std::size_t q = 0; q < fields.size(); ++q) extra[q] = fields[q].real[i];
        } else {
            double count = 0;
            for (std::size_t i = 0; i < p.count; ++i) {
                if (p.group[i] != m.target.group) continue;
                x += p.position[i];
                v += p.velocity[i];
                d += p.position[i] - p.initial_position[i];
                w += spin(i);
                f += force_on(i);
                max_speed = std::max(max_speed, norm(p.velocity[i]));
                max_displacement = std::max(max_displacement, norm(p.position[i] - p.initial_position[i]));
                for (std::size_t q = 0; q < fields.size(); ++q) extra[q] += fields[q].real[i];
                ++count;
            }
            if (count > 0) {
                x *= 1 / count;
                v *= 1 / count;
                d *= 1 / count;
                w *= 1 / count;
                f *= 1 / count;
                for (double& e : extra) e /= count;
            }
        }
        std::vector<double> row{t, x.x, x.y, x.z, v.x, v.y, v.z, norm(v), d.x, d.y, d.z, w.x, w.y, w.z, f.x, f.y, f.z};
        if (m.target.group >= 0) row.insert(row.end(), {max_speed, max_displacement});
        row.insert(row.end(), extra.begin(), extra.end());
        m.out.append(csv_row(row));
    }
}

void KinematicsWriter::open(const fs::path& dir, const run::Scene& scene, const run::Engine& engine, bool resuming) {
    m_groups = scene.group_names;
    const fs::path file = dir / "kinematics.csv";
    if (resuming) {
        truncate_series(file, engine.time(), engine.dt());
        m_last_time = engine.time();  // its rows are there (history rows are written at the same times)
    }
    m_file.open(file, !resuming);
    if (!resuming) m_file.append("time,group,particles,mean_speed,max_speed,x,y,z,mean_displacement,max_displacement,mass_kg,mean_speed_by_mass\n");
}

void KinematicsWriter::write(const run::Engine& engine) {
    const double t = engine.time();
    if (t <= m_last_time) return;
    m_last_time = t;
    const run::ParticleView p = engine.bodies();
    struct Sums {
        double count = 0, mass = 0, speed = 0, max_speed = 0, displacement = 0, max_displacement = 0;
        double mass_speed = 0;  // sum m |v|
        Vec3 moment;            // sum m x
    };
    std::vector<Sums> g(m_groups.size());
    for (std::size_t i = 0; i < p.count; ++i) {
        if (p.translation_fixed(i)) continue;
        Sums& s = g[static_cast<std::size_t>(p.group[i])];
        const double v = norm(p.velocity[i]), d = norm(p.position[i] - p.initial_position[i]);
        s.count += 1;
        s.mass += p.mass[i];
        s.moment += p.mass[i] * p.position[i];
        s.speed += v;
        s.mass_speed += p.mass[i] * v;
        s.max_speed = std::max(s.max_speed, v);
        s.displacement += d;
        s.max_displacement = std::max(s.max_displacement, d);
    }
    fmt::memory_buffer out;
    for (std::size_t k = 0; k < g.size(); ++k) {
        const Sums& s = g[k];
        if (s.count == 0) continue;  // a wall's group, or one of fixed particles
        const Vec3 c = (s.mass > 0 ? 1 / s.mass : 0.0) * s.moment;
        fmt::format_to(std::back_inserter(out), "{:.10g},{},{},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g}\n", t, m_groups[k],
                       static_cast<long long>(s.count), s.speed / s.count, s.max_speed, c.x, c.y, c.z, s.displacement / s.count, s.max_displacement,
                       s.mass, s.mass > 0 ? s.mass_speed / s.mass : 0.0);
    }
    m_file.append(fmt::to_string(out));
}

void ForceWriter::open(const fs::path& dir, const scenario::OutputSpec& spec, const run::Scene& scene, const run::Engine& engine, bool resuming) {
    m_gravity = scene.gravity;
    m_slope = spec.slope_angle && spec.slope_azimuth;
    if (m_slope) {
        m_sin = std::sin(*spec.slope_angle);
        m_cos = std::cos(*spec.slope_angle);
        // Azimuth clockwise from north (+y): east (+x) is 90 deg.
        m_downslope = Vec3{std::sin(*spec.slope_azimuth) * m_cos, std::cos(*spec.slope_azimuth) * m_cos, -m_sin};
    }
    const fs::path file = dir / "forces.csv";
    if (resuming) truncate_series(file, engine.time(), engine.dt());
    m_file.open(file, !resuming);
    if (!resuming)
        m_file.append(fmt::format("time,fx,fy,fz,fx_momentum,fy_momentum,fz_momentum{}\n", m_slope ? ",apparent_friction" : ""));
}

void ForceWriter::write(const run::Engine& engine, ForceSample& last) {
    const double t = engine.time();
    if (last.time >= 0 && t <= last.time) return;
    const run::ParticleView p = engine.bodies();  // a clump's mass, momentum and force are its own, not its members'
    double mass = 0;
    Vec3 momentum, net;  // of the free particles; net: the force on them now
    for (std::size_t i = 0; i < p.count; ++i) {
        if (p.translation_fixed(i)) continue;
        mass += p.mass[i];
        momentum += p.mass[i] * p.velocity[i];
        if (p.force) net += p.force[i];
    }
    const run::GroundLoad ground = engine.ground_load();
    Vec3 f, balance;
    if (last.time < 0) {
        f = ground.force;
        balance = mass * m_gravity - net;
    } else {
        const double span = t - last.time;
        f = (1 / span) * (ground.impulse - last.impulse);
        balance = mass * m_gravity - (1 / span) * (momentum - last.momentum);
    }
    std::vector<double> row{t, f.x, f.y, f.z, balance.x, balance.y, balance.z};
    if (m_slope) {
        // Eq. 2, mu = (sin theta - f / (m g)) / cos theta, with f the slope-parallel force on the
        // moving mass: its weight less what the ground takes, (m g - F) . s.
        const double g = norm(m_gravity);
        const double along = dot(mass * m_gravity - f, m_downslope);
        row.push_back(mass > 0 && g > 0 ? (m_sin - along / (mass * g)) / m_cos : 0.0);  // 0: no moving mass (a CSV of numbers throughout)
    }
    m_file.append(csv_row(row));
    last = {t, ground.impulse, momentum};
}

}  // namespace talus::io
