#include "render/frame_setup.h"

#include "accel/bvh_builder.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>

namespace cylcast {
namespace {

// At most 2N nodes: node references keep a node's or cylinder's number below bit 29.
static_assert(2 * std::uint64_t(kMaxCylinders) <= kernel::NODE_FIRST_MASK);

glm::vec3 to_float(const glm::dvec3 &v) { return glm::vec3(v); }

kernel::CameraRays camera_rays(const CameraDesc &cam, unsigned width, unsigned height) {
    glm::dvec3 eye(cam.eye);
    glm::dvec3 forward = glm::normalize(glm::dvec3(cam.target) - eye);
    glm::dvec3 right = glm::normalize(glm::cross(forward, glm::dvec3(cam.up)));
    glm::dvec3 up = glm::cross(right, forward);
    double half_height = std::tan(double(cam.fov_degrees) * std::numbers::pi / 360.0);
    double half_width = half_height * double(width) / double(height);

    kernel::CameraRays rays{};
    rays.eye = to_float(eye);
    rays.corner = to_float(forward - right * half_width + up * half_height);
    rays.step_x = to_float(right * (2.0 * half_width / double(width)));
    rays.step_y = to_float(-up * (2.0 * half_height / double(height)));
    return rays;
}

kernel::Cylinder device_cylinder(const CylinderDesc &c, std::uint32_t index) {
    glm::dvec3 span = glm::dvec3(c.top) - glm::dvec3(c.base);
    double height = glm::length(span);
    kernel::Cylinder out{};
    out.base = c.base;
    out.radius = c.radius;
    out.axis = to_float(span / height);
    out.height = float(height);
    out.albedo = c.color;
    out.flags = index << kernel::CYLINDER_INDEX_SHIFT | (c.caps ? kernel::CYLINDER_CAPPED : 0u);
    return out;
}

kernel::Light device_light(const LightDesc &l) {
    kernel::Light out{};
    out.to_light = to_float(-glm::normalize(glm::dvec3(l.direction)));
    out.color = l.color;
    return out;
}

}  // namespace

// Applies order (out[i] = in[order[i]]) in place, cycle by cycle: a second copy of
// the cylinders would add 48 bytes a cylinder to the peak.
void permute(LargeVector<kernel::Cylinder> &cylinders, const LargeVector<std::uint32_t> &order) {
    std::vector<bool> placed(cylinders.size(), false);
    for (std::size_t start = 0; start < cylinders.size(); ++start) {
        if (placed[start]) continue;
        kernel::Cylinder first = cylinders[start];
        std::size_t i = start;
        for (std::size_t from = order[i]; from != start; i = from, from = order[i]) {
            cylinders[i] = cylinders[from];
            placed[i] = true;
        }
        cylinders[i] = first;
        placed[i] = true;
    }
}

float largest_coordinate(glm::vec3 v) {
    return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
}

// The cylinders in the order the BVH's leaves name them, each keeping its index.
// Rays start at the eye or at a hit, anywhere on a cylinder (within its radius of the
// axis' ends' coordinates), so boxes are padded for the largest of those.
void build_hierarchy(Scene &scene, unsigned threads, bool wide_layout, DeviceScene &out) {
    out.cylinders.reserve(scene.cylinders.size());
    float reach = largest_coordinate(scene.camera.eye);
    for (std::size_t i = 0; i < scene.cylinders.size(); ++i) {
        const CylinderDesc &c = scene.cylinders[i];
        out.cylinders.push_back(device_cylinder(c, std::uint32_t(i)));
        reach = std::max({reach, largest_coordinate(c.base) + c.radius, largest_coordinate(c.top) + c.radius});
    }
    release(scene.cylinders);
    out.reach = reach;
    Bvh bvh = build_bvh(out.cylinders, threads, reach);
    permute(out.cylinders, bvh.order);
    out.nodes = std::move(bvh.nodes);
    if (wide_layout) add_wide_layout(out);
    out.bvh_depth = bvh.depth;
}

void add_wide_layout(DeviceScene &scene) {
    if (!scene.wide.built) scene.wide = widen(scene.nodes);
}

DeviceScene prepare_scene(Scene scene, unsigned threads, bool wide_layout) {
    DeviceScene out;
    kernel::FrameParams &f = out.frame;
    f.width = unsigned(scene.image.width);
    f.height = unsigned(scene.image.height);
    f.camera = camera_rays(scene.camera, f.width, f.height);
    f.background = scene.background;
    f.ambient = scene.ambient;
    f.cylinder_count = unsigned(scene.cylinders.size());
    f.light_count = unsigned(scene.lights.size());
    f.samples = unsigned(scene.image.spp);
    f.shadows = scene.shadows ? 1u : 0u;

    for (const LightDesc &l : scene.lights) out.lights.push_back(device_light(l));
    build_hierarchy(scene, threads, wide_layout, out);
    f.node_count = unsigned(out.nodes.size());
    f.root = out.nodes.empty() ? kernel::NO_NODE : kernel::node_ref(out.nodes[0]);
    return out;
}

}  // namespace cylcast
