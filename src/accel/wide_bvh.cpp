#include "accel/wide_bvh.h"

#include <algorithm>

namespace cylcast {
namespace {

float half_area(const kernel::BvhNode &n) {
    glm::vec3 e = n.hi - n.lo;
    return e.x * e.y + e.y * e.z + e.z * e.x;
}

// Lays out the wide nodes. Each inner node's descendants lie in one run of the binary
// array, after it (bvh_builder.h); the children of a wide node are laid out in the
// order of their runs, so the binary array is read from front to back, and where it is
// `consumed` the part already read is given back as the wide nodes grow.
class Widener {
public:
    Widener(const NodeArray &binary, NodeArray *consumed, LargeVector<kernel::WideNode> &out)
        : binary_(binary), consumed_(consumed), out_(out) {}

    // The wide node standing for binary inner node `inner`, and those below it: its index.
    std::uint32_t lay_out(const kernel::BvhNode inner) {  // a copy: its own slot may be given back
        forget_before(inner.first);
        std::uint32_t children[kernel::WIDE_CHILDREN] = {inner.first, inner.first + 1};
        int heights[kernel::WIDE_CHILDREN] = {height(inner.first, kLowest), height(inner.first + 1, kLowest)};
        int count = 2;
        for (int open; count < kernel::WIDE_CHILDREN && (open = next_to_open(children, heights, count)) >= 0;) {
            std::uint32_t first = binary_[children[open]].first;
            children[open] = first;
            heights[open] = height(first, kLowest);
            children[count] = first + 1;
            heights[count++] = height(first + 1, kLowest);
        }
        const auto index = std::uint32_t(out_.size());
        out_.emplace_back();
        kernel::WideNode node{};
        kernel::BvhNode child[kernel::WIDE_CHILDREN];
        int runs[kernel::WIDE_CHILDREN], inner_children = 0;
        for (int k = 0; k < count; ++k) {
            child[k] = binary_[children[k]];
            for (int axis = 0; axis < 3; ++axis) {
                node.lo[axis][k] = child[k].lo[axis];
                node.hi[axis][k] = child[k].hi[axis];
            }
            node.child[k] = kernel::node_ref(child[k]);
            if (child[k].count == 0) {
                runs[inner_children++] = k;
            } else {
                node.leaves |= 1u << k;
            }
            node.used |= 1u << k;
        }
        for (int k = count; k < kernel::WIDE_CHILDREN; ++k) node.child[k] = kernel::NO_NODE;
        for (int r = 1; r < inner_children; ++r) {  // at most eight: sorted by insertion
            for (int q = r; q > 0 && child[runs[q]].first < child[runs[q - 1]].first; --q) std::swap(runs[q], runs[q - 1]);
        }
        for (int r = 0; r < inner_children; ++r) node.child[runs[r]] = lay_out(child[runs[r]]);
        out_[index] = node;
        return index;
    }

private:
    // Which of a wide node's children to open next (its two children take its slot and
    // a free one), or -1 where all are leaves. The lowest subtree first, up to a height
    // of kLowest: one left unopened becomes a wide node of its own, with two or three
    // children where it is low. Among equals, the largest box, as in Embree's and
    // tinybvh's layouts. The largest box alone left half the slots empty: at 10^6
    // random cylinders, 239k wide nodes against 121k, and the CPU trace 1.78 s
    // against 1.58 s.
    // heights[k]: height(children[k], kLowest), kept beside the children as they are opened.
    int next_to_open(const std::uint32_t *children, const int *heights, int count) const {
        int open = -1, open_height = 0;
        for (int k = 0; k < count; ++k) {
            const kernel::BvhNode &c = binary_[children[k]];
            if (c.count != 0) continue;
            const int h = heights[k];
            if (open < 0 || h < open_height || (h == open_height && half_area(c) > half_area(binary_[children[open]]))) {
                open = k;
                open_height = h;
            }
        }
        return open;
    }

    static constexpr int kLowest = 3;
    // The height of node n's subtree (a leaf's is 0), or limit + 1 where it is more.
    int height(std::uint32_t n, int limit) const {
        if (binary_[n].count != 0) return 0;
        if (limit == 0) return 1;
        const std::uint32_t f = binary_[n].first;
        return 1 + std::max(height(f, limit - 1), height(f + 1, limit - 1));
    }

    void forget_before(std::uint32_t node) {
        if (consumed_ == nullptr || node < forgotten_ + kForgetStep) return;
        forget_front(*consumed_, node);
        forgotten_ = node;
    }

    static constexpr std::uint32_t kForgetStep = 1u << 16;
    const NodeArray &binary_;
    NodeArray *consumed_;
    LargeVector<kernel::WideNode> &out_;
    std::uint32_t forgotten_ = 0;
};

WideBvh widen(const NodeArray &binary, NodeArray *consumed) {
    WideBvh wide;
    wide.built = true;
    if (binary.empty()) return wide;
    if (binary[0].count != 0) {
        wide.root = kernel::node_ref(binary[0]);
        return wide;
    }
    // About one wide node for every three inner binary nodes, half the nodes inner.
    wide.nodes.reserve(binary.size() / 4 + 1);
    wide.root = Widener(binary, consumed, wide.nodes).lay_out(binary[0]);
    return wide;
}

}  // namespace

WideBvh widen(const NodeArray &binary) {
    return widen(binary, nullptr);
}

WideBvh widen_consuming(NodeArray &binary) {
    WideBvh wide = widen(binary, &binary);
    release(binary);
    return wide;
}

}  // namespace cylcast
