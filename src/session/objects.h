// The object AOV and the outlines' surfaces: each id's object, as an id itself. A
// piece of an object (CylinderDesc::object: a tube, the halves of a bond) has the id
// of the object's first piece, the least index among them, + 1; a cylinder of its own
// keeps its own id; the background is 0. So no two surfaces share a value, and it
// fits the id image's 24 bits.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "cylcast/distributed.h"
#include "frame/frame.h"
#include "scene/scene.h"

namespace cylcast::session {

// Indexed by id, from 0 (the background) to the whole scene's count. A share of a
// scene split (`exchange` set, called by every rank alike) learns the other shares'
// from them, 4 bytes a cylinder of the whole scene.
std::vector<std::uint32_t> object_ids(const Scene &scene, api::Exchange *exchange);

// The rows' ids replaced by their objects (the object AOV).
void show_objects(Frame &rows, std::span<const std::uint32_t> objects);

}  // namespace cylcast::session
