#include "talus/io/entrainment.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <map>
#include <numbers>

#include "talus/io/series.hpp"
#include "talus/io/table.hpp"

namespace talus::io {

namespace fs = std::filesystem;

namespace {

bool in(const std::vector<int>& groups, int g) { return std::find(groups.begin(), groups.end(), g) != groups.end(); }

double body_volume(double r, int dimension) { return dimension == 2 ? std::numbers::pi * r * r : 4.0 / 3.0 * std::numbers::pi * r * r * r; }

/// The inclination of the failed bed's front against the section's base. In layers 2 mean
/// radii thick, the front is where the layer is best split into failed bed behind and stable
/// bed ahead along the travel direction (the split that misplaces the fewest bodies, so that a
/// stray one on either side does not move it); a line fitted to the fronts over height,
/// s = a + b h, is at atan(1 / b) to the base. None with fewer than three layers that hold
/// failed bed behind stable bed.
std::optional<double> failure_surface(const run::ParticleView& p, const std::vector<char>& is_bed, const Vec3& point, const Vec3& along,
                                      double width, double failed_speed) {
    const Vec3 across = normalized(cross(along, Vec3{0, 0, 1})), up = normalized(cross(across, along));
    struct Body {
        double s, h;
        bool failed;
    };
    std::vector<Body> strip;
    double radius = 0;
    for (std::size_t i = 0; i < p.count; ++i) {
        if (!is_bed[i]) continue;
        const Vec3 d = p.position[i] - point;
        if (std::fabs(dot(d, across)) > 0.5 * width) continue;
        strip.push_back({dot(d, along), dot(d, up), norm(p.velocity[i]) > failed_speed});
        radius += p.radius[i];
    }
    if (strip.size() < 3) return std::nullopt;
    const double layer = 2 * radius / static_cast<double>(strip.size());
    double h0 = std::numeric_limits<double>::infinity();
    for (const Body& b : strip) h0 = std::min(h0, b.h);
    std::map<long, std::vector<std::pair<double, bool>>> layers;  // (s, failed) by layer
    for (const Body& b : strip) layers[static_cast<long>(std::floor((b.h - h0) / layer))].emplace_back(b.s, b.failed);
    double n = 0, sh = 0, ss = 0, shh = 0, shs = 0;
    for (auto& [k, bodies] : layers) {
        std::sort(bodies.begin(), bodies.end());
        // Split after body q: right = failed ones up to q plus stable ones after it.
        long stable_after = 0, failed_before = 0;
        for (const auto& b : bodies) stable_after += b.second ? 0 : 1;
        long best = -1, best_right = -1;
        for (std::size_t q = 0; q < bodies.size(); ++q) {
            if (bodies[q].second) {
                ++failed_before;
            } else {
                --stable_after;
            }
            if (bodies[q].second && stable_after > 0 && failed_before + stable_after > best_right) {
                best_right = failed_before + stable_after;
                best = static_cast<long>(q);
            }
        }
        if (best < 0) continue;  // no failed bed behind stable bed in this layer
        const double front = 0.5 * (bodies[static_cast<std::size_t>(best)].first + bodies[static_cast<std::size_t>(best) + 1].first);
        const double h = (static_cast<double>(k) + 0.5) * layer;
        n += 1;
        sh += h;
        ss += front;
        shh += h * h;
        shs += h * front;
    }
    if (n < 3) return std::nullopt;
    const double var = shh - sh * sh / n;
    if (!(var > 0)) return std::nullopt;
    const double b = (shs - sh * ss / n) / var;
    return std::atan2(1.0, b);
}

}  // namespace

EntrainmentRow entrainment_row(const run::Engine& engine, const scenario::EntrainmentSpec& spec, const std::vector<int>& bed,
                               const std::vector<int>& source, double threshold, int dimension) {
    const run::ParticleView p = engine.bodies();  // a block counts once, with its own mass and volume
    EntrainmentRow row;
    row.time = engine.time();
    std::vector<char> is_bed(p.count, 0);
    Vec3 momentum;
    double speed_sum = 0, source_count = 0;
    for (std::size_t i = 0; i < p.count; ++i) {
        const bool fixed = p.translation_fixed(i);
        if (in(bed, p.group[i])) {
            if (fixed) continue;
            is_bed[i] = 1;
            if (norm(p.position[i] - p.initial_position[i]) > threshold) {
                row.entrained_volume += body_volume(p.radius[i], dimension);
                row.entrained_mass += p.mass[i];
            }
        } else if (in(source, p.group[i])) {
            // A source moved as prescribed (a fixed body with a velocity: a blade, a piston)
            // pushes as the free one does; only a free one's mass counts towards amplification.
            if (!fixed) row.source_mass += p.mass[i];
            momentum += p.mass[i] * p.velocity[i];
            speed_sum += norm(p.velocity[i]);
            source_count += 1;
        }
    }
    row.amplification = row.source_mass > 0 ? (row.source_mass + row.entrained_mass) / row.source_mass : 1.0;
    row.direction = spec.direction ? *spec.direction : (norm(momentum) > 0 ? normalized(momentum) : Vec3{});
    if (norm(row.direction) > 0) {
        // A contact pushes the bed's trailing face where its normal lies within 45 deg of the
        // travel direction (either way), and drags its top otherwise (docs/analysis.md).
        const double cos45 = std::sqrt(0.5);
        for (const run::GroupContact& c : engine.contacts_between(source, bed)) {
            const double along = dot(c.force, row.direction);
            if (std::fabs(dot(c.normal, row.direction)) >= cos45)
                row.thrust += along;
            else
                row.shear += along;
        }
    }
    if (spec.section_point && (spec.failed_speed || source_count > 0)) {
        const double failed = spec.failed_speed.value_or(0.1 * speed_sum / source_count);
        double width = spec.section_width;
        if (!(width > 0)) {  // 4 mean bed radii
            double r = 0, count = 0;
            for (std::size_t i = 0; i < p.count; ++i)
                if (is_bed[i]) {
                    r += p.radius[i];
                    count += 1;
                }
            width = count > 0 ? 4 * r / count : 0;
        }
        if (failed > 0 && width > 0) row.failure_surface = failure_surface(p, is_bed, *spec.section_point, *spec.direction, width, failed);
    }
    return row;
}

void EntrainmentWriter::open(const fs::path& dir, const scenario::Scenario& sc, const run::Scene& scene, const run::Engine& engine, bool resuming) {
    if (!sc.entrainment) return;
    m_spec = sc.entrainment;
    m_dimension = sc.simulation.dimension;
    auto index = [&](const std::string& name) {
        return static_cast<int>(std::find(scene.group_names.begin(), scene.group_names.end(), name) - scene.group_names.begin());
    };
    m_bed.clear();
    m_source.clear();
    for (const auto& g : m_spec->bed) m_bed.push_back(index(g));
    for (const auto& g : m_spec->source) m_source.push_back(index(g));
    const run::ParticleView p = engine.bodies();
    double bed_radius = 0, bed_count = 0;
    for (std::size_t i = 0; i < p.count; ++i) {
        if (p.translation_fixed(i)) continue;
        if (in(m_bed, p.group[i])) {
            bed_radius += p.radius[i];
            bed_count += 1;
        } else if (m_spec->source.empty() && !in(m_source, p.group[i])) {
            m_source.push_back(p.group[i]);
        }
    }
    m_threshold = m_spec->threshold.value_or(bed_count > 0 ? 2 * bed_radius / bed_count : 0);
    const fs::path file = dir / "entrainment.csv";
    if (resuming) {
        truncate_series(file, engine.time(), engine.dt());
        m_last_time = engine.time();
    }
    m_file.open(file, !resuming);
    if (!resuming)
        m_file.append(
            "time,entrained_volume_m3,entrained_mass_kg,volume_amplification,thrust_N,shear_N,direction_x,direction_y,direction_z,"
            "failure_surface_deg\n");
}

void EntrainmentWriter::write(const run::Engine& engine) {
    if (!m_spec || engine.time() <= m_last_time) return;
    m_last_time = engine.time();
    const EntrainmentRow r = entrainment_row(engine, *m_spec, m_bed, m_source, m_threshold, m_dimension);
    m_file.append(fmt::format("{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.6g},{:.6g},{:.6g},{}\n", r.time, r.entrained_volume,
                              r.entrained_mass, r.amplification, r.thrust, r.shear, r.direction.x, r.direction.y, r.direction.z,
                              r.failure_surface ? fmt::format("{:.6g}", *r.failure_surface * 180 / std::numbers::pi) : std::string("nan")));
}

std::optional<Json> EntrainmentWriter::summary(const fs::path& dir) const {
    if (!m_spec) return std::nullopt;
    // The project's table reader; a row's failure surface may be "nan", which number() refuses.
    const io::TextTable t = io::read_text_table(dir / "entrainment.csv");
    const int time = t.column("time", true), thrust_col = t.column("thrust_N", true), shear_col = t.column("shear_N", true);
    const int surface_col = t.column("failure_surface_deg", true);
    struct Peak {
        double value = 0, time = 0;
    };
    Peak thrust, shear;
    std::optional<double> surface_at_thrust;
    for (std::size_t k = 0; k < t.rows.size(); ++k) {
        const double when = t.number(k, time), th = t.number(k, thrust_col), sh = t.number(k, shear_col);
        if (th > thrust.value) {
            thrust = {th, when};
            const double surface = std::strtod(t.rows[k][static_cast<std::size_t>(surface_col)].c_str(), nullptr);
            surface_at_thrust = std::isnan(surface) ? std::nullopt : std::optional<double>(surface);
        }
        if (sh > shear.value) shear = {sh, when};
    }
    Json j{{"file", "entrainment.csv"}, {"threshold_m", m_threshold}};
    if (!t.rows.empty()) {
        const std::size_t k = t.rows.size() - 1;
        j["entrained_volume_m3"] = t.number(k, t.column("entrained_volume_m3", true));
        j["entrained_mass_kg"] = t.number(k, t.column("entrained_mass_kg", true));
        j["volume_amplification"] = t.number(k, t.column("volume_amplification", true));
    }
    j["peak_thrust_N"] = thrust.value;
    j["time_of_peak_thrust_s"] = thrust.time;
    j["peak_shear_N"] = shear.value;
    j["time_of_peak_shear_s"] = shear.time;
    if (surface_at_thrust) j["failure_surface_deg_at_peak_thrust"] = *surface_at_thrust;
    return j;
}

}  // namespace talus::io
