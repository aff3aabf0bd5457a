// Tractograms (diffusion MRI streamlines) as tubes: what the .tck and .trk readers
// (tck.h, trk.h) both give, and how it is drawn. docs/importers.md states the rules.
#pragma once

#include <cstdint>
#include <functional>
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

// What a reader gives as it reads: every point, then the end of its streamline.
class PointSink {
public:
    virtual ~PointSink() = default;
    virtual void point(const glm::vec3 &p) = 0;
    virtual void end_line() = 0;
};
// The whole file, held: room for `points` is made at once, so they are never copied.
class HoldingSink final : public PointSink {
public:
    explicit HoldingSink(std::size_t points) { lines.points.reserve(points); }
    void point(const glm::vec3 &p) override { lines.points.push_back(p); }
    void end_line() override { lines.ends.push_back(lines.points.size()); }
    Streamlines lines;
};

// A reader that can be run more than once, giving the file's points to a sink each time.
using PointScan = std::function<void(PointSink &)>;

// Share `share` (scene.h) of the pieces streamline_scene would make of the whole file,
// each keeping its index, to the bit: read in two passes of `scan`, the first counting
// each streamline's pieces and the points' bounds, the second keeping only the
// streamlines the share draws a piece of. So a rank of a split holds its share alone.
Scene streamline_share(const PointScan &scan, const StreamlineOptions &options, Share share,
                       const std::string &source);

}  // namespace cylcast
