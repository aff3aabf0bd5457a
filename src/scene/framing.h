// Cameras a user need not work out: the framing of a scene that states none (every
// imported file), orthographic views of any scene, and orbits around the target for
// --view and turntables. All in double precision, rounded once to the scene's floats.
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <cmath>
#include <functional>
#include <optional>
#include <span>

#include "scene/scene.h"

namespace cylcast {

// The centre of the cylinders' box, and the farthest end from it plus that
// cylinder's radius: no point of a cylinder lies farther than its ends' distance
// plus its radius (scene.h: BoundingSphere). A scene split makes the same from its
// shares' boxes and distances (split/share.cpp).
BoundingSphere bounding_sphere(const LargeVector<CylinderDesc> &cylinders);
struct BoundingBox {
    glm::dvec3 lo{INFINITY}, hi{-INFINITY};  // empty
    glm::dvec3 centre() const { return (lo + hi) * 0.5; }
};
BoundingBox bounding_box(const LargeVector<CylinderDesc> &cylinders);
double farthest_from(const glm::dvec3 &centre, const LargeVector<CylinderDesc> &cylinders);

// The field of view of a framed perspective camera: narrow enough that long shapes
// keep their proportions, as molecular viewers do.
inline constexpr float kFramingFovDegrees = 30;
// The share of the image's width and of its height left empty on each side of a
// framed scene (--margin): the subject fills 1 - 2 * margin of the limiting side.
inline constexpr double kDefaultMargin = 0.05;
// An InputError naming --margin unless 0 <= margin < 0.5.
void check_margin(double margin);

// A camera on the +z side of the sphere's centre looking at it along -z, y up, the
// sphere's outline within the margin. Orthographic: the eye at two radii. What a
// scene split frames with, its shares knowing only their spheres.
CameraDesc framing_camera(const BoundingSphere &sphere, const ImageDesc &image, Projection projection,
                          double margin = kDefaultMargin);

// Where the cylinders at hand are a share of the scene (a scene split): makes each
// value the greatest over every share, so that each rank fits the whole scene.
using Greatest = std::function<void(std::span<double>)>;

// A camera looking along -`back` with y up that fits the cylinders' projected extent
// within the margin: every end (a round end's ball, another's rim), and so the hull of
// each cylinder's two ends, which holds it, lies within the image less the margin,
// touching it on the limiting side. Perspective keeps kFramingFovDegrees and moves the eye; orthographic sets the
// view's height. The target is on the view's axis at the depth of the extent's middle.
// No cylinders (in every share, with `greatest`): framing_camera's camera of the unit sphere.
CameraDesc fitted_camera(const LargeVector<CylinderDesc> &cylinders, const ImageDesc &image, Projection projection,
                         const glm::dvec3 &back, double margin = kDefaultMargin, const Greatest &greatest = {});

// The camera moved around its target: first raised by `elevation` degrees towards
// its up vector, then turned by `azimuth` degrees about the up axis through the
// target (right-handed about up: from the framing camera's +z, azimuth 90 puts the
// eye on +x). Up stays up, so the eye may not reach the up axis: an InputError names
// `flag` if it would. A zero orbit returns the camera as it is.
CameraDesc orbit(const CameraDesc &camera, double azimuth, double elevation, const char *flag = "--view");

// The same view seen orthographically: the view's height is that of the pinhole's
// view at the target's distance.
CameraDesc orthographic_view(const CameraDesc &camera);

struct ViewOptions {
    bool orthographic = false;            // --orthographic
    std::optional<glm::dvec2> view;       // --view azimuth,elevation in degrees
    double margin = kDefaultMargin;       // --margin
    Greatest greatest;                    // a share's: see Greatest
};

// The camera the scene is rendered with: a scene's own camera made orthographic on
// request and orbited by `view`; else, for a scene that states none, a camera fitted
// to the cylinders from the direction the orbit of the framing camera (+z) gives.
// Sets has_camera.
void frame_scene(SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders, const ViewOptions &options);
inline void frame_scene(Scene &scene, const ViewOptions &options) { frame_scene(scene, scene.cylinders, options); }
// The camera of frame_scene for the orbit `view` (azimuth, elevation): a scene's own
// camera orbited, or a framed scene fitted anew from that view.
CameraDesc view_camera(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders,
                       const ViewOptions &options, glm::dvec2 view);
// The first frame of a turntable of a framed scene, which every frame k orbits by
// k * orbit / N about the up axis: fitted, from the view's direction, not to the
// cylinders but to what they sweep as they turn about the vertical axis through their
// box's centre (in kTurntableBands bands of height, a capped cylinder on that axis as
// wide as the farthest end in the band reaches), and aimed at that axis, so that the subject keeps
// its size and place in every frame and never leaves the image. A scene's own camera,
// or no cylinders: view_camera.
inline constexpr int kTurntableBands = 256;
CameraDesc turntable_camera(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders,
                            const ViewOptions &options, glm::dvec2 view);
// The camera of frame_scene with no view.
CameraDesc base_camera(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders, bool orthographic);
inline CameraDesc base_camera(const Scene &scene, bool orthographic) {
    return base_camera(scene, scene.cylinders, orthographic);
}

}  // namespace cylcast
