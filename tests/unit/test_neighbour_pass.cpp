// The neighbour build's kernels (dem/neighbour_pass.hpp) against a brute-force search: every
// pair within r_i + r_j + skin once, whatever the policy, and the contact history carried over
// a renumbering with the pair's orientation.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>
#include <vector>

#include "talus/backend/backend.hpp"
#include "talus/core/small_sort.hpp"
#include "talus/dem/neighbour_pass.hpp"

using namespace talus;

namespace {

struct Cloud {
    std::vector<Vec3> x;
    std::vector<Real> r;
};

Cloud random_cloud(std::size_t n, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<Real> u(0, 1), size(0.01, 0.04);
    Cloud c;
    for (std::size_t i = 0; i < n; ++i) {
        c.x.push_back({u(rng), 0.5 * u(rng), 0.3 * u(rng)});
        c.r.push_back(size(rng));
    }
    return c;
}

struct List {
    std::vector<std::int32_t> offsets, partners;
    std::vector<Vec3> shear;
};

/// The half list by the kernels, as Solver::rebuild runs them, with history from `old` (its
/// particles numbered old_index[i]) when given.
template <class Policy>
List build(const Policy& exec, const Cloud& c, Real skin, const List* old = nullptr, const std::vector<std::int32_t>* old_index = nullptr) {
    const std::size_t n = c.x.size();
    const dem::ParticleExtent e = backend::reduce(exec, n, dem::ParticleExtent{}, dem::ExtentOf{c.x.data(), c.r.data()}, dem::ExtentUnion{});
    geometry::CellList cells(geometry::CellGrid(e.lo, e.hi, 2 * e.rmax + skin, 2.0 * static_cast<double>(n) + 64, 1.26));
    std::vector<std::int32_t> cell(n);
    backend::for_each(exec, n, dem::CellOfParticle{cells.grid(), c.x.data(), cell.data()});
    cells.file(exec, n, [&](std::size_t i) { return cell[i]; });
    const dem::NeighbourSearch search{cells.view(), cell.data(), c.x.data(), c.r.data(), skin};
    List l;
    l.offsets.assign(n + 1, 0);
    backend::for_each(exec, n, dem::CountNeighbours{search, l.offsets.data()});
    backend::exclusive_scan(exec, l.offsets.data(), n + 1, l.offsets.data(), std::int32_t{0});
    l.partners.resize(static_cast<std::size_t>(l.offsets[n]));
    l.shear.resize(l.partners.size());
    const dem::ListHistory history{old ? old->offsets.data() : nullptr, old ? old->partners.data() : nullptr, old ? old->shear.data() : nullptr,
                                   nullptr, nullptr, old_index ? old_index->data() : nullptr};
    backend::for_each(exec, n, dem::FillNeighbours{search, l.offsets.data(), l.partners.data(), l.shear.data(), nullptr, nullptr, history});
    return l;
}

std::set<std::pair<int, int>> pairs_of(const List& l) {
    std::set<std::pair<int, int>> out;
    for (std::size_t i = 0; i + 1 < l.offsets.size(); ++i)
        for (std::int32_t k = l.offsets[i]; k < l.offsets[i + 1]; ++k) {
            EXPECT_GT(l.partners[static_cast<std::size_t>(k)], static_cast<std::int32_t>(i));  // a half list
            out.insert({static_cast<int>(i), l.partners[static_cast<std::size_t>(k)]});
        }
    return out;
}

}  // namespace

TEST(NeighbourPass, FindsEveryPairWithinRangeOnce) {
    const Cloud c = random_cloud(600, 7);
    const Real skin = 0.02;
    std::set<std::pair<int, int>> brute;
    for (std::size_t i = 0; i < c.x.size(); ++i)
        for (std::size_t j = i + 1; j < c.x.size(); ++j) {
            const Real cut = c.r[i] + c.r[j] + skin;
            if (norm2(c.x[i] - c.x[j]) < cut * cut) brute.insert({static_cast<int>(i), static_cast<int>(j)});
        }
    ASSERT_GT(brute.size(), 500u);  // a dense enough cloud to mean something
    const List serial = build(backend::Serial{}, c, skin);
    EXPECT_EQ(serial.partners.size(), brute.size());
    EXPECT_EQ(pairs_of(serial), brute);
    for (int threads : {1, 2, 3}) {  // the same list, entry for entry, for every thread count
        const List host = build(backend::Host{threads}, c, skin);
        EXPECT_EQ(host.offsets, serial.offsets);
        EXPECT_EQ(host.partners, serial.partners);
    }
}

TEST(NeighbourPass, CarriesHistoryOverARenumberingWithItsOrientation) {
    const Cloud c = random_cloud(400, 11);
    const Real skin = 0.02;
    List first = build(backend::Serial{}, c, skin);
    for (std::size_t i = 0; i + 1 < first.offsets.size(); ++i)  // a spring that names its pair, from i's side
        for (std::int32_t k = first.offsets[i]; k < first.offsets[i + 1]; ++k)
            first.shear[static_cast<std::size_t>(k)] = Vec3{static_cast<Real>(i), static_cast<Real>(first.partners[static_cast<std::size_t>(k)]), 1};
    // The particles in reverse order: new index i was old index n - 1 - i, so every pair swaps sides.
    const std::size_t n = c.x.size();
    std::vector<std::int32_t> old_index(n);
    Cloud reversed;
    for (std::size_t i = 0; i < n; ++i) {
        old_index[i] = static_cast<std::int32_t>(n - 1 - i);
        reversed.x.push_back(c.x[n - 1 - i]);
        reversed.r.push_back(c.r[n - 1 - i]);
    }
    const List second = build(backend::Host{2}, reversed, skin, &first, &old_index);
    ASSERT_EQ(second.partners.size(), first.partners.size());
    for (std::size_t i = 0; i + 1 < second.offsets.size(); ++i)
        for (std::int32_t k = second.offsets[i]; k < second.offsets[i + 1]; ++k) {
            const auto oi = static_cast<Real>(old_index[i]), oj = static_cast<Real>(old_index[static_cast<std::size_t>(second.partners[static_cast<std::size_t>(k)])]);
            // Stored from the lower old index (oj here), seen now from the other side: flipped.
            const Vec3 expected = -1.0 * Vec3{std::min(oi, oj), std::max(oi, oj), 1};
            const Vec3& got = second.shear[static_cast<std::size_t>(k)];
            EXPECT_TRUE(got.x == expected.x && got.y == expected.y && got.z == expected.z) << "pair " << oi << ", " << oj;
        }
}

TEST(NeighbourPass, HeapSortAndUniqueAsTheStandardLibrary) {
    std::mt19937 rng(3);
    for (int len : {0, 1, 2, 7, 64, 513}) {
        std::vector<std::int32_t> a(static_cast<std::size_t>(len));
        for (auto& v : a) v = static_cast<std::int32_t>(rng() % 50);
        std::vector<std::int32_t> b = a;
        heap_sort(a.data(), len);
        std::sort(b.begin(), b.end());
        EXPECT_EQ(a, b);
        const int m = unique_sorted(a.data(), len);
        b.erase(std::unique(b.begin(), b.end()), b.end());
        EXPECT_EQ(std::vector<std::int32_t>(a.begin(), a.begin() + m), b);
    }
}

TEST(NeighbourPass, CellStartsCoverEmptyCells) {
    // Items in cells 1, 1, 3 of 5: cells 0, 2 and 4 are empty.
    const std::vector<std::int32_t> sorted{1, 1, 3};
    std::vector<std::int32_t> start(6, -7);
    backend::for_each(backend::Serial{}, sorted.size() + 1, geometry::CellStarts{sorted.data(), sorted.size(), 5, start.data()});
    EXPECT_EQ(start, (std::vector<std::int32_t>{0, 0, 2, 2, 3, 3}));
}
