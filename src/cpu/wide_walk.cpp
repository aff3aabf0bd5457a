// The CPU's walk of the wide layout (kernel/wide_walk.h says what it is), compiled by
// Highway once for each SIMD target it knows (foreach_target.h includes this file
// again for each) and chosen by what the processor has on the first call. An 8-lane
// box test is one instruction a plane with AVX2 or AVX-512, two halves with SSE4 or
// NEON. The box test is box_entry's (kernel/bvh.h) rearranged for fewer operations
// (RayLanes says how), fused where the target has FMA: at a box's very edge two
// targets may meet different children, never a different cylinder, since each meets
// every child a hit lies in. The step at a cylinder is the shared one, inlined here
// (hits.h: test_cylinder), so the hits are the binary walk's to the bit.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "cpu/wide_walk.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include "kernel/kernel.h"

HWY_BEFORE_NAMESPACE();
namespace cylcast::kernel::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Eight lanes where the target has them, else four, twice.
using Lanes8 = hn::CappedTag<real, WIDE_CHILDREN>;

// The ray of RaySlabs, each component in every lane, made ready for a node's test, as
// Embree's walk makes it: a plane p is met at t = p / d - o / d, one multiply-subtract,
// and along each axis the plane the ray meets first, lo or hi by the sign of d, is
// read as the near one, with no min and max. Rounded so, a plane's t is box_entry's
// to within a few ulps of the coordinates, p's and o's, far inside the boxes' padding
// (bvh_builder.cpp: cylinder_bounds), which keeps every hit inside each box around it:
// 2^-18 of the largest coordinate. 3-5% off the trace of 10^6 cylinders.
struct RayLanes {
    hn::Vec<Lanes8> origin_over_d[3];
    hn::Vec<Lanes8> inverse[3];
    int near_row[3];  // into WideNode's planes: lo[axis] or hi[axis]
    int far_row[3];
};

HWY_INLINE RayLanes ray_lanes(const Ray &ray) {
    const Lanes8 d;
    const RaySlabs slabs = ray_slabs(ray);
    RayLanes out;
    for (int axis = 0; axis < 3; ++axis) {
        out.origin_over_d[axis] = hn::Set(d, slabs.origin[axis] * slabs.inverse[axis]);
        out.inverse[axis] = hn::Set(d, slabs.inverse[axis]);
        const bool ahead = slabs.inverse[axis] >= real(0);
        out.near_row[axis] = (ahead ? 0 : 3) + axis;
        out.far_row[axis] = (ahead ? 3 : 0) + axis;
    }
    return out;
}

// Bit l for each lane of `m` that is set (at most 16 lanes).
template <class D>
HWY_INLINE uint lane_bits(D d, hn::Mask<D> m) {
    uint8_t bits[8] = {};
    hn::StoreMaskBits(d, m, bits);
    return uint(bits[0]) | uint(bits[1]) << 8;
}

// Bit k for each child the ray meets at some 0 <= t <= tmax; entry[k] its entry.
HWY_INLINE uint meet_children(const WideNode &node, const RayLanes &r, real tmax, real entry[WIDE_CHILDREN]) {
    const Lanes8 d;
    constexpr int kLanes = int(hn::MaxLanes(d));
    static_assert(WIDE_CHILDREN % kLanes == 0, "whole vectors a node");
    const real *planes = &node.lo[0][0];  // lo's rows, then hi's
    uint bits = 0u;
    for (int first = 0; first < WIDE_CHILDREN; first += kLanes) {
        hn::Vec<Lanes8> near_t[3], far_t[3];
        for (int axis = 0; axis < 3; ++axis) {
            const real *near_plane = planes + r.near_row[axis] * WIDE_CHILDREN + first;
            const real *far_plane = planes + r.far_row[axis] * WIDE_CHILDREN + first;
            near_t[axis] = hn::MulSub(hn::Load(d, near_plane), r.inverse[axis], r.origin_over_d[axis]);
            far_t[axis] = hn::MulSub(hn::Load(d, far_plane), r.inverse[axis], r.origin_over_d[axis]);
        }
        auto enter = hn::Max(hn::Max(near_t[0], near_t[1]), hn::Max(near_t[2], hn::Zero(d)));
        auto exit = hn::Min(hn::Min(far_t[0], far_t[1]), hn::Min(far_t[2], hn::Set(d, tmax)));
        hn::StoreU(enter, d, entry + first);
        bits |= lane_bits(d, enter <= exit) << first;
    }
    return bits & node.used;
}

// The nodes a walk has still to visit, with the ray's entry into each. Each level of
// the wide tree (at most as deep as the binary one) stacks at most seven, the last one
// eight before it takes one back.
struct Pending {
    uint node;
    real entry;
};
constexpr int kPendingSize = (WIDE_CHILDREN - 1) * int(BVH_MAX_DEPTH) + 1;

[[noreturn]] static void overflowed() {
    throw std::logic_error("the wide BVH walk's stack overflowed");
}

HWY_INLINE Pending pending_child(const WideNode &node, uint k, const real entry[WIDE_CHILDREN]) {
    return Pending{node.child[k], entry[k]};
}

// Nearest first for a camera ray: the met children by entry, the nearest visited next
// and the others stacked, the farthest lowest. One or two met children, the most
// common, take no sort.
HWY_INLINE int stack_met_children(const WideNode &node, uint bits, const real entry[WIDE_CHILDREN], Pending *pending,
                                  int depth, Pending &next) {
    const Pending first = pending_child(node, uint(hwy::Num0BitsBelowLS1Bit_Nonzero32(bits)), entry);
    bits &= bits - 1u;
    if (bits == 0u) {
        next = first;
        return depth;
    }
    const Pending second = pending_child(node, uint(hwy::Num0BitsBelowLS1Bit_Nonzero32(bits)), entry);
    bits &= bits - 1u;
    const int count = 2 + int(hwy::PopCount(bits));
    if (depth + count - 1 > kPendingSize) overflowed();
    if (bits == 0u) {
        const bool second_nearer = second.entry < first.entry;
        pending[depth++] = second_nearer ? first : second;
        next = second_nearer ? second : first;
        return depth;
    }
    Pending met[WIDE_CHILDREN];
    int sorted = 0;
    auto insert = [&](Pending p) {  // met by decreasing entry
        int at = sorted++;
        for (; at > 0 && met[at - 1].entry < p.entry; --at) met[at] = met[at - 1];
        met[at] = p;
    };
    insert(first);
    insert(second);
    for (; bits != 0u; bits &= bits - 1u) insert(pending_child(node, uint(hwy::Num0BitsBelowLS1Bit_Nonzero32(bits)), entry));
    for (int k = 0; k + 1 < count; ++k) pending[depth++] = met[k];
    next = met[count - 1];
    return depth;
}

HWY_INLINE void leaf_range(uint leaf, uint &first, uint &end) {
    first = leaf & NODE_FIRST_MASK;
    end = first + ((leaf >> NODE_COUNT_SHIFT) & 3u) + 1u;
}

// The nearest hit of a camera ray: walk_limit (bvh.h) skips what lies beyond it.
static void walk_nearest(const SceneData &scene, TraversalStack &stack, const Ray &ray, TaskState &task) {
    const RayLanes r = ray_lanes(ray);
    Pending pending[kPendingSize];
    int depth = 0;
    Pending at{scene.wide_root, real(0)};
    for (;;) {
        if (at.entry <= task.hit_t) {
            if (at.node >= NODE_LEAF_BIT) {
                uint first, end;
                leaf_range(at.node, first, end);
                for (uint i = first; i < end; ++i) test_cylinder(scene, stack, ray, scene.cylinders[i], i, task);
            } else {
                const WideNode &node = scene.wide[at.node];
                HWY_ALIGN real entry[WIDE_CHILDREN];
                const uint bits = meet_children(node, r, task.hit_t, entry);
                if (bits != 0u) {
                    depth = stack_met_children(node, bits, entry, pending, depth, at);
                    continue;
                }
            }
        }
        if (depth == 0) return;
        at = pending[--depth];
    }
}

// Whether anything blocks a shadow or occlusion ray before its reach: any order will
// do, and the first blocker ends it.
static bool walk_blocked(const SceneData &scene, TraversalStack &stack, const Ray &ray, TaskState &task) {
    const RayLanes r = ray_lanes(ray);
    uint pending[kPendingSize];
    int depth = 0;
    uint at = scene.wide_root;
    for (;;) {
        if (at >= NODE_LEAF_BIT) {
            uint first, end;
            leaf_range(at, first, end);
            for (uint i = first; i < end; ++i) {
                test_cylinder(scene, stack, ray, scene.cylinders[i], i, task);
                if (task.cosine == real(0)) return true;
            }
        } else {
            const WideNode &node = scene.wide[at];
            HWY_ALIGN real entry[WIDE_CHILDREN];
            const uint bits = meet_children(node, r, task.reach, entry);
            if (depth + WIDE_CHILDREN > kPendingSize) overflowed();
            // The met leaves stacked last, so tested first: a blocker among them ends
            // the walk before any subtree beside them is opened.
            for (uint inner = bits & ~node.leaves; inner != 0u; inner &= inner - 1u)
                pending[depth++] = node.child[hwy::Num0BitsBelowLS1Bit_Nonzero32(inner)];
            for (uint leaves = bits & node.leaves; leaves != 0u; leaves &= leaves - 1u)
                pending[depth++] = node.child[hwy::Num0BitsBelowLS1Bit_Nonzero32(leaves)];
        }
        if (depth == 0) return false;
        at = pending[--depth];
    }
}

// Camera rays walked together, a lane each, as Embree's packets are: a node's fetch
// serves every ray still walking, and each child's box is tested against all lanes in
// one instruction a plane. A lane that misses a box is masked off below it, not split
// from the others. Each lane meets and skips boxes by its own entries and nearest hit
// so far, with the single walk's arithmetic (min and max in place of the sign, which
// lanes need not share), so each ray tests every cylinder whose boxes hold a hit
// nearer than its nearest, and finds the same least (t, index).

// Sixteen lanes with AVX-512 (6% faster than eight at 10^6 random), eight with AVX2.
constexpr int kPacketMost = 16;
using PacketLanes = hn::CappedTag<real, kPacketMost>;

struct PacketPending {
    uint node;
    uint lanes;  // bit l: lane l met the node's box
    HWY_ALIGN real entry[kPacketMost];
};

struct PacketRays {
    hn::Vec<PacketLanes> origin_over_d[3];
    hn::Vec<PacketLanes> inverse[3];
};

// Lanes beyond `count` walk a copy of the first ray and meet nothing.
HWY_INLINE PacketRays packet_rays(const Ray *rays, int count) {
    const PacketLanes d;
    HWY_ALIGN real origin_over_d[3][kPacketMost], inverse[3][kPacketMost];
    for (int lane = 0; lane < int(hn::MaxLanes(d)); ++lane) {
        const RaySlabs slabs = ray_slabs(rays[lane < count ? lane : 0]);
        for (int axis = 0; axis < 3; ++axis) {
            inverse[axis][lane] = slabs.inverse[axis];
            origin_over_d[axis][lane] = slabs.origin[axis] * slabs.inverse[axis];
        }
    }
    PacketRays out;
    for (int axis = 0; axis < 3; ++axis) {
        out.origin_over_d[axis] = hn::Load(d, origin_over_d[axis]);
        out.inverse[axis] = hn::Load(d, inverse[axis]);
    }
    return out;
}

// Child k's box against every lane: the lanes of `walking` that meet it before their
// nearest hit so far, their entries in entry.
HWY_INLINE uint packet_meets(const WideNode &node, int k, const PacketRays &r, hn::Vec<PacketLanes> hit_t, uint walking,
                             real *entry) {
    const PacketLanes d;
    hn::Vec<PacketLanes> enter = hn::Zero(d), exit = hit_t;
    for (int axis = 0; axis < 3; ++axis) {
        const auto a = hn::MulSub(hn::Set(d, node.lo[axis][k]), r.inverse[axis], r.origin_over_d[axis]);
        const auto b = hn::MulSub(hn::Set(d, node.hi[axis][k]), r.inverse[axis], r.origin_over_d[axis]);
        enter = hn::Max(enter, hn::Min(a, b));
        exit = hn::Min(exit, hn::Max(a, b));
    }
    hn::Store(enter, d, entry);
    return lane_bits(d, enter <= exit) & walking;
}

// The packet's rays and their nearest hits so far, a lane each.
struct Packet {
    const Ray *rays;
    TaskState *const *tasks;
    PacketRays r;
    HWY_ALIGN real hit[kPacketMost];  // tasks[lane]->hit_t, 0 past the packet's lanes
    hn::Vec<PacketLanes> hit_t;
};

// A leaf's cylinders tested by each lane that reaches it.
HWY_INLINE void packet_leaf(const SceneData &scene, TraversalStack &stack, Packet &p, uint leaf, uint walking) {
    uint first, end;
    leaf_range(leaf, first, end);
    for (uint lanes = walking; lanes != 0u; lanes &= lanes - 1u) {
        const uint lane = uint(hwy::Num0BitsBelowLS1Bit_Nonzero32(lanes));
        for (uint i = first; i < end; ++i) test_cylinder(scene, stack, p.rays[lane], scene.cylinders[i], i, *p.tasks[lane]);
        p.hit[lane] = p.tasks[lane]->hit_t;
    }
    p.hit_t = hn::Load(PacketLanes(), p.hit);
}

// Stacks the children of an inner node that some walking lane meets, the farthest
// lowest by the entry of the lowest lane that meets each; returns the new depth.
HWY_INLINE int stack_packet_children(const WideNode &node, const Packet &p, uint walking, PacketPending *pending,
                                     int depth) {
    if (depth + WIDE_CHILDREN > kPendingSize) overflowed();
    const int base = depth;
    real nearest[WIDE_CHILDREN];
    for (uint used = node.used; used != 0u; used &= used - 1u) {
        const int k = hwy::Num0BitsBelowLS1Bit_Nonzero32(used);
        PacketPending &child = pending[depth];
        child.lanes = packet_meets(node, k, p.r, p.hit_t, walking, child.entry);
        if (child.lanes == 0u) continue;
        child.node = node.child[k];
        nearest[depth - base] = child.entry[hwy::Num0BitsBelowLS1Bit_Nonzero32(child.lanes)];
        for (int at = depth; at > base && nearest[at - 1 - base] < nearest[at - base]; --at) {
            std::swap(pending[at], pending[at - 1]);
            std::swap(nearest[at - base], nearest[at - 1 - base]);
        }
        ++depth;
    }
    return depth;
}

static void walk_packet(const SceneData &scene, TraversalStack &stack, const Ray *rays, TaskState *const *tasks,
                        int count) {
    const PacketLanes d;
    Packet p{rays, tasks, packet_rays(rays, count), {}, hn::Zero(d)};
    for (int lane = 0; lane < count; ++lane) p.hit[lane] = tasks[lane]->hit_t;
    p.hit_t = hn::Load(d, p.hit);
    PacketPending pending[kPendingSize];
    int depth = 0;
    PacketPending at{scene.wide_root, (1u << count) - 1u, {}};
    for (;;) {
        const uint walking = lane_bits(d, hn::Load(d, at.entry) <= p.hit_t) & at.lanes;
        if (walking != 0u && at.node >= NODE_LEAF_BIT) {
            packet_leaf(scene, stack, p, at.node, walking);
        } else if (walking != 0u) {
            depth = stack_packet_children(scene.wide[at.node], p, walking, pending, depth);
        }
        if (depth == 0) return;
        at = pending[--depth];
    }
}

void WalkWidePacket(const SceneData &scene, TraversalStack &stack, const Ray *rays, TaskState *const *tasks, int count) {
    const int lanes = int(hn::MaxLanes(PacketLanes()));
    for (int first = 0; first < count; first += lanes) {
        walk_packet(scene, stack, rays + first, tasks + first, std::min(lanes, count - first));
    }
}

void WalkWide(const SceneData &scene, TraversalStack &stack, const Ray &ray, TaskState &task) {
    if (task.phase == PHASE_NEAREST) {
        walk_nearest(scene, stack, ray, task);
    } else if (walk_blocked(scene, stack, ray, task)) {
        task.cosine = real(0);
    }
}

}  // namespace cylcast::kernel::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace cylcast::kernel {

HWY_EXPORT(WalkWide);
HWY_EXPORT(WalkWidePacket);

void walk_wide(const SceneData &scene, TraversalStack &stack, const Ray &ray, TaskState &task) {
    HWY_DYNAMIC_DISPATCH(WalkWide)(scene, stack, ray, task);
}

void walk_wide_packet(const SceneData &scene, TraversalStack &stack, const Ray *rays, TaskState *const *tasks, int count) {
    HWY_DYNAMIC_DISPATCH(WalkWidePacket)(scene, stack, rays, tasks, count);
}

}  // namespace cylcast::kernel
#endif
