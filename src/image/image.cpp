#include "image/image.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <string>

#include "util/error.h"

namespace cylcast {
namespace {

std::uint8_t unit_to_byte(float v) {
    return std::uint8_t(std::round(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

Image blank(const Frame &frame, unsigned channels, bool eight_bit) {
    Image image{frame.width, frame.height, channels, eight_bit, {}};
    if (eight_bit) image.bytes.reserve(image.pixel_count() * channels);
    else image.samples.reserve(image.pixel_count() * channels);
    return image;
}

}  // namespace

std::optional<Aov> parse_aov(std::string_view name) {
    for (const AovInfo &info : kAovs) {
        if (name == info.name) return info.aov;
    }
    return std::nullopt;
}

const char *aov_name(Aov aov) {
    return kAovs[int(aov)].name;
}

unsigned aov_channels(Aov aov, bool alpha) {
    return aov == Aov::color && alpha ? 4 : kAovs[int(aov)].channels;
}

std::string aov_choices() {
    std::string text;
    for (std::size_t i = 0; i < kAovCount; ++i) {
        text += i == 0 ? "\"" : i + 1 == kAovCount ? " or \"" : ", \"";
        text += kAovs[i].name;
        text += "\"";
    }
    return text;
}

namespace {

std::uint8_t srgb_formula(float linear) {
    double c = std::clamp(double(linear), 0.0, 1.0);
    double encoded = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
    return std::uint8_t(std::lround(encoded * 255.0));
}

// threshold[k - 1]: the least float the formula encodes as k or more. The formula
// rises monotonically, so these 255 levels, found once by bisecting the bits of the
// floats in [0, 1], give every float the very byte the formula gives, by a binary
// search instead of a pow() per channel (which took a tenth of a second at 1080p).
const std::array<float, 255> &srgb_thresholds() {
    static const std::array<float, 255> thresholds = [] {
        std::array<float, 255> t{};
        for (int k = 1; k <= 255; ++k) {
            std::uint32_t lo = 0, hi = std::bit_cast<std::uint32_t>(1.0f);  // formula(hi) = 255 >= k
            while (lo < hi) {
                std::uint32_t mid = lo + (hi - lo) / 2;
                if (srgb_formula(std::bit_cast<float>(mid)) >= k) hi = mid; else lo = mid + 1;
            }
            t[std::size_t(k - 1)] = std::bit_cast<float>(lo);
        }
        return t;
    }();
    return thresholds;
}

// Floats in [0, 1) by their upper 16 bits (exponent and 7 bits of mantissa), which
// order them as the floats do: bucket[key] counts the thresholds at or below the least
// float of the bucket, so the byte is that count and the few thresholds (at most two)
// inside the bucket at or below the float: the binary search's byte in a step or two.
constexpr std::uint32_t kBucketShift = 16;
constexpr std::uint32_t kBuckets = std::bit_cast<std::uint32_t>(1.0f) >> kBucketShift;

const std::array<std::uint8_t, kBuckets> &srgb_buckets() {
    static const std::array<std::uint8_t, kBuckets> buckets = [] {
        const std::array<float, 255> &t = srgb_thresholds();
        std::array<std::uint8_t, kBuckets> b{};
        for (std::uint32_t key = 0; key < kBuckets; ++key) {
            const float least = std::bit_cast<float>(key << kBucketShift);
            b[key] = std::uint8_t(std::upper_bound(t.begin(), t.end(), least) - t.begin());
        }
        return b;
    }();
    return buckets;
}

}  // namespace

std::uint8_t srgb_encode(float linear) {
    const std::array<float, 255> &t = srgb_thresholds();
    const std::uint32_t key = std::bit_cast<std::uint32_t>(linear) >> kBucketShift;
    if (key >= kBuckets) {  // 1 and above, negative, or NaN
        return std::uint8_t(std::upper_bound(t.begin(), t.end(), linear) - t.begin());
    }
    std::uint32_t level = srgb_buckets()[key];
    while (level < 255 && t[level] <= linear) ++level;
    return std::uint8_t(level);
}

void check_aov_encoding(Aov aov, bool eight_bit, bool preview, bool alpha) {
    if (alpha && aov == Aov::color && !eight_bit) {
        throw InputError("a transparent background needs an image with alpha, and PFM has none: give -o a .png name");
    }
    if (preview && (aov == Aov::color || aov == Aov::normal)) {
        throw InputError(std::string("--preview is for --aov id and object (false colours) and depth (a grey ramp); the ") +
                         aov_name(aov) + " AOV is viewable as it is: leave --preview out");
    }
    if (preview && !eight_bit) throw InputError("--preview writes an 8-bit image to look at: give -o a .png name");
    if (holds_ids(aov) && !eight_bit)
        throw InputError(std::string("the ") + aov_name(aov) + " AOV is written as an 8-bit PNG, not a float image");
}

float depth_ramp_level(float depth, float near, float far) {
    if (!std::isfinite(depth)) return 0;
    if (!(far > near)) return 128;
    double f = std::clamp((double(depth) - near) / (double(far) - near), 0.0, 1.0);
    return float(std::round(255.0 - f * (255.0 - 32.0)));
}

std::array<std::uint8_t, 3> id_preview_color(std::uint32_t id) {
    if (id == 0) return {0, 0, 0};
    // The hue steps round the circle by the golden ratio, so that consecutive ids (a
    // small scene's 1..9) lie far apart; the saturation, 0.5 to 0.9, comes from the
    // finaliser of MurmurHash3 and parts ids whose hues come close. Full value: bright.
    std::uint32_t h = id;
    h ^= h >> 16;
    h *= 0x85ebca6bu;
    h ^= h >> 13;
    h *= 0xc2b2ae35u;
    h ^= h >> 16;
    double hue = std::fmod(double(id) * 0.6180339887498949, 1.0) * 6.0;
    double sat = 0.5 + 0.4 * double(h & 0xffu) / 255.0;
    int sector = std::min(int(hue), 5);
    double f = hue - sector;
    double p = 1 - sat, q = 1 - sat * f, t = 1 - sat * (1 - f);
    const double rgb[6][3] = {{1, t, p}, {q, 1, p}, {p, 1, t}, {p, q, 1}, {t, p, 1}, {1, p, q}};
    auto byte = [](double v) { return std::uint8_t(std::lround(v * 255.0)); };
    return {byte(rgb[sector][0]), byte(rgb[sector][1]), byte(rgb[sector][2])};
}

// Coverage as alpha: 8-bit, rounded to nearest in integers; or the fraction.
std::uint8_t alpha_byte(std::uint32_t coverage, unsigned samples) {
    return std::uint8_t((std::uint64_t(coverage) * 255 + samples / 2) / samples);
}
float alpha_fraction(std::uint32_t coverage, unsigned samples) {
    return float(double(coverage) / samples);
}

// One pixel's AOV, as aov_image writes it into an 8-bit image.
void append_bytes(LargeVector<std::uint8_t> &out, const kernel::PixelOut &p, Aov aov, unsigned alpha_samples,
                  bool preview) {
    switch (aov) {
        case Aov::color:
            for (int c = 0; c < 3; ++c) out.push_back(srgb_encode(p.color[c]));
            if (alpha_samples != 0) out.push_back(alpha_byte(p.coverage, alpha_samples));
            break;
        case Aov::id:
        case Aov::object:
            if (preview) {
                for (std::uint8_t v : id_preview_color(p.id)) out.push_back(v);
            } else {
                for (int c = 0; c < 3; ++c) out.push_back(std::uint8_t((p.id >> (8 * c)) & 0xffu));
            }
            break;
        case Aov::normal:
            for (int c = 0; c < 3; ++c) out.push_back(unit_to_byte(p.normal[c] * 0.5f + 0.5f));
            break;
        case Aov::depth: break;  // a ramp, made of the floats by finish_image
    }
}

// One pixel's AOV as floats: the values themselves.
void append_floats(LargeVector<float> &out, const kernel::PixelOut &p, Aov aov, unsigned alpha_samples) {
    switch (aov) {
        case Aov::color:
            for (int c = 0; c < 3; ++c) out.push_back(p.color[c]);
            if (alpha_samples != 0) out.push_back(alpha_fraction(p.coverage, alpha_samples));
            break;
        case Aov::depth: out.push_back(p.depth); break;
        case Aov::normal:
            for (int c = 0; c < 3; ++c) out.push_back(p.normal[c]);
            break;
        case Aov::id:
        case Aov::object: break;  // refused by check_aov_encoding
    }
}

Image aov_image(const Frame &frame, Aov aov, bool eight_bit, bool preview) {
    const bool alpha = aov == Aov::color && frame.alpha_samples != 0;
    check_aov_encoding(aov, eight_bit, preview);  // a float RGBA image is for comparing: PFM refuses it
    const bool ramp = aov == Aov::depth && eight_bit;
    Image image = blank(frame, aov == Aov::depth ? 1 : alpha ? 4 : 3, eight_bit && !ramp);
    if (ramp) image.pending = Pending::depth_ramp;
    const unsigned alpha_samples = alpha ? frame.alpha_samples : 0;
    for (const kernel::PixelOut &p : frame.pixels) {
        if (image.eight_bit) append_bytes(image.bytes, p, aov, alpha_samples, preview);
        else append_floats(image.samples, p, aov, alpha_samples);
    }
    return image;
}

Image finish_image(Image image) {
    if (image.pending == Pending::depth_ramp) {
        float near = HUGE_VALF, far = -HUGE_VALF;
        for (float d : image.samples) {
            if (std::isfinite(d)) near = std::min(near, d), far = std::max(far, d);
        }
        image.bytes.reserve(image.samples.size());
        for (float d : image.samples) image.bytes.push_back(std::uint8_t(depth_ramp_level(d, near, far)));
        release(image.samples);
        image.eight_bit = true;
        image.pending = Pending::none;
    }
    return image;
}

void reserve_image(Image &image, std::size_t pixels, Aov aov, bool eight_bit, bool alpha) {
    const std::size_t channels = holds_ids(aov) ? 3 : aov_channels(aov, alpha);
    if (eight_bit && aov != Aov::depth) image.bytes.reserve(pixels * channels);
    else image.samples.reserve(pixels * channels);  // a depth ramp is made of the floats
}

void append_rows(Image &image, const Image &below) {
    if (image.height == 0) {  // keeps the caller's reserved samples
        image.width = below.width;
        image.channels = below.channels;
        image.eight_bit = below.eight_bit;
        image.pending = below.pending;
    }
    image.height += below.height;
    image.samples.insert(image.samples.end(), below.samples.begin(), below.samples.end());
    image.bytes.insert(image.bytes.end(), below.bytes.begin(), below.bytes.end());
}

std::vector<std::uint32_t> frame_ids(const Frame &frame) {
    std::vector<std::uint32_t> ids;
    ids.reserve(frame.pixels.size());
    for (const kernel::PixelOut &p : frame.pixels) ids.push_back(p.id);
    return ids;
}

std::vector<std::uint32_t> decode_ids(const Image &image) {
    if (!image.eight_bit || image.channels < 3) {
        throw InputError("an id image must be an 8-bit RGB PNG, got " + std::to_string(image.channels) + " channel(s)" +
                         (image.eight_bit ? "" : " of floats"));
    }
    std::vector<std::uint32_t> ids(image.pixel_count());
    for (std::size_t i = 0; i < ids.size(); ++i) {
        const std::uint8_t *p = image.bytes.data() + i * image.channels;
        ids[i] = std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16;
    }
    return ids;
}

}  // namespace cylcast
