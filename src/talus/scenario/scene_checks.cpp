// What the build checks and derives once the scene is known: its size against memory and
// simulation.max_particles, the output intervals against the step, the monitors' targets.
#include "talus/scenario/scene_checks.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <limits>
#include <spdlog/spdlog.h>

#include "talus/core/error.hpp"
#include "talus/core/resources.hpp"
#include "talus/scenario/fill.hpp"

namespace talus::scenario {

namespace {

Real at_least(Real every, Real dt, const std::string& key) {
    if (every >= dt) return every;
    spdlog::warn("{} = {:.4g} s is below the time step {:.4g} s: written every step instead", key, every, dt);
    return dt;
}

}  // namespace

void check_scene_size(const Scenario& sc, const std::vector<Region>& regions) {
    double total = static_cast<double>(sc.particles.size()), largest = -1;
    std::size_t worst = 0;
    for (std::size_t bi = 0; bi < regions.size(); ++bi) {
        const double n = estimated_particle_count(sc.bodies[bi].fill, regions[bi]);
        total += n;
        if (n > largest) {
            largest = n;
            worst = bi;
        }
    }
    const double memory = static_cast<double>(available_memory_bytes()), needed = total * bytes_per_particle;
    const bool too_many = total > static_cast<double>(sc.simulation.max_particles), too_large = memory > 0 && needed > memory;
    if (!too_many && !too_large) return;
    std::string key = fmt::format("body[{}].fill", worst);  // at the key that sets the particles' size, as given
    for (const char* k : {"count", "spacing", "radius", "radius_min"})
        if (sc.positions.count(fmt::format("{}.{}", key, k))) {
            key += fmt::format(".{}", k);
            break;
        }
    const std::string limit = too_large ? fmt::format("more than the {} of memory available", format_bytes(memory))
                                        : fmt::format("more than simulation.max_particles = {}", sc.simulation.max_particles);
    throw InputError(
        sc.locate(key, fmt::format("body \"{}\" would be filled with about {:.3g} particles ({:.3g} in the scene, about {} at {} each), {}; "
                                   "expected larger particles or a smaller body{}",
                                   sc.bodies[worst].name, largest, total, format_bytes(needed), format_bytes(bytes_per_particle), limit,
                                   too_large ? "" : ", or a larger simulation.max_particles")));
}

OutputIntervals output_intervals(const Scenario& sc, Real dt) {
    OutputIntervals o;
    o.frame = at_least(sc.output.every > 0 ? sc.output.every : sc.simulation.duration / 20, dt, "output.every");
    o.history = sc.output.history_every ? at_least(*sc.output.history_every, dt, "output.history_every") : o.frame;
    o.forces = sc.output.forces_every ? at_least(*sc.output.forces_every, dt, "output.forces_every") : o.history;
    o.checkpoint = sc.checkpoint.every > 0 ? at_least(sc.checkpoint.every, dt, "checkpoint.every") : 0;
    return o;
}

std::vector<MonitorTarget> monitor_targets(const Scenario& sc, const run::Scene& scene, const run::ParticleView& p, Real dt) {
    auto group_index = [&](const std::string& name) {
        const auto it = std::find(scene.group_names.begin(), scene.group_names.end(), name);
        const int g = it == scene.group_names.end() ? -1 : static_cast<int>(it - scene.group_names.begin());
        return std::find(p.group, p.group + p.count, g) == p.group + p.count ? -1 : g;  // -1: no particle in it (a wall's group)
    };
    std::vector<MonitorTarget> out;
    for (std::size_t k = 0; k < sc.monitors.size(); ++k) {
        const MonitorSpec& m = sc.monitors[k];
        MonitorTarget t;
        if (m.id) {
            t.id = *m.id;
            if (t.id >= static_cast<std::int64_t>(p.count))
                throw InputError(sc.locate(fmt::format("monitor[{}].target.id", k),
                                           fmt::format("{} is not a particle id; the scene has particles 0..{}", t.id, p.count - 1)));
        } else if (m.near) {
            const int group = m.group ? group_index(*m.group) : -1;
            if (m.group && group < 0)
                throw InputError(
                    sc.locate(fmt::format("monitor[{}].target.group", k), fmt::format("group \"{}\" has no particle to monitor", *m.group)));
            // The particle nearest the point at the start of the run (by initial position, so a
            // resumed run picks the same one).
            double best = std::numeric_limits<double>::infinity();
            for (std::size_t i = 0; i < p.count; ++i) {
                if (group >= 0 && p.group[i] != group) continue;
                const double d = norm2(p.initial_position[i] - *m.near);
                if (d < best || (d == best && p.id[i] < t.id)) {
                    best = d;
                    t.id = p.id[i];
                }
            }
        } else {
            t.group = group_index(*m.group);
            if (t.group < 0)
                throw InputError(
                    sc.locate(fmt::format("monitor[{}].target.group", k),
                              fmt::format("group \"{}\" has no particle to monitor (a wall's or the terrain's group has none)", *m.group)));
        }
        t.every = m.every > 0 ? at_least(m.every, dt, fmt::format("monitor[{}].every", k)) : scene.intervals.history;
        out.push_back(t);
    }
    return out;
}

}  // namespace talus::scenario
