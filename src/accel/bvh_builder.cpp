#include "accel/bvh_builder.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <experimental/simd>
#include <limits>
#include <stdexcept>
#include <future>
#include <mutex>
#include <thread>

namespace cylcast {
namespace {

// Binned SAH: 12 bins per axis are within a few percent of a full sweep in the
// literature, at a fraction of its cost.
constexpr int kBins = 12;

// A node's cost against a cylinder test's, by the walk the tree is for. The shader
// walks the binary nodes a pass at a time, and fuller leaves are faster there: at 2,
// leaves gather 1-4 cylinders (1.1 M nodes for 10^6 random cylinders), and lavapipe's
// trace takes 4.14-4.29 s against 4.57-4.75 s at 1 (streamlines 6.67-6.87 s against
// 7.06-7.52 s). The CPU tests a wide node's eight boxes in one instruction, and
// smaller leaves pay there: at 1 (2.0 M nodes), 1.33 s against 1.44-1.47 s, and on the
// streamlines 2.49-2.52 s against 2.91-2.95 s; at 0.5 or 1.5, no faster.
float box_cost(TreeFor walk) {
    return walk == TreeFor::wide_walk ? 1.0f : 2.0f;
}

// Subtrees this large are built on a thread of their own.
constexpr std::size_t kParallelSize = 32768;

// Boxes as two 4-lane vectors (the fourth lane is along for the ride), so that the
// binning, which grows a box per cylinder and axis, takes one SIMD min and max for it.
namespace stdx = std::experimental;
using V4 = stdx::simd<float, stdx::simd_abi::deduce_t<float, 4>>;

struct Box4 {
    V4 lo{INFINITY};
    V4 hi{-INFINITY};

    [[gnu::always_inline]] void grow(const Box4 &b) {
        lo = stdx::min(lo, b.lo);
        hi = stdx::max(hi, b.hi);
    }
    [[gnu::always_inline]] void grow(V4 p) {
        lo = stdx::min(lo, p);
        hi = stdx::max(hi, p);
    }
    float half_area() const {
        V4 e = stdx::max(hi - lo, V4(0.0f));
        return e[0] * e[1] + e[1] * e[2] + e[2] * e[0];
    }
    glm::vec3 low() const { return {lo[0], lo[1], lo[2]}; }
    glm::vec3 high() const { return {hi[0], hi[1], hi[2]}; }
};

// The build sorts the cylinders themselves, with no array of boxes beside them: at 10^7
// cylinders that array (32 bytes each) and the copy that put the cylinders in its order
// afterwards were the run's peak. A cylinder's box is made afresh wherever the build
// needs it, in float and unpadded: close enough to choose planes by. The nodes' exact
// boxes come from cylinder_bounds once the tree is made (refit).
// Centroids are kept doubled, lo + hi.
struct Rough {
    V4 base;  // lanes: base, radius
    V4 axis;  // lanes: axis, height
    explicit Rough(const kernel::Cylinder &c) {
        static_assert(offsetof(kernel::Cylinder, radius) == 12 && offsetof(kernel::Cylinder, height) == 28);
        float f[8];
        std::memcpy(f, &c, sizeof f);
        base.copy_from(f, stdx::element_aligned);
        axis.copy_from(f + 4, stdx::element_aligned);
    }
    V4 top() const { return base + axis * V4(axis[3]); }
    // The fourth lane is not a coordinate and is never read.
    Box4 box() const {
        const V4 t = top();
        const V4 spread = V4(base[3]) * stdx::sqrt(stdx::max(V4(0.0f), V4(1.0f) - axis * axis));
        return {stdx::min(base, t) - spread, stdx::max(base, t) + spread};
    }
    V4 centroid2() const { return base + top(); }
};

// Cylinders [begin, end), with the union of their boxes and the bounds of their
// doubled centroids.
struct Range {
    std::size_t begin = 0;
    std::size_t end = 0;
    Box4 bounds;
    Box4 centroids;
    std::size_t size() const { return end - begin; }
};

// The nearest float at or below (above) x, without libm's nextafter: the build
// rounds six coordinates a cylinder.
float round_down(double x) {
    float f = float(x);
    if (double(f) <= x) return f;
    return f > 0 ? std::bit_cast<float>(std::bit_cast<std::uint32_t>(f) - 1)
                 : f < 0 ? std::bit_cast<float>(std::bit_cast<std::uint32_t>(f) + 1) : -std::numeric_limits<float>::denorm_min();
}

float round_up(double x) {
    return -round_down(-x);
}

// Levels of halving that bring n cylinders down to leaves.
unsigned levels_needed(std::size_t n) {
    std::size_t leaves = (n + kMaxLeafSize - 1) / kMaxLeafSize;
    return leaves <= 1 ? 0 : unsigned(std::bit_width(leaves - 1));
}

struct Bin {
    Box4 bounds;
    std::size_t count = 0;
};

// The cylinders of a range dropped into slabs along each axis, in one pass: kBins,
// or one a cylinder for small ranges, where setting up and sweeping twelve would cost
// more than the binning itself.
struct Binning {
    Bin bins[3][kBins];
    int used = kBins;
    V4 lo{0.0f};
    V4 scale{0.0f};  // bins per unit of doubled centroid; 0 on an axis with no extent

    // The bin and the plane the partition uses take the same float operations on the
    // same centroid, so every cylinder goes to the side its bin was counted on.
    int bin_of(int axis, float centroid2) const { return slot((centroid2 - lo[axis]) * scale[axis]); }
    int slot(float at) const { return at > 0 ? (at < float(used) ? int(at) : used - 1) : 0; }
};

// Centroids spread less than this along an axis are not binned along it: it parts
// nothing that matters, and the bins a unit would overflow the float.
constexpr float kLeastSpread = 1e-30f;

struct Split {
    int axis = -1;  // -1: no plane
    int bin = 0;    // the left side takes bins [0, bin]
    float cost = INFINITY;
};

// Slots [start, start + length) of the node array that no node took.
struct Gap {
    std::uint32_t start = 0;
    std::uint32_t length = 0;
};

// Nodes are numbered depth first, each pair of children when its parent is split,
// without a counter the threads would share: each thread's subtree numbers its nodes
// from a counter of its own (`next`), in a range set aside for it when it was handed
// over, 2n - 2 slots for the descendants of a node over n cylinders (a binary tree has
// at most 2n - 1 nodes). What a range does not use lies at its end, untouched, and is
// noted as a gap, which compact() closes.
class Builder {
public:
    Builder(kernel::Cylinder *cylinders, kernel::SegmentShape *shapes, kernel::BvhNode *nodes, unsigned threads,
            float box_cost)
        : cylinders_(cylinders), shapes_(shapes), nodes_(nodes), box_cost_(box_cost), spare_threads_(int(threads) - 1) {}

    // Builds the subtree of `range` at `slot`, numbering its descendants from `next`;
    // returns how many nodes it has.
    std::uint32_t build(std::uint32_t slot, std::uint32_t &next, const Range &range, unsigned depth);

    Range bounded(std::size_t begin, std::size_t end) const;

    // The gaps the handed-over ranges left, in no order.
    std::vector<Gap> gaps;

private:
    bool split(const Range &range, unsigned depth, Range &left, Range &right);
    void bin(const Range &range, Binning &binning) const;
    void partition(const Range &range, const Binning &binning, const Split &plane, Range &left, Range &right);
    void split_at_median(const Range &range, Range &left, Range &right);
    void swap(std::size_t i, std::size_t j) {
        std::swap(cylinders_[i], cylinders_[j]);
        if (shapes_ != nullptr) std::swap(shapes_[i], shapes_[j]);
    }

    kernel::Cylinder *cylinders_;
    kernel::SegmentShape *shapes_;  // one a cylinder, kept in step; null where the scene has none
    kernel::BvhNode *nodes_;
    const float box_cost_;
    std::atomic<int> spare_threads_;
    std::mutex gaps_mutex_;
};

Range Builder::bounded(std::size_t begin, std::size_t end) const {
    Range r{begin, end, {}, {}};
    for (std::size_t i = begin; i < end; ++i) {
        const Rough c(cylinders_[i]);
        r.bounds.grow(c.box());
        r.centroids.grow(c.centroid2());
    }
    return r;
}

void Builder::bin(const Range &range, Binning &binning) const {
    const V4 extent = range.centroids.hi - range.centroids.lo;
    binning.used = int(std::min<std::size_t>(kBins, range.size()));
    binning.lo = range.centroids.lo;
    for (int axis = 0; axis < 3; ++axis) {
        binning.scale[axis] = extent[axis] > kLeastSpread ? float(binning.used) / extent[axis] : 0;
        for (int b = 0; b < binning.used; ++b) binning.bins[axis][b] = Bin{};
    }
    for (std::size_t i = range.begin; i < range.end; ++i) {
        const Rough c(cylinders_[i]);
        const Box4 box = c.box();
        const V4 at = (c.centroid2() - binning.lo) * binning.scale;
        for (int axis = 0; axis < 3; ++axis) {
            Bin &b = binning.bins[axis][binning.slot(at[axis])];
            b.bounds.grow(box);
            ++b.count;
        }
    }
}

// The cheapest plane of the binning, by the surface-area heuristic.
Split best_split(const Binning &binning, float parent_area, float box_cost) {
    Split best;
    for (int axis = 0; axis < 3; ++axis) {
        if (binning.scale[axis] == 0) continue;
        const Bin *bins = binning.bins[axis];
        const int used = binning.used;
        float right_area[kBins];
        std::size_t right_count[kBins];
        Box4 right;
        std::size_t count = 0;
        for (int b = used - 1; b > 0; --b) {
            right.grow(bins[b].bounds);
            count += bins[b].count;
            right_area[b] = count ? right.half_area() : 0;
            right_count[b] = count;
        }
        Box4 left;
        count = 0;
        for (int b = 0; b < used - 1; ++b) {
            left.grow(bins[b].bounds);
            count += bins[b].count;
            if (count == 0 || right_count[b + 1] == 0) continue;
            float cost = box_cost + (left.half_area() * float(count) + right_area[b + 1] * float(right_count[b + 1])) /
                                        std::max(parent_area, 1e-30f);
            if (cost < best.cost) best = {axis, b, cost};
        }
    }
    return best;
}

// The two sides of the plane, with their boxes from the bins and their centroids'
// bounds gathered on the way. Which side a cylinder goes to is a coin toss to the
// branch predictor, so the loop has no branch on it: each cylinder swaps with the
// first of the right side's, and then the left side or the right one grows by it
// (Lomuto), its centroid bounds chosen by index.
void Builder::partition(const Range &range, const Binning &binning, const Split &plane, Range &left, Range &right) {
    Box4 centroids[2];  // the right side's, the left side's
    std::size_t boundary = range.begin;
    for (std::size_t i = range.begin; i < range.end; ++i) {
        const V4 c = Rough(cylinders_[i]).centroid2();
        const int goes_left = binning.bin_of(plane.axis, c[plane.axis]) <= plane.bin ? 1 : 0;
        swap(i, boundary);
        boundary += std::size_t(goes_left);
        centroids[goes_left].grow(c);
    }
    left = {range.begin, boundary, {}, centroids[1]};
    right = {boundary, range.end, {}, centroids[0]};
    for (int b = 0; b < binning.used; ++b) (b <= plane.bin ? left : right).bounds.grow(binning.bins[plane.axis][b].bounds);
}

// Splits the range in two, or returns false for a leaf: by the best SAH plane, or,
// when no plane separates the centroids or the depth limit is near, at the median
// along the widest axis (which halves the count, so the depth limit always holds).
bool Builder::split(const Range &range, unsigned depth, Range &left, Range &right) {
    std::size_t n = range.size();
    if (n <= 1) return false;
    bool near_limit = depth + levels_needed(n) + 1 >= kernel::BVH_MAX_DEPTH;
    Split plane;
    Binning binning;
    if (!near_limit) {
        bin(range, binning);
        plane = best_split(binning, range.bounds.half_area(), box_cost_);
    }
    if (n <= kMaxLeafSize && (plane.axis < 0 || plane.cost >= float(n))) return false;  // a leaf is best
    if (plane.axis >= 0) {
        partition(range, binning, plane, left, right);
        return true;
    }
    split_at_median(range, left, right);
    return true;
}

// The first half of the range by centroid along the widest axis, and the second. The
// median comes from a copy of the centroids; the cylinders are then parted three ways
// about it (Dijkstra's flag), so those equal to it straddle the middle.
void Builder::split_at_median(const Range &range, Range &left, Range &right) {
    const V4 extent = range.centroids.hi - range.centroids.lo;
    const int axis = extent[0] >= extent[1] && extent[0] >= extent[2] ? 0 : (extent[1] >= extent[2] ? 1 : 2);
    auto key = [&](std::size_t i) {
        const V4 centroid2 = Rough(cylinders_[i]).centroid2();
        return float(centroid2[axis]);
    };
    std::vector<float> keys(range.size());
    for (std::size_t i = 0; i < keys.size(); ++i) keys[i] = key(range.begin + i);
    const auto middle = keys.begin() + std::ptrdiff_t(keys.size() / 2);
    std::nth_element(keys.begin(), middle, keys.end());
    const float median = *middle;
    std::size_t less = range.begin, i = range.begin, greater = range.end;
    while (i < greater) {
        const float k = key(i);
        if (k < median) {
            swap(less++, i++);
        } else if (k > median) {
            swap(i, --greater);
        } else {
            ++i;
        }
    }
    const std::size_t mid = range.begin + range.size() / 2;
    left = bounded(range.begin, mid);
    right = bounded(mid, range.end);
}

std::uint32_t Builder::build(std::uint32_t slot, std::uint32_t &next, const Range &range, unsigned depth) {
    kernel::BvhNode &node = nodes_[slot];
    node.lo = range.bounds.low();
    node.hi = range.bounds.high();
    Range left, right;
    if (!split(range, depth, left, right)) {
        node.first = std::uint32_t(range.begin);
        node.count = std::uint32_t(range.size());
        return 1;
    }
    const std::uint32_t children = next;
    next += 2;
    node.first = children;
    node.count = 0;
    bool big = range.size() >= kParallelSize;
    if (!big || spare_threads_.fetch_sub(1) <= 0) {
        if (big) ++spare_threads_;
        return 1 + build(children, next, left, depth + 1) + build(children + 1, next, right, depth + 1);
    }
    std::uint32_t left_next = next;  // the left subtree's range, handed to another thread
    const std::uint32_t range_end = next + 2 * std::uint32_t(left.size()) - 2;
    next = range_end;
    auto left_half = std::async(std::launch::async, [&] { return build(children, left_next, left, depth + 1); });
    std::uint32_t count = 1 + build(children + 1, next, right, depth + 1);
    count += left_half.get();
    ++spare_threads_;
    if (left_next < range_end) {
        std::lock_guard lock(gaps_mutex_);
        gaps.push_back({left_next, range_end - left_next});
    }
    return count;
}

// body(i) for i in [0, n), in `threads` contiguous runs.
template <class Body>
void parallel_for(std::size_t n, unsigned threads, Body body) {
    auto run = [&](std::size_t t) {
        for (std::size_t i = n * t / threads; i < n * (t + 1) / threads; ++i) body(i);
    };
    std::vector<std::jthread> pool;
    for (unsigned t = 1; t < threads && n >= 4096; ++t) pool.emplace_back(run, t);
    if (pool.empty()) {
        for (std::size_t i = 0; i < n; ++i) body(i);
        return;
    }
    run(0);
}

// The gaps closed, in place: each node moves down by the gaps before it, and so does
// each inner node's first child. Children come after their parents, and a pair of
// children never has a gap between them, so every node moves to where a node already
// moved from, and pairs keep to even slots (every gap is an even count of them).
constexpr std::uint32_t kForgetStep = 1u << 16;

std::uint32_t compact(NodeArray &nodes, std::uint32_t end, std::vector<Gap> gaps) {
    std::sort(gaps.begin(), gaps.end(), [](const Gap &a, const Gap &b) { return a.start < b.start; });
    std::vector<std::uint32_t> before(gaps.size() + 1, 0);  // before[k]: the slots of gaps[0, k)
    for (std::size_t k = 0; k < gaps.size(); ++k) before[k + 1] = before[k] + gaps[k].length;
    auto shift = [&](std::uint32_t slot) {
        auto k = std::upper_bound(gaps.begin(), gaps.end(), slot, [](std::uint32_t s, const Gap &g) { return s < g.start; });
        return before[std::size_t(k - gaps.begin())];
    };
    std::uint32_t removed = 0;
    std::size_t next_gap = 0;
    for (std::uint32_t slot = 0; slot < end;) {
        if (next_gap < gaps.size() && slot == gaps[next_gap].start) {
            slot += gaps[next_gap].length;
            removed += gaps[next_gap++].length;
            continue;
        }
        kernel::BvhNode node = nodes[slot];
        if (node.count == 0) node.first -= shift(node.first);
        nodes[slot++ - removed] = node;
        // Between the nodes moved and those still to move lies what was moved from:
        // given back as it goes, so the array never holds its nodes twice.
        if (removed != 0 && slot % kForgetStep == 0) forget_pages(&nodes[slot - removed], removed * sizeof node);
    }
    return end - removed;
}

// Every node's exact box: a leaf's the union of its cylinders' (cylinder_bounds), an
// inner node's the union of its children's, made from the last node to the first.
// Leaves first, on every thread.
void refit(NodeArray &nodes, const LargeVector<kernel::Cylinder> &cylinders, double reach, unsigned threads) {
    parallel_for(nodes.size(), threads, [&](std::size_t i) {
        kernel::BvhNode &node = nodes[i];
        if (node.count == 0) return;
        Box box = cylinder_bounds(cylinders[node.first], reach);
        for (std::uint32_t k = 1; k < node.count; ++k) {
            const Box b = cylinder_bounds(cylinders[node.first + k], reach);
            box.lo = glm::min(box.lo, b.lo);
            box.hi = glm::max(box.hi, b.hi);
        }
        node.lo = box.lo;
        node.hi = box.hi;
    });
    for (std::size_t i = nodes.size(); i-- > 0;) {
        kernel::BvhNode &node = nodes[i];
        if (node.count != 0 || (i == 1 && nodes[0].count == 0)) continue;  // a leaf, or the padding
        const kernel::BvhNode &a = nodes[node.first], &b = nodes[node.first + 1];
        node.lo = glm::min(a.lo, b.lo);
        node.hi = glm::max(a.hi, b.hi);
    }
}

// The depth of the deepest leaf and the count of leaves, from the root down (counting
// while building would make the threads contend for the counters).
void count_levels(Bvh &bvh) {
    struct Pending {
        std::uint32_t node;
        unsigned depth;
    };
    std::vector<Pending> stack{{0, 0}};
    while (!stack.empty()) {
        const Pending p = stack.back();
        stack.pop_back();
        const kernel::BvhNode &node = bvh.nodes[p.node];
        if (node.count > 0) {
            ++bvh.leaves;
            bvh.depth = std::max(bvh.depth, p.depth);
            continue;
        }
        stack.push_back({node.first + 1, p.depth + 1});
        stack.push_back({node.first, p.depth + 1});
    }
}

}  // namespace

// Rounding of the float cylinder and box tests stays within a few ulps of the
// coordinates they subtract, the ray's origin among them: the eye, or a hit point
// anywhere in the scene; near-tangent rays, where the roots of eq. 5 lose half their
// digits, within about sqrt(eps) of the radius. The padding is ample for both: 2^-18
// of the largest coordinate of the box or of `reach`, r / 512, and 1e-9 absolute for
// rays that run along a face (bvh.h).
Box cylinder_bounds(const kernel::Cylinder &c, double reach) {
    glm::dvec3 base(c.base);
    glm::dvec3 axis(c.axis);
    glm::dvec3 top = base + axis * double(c.height);
    double r = c.radius;
    glm::dvec3 spread(r * std::sqrt(std::max(0.0, 1 - axis.x * axis.x)),
                      r * std::sqrt(std::max(0.0, 1 - axis.y * axis.y)),
                      r * std::sqrt(std::max(0.0, 1 - axis.z * axis.z)));
    glm::dvec3 lo = glm::min(base, top) - spread;
    glm::dvec3 hi = glm::max(base, top) + spread;
    glm::dvec3 magnitude = glm::max(glm::abs(lo), glm::abs(hi));
    double pad = std::ldexp(std::max({magnitude.x, magnitude.y, magnitude.z, reach}), -18) + r / 512 + 1e-9;
    Box box;
    for (int k = 0; k < 3; ++k) {
        box.lo[k] = round_down(lo[k] - pad);
        box.hi[k] = round_up(hi[k] + pad);
    }
    return box;
}

Bvh build_bvh(LargeVector<kernel::Cylinder> &cylinders, LargeVector<kernel::SegmentShape> *shapes, unsigned threads,
              double reach, TreeFor walk) {
    Bvh bvh;
    if (cylinders.empty()) return bvh;
    if (shapes != nullptr && shapes->size() != cylinders.size()) throw std::logic_error("shapes do not match cylinders");
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    // At most 2n - 1 nodes and the padding; left uninitialised, so pages never used are
    // never touched.
    bvh.nodes.resize(2 * cylinders.size());
    Builder builder(cylinders.data(), shapes != nullptr ? shapes->data() : nullptr, bvh.nodes.data(), threads,
                    box_cost(walk));
    std::uint32_t next = kFirstPair;
    builder.build(0, next, builder.bounded(0, cylinders.size()), 0);
    if (bvh.nodes[0].count != 0) {
        next = 1;  // the root is the only leaf
    } else {
        bvh.nodes[1] = kernel::BvhNode{};
    }
    bvh.nodes.resize(compact(bvh.nodes, next, builder.gaps));
    forget_tail(bvh.nodes);
    refit(bvh.nodes, cylinders, reach, threads);
    count_levels(bvh);
    // split() falls back to the median before the limit: the walks' stacks rely on it.
    if (bvh.depth > kernel::BVH_MAX_DEPTH) throw std::logic_error("the BVH is deeper than BVH_MAX_DEPTH");
    return bvh;
}

}  // namespace cylcast
