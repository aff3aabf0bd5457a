#include "accel/wide_bvh.h"

#include <algorithm>

namespace cylcast {
namespace {

float half_area(const kernel::BvhNode &n) {
    glm::vec3 e = n.hi - n.lo;
    return e.x * e.y + e.y * e.z + e.z * e.x;
}

// Lays out the wide node standing for binary inner node `inner`, and those below it;
// returns its index.
std::uint32_t widen_node(const NodeArray &binary, std::uint32_t inner, LargeVector<kernel::WideNode> &out) {
    std::uint32_t children[4] = {binary[inner].first, binary[inner].first + 1};
    int count = 2;
    while (count < 4) {
        int open = -1;
        for (int k = 0; k < count; ++k) {
            if (binary[children[k]].count == 0 && (open < 0 || half_area(binary[children[k]]) > half_area(binary[children[open]])))
                open = k;
        }
        if (open < 0) break;
        std::uint32_t first = binary[children[open]].first;
        children[open] = first;
        children[count++] = first + 1;
    }
    const auto index = std::uint32_t(out.size());
    out.emplace_back();
    kernel::WideNode node{};
    for (int k = 0; k < count; ++k) {
        const kernel::BvhNode &child = binary[children[k]];
        for (int axis = 0; axis < 3; ++axis) {
            node.lo[axis][k] = child.lo[axis];
            node.hi[axis][k] = child.hi[axis];
        }
        node.child[k] = child.count != 0 ? kernel::node_ref(child) : widen_node(binary, children[k], out);
        node.used |= 1u << k;
    }
    for (int k = count; k < 4; ++k) node.child[k] = kernel::NO_NODE;
    out[index] = node;
    return index;
}

}  // namespace

WideBvh widen(const NodeArray &binary) {
    WideBvh wide;
    wide.built = true;
    if (binary.empty()) return wide;
    if (binary[0].count != 0) {
        wide.root = kernel::node_ref(binary[0]);
        return wide;
    }
    // About one wide node for every three inner binary nodes, half the nodes inner.
    wide.nodes.reserve(binary.size() / 4 + 1);
    wide.root = widen_node(binary, 0, wide.nodes);
    return wide;
}

}  // namespace cylcast
