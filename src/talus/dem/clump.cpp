#include "talus/dem/clump.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

namespace talus::dem {

namespace {

void check_members(const std::vector<ClumpMember>& members) {
    if (members.empty()) throw std::invalid_argument("a clump needs at least one member sphere");
    for (std::size_t k = 0; k < members.size(); ++k) {
        const ClumpMember& m = members[k];
        if (!(m.radius > 0) || !std::isfinite(m.radius) || !std::isfinite(m.centre.x + m.centre.y + m.centre.z))
            throw std::invalid_argument(fmt::format("clump member {}: expected a finite centre and a radius > 0, got radius {}", k + 1, m.radius));
    }
}

/// The principal moments and axes from u.inertia.
void principal_axes(UnionProperties& u) {
    Eigen::Matrix3d tensor;
    tensor << u.inertia[0], u.inertia[3], u.inertia[4], u.inertia[3], u.inertia[1], u.inertia[5], u.inertia[4], u.inertia[5], u.inertia[2];
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(tensor);
    Eigen::Matrix3d axes = eigen.eigenvectors();  // columns: the principal axes, ascending moments
    if (axes.determinant() < 0) axes.col(2) = -axes.col(2);  // a rotation, not a reflection
    const Eigen::Quaterniond q(axes);
    u.principal_moments = {eigen.eigenvalues()[0], eigen.eigenvalues()[1], eigen.eigenvalues()[2]};
    u.orientation = Quaternion{q.w(), q.x(), q.y(), q.z()}.normalized();
}

}  // namespace

UnionProperties union_properties(const std::vector<ClumpMember>& members, int columns) {
    check_members(members);
    Vec3 lo = members[0].centre, hi = members[0].centre;
    for (const ClumpMember& m : members) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], m.centre[a] - m.radius);
            hi[a] = std::max(hi[a], m.centre[a] + m.radius);
        }
    }
    columns = std::max(columns, 8);
    // Coordinates from the box's centre, so that the sums do not cancel.
    const Vec3 mid = 0.5 * (lo + hi);
    const Real h = std::max(hi.x - lo.x, hi.y - lo.y) / columns, area = h * h;
    const int nx = static_cast<int>(std::ceil((hi.x - lo.x) / h - 1e-9)), ny = static_cast<int>(std::ceil((hi.y - lo.y) / h - 1e-9));
    const Real x0 = -0.5 * nx * h, y0 = -0.5 * ny * h;  // the grid, centred on the box

    // Members by their x range, swept row by row.
    std::vector<std::size_t> by_x(members.size());
    for (std::size_t k = 0; k < members.size(); ++k) by_x[k] = k;
    std::sort(by_x.begin(), by_x.end(), [&](std::size_t a, std::size_t b) { return members[a].centre.x - members[a].radius < members[b].centre.x - members[b].radius; });

    Real v = 0, sx = 0, sy = 0, sz = 0, sxx = 0, syy = 0, szz = 0, sxy = 0, sxz = 0, syz = 0;
    std::vector<std::vector<std::pair<Real, Real>>> chords(static_cast<std::size_t>(ny));
    std::vector<std::size_t> active;
    std::size_t next = 0;
    for (int i = 0; i < nx; ++i) {
        const Real x = x0 + (i + 0.5) * h, gx = x + mid.x;
        while (next < by_x.size() && members[by_x[next]].centre.x - members[by_x[next]].radius <= gx) active.push_back(by_x[next++]);
        std::erase_if(active, [&](std::size_t k) { return members[k].centre.x + members[k].radius < gx; });
        for (auto& c : chords) c.clear();
        for (const std::size_t k : active) {
            const ClumpMember& m = members[k];
            const Real dx = gx - m.centre.x, w2 = m.radius * m.radius - dx * dx;
            if (w2 <= 0) continue;
            const Real w = std::sqrt(w2), cy = m.centre.y - mid.y;
            const int j0 = std::max(0, static_cast<int>(std::floor((cy - w - y0) / h - 0.5))),
                      j1 = std::min(ny - 1, static_cast<int>(std::ceil((cy + w - y0) / h - 0.5)));
            for (int j = j0; j <= j1; ++j) {
                const Real dy = y0 + (j + 0.5) * h - cy, s2 = w2 - dy * dy;
                if (s2 <= 0) continue;
                const Real s = std::sqrt(s2), cz = m.centre.z - mid.z;
                chords[static_cast<std::size_t>(j)].emplace_back(cz - s, cz + s);
            }
        }
        for (int j = 0; j < ny; ++j) {
            auto& c = chords[static_cast<std::size_t>(j)];
            if (c.empty()) continue;
            std::sort(c.begin(), c.end());
            // The union of the chords: merged intervals; 1, z and z^2 integrated exactly along them.
            Real length = 0, z1 = 0, z2 = 0;
            Real a = c[0].first, b = c[0].second;
            auto close = [&] {
                length += b - a;
                z1 += 0.5 * (b * b - a * a);
                z2 += (b * b * b - a * a * a) / 3;
            };
            for (std::size_t q = 1; q < c.size(); ++q) {
                if (c[q].first > b) {
                    close();
                    a = c[q].first;
                    b = c[q].second;
                } else {
                    b = std::max(b, c[q].second);
                }
            }
            close();
            const Real y = y0 + (j + 0.5) * h;
            v += area * length;
            sx += area * x * length;
            sy += area * y * length;
            sz += area * z1;
            sxx += area * (x * x + h * h / 12) * length;
            syy += area * (y * y + h * h / 12) * length;
            szz += area * z2;
            sxy += area * x * y * length;
            sxz += area * x * z1;
            syz += area * y * z1;
        }
    }
    UnionProperties u;
    u.volume = v;
    const Vec3 c{sx / v, sy / v, sz / v};
    u.centroid = mid + c;
    // Second moments about the centroid, then the inertia tensor's entries.
    const Real mxx = sxx - v * c.x * c.x, myy = syy - v * c.y * c.y, mzz = szz - v * c.z * c.z;
    const Real mxy = sxy - v * c.x * c.y, mxz = sxz - v * c.x * c.z, myz = syz - v * c.y * c.z;
    u.inertia = {myy + mzz, mxx + mzz, mxx + myy, -mxy, -mxz, -myz};

    principal_axes(u);
    return u;
}

UnionProperties clump_properties(const std::vector<ClumpMember>& members) {
    check_members(members);
    // Overlaps, by a sweep along x (a block has hundreds of members).
    std::vector<std::size_t> by_x(members.size());
    for (std::size_t k = 0; k < members.size(); ++k) by_x[k] = k;
    std::sort(by_x.begin(), by_x.end(), [&](std::size_t a, std::size_t b) { return members[a].centre.x < members[b].centre.x; });
    Real r_max = 0;
    for (const ClumpMember& m : members) r_max = std::max(r_max, m.radius);
    for (std::size_t a = 0; a < by_x.size(); ++a) {
        const ClumpMember& p = members[by_x[a]];
        for (std::size_t b = a + 1; b < by_x.size() && members[by_x[b]].centre.x - p.centre.x < p.radius + r_max; ++b) {
            const ClumpMember& q = members[by_x[b]];
            const Real reach = p.radius + q.radius;
            // Touching counts as apart, within round-off of a lattice's spacing.
            if (norm2(p.centre - q.centre) < reach * reach * (1 - 1e-9)) return union_properties(members);
        }
    }
    UnionProperties u;
    Vec3 moment;
    for (const ClumpMember& m : members) {
        const Real v = 4.0 / 3.0 * std::numbers::pi * m.radius * m.radius * m.radius;
        u.volume += v;
        moment += v * m.centre;
    }
    u.centroid = (1 / u.volume) * moment;
    for (const ClumpMember& m : members) {
        const Real v = 4.0 / 3.0 * std::numbers::pi * m.radius * m.radius * m.radius, own = 0.4 * v * m.radius * m.radius;
        const Vec3 d = m.centre - u.centroid;
        u.inertia[0] += own + v * (d.y * d.y + d.z * d.z);
        u.inertia[1] += own + v * (d.x * d.x + d.z * d.z);
        u.inertia[2] += own + v * (d.x * d.x + d.y * d.y);
        u.inertia[3] -= v * d.x * d.y;
        u.inertia[4] -= v * d.x * d.z;
        u.inertia[5] -= v * d.y * d.z;
    }
    principal_axes(u);
    return u;
}

}  // namespace talus::dem
