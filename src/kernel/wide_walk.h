// The CPU backend's walk of the hierarchy: the binary tree collapsed into nodes of four
// children (accel/wide_bvh.h), whose boxes one ray tests together with 4-wide SIMD
// instructions (std::experimental::simd: SSE on x86-64, NEON on arm64), walked to the
// end in one go, in a tree half as deep as the binary one. The step at a cylinder is
// the shared one (hits.h: test_cylinder), and the nearest hit is the least (t, index)
// whatever order nodes are visited in, so the result is the binary walk's bit for bit
// (tests/accel_test.cpp checks both walks against the plain loop on every pixel). C++
// only: kernel.h includes it in namespace cylcast::kernel, after the binary walk.

// Four children's boxes side by side, as the SIMD loads want them: lo[axis][child].
struct alignas(64) WideNode {
    real lo[3][4];
    real hi[3][4];
    uint child[4];  // node references (layout.h), inner ones into the wide array
    uint used;      // bit k: child k exists (an empty slot's box is all zeros)
    uint pad[3];
};
static_assert(sizeof(WideNode) == 128, "two cache lines");

namespace wide {

// The walks are inlined whole into each version of the CPU trace (cpu_renderer.cpp),
// but under AddressSanitizer, whose instrumentation of them inlined there made the
// sanitized build's CPU renders 3x slower (2.93 s against 1.05 s for one scene).
#if defined(__SANITIZE_ADDRESS__)
#define WALK_INLINE inline
#else
#define WALK_INLINE INLINE
#endif

namespace stdx = std::experimental;
using real4 = stdx::simd<real, stdx::simd_abi::deduce_t<real, 4>>;

inline real4 load4(const real *p) {
    return real4(p, stdx::vector_aligned);
}

// The ray of RaySlabs, each component in all four lanes.
struct Ray4 {
    real4 origin[3];
    real4 inverse[3];
};

inline Ray4 ray4(IN(RaySlabs) r) {
    Ray4 out;
    for (int axis = 0; axis < 3; ++axis) {
        out.origin[axis] = real4(r.origin[axis]);
        out.inverse[axis] = real4(r.inverse[axis]);
    }
    return out;
}

// box_entry (bvh.h) for the four children at once: the same operations, lane by lane.
// Returns bit k for each child the ray meets at some 0 <= t <= tmax; entry[k] its entry.
WALK_INLINE uint meet_children(const WideNode &node, const Ray4 &r, real tmax, real entry[4]) {
    real4 near_t[3], far_t[3];
    for (int axis = 0; axis < 3; ++axis) {
        real4 a = (load4(node.lo[axis]) - r.origin[axis]) * r.inverse[axis];
        real4 b = (load4(node.hi[axis]) - r.origin[axis]) * r.inverse[axis];
        near_t[axis] = stdx::min(a, b);
        far_t[axis] = stdx::max(a, b);
    }
    real4 enter = stdx::max(stdx::max(near_t[0], near_t[1]), stdx::max(near_t[2], real4(real(0))));
    real4 exit = stdx::min(stdx::min(far_t[0], far_t[1]), stdx::min(far_t[2], real4(tmax)));
    enter.copy_to(entry, stdx::element_aligned);
    auto meets = enter <= exit;
    uint bits = 0u;
    for (int k = 0; k < 4; ++k) bits |= uint(meets[k]) << k;
    return bits & node.used;
}

// The nodes a walk has still to visit, with the ray's entry into each. Each level of
// the wide tree (at most as deep as the binary one) stacks at most three, the last one
// four before it takes one back.
struct Pending {
    uint node;
    real entry;
};
const int kPendingSize = 3 * int(BVH_MAX_DEPTH) + 1;

[[noreturn]] inline void overflowed() {
    throw std::logic_error("the wide BVH walk's stack overflowed");
}

// Nearest first for a camera ray: the met children sorted by entry, the nearest
// visited next and the others stacked, the farthest lowest.
WALK_INLINE int stack_met_children(const WideNode &node, uint bits, const real entry[4], Pending *pending, int depth,
                              Pending &next) {
    Pending met[4];
    int count = 0;
    for (int k = 0; k < 4; ++k) {
        if ((bits >> k & 1u) == 0u) continue;
        Pending p{node.child[k], entry[k]};
        int at = count++;
        for (; at > 0 && met[at - 1].entry < p.entry; --at) met[at] = met[at - 1];
        met[at] = p;  // met is sorted by decreasing entry
    }
    if (depth + count - 1 > kPendingSize) overflowed();
    for (int k = 0; k + 1 < count; ++k) pending[depth++] = met[k];
    next = met[count - 1];
    return depth;
}

inline void leaf_range(uint leaf, OUT(uint) first, OUT(uint) end) {
    first = leaf & NODE_FIRST_MASK;
    end = first + ((leaf >> NODE_COUNT_SHIFT) & 3u) + 1u;
}

// The nearest hit of a camera ray: walk_limit (bvh.h) skips what lies beyond it.
WALK_INLINE void walk_nearest(const SceneData &scene, TraversalStack &stack, IN(Ray) ray, const Ray4 &r,
                              INOUT(TaskState) task) {
    Pending pending[kPendingSize];
    int depth = 0;
    Pending at{scene.wide_root, real(0)};
    for (;;) {
        if (at.entry <= task.hit_t) {
            if (at.node >= NODE_LEAF_BIT) {
                uint first, end;
                leaf_range(at.node, first, end);
                for (uint i = first; i < end; ++i) test_cylinder(scene, stack, ray, scene.cylinders[i], i, task);
            } else {
                const WideNode &node = scene.wide[at.node];
                real entry[4];
                uint bits = meet_children(node, r, task.hit_t, entry);
                if (bits != 0u) {
                    depth = stack_met_children(node, bits, entry, pending, depth, at);
                    continue;
                }
            }
        }
        if (depth == 0) return;
        at = pending[--depth];
    }
}

// Whether anything blocks a shadow or occlusion ray before its reach: any order will
// do, and the first blocker ends it.
WALK_INLINE bool walk_blocked(const SceneData &scene, TraversalStack &stack, IN(Ray) ray, const Ray4 &r,
                              INOUT(TaskState) task) {
    uint pending[kPendingSize];
    int depth = 0;
    uint at = scene.wide_root;
    for (;;) {
        if (at >= NODE_LEAF_BIT) {
            uint first, end;
            leaf_range(at, first, end);
            for (uint i = first; i < end; ++i) {
                test_cylinder(scene, stack, ray, scene.cylinders[i], i, task);
                if (task.cosine == real(0)) return true;
            }
        } else {
            const WideNode &node = scene.wide[at];
            real entry[4];
            uint bits = meet_children(node, r, task.reach, entry);
            if (depth + 4 > kPendingSize) overflowed();
            for (int k = 0; k < 4; ++k) {
                if (bits >> k & 1u) pending[depth++] = node.child[k];
            }
        }
        if (depth == 0) return false;
        at = pending[--depth];
    }
}

}  // namespace wide

// The walk trace.h asks for (run_pass): the wide one, to the end in one go, where the
// scene has it; else a pass's worth of the binary one. Returns the loop passes spent.
INLINE uint walk_pass(SCENE_IN IN(Ray) ray, uint cap, INOUT(TaskState) task) {
    if (scene.wide == nullptr) return binary_walk_pass(SCENE_ARG ray, cap, task);
    if (task.node == NO_NODE) return 0u;  // no walk: the light is behind or blocked by the hit cylinder
    wide::Ray4 r = wide::ray4(ray_slabs(ray));
    if (task.phase == PHASE_NEAREST) {
        wide::walk_nearest(scene, stack, ray, r, task);
    } else if (wide::walk_blocked(scene, stack, ray, r, task)) {
        task.cosine = real(0);
    }
    end_walk(task);
    return 1u;
}
