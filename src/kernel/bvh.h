// Walking the bounding volume hierarchy: one node per step, so that a pixel's work can
// stop after any step and resume later (trace.h). The walk the shader runs, and the
// CPU's reference. Kernel header, single precision only: see bridge.h for the rules.
// Needs NODE(i), CYLINDER(i), the traversal stack STACK(i) and SUBGROUP_MAX(x)
// (kernel.h, render.comp).
//
// The nearest hit is the least (t, scene-file index) pair, so the order in which
// nodes are visited cannot change it: the BVH gives the very hit the plain loop over
// every cylinder gives, and shadow rays only ask whether any cylinder blocks.
//
// Each function below appears once in the compiled shader: lavapipe executes both
// sides of every branch for all lanes of a SIMD vector, so what a pass of a loop
// costs there is all the code inside it, taken or not.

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

INLINE uint node_ref(IN(BvhNode) node) {
    return node.count == 0u ? node.first : NODE_LEAF_BIT | ((node.count - 1u) << NODE_COUNT_SHIFT) | node.first;
}

// A walk starts at the root with an empty stack. The root's own box is not tested:
// its children's boxes are, and a leaf root's cylinders test themselves.
INLINE void begin_walk(IN(FrameParams) frame, INOUT(TaskState) task) {
    task.node = frame.root;
    task.node_entry = real(0);
    task.depth = 0u;
}

INLINE void end_walk(INOUT(TaskState) task) {
    task.node = NO_NODE;
    task.depth = 0u;
}

INLINE void pop_node(SCENE_IN INOUT(TaskState) task) {
    if (task.depth == 0u) {
        task.node = NO_NODE;
        return;
    }
    task.depth = task.depth - 1u;
    uvec2 top = STACK(task.depth);
    task.node = top.x;
    task.node_entry = uintBitsToFloat(top.y);
}

// The farthest distance a node may start at and still matter: the nearest hit so
// far for a camera ray, the reach of a shadow or occlusion ray.
INLINE real walk_limit(IN(TaskState) task) {
    return task.phase == PHASE_NEAREST ? task.hit_t : task.reach;
}

// An inner node, whose children are nodes first and first + 1: go on to the nearer
// child the ray meets and stack the farther; returns false when it meets neither.
INLINE bool visit_children(SCENE_IN IN(RaySlabs) r, uint first, real tmax, INOUT(TaskState) task) {
    BvhNode left = NODE(first);
    BvhNode right = NODE(first + 1u);
    real left_entry;
    real right_entry;
    bool left_hit = box_entry(r, left.lo, left.hi, tmax, left_entry);
    bool right_hit = box_entry(r, right.lo, right.hi, tmax, right_entry);
    bool left_first = left_hit && (!right_hit || left_entry <= right_entry);
    if (left_hit && right_hit) {
        STACK(task.depth) = uvec2(node_ref(left_first ? right : left),
                                  floatBitsToUint(left_first ? right_entry : left_entry));
        task.depth = task.depth + 1u;
    }
    task.node = node_ref(left_first ? left : right);
    task.node_entry = left_first ? left_entry : right_entry;
    return left_hit || right_hit;
}

// Walks inner nodes, one an iteration, until a leaf is due, the walk is over or `cap`
// iterations are spent; returns the iterations, and the leaf due or NO_NODE. Running
// down to the leaves before testing any keeps the lanes of a SIMD machine (lavapipe)
// doing the same kind of work at the same time.
INLINE uint descend(SCENE_IN IN(RaySlabs) r, uint cap, INOUT(TaskState) task, OUT(uint) leaf) {
    uint steps = 0u;
    leaf = NO_NODE;
    while (task.node != NO_NODE && steps < cap) {
        steps = steps + 1u;
        real tmax = walk_limit(task);
        bool pop = task.node_entry > tmax;  // stacked before a nearer hit was found
        if (!pop) {
            if (task.node >= NODE_LEAF_BIT) {
                leaf = task.node;
                break;
            }
            pop = !visit_children(SCENE_ARG r, task.node, tmax, task);
        }
        if (pop) {
            pop_node(SCENE_ARG task);
        }
    }
    return steps;
}

// Tests the leaf's cylinders, then moves on. For a camera ray it keeps the least
// (t, scene-file index) with its normal; for a shadow or occlusion ray any cylinder but
// the one the ray leaves blocks it (cosine 0) and ends the walk.
INLINE void visit_leaf(SCENE_IN IN(Ray) ray, uint leaf, INOUT(TaskState) task) {
    bool nearest = task.phase == PHASE_NEAREST;
    uint first = leaf & NODE_FIRST_MASK;
    uint end = leaf == NO_NODE ? first : first + ((leaf >> NODE_COUNT_SHIFT) & 3u) + 1u;
    for (uint i = first; i < end && (nearest || task.cosine != real(0)); ++i) {
        test_cylinder(SCENE_ARG ray, CYLINDER(i), i, task);
    }
    if (leaf == NO_NODE) {
        return;  // the descent stopped short of a leaf
    }
    if (task.cosine == real(0) && !nearest) {
        end_walk(task);
    } else {
        pop_node(SCENE_ARG task);
    }
}

// Leaves a pass of the task loop walks to, at most. lavapipe runs all of a pass's code
// for every lane, the shading of a walk that ended included, so a pass should do more
// walking than one leaf's worth; it stops early once no lane of the subgroup walks on,
// or a scene whose walks need one leaf (N = 1) pays for the empty rounds (45% more
// trace time). Four against one on lavapipe (cylcast_bench; 960x540 renders): N = 1
// as fast, 10^4 random cylinders 16% faster, 10^6 as fast, 10^6 streamline segments
// 3-13% faster; eight, no better.
const uint LEAVES_PER_PASS = 4u;

// Budget accounting, in passes of the loops of a SIMD vector (layout.h). Each leaf
// of a pass takes the descent's passes (its lanes' most iterations, and the one in
// which all have stopped), the leaf's (at most kMaxLeafSize + 1) and one of the loop
// over leaves; a pass adds that loop's exit and its own.
const uint LEAF_PASSES = 5u;
const uint WALK_PASS_OVERHEAD = LEAVES_PER_PASS * (LEAF_PASSES + 2u) + 2u;

// LEAVES_PER_PASS leaves' worth of the walk, at most `cap` loop passes spent on
// descents: the unit of work a pass of the task loop takes (trace.h: run_pass). The
// lanes of a subgroup leave the loop together, a finished walk doing nothing until
// then, so that each subgroup maximum is taken by all of them. Returns the passes
// spent on descents.
INLINE uint binary_walk_pass(SCENE_IN IN(Ray) ray, uint cap, INOUT(TaskState) task) {
    RaySlabs r = ray_slabs(ray);
    uint spent = 0u;
    for (uint k = 0u; k < LEAVES_PER_PASS; ++k) {
        if (SUBGROUP_MAX(task.node != NO_NODE ? 1u : 0u) == 0u) break;  // no lane walks on
        uint leaf;
        uint steps = descend(SCENE_ARG r, cap - min(spent, cap), task, leaf);
        visit_leaf(SCENE_ARG ray, leaf, task);
        spent = spent + SUBGROUP_MAX(steps);
    }
    return spent;
}
