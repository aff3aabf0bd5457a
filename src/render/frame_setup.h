// Scene -> device layout: the one reduction both backends start from, so they
// compute with the very same floats. Done in double precision, rounded once.
#pragma once

#include <vector>

#include "accel/bvh_builder.h"
#include "kernel/kernel.h"
#include "scene/scene.h"

namespace cylcast {

struct DeviceScene {
    kernel::FrameParams frame{};
    LargeVector<kernel::Cylinder> cylinders;  // in the order of the BVH's leaves
    std::vector<kernel::Light> lights;
    NodeArray nodes;
    unsigned bvh_depth = 0;
    // Tells scenes apart for the Vulkan backend, which uploads a scene once for all
    // its bands: every prepare_scene gives a new one; 0, a scene made by hand, is
    // uploaded every time.
    std::uint64_t generation = 0;

    unsigned width() const { return frame.width; }
    unsigned height() const { return frame.height; }
    kernel::SceneData data() const { return {cylinders.data(), lights.data(), nodes.data()}; }
};

// `threads` builds the BVH (0: one per hardware thread).
DeviceScene prepare_scene(const Scene &scene, unsigned threads = 0);

}  // namespace cylcast
