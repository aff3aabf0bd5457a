// Walking the bounding volume hierarchy: one node per step, so that a pixel's work can
// stop after any step and resume later (trace.h). Kernel header, single precision
// only: see bridge.h for the rules. Needs NODE(i) and CYLINDER(i) (trace.h).
//
// The nearest hit is the least (t, scene-file index) pair, so the order in which
// nodes are visited cannot change it: the BVH gives the very hit the plain loop over
// every cylinder gives, and shadow rays only ask whether any cylinder blocks.

// A ray prepared for box tests: 1/D per axis.
struct RaySlabs {
    vec3 origin;
    vec3 inverse;
};

// 1/d, with components below 1e-20 taken as +-1e-20 rather than divided by: slab
// distances stay finite (|x| <= 2e9, so |t| <= 2e29), and such a ray moves less than
// 1e-10 along that axis over any distance in a validated scene, which the boxes'
// absolute padding covers.
INLINE real slab_inverse(real d) {
    if (abs(d) < real(1e-20)) {
        return d < real(0) ? real(-1e20) : real(1e20);
    }
    return real(1) / d;
}

INLINE RaySlabs ray_slabs(IN(Ray) ray) {
    RaySlabs s;
    s.origin = ray.origin;
    s.inverse = vec3(slab_inverse(ray.dir.x), slab_inverse(ray.dir.y), slab_inverse(ray.dir.z));
    return s;
}

// Whether the ray meets the box at some 0 <= t <= tmax, and where it enters.
INLINE bool box_entry(IN(RaySlabs) r, vec3 lo, vec3 hi, real tmax, OUT(real) entry) {
    vec3 a = (lo - r.origin) * r.inverse;
    vec3 b = (hi - r.origin) * r.inverse;
    vec3 near_t = min(a, b);
    vec3 far_t = max(a, b);
    entry = max(max(near_t.x, near_t.y), max(near_t.z, real(0)));
    real exit = min(min(far_t.x, far_t.y), min(far_t.z, tmax));
    return entry <= exit;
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

// Starts a traversal at the root, if the ray meets the root's box before tmax.
INLINE void begin_traversal(SCENE_IN IN(FrameParams) frame, IN(RaySlabs) r, real tmax, INOUT(TaskState) task) {
    task.depth = 0u;
    task.node = NO_NODE;
    task.node_entry = real(0);
    if (frame.node_count == 0u) {
        return;
    }
    BvhNode root = NODE(0u);
    real entry;
    if (box_entry(r, root.lo, root.hi, tmax, entry)) {
        task.node = 0u;
        task.node_entry = entry;
    }
}

INLINE void pop_node(SCENE_IN INOUT(TaskState) task) {
    if (task.depth == 0u) {
        task.node = NO_NODE;
        return;
    }
    task.depth = task.depth - 1u;
    task.node = STACK_NODE(task.depth);
    task.node_entry = STACK_ENTRY(task.depth);
}

INLINE void end_traversal(INOUT(TaskState) task) {
    task.node = NO_NODE;
    task.depth = 0u;
}

// An inner node: go on to the nearer child the ray meets, and stack the farther.
INLINE void visit_children(SCENE_IN IN(RaySlabs) r, IN(BvhNode) node, real tmax, INOUT(TaskState) task) {
    BvhNode left = NODE(node.first);
    BvhNode right = NODE(node.first + 1u);
    real left_entry;
    real right_entry;
    bool left_hit = box_entry(r, left.lo, left.hi, tmax, left_entry);
    bool right_hit = box_entry(r, right.lo, right.hi, tmax, right_entry);
    if (left_hit && right_hit) {
        bool left_first = left_entry <= right_entry;
        STACK_NODE(task.depth) = left_first ? node.first + 1u : node.first;
        STACK_ENTRY(task.depth) = left_first ? right_entry : left_entry;
        task.depth = task.depth + 1u;
        task.node = left_first ? node.first : node.first + 1u;
        task.node_entry = left_first ? left_entry : right_entry;
    } else if (left_hit || right_hit) {
        task.node = left_hit ? node.first : node.first + 1u;
        task.node_entry = left_hit ? left_entry : right_entry;
    } else {
        pop_node(SCENE_ARG task);
    }
}

// A leaf, for the nearest hit: keep the least (t, scene-file index).
INLINE void nearest_in_leaf(SCENE_IN IN(Ray) ray, IN(BvhNode) node, INOUT(TaskState) task) {
    for (uint i = node.first; i < node.first + node.count; ++i) {
        Cylinder c = CYLINDER(i);
        Hit hit;
        real tmax = task.hit == 0u ? UNBOUNDED : next_float_up(task.hit_t);
        if (intersect_cylinder(ray, shape_of(c), real(0), tmax, hit)) {
            bool ties = hit.t == task.hit_t;
            if (!ties || task.hit == 0u || cylinder_index(c) < cylinder_index(CYLINDER(task.hit - 1u))) {
                task.hit = i + 1u;
                task.hit_t = hit.t;
            }
        }
    }
    pop_node(SCENE_ARG task);
}

// A leaf, for a shadow ray: any cylinder but the one the ray leaves ends the walk.
INLINE void occluders_in_leaf(SCENE_IN IN(Ray) ray, IN(BvhNode) node, INOUT(TaskState) task) {
    uint self = task.hit - 1u;
    for (uint i = node.first; i < node.first + node.count && task.blocked == 0u; ++i) {
        Hit hit;
        if (i != self && intersect_cylinder(ray, shape_of(CYLINDER(i)), real(0), UNBOUNDED, hit)) {
            task.blocked = 1u;
        }
    }
    if (task.blocked != 0u) {
        end_traversal(task);
    } else {
        pop_node(SCENE_ARG task);
    }
}

// Walks inner nodes, one an iteration, until a leaf is due, the walk is over or the
// budget is spent; returns the iterations it took, its exit test included. Running
// down to the leaves before testing any keeps the lanes of a SIMD machine (lavapipe)
// doing the same kind of work at the same time.
INLINE uint descend(SCENE_IN IN(RaySlabs) r, uint budget, INOUT(TaskState) task, OUT(BvhNode) leaf) {
    uint spent = 1u;
    leaf.count = 0u;
    while (task.node != NO_NODE && spent < budget) {
        real tmax = task.phase == PHASE_NEAREST ? task.hit_t : UNBOUNDED;
        if (task.node_entry > tmax) {  // stacked before a nearer hit was found
            pop_node(SCENE_ARG task);
        } else {
            BvhNode node = NODE(task.node);
            if (node.count != 0u) {
                leaf = node;
                return spent;
            }
            visit_children(SCENE_ARG r, node, tmax, task);
        }
        spent = spent + 1u;
    }
    return spent;
}

// Tests the leaf's cylinders; returns the iterations its loop took.
INLINE uint visit_leaf(SCENE_IN IN(Ray) ray, IN(BvhNode) leaf, INOUT(TaskState) task) {
    if (task.phase == PHASE_NEAREST) {
        nearest_in_leaf(SCENE_ARG ray, leaf, task);
    } else {
        occluders_in_leaf(SCENE_ARG ray, leaf, task);
    }
    return leaf.count + 1u;
}
