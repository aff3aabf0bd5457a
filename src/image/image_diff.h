// Comparing two renders of one scene: how many pixels agree bit for bit, how far
// apart the others are, and for id images whether a difference sits on a
// silhouette (where a ray grazing an edge may go either way) or inside a surface
// (where it never should). A differing id pixel is on a silhouette when the id each
// image has there appears among the pixel's 8 neighbours in the other image.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "image/image.h"

namespace cylcast {

struct DiffStats {
    std::size_t compared = 0;
    std::size_t identical = 0;  // every channel bit for bit
    std::size_t different = 0;
    double max_difference = 0;      // largest |a - b| over channels (ids: 0)
    std::size_t beyond = 0;         // pixels with a channel differing by more than the tolerance
    std::size_t off_silhouette = 0; // ids only: differing pixels that are not a moved silhouette

    DiffStats &operator+=(const DiffStats &other);  // the two parts of one image together
};

// Compares the pixels where `mask` is non-zero (all pixels if it is empty). A
// channel differs by |a - b|, or with `relative` by |a - b| / max(1, |a|).
// Both images must have the same size and channel count (InputError otherwise).
DiffStats diff_values(const Image &a, const Image &b, double tolerance, bool relative = false,
                      std::span<const std::uint8_t> mask = {});

// Counts the pixels of rows [first_row, first_row + row_count); the rows around
// them only serve as neighbours.
DiffStats diff_ids(unsigned width, unsigned height, std::span<const std::uint32_t> a,
                   std::span<const std::uint32_t> b, unsigned first_row = 0, unsigned row_count = ~0u);

// 8-bit RGB: black where the pixels are identical, then dark red to yellow to white
// as the difference grows towards the largest one in the image.
Image heat_map(const Image &a, const Image &b);

}  // namespace cylcast
