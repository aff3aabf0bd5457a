// The CPU backend's walk of the hierarchy: the binary tree collapsed into nodes of
// eight children (accel/wide_bvh.h), whose boxes one ray tests together, eight lanes
// at once where the processor has 256-bit vectors, walked to the end in one go in a
// tree a third as deep as the binary one. The walk itself is in cpu/wide_walk.cpp,
// compiled by Highway for each SIMD target and chosen when it first runs. The step at
// a cylinder is the shared one (hits.h: test_cylinder), and the nearest hit is the
// least (t, index) whatever order nodes are visited in, so the result is the binary
// walk's bit for bit (tests/accel_test.cpp checks both walks against the plain loop
// on every pixel). C++ only: kernel.h includes it in namespace cylcast::kernel, after
// the binary walk.

// Eight children's boxes side by side, as the SIMD loads want them: lo[axis][child].
const int WIDE_CHILDREN = 8;
struct alignas(64) WideNode {
    real lo[3][WIDE_CHILDREN];
    real hi[3][WIDE_CHILDREN];
    uint child[WIDE_CHILDREN];  // node references (layout.h), inner ones into the wide array
    uint used;                  // bit k: child k exists (an empty slot's box is all zeros)
    uint leaves;                // bit k: child k is a leaf
    uint pad[6];
};
static_assert(sizeof(WideNode) == 256, "four cache lines");
static_assert(offsetof(WideNode, hi) == 96 && offsetof(WideNode, child) == 192, "32-byte aligned rows");

// The whole walk of `ray` for the task's phase (cpu/wide_walk.cpp): a camera ray's
// nearest hit, or whether a shadow or occlusion ray is blocked (task.cosine 0).
void walk_wide(const SceneData &scene, TraversalStack &stack, const Ray &ray, TaskState &task);
// The nearest hits of `count` camera rays, rays[k] for *tasks[k], walked together in
// packets of the SIMD width: each finds the hit it would find alone.
void walk_wide_packet(const SceneData &scene, TraversalStack &stack, const Ray *rays, TaskState *const *tasks, int count);

// The walk trace.h asks for (run_pass): the wide one, to the end in one go, where the
// scene has it; else a pass's worth of the binary one. Returns the loop passes spent.
INLINE uint walk_pass(SCENE_IN IN(Ray) ray, uint cap, INOUT(TaskState) task) {
    if (scene.wide == nullptr) return binary_walk_pass(SCENE_ARG ray, cap, task);
    if (task.node == NO_NODE) return 0u;  // no walk: the light is behind or blocked by the hit cylinder
    walk_wide(scene, stack, ray, task);
    end_walk(task);
    return 1u;
}
