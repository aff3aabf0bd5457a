#include "accel/bvh_builder.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <future>
#include <memory>
#include <thread>

namespace cylcast {
namespace {

// Binned SAH: 12 bins per axis are within a few percent of a full sweep in the
// literature, at a fraction of its cost. A box test costs about a third of a
// cylinder test.
constexpr int kBins = 12;
constexpr float kBoxCost = 0.3f;
// Subtrees this large are built on a thread of their own.
constexpr std::size_t kParallelSize = 32768;

struct Ref {
    Box box;
    std::uint32_t index;
    glm::vec3 centroid() const { return (box.lo + box.hi) * 0.5f; }
};

float round_down(double x) {
    float f = float(x);
    return double(f) > x ? std::nextafter(f, -INFINITY) : f;
}

float round_up(double x) {
    float f = float(x);
    return double(f) < x ? std::nextafter(f, INFINITY) : f;
}

void grow(Box &box, const Box &other) {
    box.lo = glm::min(box.lo, other.lo);
    box.hi = glm::max(box.hi, other.hi);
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

struct Split {
    int axis = -1;  // -1: none better than a leaf
    int bin = 0;    // the left side takes bins [0, bin]
    float cost = INFINITY;
};

struct Bins {
    Box box[kBins];
    std::size_t count[kBins] = {};
};

class Builder {
public:
    Builder(std::vector<Ref> &refs, kernel::BvhNode *nodes, unsigned threads)
        : refs_(refs), nodes_(nodes), spare_threads_(int(threads) - 1) {}

    void build(std::uint32_t node, std::size_t begin, std::size_t end, unsigned depth);
    std::uint32_t node_count() const { return next_node_.load(); }
    unsigned depth() const { return depth_.load(); }
    unsigned leaves() const { return leaves_.load(); }

private:
    void make_leaf(std::uint32_t node, std::size_t begin, std::size_t end, unsigned depth);
    std::size_t partition(std::size_t begin, std::size_t end, const Box &bounds, const Box &centroids, unsigned depth);
    Split best_split(std::size_t begin, std::size_t end, const Box &centroids, const Box &bounds) const;

    std::vector<Ref> &refs_;
    kernel::BvhNode *nodes_;
    std::atomic<std::uint32_t> next_node_{1};
    std::atomic<int> spare_threads_;
    std::atomic<unsigned> depth_{0};
    std::atomic<unsigned> leaves_{0};
};

int bin_of(float c, float lo, float scale) {
    return std::clamp(int((c - lo) * scale), 0, kBins - 1);
}

Split Builder::best_split(std::size_t begin, std::size_t end, const Box &centroids, const Box &bounds) const {
    Split best;
    float parent_area = half_area(bounds);
    for (int axis = 0; axis < 3; ++axis) {
        float lo = centroids.lo[axis];
        float extent = centroids.hi[axis] - lo;
        if (!(extent > 0)) continue;
        float scale = kBins / extent;
        Bins bins;
        std::fill(std::begin(bins.box), std::end(bins.box), empty_box());
        for (std::size_t i = begin; i < end; ++i) {
            int b = bin_of(refs_[i].centroid()[axis], lo, scale);
            grow(bins.box[b], refs_[i].box);
            ++bins.count[b];
        }
        // Right-to-left sweep first, then left to right: the cost of every plane.
        float right_area[kBins];
        std::size_t right_count[kBins];
        Box right = empty_box();
        std::size_t count = 0;
        for (int b = kBins - 1; b > 0; --b) {
            grow(right, bins.box[b]);
            count += bins.count[b];
            right_area[b] = count ? half_area(right) : 0;
            right_count[b] = count;
        }
        Box left = empty_box();
        count = 0;
        for (int b = 0; b < kBins - 1; ++b) {
            grow(left, bins.box[b]);
            count += bins.count[b];
            if (count == 0 || right_count[b + 1] == 0) continue;
            float cost = kBoxCost + (half_area(left) * float(count) + right_area[b + 1] * float(right_count[b + 1])) /
                                        std::max(parent_area, 1e-30f);
            if (cost < best.cost) best = {axis, b, cost};
        }
    }
    return best;
}

// Splits [begin, end) in two and returns the middle: by the best SAH plane, or, when
// no plane separates the centroids or the depth limit is near, at the median along
// the widest axis (which halves the count, so the depth limit always holds).
std::size_t Builder::partition(std::size_t begin, std::size_t end, const Box &bounds, const Box &centroids,
                               unsigned depth) {
    std::size_t n = end - begin;
    bool near_limit = depth + levels_needed(n) + 1 >= kernel::BVH_MAX_DEPTH;
    Split split = near_limit ? Split{} : best_split(begin, end, centroids, bounds);
    float leaf_cost = float(n);
    if (n <= kMaxLeafSize && (split.axis < 0 || split.cost >= leaf_cost)) return begin;  // a leaf is best
    if (split.axis >= 0) {
        float lo = centroids.lo[split.axis];
        float scale = kBins / (centroids.hi[split.axis] - lo);
        auto mid = std::partition(refs_.begin() + begin, refs_.begin() + end, [&](const Ref &r) {
            return bin_of(r.centroid()[split.axis], lo, scale) <= split.bin;
        });
        return std::size_t(mid - refs_.begin());
    }
    glm::vec3 extent = centroids.hi - centroids.lo;
    int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    std::size_t mid = begin + (end - begin) / 2;
    std::nth_element(refs_.begin() + begin, refs_.begin() + mid, refs_.begin() + end,
                     [axis](const Ref &a, const Ref &b) { return a.centroid()[axis] < b.centroid()[axis]; });
    return mid;
}

void Builder::make_leaf(std::uint32_t node, std::size_t begin, std::size_t end, unsigned depth) {
    nodes_[node].first = std::uint32_t(begin);
    nodes_[node].count = std::uint32_t(end - begin);
    ++leaves_;
    unsigned seen = depth_.load();
    while (seen < depth && !depth_.compare_exchange_weak(seen, depth)) {
    }
}

void Builder::build(std::uint32_t node, std::size_t begin, std::size_t end, unsigned depth) {
    Box bounds = empty_box();
    Box centroids = empty_box();
    for (std::size_t i = begin; i < end; ++i) {
        grow(bounds, refs_[i].box);
        glm::vec3 c = refs_[i].centroid();
        grow(centroids, {c, c});
    }
    nodes_[node].lo = bounds.lo;
    nodes_[node].hi = bounds.hi;
    std::size_t n = end - begin;
    std::size_t mid = n <= 1 ? begin : partition(begin, end, bounds, centroids, depth);
    if (mid == begin || mid == end) {
        make_leaf(node, begin, end, depth);
        return;
    }
    std::uint32_t children = next_node_.fetch_add(2);
    nodes_[node].first = children;
    nodes_[node].count = 0;
    bool parallel = n >= kParallelSize && spare_threads_.fetch_sub(1) > 0;
    if (!parallel) {
        if (n >= kParallelSize) ++spare_threads_;
        build(children, begin, mid, depth + 1);
        build(children + 1, mid, end, depth + 1);
        return;
    }
    auto left = std::async(std::launch::async, [&] { build(children, begin, mid, depth + 1); });
    build(children + 1, mid, end, depth + 1);
    left.get();
    ++spare_threads_;
}

}  // namespace

// Rounding of the float cylinder test stays within a few ulps of the coordinates;
// near-tangent rays, where the roots of eq. 5 lose half their digits, within about
// sqrt(eps) of the radius. The padding is ample for both: 2^-18 of the largest
// coordinate, r / 512, and 1e-9 absolute for rays that run along a face (bvh.h).
Box cylinder_bounds(const kernel::Cylinder &c) {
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
    double pad = std::ldexp(std::max({magnitude.x, magnitude.y, magnitude.z}), -18) + r / 512 + 1e-9;
    Box box;
    for (int k = 0; k < 3; ++k) {
        box.lo[k] = round_down(lo[k] - pad);
        box.hi[k] = round_up(hi[k] + pad);
    }
    return box;
}

Bvh build_bvh(const std::vector<kernel::Cylinder> &cylinders, unsigned threads) {
    Bvh bvh;
    if (cylinders.empty()) return bvh;
    std::vector<Ref> refs(cylinders.size());
    for (std::size_t i = 0; i < cylinders.size(); ++i) refs[i] = {cylinder_bounds(cylinders[i]), std::uint32_t(i)};

    // At most 2n - 1 nodes; left uninitialised, so pages never used are never touched.
    std::unique_ptr<kernel::BvhNode[]> nodes(new kernel::BvhNode[2 * cylinders.size()]);
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    Builder builder(refs, nodes.get(), threads);
    builder.build(0, 0, refs.size(), 0);

    bvh.nodes.assign(nodes.get(), nodes.get() + builder.node_count());
    bvh.order.resize(refs.size());
    for (std::size_t i = 0; i < refs.size(); ++i) bvh.order[i] = refs[i].index;
    bvh.depth = builder.depth();
    bvh.leaves = builder.leaves();
    return bvh;
}

}  // namespace cylcast
