#include "accel/bvh_builder.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <functional>
#include <future>
#include <memory>
#include <thread>

namespace cylcast {
namespace {

// Binned SAH: 12 bins per axis are within a few percent of a full sweep in the
// literature, at a fraction of its cost. A box test costs about a third of a
// cylinder test.
constexpr int kBins = 12;
constexpr float kBoxCost = 2.0f;
// Subtrees this large are built on a thread of their own.
constexpr std::size_t kParallelSize = 32768;

struct Ref {
    Box box;
    std::uint32_t index;
    glm::vec3 centroid() const { return (box.lo + box.hi) * 0.5f; }
};

// Cylinders [begin, end) of the references, with the union of their boxes and the
// bounds of their centroids.
struct Range {
    std::size_t begin = 0;
    std::size_t end = 0;
    Box bounds;
    Box centroids;
    std::size_t size() const { return end - begin; }
};

float round_down(double x) {
    float f = float(x);
    return double(f) > x ? std::nextafter(f, -INFINITY) : f;
}

float round_up(double x) {
    float f = float(x);
    return double(f) < x ? std::nextafter(f, INFINITY) : f;
}

[[gnu::always_inline]] inline void grow(Box &box, const Box &other) {
    box.lo = glm::min(box.lo, other.lo);
    box.hi = glm::max(box.hi, other.hi);
}

[[gnu::always_inline]] inline void grow(Box &box, const glm::vec3 &point) {
    box.lo = glm::min(box.lo, point);
    box.hi = glm::max(box.hi, point);
}

Box empty_box() {
    return {glm::vec3(INFINITY), glm::vec3(-INFINITY)};
}

float half_area(const Box &b) {
    glm::vec3 e = glm::max(b.hi - b.lo, glm::vec3(0));
    return e.x * e.y + e.y * e.z + e.z * e.x;
}

// Levels of halving that bring n cylinders down to leaves.
unsigned levels_needed(std::size_t n) {
    std::size_t leaves = (n + kMaxLeafSize - 1) / kMaxLeafSize;
    return leaves <= 1 ? 0 : unsigned(std::bit_width(leaves - 1));
}

struct Bin {
    Box bounds;
    Box centroids;
    std::size_t count;
};

// The cylinders of a range dropped into slabs along each axis, in one pass: kBins,
// or one a cylinder for small ranges, where setting up and sweeping twelve would cost
// more than the binning itself.
struct Binning {
    Bin bins[3][kBins];
    int used = kBins;
    glm::vec3 lo{0};
    glm::vec3 scale{0};  // bins per unit of centroid; 0 on an axis with no extent

    int bin_of(int axis, float centroid) const {
        return std::clamp(int((centroid - lo[axis]) * scale[axis]), 0, used - 1);
    }
};

struct Split {
    int axis = -1;  // -1: no plane
    int bin = 0;    // the left side takes bins [0, bin]
    float cost = INFINITY;
};

class Builder {
public:
    Builder(LargeVector<Ref> &refs, kernel::BvhNode *nodes, unsigned threads)
        : refs_(refs), nodes_(nodes), spare_threads_(int(threads) - 1) {}

    void build(std::uint32_t node, const Range &range, unsigned depth);
    std::uint32_t node_count() const { return next_node_.load(); }

private:
    bool split(const Range &range, unsigned depth, Range &left, Range &right);
    void bin(const Range &range, Binning &binning) const;

    LargeVector<Ref> &refs_;
    kernel::BvhNode *nodes_;
    std::atomic<std::uint32_t> next_node_{1};
    std::atomic<int> spare_threads_;
};

Range bounded(const LargeVector<Ref> &refs, std::size_t begin, std::size_t end) {
    Range r{begin, end, empty_box(), empty_box()};
    for (std::size_t i = begin; i < end; ++i) {
        grow(r.bounds, refs[i].box);
        grow(r.centroids, refs[i].centroid());
    }
    return r;
}

void Builder::bin(const Range &range, Binning &binning) const {
    glm::vec3 extent = range.centroids.hi - range.centroids.lo;
    binning.used = int(std::min<std::size_t>(kBins, range.size()));
    binning.lo = range.centroids.lo;
    for (int axis = 0; axis < 3; ++axis) {
        binning.scale[axis] = extent[axis] > 0 ? float(binning.used) / extent[axis] : 0;
        for (int b = 0; b < binning.used; ++b) binning.bins[axis][b] = {empty_box(), empty_box(), 0};
    }
    for (std::size_t i = range.begin; i < range.end; ++i) {
        const Ref &ref = refs_[i];
        glm::vec3 c = ref.centroid();
        for (int axis = 0; axis < 3; ++axis) {
            Bin &b = binning.bins[axis][binning.bin_of(axis, c[axis])];
            grow(b.bounds, ref.box);
            grow(b.centroids, c);
            ++b.count;
        }
    }
}

// The cheapest plane of the binning, by the surface-area heuristic.
Split best_split(const Binning &binning, float parent_area) {
    Split best;
    for (int axis = 0; axis < 3; ++axis) {
        if (binning.scale[axis] == 0) continue;
        const Bin *bins = binning.bins[axis];
        const int used = binning.used;
        float right_area[kBins];
        std::size_t right_count[kBins];
        Box right = empty_box();
        std::size_t count = 0;
        for (int b = used - 1; b > 0; --b) {
            grow(right, bins[b].bounds);
            count += bins[b].count;
            right_area[b] = count ? half_area(right) : 0;
            right_count[b] = count;
        }
        Box left = empty_box();
        count = 0;
        for (int b = 0; b < used - 1; ++b) {
            grow(left, bins[b].bounds);
            count += bins[b].count;
            if (count == 0 || right_count[b + 1] == 0) continue;
            float cost = kBoxCost + (half_area(left) * float(count) + right_area[b + 1] * float(right_count[b + 1])) /
                                        std::max(parent_area, 1e-30f);
            if (cost < best.cost) best = {axis, b, cost};
        }
    }
    return best;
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
        plane = best_split(binning, half_area(range.bounds));
    }
    if (n <= kMaxLeafSize && (plane.axis < 0 || plane.cost >= float(n))) return false;  // a leaf is best
    if (plane.axis >= 0) {
        auto first = refs_.begin() + std::ptrdiff_t(range.begin);
        auto mid = std::partition(first, refs_.begin() + std::ptrdiff_t(range.end), [&](const Ref &r) {
            return binning.bin_of(plane.axis, r.centroid()[plane.axis]) <= plane.bin;
        });
        left = {range.begin, std::size_t(mid - refs_.begin()), empty_box(), empty_box()};
        right = {left.end, range.end, empty_box(), empty_box()};
        for (int b = 0; b < binning.used; ++b) {
            Range &side = b <= plane.bin ? left : right;
            grow(side.bounds, binning.bins[plane.axis][b].bounds);
            grow(side.centroids, binning.bins[plane.axis][b].centroids);
        }
        return true;
    }
    glm::vec3 extent = range.centroids.hi - range.centroids.lo;
    int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    std::size_t mid = range.begin + n / 2;
    std::nth_element(refs_.begin() + std::ptrdiff_t(range.begin), refs_.begin() + std::ptrdiff_t(mid),
                     refs_.begin() + std::ptrdiff_t(range.end),
                     [axis](const Ref &a, const Ref &b) { return a.centroid()[axis] < b.centroid()[axis]; });
    left = bounded(refs_, range.begin, mid);
    right = bounded(refs_, mid, range.end);
    return true;
}

void Builder::build(std::uint32_t node, const Range &range, unsigned depth) {
    nodes_[node].lo = range.bounds.lo;
    nodes_[node].hi = range.bounds.hi;
    Range left, right;
    if (!split(range, depth, left, right)) {
        nodes_[node].first = std::uint32_t(range.begin);
        nodes_[node].count = std::uint32_t(range.size());
        return;
    }
    std::uint32_t children = next_node_.fetch_add(2);
    nodes_[node].first = children;
    nodes_[node].count = 0;
    bool big = range.size() >= kParallelSize;
    if (!big || spare_threads_.fetch_sub(1) <= 0) {
        if (big) ++spare_threads_;
        build(children, left, depth + 1);
        build(children + 1, right, depth + 1);
        return;
    }
    auto left_half = std::async(std::launch::async, [&] { build(children, left, depth + 1); });
    build(children + 1, right, depth + 1);
    left_half.get();
    ++spare_threads_;
}

// The built nodes copied in depth-first order, sibling pairs kept together: the
// threads of the build took node numbers from one counter, interleaving subtrees, and
// a walk that stays in one subtree should find its nodes near each other in memory,
// and each pair of siblings on one cache line.
// Counts the depth and the leaves on the way (counting while building would make
// the threads contend for the counters).
void lay_out_depth_first(const kernel::BvhNode *built, std::uint32_t count, Bvh &bvh) {
    bvh.nodes.reserve(count + 1);
    bvh.nodes.push_back(built[0]);
    if (built[0].count == 0) bvh.nodes.push_back(kernel::BvhNode{});  // padding (kFirstPair)
    struct Pending {
        std::uint32_t built, placed;
        unsigned depth;
    };
    std::vector<Pending> stack{{0, 0, 0}};
    while (!stack.empty()) {
        Pending p = stack.back();
        stack.pop_back();
        const kernel::BvhNode &node = built[p.built];
        if (node.count > 0) {
            ++bvh.leaves;
            bvh.depth = std::max(bvh.depth, p.depth);
            continue;
        }
        auto children = std::uint32_t(bvh.nodes.size());
        bvh.nodes[p.placed].first = children;
        bvh.nodes.push_back(built[node.first]);
        bvh.nodes.push_back(built[node.first + 1]);
        stack.push_back({node.first + 1, children + 1, p.depth + 1});
        stack.push_back({node.first, children, p.depth + 1});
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

Bvh build_bvh(const LargeVector<kernel::Cylinder> &cylinders, unsigned threads, double reach) {
    Bvh bvh;
    if (cylinders.empty()) return bvh;
    LargeVector<Ref> refs(cylinders.size());
    for (std::size_t i = 0; i < cylinders.size(); ++i) refs[i] = {cylinder_bounds(cylinders[i], reach), std::uint32_t(i)};

    // At most 2n - 1 nodes; left uninitialised, so pages never used are never touched.
    LargeAllocator<kernel::BvhNode> allocator;
    const std::size_t capacity = 2 * cylinders.size();
    std::unique_ptr<kernel::BvhNode[], std::function<void(kernel::BvhNode *)>> nodes(
        allocator.allocate(capacity), [&](kernel::BvhNode *p) { allocator.deallocate(p, capacity); });
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    Builder builder(refs, nodes.get(), threads);
    builder.build(0, bounded(refs, 0, refs.size()), 0);

    lay_out_depth_first(nodes.get(), builder.node_count(), bvh);
    bvh.order.resize(refs.size());
    for (std::size_t i = 0; i < refs.size(); ++i) bvh.order[i] = refs[i].index;
    return bvh;
}

}  // namespace cylcast
