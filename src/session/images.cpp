#include "session/images.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "session/conversions.h"
#include "util/error.h"

namespace cylcast::session {
namespace {

// Alpha as a coverage over this many samples: fine enough that the 8-bit alpha the
// command line writes comes out of the fraction as it would from the samples.
constexpr unsigned kAlphaSteps = 1u << 16;
// Pixels of the records file_image holds at a time: 3 MiB of them.
constexpr std::size_t kRecordsAtATime = std::size_t(1) << 16;

void check_holds(const api::Image &image, unsigned channels) {
    const std::size_t pixels = std::size_t(image.width) * image.height;
    const std::size_t held = holds_ids(internal(image.aov)) ? image.ids.size() : image.values.size();
    if (image.channels == channels && held == pixels * std::max(1u, channels)) return;
    throw InputError(std::string("a ") + api::name_of(image.aov) + " image of " + std::to_string(image.width) + "x" +
                     std::to_string(image.height) + " pixels holds " + std::to_string(channels) +
                     " channel(s) a pixel, got " + std::to_string(image.channels) + " channel(s) and " +
                     std::to_string(held) + " values");
}

// Pixel i of the image as the record aov_image reads: only the AOV's field is set.
kernel::PixelOut record_of(const api::Image &image, std::size_t i, bool alpha) {
    kernel::PixelOut p{};
    const float *v = image.values.data() + std::size_t(image.channels) * i;
    switch (image.aov) {
        case api::Aov::color:
            p.color = {v[0], v[1], v[2]};
            if (alpha) p.coverage = std::uint32_t(std::lround(std::clamp(v[3], 0.0f, 1.0f) * kAlphaSteps));
            break;
        case api::Aov::normal: p.normal = {v[0], v[1], v[2]}; break;
        case api::Aov::depth: p.depth = v[0]; break;
        case api::Aov::id:
        case api::Aov::object: p.id = image.ids[i]; break;
    }
    return p;
}

}  // namespace

api::Image blank_image(api::Aov aov, unsigned width, unsigned height, bool alpha) {
    api::Image image{aov, width, height, aov_channels(internal(aov), alpha), {}, {}};
    const std::size_t pixels = std::size_t(width) * height;
    if (holds_ids(internal(aov))) {
        image.ids.reserve(pixels);
    } else {
        image.values.reserve(pixels * image.channels);
    }
    return image;
}

void append_band(api::Image &image, const Frame &band) {
    if (holds_ids(internal(image.aov))) {
        for (const kernel::PixelOut &p : band.pixels) image.ids.push_back(p.id);
        return;
    }
    const Image floats = aov_image(band, internal(image.aov), false);
    image.values.insert(image.values.end(), floats.samples.begin(), floats.samples.end());
}

Image file_image(const api::Image &image, bool eight_bit, bool preview) {
    const bool alpha = image.aov == api::Aov::color && image.channels == 4;
    check_holds(image, aov_channels(internal(image.aov), alpha));
    Image out;
    reserve_image(out, std::size_t(image.width) * image.height, internal(image.aov), eight_bit, alpha);
    const std::size_t pixels = std::size_t(image.width) * image.height;
    const std::size_t rows_at_a_time = std::max<std::size_t>(1, kRecordsAtATime / std::max(1u, image.width));
    for (std::size_t row = 0; row < image.height; row += rows_at_a_time) {
        Frame band{image.width, unsigned(std::min<std::size_t>(rows_at_a_time, image.height - row)), unsigned(row),
                   alpha ? kAlphaSteps : 0, {}};
        band.pixels.reserve(std::size_t(band.width) * band.height);
        for (std::size_t i = row * image.width; i < std::min(pixels, (row + band.height) * image.width); ++i)
            band.pixels.push_back(record_of(image, i, alpha));
        append_rows(out, aov_image(band, internal(image.aov), eight_bit, preview));
    }
    if (image.height == 0) out = aov_image(Frame{image.width, 0, 0, alpha ? kAlphaSteps : 0, {}},
                                           internal(image.aov), eight_bit, preview);
    return out;
}

}  // namespace cylcast::session
