// The rules a cylinder's numbers obey, whatever they come from: a scene file
// (scene_file.cpp), arrays handed to the API (api/cylinder_arrays.cpp) or an imported
// table or neuron (import/fields.cpp). Each source words where the value sits in its
// own way; what is wrong with it comes from here, so the sources cannot drift apart.
// Each check returns nullptr when the value passes, else the problem, worded to follow
// the field's name ("must be > 0").
#pragma once

#include <cfloat>
#include <cmath>

#include <glm/vec3.hpp>

#include "scene/scene.h"

namespace cylcast::rules {

// Stated in these words, so they move with the limits or the build fails.
inline constexpr const char *kCoordinateRange = "must be between -1e9 and 1e9";
inline constexpr const char *kRadiusRange = "must be <= 1e9";
inline constexpr const char *kColorRange = "must be <= 1e6";
static_assert(kMaxCoordinate == 1e9 && kMaxColor == 1e6, "kCoordinateRange, kRadiusRange and kColorRange state the limits");

// Inline, as the loader asks them of each of the 10^7 numbers of a large scene.

// Not NaN and not infinite: "must be a finite number".
inline const char *finite(double x) {
    return std::isfinite(x) ? nullptr : "must be a finite number";
}

// |x| <= FLT_MAX, which NaN is not: "must be within float range".
inline const char *float_range(double x) {
    return std::abs(x) <= FLT_MAX ? nullptr : "must be within float range";
}

// What coordinate() and radius_range() share: |x| <= kMaxCoordinate once rounded to a
// float (1000000010 rounds to 1e9). Twice the limit is checked first, so that only a
// double that fits a float is rounded: any double may be asked.
inline bool rounds_within_limit(double x) {
    return std::abs(x) <= 2 * kMaxCoordinate && std::abs(static_cast<float>(x)) <= kMaxCoordinate;
}

// A position's component: kCoordinateRange.
inline const char *coordinate(double x) {
    return rounds_within_limit(x) ? nullptr : kCoordinateRange;
}

// A radius already known not to be negative, bounded as coordinate(): kRadiusRange.
inline const char *radius_range(double x) {
    return rounds_within_limit(x) ? nullptr : kRadiusRange;
}

// "must be >= 0".
inline const char *non_negative(double x) {
    return x < 0 ? "must be >= 0" : nullptr;
}

// > 0 once rounded to a float, as 1e-50 is not: "must be > 0".
inline const char *positive(float x) {
    return x > 0 ? nullptr : "must be > 0";
}

// In [0, kMaxColor]: "must be >= 0", kColorRange.
inline const char *color_component(double x) {
    if (const char *problem = non_negative(x)) return problem;
    return x > kMaxColor ? kColorRange : nullptr;
}

// In [0, 1], where a source states a colour as a fraction: "must be between 0 and 1".
inline const char *unit(double x) {
    return x >= 0 && x <= 1 ? nullptr : "must be between 0 and 1";
}

// A cylinder needs an axis, unless both its ends are round (a sphere): "must differ
// from base", said of the top.
inline const char *distinct_ends(const glm::vec3 &base, const glm::vec3 &top, Ends ends = kCapped) {
    return top == base && !ends.round() ? "must differ from base" : nullptr;
}

// A cone's radii, each >= 0 (radius_range, non_negative) and not both 0, and a
// sphere's one radius: said of the top radius.
inline const char *radii(float base_radius, float top_radius, bool sphere) {
    if (sphere && top_radius != base_radius) return "must equal the base radius for a sphere (base = top)";
    return base_radius > 0 || top_radius > 0 ? nullptr : "must not both be 0";
}

}  // namespace cylcast::rules
