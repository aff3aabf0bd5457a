// Framing, orthographic views, orbits and camera-space lights (scene/framing.h,
// render/frame_setup.h), checked by projecting the cylinders and by rendering.
#include <gtest/gtest.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>
#include <random>

#include "cpu/cpu_renderer.h"
#include "import/import.h"
#include "scene/framing.h"
#include "test_scenes.h"
#include "util/error.h"

namespace {

using namespace cylcast;
using cylcast::test::cylinder;
using cylcast::test::empty_scene;

// Where `p` falls in the image, in [-1, 1]^2 when inside, with its depth in front of
// the eye (or of the orthographic image plane): worked out from the camera alone.
struct Projected {
    double x, y, depth;
};

Projected project(const CameraDesc &c, const ImageDesc &image, glm::dvec3 p) {
    const glm::dvec3 eye(c.eye), forward = glm::normalize(glm::dvec3(c.target) - eye);
    const glm::dvec3 right = glm::normalize(glm::cross(forward, glm::dvec3(c.up)));
    const glm::dvec3 up = glm::cross(right, forward), d = p - eye;
    const double aspect = double(image.width) / image.height, depth = glm::dot(d, forward);
    const double half = c.projection == Projection::orthographic
                            ? c.height / 2.0
                            : depth * std::tan(double(c.fov_degrees) * std::numbers::pi / 360);
    return {glm::dot(d, right) / (half * aspect), glm::dot(d, up) / half, depth};
}

// Points on both rims of every cylinder, its ends, and the balls of its round ends:
// what a cylinder's outline is made of.
std::vector<glm::dvec3> outline_points(const CylinderDesc &c) {
    const glm::dvec3 base(c.base), top(c.top);
    const glm::dvec3 axis = c.sphere() ? glm::dvec3(0, 0, 1) : glm::normalize(top - base);  // a sphere: any axis
    const glm::dvec3 helper = std::abs(axis.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 u = glm::normalize(glm::cross(axis, helper)), v = glm::cross(axis, u);
    std::vector<glm::dvec3> points{base, top};
    for (int k = 0; k < 16; ++k) {
        const double a = 2 * std::numbers::pi * k / 16;
        const glm::dvec3 rim = std::cos(a) * u + std::sin(a) * v;
        points.push_back(base + double(c.radius) * rim);
        points.push_back(top + double(c.radius_at_top()) * rim);
        // A round end's ball: its points off the rim, on both sides.
        for (double side : {-1.0, 1.0}) {
            if (c.ends.base == End::round) points.push_back(base + double(c.radius) * (side * axis * 0.7 + rim * 0.7));
            if (c.ends.top == End::round) points.push_back(top + double(c.radius_at_top()) * (side * axis * 0.7 + rim * 0.7));
        }
    }
    for (double side : {-1.0, 1.0}) {
        if (c.ends.base == End::round) points.push_back(base + side * double(c.radius) * axis);
        if (c.ends.top == End::round) points.push_back(top + side * double(c.radius_at_top()) * axis);
    }
    return points;
}

Scene unframed(Scene s) {
    s.has_camera = false;
    return s;
}

// Framed from any view, either projection and any aspect, every cylinder lies in the
// image and in front of the camera.
TEST(Framing, PutsEveryCylinderInsideTheImage) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> angle(-80, 80);
    for (int trial = 0; trial < 24; ++trial) {
        Scene s = unframed(test::random_scene(300, 20, trial % 3 == 0 ? 90 : 160, trial % 3 == 0 ? 160 : 90, trial));
        for (CylinderDesc &c : s.cylinders) c.base += glm::vec3(1000, -50, 20) * float(trial % 2);  // off the origin
        ViewOptions view{.orthographic = trial % 4 >= 2, .view = glm::dvec2(angle(rng) * 2, angle(rng))};
        frame_scene(s, view);
        ASSERT_TRUE(s.has_camera);
        for (const CylinderDesc &c : s.cylinders) {
            for (const glm::dvec3 &p : outline_points(c)) {
                const Projected at = project(s.camera, s.image, p);
                EXPECT_GT(at.depth, 0) << "trial " << trial;
                EXPECT_LT(std::abs(at.x), 1.0) << "trial " << trial;
                EXPECT_LT(std::abs(at.y), 1.0) << "trial " << trial;
            }
        }
    }
}

// The share of the image's width and of its height the cylinders' outlines span,
// and whether they all lie inside it.
struct Extent {
    double width, height;
    bool inside;
    double limiting() const { return std::max(width, height); }
};

Extent extent(const CameraDesc &camera, const ImageDesc &image, const LargeVector<CylinderDesc> &cylinders) {
    double lo_x = INFINITY, hi_x = -INFINITY, lo_y = INFINITY, hi_y = -INFINITY;
    bool inside = true;
    for (const CylinderDesc &c : cylinders) {
        for (const glm::dvec3 &p : outline_points(c)) {
            const Projected at = project(camera, image, p);
            lo_x = std::min(lo_x, at.x), hi_x = std::max(hi_x, at.x);
            lo_y = std::min(lo_y, at.y), hi_y = std::max(hi_y, at.y);
            inside = inside && at.depth > 0 && std::abs(at.x) < 1 && std::abs(at.y) < 1;
        }
    }
    return {(hi_x - lo_x) / 2, (hi_y - lo_y) / 2, inside};
}

// Long fibres along z, seen end-on from +z: a small blob for a bounding sphere.
Scene fibres() {
    Scene s = empty_scene(160, 120);
    s.has_camera = false;
    std::mt19937 rng(60);
    std::uniform_real_distribution<float> across(-5, 5), lean(-1, 1);
    for (int k = 0; k < 60; ++k) {
        const glm::vec3 base(across(rng), across(rng), -50);
        s.cylinders.push_back(cylinder(base, base + glm::vec3(lean(rng), lean(rng), 100), 0.2f));
    }
    return s;
}

std::vector<std::pair<std::string, Scene>> framed_scenes() {
    std::vector<std::pair<std::string, Scene>> out{{"fibres", fibres()},
                                                   {"random", unframed(test::random_scene(300, 20, 120, 90, 3))}};
    const std::filesystem::path scenes = std::filesystem::path(CYLCAST_SOURCE_DIR) / "scenes";
    for (const char *name : {"pipes.csv", "neuron.swc", "ethanol.pdb"}) out.push_back({name, load_input(scenes / name, {})});
    return out;
}

// Framed from any view, either projection, landscape or portrait, the cylinders fill
// at least 85% of the limiting side with the default margin, and lie inside the image.
TEST(Framing, FillsTheLimitingSideOfTheImage) {
    const std::vector<glm::dvec2> views{{0, 0}, {90, 0}, {30, 40}, {-120, -30}, {200, 75}};
    for (auto &[name, scene] : framed_scenes()) {
        ASSERT_FALSE(scene.has_camera) << name;
        for (const ImageDesc image : {ImageDesc{160, 120, 1}, ImageDesc{90, 200, 1}}) {
            scene.image = image;
            for (const bool orthographic : {false, true}) {
                for (const glm::dvec2 &view : views) {
                    const CameraDesc camera = view_camera(scene, scene.cylinders, {.orthographic = orthographic}, view);
                    const Extent e = extent(camera, image, scene.cylinders);
                    const std::string what = name + " " + std::to_string(image.width) + "x" +
                                             std::to_string(image.height) + (orthographic ? " orthographic" : "") +
                                             " view " + std::to_string(view.x) + "," + std::to_string(view.y);
                    EXPECT_TRUE(e.inside) << what;
                    EXPECT_GE(e.limiting(), 0.85) << what << ": " << e.width << " by " << e.height;
                    EXPECT_LE(e.limiting(), 0.9 + 1e-6) << what;  // the default margin, 5% a side
                }
            }
        }
    }
}

// --margin: the subject fills 1 - 2 * margin of the limiting side, or less for the
// rims the ends' spheres overhang; out of [0, 0.5) it is refused by name.
TEST(Framing, MarginSetsTheFill) {
    Scene s = fibres();
    for (const double margin : {0.0, 0.2, 0.4}) {
        for (const bool orthographic : {false, true}) {
            const CameraDesc camera = view_camera(s, s.cylinders, {.orthographic = orthographic, .margin = margin}, {0, 0});
            const Extent e = extent(camera, s.image, s.cylinders);
            EXPECT_NEAR(e.limiting(), 1 - 2 * margin, 0.03) << margin << (orthographic ? " orthographic" : "");
            EXPECT_LE(e.limiting(), 1 - 2 * margin + 1e-6) << margin;
        }
    }
    for (const double margin : {-0.1, 0.5, double(NAN)}) {
        try {
            check_margin(margin);
            ADD_FAILURE() << margin;
        } catch (const InputError &e) {
            EXPECT_EQ(std::string(e.what()), "--margin must be at least 0 and less than 0.5 (a share of the image on "
                                             "each side), got " + std::string(margin == 0.5 ? "0.5" : margin < 0 ? "-0.1" : "nan"));
        }
    }
}

// A scene's own camera is kept: the margin and the fit are only for framed scenes.
TEST(Framing, SceneCameraIsKept) {
    Scene s = test::random_scene(50, 5, 64, 48, 4);
    ASSERT_TRUE(s.has_camera);
    const CameraDesc camera = view_camera(s, s.cylinders, {.margin = 0.3}, {0, 0});
    EXPECT_EQ(camera.eye, s.camera.eye);
    EXPECT_EQ(camera.target, s.camera.target);
    EXPECT_EQ(camera.fov_degrees, s.camera.fov_degrees);
}

// Rendered, a framed scene fills at least 85% of the limiting side, no hit pixel on
// the image's border.
TEST(Framing, RenderedSceneHasAMarginAndFillsTheView) {
    for (auto &[name, scene] : framed_scenes()) {
        scene.image = {120, 90, 1};
        const Frame f = CpuRenderer(2).render(prepare_scene(scene));  // framed by prepare_scene
        unsigned lo_x = f.width, hi_x = 0, lo_y = f.height, hi_y = 0;
        for (unsigned y = 0; y < f.height; ++y)
            for (unsigned x = 0; x < f.width; ++x)
                if (f.pixels[std::size_t(y) * f.width + x].id != 0) {
                    lo_x = std::min(lo_x, x), hi_x = std::max(hi_x, x);
                    lo_y = std::min(lo_y, y), hi_y = std::max(hi_y, y);
                }
        EXPECT_GT(lo_y, 0u) << name;
        EXPECT_LT(hi_y, f.height - 1) << name;
        EXPECT_GT(lo_x, 0u) << name;
        EXPECT_LT(hi_x, f.width - 1) << name;
        const double fill = std::max(double(hi_x - lo_x + 1) / f.width, double(hi_y - lo_y + 1) / f.height);
        EXPECT_GE(fill, 0.85) << name;
    }
}

// Looked at end-on and orthographically, a capped cylinder of radius r covers pi r^2
// of the view, whatever its distance.
TEST(Orthographic, EndOnCylinderCoversItsDiscArea) {
    for (float distance : {3.0f, 40.0f}) {
        Scene s = empty_scene(400, 300);
        s.cylinders.push_back(cylinder({0.2f, -0.1f, -1}, {0.2f, -0.1f, 1}, 0.7f));
        s.camera = {.eye = {0.2f, -0.1f, distance}, .target = {0.2f, -0.1f, 0}, .up = {0, 1, 0},
                    .projection = Projection::orthographic, .height = 2.0f};
        const Frame f = CpuRenderer(2).render(prepare_scene(s));
        std::size_t hit = 0;
        for (const kernel::PixelOut &p : f.pixels) hit += p.id != 0;
        const double pixel = 2.0 / 300;  // scene units a pixel, both ways
        EXPECT_NEAR(double(hit) * pixel * pixel, std::numbers::pi * 0.7 * 0.7, 0.01 * std::numbers::pi * 0.49)
            << "distance " << distance;
    }
}

// Parallel rays: the depth of a plane facing the camera is the same at every pixel.
TEST(Orthographic, RaysAreParallel) {
    Scene s = empty_scene(64, 48);
    s.cylinders.push_back(cylinder({0, 0, -3}, {0, 0, 0}, 50));  // its cap faces the camera
    s.camera = {.eye = {0, 0, 4}, .target = {0, 0, 0}, .up = {0, 1, 0}, .projection = Projection::orthographic,
                .height = 10};
    const Frame f = CpuRenderer(2).render(prepare_scene(s));
    for (const kernel::PixelOut &p : f.pixels) {
        ASSERT_NE(p.id, 0u);
        EXPECT_FLOAT_EQ(p.depth, 4.0f);
    }
}

TEST(Orbit, TurnsAboutTheUpAxisAndRaisesTheEye) {
    CameraDesc c;
    c.eye = {1, 2, 13};
    c.target = {1, 2, 3};
    const CameraDesc quarter = orbit(c, 90, 0);
    EXPECT_NEAR(quarter.eye.x, 11, 1e-5);  // from +z, azimuth 90 goes to +x
    EXPECT_NEAR(quarter.eye.y, 2, 1e-5);
    EXPECT_NEAR(quarter.eye.z, 3, 1e-5);
    const CameraDesc raised = orbit(c, 0, 30);
    EXPECT_NEAR(raised.eye.y, 2 + 10 * std::sin(std::numbers::pi / 6), 1e-5);
    EXPECT_NEAR(glm::length(raised.eye - raised.target), 10, 1e-5);
    EXPECT_EQ(raised.up, c.up);  // up stays up
    // A zero orbit is the camera itself, to the bit: frame 0 of a turntable is `render`.
    const CameraDesc same = orbit(c, 0, 0);
    EXPECT_EQ(same.eye, c.eye);
    EXPECT_THROW(orbit(c, 0, 90), InputError);
    EXPECT_THROW(orbit(raised, 0, 60), InputError);  // 30 + 60 reaches the pole
    EXPECT_NO_THROW(orbit(raised, 0, 59));
}

// --orthographic on a camera keeps what is seen at the target's distance.
TEST(Orthographic, FromAPinholeKeepsTheViewAtTheTarget) {
    CameraDesc c;
    c.eye = {0, 0, 10};
    c.fov_degrees = 90;
    const CameraDesc o = orthographic_view(c);
    EXPECT_EQ(o.projection, Projection::orthographic);
    EXPECT_NEAR(o.height, 20, 1e-4);
    EXPECT_EQ(o.eye, c.eye);
}

// A camera-space light turns with the view: (0, 0, -1) travels along the view, so a
// cap facing the camera gets the full light from every view, and a world light does not.
TEST(Lights, CameraSpaceLightsTurnWithTheView) {
    Scene s = empty_scene(16, 16);
    s.cylinders.push_back(cylinder({0, 0, 0}, {0, 0, 0.5f}, 5));
    s.ambient = 0;
    s.shadows = false;
    s.lights = {{{0, 0, -1}, {1, 1, 1}, LightSpace::camera}};
    for (double azimuth : {0.0, 180.0}) {
        Scene view = s;
        view.camera = orbit(s.camera, azimuth, 0);
        const Frame f = CpuRenderer(1).render(prepare_scene(view));
        const kernel::PixelOut &centre = f.pixels[8 * 16 + 8];
        EXPECT_NEAR(centre.color.x, 0.8f, 1e-5) << azimuth;  // albedo 0.8 times a full light
        view.lights[0].space = LightSpace::world;
        const Frame world = CpuRenderer(1).render(prepare_scene(view));
        EXPECT_NEAR(world.pixels[8 * 16 + 8].color.x, azimuth == 0 ? 0.8f : 0.0f, 1e-5) << azimuth;
    }
}

TEST(Framing, EmptySceneLooksAtTheOrigin) {
    Scene s = unframed(empty_scene(10, 10));
    frame_scene(s, {});
    EXPECT_EQ(s.camera.target, glm::vec3(0));
    EXPECT_GT(s.camera.eye.z, 1);
}

}  // namespace
