#pragma once
// Sorting a short array in place inside a kernel (one thread's row): no allocation, no recursion.
#include "talus/core/hd.hpp"

namespace talus {

/// Sorts a[0, n) ascending (heapsort: O(n log n), in place; not stable, for distinct or
/// interchangeable values such as keys).
template <class T>
TALUS_HD void heap_sort(T* a, int n) {
    auto sift_down = [a](int root, int end) {  // end: one past the heap's last element
        while (2 * root + 1 < end) {
            int child = 2 * root + 1;
            if (child + 1 < end && a[child] < a[child + 1]) ++child;
            if (!(a[root] < a[child])) return;
            const T t = a[root];
            a[root] = a[child];
            a[child] = t;
            root = child;
        }
    };
    for (int start = n / 2 - 1; start >= 0; --start) sift_down(start, n);
    for (int end = n - 1; end > 0; --end) {
        const T t = a[0];
        a[0] = a[end];
        a[end] = t;
        sift_down(0, end);
    }
}

/// Removes adjacent repeats from the sorted a[0, n); returns the new length.
template <class T>
TALUS_HD int unique_sorted(T* a, int n) {
    int m = 0;
    for (int k = 0; k < n; ++k)
        if (m == 0 || a[m - 1] != a[k]) a[m++] = a[k];
    return m;
}

}  // namespace talus
