// Scene -> device layout: the one reduction both backends start from, so they
// compute with the very same floats. Done in double precision, rounded once.
#pragma once

#include <vector>

#include "kernel/kernel.h"
#include "scene/scene.h"

namespace cylcast {

// spp samples as a grid x * y = spp, as square as spp's divisors allow.
struct SampleGrid {
    unsigned x = 1;
    unsigned y = 1;
};
SampleGrid sample_grid(int spp);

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
