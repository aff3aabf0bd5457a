// What a backend hands back: a band of rendered pixels with every AOV, and how an
// image is cut into such bands. Below render/ and image/: the backends make frames,
// the images, outlines and comparisons read them.
#pragma once

#include <cstddef>
#include <vector>

#include "kernel/kernel.h"
#include "util/huge_pages.h"

namespace cylcast {

// Rows [first, first + count) of the image.
struct RowRange {
    unsigned first = 0;
    unsigned count = 0;
};

// Rendered pixels with every AOV, row-major from the top-left of the rows rendered.
struct Frame {
    unsigned width = 0;
    unsigned height = 0;     // rows in this frame
    unsigned first_row = 0;  // of the image
    // Behind a transparent background, a pixel's alpha is its coverage over this many
    // colour samples; 0: the background is opaque.
    unsigned alpha_samples = 0;
    LargeVector<kernel::PixelOut> pixels;
};

// A band's per-pixel records: what each band of rows costs while it is held.
inline constexpr std::size_t kPixelRecordBytes = sizeof(kernel::PixelOut);

// The image cut into bands of `rows` rows; by default (0) each band's Frame stays
// near `budget` bytes of pixel records, so a 16384x16384 image is never held whole in
// that form.
inline constexpr std::size_t kCheckBandBytes = std::size_t(256) << 20;
// `render` keeps one AOV of each band, so smaller bands cost it nothing but memory.
inline constexpr std::size_t kRenderBandBytes = std::size_t(16) << 20;
// A scene split's bands: every rank holds each band's frame beside its share of the
// scene, and the work of a band is in blocks of its own (split/split_renderer.h).
inline constexpr std::size_t kSplitBandBytes = std::size_t(4) << 20;
std::vector<RowRange> bands(unsigned width, unsigned height, unsigned rows = 0, std::size_t budget = kCheckBandBytes);

}  // namespace cylcast
