#pragma once
// The parallel primitives every engine's loops go through (ARCHITECTURE.md, "The engine seam"):
// for_each, reduce, exclusive_scan and sort_by_key over index ranges, for an execution policy.
// Host policies are here (Serial, and Host: OpenMP threads of this process); the device
// policy is in backend/device.cuh, for .cu translation units. Every primitive gives the same
// result for the same thread count, never one that depends on timing: for_each partitions the
// range into contiguous static blocks, one a thread; reduce combines the blocks' partials in
// block order. No `#pragma omp` appears outside backend/.
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <type_traits>
#include <vector>

#include <omp.h>

#include "talus/core/hd.hpp"

/// Asks the compiler to vectorize the loop that follows (a hint: results do not depend on it).
#define TALUS_SIMD _Pragma("omp simd")

namespace talus::backend {

/// The machine's cores, and the threads a default Host policy uses.
inline int core_count() { return omp_get_num_procs(); }
inline int default_threads() { return omp_get_max_threads(); }

/// One thread, in index order.
struct Serial {};

/// OpenMP threads of this process: `threads` of them, or OpenMP's default where 0.
struct Host {
    int threads = 0;
    int count() const { return threads > 0 ? threads : omp_get_max_threads(); }
};

/// f(i) for every i in [0, n), serially in order.
template <class Index, class F>
void for_each(Serial, Index n, F&& f) {
    for (Index i = 0; i < n; ++i) f(i);
}

/// f(i) for every i in [0, n): thread k of `exec` takes the k-th of as many contiguous blocks
/// as there are threads (OpenMP's static schedule), so a loop over t in [0, threads) runs one
/// t a thread.
template <class Index, class F>
void for_each(const Host& exec, Index n, F&& f) {
#pragma omp parallel for schedule(static) num_threads(exec.count())
    for (Index i = 0; i < n; ++i) f(i);
}

/// Calls pred(i) for every i in [0, n) (none is skipped: pred may update element i) in the
/// static blocks of for_each; true when any call returned true.
template <class Index, class Pred>
bool for_each_any(const Host& exec, Index n, Pred&& pred) {
    bool any = false;
#pragma omp parallel for schedule(static) num_threads(exec.count()) reduction(|| : any)
    for (Index i = 0; i < n; ++i)
        if (pred(i)) any = true;
    return any;
}

/// combine(... combine(init, map(0)), map(1) ...) serially.
template <class T, class Index, class Map, class Combine>
T reduce(Serial, Index n, T init, Map&& map, Combine&& combine) {
    for (Index i = 0; i < n; ++i) init = combine(init, map(i));
    return init;
}

/// The reduction of map(i) over [0, n) with `combine` (associative): each thread reduces its
/// static block, then init and the blocks' partials are combined in block order. Exact for min,
/// max and logical operations whatever the thread count; a floating-point sum is deterministic
/// for a thread count. map should not write: a loop that updates elements and reports whether
/// any needs attention is for_each_any (the compiler may vectorize map's loop, and where it
/// fuses multiply-adds differently in the vector and scalar parts, which elements fall in each
/// depends on the arrays' alignment, so on the run).
template <class T, class Index, class Map, class Combine>
T reduce(const Host& exec, Index n, T init, Map&& map, Combine&& combine) {
    const int threads = exec.count();
    std::vector<T> partial(static_cast<std::size_t>(threads), init);
    std::vector<char> filled(static_cast<std::size_t>(threads), 0);
#pragma omp parallel num_threads(threads)
    {
        const auto t = static_cast<Index>(omp_get_thread_num()), used = static_cast<Index>(omp_get_num_threads());
        // The same blocks as schedule(static): the first n % used threads take one more.
        const Index base = n / used, extra = n % used;
        const Index lo = t * base + std::min(t, extra), hi = lo + base + (t < extra ? 1 : 0);
        if (lo < hi) {  // a block's partial starts from its first element: init counts once
            T acc = map(lo);
            for (Index i = lo + 1; i < hi; ++i) acc = combine(acc, map(i));
            partial[static_cast<std::size_t>(t)] = acc;
            filled[static_cast<std::size_t>(t)] = 1;
        }
    }
    T out = init;
    for (std::size_t t = 0; t < partial.size(); ++t)
        if (filled[t]) out = combine(out, partial[t]);
    return out;
}

/// fold(acc, i) for every i in [0, n), serially in order, from acc: a reduction whose terms go
/// straight into one accumulator, so that it is the serial loop's sum bit for bit.
template <class T, class Index, class Fold>
T accumulate(Serial, Index n, T acc, Fold&& fold) {
    for (Index i = 0; i < n; ++i) fold(acc, i);
    return acc;
}

/// out[i] = init + in[0] + ... + in[i-1] for i in [0, n), in index order (exact for integers,
/// and the same bits for every policy). `out` may be `in`.
template <class Policy, class T>
void exclusive_scan(const Policy&, const T* in, std::size_t n, T* out, T init) {
    T sum = init;
    for (std::size_t i = 0; i < n; ++i) {
        const T v = in[i];
        out[i] = sum;
        sum += v;
    }
}

/// Sorts keys[0, n) ascending, and values with them; equal keys keep their order (stable).
/// With key_count > 0 the keys are integers in [0, key_count) (cells, list entries): a counting
/// sort, O(n + key_count), as the device's radix sort; otherwise a comparison sort.
template <class Policy, class Key, class Value>
void sort_by_key(const Policy&, Key* keys, Value* values, std::size_t n, Key key_count = 0) {
    std::vector<std::size_t> order(n);  // order[k]: the element that goes to k
    if (std::is_integral_v<Key> && key_count > 0) {
        std::vector<std::size_t> start(static_cast<std::size_t>(key_count) + 1, 0);
        for (std::size_t i = 0; i < n; ++i) ++start[static_cast<std::size_t>(keys[i]) + 1];
        for (std::size_t c = 0; c + 1 < start.size(); ++c) start[c + 1] += start[c];
        for (std::size_t i = 0; i < n; ++i) order[start[static_cast<std::size_t>(keys[i])]++] = i;
    } else {
        std::iota(order.begin(), order.end(), std::size_t{0});
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
    }
    std::vector<Key> k(n);
    std::vector<Value> v(n);
    for (std::size_t i = 0; i < n; ++i) {
        k[i] = keys[order[i]];
        v[i] = values[order[i]];
    }
    std::copy(k.begin(), k.end(), keys);
    std::copy(v.begin(), v.end(), values);
}

/// out[i] = in[order[i]]: a permutation's gather, as a kernel.
template <class T>
struct Gather {
    const T* in;
    const std::int32_t* order;
    T* out;
    TALUS_HD void operator()(std::size_t i) const { out[i] = in[order[i]]; }
};

}  // namespace talus::backend
