#include "import/streamlines.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glm/common.hpp>

#include "scene/tubes.h"
#include "util/error.h"
#include "util/srgb.h"

namespace cylcast {
namespace {

// The viewers show |dx|, |dy|, |dz| as display values: read as sRGB.
glm::vec3 direction_color(glm::vec3 from, glm::vec3 to) {
    const glm::dvec3 d = glm::dvec3(to) - glm::dvec3(from);
    const double length = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    if (length == 0) return glm::vec3(srgb_to_linear(0));  // never drawn: no piece starts at a repeated point
    return {srgb_to_linear(std::abs(d.x) / length), srgb_to_linear(std::abs(d.y) / length),
            srgb_to_linear(std::abs(d.z) / length)};
}

// The points' bounds, as they come.
struct Bounds {
    glm::dvec3 lo{0}, hi{0};
    bool empty = true;
    void add(const glm::vec3 &p) {
        lo = empty ? glm::dvec3(p) : glm::min(lo, glm::dvec3(p));
        hi = empty ? glm::dvec3(p) : glm::max(hi, glm::dvec3(p));
        empty = false;
    }
    double diagonal() const {
        const glm::dvec3 e = hi - lo;
        return std::sqrt(e.x * e.x + e.y * e.y + e.z * e.z);
    }
};

// The streamlines --max-streamlines keeps: n evenly spaced, the first always.
std::vector<std::uint64_t> sampled(std::uint64_t total, std::uint64_t wanted) {
    const std::uint64_t n = wanted == 0 || wanted >= total ? total : wanted;
    std::vector<std::uint64_t> kept(n);
    // Both below 2^27: k * total cannot overflow.
    for (std::uint64_t k = 0; k < n; ++k) kept[k] = k * total / n;
    return kept;
}

// The points of a streamline that --every keeps: 0, K, 2K, ... and the last.
struct KeptPoints {
    std::uint64_t first, count, every;
    std::uint64_t size() const { return count == 0 ? 0 : (count - 1) / every + 1 + ((count - 1) % every != 0); }
    std::uint64_t operator[](std::uint64_t j) const { return first + std::min(j * every, count - 1); }
};

KeptPoints kept_points(const Streamlines &lines, std::uint64_t s, unsigned every) {
    const std::uint64_t first = s == 0 ? 0 : lines.ends[s - 1];
    return {first, lines.ends[s] - first, std::max(every, 1u)};
}

float radius_for(const StreamlineOptions &options, const Bounds &bounds) {
    if (options.radius > 0) return options.radius;
    const double r = kStreamlineRadiusShare * bounds.diagonal();
    return r > 0 ? float(r) : 1.0f;  // all points equal: balls of 1 mm
}

// The pieces streamline s draws: what append_streamline appends.
std::uint64_t pieces_of(const Streamlines &lines, std::uint64_t s, unsigned every) {
    const KeptPoints kept = kept_points(lines, s, every);
    return kept.size() == 0 ? 0 : tube_pieces(kept.size(), [&](std::size_t i) { return lines.points[kept[i]]; });
}

void append_streamline(const Streamlines &lines, std::uint64_t s, const StreamlineOptions &options, float radius,
                       std::uint32_t object, LargeVector<CylinderDesc> &out) {
    const KeptPoints kept = kept_points(lines, s, options.every);
    if (kept.size() == 0) return;
    const auto point = [&](std::size_t i) { return lines.points[kept[i]]; };
    const auto color = [&](std::size_t i) {
        if (options.color) return *options.color;
        std::size_t next = i + 1;
        while (next + 1 < kept.size() && point(next) == point(i)) ++next;
        return next < kept.size() ? direction_color(point(i), point(next)) : glm::vec3(srgb_to_linear(0));
    };
    append_tube(kept.size(), point, [radius](std::size_t) { return radius; }, color, kTubeCaps, -1, object, out);
}

void check_pieces(std::uint64_t pieces, const std::string &source) {
    if (pieces <= kMaxCylinders) return;
    throw InputError(source + ": its streamlines make " + std::to_string(pieces) + " tube pieces, more than the " +
                     std::to_string(kMaxCylinders) + " a scene holds (keep fewer with --every K or "
                     "--max-streamlines N)");
}

// Pass one of a share: each streamline's pieces and every point's bounds, holding one
// streamline at a time.
class CountingSink final : public PointSink {
public:
    explicit CountingSink(unsigned every) : every_(every) { line_.ends.push_back(0); }
    void point(const glm::vec3 &p) override {
        line_.points.push_back(p);
        bounds.add(p);
    }
    void end_line() override {
        line_.ends[0] = line_.points.size();
        pieces.push_back(pieces_of(line_, 0, every_));
        line_.points.clear();
    }
    Bounds bounds;
    std::vector<std::uint64_t> pieces;  // a streamline's: 0 for one of no points

private:
    unsigned every_;
    Streamlines line_;
};

// Pass two: the streamlines of index [first, end) whose `wanted` is set.
class KeepingSink final : public PointSink {
public:
    KeepingSink(const std::vector<bool> &wanted, Streamlines &out) : wanted_(wanted), out_(out) {}
    void point(const glm::vec3 &p) override {
        if (wanted_[index_]) out_.points.push_back(p);
    }
    void end_line() override {
        if (wanted_[index_++]) out_.ends.push_back(out_.points.size());
    }

private:
    const std::vector<bool> &wanted_;
    Streamlines &out_;
    std::uint64_t index_ = 0;
};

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
    Bounds bounds;
    if (options.radius <= 0)
        for (const glm::vec3 &p : lines.points) bounds.add(p);
    const float radius = radius_for(options, bounds);
    const std::vector<std::uint64_t> chosen = sampled(lines.count(), options.max_streamlines);
    // Counted first, so the pieces are allocated once: a tractogram's are most of the memory.
    std::uint64_t pieces = 0;
    for (const std::uint64_t s : chosen) pieces += pieces_of(lines, s, options.every);
    check_pieces(pieces, source);
    scene.cylinders.reserve(pieces);
    std::uint32_t object = 0;
    for (const std::uint64_t s : chosen) {
        if (lines.ends[s] == (s == 0 ? 0 : lines.ends[s - 1])) continue;
        append_streamline(lines, s, options, radius, object++, scene.cylinders);
    }
    if (scene.cylinders.empty() && warnings) {
        warnings->push_back(source + ": " + std::to_string(lines.count()) + " streamlines and " +
                            std::to_string(lines.points.size()) + " points: nothing to draw");
    }
    return scene;
}

Scene streamline_share(const PointScan &scan, const StreamlineOptions &options, Share share,
                       const std::string &source) {
    CountingSink counts(std::max(options.every, 1u));
    scan(counts);
    const std::vector<std::uint64_t> chosen = sampled(counts.pieces.size(), options.max_streamlines);
    std::uint64_t total = 0;
    for (const std::uint64_t s : chosen) total += counts.pieces[s];
    check_pieces(total, source);
    const std::uint64_t first = share.first(total), end = share.end(total);
    // The chosen streamlines with a piece in [first, end), where their pieces begin, and
    // the object the first of them is.
    std::vector<bool> wanted(counts.pieces.size(), false);
    std::uint64_t at = 0, kept_from = 0;
    std::uint32_t object = 0, first_object = 0;
    bool any = false;
    for (const std::uint64_t s : chosen) {
        const std::uint64_t n = counts.pieces[s];
        if (n > 0 && at < end && at + n > first) {
            if (!any) kept_from = at, first_object = object;
            wanted[s] = any = true;
        }
        at += n;
        object += n > 0;
    }
    Streamlines lines;
    KeepingSink keep(wanted, lines);
    scan(keep);
    Scene scene;
    const float radius = radius_for(options, counts.bounds);
    LargeVector<CylinderDesc> drawn;
    for (std::uint64_t s = 0; s < lines.count(); ++s) append_streamline(lines, s, options, radius, first_object++, drawn);
    for (std::uint64_t i = std::max(first, kept_from); i < end; ++i) {
        scene.cylinders.push_back(drawn[i - kept_from]);
        scene.indices.push_back(std::uint32_t(i));
    }
    return scene;
}

}  // namespace cylcast
