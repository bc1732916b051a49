// geometry::CellList, the one cell grid of the neighbour searches: a query must find every item
// within one cell size (checked against brute force), points outside the box fall in its border
// cells, a huge box gets wider cells, and boxes are filed in every cell they meet.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <set>

#include "talus/core/rng.hpp"
#include "talus/dem/solver.hpp"
#include "talus/geometry/cell_list.hpp"

using namespace talus;

namespace {

std::vector<Vec3> random_points(std::size_t n, const Vec3& lo, const Vec3& hi, std::uint64_t seed, bool flat = false) {
    Rng rng(seed);
    std::vector<Vec3> p(n);
    for (auto& x : p) x = {rng.uniform(lo.x, hi.x), flat ? 0.0 : rng.uniform(lo.y, hi.y), rng.uniform(lo.z, hi.z)};
    return p;
}

/// Every point within `range` of every query point is visited (3D and 2D), each once.
void expect_complete(const std::vector<Vec3>& points, const geometry::CellList& cells, Real range, const std::vector<Vec3>& queries) {
    for (const Vec3& q : queries) {
        std::multiset<std::int32_t> seen;
        cells.for_each_near(q, [&](std::int32_t j) { seen.insert(j); });
        for (std::size_t j = 0; j < points.size(); ++j) {
            const auto id = static_cast<std::int32_t>(j);
            if (norm(points[j] - q) <= range) { EXPECT_EQ(seen.count(id), 1u) << "point " << j << " near " << q.x << " " << q.y << " " << q.z; }
        }
        EXPECT_EQ(seen.size(), std::set<std::int32_t>(seen.begin(), seen.end()).size()) << "a point visited twice";
    }
}

}  // namespace

TEST(CellList, FindsEveryPointWithinRange) {
    const Vec3 lo{-3, -2, 0}, hi{5, 2, 4};
    const Real range = 0.7;
    const auto points = random_points(2000, lo, hi, 11);
    geometry::CellList cells(geometry::grid_for_points(lo, hi, range, points.size()));
    cells.file_points(points.size(), [&](std::size_t i) { return points[i]; });
    EXPECT_GE(cells.grid().cell_size(), range);
    // Queries inside, on the box's faces and far outside it (border cells).
    auto queries = random_points(200, lo - Vec3{1, 1, 1}, hi + Vec3{1, 1, 1}, 12);
    queries.push_back(lo);
    queries.push_back(hi);
    expect_complete(points, cells, range, queries);
}

TEST(CellList, FlatScenesHaveOneCellAcrossY) {
    const Vec3 lo{0, -1, 0}, hi{10, 1, 5};
    const auto points = random_points(500, lo, hi, 3, true);
    geometry::CellList cells(geometry::grid_for_points(lo, hi, 0.5, points.size(), 2));
    EXPECT_EQ(cells.grid().cells_along(1), 1);
    cells.file_points(points.size(), [&](std::size_t i) { return points[i]; });
    expect_complete(points, cells, 0.5, random_points(100, lo, hi, 4, true));
}

TEST(CellList, HugeBoxesGetWiderCellsNotMoreOfThem) {
    // 10 km across with a 1 cm range would be 1e18 cells: the cap widens them instead.
    const geometry::CellGrid grid(Vec3{0, 0, 0}, Vec3{1e4, 1e4, 1e4}, 0.01, 1000, 1.5);
    EXPECT_LE(static_cast<double>(grid.cell_count()), 1000);
    EXPECT_GT(grid.cell_size(), 0.01);
    // A far-away (finite) point is clamped into the border cell, not out of the arrays.
    const auto c = grid.coordinates(Vec3{-1e300, 5e3, 1e300});
    EXPECT_EQ(c[0], 0);
    EXPECT_EQ(c[2], grid.cells_along(2) - 1);
}

TEST(CellList, ItemsAreInTheOrderFiledWithinACell) {
    const geometry::CellGrid grid(Vec3{0, 0, 0}, Vec3{2, 2, 2}, 1, 1e6, 1.25);
    geometry::CellList cells(grid);
    const std::vector<Vec3> p{{1.5, 0.5, 0.5}, {0.5, 0.5, 0.5}, {1.6, 0.4, 0.4}, {0.4, 0.6, 0.5}};
    cells.file_points(p.size(), [&](std::size_t i) { return p[i]; });
    std::vector<std::int32_t> order;
    cells.for_each_in_cells({0, 0, 0}, {1, 0, 0}, [&](std::int32_t j) { order.push_back(j); });
    EXPECT_EQ(order, (std::vector<std::int32_t>{1, 3, 0, 2}));  // cell (0,0,0) first, then (1,0,0)
}

TEST(CellList, BoxesAreFiledInEveryCellTheyMeet) {
    const geometry::CellGrid grid(Vec3{0, 0, 0}, Vec3{4, 4, 4}, 1, 1e6, 1.25);
    geometry::CellList cells(grid);
    // Box 0 spans 2 x 3 x 1 cells, box 1 one cell.
    const std::vector<std::pair<Vec3, Vec3>> boxes{{{0.5, 0.5, 0.5}, {1.5, 2.5, 0.9}}, {{3.2, 3.2, 3.2}, {3.4, 3.4, 3.4}}};
    cells.file_boxes(boxes.size(), [&](std::size_t t) { return boxes[t]; });
    int zero = 0, one = 0;
    cells.for_each_in_box(Vec3{0, 0, 0}, Vec3{4, 4, 4}, [&](std::int32_t t) { (t == 0 ? zero : one)++; });
    EXPECT_EQ(zero, 6);
    EXPECT_EQ(one, 1);
    // A query box that misses box 0's cells finds nothing of it.
    bool found = false;
    cells.for_each_in_box(Vec3{2.5, 0, 0}, Vec3{2.9, 4, 4}, [&](std::int32_t t) { found = found || t == 0; });
    EXPECT_FALSE(found);
}

TEST(SolverEditing, KeepParticlesRenumbersIdsBondsAndAnchors) {
    dem::Solver s;
    s.particles.resize(4);
    for (std::size_t i = 0; i < 4; ++i) {
        s.particles.id[i] = static_cast<std::int64_t>(10 + i);
        s.particles.position[i] = Vec3{static_cast<Real>(i), 0, 0};
    }
    auto bond = [](std::int32_t i, std::int32_t j) {
        dem::Bond b;
        b.i = i;
        b.j = j;
        return b;
    };
    s.bonds.push_back(bond(0, 2));
    s.bonds.push_back(bond(1, 3));  // 1 goes: this bond goes with it
    dem::Anchor a;
    a.i = 3;
    s.anchors.push_back(a);
    s.keep_particles({1, 0, 1, 1});
    ASSERT_EQ(s.particles.size(), 3u);
    EXPECT_EQ(s.particles.position[2].x, 3);
    EXPECT_EQ(s.particles.id[2], 2);
    ASSERT_EQ(s.bonds.size(), 1u);
    EXPECT_EQ(s.bonds[0].i, 0);
    EXPECT_EQ(s.bonds[0].j, 1);
    ASSERT_EQ(s.anchors.size(), 1u);
    EXPECT_EQ(s.anchors[0].i, 2);
}

TEST(SolverEditing, AddContactClassCopiesItsRowAndColumn) {
    dem::Solver s;
    s.classes.resize(2);
    s.classes[1].local_damping = 0.7;
    s.contact_table.resize(4);
    for (int k = 0; k < 4; ++k) s.contact_table[static_cast<std::size_t>(k)].friction = 0.1 * (k + 1);  // (a, b) -> 0.1 (2a + b + 1)
    const int c = s.add_contact_class(1);
    ASSERT_EQ(c, 2);
    EXPECT_EQ(s.class_count(), 3);
    EXPECT_EQ(s.classes[2].local_damping, 0.7);
    EXPECT_DOUBLE_EQ(s.contact_params(0, 0).friction, 0.1);
    EXPECT_DOUBLE_EQ(s.contact_params(1, 0).friction, 0.3);
    EXPECT_DOUBLE_EQ(s.contact_params(2, 0).friction, 0.3);  // like (1, 0)
    EXPECT_DOUBLE_EQ(s.contact_params(0, 2).friction, 0.2);  // like (0, 1)
    EXPECT_DOUBLE_EQ(s.contact_params(2, 2).friction, 0.4);  // like (1, 1)
    EXPECT_DOUBLE_EQ(s.contact_params(2, 1).friction, 0.4);
    dem::LinearContact::Params none{};
    none.friction = 0;
    s.set_contact_params(2, 0, none);
    EXPECT_EQ(s.contact_params(0, 2).friction, 0);
    EXPECT_EQ(s.contact_params(2, 0).friction, 0);
}
