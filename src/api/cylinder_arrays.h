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

}  // namespace cylcast::api
