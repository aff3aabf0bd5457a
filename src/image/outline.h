// Outlines (render --outline): dark lines over the colour where the centre ray's id
// or depth jumps, as PyMOL's ray_trace_mode 1 draws them. A pass on the host over
// finished Frames, so that both backends, whose AOVs agree bit for bit, give the same
// bytes with outlines too; only the colour changes, the id, depth and normal stay as
// rendered.
//
// An edge lies between two pixels side by side (4-neighbours) where
//   - one is background (id 0) and the other is not, or their objects differ (the
//     surfaces that pieces such as a tube's make: OutlineStyle::objects), or
//   - both are cylinders and their depths differ by more than kOutlineDepthJump times
//     the nearer depth, as where a tube crosses itself.
// The line is drawn on the nearer side: a pixel next to an edge seeds the line unless
// the pixel across is nearer (background is farthest), so a silhouette's line lies on
// the cylinder and background never seeds. A line WIDTH pixels across is centred on
// its seeds: a pixel whose centre lies d pixels (Euclidean, between pixel centres)
// from the nearest seed takes coverage clamp(WIDTH / 2 + 1/2 - d, 0, 1) of the
// outline colour. So a seed is fully covered from WIDTH 1 up, a fractional width
// fades at its rim, and the total coverage across a straight edge is WIDTH.
#pragma once

#include <cstdint>
#include <span>

#include <glm/vec3.hpp>

#include "frame/frame.h"

namespace cylcast {

// Wider lines would cost a pass over 2 * 33 + 1 rows a pixel and hide the picture.
inline constexpr double kMaxOutlineWidth = 64;

// A cylinder's own pixels differ in depth by about a pixel's angular size (1/1000 of
// the depth at 1080p and a 60 degree view) over the tangent of the angle from
// grazing, so 5 % is crossed on a smooth surface only within a degree of grazing, at
// its silhouette; one surface seen past another is usually much farther behind.
inline constexpr double kOutlineDepthJump = 0.05;

struct OutlineStyle {
    double width = 1;             // pixels across a line, in (0, kMaxOutlineWidth]
    glm::vec3 color{0.0f};        // linear RGB, each in [0, 1]
    // Each id's object (objects[id], 0 for the background), as the object AOV gives
    // it; empty: every cylinder its own. Held by the caller while the style is used.
    std::span<const std::uint32_t> objects;
};

// Whether an edge lies between two neighbouring pixels, of these objects.
bool is_edge(const kernel::PixelOut &a, const kernel::PixelOut &b, std::span<const std::uint32_t> objects = {});

// The rows beyond the rows outlined that their outline looks at, on each side: the
// line's reach, and one more for the edges of the farthest seeds.
unsigned outline_halo(double width);

// Rows `rows` of the image, outlined. `window` holds them and outline_halo rows above
// and below them, except where the image ends there.
Frame outline_rows(const Frame &window, RowRange rows, const OutlineStyle &style);

// A whole image outlined.
Frame outline_frame(const Frame &image, const OutlineStyle &style);

// Outlines an image that arrives in bands, top to bottom. Rows come back once the
// rows below them that their outline needs are in, so the bytes do not depend on
// the bands (nor on the threads that rendered them); the last band returns the rest.
class BandOutliner {
public:
    BandOutliner(const OutlineStyle &style, unsigned image_height);
    // The rows that are now final, from where the last call's ended; maybe none.
    Frame add(const Frame &band);

private:
    void keep_from(unsigned row);

    OutlineStyle style_;
    unsigned image_height_;
    unsigned halo_;
    Frame window_;       // rows received that are still to be returned or looked at
    unsigned done_ = 0;  // rows returned
};

}  // namespace cylcast
