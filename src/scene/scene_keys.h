// The keys of each object of a scene file, in the order the loader's messages list
// them ("is not a known key (known: ...)"). The loader matches keys against these
// lists and the writer spells keys through them, so a key added here is known to both;
// tests/scene_keys_test.cpp holds the fuzz dictionary and docs/scene-format.md to them.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string_view>

namespace cylcast::scene_keys {

template <std::size_t N>
using Keys = std::array<std::string_view, N>;

inline constexpr Keys<12> kScene{"version", "camera",    "image",             "background", "ambient", "lights",
                                 "shadows", "cylinders", "ambient_occlusion", "material",   "fog",     "tubes"};
inline constexpr Keys<6> kCamera{"eye", "target", "up", "fov", "projection", "height"};
inline constexpr Keys<3> kImage{"width", "height", "spp"};
inline constexpr Keys<5> kLight{"direction", "color", "space", "position", "falloff"};
inline constexpr Keys<2> kOcclusion{"samples", "distance"};
inline constexpr Keys<2> kMaterial{"specular", "shininess"};
inline constexpr Keys<3> kFog{"start", "end", "color"};
inline constexpr Keys<8> kCylinder{"base", "top", "radius", "radii", "color", "caps", "specular", "object"};
inline constexpr Keys<7> kTube{"points", "radius", "radii", "color", "colors", "caps", "specular"};

// The strings a key may hold, each at the position of its value in scene.h's enum:
// the loader reads the position as the value, the writer writes the value's string.
inline constexpr Keys<2> kProjections{"perspective", "orthographic"};  // Projection
inline constexpr Keys<2> kLightSpaces{"world", "camera"};              // LightSpace
inline constexpr Keys<2> kFalloffs{"none", "inverse_square"};          // Falloff
inline constexpr Keys<3> kEnds{"flat", "round", "none"};              // End
inline constexpr std::string_view kTransparent = "transparent";        // the one string "background" may be

// The position of `name` in `keys`, for a switch over the keys read. A name missing
// from the table is not a constant expression, so a misspelt key does not compile.
template <std::size_t N>
consteval std::size_t index(const Keys<N> &keys, std::string_view name) {
    for (std::size_t k = 0; k < N; ++k)
        if (keys[k] == name) return k;
    throw "not a key of this object";
}

// `name` as the table spells it, for the writer: only the table's keys compile.
template <std::size_t N>
consteval std::string_view key(const Keys<N> &keys, std::string_view name) {
    return keys[index(keys, name)];
}

// Each object by the heading docs/scene-format.md gives it, for the tests that walk
// every table.
struct Object {
    std::string_view heading;
    std::span<const std::string_view> keys;
};
inline constexpr std::array<Object, 9> kObjects{{{"Top level", kScene},
                                                 {"camera", kCamera},
                                                 {"image", kImage},
                                                 {"lights", kLight},
                                                 {"ambient_occlusion", kOcclusion},
                                                 {"material", kMaterial},
                                                 {"fog", kFog},
                                                 {"cylinders", kCylinder},
                                                 {"tubes", kTube}}};

}  // namespace cylcast::scene_keys
