// Images: the AOVs of a render, and how they are written to files.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

#include "cylcast/export.h"

namespace cylcast::api {

enum class Aov { color, id, depth, normal, object };
// "color", "id", "depth", "normal", "object"; InputError for anything else.
CYLCAST_API Aov aov_from_name(std::string_view name);
CYLCAST_API const char *name_of(Aov aov);
CYLCAST_API std::span<const Aov> all_aovs();  // in the order above

// One AOV of a render, row-major from the top-left:
//   color:  3 floats a pixel, linear RGB; behind a transparent background 4, the fourth
//           the alpha (the pixel's coverage), the colour not premultiplied;
//   id:     in `ids`, cylinder index + 1 (in the order given), 0 for the background;
//   depth:  1 float a pixel, the distance from the eye (+infinity for the background);
//   normal: 3 floats a pixel, the outward unit normal (0 for the background);
//   object: in `ids`, the surface: the id of its first piece (the least id among the
//           pieces of one object, such as a tube's), a cylinder's own id where it is
//           a piece of none, 0 for the background.
struct Image {
    Aov aov = Aov::color;
    unsigned width = 0;
    unsigned height = 0;
    unsigned channels = 3;            // 0 for id and object; 4 for a transparent background's colour
    std::vector<float> values;        // color, depth, normal
    std::vector<std::uint32_t> ids;   // id, object
};

// As `cylcast render -o PATH` writes the AOV: .png (sRGB colour, 8-bit ids, a grey
// depth ramp, mapped normals) or .pfm (floats; not for ids). `preview`: the id
// AOV's false colours. Written to a temporary file renamed over PATH when complete;
// `cancel` set before the rename stops it with Cancelled and writes nothing.
CYLCAST_API void save(const Image &image, const std::filesystem::path &path, bool preview = false,
                      const std::atomic<bool> *cancel = nullptr);

// The checks `save` and a render to a file make first, so that a bad path is
// reported before the work: .png or .pfm, a folder that can take the file, and an
// AOV the format can hold (ids need .png; `preview` is for ids in a .png; a
// transparent colour needs .png). InputError naming the path otherwise.
CYLCAST_API void check_output(const std::filesystem::path &path, Aov aov, bool preview = false,
                              bool transparent = false);

}  // namespace cylcast::api
