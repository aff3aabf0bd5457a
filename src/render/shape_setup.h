// A cone, round ends or a sphere (CylinderDesc::ends, top_radius) reduced to what the
// kernel tests (kernel/shapes.h): the shape's bounding cylinder, which the boxes and the
// bounding-sphere test take as they take a cylinder, and its pieces in that cylinder's
// frame. Worked out in double precision and rounded once, as every device value is.
#pragma once

#include <span>

#include "kernel/kernel.h"
#include "scene/scene.h"

namespace cylcast {

// Steeper sides than this are rounded off (shape_setup.cpp says why and how).
inline constexpr double kMaxSideSlope = 1e3;

// The shape in double precision: its bounding cylinder and its pieces, the reference
// the kernel tests measure the float ones against.
struct ShapeFrame {
    reference::CylinderShape bounds;
    reference::ShapeParts parts;
};
ShapeFrame shape_frame(const CylinderDesc &c);

// The same rounded: fills `bounds`'s base, axis, height and radius.
kernel::SegmentShape device_shape(const CylinderDesc &c, kernel::Cylinder &bounds);

// Both ends balls of one radius, apart: the kernel's pieces follow from the bounding
// cylinder (kernel/hits.h: capsule_parts), and no SegmentShape is kept.
bool is_capsule(const CylinderDesc &c);
// Whether the device layout keeps a SegmentShape a cylinder: a shape other than a
// capsule, or a capsule beside another shape or a plain cylinder.
bool needs_shape_records(std::span<const CylinderDesc> cylinders);

// Today's cylinder as a shape, which the kernel then tests to the same bits.
kernel::SegmentShape cylinder_shape(const kernel::Cylinder &c);

}  // namespace cylcast
