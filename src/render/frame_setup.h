// Scene -> device layout: the one reduction both backends start from, so they
// compute with the very same floats. Done in double precision, rounded once.
#pragma once

#include <vector>

#include "kernel/kernel.h"
#include "scene/scene.h"

namespace cylcast {

struct DeviceScene {
    kernel::FrameParams frame{};
    std::vector<kernel::Cylinder> cylinders;
    std::vector<kernel::Light> lights;

    unsigned width() const { return frame.width; }
    unsigned height() const { return frame.height; }
    kernel::SceneData data() const { return {cylinders.data(), lights.data()}; }
};

DeviceScene prepare_scene(const Scene &scene);

}  // namespace cylcast
