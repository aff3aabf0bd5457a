// Scene -> device layout: the one reduction both backends start from, so they
// compute with the very same floats. Done in double precision, rounded once.
#pragma once

#include <span>
#include <vector>

#include "accel/bvh_builder.h"
#include "accel/wide_bvh.h"
#include "kernel/kernel.h"
#include "scene/framing.h"
#include "scene/scene.h"

namespace cylcast {

struct DeviceScene {
    kernel::FrameParams frame{};
    LargeVector<kernel::Cylinder> cylinders;  // in the order of the BVH's leaves
    LargeVector<kernel::SegmentShape> shapes;  // one a cylinder in the same order where any shape is not a capsule; else none
    bool shaped = false;                        // any cylinder is not plain (kernel.h: SceneData::shaped)
    std::vector<kernel::Light> lights;
    std::vector<float> materials;  // each material's specular weight; 0 is the scene's
    BoundingSphere bounds;         // of the cylinders, for the fog that follows the view (else empty)
    FogDesc fog;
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
        return {cylinders.data(), lights.data(), nodes.data(), materials.data(),
                binary_only || !wide.built ? nullptr : wide_nodes, wide.root, shapes.empty() ? nullptr : shapes.data(),
                shaped};
    }
};

// A render that writes no colour needs the centre ray alone (trace.h): one sample a
// pixel, no light and no occlusion, whose ids, depths and normals are the full
// render's to the bit.
void keep_centre_rays_only(SceneSettings &scene);

// `threads` builds the BVH (0: one per hardware thread). The wide layout, which only
// the CPU backend walks, is left out without `wide_layout`; add_wide_layout adds it.
// The scene's cylinders are freed as soon as they are converted, before the BVH's
// arrays are allocated: pass the scene with std::move where it is not needed after.
// A scene without a camera is framed first (scene/framing.h). The boxes are padded
// for rays that start at coordinates up to `reach` (ray_origin_reach), and at least
// for the scene's own camera: a turntable passes the largest of all its frames.
// `tree`: the walk the BVH is shaped for (accel/bvh_builder.h), any walk's hits the same.
DeviceScene prepare_scene(Scene scene, unsigned threads = 0, bool wide_layout = true, float reach = 0,
                          TreeFor tree = TreeFor::binary_walk);
// The same from the settings and the cylinders apart (with a share's scene-file
// indices: Scene::indices); `consumed`, where given (the
// cylinders themselves, which nothing reads after), is freed once converted.
DeviceScene prepare_scene(SceneSettings scene, const LargeVector<CylinderDesc> &cylinders,
                          const LargeVector<std::uint32_t> &indices, LargeVector<CylinderDesc> *consumed,
                          unsigned threads, bool wide_layout, float reach, TreeFor tree = TreeFor::binary_walk);
// The largest coordinate of a ray that starts on the cylinder (at a hit).
float origin_reach(const CylinderDesc &cylinder);
// The largest coordinate of any camera ray's origin under `camera`.
float ray_origin_reach(const CameraDesc &camera, const ImageDesc &image);
// Another view of the same cylinders: the camera and the lights (lights in the
// camera's space turn with it). The boxes must already hold its rays' origins.
void set_view(DeviceScene &scene, const CameraDesc &camera, std::span<const LightDesc> lights);
// `keep_binary` false: the binary nodes are given back as the wide ones are made, for a
// scene only the CPU's walk will read (data() never reads them beside a wide layout).
void add_wide_layout(DeviceScene &scene, bool keep_binary = true);
// The figure's features the scene uses (layout.h: FEATURE_*), for the shader's
// specialization: a superset of what its values ask for.
std::uint32_t scene_features(const DeviceScene &scene);
// The lights and then the material table, as the shader reads them from one texel buffer.
std::vector<std::uint32_t> light_texels(const DeviceScene &scene);
// Frees the cylinders and the hierarchy, keeping the frame and the lights: all that
// a renderer holding its own copy needs for set_view.
void release_arrays(DeviceScene &scene);

}  // namespace cylcast
