// One cylinder against the ray a task walks: the step every walk of the hierarchy
// takes at a leaf, whatever its layout (kernel/bvh.h on both backends, the CPU's
// kernel/wide_walk.h). Kernel header, single precision only: see bridge.h for the rules.

INLINE CylinderShape shape_of(IN(Cylinder) c) {
    CylinderShape s;
    s.base = c.base;
    s.axis = c.axis;
    s.height = c.height;
    s.radius = c.radius;
    s.capped = (c.flags & CYLINDER_CAPPED) != 0u;
    return s;
}

INLINE ShapeParts parts_of(IN(SegmentShape) s) {
    ShapeParts p;
    p.slope = s.slope;
    p.side_radius = s.side_radius;
    p.side_lo = s.side_lo;
    p.side_hi = s.side_hi;
    p.base_ball = s.base_ball;
    p.top_ball = s.top_ball;
    p.ends = s.ends;
    return p;
}

// A capsule's pieces (layout.h: CYLINDER_CAPSULE) in its bounding cylinder's frame:
// the side of its radius between the balls' centres, a radius in from either end, as
// the float operations of both backends place them.
INLINE ShapeParts capsule_parts(IN(Cylinder) c) {
    ShapeParts p;
    p.slope = real(0);
    p.side_radius = c.radius;
    p.side_lo = c.radius;
    p.side_hi = c.height - c.radius;
    p.base_ball = c.radius;
    p.top_ball = c.radius;
    p.ends = SHAPE_HULL;
    return p;
}

// The pieces of cylinder i of a scene with shapes: a capsule's from the cylinder,
// the others' from their SegmentShape.
INLINE ShapeParts parts_at(SCENE_IN IN(Cylinder) c, uint i) {
    if (!HAS_SHAPE_RECORDS || (c.flags & CYLINDER_CAPSULE) != 0u) {
        return capsule_parts(c);
    }
    return parts_of(SHAPE(i));
}

INLINE uint cylinder_index(IN(Cylinder) c) {
    return c.flags >> CYLINDER_INDEX_SHIFT;
}

// The smallest float above t (t > 0): intersect_cylinder's bound is strict, and an
// equal t must still reach the tie-break. Without a hit the bound stays UNBOUNDED,
// as for the plain loop.
INLINE real next_float_up(real t) {
    return uintBitsToFloat(floatBitsToUint(t) + 1u);
}

// The ray a task walks against cylinder i of the reordered array, with one intersection
// for both kinds of ray (lavapipe runs both sides of every branch): a camera ray keeps
// the least (t, scene-file index) with its normal, so visiting cylinders in any order
// gives the plain loop's hit; a shadow or occlusion ray is blocked (cosine 0) by any
// cylinder but the one it leaves, which blocks_itself decided about, before its reach.
// In a scene with other shapes (HAS_SHAPES), every cylinder is tested as one
// (shapes.h: hit_shape), which gives a cylinder's bits.
INLINE void test_cylinder(SCENE_IN IN(Ray) ray, IN(Cylinder) c, uint i, INOUT(TaskState) task) {
    bool nearest = task.phase == PHASE_NEAREST;
    real tmax = nearest ? (task.hit != 0u ? next_float_up(task.hit_t) : UNBOUNDED) : task.reach;
    Hit hit;
    bool tested = nearest || i != task.hit - 1u;
    bool found = false;
    if (HAS_SHAPES) {
        found = tested && hit_shape(ray, shape_of(c), parts_at(SCENE_ARG c, i), tmax, nearest, hit);
    } else {
        found = tested && intersect_cylinder(ray, shape_of(c), real(0), tmax, hit);
    }
    // A camera ray's hit below tmax has t <= hit_t: only an equal t needs the index.
    if (found && nearest && (hit.t != task.hit_t || cylinder_index(c) < task.hit_id)) {
        task.hit = i + 1u;
        task.hit_t = hit.t;
        task.hit_id = cylinder_index(c);
        task.normal = hit.normal;
    }
    if (found && !nearest) {
        task.cosine = real(0);
    }
}

// Whether the hit cylinder blocks light leaving its hit point p (normal n) towards
// `to_light` (cylinder.h: blocks_itself; shapes.h: shape_blocks_itself).
INLINE bool hit_blocks_itself(SCENE_IN IN(TaskState) task, vec3 p, vec3 to_light) {
    uint i = task.hit - 1u;
    Cylinder c = CYLINDER(i);
    if (HAS_SHAPES) {
        return shape_blocks_itself(shape_of(c), parts_at(SCENE_ARG c, i), p, task.normal, to_light);
    }
    return blocks_itself(shape_of(c), p, task.normal, to_light);
}
