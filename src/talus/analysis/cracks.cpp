#include "talus/analysis/cracks.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "talus/core/error.hpp"
#include "talus/dem/parallel_bond.hpp"
#include "talus/geometry/cell_list.hpp"

namespace talus::analysis {

Json to_json(const CrackReport& report, const CrackOptions& opt) {
    auto xyz = [](const Vec3& v) { return Json::array({v.x, v.y, v.z}); };
    Json cracks = Json::array();
    for (const auto& c : report.cracks)
        cracks.push_back({{"formed_at", c.formed_at},
                          {"started_at", c.started_at},
                          {"breaks", c.breaks},
                          {"length_m", c.length},
                          {"centroid", xyz(c.centroid)},
                          {"dip_deg", c.dip_deg},
                          {"end_a", xyz(c.end_a)},
                          {"end_b", xyz(c.end_b)}});
    return {{"breaks", report.events},
            {"microcracks", report.isolated},
            {"link_distance_m", opt.link_distance},
            {"min_length_m", opt.min_length},
            {"cracks", cracks}};
}

namespace {

struct Cluster {
    Vec3 lo, hi;  // bounding box of its breaks
    Real started_at = 0;
    Real formed_at = -1;  // < 0: not (yet) a crack
    std::size_t breaks = 0;
};

Real diagonal(const Cluster& c) { return norm(c.hi - c.lo); }

}  // namespace

CrackReport find_cracks(const std::vector<dem::BondBreak>& all, const CrackOptions& opt) {
    if (!(opt.link_distance > 0)) throw std::invalid_argument("the crack link distance must be > 0 m");
    if (!(opt.min_length > 0)) throw std::invalid_argument("the minimum crack length must be > 0 m");
    std::vector<const dem::BondBreak*> events;
    for (const auto& b : all) {
        const bool tension = b.mode == static_cast<int>(dem::ParallelBond::Break::tension);
        if ((tension ? opt.tension : opt.shear) && b.time >= opt.after) events.push_back(&b);
    }
    std::stable_sort(events.begin(), events.end(), [](const auto* a, const auto* b) { return a->time < b->time; });
    const std::size_t n = events.size();
    std::vector<std::size_t> parent(n);
    std::iota(parent.begin(), parent.end(), 0);
    auto root = [&](std::size_t a) {
        while (parent[a] != a) a = parent[a] = parent[parent[a]];
        return a;
    };
    std::vector<Cluster> cluster(n);
    // Events by cell, cells at least the link distance wide: a neighbour within it of an event
    // is in the cells around the event's. Each event links to the earlier ones.
    const Real h = opt.link_distance;
    constexpr Real inf = std::numeric_limits<Real>::infinity();
    Vec3 lo{inf, inf, inf}, hi{-inf, -inf, -inf};
    for (const auto* b : events)
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], b->position[a]);
            hi[a] = std::max(hi[a], b->position[a]);
        }
    geometry::CellList grid(geometry::grid_for_points(lo, hi, h, n));
    grid.file_points(n, [&](std::size_t e) { return events[e]->position; });
    for (std::size_t e = 0; e < n; ++e) {
        const Vec3& x = events[e]->position;
        const Real t = events[e]->time;
        cluster[e] = {x, x, t, -1, 1};
        auto merge = [&](std::size_t other) {
            std::size_t a = root(e), b = root(other);
            if (a == b) return;
            if (b < a) std::swap(a, b);  // the older cluster's root stays
            Cluster& ca = cluster[a];
            const Cluster& cb = cluster[b];
            ca.lo = {std::min(ca.lo.x, cb.lo.x), std::min(ca.lo.y, cb.lo.y), std::min(ca.lo.z, cb.lo.z)};
            ca.hi = {std::max(ca.hi.x, cb.hi.x), std::max(ca.hi.y, cb.hi.y), std::max(ca.hi.z, cb.hi.z)};
            ca.started_at = std::min(ca.started_at, cb.started_at);
            if (cb.formed_at >= 0 && (ca.formed_at < 0 || cb.formed_at < ca.formed_at)) ca.formed_at = cb.formed_at;
            ca.breaks += cb.breaks;
            parent[b] = a;
        };
        grid.for_each_near(x, [&](std::int32_t other) {
            const auto o = static_cast<std::size_t>(other);
            if (o < e && norm2(events[o]->position - x) <= h * h) merge(o);
        });
        Cluster& now = cluster[root(e)];
        if (now.formed_at < 0 && diagonal(now) >= opt.min_length) now.formed_at = t;
    }
    // Each crack's shape from its breaks: centroid, principal direction, and the ends along it.
    std::map<std::size_t, std::vector<std::size_t>> members;  // by root: a fixed order
    CrackReport report;
    report.events = n;
    for (std::size_t e = 0; e < n; ++e) {
        const std::size_t r = root(e);
        if (cluster[r].formed_at >= 0)
            members[r].push_back(e);
        else if (r == e)
            ++report.isolated;
    }
    for (const auto& [r, list] : members) {
        const Cluster& cl = cluster[r];
        Crack crack;
        crack.formed_at = cl.formed_at;
        crack.started_at = cl.started_at;
        crack.breaks = cl.breaks;
        crack.length = diagonal(cl);
        for (std::size_t e : list) crack.centroid += events[e]->position;
        crack.centroid = (1 / static_cast<Real>(list.size())) * crack.centroid;
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (std::size_t e : list) {
            const Vec3 d = events[e]->position - crack.centroid;
            const Eigen::Vector3d v(d.x, d.y, d.z);
            cov += v * v.transpose();
        }
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
        const Eigen::Vector3d axis = eig.eigenvectors().col(2);  // the largest eigenvalue's
        crack.direction = {axis.x(), axis.y(), axis.z()};
        if (crack.direction.z < 0 || (crack.direction.z == 0 && crack.direction.x < 0)) crack.direction = -1.0 * crack.direction;  // upward
        crack.dip_deg = std::asin(std::min<Real>(1, crack.direction.z)) * 180 / std::numbers::pi;
        Real smin = 0, smax = 0;
        crack.end_a = crack.end_b = crack.centroid;
        for (std::size_t e : list) {
            const Real s = dot(events[e]->position - crack.centroid, crack.direction);
            if (s < smin) smin = s, crack.end_a = events[e]->position;
            if (s > smax) smax = s, crack.end_b = events[e]->position;
        }
        report.cracks.push_back(crack);
    }
    std::stable_sort(report.cracks.begin(), report.cracks.end(), [](const Crack& a, const Crack& b) {
        return a.formed_at != b.formed_at ? a.formed_at < b.formed_at : a.started_at < b.started_at;
    });
    return report;
}

}  // namespace talus::analysis

namespace talus::analysis {

std::vector<dem::BondBreak> read_bond_breaks(const std::string& file) {
    std::ifstream in(file);
    if (!in) throw InputError(Diagnostic{file, 0, 0, "", "cannot read it (a run with bonds writes bond_breaks.csv in its output directory)"});
    std::vector<dem::BondBreak> out;
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
        ++number;
        if (number == 1) {
            if (line.rfind("time,x,y,z,mode", 0) != 0) throw InputError(Diagnostic{file, 1, 0, "", "expected the header time,x,y,z,mode,id_i,id_j"});
            continue;
        }
        if (line.empty()) continue;
        std::vector<std::string> f;
        std::stringstream ss(line);
        for (std::string v; std::getline(ss, v, ',');) f.push_back(v);
        dem::BondBreak b;
        try {
            if (f.size() != 7) throw std::invalid_argument("fields");
            b.time = std::stod(f[0]);
            b.position = {std::stod(f[1]), std::stod(f[2]), std::stod(f[3])};
            if (f[4] != "tension" && f[4] != "shear") throw std::invalid_argument("mode");
            b.mode = static_cast<int>(f[4] == "tension" ? dem::ParallelBond::Break::tension : dem::ParallelBond::Break::shear);
            b.id_i = std::stoll(f[5]);
            b.id_j = std::stoll(f[6]);
        } catch (const std::exception&) {
            throw InputError(Diagnostic{file, number, 0, "", fmt::format("\"{}\": expected time,x,y,z,tension|shear,id_i,id_j", line)});
        }
        out.push_back(b);
    }
    return out;
}

double mean_radius_of_run(const std::filesystem::path& dir) {
    const std::filesystem::path table = dir / "final_particles.csv";
    std::ifstream in(table);
    if (!in)
        throw InputError(
            Diagnostic{table.string(), 0, 0, "--link, --min-length", "the defaults need the run's final_particles.csv; give both lengths instead"});
    std::string line;
    std::getline(in, line);
    const auto header_ok = line.rfind("id,x,y,z,vx,vy,vz,radius", 0) == 0;
    if (!header_ok) throw InputError(Diagnostic{table.string(), 1, 1, "", "expected the header id,x,y,z,vx,vy,vz,radius,..."});
    double sum = 0;
    std::size_t count = 0;
    for (int number = 2; std::getline(in, line); ++number) {
        std::stringstream ss(line);
        std::string v;
        for (int k = 0; k <= 7 && std::getline(ss, v, ','); ++k) {}
        char* end = nullptr;
        const double r = std::strtod(v.c_str(), &end);
        if (end == v.c_str() || !(r > 0))
            throw InputError(Diagnostic{table.string(), number, 1, "", fmt::format("\"{}\": expected a radius > 0 in the 8th column", v)});
        sum += r;
        ++count;
    }
    if (count == 0) throw InputError(Diagnostic{table.string(), 2, 0, "", "no particles"});
    return sum / static_cast<double>(count);
}

}  // namespace talus::analysis
