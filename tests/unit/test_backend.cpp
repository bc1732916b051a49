// The parallel primitives (backend/backend.hpp): the same results for Serial and Host at every
// thread count where the operation is exact, and a determinism for a thread count where it is not.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "talus/backend/backend.hpp"

using namespace talus;

TEST(Backend, ForEachVisitsEveryIndexOnceInStaticBlocks) {
    for (int threads : {1, 2, 3, 7}) {
        std::vector<int> seen(1001, 0), owner(1001, -1);
        backend::for_each(backend::Host{threads}, seen.size(), [&](std::size_t i) {
            ++seen[i];
            owner[i] = omp_get_thread_num();
        });
        for (std::size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(seen[i], 1) << i;
        // Contiguous blocks: the owning thread never decreases along the range.
        for (std::size_t i = 1; i < owner.size(); ++i) EXPECT_LE(owner[i - 1], owner[i]) << "threads " << threads << " at " << i;
    }
}

TEST(Backend, ReduceIsExactForMinMaxAndDeterministicForSums) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1e3, 1e3);
    std::vector<double> x(100003);
    for (double& v : x) v = u(rng);
    auto maxv = [](double a, double b) { return std::max(a, b); };
    const double serial_max = backend::reduce(
        backend::Serial{}, x.size(), -std::numeric_limits<double>::infinity(), [&](std::size_t i) { return x[i]; }, maxv);
    EXPECT_EQ(serial_max, *std::max_element(x.begin(), x.end()));
    for (int threads : {1, 2, 5}) {
        EXPECT_EQ(backend::reduce(
                      backend::Host{threads}, x.size(), -std::numeric_limits<double>::infinity(), [&](std::size_t i) { return x[i]; }, maxv),
                  serial_max);
        auto plus = [](double a, double b) { return a + b; };
        const double s1 = backend::reduce(
            backend::Host{threads}, x.size(), 0.0, [&](std::size_t i) { return x[i]; }, plus);
        const double s2 = backend::reduce(
            backend::Host{threads}, x.size(), 0.0, [&](std::size_t i) { return x[i]; }, plus);
        EXPECT_EQ(s1, s2) << "threads " << threads;  // the same bits every time for a thread count
        EXPECT_NEAR(s1,
                    backend::reduce(
                        backend::Serial{}, x.size(), 0.0, [&](std::size_t i) { return x[i]; }, plus),
                    1e-8);
    }
    // The initial value counts once: a count of 0, 1 and 10 elements on 3 threads, from 42.
    for (std::size_t n : {0, 1, 10}) {
        EXPECT_EQ(backend::reduce(
                      backend::Host{3}, n, 42, [](std::size_t) { return 1; }, std::plus<>()),
                  42 + static_cast<int>(n));
        EXPECT_EQ(backend::reduce(
                      backend::Serial{}, n, 42, [](std::size_t) { return 1; }, std::plus<>()),
                  42 + static_cast<int>(n));
    }
}

TEST(Backend, ForEachAnyCallsEveryIndexAndSaysWhetherAnyWasTrue) {
    for (int threads : {1, 2, 4}) {
        std::vector<int> touched(500, 0);
        const bool any = backend::for_each_any(backend::Host{threads}, touched.size(), [&](std::size_t i) {
            ++touched[i];
            return i == 3;
        });
        EXPECT_TRUE(any);
        EXPECT_EQ(std::count(touched.begin(), touched.end(), 1), 500);  // none skipped after the first true
        EXPECT_FALSE(backend::for_each_any(backend::Host{threads}, touched.size(), [](std::size_t) { return false; }));
    }
}

TEST(Backend, ExclusiveScanAndStableSortByKey) {
    const std::vector<int> counts{3, 0, 2, 5, 1};
    std::vector<int> offsets(counts.size());
    backend::exclusive_scan(backend::Host{2}, counts.data(), counts.size(), offsets.data(), 10);
    EXPECT_EQ(offsets, (std::vector<int>{10, 13, 13, 15, 20}));
    std::vector<int> in_place = counts;
    backend::exclusive_scan(backend::Serial{}, in_place.data(), in_place.size(), in_place.data(), 0);
    EXPECT_EQ(in_place, (std::vector<int>{0, 3, 3, 5, 10}));
    std::vector<int> keys{3, 1, 3, 0, 1};
    std::vector<char> values{'a', 'b', 'c', 'd', 'e'};
    for (const int key_count : {0, 4}) {  // a comparison sort, and a counting sort of keys in [0, 4)
        std::vector<int> k = keys;
        std::vector<char> v = values;
        backend::sort_by_key(backend::Host{2}, k.data(), v.data(), k.size(), key_count);
        EXPECT_EQ(k, (std::vector<int>{0, 1, 1, 3, 3}));
        EXPECT_EQ(v, (std::vector<char>{'d', 'b', 'e', 'a', 'c'}));  // equal keys keep their order
    }
}
