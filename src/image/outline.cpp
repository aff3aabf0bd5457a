#include "image/outline.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace cylcast {
namespace {

bool is_background(const kernel::PixelOut &p) {
    return p.id == 0;
}

// Background is farther than any cylinder; its depth, +infinity, is never compared.
bool not_farther(const kernel::PixelOut &p, const kernel::PixelOut &q) {
    if (is_background(q)) return true;
    if (is_background(p)) return false;
    return p.depth <= q.depth;
}

// The largest whole distance from a seed at which a pixel can still be covered.
unsigned reach(double width) {
    return unsigned(std::floor(width / 2 + 0.5));
}

// The surface a pixel shows: its object, or where there are none its id. An id the
// table does not hold (none does) stays itself.
std::uint32_t surface(const kernel::PixelOut &p, std::span<const std::uint32_t> objects) {
    return p.id < objects.size() ? objects[p.id] : p.id;
}

// Which pixels of `w` seed a line, row-major. Pixels of its first and last rows miss
// their neighbours beyond it; outline_halo keeps those rows out of reach.
std::vector<std::uint8_t> seeds(const Frame &w, std::span<const std::uint32_t> objects) {
    std::vector<std::uint8_t> seed(w.pixels.size(), 0);
    auto look = [&](std::size_t a, std::size_t b) {
        if (!is_edge(w.pixels[a], w.pixels[b], objects)) return;
        if (not_farther(w.pixels[a], w.pixels[b])) seed[a] = 1;
        if (not_farther(w.pixels[b], w.pixels[a])) seed[b] = 1;
    };
    for (unsigned y = 0; y < w.height; ++y) {
        for (unsigned x = 0; x < w.width; ++x) {
            const std::size_t i = std::size_t(y) * w.width + x;
            if (x + 1 < w.width) look(i, i + 1);
            if (y + 1 < w.height) look(i, i + w.width);
        }
    }
    return seed;
}

// Each pixel's distance along its row to the row's nearest seed, `none` where that
// is beyond reach: the first half of a distance transform that is exact in integers.
std::vector<std::uint16_t> row_distances(const std::vector<std::uint8_t> &seed, unsigned width, unsigned none) {
    std::vector<std::uint16_t> distance(seed.size());
    for (std::size_t row = 0; row < seed.size(); row += width) {
        unsigned run = none;
        for (unsigned x = 0; x < width; ++x) {
            run = seed[row + x] ? 0 : std::min(run + 1, none);
            distance[row + x] = std::uint16_t(run);
        }
        run = none;
        for (unsigned x = width; x-- > 0;) {
            run = seed[row + x] ? 0 : std::min(run + 1, none);
            distance[row + x] = std::uint16_t(std::min<unsigned>(distance[row + x], run));
        }
    }
    return distance;
}

constexpr unsigned kNoSeed = std::numeric_limits<unsigned>::max();

// The squared distance from window pixel (x, y) to its nearest seed within reach, or
// kNoSeed.
unsigned squared_distance(const std::vector<std::uint16_t> &along, const Frame &w, unsigned x, unsigned y,
                          unsigned none) {
    const unsigned r = none - 1;
    unsigned best = kNoSeed;
    const unsigned top = y >= r ? y - r : 0, bottom = std::min(y + r, w.height - 1);
    for (unsigned row = top; row <= bottom; ++row) {
        const unsigned h = along[std::size_t(row) * w.width + x], dy = row > y ? row - y : y - row;
        if (h != none) best = std::min(best, h * h + dy * dy);
    }
    return best;
}

void blend(kernel::PixelOut &p, const glm::vec3 &color, double coverage) {
    for (int c = 0; c < 3; ++c) p.color[c] = float(double(p.color[c]) * (1 - coverage) + double(color[c]) * coverage);
}

}  // namespace

bool is_edge(const kernel::PixelOut &a, const kernel::PixelOut &b, std::span<const std::uint32_t> objects) {
    if (is_background(a) != is_background(b)) return true;
    if (is_background(a)) return false;
    if (surface(a, objects) != surface(b, objects)) return true;
    const double near = std::min(a.depth, b.depth), far = std::max(a.depth, b.depth);
    return far - near > kOutlineDepthJump * near;
}

unsigned outline_halo(double width) {
    return reach(width) + 1;
}

Frame outline_rows(const Frame &window, RowRange rows, const OutlineStyle &style) {
    const unsigned none = reach(style.width) + 1, skip = rows.first - window.first_row;
    const std::vector<std::uint16_t> along = row_distances(seeds(window, style.objects), window.width, none);
    Frame out{window.width, rows.count, rows.first, {}};
    const auto first = window.pixels.begin() + std::ptrdiff_t(std::size_t(skip) * window.width);
    out.pixels.assign(first, first + std::ptrdiff_t(std::size_t(rows.count) * window.width));
    for (unsigned y = 0; y < rows.count; ++y) {
        for (unsigned x = 0; x < window.width; ++x) {
            const unsigned d2 = squared_distance(along, window, x, y + skip, none);
            if (d2 == kNoSeed) continue;
            const double coverage = std::clamp(style.width / 2 + 0.5 - std::sqrt(double(d2)), 0.0, 1.0);
            if (coverage > 0) blend(out.pixels[std::size_t(y) * window.width + x], style.color, coverage);
        }
    }
    return out;
}

Frame outline_frame(const Frame &image, const OutlineStyle &style) {
    return outline_rows(image, {image.first_row, image.height}, style);
}

BandOutliner::BandOutliner(const OutlineStyle &style, unsigned image_height)
    : style_(style), image_height_(image_height), halo_(outline_halo(style.width)) {}

Frame BandOutliner::add(const Frame &band) {
    if (window_.height == 0) window_ = Frame{band.width, 0, band.first_row, {}};
    window_.pixels.insert(window_.pixels.end(), band.pixels.begin(), band.pixels.end());
    window_.height += band.height;
    const unsigned received = window_.first_row + window_.height;
    const unsigned ready = received == image_height_ ? received : received - std::min(received, halo_);
    if (ready <= done_) return Frame{window_.width, 0, done_, {}};
    Frame out = outline_rows(window_, {done_, ready - done_}, style_);
    done_ = ready;
    keep_from(ready - std::min(ready, halo_));
    return out;
}

// Rows above `row` are no longer looked at.
void BandOutliner::keep_from(unsigned row) {
    if (row <= window_.first_row) return;
    const std::size_t dropped = std::size_t(row - window_.first_row) * window_.width;
    window_.pixels.erase(window_.pixels.begin(), window_.pixels.begin() + std::ptrdiff_t(dropped));
    window_.height -= row - window_.first_row;
    window_.first_row = row;
}

}  // namespace cylcast
