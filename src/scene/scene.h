// A scene as the scene file states it, validated: every number finite and in range.
// The renderers never see this directly; render/frame_setup.h reduces it to the
// device layout both backends read.
#pragma once

#include <glm/vec3.hpp>
#include <string>
#include <vector>

#include "util/huge_pages.h"

namespace cylcast {

enum class Projection { perspective, orthographic };

struct CameraDesc {
    glm::vec3 eye{0, 0, 10};
    glm::vec3 target{0, 0, 0};
    glm::vec3 up{0, 1, 0};
    Projection projection = Projection::perspective;
    float fov_degrees = 45;  // perspective: the vertical field of view
    float height = 0;        // orthographic: the height of the view, in scene units
};

// A light's direction is in the world's axes, or in the camera's (x right, y up,
// z towards the viewer), so that it turns with the view: a turntable stays lit.
enum class LightSpace { world, camera };

struct LightDesc {
    glm::vec3 direction{0, -1, 0};  // the way the light travels (not normalised)
    glm::vec3 color{1, 1, 1};       // linear
    LightSpace space = LightSpace::world;
};

struct CylinderDesc {
    glm::vec3 base{0, 0, 0};
    glm::vec3 top{0, 1, 0};
    float radius = 0.5f;
    glm::vec3 color{0.8f, 0.8f, 0.8f};  // linear albedo
    bool caps = true;                   // false: an open tube
};

struct ImageDesc {
    int width = 640;
    int height = 480;
    int spp = 1;  // samples per pixel
};

struct Scene {
    CameraDesc camera;
    bool has_camera = true;  // false: the scene is framed (scene/framing.h) before it is rendered
    ImageDesc image;
    glm::vec3 background{0, 0, 0};
    float ambient = 0.1f;
    std::vector<LightDesc> lights;
    bool shadows = true;
    LargeVector<CylinderDesc> cylinders;
};

// Limits the loader enforces, in one place so docs, tests and code agree.
inline constexpr int kMaxImageSide = 16384;
inline constexpr int kMaxSpp = 4096;
inline constexpr double kMaxCoordinate = 1e9;  // |x| of every position and the radius
inline constexpr unsigned kMaxCylinders = (1u << 24) - 1;  // ids are 24-bit in the id image
// Colours, light colours, the background and ambient: with at most kMaxLights
// lights a shaded colour stays below 1e6 * (1e6 + 1024 * 1e6) ~ 1e15, far from
// float overflow, so no inf (and no 0 * inf = NaN) can reach a pixel.
inline constexpr double kMaxColor = 1e6;
inline constexpr unsigned kMaxLights = 1024;

}  // namespace cylcast
