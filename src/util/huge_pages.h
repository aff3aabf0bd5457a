// Large arrays on transparent huge pages. The first touch of each 4 KiB page is a page
// fault, and on the virtual machines cylcast is measured on one costs about 13 us:
// 64 MB touched for the first time took 215 ms in 4 KiB pages against 8 ms in 2 MiB
// pages. Linux gives huge pages only where they are asked for (MADV_HUGEPAGE) unless
// configured otherwise, so every array that can reach megabytes asks.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

namespace cylcast {

inline constexpr std::size_t kHugePage = std::size_t(2) << 20;

// A hint for the 2 MiB-aligned part of [data, data + size), before it is touched.
inline void prefer_huge_pages(void *data, std::size_t size) {
    const auto begin = (reinterpret_cast<std::uintptr_t>(data) + kHugePage - 1) / kHugePage * kHugePage;
    const auto end = (reinterpret_cast<std::uintptr_t>(data) + size) / kHugePage * kHugePage;
    if (end > begin) madvise(reinterpret_cast<void *>(begin), end - begin, MADV_HUGEPAGE);
}

// Blocks of a megabyte or more are whole huge pages; smaller ones are aligned to cache
// lines (the BVH keeps each pair of sibling nodes on one).
template <typename T>
struct LargeAllocator {
    using value_type = T;
    LargeAllocator() = default;
    template <typename U>
    LargeAllocator(const LargeAllocator<U> &) {}

    static std::size_t rounded(std::size_t n) {
        std::size_t bytes = n * sizeof(T);
        return bytes < kHugePage / 2 ? bytes : (bytes + kHugePage - 1) / kHugePage * kHugePage;
    }
    static std::align_val_t alignment(std::size_t n) {
        return std::align_val_t{n * sizeof(T) < kHugePage / 2 ? 64 : kHugePage};
    }

    T *allocate(std::size_t n) {
        void *p = ::operator new(rounded(n), alignment(n));
        if (rounded(n) >= kHugePage) prefer_huge_pages(p, rounded(n));
        return static_cast<T *>(p);
    }
    void deallocate(T *p, std::size_t n) { ::operator delete(p, alignment(n)); }
    friend bool operator==(const LargeAllocator &, const LargeAllocator &) { return true; }
};

template <typename T>
using LargeVector = std::vector<T, LargeAllocator<T>>;

// Gives a vector's memory back. `v = {}` would not: it assigns an empty list, and a
// vector keeps its capacity.
template <typename Vector>
void release(Vector &v) {
    Vector().swap(v);
}

}  // namespace cylcast
