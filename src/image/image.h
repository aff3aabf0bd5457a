// Images: what a Frame's AOVs become on their way to a file, and what files are
// read back as for `cylcast diff`.
#pragma once

#include <array>
#include <cstdint>
#include <iterator>
#include <string>
#include <optional>
#include <string_view>
#include <vector>

#include "frame/frame.h"

namespace cylcast {

// The AOVs, the one table of their names and of the floats a pixel each holds in a
// render's image (0 for id, which holds integers): what every list of them reads.
// object: a pixel's surface, as an id (session/objects.h), written as ids are.
enum class Aov { color, id, depth, normal, object };
struct AovInfo {
    Aov aov;
    const char *name;
    unsigned channels;
};
inline constexpr AovInfo kAovs[] = {{Aov::color, "color", 3}, {Aov::id, "id", 0}, {Aov::depth, "depth", 1},
                                    {Aov::normal, "normal", 3}, {Aov::object, "object", 0}};
inline constexpr std::size_t kAovCount = std::size(kAovs);
static_assert(kAovs[0].aov == Aov::color && kAovs[1].aov == Aov::id && kAovs[2].aov == Aov::depth &&
              kAovs[3].aov == Aov::normal && kAovs[4].aov == Aov::object, "kAovs is indexed by Aov");
// The AOVs of integers a pixel, in the records' id: id and object.
constexpr bool holds_ids(Aov aov) { return aov == Aov::id || aov == Aov::object; }
std::optional<Aov> parse_aov(std::string_view name);
const char *aov_name(Aov aov);
// The channels of the AOV's image, behind a transparent background (`alpha`) too.
unsigned aov_channels(Aov aov, bool alpha = false);
// "\"color\", \"id\", \"depth\", \"normal\" or \"object\"", for messages.
std::string aov_choices();

// An encoding that needs the whole image, applied by finish_image (write_image does).
// depth_ramp: the image holds float depths (1 channel) that become the 8-bit grey
// ramp of the depth preview, spanning the finite depths of the whole frame, which are
// known only once its last band is in.
enum class Pending { none, depth_ramp };

// Interleaved samples, row-major from the top-left: an 8-bit image's in `bytes`, a
// float image's in `samples` (a byte a sample, not four: a 16384x16384 colour PNG is
// held in 0.8 GB before it is encoded).
struct Image {
    unsigned width = 0;
    unsigned height = 0;
    unsigned channels = 0;
    bool eight_bit = false;
    LargeVector<float> samples;
    Pending pending = Pending::none;  // then eight_bit is false until finish_image
    LargeVector<std::uint8_t> bytes;

    std::size_t pixel_count() const { return std::size_t(width) * height; }
    // Sample c of pixel i, in file units (0..255 for an 8-bit image).
    float sample(std::size_t i, unsigned c) const {
        const std::size_t at = i * channels + c;
        return eight_bit ? float(bytes[at]) : samples[at];
    }
};

// The AOV as the image written to a file, for programs by default:
//   color:  8-bit sRGB, or linear float; behind a transparent background (Frame.alpha_samples)
//           a fourth channel, alpha, each pixel's coverage (8-bit: 255 * coverage rounded;
//           float: the fraction), the colour not premultiplied;
//   id:     8-bit RGB, cylinder k (from 0, in file order) is k + 1 = r + 256 g + 65536 b, background 0;
//   depth:  float, t of the centre ray (distance from the eye), +infinity for the background;
//   normal: float, or 8-bit with each component mapped from [-1, 1] to [0, 255].
// and for people to look at (8-bit only):
//   depth:  8-bit grey (1 channel), always so in 8 bits: a ramp linear in t over the frame's finite
//           depths, nearest 255 (white) to farthest 32 (dark grey), background 0 (black); a frame
//           of one finite depth is 128 throughout. Pending::depth_ramp until finish_image.
//   id with `preview`: 8-bit RGB false colours, a hash of the id to a bright colour (its largest
//           channel 255), background black.
// Throws InputError for combinations that lose the AOV (float id, or a float preview) and for
// a preview of color or normal, which are viewable as they are.
Image aov_image(const Frame &frame, Aov aov, bool eight_bit, bool preview = false);
// The same check, before rendering; `alpha`: the background is transparent.
void check_aov_encoding(Aov aov, bool eight_bit, bool preview = false, bool alpha = false);

// Applies image.pending (see Pending) and returns the image as it is written.
Image finish_image(Image image);
// The levels of the depth preview: 255 nearest to 32 farthest over [near, far], 0 for a
// depth that is not finite (the background), 128 where near == far.
float depth_ramp_level(float depth, float near, float far);
// The false colour of an id in the id preview, 8-bit RGB: black for 0.
std::array<std::uint8_t, 3> id_preview_color(std::uint32_t id);

// Room for a whole image of `pixels` pixels of the AOV as aov_image makes it, so
// that append_rows copies no band twice.
void reserve_image(Image &image, std::size_t pixels, Aov aov, bool eight_bit, bool alpha);
// Puts `below`'s rows under `image`'s. reserve_image first.
void append_rows(Image &image, const Image &below);

std::uint8_t srgb_encode(float linear);

std::vector<std::uint32_t> frame_ids(const Frame &frame);
// Ids from an id image (8-bit RGB as written by aov_image).
std::vector<std::uint32_t> decode_ids(const Image &image);

}  // namespace cylcast
