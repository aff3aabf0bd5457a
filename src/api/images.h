// The public Image of an AOV, to and from the renderer's frames.
#pragma once

#include "cylcast/cylcast.h"
#include "render/renderer.h"

namespace cylcast::api {

// An empty image of the AOV, with room for width x height pixels.
Image blank_image(Aov aov, unsigned width, unsigned height);
// Puts the AOV of the band's pixels under the image's rows.
void append_band(Image &image, const Frame &band);

}  // namespace cylcast::api
