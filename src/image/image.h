// Images: what a Frame's AOVs become on their way to a file, and what files are
// read back as for `cylcast diff`.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "render/renderer.h"

namespace cylcast {

enum class Aov { color, id, depth, normal };
std::optional<Aov> parse_aov(std::string_view name);
const char *aov_name(Aov aov);

// Interleaved samples, row-major from the top-left. An 8-bit image holds the
// integers 0..255 as floats, a float image holds the values themselves.
struct Image {
    unsigned width = 0;
    unsigned height = 0;
    unsigned channels = 0;
    bool eight_bit = false;
    LargeVector<float> samples;

    std::size_t pixel_count() const { return std::size_t(width) * height; }
    const float *pixel(std::size_t index) const { return samples.data() + index * channels; }
};

// The AOV as the image written to a file:
//   color:  8-bit sRGB, or linear float;
//   id:     8-bit RGB, cylinder k (from 0, in file order) is k + 1 = r + 256 g + 65536 b, background 0;
//   depth:  float, t of the centre ray (distance from the eye), +infinity for the background;
//   normal: float, or 8-bit with each component mapped from [-1, 1] to [0, 255].
// Throws InputError for combinations that lose the AOV (8-bit depth, float id).
Image aov_image(const Frame &frame, Aov aov, bool eight_bit);
void check_aov_encoding(Aov aov, bool eight_bit);  // the same check, before rendering

// Puts `below`'s rows under `image`'s. Reserve image.samples for the whole image
// first, and no band is copied twice.
void append_rows(Image &image, const Image &below);

std::uint8_t srgb_encode(float linear);

std::vector<std::uint32_t> frame_ids(const Frame &frame);
// Ids from an id image (8-bit RGB as written by aov_image).
std::vector<std::uint32_t> decode_ids(const Image &image);

}  // namespace cylcast
