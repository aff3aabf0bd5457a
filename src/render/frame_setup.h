// Scene -> device layout: the one reduction both backends start from, so they
// compute with the very same floats. Done in double precision, rounded once.
#pragma once

#include <vector>

#include "accel/bvh_builder.h"
#include "accel/wide_bvh.h"
#include "kernel/kernel.h"
#include "scene/scene.h"

namespace cylcast {

struct DeviceScene {
    kernel::FrameParams frame{};
    LargeVector<kernel::Cylinder> cylinders;  // in the order of the BVH's leaves
    std::vector<kernel::Light> lights;
    NodeArray nodes;
    WideBvh wide;  // the CPU's layout of the same hierarchy
    unsigned bvh_depth = 0;
    float reach = 0;  // the largest coordinate of any ray's origin, for the boxes' padding

    unsigned width() const { return frame.width; }
    unsigned height() const { return frame.height; }
    // What the kernel walks: the wide layout where the scene has it (and not
    // `binary_only`), else the binary nodes the shader walks.
    kernel::SceneData data(bool binary_only = false) const {
        static const kernel::WideNode no_nodes{};  // a wide layout with only a leaf or no root has no node
        const kernel::WideNode *wide_nodes = wide.nodes.empty() ? &no_nodes : wide.nodes.data();
        return {cylinders.data(), lights.data(), nodes.data(), binary_only || !wide.built ? nullptr : wide_nodes,
                wide.root};
    }
};

// `threads` builds the BVH (0: one per hardware thread). The wide layout, which only
// the CPU backend walks, is left out without `wide_layout`; add_wide_layout adds it.
// The scene's cylinders are freed as soon as they are converted, before the BVH's
// arrays are allocated: pass the scene with std::move where it is not needed after.
DeviceScene prepare_scene(Scene scene, unsigned threads = 0, bool wide_layout = true);
void add_wide_layout(DeviceScene &scene);

}  // namespace cylcast
