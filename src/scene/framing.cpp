#include "scene/framing.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <numbers>
#include <string>

#include "util/error.h"

namespace cylcast {
namespace {

double radians(double degrees) { return degrees * std::numbers::pi / 180; }

std::string degrees_text(double degrees) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", degrees);
    return text;
}

}  // namespace

BoundingBox bounding_box(const LargeVector<CylinderDesc> &cylinders) {
    BoundingBox box;
    for (const CylinderDesc &c : cylinders) {
        const double r = c.largest_radius();
        box.lo = glm::min(box.lo, glm::min(glm::dvec3(c.base), glm::dvec3(c.top)) - r);
        box.hi = glm::max(box.hi, glm::max(glm::dvec3(c.base), glm::dvec3(c.top)) + r);
    }
    return box;
}

double farthest_from(const glm::dvec3 &centre, const LargeVector<CylinderDesc> &cylinders) {
    double radius = 0;
    for (const CylinderDesc &c : cylinders) {
        const double ends = std::max(glm::length(glm::dvec3(c.base) - centre), glm::length(glm::dvec3(c.top) - centre));
        radius = std::max(radius, ends + double(c.largest_radius()));
    }
    return radius;
}

BoundingSphere bounding_sphere(const LargeVector<CylinderDesc> &cylinders) {
    if (cylinders.empty()) return {};
    const BoundingBox box = bounding_box(cylinders);
    const glm::dvec3 centre = box.centre();
    return {centre, farthest_from(centre, cylinders)};
}

CameraDesc framing_camera(const BoundingSphere &sphere, const ImageDesc &image, Projection projection) {
    const double aspect = double(image.width) / double(image.height);
    const double shorter = std::min(1.0, aspect);  // the shorter side over the height
    CameraDesc camera;
    camera.target = glm::vec3(sphere.centre);
    camera.up = {0, 1, 0};
    camera.projection = projection;
    double distance = 2 * sphere.radius;
    if (projection == Projection::orthographic) {
        camera.height = float(2 * sphere.radius / (kFramingFill * shorter));
    } else {
        // The sphere's outline, seen from `distance`, is a cone of half-angle
        // asin(radius / distance): its tangent is kFramingFill of the view's.
        camera.fov_degrees = kFramingFovDegrees;
        const double half_view = std::tan(radians(kFramingFovDegrees) / 2) * shorter;
        const double half_sphere = std::atan(kFramingFill * half_view);
        distance = sphere.radius / std::sin(half_sphere);
    }
    camera.eye = glm::vec3(sphere.centre + glm::dvec3(0, 0, distance));
    return camera;
}

CameraDesc orbit(const CameraDesc &camera, double azimuth, double elevation, const char *flag) {
    if (azimuth == 0 && elevation == 0) return camera;
    const glm::dvec3 target(camera.target), axis = glm::normalize(glm::dvec3(camera.up));
    const glm::dvec3 offset = glm::dvec3(camera.eye) - target;
    const double distance = glm::length(offset);
    // The offset as a height along the axis and a direction across it.
    const double along = glm::dot(offset, axis);
    const glm::dvec3 across = offset - along * axis;
    const double raised = std::atan2(along, glm::length(across)) + radians(elevation);
    // Up stays up, so the eye may not reach the up axis.
    if (!(std::abs(raised) < radians(89.999))) {
        throw InputError(std::string(flag) + " elevation must keep the eye off the up axis, within 89.999 degrees of " +
                         "the target's horizon; it would be at " + degrees_text(raised * 180 / std::numbers::pi) +
                         " degrees, got " + degrees_text(elevation));
    }
    // Turn `across` about the axis (Rodrigues; `across` is perpendicular to it).
    const glm::dvec3 unit = glm::normalize(across);
    const double a = radians(azimuth);
    const glm::dvec3 turned = unit * std::cos(a) + glm::cross(axis, unit) * std::sin(a);
    CameraDesc out = camera;
    out.eye = glm::vec3(target + distance * (turned * std::cos(raised) + axis * std::sin(raised)));
    if (out.eye == out.target) throw InputError(std::string(flag) + ": the eye reaches the target");
    return out;
}

CameraDesc orthographic_view(const CameraDesc &camera) {
    if (camera.projection == Projection::orthographic) return camera;
    CameraDesc out = camera;
    out.projection = Projection::orthographic;
    const double distance = glm::length(glm::dvec3(camera.target) - glm::dvec3(camera.eye));
    out.height = float(2 * distance * std::tan(radians(camera.fov_degrees) / 2));
    return out;
}

CameraDesc base_camera(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders, bool orthographic) {
    const Projection projection = orthographic ? Projection::orthographic : Projection::perspective;
    if (!scene.has_camera) {
        const BoundingSphere sphere = scene.whole ? scene.whole->bounds : bounding_sphere(cylinders);
        return framing_camera(sphere, scene.image, projection);
    }
    return orthographic ? orthographic_view(scene.camera) : scene.camera;
}

void frame_scene(SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders, const ViewOptions &options) {
    scene.camera = base_camera(scene, cylinders, options.orthographic);
    if (options.view) scene.camera = orbit(scene.camera, options.view->x, options.view->y);
    scene.has_camera = true;
}

}  // namespace cylcast
