// Large arrays on transparent huge pages. The first touch of each 4 KiB page is a page
// fault, and on the virtual machines cylcast is measured on one costs about 13 us:
// 64 MB touched for the first time took 215 ms in 4 KiB pages against 8 ms in 2 MiB
// pages. Linux gives huge pages only where they are asked for (MADV_HUGEPAGE) unless
// configured otherwise, so every array that can reach megabytes asks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

namespace cylcast {

inline constexpr std::size_t kHugePage = std::size_t(2) << 20;

// A hint for the 2 MiB-aligned part of [data, data + size), before it is touched.
void prefer_huge_pages(void *data, std::size_t size);

// Blocks of a megabyte or more are whole huge pages, mapped and unmapped here: given
// back to the system the moment they are freed (glibc would keep a freed block below
// its rising mmap threshold for reuse, and what a run holds would depend on history);
// smaller ones are aligned to cache lines (the BVH keeps each pair of sibling nodes on one).
void *map_huge(std::size_t bytes);           // bytes: a multiple of kHugePage; throws std::bad_alloc
void unmap_huge(void *p, std::size_t bytes);

template <typename T>
struct LargeAllocator {
    using value_type = T;
    LargeAllocator() = default;
    template <typename U>
    LargeAllocator(const LargeAllocator<U> &) {}

    static bool huge(std::size_t n) { return n * sizeof(T) >= kHugePage / 2; }
    static std::size_t rounded(std::size_t n) {
        std::size_t bytes = n * sizeof(T);
        return huge(n) ? (bytes + kHugePage - 1) / kHugePage * kHugePage : bytes;
    }

    T *allocate(std::size_t n) {
        if (n > std::size_t(-1) / sizeof(T)) throw std::bad_alloc();
        if (huge(n)) return static_cast<T *>(map_huge(rounded(n)));
        return static_cast<T *>(::operator new(rounded(n), std::align_val_t{64}));
    }
    void deallocate(T *p, std::size_t n) {
        if (huge(n)) {
            unmap_huge(p, rounded(n));
        } else {
            ::operator delete(p, std::align_val_t{64});
        }
    }
    friend bool operator==(const LargeAllocator &, const LargeAllocator &) { return true; }
};

template <typename T>
using LargeVector = std::vector<T, LargeAllocator<T>>;

// The same, but a vector grown by resize() leaves its new elements default-initialised:
// for a trivial type, untouched, so pages a builder never writes are never made.
template <typename T>
struct UninitialisedAllocator : LargeAllocator<T> {
    UninitialisedAllocator() = default;
    template <typename U>
    UninitialisedAllocator(const UninitialisedAllocator<U> &) {}
    template <typename U>
    void construct(U *p) noexcept {
        ::new (static_cast<void *>(p)) U;
    }
    template <typename U, typename... Args>
    void construct(U *p, Args &&...args) {
        ::new (static_cast<void *>(p)) U(static_cast<Args &&>(args)...);
    }
};

// Gives the whole huge pages inside [data, data + bytes) back to the system, leaving
// the mapping: they read as zeros if touched again. For the part of an array that
// nothing will read again, while the rest is still in use.
void forget_pages(void *data, std::size_t bytes);

template <typename Vector>
void forget_front(Vector &v, std::size_t count) {
    forget_pages(v.data(), count * sizeof(typename Vector::value_type));
}

// What lies past a vector's size, up to its capacity.
template <typename Vector>
void forget_tail(Vector &v) {
    forget_pages(v.data() + v.size(), (v.capacity() - v.size()) * sizeof(typename Vector::value_type));
}

// Gives a vector's memory back. `v = {}` would not: it assigns an empty list, and a
// vector keeps its capacity.
template <typename Vector>
void release(Vector &v) {
    Vector().swap(v);
}

}  // namespace cylcast
