#include "import/streamlines.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glm/common.hpp>

#include "scene/tubes.h"
#include "util/error.h"

namespace cylcast {
namespace {

// IEC 61966-2-1's decoding: the viewers show |dx|, |dy|, |dz| as display values.
float srgb_decode(double encoded) {
    return float(encoded <= 0.04045 ? encoded / 12.92 : std::pow((encoded + 0.055) / 1.055, 2.4));
}

glm::vec3 direction_color(glm::vec3 from, glm::vec3 to) {
    const glm::dvec3 d = glm::dvec3(to) - glm::dvec3(from);
    const double length = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    if (length == 0) return glm::vec3(srgb_decode(0));  // never drawn: no piece starts at a repeated point
    return {srgb_decode(std::abs(d.x) / length), srgb_decode(std::abs(d.y) / length),
            srgb_decode(std::abs(d.z) / length)};
}

double bounding_diagonal(const LargeVector<glm::vec3> &points) {
    if (points.empty()) return 0;
    glm::dvec3 lo(points[0]), hi(points[0]);
    for (const glm::vec3 &p : points) {
        lo = glm::min(lo, glm::dvec3(p));
        hi = glm::max(hi, glm::dvec3(p));
    }
    const glm::dvec3 e = hi - lo;
    return std::sqrt(e.x * e.x + e.y * e.y + e.z * e.z);
}

// The streamlines --max-streamlines keeps: n evenly spaced, the first always.
std::vector<std::uint64_t> sampled(std::uint64_t total, std::uint64_t wanted) {
    const std::uint64_t n = wanted == 0 || wanted >= total ? total : wanted;
    std::vector<std::uint64_t> kept(n);
    // Both below 2^27: k * total cannot overflow.
    for (std::uint64_t k = 0; k < n; ++k) kept[k] = k * total / n;
    return kept;
}

// The positions of a streamline's points that --every keeps: 0, K, 2K, ... and the last.
std::vector<std::uint64_t> kept_points(std::uint64_t first, std::uint64_t end, unsigned every) {
    std::vector<std::uint64_t> kept;
    for (std::uint64_t i = first; i < end; i += every) kept.push_back(i);
    if (!kept.empty() && kept.back() != end - 1) kept.push_back(end - 1);
    return kept;
}

float default_radius(const Streamlines &lines) {
    const double r = kStreamlineRadiusShare * bounding_diagonal(lines.points);
    return r > 0 ? float(r) : 1.0f;  // all points equal: balls of 1 mm
}

}  // namespace

bool point_in_range(const glm::dvec3 &point) {
    for (int c = 0; c < 3; ++c)
        if (!std::isfinite(point[c]) || std::abs(point[c]) > kMaxCoordinate) return false;
    return true;
}

void fail_point(const glm::dvec3 &point, const std::string &where) {
    static const char *const kAxes[3] = {"x", "y", "z"};
    int c = 0;
    while (c < 2 && std::isfinite(point[c]) && std::abs(point[c]) <= kMaxCoordinate) ++c;
    char value[32];
    std::snprintf(value, sizeof value, "%.9g", point[c]);
    throw InputError(where + ": " + kAxes[c] + " must be finite and within 1e9, got " + value);
}

Scene streamline_scene(const Streamlines &lines, const StreamlineOptions &options, const std::string &source,
                       std::vector<std::string> *warnings) {
    Scene scene;
    const float radius = options.radius > 0 ? options.radius : default_radius(lines);
    const std::vector<std::uint64_t> chosen = sampled(lines.count(), options.max_streamlines);
    std::uint32_t object = 0;
    for (const std::uint64_t s : chosen) {
        const std::uint64_t first = s == 0 ? 0 : lines.ends[s - 1], end = lines.ends[s];
        const std::vector<std::uint64_t> kept = kept_points(first, end, std::max(options.every, 1u));
        if (kept.empty()) continue;
        const auto point = [&](std::size_t i) { return lines.points[kept[i]]; };
        const auto color = [&](std::size_t i) {
            if (options.color) return *options.color;
            std::size_t next = i + 1;
            while (next + 1 < kept.size() && point(next) == point(i)) ++next;
            return next < kept.size() ? direction_color(point(i), point(next)) : glm::vec3(srgb_decode(0));
        };
        const std::size_t before = scene.cylinders.size();
        if (before + tube_pieces(kept.size(), point) > kMaxCylinders) {
            throw InputError(source + ": its streamlines make more than " + std::to_string(kMaxCylinders) +
                             " tube pieces, the most a scene holds (keep fewer with --every K or --max-streamlines N)");
        }
        append_tube(kept.size(), point, [radius](std::size_t) { return radius; }, color, kTubeCaps, -1, object++,
                    scene.cylinders);
    }
    if (scene.cylinders.empty() && warnings) {
        warnings->push_back(source + ": " + std::to_string(lines.count()) + " streamlines and " +
                            std::to_string(lines.points.size()) + " points: nothing to draw");
    }
    return scene;
}

}  // namespace cylcast
