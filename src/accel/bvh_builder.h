// The acceleration structure: a bounding volume hierarchy over the cylinders, built
// on the CPU with a binned surface-area heuristic and flattened into the node array
// both backends walk (kernel/bvh.h).
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/kernel.h"

namespace cylcast {

// An axis-aligned box, in single precision as the device reads it.
struct Box {
    glm::vec3 lo{0};
    glm::vec3 hi{0};
};

// The exact bounds of the cylinder the kernel intersects, rounded outwards and padded
// so that no ray the float cylinder test accepts can miss the box in the float box
// test (bvh_builder.cpp says by how much).
Box cylinder_bounds(const kernel::Cylinder &cylinder);

struct Bvh {
    std::vector<kernel::BvhNode> nodes;  // the root first; empty when there are no cylinders
    std::vector<std::uint32_t> order;    // order[i]: the input index of the i-th cylinder the leaves name
    unsigned depth = 0;                  // of the deepest leaf, the root being 0
    unsigned leaves = 0;
};

// Leaves hold at most this many cylinders.
inline constexpr unsigned kMaxLeafSize = 4;

// `threads` 0: one per hardware thread.
Bvh build_bvh(const std::vector<kernel::Cylinder> &cylinders, unsigned threads = 0);

}  // namespace cylcast
