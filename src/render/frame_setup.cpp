#include "render/frame_setup.h"

#include "accel/bvh_builder.h"
#include "scene/framing.h"
#include "scene/materials.h"
#include "render/shape_setup.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <glm/geometric.hpp>
#include <bit>
#include <cstring>
#include <numbers>

#include "util/error.h"

namespace cylcast {
namespace {

// At most 2N nodes: node references keep a node's or cylinder's number below bit 29.
static_assert(2 * std::uint64_t(kMaxCylinders) <= kernel::NODE_FIRST_MASK);

glm::vec3 to_float(const glm::dvec3 &v) { return glm::vec3(v); }

// The camera's axes, in double: right, up and towards the viewer.
struct ViewBasis {
    glm::dvec3 right, up, back;
};

ViewBasis view_basis(const CameraDesc &cam) {
    glm::dvec3 forward = glm::normalize(glm::dvec3(cam.target) - glm::dvec3(cam.eye));
    glm::dvec3 right = glm::normalize(glm::cross(forward, glm::dvec3(cam.up)));
    return {right, glm::cross(right, forward), -forward};
}

// Half the view's height: in scene units at distance 1 for a pinhole, in scene
// units for an orthographic camera.
kernel::CameraRays camera_rays(const CameraDesc &cam, unsigned width, unsigned height) {
    const ViewBasis b = view_basis(cam);
    const bool orthographic = cam.projection == Projection::orthographic;
    const double half_height = orthographic ? 0.5 * double(cam.height)
                                            : std::tan(double(cam.fov_degrees) * std::numbers::pi / 360.0);
    const double half_width = half_height * double(width) / double(height);
    const glm::dvec3 corner = -b.right * half_width + b.up * half_height;
    const glm::dvec3 step_x = b.right * (2.0 * half_width / double(width));
    const glm::dvec3 step_y = -b.up * (2.0 * half_height / double(height));

    kernel::CameraRays rays{};
    const glm::dvec3 eye(cam.eye);
    if (orthographic) {
        rays.origin = to_float(eye + corner);
        rays.corner = to_float(-b.back);
        rays.origin_step_x = to_float(step_x);
        rays.origin_step_y = to_float(step_y);
    } else {
        rays.origin = to_float(eye);
        rays.corner = to_float(-b.back + corner);
        rays.step_x = to_float(step_x);
        rays.step_y = to_float(step_y);
    }
    return rays;
}

// A shape that is not today's cylinder is its bounding cylinder here, with its pieces
// in `shape` (render/shape_setup.h).
kernel::Cylinder device_cylinder(const CylinderDesc &c, std::uint32_t index, std::uint32_t material,
                                 kernel::SegmentShape &shape) {
    kernel::Cylinder out{};
    if (c.plain()) {
        glm::dvec3 span = glm::dvec3(c.top) - glm::dvec3(c.base);
        double height = glm::length(span);
        out.base = c.base;
        out.radius = c.radius;
        out.axis = to_float(span / height);
        out.height = float(height);
    } else {
        shape = device_shape(c, out);
    }
    out.albedo = c.color;
    out.flags = index << kernel::CYLINDER_INDEX_SHIFT | material << kernel::CYLINDER_MATERIAL_SHIFT |
                (c.ends == kCapped ? kernel::CYLINDER_CAPPED : 0u);
    if (c.plain()) shape = cylinder_shape(out);
    return out;
}

glm::dvec3 in_world(const ViewBasis &camera, glm::dvec3 v) {
    return camera.right * v.x + camera.up * v.y + camera.back * v.z;
}

// A camera-space point light sits at its position from the eye, in the camera's axes.
kernel::Light device_light(const LightDesc &l, const CameraDesc &view, const ViewBasis &camera) {
    const bool in_camera = l.space == LightSpace::camera;
    kernel::Light out{};
    out.color = l.color;
    if (l.positional) {
        const glm::dvec3 p(l.position);
        out.to_light = to_float(in_camera ? glm::dvec3(view.eye) + in_world(camera, p) : p);
        out.kind = l.falloff == Falloff::inverse_square ? kernel::LIGHT_POINT_INVERSE_SQUARE : kernel::LIGHT_POINT;
        return out;
    }
    const glm::dvec3 d(l.direction);
    out.to_light = to_float(-glm::normalize(in_camera ? in_world(camera, d) : d));
    out.kind = kernel::LIGHT_DIRECTIONAL;
    return out;
}

// How far into the fog a distance is, as the kernel scales it (lighting.h: fogged).
// Start and end from the bounding sphere as the eye sees it: from its nearest point to
// its farthest.
void set_fog(kernel::FrameParams &f, const FogDesc &fog, const BoundingSphere &bounds, const CameraDesc &camera,
             glm::vec3 background) {
    f.fog_scale = 0;
    if (!fog.enabled) return;
    double start = fog.start, end = fog.end;
    if (fog.automatic) {
        const double distance = glm::length(glm::dvec3(camera.eye) - bounds.centre);
        start = std::max(0.0, distance - bounds.radius);
        end = distance + bounds.radius;
    }
    const double scale = end > start ? 1 / (end - start) : double(kernel::FOG_MAX_SCALE);
    f.fog_start = float(start);
    f.fog_scale = float(std::min(scale, double(kernel::FOG_MAX_SCALE)));
    f.fog_color = fog.has_color ? fog.color : background;
}

}  // namespace

float largest_coordinate(glm::vec3 v) {
    return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
}

float origin_reach(const CylinderDesc &c) {
    return std::max(largest_coordinate(c.base), largest_coordinate(c.top)) + c.largest_radius();
}

// Where camera rays start: the eye, or anywhere on an orthographic camera's image
// rectangle, whose largest coordinate is at one of its corners.
float origin_reach(const kernel::CameraRays &rays, unsigned width, unsigned height) {
    float reach = 0;
    for (unsigned corner = 0; corner < 4; ++corner) {
        const float x = float(corner & 1u ? width : 0u), y = float(corner & 2u ? height : 0u);
        reach = std::max(reach, largest_coordinate(rays.origin + rays.origin_step_x * x + rays.origin_step_y * y));
    }
    return reach;
}

constexpr std::size_t kForgetStep = std::size_t(1) << 16;

// The cylinders in the order the BVH's leaves name them, each keeping its index.
// Rays start at the eye or at a hit, anywhere on a cylinder (within its radius of the
// axis' ends' coordinates), so boxes are padded for the largest of those.
void build_hierarchy(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders,
                     const LargeVector<std::uint32_t> &indices, LargeVector<CylinderDesc> *consumed, unsigned threads,
                     bool wide_layout, float reach, TreeFor tree, DeviceScene &out) {
    out.cylinders.reserve(cylinders.size());
    const bool shaped = std::any_of(cylinders.begin(), cylinders.end(), [](const CylinderDesc &c) { return !c.plain(); });
    const bool records = needs_shape_records(cylinders);
    out.shaped = shaped;
    if (records) out.shapes.reserve(cylinders.size());
    MaterialTable materials(scene.material.specular);
    for (std::size_t i = 0; i < cylinders.size(); ++i) {
        const CylinderDesc &c = cylinders[i];
        const std::uint32_t index = indices.empty() ? std::uint32_t(i) : indices[i];
        kernel::SegmentShape shape{};
        kernel::Cylinder &device =
            out.cylinders.emplace_back(device_cylinder(c, index, materials.entry(c, index), shape));
        // Among shapes, whose ends are their own, the capped bit says capsule.
        if (shaped) {
            device.flags &= ~kernel::CYLINDER_CAPSULE;
            if (is_capsule(c)) device.flags |= kernel::CYLINDER_CAPSULE;
        }
        if (records) out.shapes.push_back(shape);
        reach = std::max(reach, origin_reach(c));
        // What is converted is given back as it goes, so the scene and its device form
        // never stand whole side by side.
        if (consumed != nullptr && i % kForgetStep == kForgetStep - 1) forget_front(*consumed, i + 1);
    }
    out.materials = materials.weights();
    if (consumed != nullptr) release(*consumed);
    out.reach = reach;
    Bvh bvh = build_bvh(out.cylinders, records ? &out.shapes : nullptr, threads, reach, tree);
    out.nodes = std::move(bvh.nodes);
    if (wide_layout) add_wide_layout(out);
    out.bvh_depth = bvh.depth;
}

void keep_centre_rays_only(SceneSettings &scene) {
    scene.image.spp = 1;
    scene.lights.clear();
    scene.occlusion.samples = 0;
}

void release_arrays(DeviceScene &scene) {
    release(scene.cylinders);
    release(scene.shapes);
    release(scene.nodes);
    release(scene.wide.nodes);
}

void add_wide_layout(DeviceScene &scene, bool keep_binary) {
    if (!scene.wide.built) scene.wide = keep_binary ? widen(scene.nodes) : widen_consuming(scene.nodes);
}

float ray_origin_reach(const CameraDesc &camera, const ImageDesc &image) {
    const unsigned width = unsigned(image.width), height = unsigned(image.height);
    // The kernel's float origin, not the double one, is what the boxes must hold.
    return origin_reach(camera_rays(camera, width, height), width, height) * (1 + 0x1p-20f);
}

void set_view(DeviceScene &scene, const CameraDesc &camera, std::span<const LightDesc> lights) {
    scene.frame.camera = camera_rays(camera, scene.frame.width, scene.frame.height);
    const ViewBasis basis = view_basis(camera);
    scene.lights.clear();
    for (const LightDesc &l : lights) scene.lights.push_back(device_light(l, camera, basis));
    scene.frame.light_count = unsigned(scene.lights.size());
    set_fog(scene.frame, scene.fog, scene.bounds, camera, scene.frame.background);
}

std::uint32_t scene_features(const DeviceScene &scene) {
    const kernel::FrameParams &f = scene.frame;
    const std::uint32_t shapes = (scene.shaped ? kernel::FEATURE_SHAPES : 0u) |
                                 (scene.shapes.empty() ? 0u : kernel::FEATURE_SHAPE_RECORDS);
    if (f.mode == kernel::MODE_RAYS) return kernel::FEATURE_RAYS | shapes;  // the host shades (src/split/)
    std::uint32_t features = shapes;
    if (f.occlusion_rays > 0) features |= kernel::FEATURE_OCCLUSION;
    if (f.fog_scale != 0) features |= kernel::FEATURE_FOG;
    if (std::any_of(scene.materials.begin(), scene.materials.end(), [](float w) { return w != 0; }))
        features |= kernel::FEATURE_HIGHLIGHTS;
    if (std::any_of(scene.lights.begin(), scene.lights.end(),
                    [](const kernel::Light &l) { return l.kind != kernel::LIGHT_DIRECTIONAL; }))
        features |= kernel::FEATURE_POINT_LIGHTS;
    return features;
}

std::vector<std::uint32_t> light_texels(const DeviceScene &scene) {
    static_assert(sizeof(kernel::Light) == 8 * sizeof(std::uint32_t), "two texels of four");
    std::vector<std::uint32_t> texels(scene.lights.size() * 8);
    if (!scene.lights.empty()) std::memcpy(texels.data(), scene.lights.data(), scene.lights.size() * sizeof(kernel::Light));
    for (float weight : scene.materials) texels.push_back(std::bit_cast<std::uint32_t>(weight));
    texels.resize((texels.size() + 3) / 4 * 4, 0);
    return texels;
}

DeviceScene prepare_scene(Scene scene, unsigned threads, bool wide_layout, float reach, TreeFor tree) {
    return prepare_scene(scene, scene.cylinders, scene.indices, &scene.cylinders, threads, wide_layout, reach, tree);
}

DeviceScene prepare_scene(SceneSettings scene, const LargeVector<CylinderDesc> &cylinders,
                          const LargeVector<std::uint32_t> &indices, LargeVector<CylinderDesc> *consumed,
                          unsigned threads, bool wide_layout, float reach, TreeFor tree) {
    if (!indices.empty() && indices.size() != cylinders.size()) {
        throw std::logic_error("a share's indices do not match its cylinders");
    }
    if (!scene.has_camera) frame_scene(scene, cylinders, {});
    DeviceScene out;
    kernel::FrameParams &f = out.frame;
    f.width = unsigned(scene.image.width);
    f.height = unsigned(scene.image.height);
    f.background = scene.transparent ? glm::vec3(0) : scene.background;
    f.transparent = scene.transparent ? 1u : 0u;
    f.ambient = scene.ambient;
    f.shininess = unsigned(scene.material.shininess);
    // The bounds are a pass over every cylinder: made only for what follows them.
    const bool automatic_reach = scene.occlusion.samples > 0 && scene.occlusion.distance <= 0;
    if (automatic_reach || (scene.fog.enabled && scene.fog.automatic)) {
        out.bounds = scene.whole ? scene.whole->bounds : bounding_sphere(cylinders);
    }
    out.fog = scene.fog;
    f.occlusion_rays = unsigned(scene.occlusion.samples);
    f.occlusion_reach = automatic_reach ? float(out.bounds.radius * kAutomaticOcclusionShare)
                                        : scene.occlusion.distance;
    f.cylinder_count = unsigned(scene.whole ? scene.whole->cylinders : cylinders.size());
    f.samples = unsigned(scene.image.spp);
    f.shadows = scene.shadows ? 1u : 0u;
    set_view(out, scene.camera, scene.lights);

    reach = std::max(reach, ray_origin_reach(scene.camera, scene.image));
    if (scene.whole) reach = std::max(reach, scene.whole->reach);  // rays from other shares' hits
    build_hierarchy(scene, cylinders, indices, consumed, threads, wide_layout, reach, tree, out);
    f.node_count = unsigned(out.nodes.size());
    f.root = out.nodes.empty() ? kernel::NO_NODE : kernel::node_ref(out.nodes[0]);
    return out;
}

}  // namespace cylcast
