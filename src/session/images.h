// The public Image of an AOV, to and from the renderer's frames and the images that
// are written to files.
#pragma once

#include "cylcast/image.h"
#include "frame/frame.h"
#include "image/image.h"

namespace cylcast::session {

// An empty image of the AOV, with room for width x height pixels; `alpha`: a colour
// behind a transparent background, RGBA.
api::Image blank_image(api::Aov aov, unsigned width, unsigned height, bool alpha);
// Puts the AOV of the band's pixels under the image's rows.
void append_band(api::Image &image, const Frame &band);
// The image as `cylcast render -o` encodes it for a file (aov_image), made a band of
// rows at a time: no per-pixel records are held for more than a band.
Image file_image(const api::Image &image, bool eight_bit, bool preview);

}  // namespace cylcast::session
