// The kernel headers compiled as C++: once in single precision, the code both
// backends run (the compute shader includes the same files as GLSL), and once in
// double precision, the reference the tests measure the single-precision math against.
#pragma once

#include <experimental/simd>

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
#include "kernel/ray.h"
#include "kernel/cylinder.h"
#include "kernel/camera.h"
#include "kernel/shading.h"

struct WideNode;

struct SceneData {
    const Cylinder *cylinders;  // in BVH order
    const Light *lights;
    const BvhNode *nodes;
    const WideNode *wide = nullptr;  // the CPU's walk, where the scene has it (wide_walk.h)
    uint wide_root = NO_NODE;
};

struct TraversalStack {
    uvec2 entries[BVH_STACK_SIZE];
};

#define SCENE_IN [[maybe_unused]] const SceneData &scene, [[maybe_unused]] TraversalStack &stack,
#define SCENE_ARG scene, stack,
#define CYLINDER(i) scene.cylinders[i]
#define LIGHT(i) scene.lights[i]
#define NODE(i) scene.nodes[i]
#define STACK(i) stack.entries[i]
#define SUBGROUP_MAX(x) (x)

#include "kernel/hits.h"
#include "kernel/bvh.h"
#include "kernel/wide_walk.h"
#include "kernel/trace.h"
}  // namespace cylcast::kernel

namespace cylcast::reference {
using real = double;
using vec3 = glm::dvec3;
using glm::abs;
using glm::dot;
using glm::max;
using glm::min;
using glm::sqrt;

#include "kernel/ray.h"
#include "kernel/cylinder.h"
#include "kernel/shading.h"
}  // namespace cylcast::reference
