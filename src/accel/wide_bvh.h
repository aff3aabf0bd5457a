// The CPU's layout of the hierarchy: the binary tree of bvh_builder.h collapsed into
// nodes of eight children (kernel::WideNode, walked by cpu/wide_walk.cpp). Each node
// takes the place of a binary node and its descendants down to eight of them, the
// lowest subtrees opened first (wide_bvh.cpp says why). Same boxes, same leaves: only
// how many a fetch brings changes.
#pragma once

#include "accel/bvh_builder.h"

namespace cylcast {

struct WideBvh {
    LargeVector<kernel::WideNode> nodes;  // depth-first, the root first when it is an inner node
    std::uint32_t root = kernel::NO_NODE;  // a node reference: an inner wide node, a leaf, or none
    bool built = false;                    // false: the scene has no wide layout (the binary one is walked)
};

WideBvh widen(const NodeArray &binary);
// The same, giving the binary nodes back as they are read, for a walk that needs no
// other layout: at 10^7 cylinders the two side by side were the run's peak.
WideBvh widen_consuming(NodeArray &binary);

}  // namespace cylcast
