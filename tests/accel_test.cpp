// The acceleration structure (src/accel): the hierarchy's invariants, and the promise
// that walking it finds exactly what the plain loop over every cylinder finds, on
// every pixel, degenerate scenes included.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <glm/geometric.hpp>
#include <numbers>
#include <random>

#include <hwy/targets.h>

#include "accel/bvh_builder.h"
#include "accel/wide_bvh.h"
#include "cpu/cpu_renderer.h"
#include "test_scenes.h"

namespace {

using namespace cylcast;
namespace k = cylcast::kernel;

bool inside(const Box &box, const glm::dvec3 &p) {
    for (int i = 0; i < 3; ++i) {
        if (p[i] < box.lo[i] || p[i] > box.hi[i]) return false;
    }
    return true;
}

bool contains(const Box &outer, const k::BvhNode &inner) {
    return inside(outer, glm::dvec3(inner.lo)) && inside(outer, glm::dvec3(inner.hi));
}

// Points around both rims, computed in double: every point of the cylinder lies
// within the hull of its rims, so the box must hold them all.
TEST(CylinderBounds, HoldTheRims) {
    DeviceScene scene = prepare_scene(test::random_scene(300, 30, 8, 8, 3));
    for (const k::Cylinder &c : scene.cylinders) {
        Box box = cylinder_bounds(c);
        glm::dvec3 n(c.axis);
        glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        glm::dvec3 e1 = glm::normalize(glm::cross(n, helper));
        glm::dvec3 e2 = glm::cross(n, e1);
        for (int step = 0; step < 64; ++step) {
            double a = step * std::numbers::pi / 32;
            glm::dvec3 rim = double(c.radius) * (std::cos(a) * e1 + std::sin(a) * e2);
            ASSERT_TRUE(inside(box, glm::dvec3(c.base) + rim));
            ASSERT_TRUE(inside(box, glm::dvec3(c.base) + n * double(c.height) + rim));
        }
    }
}

// The wide layout holds the binary tree's leaves, each reached once, under boxes that
// are binary nodes' boxes, within the depth the wide walk's stack holds.
void expect_wide_layout_of(const DeviceScene &scene) {
    const WideBvh &wide = scene.wide;
    std::vector<int> seen(scene.cylinders.size(), 0);
    std::vector<std::pair<std::uint32_t, unsigned>> pending{{wide.root, 0}};
    while (!pending.empty()) {
        auto [ref, depth] = pending.back();
        pending.pop_back();
        if (ref == k::NO_NODE) continue;
        ASSERT_LE(depth, k::BVH_MAX_DEPTH);
        if (ref >= k::NODE_LEAF_BIT) {
            std::uint32_t first = ref & k::NODE_FIRST_MASK, count = ((ref >> k::NODE_COUNT_SHIFT) & 3u) + 1;
            for (std::uint32_t i = first; i < first + count; ++i) ++seen.at(i);
            continue;
        }
        ASSERT_LT(ref, wide.nodes.size());
        const k::WideNode &node = wide.nodes[ref];
        EXPECT_EQ(reinterpret_cast<std::uintptr_t>(&node) % 64, 0u);
        EXPECT_GE(std::popcount(node.used), 2);
        EXPECT_EQ(node.leaves & ~node.used, 0u);
        for (int c = 0; c < k::WIDE_CHILDREN; ++c) {
            if (!(node.used >> c & 1u)) continue;
            EXPECT_EQ(node.leaves >> c & 1u, node.child[c] >= k::NODE_LEAF_BIT ? 1u : 0u);
            glm::vec3 lo(node.lo[0][c], node.lo[1][c], node.lo[2][c]), hi(node.hi[0][c], node.hi[1][c], node.hi[2][c]);
            EXPECT_TRUE(std::any_of(scene.nodes.begin(), scene.nodes.end(),
                                    [&](const k::BvhNode &b) { return b.lo == lo && b.hi == hi; }));
            pending.push_back({node.child[c], depth + 1});
        }
    }
    EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), std::ptrdiff_t(seen.size()));
}

// Every cylinder in exactly one leaf, leaves small, children inside their parent,
// the depth within what the traversal stack holds.
void expect_well_formed(const DeviceScene &scene) {
    const NodeArray &nodes = scene.nodes;
    ASSERT_EQ(scene.frame.node_count, nodes.size());
    if (scene.cylinders.empty()) {
        EXPECT_TRUE(nodes.empty());
        return;
    }
    ASSERT_LE(nodes.size(), 2 * scene.cylinders.size());  // 2N - 1 and the padding node
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(nodes.data()) % 64, 0u);
    EXPECT_LE(scene.bvh_depth, k::BVH_MAX_DEPTH);
    std::vector<int> seen(scene.cylinders.size(), 0);
    for (std::size_t n = 0; n < nodes.size(); ++n) {
        if (n == 1) continue;  // padding: the root's children start at kFirstPair
        const k::BvhNode &node = nodes[n];
        if (node.count == 0) {
            EXPECT_EQ(node.first % 2, 0u);
        }
        Box box{node.lo, node.hi};
        if (node.count > 0) {
            EXPECT_LE(node.count, kMaxLeafSize);
            for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
                ++seen[i];
                Box bounds = cylinder_bounds(scene.cylinders[i]);
                EXPECT_TRUE(contains(box, {bounds.lo, 0, bounds.hi, 0}));
            }
            continue;
        }
        ASSERT_LT(node.first + 1, nodes.size());
        EXPECT_TRUE(contains(box, nodes[node.first]));
        EXPECT_TRUE(contains(box, nodes[node.first + 1]));
    }
    EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), std::ptrdiff_t(seen.size()));
    expect_wide_layout_of(scene);
    std::vector<int> indices(scene.cylinders.size(), 0);
    for (const k::Cylinder &c : scene.cylinders) ++indices.at(k::cylinder_index(c));
    EXPECT_EQ(std::count(indices.begin(), indices.end(), 1), std::ptrdiff_t(indices.size()));
}

// The cylinders in scene-file order: the plain loop's order.
std::vector<k::Cylinder> file_order(const DeviceScene &scene) {
    std::vector<k::Cylinder> out(scene.cylinders.size());
    for (const k::Cylinder &c : scene.cylinders) out[k::cylinder_index(c)] = c;
    return out;
}

bool blocked(const std::vector<k::Cylinder> &cylinders, std::size_t self, const k::Ray &shadow_ray) {
    for (std::size_t i = 0; i < cylinders.size(); ++i) {
        k::Hit hit;
        if (i != self && k::intersect_cylinder(shadow_ray, k::shape_of(cylinders[i]), 0, k::UNBOUNDED, hit)) {
            return true;
        }
    }
    return false;
}

// One sample per pixel the way cylcast 1.0 traced it: every cylinder in file order,
// the first of equal hits kept, then every light over every cylinder.
k::PixelOut plain_loop_pixel(const DeviceScene &scene, const std::vector<k::Cylinder> &cylinders, unsigned px,
                             unsigned py) {
    const k::FrameParams &f = scene.frame;
    k::Ray ray = k::sample_ray(f, px, py, 0);
    float best_t = k::UNBOUNDED;
    std::size_t best = cylinders.size();
    for (std::size_t i = 0; i < cylinders.size(); ++i) {
        k::Hit hit;
        if (k::intersect_cylinder(ray, k::shape_of(cylinders[i]), 0, best_t, hit)) {
            best_t = hit.t;
            best = i;
        }
    }
    k::PixelOut out{};
    out.color = f.background;
    out.depth = k::uintBitsToFloat(k::NO_HIT_DEPTH_BITS);
    if (best == cylinders.size()) return out;
    k::CylinderShape shape = k::shape_of(cylinders[best]);
    k::Hit hit;
    k::intersect_cylinder(ray, shape, 0, k::UNBOUNDED, hit);
    glm::vec3 lit(0);
    for (const k::Light &light : scene.lights) {
        float cosine = k::lambert(k::facing_normal(hit.normal, ray.dir), light.to_light);
        k::Ray shadow_ray{k::point_at(ray, hit.t), light.to_light};
        bool shadows = f.shadows != 0;
        bool occluded = cosine == 0 || (shadows && k::blocks_itself(shape, shadow_ray.origin, hit.normal, light.to_light));
        if (!occluded && shadows) occluded = blocked(cylinders, best, shadow_ray);
        if (!occluded) lit = lit + light.color * cosine;
    }
    out.color = k::shade(cylinders[best].albedo, f.ambient, lit);
    out.depth = hit.t;
    out.normal = hit.normal;
    out.id = std::uint32_t(best) + 1;
    out.coverage = 1;
    return out;
}

void expect_plain_loop_on_every_pixel(const DeviceScene &scene);

// The CPU backend (camera rays in packets through the wide layout), the wide walk a
// ray at a time, and the binary walk the shader runs, each against the plain loop, on
// every pixel, over a tree shaped for either walk.
void expect_plain_loop_on_every_pixel(const Scene &s) {
    for (TreeFor tree : {TreeFor::binary_walk, TreeFor::wide_walk}) {
        SCOPED_TRACE(tree == TreeFor::wide_walk ? "the tree for the wide walk" : "the tree for the binary walk");
        expect_plain_loop_on_every_pixel(prepare_scene(s, 0, true, 0, tree));
    }
}

void expect_plain_loop_on_every_pixel(const DeviceScene &scene) {
    expect_well_formed(scene);
    Frame frame = CpuRenderer(2).render(scene);
    std::vector<k::Cylinder> cylinders = file_order(scene);
    const k::SceneData binary = scene.data(true), wide = scene.data();
    ASSERT_NE(wide.wide, nullptr);
    k::TraversalStack stack;
    std::size_t packet_differing = 0, wide_differing = 0, binary_differing = 0, hits = 0;
    for (unsigned y = 0; y < frame.height; ++y) {
        for (unsigned x = 0; x < frame.width; ++x) {
            k::PixelOut expected = plain_loop_pixel(scene, cylinders, x, y);
            k::PixelOut walked{}, alone{};
            k::trace_pixel(binary, stack, scene.frame, x, y, walked);
            k::trace_pixel(wide, stack, scene.frame, x, y, alone);
            packet_differing += std::memcmp(&expected, &frame.pixels[y * frame.width + x], sizeof expected) != 0;
            wide_differing += std::memcmp(&expected, &alone, sizeof expected) != 0;
            binary_differing += std::memcmp(&expected, &walked, sizeof expected) != 0;
            hits += expected.id != 0;
        }
    }
    EXPECT_EQ(packet_differing, 0u);
    EXPECT_EQ(wide_differing, 0u);
    EXPECT_EQ(binary_differing, 0u);
    EXPECT_GT(hits, 0u);
}

// A random scene with `samples` colour samples a pixel and occlusion rays a sample.
DeviceScene sampled_scene(int width, int height, int samples, unsigned seed) {
    Scene s = test::random_scene(3000, 100, width, height, seed);
    s.image.spp = samples;
    s.occlusion.samples = samples;
    return prepare_scene(s, 0, true, 0, TreeFor::wide_walk);
}

// Camera rays in packets (cpu/cpu_renderer.cpp: PixelPacket), each pass's together,
// with several samples, occlusion rays and a row that does not fill its last packet:
// every pixel the bits of its task traced alone.
TEST(Bvh, PacketsGiveEachPixelItsOwnBits) {
    const DeviceScene scene = sampled_scene(61, 37, 4, 26);
    const Frame frame = CpuRenderer(2).render(scene);
    const k::SceneData wide = scene.data();
    k::TraversalStack stack;
    std::size_t differing = 0, hits = 0;
    for (unsigned y = 0; y < frame.height; ++y) {
        for (unsigned x = 0; x < frame.width; ++x) {
            k::PixelOut alone{};
            k::trace_pixel(wide, stack, scene.frame, x, y, alone);
            differing += std::memcmp(&alone, &frame.pixels[y * frame.width + x], sizeof alone) != 0;
            hits += alone.id != 0;
        }
    }
    EXPECT_EQ(differing, 0u);
    EXPECT_GT(hits, frame.width * frame.height / 8);
}

// The CPU's walks compiled for each SIMD target (cpu/wide_walk.cpp: 16 lanes, 8, 4 or
// one, fused multiply-subtract or not) give the same bits as the one this processor
// picks, packets and single rays alike.
TEST(Bvh, EverySimdTargetGivesTheSameBits) {
    const DeviceScene scene = sampled_scene(45, 29, 2, 27);
    const Frame chosen = CpuRenderer(2).render(scene);
    const std::vector<std::int64_t> targets = hwy::SupportedAndGeneratedTargets();
    EXPECT_GE(targets.size(), 2u);
    for (std::int64_t target : targets) {
        SCOPED_TRACE(hwy::TargetName(target));
        hwy::SetSupportedTargetsForTest(target);
        const Frame frame = CpuRenderer(2).render(scene);
        hwy::SetSupportedTargetsForTest(0);
        ASSERT_EQ(frame.pixels.size(), chosen.pixels.size());
        EXPECT_EQ(std::memcmp(frame.pixels.data(), chosen.pixels.data(), chosen.pixels.size() * sizeof(k::PixelOut)), 0);
    }
}

// Shapes in a BVH: each walk finds the nearest hit that every shape tested in file
// order finds (the least t, the lower index on a tie), so no box of a bounding
// cylinder loses a ball or a cone a ray meets.
void expect_shapes_plain_loop(const DeviceScene &scene) {
    expect_well_formed(scene);
    std::vector<std::size_t> at(scene.cylinders.size());
    for (std::size_t i = 0; i < scene.cylinders.size(); ++i) at[k::cylinder_index(scene.cylinders[i])] = i;
    const Frame frame = CpuRenderer(2).render(scene);
    const k::SceneData binary = scene.data(true);
    k::TraversalStack stack;
    std::size_t wide_differing = 0, binary_differing = 0, hits = 0;
    for (unsigned y = 0; y < frame.height; ++y) {
        for (unsigned x = 0; x < frame.width; ++x) {
            const k::Ray ray = k::sample_ray(scene.frame, x, y, 0);
            float best_t = k::UNBOUNDED;
            std::uint32_t best_id = 0;
            for (std::size_t index = 0; index < at.size(); ++index) {
                const std::size_t i = at[index];
                const k::Cylinder &c = scene.cylinders[i];
                k::Hit hit;
                if (k::hit_shape(ray, k::shape_of(c), k::parts_at(binary, stack, c, i), best_t, true, hit)) {
                    best_t = hit.t;
                    best_id = std::uint32_t(index) + 1;
                }
            }
            k::PixelOut walked{};
            k::trace_pixel(binary, stack, scene.frame, x, y, walked);
            const k::PixelOut &wide = frame.pixels[y * frame.width + x];
            const float depth = best_id != 0 ? best_t : k::uintBitsToFloat(k::NO_HIT_DEPTH_BITS);
            wide_differing += wide.id != best_id || std::memcmp(&wide.depth, &depth, sizeof depth) != 0;
            binary_differing += walked.id != best_id || std::memcmp(&walked.depth, &depth, sizeof depth) != 0;
            binary_differing += std::memcmp(&walked, &wide, sizeof walked) != 0;
            hits += best_id != 0;
        }
    }
    EXPECT_EQ(wide_differing, 0u);
    EXPECT_EQ(binary_differing, 0u);
    EXPECT_GT(hits, 400u);
}

TEST(Bvh, RandomShapesGiveThePlainLoopsHits) {
    DeviceScene scene = prepare_scene(test::random_shapes_scene(2000, 100, 64, 48, 31));
    ASSERT_EQ(scene.shapes.size(), scene.cylinders.size());
    expect_shapes_plain_loop(scene);
}

// A scene of capsules, a tractogram's tubes, keeps no SegmentShape: each capsule's
// pieces follow from its cylinder (kernel/hits.h: capsule_parts), in the walks and the
// plain loop alike.
TEST(Bvh, CapsulesAloneKeepNoShapesAndGiveThePlainLoopsHits) {
    Scene capsules = test::random_scene(2000, 100, 64, 48, 32);
    for (CylinderDesc &c : capsules.cylinders) c.ends = {End::round, End::round};
    DeviceScene scene = prepare_scene(capsules);
    EXPECT_TRUE(scene.shapes.empty());
    EXPECT_TRUE(scene.shaped);
    for (const k::Cylinder &c : scene.cylinders) ASSERT_NE(c.flags & k::CYLINDER_CAPSULE, 0u);
    EXPECT_EQ(scene_features(scene) & (k::FEATURE_SHAPES | k::FEATURE_SHAPE_RECORDS), k::FEATURE_SHAPES);
    expect_shapes_plain_loop(scene);
}

// The tree for the CPU's wide walk counts a node at one cylinder test, not two
// (accel/bvh_builder.cpp: box_cost): its leaves are smaller, so it has more nodes.
TEST(Bvh, TreeForTheWideWalkHasSmallerLeaves) {
    const Scene s = test::random_scene(20000, 100, 4, 4, 25);
    const DeviceScene binary = prepare_scene(s, 0, true, 0, TreeFor::binary_walk);
    const DeviceScene wide = prepare_scene(s, 0, true, 0, TreeFor::wide_walk);
    expect_well_formed(binary);
    expect_well_formed(wide);
    EXPECT_GT(wide.nodes.size(), binary.nodes.size() * 13 / 10) << binary.nodes.size();
    EXPECT_GT(wide.wide.nodes.size(), binary.wide.nodes.size());
}

TEST(Bvh, RandomScenesWithTubes) {
    expect_plain_loop_on_every_pixel(test::random_scene(3000, 100, 64, 48, 21));
    expect_plain_loop_on_every_pixel(test::random_scene(200, 50, 61, 48, 22, 3));
}

// One box holds them all and no plane splits them: the builder must still bound the
// depth, and the traversal must pick the first in the file among equal hits.
TEST(Bvh, AllCylindersIdentical) {
    Scene s = test::empty_scene(24, 18);
    s.lights = {{{-0.3f, -1, -0.4f}, {1, 1, 1}}};
    s.cylinders.assign(3000, test::cylinder({-1, -2, 0}, {1, 2, 0.5f}, 1.2f));
    expect_plain_loop_on_every_pixel(s);
}

// Centroids a subnormal float apart (as in a tractogram the fuzzer made): their bins a
// unit would overflow the float, so the builder does not bin along such a spread (an
// infinite bin index is undefined behaviour, which UBSan reports).
TEST(Bvh, CentroidsSpreadBySubnormalFloats) {
    Scene s = test::empty_scene(32, 24);
    s.lights = {{{-0.3f, -1, -0.4f}, {1, 1, 1}}};
    for (int i = 0; i < 200; ++i) {
        const float tiny = float(i % 2) * 1e-39f;
        s.cylinders.push_back(test::cylinder({tiny, -1, 0}, {tiny, 1, 0}, 0.3f + 0.001f * float(i % 3)));
    }
    expect_plain_loop_on_every_pixel(s);
}

// Centroids on one line, overlapping: splits along one axis only.
TEST(Bvh, AllOnOneLine) {
    Scene s = test::empty_scene(48, 32);
    s.lights = {{{-0.5f, -1, -0.2f}, {1, 1, 1}}};
    for (int i = 0; i < 2000; ++i) {
        float x = -4 + 8.0f * float(i) / 2000;
        s.cylinders.push_back(test::cylinder({x, -0.5f, 0}, {x + 0.3f, 0.5f, 0.2f}, 0.05f, i % 3 != 0));
    }
    expect_plain_loop_on_every_pixel(s);
}

// A huge cylinder whose box holds everything, among many tiny ones, some inside it.
TEST(Bvh, OneHugeAndManyTiny) {
    Scene s = test::empty_scene(48, 32);
    s.lights = {{{0.2f, -1, -0.6f}, {1, 1, 1}}};
    s.cylinders.push_back(test::cylinder({-3, -3, -6}, {3, 3, -2}, 2.5f, false));
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-3, 3);
    for (int i = 0; i < 4000; ++i) {
        glm::vec3 p(u(rng), u(rng), u(rng) - 3);
        s.cylinders.push_back(test::cylinder(p, p + glm::vec3(0.01f, 0.02f, 0.005f), 0.004f + 0.01f * (i % 5)));
    }
    expect_plain_loop_on_every_pixel(s);
}

TEST(Bvh, NoCylinderAndOne) {
    Scene none = test::empty_scene(8, 6);
    DeviceScene empty = prepare_scene(none);
    expect_well_formed(empty);
    Frame f = CpuRenderer(1).render(empty);
    EXPECT_EQ(f.pixels[0].id, 0u);

    Scene one = test::empty_scene(16, 12);
    one.lights = {{{0, -1, -1}, {1, 1, 1}}};
    one.cylinders = {test::cylinder({0, -1, 0}, {0, 1, 0}, 1)};
    expect_plain_loop_on_every_pixel(one);
    EXPECT_EQ(prepare_scene(one).nodes.size(), 1u);
}

// Far from the origin, where float spacing is coarse, boxes must still hold what
// the float cylinder test hits.
TEST(Bvh, FarFromTheOrigin) {
    Scene s = test::random_scene(500, 50, 48, 32, 23);
    glm::vec3 offset(3e6f, -2e6f, 1e6f);
    s.camera.eye += offset;
    s.camera.target += offset;
    for (CylinderDesc &c : s.cylinders) {
        c.base += offset;
        c.top += offset;
    }
    expect_plain_loop_on_every_pixel(s);
}

// Thin rods near the origin seen from far away, and shadow rays from a cylinder far
// off: the float tests round at the magnitude of the ray's origin, which the boxes'
// padding must cover, not just that of the rods.
TEST(Bvh, FarEyeAndFarShadowOrigins) {
    Scene s = test::empty_scene(64, 48);
    s.camera.eye = {15000, -12000, 20000};
    s.camera.fov_degrees = 0.012f;
    s.lights = {{{-1, -0.05f, -0.02f}, {1, 1, 1}}};
    std::mt19937 rng(31);
    std::uniform_real_distribution<float> u(-3, 3);
    for (int i = 0; i < 3000; ++i) {
        glm::vec3 p(u(rng), u(rng), u(rng));
        s.cylinders.push_back(test::cylinder(p, p + glm::vec3(u(rng), u(rng), u(rng)) * 0.1f, 0.001f + 0.0004f * float(i % 7),
                                             i % 3 != 0));
    }
    s.cylinders.push_back(test::cylinder({4e5f, 0, 0}, {4e5f, 1, 0}, 2e5f));  // a far, huge one: hits far off
    expect_plain_loop_on_every_pixel(s);
}

// The builder's split keeps every depth within the stack, even for a chain of
// cylinders whose sizes double: the surface-area heuristic alone would peel them off
// one level at a time.
TEST(Bvh, DepthStaysWithinTheStack) {
    Scene s = test::empty_scene(32, 24);
    s.camera.eye = {0, 0, 40};
    for (int i = 0; i < 400; ++i) {
        float size = std::ldexp(1.0f, i % 40 - 20);
        s.cylinders.push_back(test::cylinder({0, 0, -size}, {0, size * 0.1f, 0}, size * 0.5f));
    }
    DeviceScene scene = prepare_scene(s);
    expect_well_formed(scene);
    EXPECT_LE(scene.bvh_depth, k::BVH_MAX_DEPTH);
}

// Rays start at the eye or on a cylinder, anywhere on its rims' hull: the boxes'
// padding is worked out for the largest coordinate of all those (scene.reach).
TEST(Bvh, ReachCoversEveryRayOrigin) {
    Scene s = test::random_scene(200, 40, 8, 8, 5);
    s.cylinders.push_back(test::cylinder({100, 0, 0}, {100, 0, 1}, 50));  // its rim reaches x = 150
    DeviceScene scene = prepare_scene(s);
    for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(s.camera.eye[k]), scene.reach);
    for (const k::Cylinder &c : scene.cylinders) {
        glm::dvec3 n(c.axis);
        glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        glm::dvec3 e1 = glm::normalize(glm::cross(n, helper)), e2 = glm::cross(n, e1);
        for (int step = 0; step < 16; ++step) {
            double a = step * std::numbers::pi / 8;
            glm::dvec3 rim = double(c.radius) * (std::cos(a) * e1 + std::sin(a) * e2);
            for (glm::dvec3 p : {glm::dvec3(c.base) + rim, glm::dvec3(c.base) + n * double(c.height) + rim}) {
                for (int k = 0; k < 3; ++k) ASSERT_LE(std::abs(p[k]), double(scene.reach) * (1 + 1e-6));
            }
        }
    }
}

// The binary walk's stack is checked at every push and pop in C++.
TEST(Bvh, TraversalStackIsChecked) {
    k::TraversalStack stack;
    EXPECT_NO_THROW(stack.at(k::BVH_STACK_SIZE - 1));
    EXPECT_THROW(stack.at(k::BVH_STACK_SIZE), std::logic_error);
}

template <class Array>
bool same_bytes(const Array &a, const Array &b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
}

// Three threads hand subtrees over, in ranges whose unused ends the builder closes
// afterwards: the tree, and the order it puts the cylinders in, are one thread's.
TEST(Bvh, BuildIsTheSameOnAnyThreadCount) {
    LargeVector<k::Cylinder> one = prepare_scene(test::random_scene(100000, 100, 4, 4, 24)).cylinders;
    std::shuffle(one.begin(), one.end(), std::mt19937(7));  // as a scene file holds them
    LargeVector<k::Cylinder> many = one;
    Bvh by_one = build_bvh(one, nullptr, 1);
    Bvh by_many = build_bvh(many, nullptr, 3);
    EXPECT_TRUE(same_bytes(one, many));
    EXPECT_TRUE(same_bytes(by_one.nodes, by_many.nodes));
    EXPECT_EQ(by_one.depth, by_many.depth);
    EXPECT_EQ(by_one.leaves, by_many.leaves);
}

// What the wide layout's reading from front to back relies on: the padding at slot 1,
// each pair of children on an even slot after its parent, each inner node's
// descendants one run of slots, and every slot a node of the tree.
TEST(Bvh, NodesLieDepthFirstWithEachSubtreeInOneRun) {
    LargeVector<k::Cylinder> cylinders = prepare_scene(test::random_scene(100000, 100, 4, 4, 24)).cylinders;
    const Bvh bvh = build_bvh(cylinders, nullptr, 3);
    ASSERT_GT(bvh.nodes.size(), 2u);
    EXPECT_EQ(bvh.nodes[1].first, 0u);
    EXPECT_EQ(bvh.nodes[1].count, 0u);
    std::uint32_t next = kFirstPair;  // where the next pair must lie, walking depth first
    std::size_t leaves = 0;
    auto walk = [&](auto &&self, std::uint32_t slot) -> void {
        const k::BvhNode &node = bvh.nodes[slot];
        if (node.count > 0) {
            ++leaves;
            return;
        }
        ASSERT_EQ(node.first, next) << slot;
        ASSERT_EQ(node.first % 2, 0u);
        next += 2;
        self(self, node.first);
        self(self, node.first + 1);
    };
    walk(walk, 0);
    EXPECT_EQ(next, bvh.nodes.size());
    EXPECT_EQ(leaves, bvh.leaves);
}

// Giving the binary nodes back while widening changes nothing of the wide layout.
TEST(Bvh, WideningThatConsumesTheBinaryNodesGivesTheSameLayout) {
    DeviceScene scene = prepare_scene(test::random_scene(300000, 100, 4, 4, 24), 0, false);  // 10 MB of nodes
    const WideBvh kept = widen(scene.nodes);
    NodeArray binary = scene.nodes;
    const WideBvh consumed = widen_consuming(binary);
    EXPECT_TRUE(binary.empty());
    EXPECT_EQ(kept.root, consumed.root);
    EXPECT_TRUE(same_bytes(kept.nodes, consumed.nodes));
    EXPECT_GT(kept.nodes.size(), scene.nodes.size() / 12);  // about one wide node for nine binary ones
}

}  // namespace
