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

INLINE uint cylinder_index(IN(Cylinder) c) {
    return c.flags >> CYLINDER_INDEX_SHIFT;
}

// The smallest float above t (t > 0): intersect_cylinder's bound is strict, and an
// equal t must still reach the tie-break. Without a hit the bound stays UNBOUNDED,
// as for the plain loop.
INLINE real next_float_up(real t) {
    return uintBitsToFloat(floatBitsToUint(t) + 1u);
}

// A camera ray against cylinder i of the reordered array: the task keeps the least
// (t, scene-file index) with its normal. Visiting cylinders in any order gives the
// same hit, so the plain loop's.
INLINE void keep_nearest(IN(Ray) ray, IN(Cylinder) c, uint i, INOUT(TaskState) task) {
    real tmax = task.hit != 0u ? next_float_up(task.hit_t) : UNBOUNDED;
    Hit hit;
    // A hit below tmax has t <= hit_t: only an equal t needs the index.
    if (intersect_cylinder(ray, shape_of(c), real(0), tmax, hit) &&
        (hit.t != task.hit_t || cylinder_index(c) < task.hit_id)) {
        task.hit = i + 1u;
        task.hit_t = hit.t;
        task.hit_id = cylinder_index(c);
        task.normal = hit.normal;
    }
}

// A shadow ray from the hit towards a light: whether cylinder i, any but the one the
// ray leaves (blocks_itself decides about that one), stands in the way.
INLINE bool blocks_light(IN(Ray) ray, IN(Cylinder) c, uint i, IN(TaskState) task) {
    Hit hit;
    return i != task.hit - 1u && intersect_cylinder(ray, shape_of(c), real(0), UNBOUNDED, hit);
}
