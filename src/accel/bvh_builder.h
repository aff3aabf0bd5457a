// The acceleration structure: a bounding volume hierarchy over the cylinders, built
// on the CPU with a binned surface-area heuristic and flattened into the node array
// both backends walk (kernel/bvh.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

#include "kernel/kernel.h"
#include "util/huge_pages.h"

namespace cylcast {

// An axis-aligned box, in single precision as the device reads it.
struct Box {
    glm::vec3 lo{0};
    glm::vec3 hi{0};
};

// The exact bounds of the cylinder the kernel intersects, rounded outwards and padded
// so that no ray the float cylinder test accepts can miss the box in the float box
// test (bvh_builder.cpp says by how much). `reach`: the largest coordinate of any
// ray origin, the eye's or a hit's.
Box cylinder_bounds(const kernel::Cylinder &cylinder, double reach = 0);

// Sibling pairs share a cache line: the array is at least 64-byte aligned. The builder
// sizes it for the most nodes a tree can have and touches only those it makes.
using NodeArray = std::vector<kernel::BvhNode, UninitialisedAllocator<kernel::BvhNode>>;

// Where the children of the root start: node 1 is padding, so that every pair of
// siblings starts at an even index, on a cache line of its own.
inline constexpr std::uint32_t kFirstPair = 2;

struct Bvh {
    NodeArray nodes;     // depth first, the root first; empty when there are no cylinders
    unsigned depth = 0;  // of the deepest leaf, the root being 0
    unsigned leaves = 0;
};

// Leaves hold at most this many cylinders.
inline constexpr unsigned kMaxLeafSize = 4;
static_assert(kMaxLeafSize >= 1 && kMaxLeafSize - 1 <= (~0u >> kernel::NODE_COUNT_SHIFT & 3u),
              "a node reference keeps a leaf's count - 1 in two bits (kernel/layout.h)");
static_assert(kMaxLeafSize + 1 <= kernel::LEAF_PASSES, "the loop budget counts a leaf's passes (kernel/trace.h)");

// The walk a tree is shaped for: the shader's binary one (and any walk of both), or
// the CPU's wide one, which smaller leaves suit (bvh_builder.cpp: box_cost). Either
// tree gives every walk the same hits.
enum class TreeFor { binary_walk, wide_walk };

// Puts the cylinders in the order the leaves name them, and `shapes`, where given (one a
// cylinder), in the same order. `threads` 0: one per hardware thread.
Bvh build_bvh(LargeVector<kernel::Cylinder> &cylinders, LargeVector<kernel::SegmentShape> *shapes = nullptr,
              unsigned threads = 0, double reach = 0, TreeFor walk = TreeFor::binary_walk);

}  // namespace cylcast
