// Scenes that are valid but most likely not what their author meant: each gets one
// warning line, and renders as asked.
#pragma once

#include <string>
#include <vector>

#include "scene/scene.h"

namespace cylcast {

// Colours of 0-255 habits (every cylinder's colour above 1 somewhere), and an eye
// inside a capped cylinder, which then fills the image with its inside. `source`
// names the input. Linear in the cylinders.
std::vector<std::string> likely_mistakes(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders,
                                         const std::string &source);
inline std::vector<std::string> likely_mistakes(const Scene &scene, const std::string &source) {
    return likely_mistakes(scene, scene.cylinders, source);
}

}  // namespace cylcast
