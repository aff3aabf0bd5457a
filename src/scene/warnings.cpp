#include "scene/warnings.h"

#include <glm/geometric.hpp>

namespace cylcast {
namespace {

bool above_one(const glm::vec3 &c) { return c.x > 1 || c.y > 1 || c.z > 1; }

// Strictly inside the solid: between the caps and nearer the axis than the radius.
bool inside(const CylinderDesc &c, const glm::dvec3 &p) {
    const glm::dvec3 base(c.base), span = glm::dvec3(c.top) - base;
    const double height = glm::length(span);
    const glm::dvec3 axis = span / height;
    const double along = glm::dot(p - base, axis);
    const glm::dvec3 across = p - base - along * axis;
    return along > 0 && along < height && glm::dot(across, across) < double(c.radius) * double(c.radius);
}

}  // namespace

std::vector<std::string> likely_mistakes(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders,
                                         const std::string &source) {
    std::vector<std::string> out;
    bool all_bright = !cylinders.empty();
    for (const CylinderDesc &c : cylinders) all_bright = all_bright && above_one(c.color);
    if (all_bright) {
        out.push_back(source + ": every cylinder's color has a component above 1: colours are linear, from 0 to 1 "
                               "(0-255 values? divide them by 255)");
    }
    if (scene.has_camera && scene.camera.projection == Projection::perspective) {
        const glm::dvec3 eye(scene.camera.eye);
        for (std::size_t i = 0; i < cylinders.size(); ++i) {
            if (cylinders[i].ends != kCapped || !inside(cylinders[i], eye)) continue;
            out.push_back(source + ": the camera is inside cylinders[" + std::to_string(i) +
                          "], which has caps: the image will show its inside only");
            break;
        }
    }
    return out;
}

}  // namespace cylcast
