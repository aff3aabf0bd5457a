#include "render/shape_setup.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>

namespace cylcast {
namespace {

// The side along the axis, alpha from the base: radius + slope alpha between lo and hi.
struct Side {
    double radius = 0, slope = 0, lo = 0, hi = 0;
    bool none = false;
};

// Both ends round: the cone that touches both balls (tubes-anchors.md), between the
// circles where it touches them. The line rho = c + s alpha lies r0 from the base's
// centre and r1 from the top's: s = d / w and c = r0 h / w, with d = r1 - r0 and
// w = sqrt(h^2 - d^2). No cone touches a ball that holds the other (|d| >= h), and a
// cone steeper than kMaxSideSlope (w < h / 1000) spans at most 1e-6 h between its
// circles: the balls alone are then the shape, to that much.
Side tangent_side(double h, double r0, double r1) {
    const double d = r1 - r0;
    if (std::abs(d) >= h) return {.none = true};
    const double w = std::sqrt((h - d) * (h + d));
    if (std::abs(d) > kMaxSideSlope * w) return {.none = true};
    return {r0 * h / w, d / w, -r0 * d / h, h - r1 * d / h};
}

// A flat or open end: the cone through the two end circles. One whose radii differ by
// more than kMaxSideSlope times its length is a disc whose rim leans less than 0.06
// degrees from the axis: in float its side could not be told from noise (the slope
// times a coordinate's rounding), so it is the cylinder of the larger radius.
Side frustum_side(double h, double r0, double r1) {
    if (std::abs(r1 - r0) > kMaxSideSlope * h) return {std::max(r0, r1), 0, 0, h};
    return {r0, (r1 - r0) / h, 0, h};
}

}  // namespace

bool is_capsule(const CylinderDesc &c) {
    return c.ends.round() && c.radius_at_top() == c.radius && !c.sphere();
}

bool needs_shape_records(std::span<const CylinderDesc> cylinders) {
    const auto plain = [](const CylinderDesc &c) { return c.plain(); };
    return !std::all_of(cylinders.begin(), cylinders.end(), plain) &&
           !std::all_of(cylinders.begin(), cylinders.end(), is_capsule);
}

kernel::SegmentShape cylinder_shape(const kernel::Cylinder &c) {
    kernel::SegmentShape s{};
    s.side_radius = c.radius;
    s.side_hi = c.height;
    s.ends = kernel::SHAPE_CYLINDER;
    if ((c.flags & kernel::CYLINDER_CAPPED) == 0u) s.ends |= kernel::SHAPE_BASE_OPEN | kernel::SHAPE_TOP_OPEN;
    return s;
}

ShapeFrame shape_frame(const CylinderDesc &c) {
    glm::dvec3 base(c.base);
    const glm::dvec3 span = glm::dvec3(c.top) - base;
    double h = glm::length(span);
    glm::dvec3 axis = h > 0 ? span / h : glm::dvec3(0, 0, 1);
    double r0 = c.radius, r1 = c.radius_at_top();
    double ball0 = c.ends.base == End::round ? r0 : 0, ball1 = c.ends.top == End::round ? r1 : 0;
    Side side = c.ends.round() ? tangent_side(h, r0, r1) : frustum_side(h, r0, r1);
    // A ball that holds the other is the shape: a sphere, at the base of its own frame.
    const bool holds_top = side.none && r0 >= r1 + h, holds_base = side.none && r1 >= r0 + h;
    if (holds_top || holds_base) {
        if (holds_base) base = glm::dvec3(c.top), r0 = r1;
        h = 0, ball0 = r0, ball1 = 0, r1 = r0;
    }
    // The extent along the axis of every piece: the bounding cylinder's.
    double lo = side.none ? HUGE_VAL : side.lo, hi = side.none ? -HUGE_VAL : side.hi;
    if (ball0 > 0) lo = std::min(lo, -ball0), hi = std::max(hi, ball0);
    if (ball1 > 0) lo = std::min(lo, h - ball1), hi = std::max(hi, h + ball1);
    ShapeFrame f{};
    f.bounds.base = base + axis * lo;
    f.bounds.axis = axis;
    f.bounds.height = hi - lo;
    f.bounds.radius = std::max(r0, r1);
    f.bounds.capped = c.ends.base != End::open && c.ends.top != End::open;

    // In that frame a base ball's centre is at alpha = its radius and a top ball's at
    // height - its radius (kernel/shapes.h): lo is -ball0 wherever there is one.
    reference::ShapeParts &s = f.parts;
    s.slope = side.slope;
    s.side_radius = side.radius + side.slope * lo;
    s.side_lo = side.lo - lo;
    s.side_hi = side.hi - lo;
    s.base_ball = ball0;
    s.top_ball = ball1;
    s.ends = 0;
    if (side.none) s.ends |= kernel::SHAPE_NO_SIDE;
    else if (c.ends.round()) s.ends |= kernel::SHAPE_HULL;
    if (c.ends.base == End::open) s.ends |= kernel::SHAPE_BASE_OPEN;
    if (c.ends.top == End::open) s.ends |= kernel::SHAPE_TOP_OPEN;
    return f;
}

kernel::SegmentShape device_shape(const CylinderDesc &c, kernel::Cylinder &bounds) {
    const ShapeFrame f = shape_frame(c);
    bounds.base = glm::vec3(f.bounds.base);
    bounds.axis = glm::vec3(f.bounds.axis);
    bounds.height = float(f.bounds.height);
    bounds.radius = float(f.bounds.radius);
    const reference::ShapeParts &p = f.parts;
    kernel::SegmentShape s{};
    s.slope = float(p.slope);
    s.side_radius = float(p.side_radius);
    s.side_lo = float(p.side_lo);
    s.side_hi = float(p.side_hi);
    s.base_ball = float(p.base_ball);
    s.top_ball = float(p.top_ball);
    s.ends = p.ends;
    return s;
}

}  // namespace cylcast
