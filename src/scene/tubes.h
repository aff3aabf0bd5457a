// Tubes: polylines with a radius at every point, made of the pieces the renderer draws.
// The scene file's "tubes" (scene_file.cpp) and the API's arrays (api/cylinder_arrays.cpp)
// both cut them here, so a tube is the same pieces whatever it comes from.
#pragma once

#include <cstddef>
#include <cstdint>

#include <glm/vec3.hpp>

#include "scene/scene.h"
#include "util/huge_pages.h"

namespace cylcast {

// A tube's ends, the first point's and the last's, unless it says otherwise.
inline constexpr Ends kTubeCaps{End::round, End::round};

// How many pieces a tube of these points makes: one a run between distinct consecutive
// points, and one sphere where all are equal.
template <class Point>
std::size_t tube_pieces(std::size_t count, Point &&point) {
    std::size_t pieces = 0;
    for (std::size_t i = 1; i < count; ++i) pieces += point(i) != point(i - 1);
    return count > 0 && pieces == 0 ? 1 : pieces;
}

// Appends the pieces of a tube of `count` >= 1 points: point(i), radius(i) and color(i)
// (the colour of the piece that starts at point i) for i < count. Each piece is the cone
// between two consecutive distinct points with their radii, round where it meets the
// next, so the joints are seamless balls; `caps` closes the first point and the last.
// Every piece is a part of `object`.
template <class Point, class Radius, class Color>
void append_tube(std::size_t count, Point &&point, Radius &&radius, Color &&color, Ends caps, float specular,
                 std::uint32_t object, LargeVector<CylinderDesc> &out) {
    CylinderDesc piece;
    piece.specular = specular;
    piece.object = object;
    const std::size_t before = out.size();
    std::size_t last = count - 1;
    while (last > 0 && point(last) == point(last - 1)) --last;
    for (std::size_t i = 0, next = 1; next <= last; i = next++) {
        while (point(next) == point(i)) ++next;  // stops at `last`, which differs from its predecessor
        piece.base = point(i);
        piece.top = point(next);
        piece.radius = radius(i);
        piece.top_radius = radius(next) == piece.radius ? -1 : radius(next);  // as a file's "radius" reads
        piece.color = color(i);
        piece.ends = {i == 0 ? caps.base : End::round, next == last ? caps.top : End::round};
        out.push_back(piece);
    }
    if (out.size() > before) return;
    piece.base = piece.top = point(0);  // one point, or all equal: a ball
    piece.radius = radius(0);
    piece.top_radius = -1;
    piece.color = color(0);
    piece.ends = kTubeCaps;
    out.push_back(piece);
}

}  // namespace cylcast
