#include "api/images.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "image/image.h"
#include "image/image_file.h"
#include "util/error.h"

namespace cylcast::api {
namespace {

cylcast::Aov internal(Aov aov) {
    return cylcast::Aov(int(aov));
}

unsigned channels_of(Aov aov) {
    return aov == Aov::id ? 0 : aov == Aov::depth ? 1 : 3;
}

// Alpha as a coverage over this many samples: fine enough that the 8-bit alpha the
// command line writes comes out of the fraction as it would from the samples.
constexpr unsigned kAlphaSteps = 1u << 16;

// The image as the renderer's pixels, so that the command line's own encoding
// (image/image.h: aov_image) writes it: only the AOV's field is read there.
Frame frame_of(const Image &image) {
    const std::size_t pixels = std::size_t(image.width) * image.height;
    const bool alpha = image.aov == Aov::color && image.channels == 4;
    const unsigned channels = alpha ? 4 : channels_of(image.aov);
    const std::size_t held = image.aov == Aov::id ? image.ids.size() : image.values.size();
    if (image.channels != channels || held != pixels * std::max(1u, channels)) {
        throw InputError(std::string("a ") + name_of(image.aov) + " image of " + std::to_string(image.width) + "x" +
                         std::to_string(image.height) + " pixels holds " + std::to_string(channels) +
                         " channel(s) a pixel, got " + std::to_string(image.channels) + " channel(s) and " +
                         std::to_string(held) + " values");
    }
    Frame frame{image.width, image.height, 0, alpha ? kAlphaSteps : 0, LargeVector<kernel::PixelOut>(pixels)};
    for (std::size_t i = 0; i < pixels; ++i) {
        kernel::PixelOut &p = frame.pixels[i];
        const float *v = image.values.data() + channels * i;
        switch (image.aov) {
        case Aov::color:
            p.color = {v[0], v[1], v[2]};
            if (alpha) p.coverage = std::uint32_t(std::lround(std::clamp(v[3], 0.0f, 1.0f) * kAlphaSteps));
            break;
        case Aov::normal: p.normal = {image.values[3 * i], image.values[3 * i + 1], image.values[3 * i + 2]}; break;
        case Aov::depth: p.depth = image.values[i]; break;
        case Aov::id: p.id = image.ids[i]; break;
        }
    }
    return frame;
}

}  // namespace

Aov aov_from_name(std::string_view name) {
    const std::optional<cylcast::Aov> aov = parse_aov(name);
    if (!aov) throw InputError("aov must be \"color\", \"id\", \"depth\" or \"normal\", got \"" + std::string(name) + "\"");
    return Aov(int(*aov));
}

const char *name_of(Aov aov) {
    return aov_name(internal(aov));
}

Image blank_image(Aov aov, unsigned width, unsigned height) {
    Image image{aov, width, height, channels_of(aov), {}, {}};
    const std::size_t pixels = std::size_t(width) * height;
    if (aov == Aov::id) {
        image.ids.reserve(pixels);
    } else {
        image.values.reserve(pixels * image.channels);
    }
    return image;
}

void append_band(Image &image, const Frame &band) {
    if (image.aov == Aov::id) {
        for (const kernel::PixelOut &p : band.pixels) image.ids.push_back(p.id);
        return;
    }
    const cylcast::Image floats = aov_image(band, internal(image.aov), false);
    image.channels = floats.channels;  // colour behind a transparent background: RGBA
    image.values.insert(image.values.end(), floats.samples.begin(), floats.samples.end());
}

void save(const Image &image, const std::filesystem::path &path, bool preview) {
    const bool eight_bit = check_output_path(path) == FileFormat::png;
    check_aov_encoding(internal(image.aov), eight_bit, preview);
    write_image(path, aov_image(frame_of(image), internal(image.aov), eight_bit, preview));
}

}  // namespace cylcast::api
