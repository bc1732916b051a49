#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "talus/core/vec3.hpp"

namespace talus::scenario {

/// A dense cell grid over a box, cells at least `cell` wide: neighbour queries for fills and
/// for finding the pairs to bond (points outside the box fall in its border cells).
class SphereGrid {
public:
    SphereGrid(Vec3 lo, Vec3 hi, Real cell, int dim, std::size_t expected) : m_lo(lo), m_dim(dim) {
        // Widen the cells when the box is much larger than the particles need (thin bodies).
        const Vec3 e = hi - lo;
        const double cap = 8.0 * static_cast<double>(expected) + 1e6;
        for (;;) {
            m_cell = cell;
            for (int a = 0; a < 3; ++a) m_n[a] = (dim == 2 && a == 1) ? 1 : std::max(1, static_cast<int>(std::ceil(e[a] / cell)));
            if (static_cast<double>(m_n[0]) * m_n[1] * m_n[2] <= cap) break;
            cell *= 1.25;
        }
        m_head.assign(static_cast<std::size_t>(m_n[0]) * m_n[1] * m_n[2], -1);
    }
    /// Files points 0..n-1, point i at position(i).
    template <class F>
    void build(std::size_t n, F&& position) {
        std::fill(m_head.begin(), m_head.end(), -1);
        m_next.assign(n, -1);
        for (std::size_t i = 0; i < n; ++i) {
            const auto c = cell_of(position(i));
            m_next[i] = m_head[c];
            m_head[c] = static_cast<std::int32_t>(i);
        }
    }
    /// f(j) for every point in the cells around p.
    template <class F>
    void near(const Vec3& p, F&& f) const {
        int c[3];
        index(p, c);
        const int dj = m_dim == 2 ? 0 : 1;
        for (int k = std::max(0, c[2] - 1); k <= std::min(m_n[2] - 1, c[2] + 1); ++k)
            for (int j = std::max(0, c[1] - dj); j <= std::min(m_n[1] - 1, c[1] + dj); ++j)
                for (int i = std::max(0, c[0] - 1); i <= std::min(m_n[0] - 1, c[0] + 1); ++i)
                    for (std::int32_t q = m_head[(static_cast<std::size_t>(k) * m_n[1] + j) * m_n[0] + i]; q >= 0;
                         q = m_next[static_cast<std::size_t>(q)])
                        f(static_cast<std::size_t>(q));
    }

private:
    void index(const Vec3& p, int c[3]) const {
        for (int a = 0; a < 3; ++a)
            c[a] = static_cast<int>(std::clamp<Real>(std::floor((p[a] - m_lo[a]) / m_cell), 0, m_n[a] - 1));  // clamped before the cast
    }
    std::size_t cell_of(const Vec3& p) const {
        int c[3];
        index(p, c);
        return (static_cast<std::size_t>(c[2]) * m_n[1] + c[1]) * m_n[0] + c[0];
    }
    Vec3 m_lo;
    int m_dim;
    Real m_cell = 1;
    int m_n[3] = {1, 1, 1};
    std::vector<std::int32_t> m_head, m_next;
};

}  // namespace talus::scenario
