#include "accel/bvh_builder.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <experimental/simd>
#include <limits>
#include <stdexcept>
#include <functional>
#include <future>
#include <memory>
#include <thread>

namespace cylcast {
namespace {

// Binned SAH: 12 bins per axis are within a few percent of a full sweep in the
// literature, at a fraction of its cost. A box test costs about a third of a
// cylinder test; counted at 2 here, leaves gather 1-4 cylinders (1.1 M nodes for
// 10^6 random cylinders rather than 2.0 M at 0.3), renders as fast and builds faster.
constexpr int kBins = 12;
constexpr float kBoxCost = 2.0f;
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

// A cylinder during the build: its box, and its index as the fourth lane of hi (exact
// as a float: fewer than 2^24 cylinders). Centroids are kept doubled, lo + hi.
struct alignas(16) Ref {
    float lo[4];
    float hi[4];

    Box4 box() const { return {V4(lo, stdx::vector_aligned), V4(hi, stdx::vector_aligned)}; }
    V4 centroid2() const { return V4(lo, stdx::vector_aligned) + V4(hi, stdx::vector_aligned); }
    std::uint32_t index() const { return std::uint32_t(hi[3]); }
};

// Cylinders [begin, end) of the references, with the union of their boxes and the
// bounds of their doubled centroids.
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

    int bin_of(int axis, float centroid2) const {
        return std::clamp(int((centroid2 - lo[axis]) * scale[axis]), 0, used - 1);
    }
};

struct Split {
    int axis = -1;  // -1: no plane
    int bin = 0;    // the left side takes bins [0, bin]
    float cost = INFINITY;
};

// Nodes are numbered without a counter the threads would share: each thread's subtree
// numbers its nodes from a counter of its own (`next`), in a range set aside for it
// when it was handed over, 2n - 2 slots for the descendants of a node over n cylinders
// (a binary tree has at most 2n - 1 nodes). What a range does not use lies at its end,
// untouched; the depth-first layout (lay_out_depth_first) leaves it behind.
class Builder {
public:
    Builder(LargeVector<Ref> &refs, kernel::BvhNode *nodes, unsigned threads)
        : refs_(refs), nodes_(nodes), spare_threads_(int(threads) - 1) {}

    // Builds the subtree of `range` at `slot`, numbering its descendants from `next`;
    // returns how many nodes it has.
    std::uint32_t build(std::uint32_t slot, std::uint32_t &next, const Range &range, unsigned depth);

private:
    bool split(const Range &range, unsigned depth, Range &left, Range &right);
    void bin(const Range &range, Binning &binning) const;
    void partition(const Range &range, const Binning &binning, const Split &plane, Range &left, Range &right);

    LargeVector<Ref> &refs_;
    kernel::BvhNode *nodes_;
    std::atomic<int> spare_threads_;
};

Range bounded(const LargeVector<Ref> &refs, std::size_t begin, std::size_t end) {
    Range r{begin, end, {}, {}};
    for (std::size_t i = begin; i < end; ++i) {
        r.bounds.grow(refs[i].box());
        r.centroids.grow(refs[i].centroid2());
    }
    return r;
}

void Builder::bin(const Range &range, Binning &binning) const {
    const V4 extent = range.centroids.hi - range.centroids.lo;
    binning.used = int(std::min<std::size_t>(kBins, range.size()));
    binning.lo = range.centroids.lo;
    for (int axis = 0; axis < 3; ++axis) {
        binning.scale[axis] = extent[axis] > 0 ? float(binning.used) / extent[axis] : 0;
        for (int b = 0; b < binning.used; ++b) binning.bins[axis][b] = Bin{};
    }
    for (std::size_t i = range.begin; i < range.end; ++i) {
        const Ref &ref = refs_[i];
        const Box4 box = ref.box();
        const V4 at = (box.lo + box.hi - binning.lo) * binning.scale;
        for (int axis = 0; axis < 3; ++axis) {
            Bin &b = binning.bins[axis][std::clamp(int(at[axis]), 0, binning.used - 1)];
            b.bounds.grow(box);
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
            float cost = kBoxCost + (left.half_area() * float(count) + right_area[b + 1] * float(right_count[b + 1])) /
                                        std::max(parent_area, 1e-30f);
            if (cost < best.cost) best = {axis, b, cost};
        }
    }
    return best;
}

// The two sides of the plane, with their boxes from the bins and their centroids'
// bounds gathered on the way. Which side a cylinder goes to is a coin toss to the
// branch predictor, so the loop has no branch on it: each reference swaps with the
// first of the right side's, and then the left side or the right one grows by it
// (Lomuto), its centroid bounds chosen by index.
void Builder::partition(const Range &range, const Binning &binning, const Split &plane, Range &left, Range &right) {
    Box4 centroids[2];  // the right side's, the left side's
    std::size_t boundary = range.begin;
    for (std::size_t i = range.begin; i < range.end; ++i) {
        const Ref ref = refs_[i];
        const V4 c = ref.centroid2();
        const int goes_left = binning.bin_of(plane.axis, c[plane.axis]) <= plane.bin ? 1 : 0;
        refs_[i] = refs_[boundary];
        refs_[boundary] = ref;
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
        plane = best_split(binning, range.bounds.half_area());
    }
    if (n <= kMaxLeafSize && (plane.axis < 0 || plane.cost >= float(n))) return false;  // a leaf is best
    if (plane.axis >= 0) {
        partition(range, binning, plane, left, right);
        return true;
    }
    const V4 extent = range.centroids.hi - range.centroids.lo;
    int axis = extent[0] >= extent[1] && extent[0] >= extent[2] ? 0 : (extent[1] >= extent[2] ? 1 : 2);
    std::size_t mid = range.begin + n / 2;
    std::nth_element(refs_.begin() + std::ptrdiff_t(range.begin), refs_.begin() + std::ptrdiff_t(mid),
                     refs_.begin() + std::ptrdiff_t(range.end),
                     [axis](const Ref &a, const Ref &b) { return a.lo[axis] + a.hi[axis] < b.lo[axis] + b.hi[axis]; });
    left = bounded(refs_, range.begin, mid);
    right = bounded(refs_, mid, range.end);
    return true;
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
    next += 2 * std::uint32_t(left.size()) - 2;
    auto left_half = std::async(std::launch::async, [&] { return build(children, left_next, left, depth + 1); });
    std::uint32_t count = 1 + build(children + 1, next, right, depth + 1);
    count += left_half.get();
    ++spare_threads_;
    return count;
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
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    LargeVector<Ref> refs(cylinders.size());
    parallel_for(cylinders.size(), threads, [&](std::size_t i) {
        const Box b = cylinder_bounds(cylinders[i], reach);
        refs[i] = {{b.lo.x, b.lo.y, b.lo.z, 0}, {b.hi.x, b.hi.y, b.hi.z, float(i)}};
    });

    // At most 2n - 1 nodes; left uninitialised, so pages never used are never touched.
    LargeAllocator<kernel::BvhNode> allocator;
    const std::size_t capacity = 2 * cylinders.size();
    std::unique_ptr<kernel::BvhNode[], std::function<void(kernel::BvhNode *)>> nodes(
        allocator.allocate(capacity), [&](kernel::BvhNode *p) { allocator.deallocate(p, capacity); });
    Builder builder(refs, nodes.get(), threads);
    std::uint32_t next = 1;
    const std::uint32_t count = builder.build(0, next, bounded(refs, 0, refs.size()), 0);

    // The references go before the nodes are copied: they are the larger array.
    bvh.order.resize(refs.size());
    for (std::size_t i = 0; i < refs.size(); ++i) bvh.order[i] = refs[i].index();
    release(refs);
    lay_out_depth_first(nodes.get(), count, bvh);
    // split() falls back to the median before the limit: the walks' stacks rely on it.
    if (bvh.depth > kernel::BVH_MAX_DEPTH) throw std::logic_error("the BVH is deeper than BVH_MAX_DEPTH");
    return bvh;
}

}  // namespace cylcast
