// Cylinders from arrays (api::CylinderArrays), checked by the rules of the scene
// file's cylinders, each message naming the array, the row and the value.
#pragma once

#include <string>

#include "cylcast/cylcast.h"
#include "scene/scene.h"
#include "util/huge_pages.h"

namespace cylcast::api {

// Throws InputError("<source>: radius[3] must be > 0, got -1").
LargeVector<CylinderDesc> read_cylinders(const CylinderArrays &arrays, const std::string &source);

// The tubes' pieces after `out`'s cylinders, tube t of object t: "<source>:
// tubes.offsets[2] must be > tubes.offsets[1] (4) and <= 9, got 3".
void append_tubes(const TubeArrays &arrays, const std::string &source, LargeVector<CylinderDesc> &out);

}  // namespace cylcast::api
