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

std::string number_text(double degrees) {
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

void check_margin(double margin) {
    if (!(margin >= 0 && margin < 0.5)) {
        throw InputError("--margin must be at least 0 and less than 0.5 (a share of the image on each side), got " +
                         number_text(margin));
    }
}

CameraDesc framing_camera(const BoundingSphere &sphere, const ImageDesc &image, Projection projection,
                          double margin) {
    const double fill = 1 - 2 * margin;
    const double aspect = double(image.width) / double(image.height);
    const double shorter = std::min(1.0, aspect);  // the shorter side over the height
    CameraDesc camera;
    camera.target = glm::vec3(sphere.centre);
    camera.up = {0, 1, 0};
    camera.projection = projection;
    double distance = 2 * sphere.radius;
    if (projection == Projection::orthographic) {
        camera.height = float(2 * sphere.radius / (fill * shorter));
    } else {
        // The sphere's outline, seen from `distance`, is a cone of half-angle
        // asin(radius / distance): its tangent is `fill` of the view's.
        camera.fov_degrees = kFramingFovDegrees;
        const double half_view = std::tan(radians(kFramingFovDegrees) / 2) * shorter;
        const double half_sphere = std::atan(fill * half_view);
        distance = sphere.radius / std::sin(half_sphere);
    }
    camera.eye = glm::vec3(sphere.centre + glm::dvec3(0, 0, distance));
    return camera;
}

namespace {

// The view's axes: right, up and forward (from the eye to the target).
struct Axes {
    glm::dvec3 right, up, forward;
};

Axes axes_of(const glm::dvec3 &back) {
    const glm::dvec3 forward = -glm::normalize(back);
    const glm::dvec3 right = glm::normalize(glm::cross(forward, glm::dvec3(0, 1, 0)));
    return {right, glm::cross(right, forward), forward};
}

// How far the cylinders reach along the view's axes, end by end: a round end is its
// ball, a flat or open one its rim, a disc of the end's radius across the axis, and
// the cylinder is the hull of its two ends. For an orthographic view, the extremes
// across; for a pinhole whose half-view tangents are tx, ty, the support of each side
// of the view's pyramid: with n = (1, 0, -tx) the right side's outward normal, an end
// reaching h = r |n| (a ball) or r sqrt(|n|^2 - (n . axis)^2) (a rim) along n from its
// centre p lies inside it, as seen from an eye e, when n . p + h <= n . e; alike for
// the other three sides.
struct Reach {
    double tx, ty;
    double right = -INFINITY, left = -INFINITY, top = -INFINITY, bottom = -INFINITY;
    double near = INFINITY, far = -INFINITY;

    // An end at p (view coordinates) of radius r, across the unit axis a.
    void add(const glm::dvec3 &p, const glm::dvec3 &a, double r, bool ball) {
        auto along = [&](const glm::dvec3 &n) {
            const double squared = glm::dot(n, n) - (ball ? 0.0 : glm::dot(n, a) * glm::dot(n, a));
            return glm::dot(n, p) + r * std::sqrt(std::max(0.0, squared));
        };
        right = std::max(right, along({1, 0, -tx}));
        left = std::max(left, along({-1, 0, -tx}));
        top = std::max(top, along({0, 1, -ty}));
        bottom = std::max(bottom, along({0, -1, -ty}));
        near = std::min(near, -along({0, 0, -1}));
        far = std::max(far, along({0, 0, 1}));
    }
};

// The pinhole's eye, in view coordinates: as near as all four sides allow, and on the
// limiting pair's bisector; the other pair's slack is shared equally.
glm::dvec3 pinhole_eye(const Reach &reach) {
    const double from_sides = -(reach.right + reach.left) / (2 * reach.tx);
    const double from_ends = -(reach.top + reach.bottom) / (2 * reach.ty);
    return {(reach.right - reach.left) / 2, (reach.top - reach.bottom) / 2, std::min(from_sides, from_ends)};
}

}  // namespace

CameraDesc fitted_camera(const LargeVector<CylinderDesc> &cylinders, const ImageDesc &image, Projection projection,
                         const glm::dvec3 &back, double margin, const Greatest &greatest) {
    const Axes axes = axes_of(back);
    const double fill = 1 - 2 * margin;
    const double aspect = double(image.width) / double(image.height);
    const bool pinhole = projection == Projection::perspective;
    // An orthographic view is the limit of tangents near 0, taken as exactly 0: the
    // supports are then the extremes across.
    const double half = pinhole ? fill * std::tan(radians(kFramingFovDegrees) / 2) : 0;
    Reach reach{half * aspect, half};
    auto in_view = [&](const glm::dvec3 &v) {
        return glm::dvec3(glm::dot(v, axes.right), glm::dot(v, axes.up), glm::dot(v, axes.forward));
    };
    for (const CylinderDesc &c : cylinders) {
        const glm::dvec3 base(c.base), span = glm::dvec3(c.top) - base;
        const double length = glm::length(span);
        // A sphere has no axis, and both its ends are balls.
        const glm::dvec3 axis = length > 0 ? in_view(span / length) : glm::dvec3(0, 0, 1);
        reach.add(in_view(base), axis, c.radius, c.ends.base == End::round || length == 0);
        reach.add(in_view(glm::dvec3(c.top)), axis, c.radius_at_top(), c.ends.top == End::round || length == 0);
    }
    if (greatest) {
        double values[6] = {reach.right, reach.left, reach.top, reach.bottom, -reach.near, reach.far};
        greatest(values);
        reach.right = values[0], reach.left = values[1], reach.top = values[2], reach.bottom = values[3];
        reach.near = -values[4], reach.far = values[5];
    }
    if (!(reach.far >= reach.near)) return framing_camera({}, image, projection, margin);  // no cylinder anywhere
    CameraDesc camera;
    camera.up = {0, 1, 0};
    camera.projection = projection;
    glm::dvec3 eye;
    if (pinhole) {
        camera.fov_degrees = kFramingFovDegrees;
        eye = pinhole_eye(reach);
    } else {
        const double width = reach.right + reach.left, height = reach.top + reach.bottom;
        camera.height = float(std::max(height, width / aspect) / fill);
        // The eye half the extent's depth in front of its nearest point.
        eye = {(reach.right - reach.left) / 2, (reach.top - reach.bottom) / 2, 1.5 * reach.near - 0.5 * reach.far};
    }
    const double middle = (reach.near + reach.far) / 2;
    const glm::dvec3 world_eye = eye.x * axes.right + eye.y * axes.up + eye.z * axes.forward;
    camera.eye = glm::vec3(world_eye);
    camera.target = glm::vec3(world_eye + (middle - eye.z) * axes.forward);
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
                         "the target's horizon; it would be at " + number_text(raised * 180 / std::numbers::pi) +
                         " degrees, got " + number_text(elevation));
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

CameraDesc view_camera(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders,
                       const ViewOptions &options, glm::dvec2 view) {
    const Projection projection = options.orthographic ? Projection::orthographic : Projection::perspective;
    if (scene.has_camera) {
        return orbit(options.orthographic ? orthographic_view(scene.camera) : scene.camera, view.x, view.y);
    }
    if (!options.greatest && (cylinders.empty() || scene.whole)) {
        const BoundingSphere sphere = scene.whole ? scene.whole->bounds : bounding_sphere(cylinders);
        return orbit(framing_camera(sphere, scene.image, projection, options.margin), view.x, view.y);
    }
    // The direction the orbit gives the framing camera, which also refuses an
    // elevation that reaches the up axis as it does for a scene's own camera.
    const CameraDesc unit{.eye = {0, 0, 1}, .target = {0, 0, 0}, .up = {0, 1, 0}};
    const glm::dvec3 back = glm::dvec3(orbit(unit, view.x, view.y).eye);
    return fitted_camera(cylinders, scene.image, projection, back, options.margin, options.greatest);
}

namespace {

// The vertical axis at (x, z) `axis` and the heights [lo, hi] that a turntable sweeps,
// over every share with `greatest`.
struct Sweep {
    glm::dvec2 axis{0};
    double lo = 0, hi = 0;
    // Of band b: [b], the farthest any end reaches from the axis; [kTurntableBands + b],
    // the largest radius of an end there, how far above and below the band it reaches.
    std::vector<double> reach = std::vector<double>(2 * kTurntableBands, -INFINITY);

    int band(double y) const {
        const double at = hi > lo ? (y - lo) / (hi - lo) * kTurntableBands : 0;
        return std::clamp(int(at), 0, kTurntableBands - 1);
    }
    void add(const glm::vec3 &p, double r) {
        const double across = std::hypot(double(p.x) - axis.x, double(p.z) - axis.y);
        const std::size_t b = std::size_t(band(p.y));
        reach[b] = std::max(reach[b], across + r);
        reach[kTurntableBands + b] = std::max(reach[kTurntableBands + b], r);
    }
};

Sweep sweep_of(const LargeVector<CylinderDesc> &cylinders, const Greatest &greatest) {
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    for (const CylinderDesc &c : cylinders) {
        lo = glm::min(lo, glm::min(glm::dvec3(c.base), glm::dvec3(c.top)));
        hi = glm::max(hi, glm::max(glm::dvec3(c.base), glm::dvec3(c.top)));
    }
    double box[6] = {-lo.x, hi.x, -lo.y, hi.y, -lo.z, hi.z};
    if (greatest) greatest(box);
    Sweep sweep;
    sweep.axis = {(box[1] - box[0]) / 2, (box[5] - box[4]) / 2};
    sweep.lo = -box[2], sweep.hi = box[3];
    // A rim or a ball of an end: within its radius of the end, so a ball that wide holds it.
    for (const CylinderDesc &c : cylinders) {
        sweep.add(c.base, c.radius);
        sweep.add(c.top, c.radius_at_top());
    }
    if (greatest) greatest(sweep.reach);
    return sweep;
}

// Each band as one capped cylinder on the axis, as wide as the farthest end in it
// reaches and reaching above and below it by its largest end's radius: it holds every
// end in the band, a ball or a rim, however the cylinders turn about the axis.
LargeVector<CylinderDesc> swept_bands(const Sweep &sweep) {
    LargeVector<CylinderDesc> bands;
    const double step = (sweep.hi - sweep.lo) / kTurntableBands;
    for (int b = 0; b < kTurntableBands; ++b) {
        const double width = sweep.reach[std::size_t(b)], over = sweep.reach[std::size_t(kTurntableBands + b)];
        if (!(width > 0)) continue;
        const double lo = sweep.lo + b * step - over, hi = (b + 1 == kTurntableBands ? sweep.hi : sweep.lo + (b + 1) * step) + over;
        CylinderDesc c;
        c.base = glm::vec3(glm::dvec3(sweep.axis.x, lo, sweep.axis.y));
        c.top = glm::vec3(glm::dvec3(sweep.axis.x, hi, sweep.axis.y));
        c.radius = float(width) * (1 + 0x1p-20f);  // no rounding inwards
        c.ends = kCapped;
        if (c.base != c.top) bands.push_back(c);
    }
    return bands;
}

}  // namespace

CameraDesc turntable_camera(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders,
                            const ViewOptions &options, glm::dvec2 view) {
    if (scene.has_camera || (!options.greatest && (cylinders.empty() || scene.whole)))
        return view_camera(scene, cylinders, options, view);
    const Sweep sweep = sweep_of(cylinders, options.greatest);
    const LargeVector<CylinderDesc> bands = swept_bands(sweep);
    if (bands.empty()) return view_camera(scene, cylinders, options, view);
    const Projection projection = options.orthographic ? Projection::orthographic : Projection::perspective;
    const CameraDesc unit{.eye = {0, 0, 1}, .target = {0, 0, 0}, .up = {0, 1, 0}};
    const glm::dvec3 back = glm::dvec3(orbit(unit, view.x, view.y).eye);
    CameraDesc camera = fitted_camera(bands, scene.image, projection, back, options.margin);
    // The same view, aimed at the point of its ray on the axis, which the frames turn about.
    const glm::dvec3 eye(camera.eye), ray = glm::normalize(glm::dvec3(camera.target) - eye);
    const glm::dvec2 across(ray.x, ray.z), to_axis(sweep.axis.x - eye.x, sweep.axis.y - eye.z);
    const double t = glm::dot(to_axis, across) / glm::dot(across, across);  // the eye is off the up axis
    camera.target = glm::vec3(eye + t * ray);
    return camera;
}

CameraDesc base_camera(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders, bool orthographic) {
    return view_camera(scene, cylinders, {.orthographic = orthographic}, {0, 0});
}

void frame_scene(SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders, const ViewOptions &options) {
    scene.camera = view_camera(scene, cylinders, options, options.view.value_or(glm::dvec2(0)));
    scene.has_camera = true;
}

}  // namespace cylcast
