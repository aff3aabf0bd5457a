// The scene split's shares: which rank holds which cylinders, and what every share
// takes from the whole scene (scene.h: WholeScene), so that each rank frames, fogs
// and pads exactly as one process holding every cylinder would.
#pragma once

#include <span>

#include "cylcast/distributed.h"
#include "scene/scene.h"

namespace cylcast {

// Every rank's cylinders (a share each, disjoint, their scene-file indices kept) dealt
// out anew by a spatial split: the ranks sort their cylinders' keys (a Morton code of
// the centre in the whole scene's box, then the index) by regular sampling, and each
// gets a run of about 1/P of them, in scene-file order. The settings get `whole`.
// `consumed`, where given (the share's cylinders, which nothing reads after), is freed
// as soon as they are sent.
Scene split_by_space(const Scene &share, api::Exchange &exchange, LargeVector<CylinderDesc> *consumed = nullptr);

// Each value the greatest over every rank's (none NaN): for the framing's fit
// (scene/framing.h: Greatest).
void all_max(api::Exchange &exchange, std::span<double> values);

// The whole scene's bounds and ray reach, from every rank's share.
WholeScene whole_scene(const Scene &share, api::Exchange &exchange);

}  // namespace cylcast
