// A scene as the scene file states it, validated: every number finite and in range.
// The renderers never see this directly; render/frame_setup.h reduces it to the
// device layout both backends read.
#pragma once

#include <cstdint>
#include <glm/vec3.hpp>
#include <optional>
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

// A directional light, or a point light: light from `position` in every direction,
// with no fall-off or with the inverse-square law.
enum class Falloff { none, inverse_square };

struct LightDesc {
    glm::vec3 direction{0, -1, 0};  // the way the light travels (not normalised)
    glm::vec3 color{1, 1, 1};       // linear
    LightSpace space = LightSpace::world;
    bool positional = false;        // true: a point light at `position`, `direction` unused
    glm::vec3 position{0, 0, 0};    // in the world's axes, or the camera's (from the eye)
    Falloff falloff = Falloff::none;
};

// How an end of a cylinder is closed: by a flat disc (its cap), by a ball of that
// end's radius (round), or not at all (open: the tube is seen from inside too). A
// shape whose ends are both round is the hull of its two balls, the cone between them
// touching each (as Embree's round curves), so tubes of such pieces have no seam; of
// zero length it is a sphere.
enum class End : std::uint8_t { flat, round, open };

struct Ends {
    End base = End::flat;
    End top = End::flat;
    // Spelt out: molecule.cpp, which includes this, is C++17 (CMakeLists.txt).
    bool operator==(const Ends &o) const { return base == o.base && top == o.top; }
    bool operator!=(const Ends &o) const { return !(*this == o); }
    bool round() const { return base == End::round && top == End::round; }
    bool any_round() const { return base == End::round || top == End::round; }
};
// The scene file's "caps": true and false.
inline constexpr Ends kCapped{End::flat, End::flat};
inline constexpr Ends kOpen{End::open, End::open};

// A piece of no larger surface: outlines draw lines where it meets any other piece.
inline constexpr std::uint32_t kOwnObject = 0xffffffffu;

struct CylinderDesc {
    glm::vec3 base{0, 0, 0};
    glm::vec3 top{0, 1, 0};
    float radius = 0.5f;      // at the base
    float top_radius = -1;    // at the top; < 0: `radius` (a cylinder), else a truncated cone
    glm::vec3 color{0.8f, 0.8f, 0.8f};  // linear albedo
    float specular = -1;                // its own specular weight; < 0: the scene's material's
    // The surface it is a piece of (a tube, the two halves of a bond, a neuron's tree),
    // numbered from 0 in the scene; kOwnObject: a surface of its own.
    std::uint32_t object = kOwnObject;
    Ends ends;

    float radius_at_top() const { return top_radius < 0 ? radius : top_radius; }
    // No point of it lies farther than this from the nearer of its ends.
    float largest_radius() const { return top_radius > radius ? top_radius : radius; }
    // Today's cylinder: one radius, both ends flat or both open. The kernel's plain path.
    bool plain() const { return radius_at_top() == radius && (ends == kCapped || ends == kOpen); }
    bool sphere() const { return base == top; }  // valid only with both ends round
};

struct ImageDesc {
    int width = 640;
    int height = 480;
    int spp = 1;  // samples per pixel
};

// Ambient occlusion: `samples` rays a colour sample over the hemisphere; cylinders
// closer than `distance` block them. 0 samples: off.
struct OcclusionDesc {
    int samples = 0;
    float distance = 0;  // 0: kAutomaticOcclusionShare of the scene's bounding radius
};
inline constexpr double kAutomaticOcclusionShare = 0.2;
inline constexpr int kDefaultOcclusionSamples = 16;  // "ambient_occlusion": true

// Blinn-Phong highlights: weight 0 (the default) adds none.
struct MaterialDesc {
    float specular = 0;
    int shininess = 32;
};

// Depth cueing: colours blend linearly towards `color` from `start` to `end` (distances
// from the eye); `automatic` takes them from the scene's bounding sphere.
struct FogDesc {
    bool enabled = false;
    bool automatic = false;
    float start = 0;
    float end = 0;
    bool has_color = false;  // else the background's (black behind a transparent one)
    glm::vec3 color{0, 0, 0};
};

// A sphere holding every cylinder whole, caps and rims included (scene/framing.h).
struct BoundingSphere {
    glm::dvec3 centre{0};
    double radius = 1;  // of an empty scene: a unit sphere at the origin
};

// What a share of a scene (split_scene) takes from the whole: its bounding sphere, for
// the framing, the fog and the occlusion's reach, and the largest coordinate a ray
// can start at, for the boxes' padding (frame_setup.cpp: build_hierarchy), and its
// count.
struct WholeScene {
    BoundingSphere bounds;
    float reach = 0;
    std::uint64_t cylinders = 0;  // in every share together, as reports count them
};

// Everything but the cylinders: small, copied freely (a render copies it to frame it).
struct SceneSettings {
    CameraDesc camera;
    bool has_camera = true;  // false: the scene is framed (scene/framing.h) before it is rendered
    ImageDesc image;
    glm::vec3 background{0, 0, 0};
    bool transparent = false;  // "background": "transparent": alpha is each pixel's coverage
    float ambient = 0.1f;
    OcclusionDesc occlusion;
    MaterialDesc material;
    FogDesc fog;
    std::vector<LightDesc> lights;
    bool shadows = true;
    std::optional<WholeScene> whole;  // where this is a share of a scene (split_scene)
};

// Share `index` of `count` of a file's n cylinders: those of scene-file index
// [n * index / count, n * (index + 1) / count), each keeping its index
// (LoadOptions::share). Products of 64 bits: n is at most kMaxCylinders.
struct Share {
    unsigned index = 0;
    unsigned count = 1;
    bool whole() const { return count == 1; }
    std::uint64_t first(std::uint64_t n) const { return n * index / count; }
    std::uint64_t end(std::uint64_t n) const { return n * (std::uint64_t(index) + 1) / count; }
};

struct Scene : SceneSettings {
    LargeVector<CylinderDesc> cylinders;
    // Each cylinder's index in the whole scene file, where this is a share of it
    // (LoadOptions::share, split_scene); empty: its position.
    LargeVector<std::uint32_t> indices;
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
inline constexpr int kMaxOcclusionSamples = 1024;
inline constexpr int kMaxShininess = 4096;           // kernel::MAX_SHININESS
inline constexpr unsigned kMaxSpecularValues = 128;  // kernel::MATERIAL_TABLE_SIZE, the scene's included

}  // namespace cylcast
