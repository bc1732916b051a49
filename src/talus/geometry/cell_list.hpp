#pragma once
// The cell grid every neighbour search in talus shares: the DEM neighbour list, the fills and the
// bond finder, the crack finder, and the mesh walls' broad phase. Cells are cubes at least a
// search range wide, so that whatever lies within range of a point is in the 27 cells around
// its own (9 in a 2D scene, which has one cell across y). A box that is huge next to the range
// gets wider cells rather than billions of them (max_cells).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "talus/backend/backend.hpp"
#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"

namespace talus::geometry {

class CellGrid {
public:
    CellGrid() = default;
    /// Cells over [lo, hi], at least `min_cell` wide, widened by the factor `growth` until there
    /// are at most `max_cells` of them. dimension 2: one cell across y (disks in the x-z plane).
    CellGrid(const Vec3& lo, const Vec3& hi, Real min_cell, double max_cells, Real growth, int dimension = 3) : m_lo(lo) {
        const Vec3 extent = hi - lo;
        for (Real cell = min_cell > 0 ? min_cell : 1;; cell *= growth) {
            m_cell = cell;
            for (int a = 0; a < 3; ++a)
                m_n[a] = (dimension == 2 && a == 1) ? 1 : std::max(1, static_cast<int>(std::ceil(std::max<Real>(extent[a], 0) / cell)));
            if (static_cast<double>(m_n[0]) * m_n[1] * m_n[2] <= max_cells) break;
        }
    }

    TALUS_HD Real cell_size() const { return m_cell; }
    TALUS_HD int cells_along(int axis) const { return m_n[axis]; }
    TALUS_HD std::size_t cell_count() const { return static_cast<std::size_t>(m_n[0]) * m_n[1] * m_n[2]; }

    /// The cell coordinate of x along an axis; points outside the box fall in its border cells
    /// (clamped before the cast, so that far-away points are safe; x must be finite).
    TALUS_HD int coordinate(int axis, Real x) const { return static_cast<int>(std::clamp<Real>(std::floor((x - m_lo[axis]) / m_cell), 0, m_n[axis] - 1)); }
    TALUS_HD std::array<int, 3> coordinates(const Vec3& p) const { return {coordinate(0, p.x), coordinate(1, p.y), coordinate(2, p.z)}; }
    TALUS_HD std::array<int, 3> coordinates(std::size_t index) const {
        const auto nx = static_cast<std::size_t>(m_n[0]), ny = static_cast<std::size_t>(m_n[1]);
        return {static_cast<int>(index % nx), static_cast<int>((index / nx) % ny), static_cast<int>(index / (nx * ny))};
    }
    /// Cells are numbered x fastest, then y, then z.
    TALUS_HD std::size_t index(int i, int j, int k) const { return (static_cast<std::size_t>(k) * m_n[1] + static_cast<std::size_t>(j)) * m_n[0] + i; }
    TALUS_HD std::size_t index(const std::array<int, 3>& c) const { return index(c[0], c[1], c[2]); }
    TALUS_HD std::size_t index_of(const Vec3& p) const { return index(coordinates(p)); }

private:
    Vec3 m_lo;
    Real m_cell = 1;
    int m_n[3] = {1, 1, 1};
};

/// A grid for searches among `count` points within `range` of each other, the range included:
/// cells a little wider than `range` (two points exactly `range` apart, as touching spheres of a
/// lattice, may otherwise fall two cells apart by rounding), widened until there are at most 8 a
/// point (or a million, so that small sets keep fine cells).
inline CellGrid grid_for_points(const Vec3& lo, const Vec3& hi, Real range, std::size_t count, int dimension = 3) {
    return CellGrid(lo, hi, range * (1 + 1e-6), 8.0 * static_cast<double>(count) + 1e6, 1.25, dimension);
}

/// A cell list as kernels read it (plain pointers): cell c holds items[start[c], start[c + 1]).
struct CellView {
    CellGrid grid;
    const std::int32_t* start;
    const std::int32_t* items;

    /// f(item) for the items of cells lo..hi (coordinates, inclusive, clamped into the grid), z
    /// slowest, x fastest: a row's cells are contiguous, so each row is one run of slots.
    template <class F>
    TALUS_HD void for_each_in_cells(std::array<int, 3> lo, std::array<int, 3> hi, F&& f) const {
        for (int a = 0; a < 3; ++a) {
            lo[a] = lo[a] > 0 ? lo[a] : 0;
            hi[a] = hi[a] < grid.cells_along(a) - 1 ? hi[a] : grid.cells_along(a) - 1;
        }
        if (lo[0] > hi[0]) return;
        for (int k = lo[2]; k <= hi[2]; ++k)
            for (int j = lo[1]; j <= hi[1]; ++j) {
                const std::int32_t s0 = start[grid.index(lo[0], j, k)], s1 = start[grid.index(hi[0], j, k) + 1];
                for (std::int32_t s = s0; s < s1; ++s) f(items[s]);
            }
    }
    /// f(item) for the items of the cells around cell c (its own and its neighbours).
    template <class F>
    TALUS_HD void for_each_around(const std::array<int, 3>& c, F&& f) const {
        for_each_in_cells({c[0] - 1, c[1] - 1, c[2] - 1}, {c[0] + 1, c[1] + 1, c[2] + 1}, f);
    }
};

/// The first slot of every cell from the items' cells in sorted order: run for i in [0, n],
/// it sets start[c] = i for the cells c that begin at sorted slot i (empty cells included), and
/// start[cells] = n.
struct CellStarts {
    const std::int32_t* sorted_cell;
    std::size_t n, cells;
    std::int32_t* start;
    TALUS_HD void operator()(std::size_t i) const {
        const std::size_t first = i == 0 ? 0 : static_cast<std::size_t>(sorted_cell[i - 1]) + 1;
        const std::size_t last = i == n ? cells : static_cast<std::size_t>(sorted_cell[i]);
        for (std::size_t c = first; c <= last; ++c) start[c] = static_cast<std::int32_t>(i);
    }
};

/// Items filed by cell in compressed rows: cell c holds items()[starts()[c], starts()[c + 1]),
/// in the order they were filed.
class CellList {
public:
    CellList() = default;
    explicit CellList(const CellGrid& grid) : m_grid(grid) {}
    const CellGrid& grid() const { return m_grid; }
    void set_grid(const CellGrid& grid) { m_grid = grid; }
    CellView view() const { return {m_grid, m_start.data(), m_items.data()}; }

    /// Files items 0..n-1, item i in cell cell_of(i) (a cell index), by a stable sort on the
    /// cells (backend::sort_by_key): within a cell in increasing i. sorted_cells() are then the
    /// items' cells in their new order. cell_of(i) == grid().cell_count() leaves item i out of
    /// every cell (it sorts after the last one, and start[cells] counts only those filed).
    template <class Policy, class CellOf>
    void file(const Policy& exec, std::size_t n, CellOf&& cell_of) {
        const std::size_t cells = m_grid.cell_count();
        m_sorted_cell.resize(n);
        m_items.resize(n);
        backend::for_each(exec, n, [&](std::size_t i) {
            m_sorted_cell[i] = static_cast<std::int32_t>(cell_of(i));
            m_items[i] = static_cast<std::int32_t>(i);
        });
        backend::sort_by_key(exec, m_sorted_cell.data(), m_items.data(), n, static_cast<std::int32_t>(cells + 1));
        m_start.resize(cells + 1);
        backend::for_each(exec, n + 1, CellStarts{m_sorted_cell.data(), n, cells, m_start.data()});
    }
    template <class CellOf>
    void file(std::size_t n, CellOf&& cell_of) {
        file(backend::Serial{}, n, cell_of);
    }
    /// Files points 0..n-1, point i at position(i).
    template <class Position>
    void file_points(std::size_t n, Position&& position) {
        file(n, [&](std::size_t i) { return m_grid.index_of(position(i)); });
    }
    /// Files items 0..n-1 in every cell that their box meets: box(i) gives {lo, hi}.
    template <class Box>
    void file_boxes(std::size_t n, Box&& box) {
        const std::size_t cells = m_grid.cell_count();
        m_start.assign(cells + 1, 0);
        for (int pass = 0; pass < 2; ++pass) {  // count, then place
            if (pass == 1) {
                for (std::size_t c = 0; c < cells; ++c) m_start[c + 1] += m_start[c];
                m_items.assign(static_cast<std::size_t>(m_start.back()), 0);
                m_fill.assign(m_start.begin(), m_start.end() - 1);
            }
            for (std::size_t t = 0; t < n; ++t) {
                const auto [lo, hi] = box(t);
                for_each_cell(m_grid.coordinates(lo), m_grid.coordinates(hi), [&](std::size_t c) {
                    if (pass == 0)
                        ++m_start[c + 1];
                    else
                        m_items[static_cast<std::size_t>(m_fill[c]++)] = static_cast<std::int32_t>(t);
                });
            }
        }
    }
    /// Renumbers the items as their slots, for a caller that has put its arrays in cell order
    /// (the DEM neighbour list): item k of the list is then element k.
    void number_items_by_slot() {
        for (std::size_t k = 0; k < m_items.size(); ++k) m_items[k] = static_cast<std::int32_t>(k);
    }

    const std::vector<std::int32_t>& starts() const { return m_start; }
    const std::vector<std::int32_t>& items() const { return m_items; }
    const std::vector<std::int32_t>& sorted_cells() const { return m_sorted_cell; }  // after file()

    /// The items of cells lo..hi (coordinates, inclusive, clamped), as CellView's.
    template <class F>
    void for_each_in_cells(std::array<int, 3> lo, std::array<int, 3> hi, F&& f) const {
        view().for_each_in_cells(lo, hi, f);
    }
    /// f(item) for the items of the cells around cell c (its own and its neighbours).
    template <class F>
    void for_each_around(const std::array<int, 3>& c, F&& f) const {
        for_each_in_cells({c[0] - 1, c[1] - 1, c[2] - 1}, {c[0] + 1, c[1] + 1, c[2] + 1}, f);
    }
    /// f(item) for the items of the cells around p's: every item within one cell size of p, and more.
    template <class F>
    void for_each_near(const Vec3& p, F&& f) const {
        for_each_around(m_grid.coordinates(p), f);
    }
    /// f(item) for the items of every cell the box [lo, hi] meets (an item filed by its box may
    /// come more than once).
    template <class F>
    void for_each_in_box(const Vec3& lo, const Vec3& hi, F&& f) const {
        for_each_in_cells(m_grid.coordinates(lo), m_grid.coordinates(hi), f);
    }

private:
    template <class F>
    void for_each_cell(const std::array<int, 3>& lo, const std::array<int, 3>& hi, F&& f) const {
        for (int k = lo[2]; k <= hi[2]; ++k)
            for (int j = lo[1]; j <= hi[1]; ++j)
                for (int i = lo[0]; i <= hi[0]; ++i) f(m_grid.index(i, j, k));
    }
    CellGrid m_grid;
    std::vector<std::int32_t> m_start{0}, m_items, m_fill, m_sorted_cell;
};

}  // namespace talus::geometry
