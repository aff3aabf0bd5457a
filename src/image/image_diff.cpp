#include "image/image_diff.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "util/error.h"

namespace cylcast {
namespace {

void check_same_shape(const Image &a, const Image &b) {
    if (a.width != b.width || a.height != b.height || a.channels != b.channels || a.eight_bit != b.eight_bit) {
        auto shape = [](const Image &i) {
            return std::to_string(i.width) + "x" + std::to_string(i.height) + ", " + std::to_string(i.channels) +
                   " channel(s) of " + (i.eight_bit ? "8 bits" : "floats");
        };
        throw InputError("the images differ in shape: " + shape(a) + " against " + shape(b));
    }
}

bool same_bits(float x, float y) {
    return std::memcmp(&x, &y, sizeof(float)) == 0;
}

// |a - b| for one channel, with infinities (background depth) handled explicitly.
double channel_difference(float a, float b, bool relative) {
    if (same_bits(a, b)) return 0;
    if (!std::isfinite(a) || !std::isfinite(b)) return HUGE_VAL;
    double d = std::abs(double(a) - double(b));
    return relative ? d / std::max(1.0, std::abs(double(a))) : d;
}

double pixel_difference(const Image &a, const Image &b, std::size_t i, bool relative) {
    double worst = 0;
    for (unsigned c = 0; c < a.channels; ++c) {
        worst = std::max(worst, channel_difference(a.sample(i, c), b.sample(i, c), relative));
    }
    return worst;
}

bool neighbourhood_has(unsigned width, unsigned height, std::span<const std::uint32_t> ids, unsigned x, unsigned y,
                       std::uint32_t id) {
    for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
            long nx = long(x) + dx, ny = long(y) + dy;
            if (nx < 0 || ny < 0 || nx >= long(width) || ny >= long(height)) continue;
            if (ids[std::size_t(ny) * width + std::size_t(nx)] == id) return true;
        }
    }
    return false;
}

}  // namespace

DiffStats diff_values(const Image &a, const Image &b, double tolerance, bool relative,
                      std::span<const std::uint8_t> mask) {
    check_same_shape(a, b);
    DiffStats stats;
    for (std::size_t i = 0; i < a.pixel_count(); ++i) {
        if (!mask.empty() && !mask[i]) continue;
        ++stats.compared;
        double d = pixel_difference(a, b, i, relative);
        bool identical = true;
        for (unsigned c = 0; c < a.channels; ++c) identical = identical && same_bits(a.sample(i, c), b.sample(i, c));
        (identical ? stats.identical : stats.different) += 1;
        stats.max_difference = std::max(stats.max_difference, d);
        if (d > tolerance) ++stats.beyond;
    }
    return stats;
}

DiffStats &DiffStats::operator+=(const DiffStats &other) {
    compared += other.compared;
    identical += other.identical;
    different += other.different;
    max_difference = std::max(max_difference, other.max_difference);
    beyond += other.beyond;
    off_silhouette += other.off_silhouette;
    return *this;
}

DiffStats diff_ids(unsigned width, unsigned height, std::span<const std::uint32_t> a,
                   std::span<const std::uint32_t> b, unsigned first_row, unsigned row_count) {
    if (a.size() != b.size() || a.size() != std::size_t(width) * height) {
        throw InputError("the id images differ in size");
    }
    unsigned last_row = first_row + std::min(row_count, height - std::min(first_row, height));
    DiffStats stats;
    stats.compared = std::size_t(last_row - first_row) * width;
    for (unsigned y = first_row; y < last_row; ++y) {
        for (unsigned x = 0; x < width; ++x) {
            std::size_t i = std::size_t(y) * width + x;
            if (a[i] == b[i]) {
                ++stats.identical;
                continue;
            }
            ++stats.different;
            ++stats.beyond;
            // A silhouette that moved by a pixel: each image's id is right next door in the other.
            bool moved_edge = neighbourhood_has(width, height, a, x, y, b[i]) && neighbourhood_has(width, height, b, x, y, a[i]);
            if (!moved_edge) ++stats.off_silhouette;
        }
    }
    return stats;
}

Image heat_map(const Image &a, const Image &b) {
    check_same_shape(a, b);
    std::vector<double> diffs(a.pixel_count());
    double finite_max = 0;
    for (std::size_t i = 0; i < diffs.size(); ++i) {
        diffs[i] = pixel_difference(a, b, i, false);
        if (std::isfinite(diffs[i])) finite_max = std::max(finite_max, diffs[i]);
    }
    Image heat{a.width, a.height, 3, true, {}};
    heat.bytes.reserve(diffs.size() * 3);
    for (double d : diffs) {
        // Any difference at all shows; the largest (or an infinite one) is white.
        double level = d == 0 ? 0 : !std::isfinite(d) || finite_max == 0 ? 1 : 0.25 + 0.75 * d / finite_max;
        level = std::min(level, 1.0);
        float r = d == 0 ? 0 : float(std::min(1.0, level * 2.0) * 255);
        float g = float(std::clamp(level * 2.0 - 0.8, 0.0, 1.0) * 255);
        float bl = float(std::clamp(level * 4.0 - 3.0, 0.0, 1.0) * 255);
        heat.bytes.insert(heat.bytes.end(), {std::uint8_t(std::round(r)), std::uint8_t(std::round(g)),
                                             std::uint8_t(std::round(bl))});
    }
    return heat;
}

}  // namespace cylcast
