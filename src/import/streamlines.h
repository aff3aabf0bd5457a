// Tractograms (diffusion MRI streamlines) as tubes: what the .tck and .trk readers
// (tck.h, trk.h) both give, and how it is drawn. docs/importers.md states the rules.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "scene/scene.h"
#include "util/huge_pages.h"

namespace cylcast {

// Every point of every streamline, in world millimetres (RAS+), streamline after
// streamline: streamline s runs through points [s == 0 ? 0 : ends[s - 1], ends[s]).
struct Streamlines {
    LargeVector<glm::vec3> points;
    std::vector<std::uint64_t> ends;
    std::size_t count() const { return ends.size(); }
};

// The most points a tractogram may hold (1.5 GiB of them), whatever --every and
// --max-streamlines keep of them: a reader refuses a file that would pass it before
// it holds them all.
inline constexpr std::uint64_t kMaxTractogramPoints = std::uint64_t(1) << 27;

// --streamline-radius when not given: this share of the diagonal of the points'
// bounding box, 0.26 mm for a brain's 150 x 180 x 130 mm.
inline constexpr double kStreamlineRadiusShare = 1e-3;

struct StreamlineOptions {
    float radius = 0;                   // --streamline-radius; 0: kStreamlineRadiusShare of the diagonal
    unsigned every = 1;                 // --every K: every K-th point of a streamline, and its last
    std::uint64_t max_streamlines = 0;  // --max-streamlines N: an even sample of N; 0: all
    std::optional<glm::vec3> color;     // --color, linear; none: by direction
};

// Whether every coordinate is as a scene's must be: finite and within kMaxCoordinate.
bool point_in_range(const glm::dvec3 &point);
// InputError "<where>: x must be finite and within 1e9, got nan" for the first coordinate
// that is not; `where` names the file and the place ("brain.tck: streamline 12, point 3").
[[noreturn]] void fail_point(const glm::dvec3 &point, const std::string &where);

// The streamlines as tubes, each one object: cones between its kept points with round
// joints and ends, in the direction colours every tractography viewer uses (each
// segment's |dx|, |dy|, |dz| of a unit vector, read as sRGB) or one colour. A streamline
// of one point is a ball. InputError when the tubes would pass kMaxCylinders; a warning
// (naming `source`) when there is nothing to draw.
Scene streamline_scene(const Streamlines &lines, const StreamlineOptions &options, const std::string &source,
                       std::vector<std::string> *warnings);

}  // namespace cylcast
