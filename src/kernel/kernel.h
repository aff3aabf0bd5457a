// The kernel headers compiled as C++: once in single precision, the code both
// backends run (the compute shader includes the same files as GLSL), and once in
// double precision, the reference the tests measure the single-precision math against.
#pragma once

#include <cstddef>
#include <stdexcept>

#include "kernel/bridge.h"

namespace cylcast::kernel {
using real = float;
using vec3 = glm::vec3;
using uint = std::uint32_t;
using uvec2 = glm::uvec2;
using glm::abs;
using glm::bitfieldReverse;
using glm::dot;
using glm::floatBitsToUint;
using glm::max;
using glm::min;
using glm::sqrt;
using glm::uintBitsToFloat;

#include "kernel/layout.h"
// The CPU's branches cost only when taken: every feature is compiled in (layout.h).
#define USES(feature) true
#include "kernel/ray.h"
#include "kernel/cylinder.h"
#include "kernel/shapes.h"
#include "kernel/camera.h"
#include "kernel/shading.h"
#include "kernel/lighting.h"
#include "kernel/occlusion.h"

struct WideNode;

struct SceneData {
    const Cylinder *cylinders;  // in BVH order
    const Light *lights;
    const BvhNode *nodes;
    const real *materials;  // the specular weight of each material (layout.h: CYLINDER_MATERIAL_SHIFT)
    const WideNode *wide = nullptr;  // the CPU's walk, where the scene has it (wide_walk.h)
    uint wide_root = NO_NODE;
    const SegmentShape *shapes = nullptr;  // one a cylinder where the scene has shapes beside capsules, else none
    bool shaped = false;                   // the scene has shapes, capsules at least
};

// The binary walk's stack. The builder keeps every leaf within BVH_MAX_DEPTH and the
// ordered walk stacks at most one node a level, so it never overflows; in C++ that is
// checked at every push and pop, rather than taken on trust.
struct TraversalStack {
    uvec2 entries[BVH_STACK_SIZE];
    uvec2 &at(uint i) {
        if (i >= BVH_STACK_SIZE) throw std::logic_error("the BVH walk's stack overflowed");
        return entries[i];
    }
};
static_assert(BVH_STACK_SIZE >= BVH_MAX_DEPTH, "one entry a level of the deepest leaf");

#define SCENE_IN [[maybe_unused]] const SceneData &scene, [[maybe_unused]] TraversalStack &stack,
#define SCENE_ARG scene, stack,
#define CYLINDER(i) scene.cylinders[i]
#define LIGHT(i) scene.lights[i]
#define MATERIAL(m) scene.materials[m]
#define NODE(i) scene.nodes[i]
#define SHAPE(i) scene.shapes[i]
// The CPU tests the scene's shapes only where it has some, as the shader compiles them in.
#define HAS_SHAPES (scene.shaped)
#define HAS_SHAPE_RECORDS (scene.shapes != nullptr)
#define STACK(i) stack.at(i)
#define SUBGROUP_MAX(x) (x)

#include "kernel/hits.h"
#include "kernel/bvh.h"
#include "kernel/wide_walk.h"
#include "kernel/trace.h"

// lavapipe's 65535 passes a SIMD vector (layout.h): the most a task spends, its budget
// and the last pass's overrun and the loop's exit, stays below.
static_assert(MAX_STEP_BUDGET + WALK_PASS_OVERHEAD + 1u < 65535u, "the loop budget exceeds lavapipe's loop limit");
}  // namespace cylcast::kernel

namespace cylcast::reference {
using real = double;
using vec3 = glm::dvec3;
using glm::abs;
using glm::dot;
using glm::max;
using glm::min;
using glm::sqrt;

using uint = std::uint32_t;

#include "kernel/ray.h"
#include "kernel/cylinder.h"
#include "kernel/shapes.h"
#include "kernel/shading.h"
}  // namespace cylcast::reference
