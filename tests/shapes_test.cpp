// Cones, round ends and spheres (src/kernel/shapes.h, src/render/shape_setup.cpp): hand
// computed hits, the pitfall rays of intersection-anchors.md redone for the new
// shapes, single precision against the double-precision reference on random rays,
// and today's cylinder tested as a shape giving its own bits.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>
#include <random>

#include "kernel/kernel.h"
#include "render/shape_setup.h"

namespace {

using namespace cylcast;
namespace k = cylcast::kernel;
namespace ref = cylcast::reference;

CylinderDesc shape(glm::vec3 base, glm::vec3 top, float r0, float r1, Ends ends) {
    CylinderDesc c;
    c.base = base;
    c.top = top;
    c.radius = r0;
    c.top_radius = r1;
    c.ends = ends;
    return c;
}

constexpr Ends kRound{End::round, End::round};

// The float shape the kernel tests, and its double reference.
struct Shapes {
    k::CylinderShape cyl;
    k::ShapeParts parts;
    ref::CylinderShape dcyl;
    ref::ShapeParts dparts;
};

Shapes both(const CylinderDesc &c) {
    Shapes s{};
    k::Cylinder bounds{};
    const k::SegmentShape record = device_shape(c, bounds);
    s.parts = is_capsule(c) ? k::capsule_parts(bounds) : k::parts_of(record);  // as the kernel takes them (hits.h)
    bounds.flags = c.ends.base != End::open && c.ends.top != End::open ? k::CYLINDER_CAPPED : 0u;
    s.cyl = k::shape_of(bounds);
    const ShapeFrame f = shape_frame(c);
    s.dcyl = f.bounds;
    s.dparts = f.parts;
    return s;
}

struct Result {
    bool found;
    k::Hit hit;
};

Result cast(const Shapes &s, glm::vec3 origin, glm::vec3 dir) {
    Result out{};
    const k::Ray r{origin, glm::normalize(dir)};
    out.found = k::hit_shape(r, s.cyl, s.parts, k::UNBOUNDED, true, out.hit);
    return out;
}

void expect_hit(Result r, float t, glm::vec3 normal, float tolerance = 2e-6f) {
    ASSERT_TRUE(r.found);
    EXPECT_NEAR(r.hit.t, t, tolerance * std::max(1.0f, t));
    EXPECT_NEAR(glm::length(r.hit.normal - normal), 0.0f, 1e-5f) << r.hit.normal.x << " " << r.hit.normal.y << " "
                                                                 << r.hit.normal.z;
}

// A capsule's pieces as the kernel derives them from its bounding cylinder are the
// shape's: the same balls and side, the side's end rounded in float, not in double.
TEST(Shapes, CapsulePartsFollowFromTheBoundingCylinder) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int n = 0; n < 2000; ++n) {
        const float scale = std::pow(10.0f, 3 * u(rng));
        const glm::vec3 base = glm::vec3(u(rng), u(rng), u(rng)) * 1000.0f * std::abs(u(rng));
        const CylinderDesc c = shape(base, base + glm::vec3(u(rng), u(rng), u(rng)) * scale, scale * (1.01f + u(rng)),
                                     -1, kRound);
        if (c.sphere()) continue;
        ASSERT_TRUE(is_capsule(c));
        k::Cylinder bounds{};
        const k::ShapeParts record = k::parts_of(device_shape(c, bounds));
        const k::ShapeParts derived = k::capsule_parts(bounds);
        EXPECT_EQ(derived.slope, record.slope);
        EXPECT_EQ(derived.side_radius, record.side_radius);
        EXPECT_EQ(derived.side_lo, record.side_lo);
        EXPECT_NEAR(derived.side_hi, record.side_hi, 4e-7f * bounds.height) << n;
        EXPECT_EQ(derived.base_ball, record.base_ball);
        EXPECT_EQ(derived.top_ball, record.top_ball);
        EXPECT_EQ(derived.ends, record.ends);
    }
    EXPECT_FALSE(is_capsule(shape({0, 0, 0}, {0, 0, 1}, 1, 2, kRound)));
    EXPECT_FALSE(is_capsule(shape({0, 0, 0}, {0, 0, 0}, 1, -1, kRound)));
    EXPECT_FALSE(is_capsule(shape({0, 0, 0}, {0, 0, 1}, 1, -1, {End::round, End::flat})));
}

TEST(Shapes, SphereFromOutsideAndInside) {
    const Shapes s = both(shape({1, 2, 3}, {1, 2, 3}, 2, 2, kRound));
    expect_hit(cast(s, {1, 2, 13}, {0, 0, -1}), 8, {0, 0, 1});
    expect_hit(cast(s, {1, 2, 3}, {1, 0, 0}), 2, {1, 0, 0});  // from the centre: the exit
    EXPECT_FALSE(cast(s, {1, 4.001f, 13}, {0, 0, -1}).found);
    EXPECT_FALSE(cast(s, {1, 2, 13}, {0, 0, 1}).found);
}

TEST(Shapes, CapsuleEndOnHitsItsBall) {
    const Shapes s = both(shape({0, 0, 0}, {0, 2, 0}, 0.5f, 0.5f, kRound));
    expect_hit(cast(s, {0, 10, 0}, {0, -1, 0}), 7.5f, {0, 1, 0});   // down the axis onto the top ball's pole
    expect_hit(cast(s, {0, -10, 0}, {0, 1, 0}), 9.5f, {0, -1, 0});
    expect_hit(cast(s, {0, 1, 5}, {0, 0, -1}), 4.5f, {0, 0, 1});    // the side, as a cylinder's
    // Beyond the top plane, off the axis: the ball, not a cap (a flat end would give 7.5).
    const float y = 2 + std::sqrt(0.25f - 0.09f);
    expect_hit(cast(s, {0.3f, 10, 0}, {0, -1, 0}), 10 - y, {0.6f, (y - 2) / 0.5f, 0});
}

TEST(Shapes, ConeWithFlatEndsAndItsApex) {
    // A cone of radius 1 at the base narrowing to a point at y = 2.
    const Shapes s = both(shape({0, 0, 0}, {0, 2, 0}, 1, 0, kCapped));
    const float n = 1 / std::sqrt(1.25f);  // the side's normal: (2, 1) / sqrt(5) across and along
    expect_hit(cast(s, {0, 1, 5}, {0, 0, -1}), 4.5f, {0, 0.5f * n, n});
    expect_hit(cast(s, {0, -5, 0}, {0, 1, 0}), 5, {0, -1, 0});      // the base disc
    expect_hit(cast(s, {0, 5, 0}, {0, -1, 0}), 3, {0, 1, 0}, 1e-5f);  // the apex, down the axis
    EXPECT_FALSE(cast(s, {0, 2.01f, 5}, {0, 0, -1}).found);          // above the apex: the other nappe is no part
    EXPECT_FALSE(cast(s, {0, 3, 5}, {0, 0, -1}).found);
}

// A ray parallel to a side of the cone (a = 0 exactly: |D across| = slope D.n) crosses
// it once, at a finite t.
TEST(Shapes, RayParallelToAConesSideEntersIt) {
    const Shapes s = both(shape({0, 0, 0}, {0, 1, 0}, 0, 1, kCapped));  // slope 1: the side at 45 degrees
    const glm::vec3 dir = glm::normalize(glm::vec3(1, 1, 0));
    const k::AxisFrame f = k::axis_frame({{-1, 0, 0}, dir}, s.cyl);
    ASSERT_EQ(glm::dot(f.dp, f.dp) - (s.parts.slope * f.dn) * (s.parts.slope * f.dn), 0.0f);
    const float n = 1 / std::sqrt(2.0f);
    expect_hit(cast(s, {-1, 0, 0}, dir), std::sqrt(0.5f), {-n, -n, 0});
    expect_hit(cast(s, {-0.5f, 0.5f, 0}, dir), std::sqrt(0.5f), {0, 1, 0});  // from the side, out through the top
    EXPECT_FALSE(cast(s, {-3, 0, 0}, dir).found);  // meets the cone's plane only above the top
}

TEST(Shapes, RoundConeTouchesBothBalls) {
    // Balls of radius 1 at the origin and 0.5 at y = 3: the side touches each.
    const Shapes s = both(shape({0, 0, 0}, {0, 3, 0}, 1, 0.5f, kRound));
    const double d = -0.5, h = 3, w = std::sqrt(h * h - d * d);
    const double slope = d / w, at_zero = 1 * h / w;  // rho = at_zero + slope y
    const double y = 1.5, rho = at_zero + slope * y;
    const float len = float(std::sqrt(1 + slope * slope));
    expect_hit(cast(s, {0, 1.5f, 5}, {0, 0, -1}), float(5 - rho), {0, float(-slope) / len, 1 / len});
    expect_hit(cast(s, {0, -5, 0}, {0, 1, 0}), 4, {0, -1, 0});
    expect_hit(cast(s, {0, 5, 0}, {0, -1, 0}), 1.5f, {0, 1, 0});
}

TEST(Shapes, OpenEndIsSeenThrough) {
    const Shapes s = both(shape({0, 0, 0}, {0, 2, 0}, 0.5f, 0.5f, {End::open, End::round}));
    // Up the axis from below: in through the open base, onto the inside of the top ball.
    expect_hit(cast(s, {0, -5, 0}, {0, 1, 0}), 7.5f, {0, 1, 0});
    // From above: the top ball's outside.
    expect_hit(cast(s, {0, 5, 0}, {0, -1, 0}), 2.5f, {0, 1, 0});
}

TEST(Shapes, OneBallHoldingTheOtherIsThatBall) {
    const Shapes s = both(shape({0, 0, 0}, {0, 0.5f, 0}, 2, 1, kRound));
    EXPECT_NE(s.parts.ends & k::SHAPE_NO_SIDE, 0u);
    expect_hit(cast(s, {0, 0, 5}, {0, 0, -1}), 3, {0, 0, 1});
    expect_hit(cast(s, {0, 5, 0}, {0, -1, 0}), 3, {0, 1, 0});
}

TEST(Shapes, ZeroLengthNeedsBothEndsRound) {
    const Shapes s = both(shape({0, 0, 0}, {0, 0, 0}, 1, 1, kRound));
    EXPECT_EQ(s.parts.base_ball, 1.0f);
    EXPECT_EQ(s.parts.top_ball, 0.0f);
    EXPECT_EQ(s.cyl.height, 2.0f);
}

// Rays aimed at the circle where a round cone's side touches a ball, from all around,
// a hair inside the surface: each must hit, within a hair of the aimed point. A leak
// at that seam shows as a pinhole, as a rim leak would on a cylinder.
TEST(Shapes, NoLeakWhereTheSideTouchesABall) {
    const CylinderDesc c = shape({0.3f, -0.2f, 0.1f}, {1.3f, 2.4f, -0.5f}, 0.6f, 0.25f, kRound);
    const Shapes s = both(c);
    const glm::dvec3 axis(s.dcyl.axis), base(s.dcyl.base);
    const glm::dvec3 across = glm::normalize(glm::cross(axis, glm::dvec3(0, 0, 1)));
    const glm::dvec3 other = glm::cross(axis, across);
    std::mt19937 random(7);
    std::uniform_real_distribution<double> unit(0, 1);
    for (double plane : {s.dparts.side_lo, s.dparts.side_hi}) {
        const double rho = s.dparts.side_radius + s.dparts.slope * plane;
        for (int i = 0; i < 2000; ++i) {
            const double angle = 2 * M_PI * unit(random);
            const glm::dvec3 radial = across * std::cos(angle) + other * std::sin(angle);
            const glm::dvec3 aim = base + axis * plane + radial * (rho * (1 - 1e-4));
            const glm::dvec3 from = aim + glm::normalize(radial + axis * (2 * unit(random) - 1)) * 20.0;
            const Result r = cast(s, glm::vec3(from), glm::vec3(aim - from));
            ASSERT_TRUE(r.found) << "plane " << plane << " ray " << i;
            EXPECT_NEAR(r.hit.t, glm::length(aim - from), 2e-3);
        }
    }
}

// A cone whose small radius is near 0, and radii many orders of magnitude apart.
TEST(Shapes, NeedleAndFunnelStayOnTheirSurface) {
    for (const CylinderDesc &c : {shape({0, 0, 0}, {0, 1, 0}, 1e-6f, 0.5f, kCapped),
                                  shape({0, 0, 0}, {0, 1, 0}, 1e-4f, 0.9f, kRound),
                                  shape({0, 0, 0}, {0, 10, 0}, 1e-3f, 1e3f, kCapped),
                                  shape({0, 0, 0}, {0, 1, 0}, 0.5f, 0.4999f, kRound)}) {
        const Shapes s = both(c);
        std::mt19937 random(3);
        std::uniform_real_distribution<float> unit(-1, 1);
        for (int i = 0; i < 5000; ++i) {
            const glm::vec3 from = glm::vec3(unit(random), unit(random), unit(random)) * 30.0f;
            const glm::vec3 to = glm::vec3(unit(random), unit(random) + 1, unit(random)) * c.largest_radius();
            const Result r = cast(s, from, to - from);
            if (!r.found) continue;
            ASSERT_TRUE(std::isfinite(r.hit.t) && std::isfinite(r.hit.normal.x) && std::isfinite(r.hit.normal.y) && std::isfinite(r.hit.normal.z));
            const glm::dvec3 p = glm::dvec3(from) + glm::dvec3(glm::normalize(to - from)) * double(r.hit.t);
            // The hit lies on the double shape: a ray from there along the normal leaves it at once.
            ref::Hit dh{};
            const ref::Ray out{p + glm::dvec3(r.hit.normal) * (1e-3 * c.largest_radius()), -glm::dvec3(r.hit.normal)};
            ASSERT_TRUE(ref::hit_shape(out, s.dcyl, s.dparts, ref::UNBOUNDED, true, dh)) << i;
            EXPECT_LT(std::abs(dh.t - 1e-3 * c.largest_radius()), 2e-3 * c.largest_radius()) << i;
        }
    }
}

// Single precision against double on random rays at random shapes: the same answer,
// t within a few ulps of the scene's size, away from silhouettes (where a ray the
// double test grazes may fall either way); from 1e4 times the radius too.
TEST(Shapes, FloatAgainstDoubleOnRandomRays) {
    std::mt19937 random(11);
    std::uniform_real_distribution<float> unit(-1, 1);
    std::uniform_real_distribution<float> positive(0.05f, 1);
    const Ends kinds[] = {kRound, kCapped, kOpen, {End::round, End::flat}, {End::open, End::round}};
    int compared = 0;
    for (int i = 0; i < 40000; ++i) {
        const glm::vec3 base(unit(random), unit(random), unit(random));
        const bool sphere = i % 7 == 0;
        const glm::vec3 top = sphere ? base : base + glm::vec3(unit(random), unit(random), unit(random)) * 2.0f;
        const float r0 = positive(random), r1 = sphere ? r0 : positive(random);
        const Ends ends = sphere ? kRound : kinds[i % 5];
        if (!sphere && top == base) continue;
        const Shapes s = both(shape(base, top, r0, r1, ends));
        const float distance = i % 3 == 0 ? 1e4f : 5;
        const glm::vec3 from = glm::normalize(glm::vec3(unit(random), unit(random), unit(random))) * distance;
        const glm::vec3 aim = base + glm::vec3(unit(random), unit(random), unit(random)) * 1.5f;
        const k::Ray fr{from, glm::normalize(aim - from)};
        const ref::Ray dr{glm::dvec3(fr.origin), glm::dvec3(fr.dir)};
        k::Hit fh{};
        ref::Hit dh{};
        const bool fhit = k::hit_shape(fr, s.cyl, s.parts, k::UNBOUNDED, true, fh);
        const bool dhit = ref::hit_shape(dr, s.dcyl, s.dparts, ref::UNBOUNDED, true, dh);
        // Near a silhouette the answer may differ: the double ray moved by a hair decides.
        bool grazing = false;
        for (glm::dvec3 nudge : {glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1)}) {
            for (double sign : {-1.0, 1.0}) {
                ref::Hit moved{};
                const ref::Ray mr{dr.origin + nudge * (sign * 2e-4 * distance), dr.dir};
                grazing = grazing || ref::hit_shape(mr, s.dcyl, s.dparts, ref::UNBOUNDED, true, moved) != dhit ||
                          (dhit && moved.part != dh.part);
            }
        }
        if (grazing) continue;
        ASSERT_EQ(fhit, dhit) << i;
        ++compared;
        if (!fhit) continue;
        EXPECT_NEAR(double(fh.t), dh.t, 1e-5 * distance) << i;
        EXPECT_LT(glm::length(glm::dvec3(fh.normal) - dh.normal), 2e-3) << i;
    }
    EXPECT_GT(compared, 30000);
}

// Today's cylinder as a shape (CylinderDesc::plain, kernel::SHAPE_CYLINDER): a scene
// that mixes it with other shapes renders it to the bits of a scene with none.
TEST(Shapes, CylinderAsAShapeGivesTheCylindersBits) {
    std::mt19937 random(5);
    std::uniform_real_distribution<float> unit(-1, 1);
    for (int i = 0; i < 100000; ++i) {
        k::Cylinder c{};
        c.base = glm::vec3(unit(random), unit(random), unit(random));
        c.axis = glm::normalize(glm::vec3(unit(random), unit(random), unit(random)));
        if (i % 11 == 0) c.axis = glm::vec3(0, 1, 0);
        c.height = 0.1f + unit(random) * unit(random) * 2;
        c.radius = 0.05f + std::abs(unit(random));
        c.flags = i % 3 == 0 ? 0u : k::CYLINDER_CAPPED;
        const k::ShapeParts parts = k::parts_of(cylinder_shape(c));
        glm::vec3 from = glm::vec3(unit(random), unit(random), unit(random)) * (i % 2 == 0 ? 3.0f : 0.5f);
        glm::vec3 dir = glm::normalize(glm::vec3(unit(random), unit(random), unit(random)));
        if (i % 13 == 0) dir = c.axis;
        const k::Ray ray{from, dir};
        const k::CylinderShape cyl = k::shape_of(c);
        k::Hit a{}, b{};
        const bool plain = k::intersect_cylinder(ray, cyl, 0, k::UNBOUNDED, a);
        const bool shaped = k::hit_shape(ray, cyl, parts, k::UNBOUNDED, true, b);
        ASSERT_EQ(plain, shaped) << i;
        k::Hit shadow{}, unused{};  // a shadow ray of reach 2
        ASSERT_EQ(k::intersect_cylinder(ray, cyl, 0, 2, unused), k::hit_shape(ray, cyl, parts, 2, false, shadow)) << i;
        if (!plain) continue;  // a miss leaves no t that anything reads
        ASSERT_EQ(std::memcmp(&a.t, &b.t, sizeof a.t), 0) << i;
        ASSERT_EQ(std::memcmp(&a.normal, &b.normal, sizeof a.normal), 0) << i;
        ASSERT_EQ(a.part, b.part) << i;
        {  // light leaving the hit
            const glm::vec3 p = k::point_at(ray, b.t), light = glm::normalize(glm::vec3(unit(random), 1, unit(random)));
            ASSERT_EQ(k::blocks_itself(cyl, p, b.normal, light), k::shape_blocks_itself(cyl, parts, p, b.normal, light));
        }
    }
}

// A shadow ray leaving a joint ball that two round pieces share is not blocked by the
// other piece's copy of that ball, however each rounded it.
TEST(Shapes, SharedJointBallCastsNoAcne) {
    const glm::vec3 a(0, 0, 0), joint(1.1f, 0.7f, 0.3f), b(1.9f, 2.2f, -0.4f);
    const Shapes first = both(shape(a, joint, 0.4f, 0.4f, kRound)), second = both(shape(joint, b, 0.4f, 0.4f, kRound));
    std::mt19937 random(9);
    std::uniform_real_distribution<float> unit(-1, 1);
    int tested = 0;
    for (int i = 0; i < 20000; ++i) {
        // A camera ray onto the joint ball, from the outer side of the bend.
        const glm::vec3 outward = glm::normalize(glm::vec3(unit(random), unit(random), unit(random)));
        const glm::vec3 from = joint + outward * 10.0f;
        const Result hit = cast(first, from, joint + outward * 0.2f - from);
        if (!hit.found || hit.hit.part != k::PART_TOP_BALL) continue;
        const glm::vec3 p = from + glm::normalize(joint + outward * 0.2f - from) * hit.hit.t;
        const glm::vec3 light = glm::normalize(hit.hit.normal + glm::vec3(unit(random), unit(random), unit(random)) * 0.3f);
        if (glm::dot(light, hit.hit.normal) <= 0.05f) continue;
        // Light leaving the ball outwards meets neither piece (the ball is the surface there).
        k::Hit shadow{};
        const k::Ray towards{p, light};
        ++tested;
        EXPECT_FALSE(k::hit_shape(towards, second.cyl, second.parts, 1e3f, false, shadow)) << i;
        EXPECT_FALSE(k::shape_blocks_itself(first.cyl, first.parts, p, hit.hit.normal, light)) << i;
    }
    EXPECT_GT(tested, 1000);
}

}  // namespace
