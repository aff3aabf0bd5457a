#include "util/huge_pages.h"

#include <sys/mman.h>

namespace cylcast {

void prefer_huge_pages(void *data, std::size_t size) {
    const auto begin = (reinterpret_cast<std::uintptr_t>(data) + kHugePage - 1) / kHugePage * kHugePage;
    const auto end = (reinterpret_cast<std::uintptr_t>(data) + size) / kHugePage * kHugePage;
    if (end > begin) madvise(reinterpret_cast<void *>(begin), end - begin, MADV_HUGEPAGE);
}

void forget_pages(void *data, std::size_t bytes) {
    const auto begin = (reinterpret_cast<std::uintptr_t>(data) + kHugePage - 1) / kHugePage * kHugePage;
    const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes) / kHugePage * kHugePage;
    if (end > begin) madvise(reinterpret_cast<void *>(begin), end - begin, MADV_DONTNEED);
}

// A mapping one huge page longer than asked, cut down to the aligned part of it.
void *map_huge(std::size_t bytes) {
    void *mapped = mmap(nullptr, bytes + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (mapped == MAP_FAILED) throw std::bad_alloc();
    const auto start = reinterpret_cast<std::uintptr_t>(mapped);
    const auto aligned = (start + kHugePage - 1) / kHugePage * kHugePage;
    if (aligned > start) munmap(mapped, aligned - start);
    const std::uintptr_t tail = start + bytes + kHugePage - (aligned + bytes);
    if (tail > 0) munmap(reinterpret_cast<void *>(aligned + bytes), tail);
    void *p = reinterpret_cast<void *>(aligned);
    madvise(p, bytes, MADV_HUGEPAGE);
    return p;
}

void unmap_huge(void *p, std::size_t bytes) {
    munmap(p, bytes);
}

}  // namespace cylcast
