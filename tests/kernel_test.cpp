// The intersection, camera and shading kernel (src/kernel), as compiled for the CPU:
// hand-computed cases for every situation the note gets wrong or leaves out, and
// single precision measured against the double-precision instantiation.
#include <gtest/gtest.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <random>
#include <set>

#include "kernel/kernel.h"

namespace {

using namespace cylcast;
namespace k = cylcast::kernel;
namespace ref = cylcast::reference;

// The unit cylinder of the tests: base at the origin, axis +y, height 1, radius 0.5.
k::CylinderShape unit_cylinder(bool capped = true) {
    return {glm::vec3(0), glm::vec3(0, 1, 0), 1.0f, 0.5f, capped};
}

k::Ray ray(glm::vec3 origin, glm::vec3 dir) {
    return {origin, glm::normalize(dir)};
}

struct Result {
    bool found;
    k::Hit hit;
};

Result cast(k::Ray r, k::CylinderShape c, float tmin = 0) {
    Result out{};
    out.found = k::intersect_cylinder(r, c, tmin, k::UNBOUNDED, out.hit);
    return out;
}

void expect_hit(Result r, float t, glm::vec3 normal, int part) {
    ASSERT_TRUE(r.found);
    EXPECT_NEAR(r.hit.t, t, 1e-6f * std::max(1.0f, t));
    EXPECT_NEAR(r.hit.normal.x, normal.x, 1e-6f);
    EXPECT_NEAR(r.hit.normal.y, normal.y, 1e-6f);
    EXPECT_NEAR(r.hit.normal.z, normal.z, 1e-6f);
    EXPECT_EQ(r.hit.part, part);
}

TEST(Intersection, SideFromOutside) {
    expect_hit(cast(ray({0, 0.5f, 5}, {0, 0, -1}), unit_cylinder()), 4.5f, {0, 0, 1}, k::PART_SIDE);
}

TEST(Intersection, PointingAwayMisses) {
    EXPECT_FALSE(cast(ray({0, 0.5f, 5}, {0, 0, 1}), unit_cylinder()).found);
}

TEST(Intersection, FromInsideHitsTheExitWithOutwardNormal) {
    expect_hit(cast(ray({0, 0.5f, 0}, {0, 0, -1}), unit_cylinder()), 0.5f, {0, 0, -1}, k::PART_SIDE);
}

// The note keeps the nearer cap plane; from between the planes that is the one behind.
TEST(Intersection, FromBetweenCapPlanesAlongTheAxisHitsTheFarCap) {
    expect_hit(cast(ray({0.1f, 0.25f, 0}, {0, 1, 0}), unit_cylinder()), 0.75f, {0, 1, 0}, k::PART_TOP);
    expect_hit(cast(ray({0.1f, 0.25f, 0}, {0, -1, 0}), unit_cylinder()), 0.25f, {0, -1, 0}, k::PART_BOTTOM);
}

TEST(Intersection, ShadowRayLeavingTheBottomCapUpwardHitsTheTopCap) {
    expect_hit(cast(ray({0.2f, 0, 0.1f}, {0, 1, 0}), unit_cylinder()), 1.0f, {0, 1, 0}, k::PART_TOP);
}

TEST(Intersection, ParallelToTheAxisHitsTheCapOrMisses) {
    expect_hit(cast(ray({0.2f, -2, 0.1f}, {0, 1, 0}), unit_cylinder()), 2.0f, {0, -1, 0}, k::PART_BOTTOM);
    expect_hit(cast(ray({0.2f, 3, 0.1f}, {0, -1, 0}), unit_cylinder()), 2.0f, {0, 1, 0}, k::PART_TOP);
    EXPECT_FALSE(cast(ray({0.6f, -2, 0}, {0, 1, 0}), unit_cylinder()).found);
}

TEST(Intersection, PerpendicularToTheAxisUsesTheSideOnly) {
    EXPECT_FALSE(cast(ray({0, 1.5f, 5}, {0, 0, -1}), unit_cylinder()).found);
    EXPECT_FALSE(cast(ray({0, -0.001f, 5}, {0, 0, -1}), unit_cylinder()).found);
    // In a cap plane: alpha = h is inside [0, h], so the rim line is part of the solid.
    expect_hit(cast(ray({0, 1, 5}, {0, 0, -1}), unit_cylinder()), 4.5f, {0, 0, 1}, k::PART_SIDE);
    expect_hit(cast(ray({0, 0, 5}, {0, 0, -1}), unit_cylinder()), 4.5f, {0, 0, 1}, k::PART_SIDE);
}

TEST(Intersection, TangentRayTouchesOnce) {
    expect_hit(cast(ray({0.5f, 0.5f, 5}, {0, 0, -1}), unit_cylinder()), 5.0f, {1, 0, 0}, k::PART_SIDE);
    EXPECT_FALSE(cast(ray({0.5001f, 0.5f, 5}, {0, 0, -1}), unit_cylinder()).found);
}

TEST(Intersection, CapFromOutsideAtAnAngle) {
    // Enters the top cap at (0, 1, 0.25): t = |(0, -1, -0.75)| = 1.25.
    expect_hit(cast(ray({0, 2, 1}, {0, -1, -0.75f}), unit_cylinder()), 1.25f, {0, 1, 0}, k::PART_TOP);
}

TEST(Intersection, TminSkipsTheOriginSurface) {
    // Starting on the near side, the next surface is the far side.
    expect_hit(cast(ray({0, 0.5f, 0.5f}, {0, 0, -1}), unit_cylinder(), 1e-4f), 1.0f, {0, 0, -1}, k::PART_SIDE);
}

// Rays aimed at points of the rim from all around: the side and the caps meet, so
// every one of them hits the solid no farther than the rim point.
TEST(Intersection, RimDoesNotLeak) {
    int misses = 0;
    for (int i = 0; i < 3600; ++i) {
        float angle = float(i) * 0.1f * 3.14159265f / 180.0f;
        glm::vec3 rim(0.5f * std::cos(angle), i % 2 == 0 ? 1.0f : 0.0f, 0.5f * std::sin(angle));
        glm::vec3 origin = rim + glm::vec3(std::cos(angle), i % 2 == 0 ? 0.7f : -0.7f, std::sin(angle)) * 3.0f;
        Result r = cast(ray(origin, rim - origin), unit_cylinder());
        if (!r.found || r.hit.t > glm::length(rim - origin) * (1 + 1e-5f)) ++misses;
    }
    EXPECT_EQ(misses, 0);
}

TEST(Intersection, DiagonalAxis) {
    glm::vec3 axis = glm::normalize(glm::vec3(1, 1, 1));
    k::CylinderShape c{glm::vec3(0), axis, std::sqrt(3.0f), 0.25f, true};
    // Down the axis from beyond the top: hits the top cap at distance |eye - top|.
    glm::vec3 eye(3, 3, 3);
    expect_hit(cast(ray(eye, -axis), c), glm::length(eye - glm::vec3(1, 1, 1)), axis, k::PART_TOP);
}

TEST(OpenTube, OutsideInsideAndThroughTheEnds) {
    expect_hit(cast(ray({0, 0.5f, 5}, {0, 0, -1}), unit_cylinder(false)), 4.5f, {0, 0, 1}, k::PART_SIDE);
    expect_hit(cast(ray({0, 0.5f, 0}, {0, 0, -1}), unit_cylinder(false)), 0.5f, {0, 0, -1}, k::PART_SIDE);
    EXPECT_FALSE(cast(ray({0, 0.5f, 0}, {0, 1, 0}), unit_cylinder(false)).found);
    EXPECT_FALSE(cast(ray({0.1f, -3, 0}, {0, 1, 0}), unit_cylinder(false)).found);
    // Into the open top at a slant, onto the inside of the wall at x = 0.5.
    glm::vec3 dir = glm::normalize(glm::vec3(0.3f, -1, 0));
    expect_hit(cast(ray({0, 2, 0}, dir), unit_cylinder(false)), 0.5f / dir.x, {1, 0, 0}, k::PART_SIDE);
    // The same ray on the capped cylinder stops at the top cap.
    expect_hit(cast(ray({0, 2, 0}, dir), unit_cylinder(true)), -1.0f / dir.y, {0, 1, 0}, k::PART_TOP);
    // Crossing the tube where only the far wall is within the height.
    glm::vec3 steep = glm::normalize(glm::vec3(0, -1, -1));
    // Near wall crossed at y = 1.25 (above the tube), far wall at (0, 0.25, -0.5).
    Result far_wall = cast(ray({0, 1.5f, 0.75f}, steep), unit_cylinder(false));
    ASSERT_TRUE(far_wall.found);
    EXPECT_NEAR(far_wall.hit.t, std::sqrt(2.0f) * 1.25f, 1e-5f);
}

TEST(SelfShadow, ConvexSolidAndTubeInterior) {
    k::CylinderShape solid = unit_cylinder(true);
    k::CylinderShape tube = unit_cylinder(false);
    glm::vec3 p(0, 0.5f, 0.5f), n(0, 0, 1);
    EXPECT_FALSE(k::blocks_itself(solid, p, n, glm::normalize(glm::vec3(0, 1, 1))));
    EXPECT_TRUE(k::blocks_itself(solid, p, n, glm::normalize(glm::vec3(0, 1, -1))));
    // Inside the tube, light from straight above escapes through the open top...
    glm::vec3 steep_up = glm::normalize(glm::vec3(0, 1, -0.2f));  // far wall reached at y > 1: escapes
    EXPECT_FALSE(k::blocks_itself(tube, p, n, steep_up));
    glm::vec3 shallow = glm::normalize(glm::vec3(0, 0.2f, -1));  // far wall at y = 0.7: blocked
    EXPECT_TRUE(k::blocks_itself(tube, p, n, shallow));
}

TEST(Camera, CentreRayAndStrata) {
    k::CameraRays cam{};
    cam.origin = glm::vec3(1, 2, 3);
    cam.corner = glm::vec3(-1, 1, -1);
    cam.step_x = glm::vec3(0.5f, 0, 0);
    cam.step_y = glm::vec3(0, -0.5f, 0);
    k::Ray centre = k::camera_ray(cam, 1, 1, 1, 1);  // corner + (1, -1, 0) = (0, 0, -1)
    EXPECT_EQ(centre.origin, cam.origin);
    EXPECT_EQ(centre.dir, glm::vec3(0, 0, -1));
}

TEST(Camera, SamplePattern) {
    float x, y;
    k::sample_position(0, 1, x, y);  // one sample: the pixel centre
    EXPECT_EQ(x, 0.5f);
    EXPECT_EQ(y, 0.5f);
    // Four samples: one in each quadrant, and one in each quarter along either edge.
    std::set<int> columns, rows, quadrants;
    for (unsigned i = 0; i < 4; ++i) {
        k::sample_position(i, 4, x, y);
        columns.insert(int(x * 4));
        rows.insert(int(y * 4));
        quadrants.insert(int(x * 2) + 2 * int(y * 2));
    }
    EXPECT_EQ(columns.size(), 4u);
    EXPECT_EQ(rows.size(), 4u);
    EXPECT_EQ(quadrants.size(), 4u);
    // Any count, prime ones too, spreads over both axes and stays inside the pixel.
    for (unsigned count : {2u, 3u, 7u, 4096u}) {
        float min_y = 1, max_y = 0;
        for (unsigned i = 0; i < count; ++i) {
            k::sample_position(i, count, x, y);
            ASSERT_TRUE(x > 0 && x < 1 && y >= 0 && y < 1) << count << " " << i;
            min_y = std::min(min_y, y);
            max_y = std::max(max_y, y);
        }
        EXPECT_GT(max_y - min_y, 0.4f) << count;
    }
}

TEST(Shading, LambertAmbientAndFacing) {
    EXPECT_EQ(k::facing_normal({0, 0, 1}, {0, 0, -1}), glm::vec3(0, 0, 1));
    EXPECT_EQ(k::facing_normal({0, 0, 1}, {0, 0, 1}), glm::vec3(0, 0, -1));
    EXPECT_EQ(k::lambert({0, 0, 1}, {0, 0, -1}), 0.0f);
    EXPECT_EQ(k::lambert({0, 0, 1}, {0, 0.6f, 0.8f}), 0.8f);
    glm::vec3 c = k::shade({0.5f, 1, 0}, 0.25f, {0.5f, 0.5f, 0.5f});
    EXPECT_EQ(c, glm::vec3(0.375f, 0.75f, 0));
}

// ---- single precision against the double-precision reference -------------------

struct RandomCase {
    k::Ray ray;
    k::CylinderShape cyl;
};

ref::Ray to_double(const k::Ray &r) {
    return {glm::dvec3(r.origin), glm::dvec3(r.dir)};
}
ref::CylinderShape to_double(const k::CylinderShape &c) {
    return {glm::dvec3(c.base), glm::dvec3(c.axis), double(c.height), double(c.radius), c.capped};
}

// Rays from distances of 1 to 10^4 aimed near random cylinders, so that about half hit.
RandomCase random_case(std::mt19937 &rng) {
    std::uniform_real_distribution<float> u(0, 1);
    auto unit = [&] {
        glm::vec3 v(u(rng) * 2 - 1, u(rng) * 2 - 1, u(rng) * 2 - 1);
        return glm::length(v) < 1e-3f ? glm::vec3(0, 1, 0) : glm::normalize(v);
    };
    k::CylinderShape c{};
    c.base = glm::vec3(u(rng) * 20 - 10, u(rng) * 20 - 10, u(rng) * 20 - 10);
    c.axis = unit();
    c.height = 0.1f + u(rng) * 10;
    c.radius = 0.01f + u(rng) * 2;
    c.capped = u(rng) < 0.5f;
    glm::vec3 across = glm::normalize(glm::cross(c.axis, unit()));
    glm::vec3 aim = c.base + c.axis * (c.height * (u(rng) * 1.4f - 0.2f)) + across * (c.radius * u(rng) * 1.5f);
    float distance = std::pow(10.0f, u(rng) * 4);
    glm::vec3 origin = aim + unit() * distance;
    return {ray(origin, aim - origin), c};
}

// How far, in scene units, the double-precision ray passes from a decision boundary
// (grazing the side, an end of the side, a cap's edge): close to one, float may
// rightly decide the other way.
double margin(const ref::Ray &r, const ref::CylinderShape &c) {
    ref::AxisFrame f = ref::axis_frame(r, c);
    ref::Span lateral = ref::lateral_span(f, c.radius);
    double a = glm::dot(f.dp, f.dp);
    double along_closest = a > 0 ? -glm::dot(f.dp, f.xp) / a : 0;
    double m = std::abs(c.radius - glm::length(f.xp + f.dp * along_closest));
    for (double t : {lateral.lo, lateral.hi}) {
        double alpha = t * f.dn + f.xn;  // eq. 4
        if (lateral.hit && a > 0) m = std::min(m, std::min(std::abs(alpha), std::abs(c.height - alpha)));
    }
    ref::Hit hit;
    if (ref::intersect_cylinder(r, c, 0, ref::UNBOUNDED, hit) && hit.part != ref::PART_SIDE) {
        glm::dvec3 p = ref::point_at(r, hit.t) - c.base;
        m = std::min(m, std::abs(c.radius - glm::length(p - c.axis * glm::dot(p, c.axis))));
    }
    return m;
}

// Stated bound, for every ray that passes farther than 64 eps scale from a decision
// boundary (eps = 2^-24, scale = |O - C_B| + h + r, the size of the numbers the
// arithmetic handles): float and double agree on hit or miss and on the part hit,
// and the hit points differ along the normal by |dt| |N.D| <= 16 eps scale.
TEST(Precision, FloatAgainstDoubleOnRandomRays) {
    std::mt19937 rng(20261212);
    const int kRays = 200000;
    const double kEpsilon = std::ldexp(1.0, -24);
    int hits = 0, near_boundary = 0, disagreements = 0;
    double worst = 0;
    for (int i = 0; i < kRays; ++i) {
        RandomCase rc = random_case(rng);
        ref::Ray dray = to_double(rc.ray);
        ref::CylinderShape dcyl = to_double(rc.cyl);
        double scale = glm::length(dray.origin - dcyl.base) + dcyl.height + dcyl.radius;
        if (margin(dray, dcyl) <= 64 * kEpsilon * scale) {
            ++near_boundary;
            continue;
        }
        k::Hit fh;
        ref::Hit dh;
        bool fhit = k::intersect_cylinder(rc.ray, rc.cyl, 0, k::UNBOUNDED, fh);
        bool dhit = ref::intersect_cylinder(dray, dcyl, 0, ref::UNBOUNDED, dh);
        if (fhit != dhit || fh.part != dh.part) {
            ++disagreements;
            continue;
        }
        if (!fhit) continue;
        ++hits;
        // Along the normal: a grazing hit slides far along the ray for a tiny change of
        // the inputs, however it is computed.
        double incidence = std::abs(glm::dot(dh.normal, dray.dir));
        worst = std::max(worst, std::abs(double(fh.t) - dh.t) * incidence / (kEpsilon * scale));
    }
    std::printf("float vs double: %d hits compared, worst |dt| |N.D| = %.2f eps scale, %d rays near a boundary\n",
                hits, worst, near_boundary);
    EXPECT_GT(hits, kRays / 4);
    EXPECT_LT(near_boundary, kRays / 20);
    EXPECT_EQ(disagreements, 0);
    EXPECT_LE(worst, 16.0);
}

// Far from the world's origin every coordinate is coarse (ulp 64 at 1e9), but the
// differences the kernel works with are small and exact: rays aimed at a cylinder
// there must all hit it, as the double reference says.
TEST(Precision, FarFromTheOrigin) {
    const float x0 = 999999872.0f;  // a float near 1e9
    k::CylinderShape c{glm::vec3(x0, 0, 0), glm::vec3(1, 0, 0), 64.0f, 2.0f, true};
    glm::vec3 eye(x0 + 16, 0, 100);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0, 1);
    int hits = 0;
    for (int i = 0; i < 1000; ++i) {
        glm::vec3 aim(x0 + 64 * (0.05f + 0.9f * u(rng)), 1.8f * (u(rng) * 2 - 1), 0);
        k::Ray r = ray(eye, aim - eye);
        k::Hit fh;
        ref::Hit dh;
        bool fhit = k::intersect_cylinder(r, c, 0, k::UNBOUNDED, fh);
        ASSERT_TRUE(ref::intersect_cylinder(to_double(r), to_double(c), 0, ref::UNBOUNDED, dh)) << i;
        hits += fhit;
        if (fhit) {
            EXPECT_NEAR(fh.t, dh.t, 1e-3 * dh.t) << i;
        }
    }
    EXPECT_EQ(hits, 1000);
}

// A thin cylinder 10^4 away: the discriminant keeps its digits (the textbook
// k^2 - a c form cancels to noise here).
TEST(Precision, ThinCylinderFarAway) {
    k::CylinderShape c{glm::vec3(10000, -0.5f, 0), glm::vec3(0, 1, 0), 1.0f, 0.01f, true};
    int hits = 0;
    for (int i = -20; i <= 20; ++i) {
        float offset = 0.0095f * float(i) / 20.0f;  // inside the radius, short of grazing
        Result r = cast(ray({0, 0, offset}, {1, 0, 0}), c);
        if (!r.found) continue;
        ++hits;
        double expected = 10000.0 - std::sqrt(0.01 * 0.01 - double(offset) * offset);
        EXPECT_NEAR(r.hit.t, expected, 2e-3);
    }
    EXPECT_EQ(hits, 41);
}

}  // namespace
