// The CPU backend (src/cpu) on scenes whose pixels can be worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>

#include "cpu/cpu_renderer.h"
#include "test_scenes.h"

namespace {

using namespace cylcast;
using cylcast::test::cylinder;
using cylcast::test::empty_scene;

Frame render_cpu(const Scene &scene, unsigned threads = 2) {
    return CpuRenderer(threads).render(prepare_scene(scene));
}

const kernel::PixelOut &at(const Frame &f, unsigned x, unsigned y) {
    return f.pixels[std::size_t(y) * f.width + x];
}

TEST(CpuRenderer, EmptySceneIsBackground) {
    Scene s = empty_scene(7, 5);
    s.background = {0.25f, 0.5f, 1};
    Frame f = render_cpu(s);
    ASSERT_EQ(f.pixels.size(), 35u);
    for (const kernel::PixelOut &p : f.pixels) {
        EXPECT_EQ(p.id, 0u);
        EXPECT_EQ(p.color, s.background);
        EXPECT_TRUE(std::isinf(p.depth));
        EXPECT_EQ(p.normal, glm::vec3(0));
    }
}

// A vertical cylinder straight ahead, lit from the camera: the centre pixel sees
// the side head-on at distance 10 - r, with N.L = 1.
TEST(CpuRenderer, HeadOnCentrePixel) {
    Scene s = empty_scene(65, 65);
    s.ambient = 0.25f;
    s.lights = {{{0, 0, -1}, {0.5f, 0.5f, 0.5f}}};
    s.cylinders = {cylinder({0, -1, 0}, {0, 1, 0}, 1.0f)};
    Frame f = render_cpu(s);
    const kernel::PixelOut &c = at(f, 32, 32);
    EXPECT_EQ(c.id, 1u);
    EXPECT_NEAR(c.depth, 9.0f, 1e-5f);
    EXPECT_NEAR(c.normal.z, 1.0f, 1e-6f);
    glm::vec3 albedo = s.cylinders[0].color;
    EXPECT_NEAR(c.color.r, albedo.r * (0.25f + 0.5f), 1e-5f);
    EXPECT_NEAR(c.color.g, albedo.g * (0.25f + 0.5f), 1e-5f);
    EXPECT_EQ(at(f, 0, 0).id, 0u);  // fov 45 at distance 10 spans +-4.1: the corners miss
}

// A bar above a ground disc, lit from straight above; the camera looks at the
// origin, under the bar, from in front of it.
TEST(CpuRenderer, ShadowOnTheGround) {
    Scene s = empty_scene(65, 65);
    s.camera.eye = {0, 5, 5};
    s.ambient = 0.2f;
    s.lights = {{{0, -1, 0}, {1, 1, 1}}};
    glm::vec3 ground_color(0.5f, 0.5f, 0.5f);
    s.cylinders = {cylinder({0, -0.1f, 0}, {0, 0, 0}, 20, true, ground_color),
                   cylinder({-3, 1, 0}, {3, 1, 0}, 0.2f)};
    Frame shadowed = render_cpu(s);
    const kernel::PixelOut &c = at(shadowed, 32, 32);
    ASSERT_EQ(c.id, 1u);
    EXPECT_NEAR(c.color.r, 0.5f * 0.2f, 1e-6f);

    s.shadows = false;
    Frame lit = render_cpu(s);
    EXPECT_NEAR(at(lit, 32, 32).color.r, 0.5f * (0.2f + 1.0f), 1e-6f);
}

// Every pixel of a lone cylinder that faces the light gets all of it: the shadow
// ray never hits the surface it starts from (no acne), capped or open.
TEST(CpuRenderer, NoSelfShadowAcne) {
    for (bool caps : {true, false}) {
        Scene s = empty_scene(96, 96);
        s.camera.eye = {3, 4, 9};
        s.ambient = 0.1f;
        glm::vec3 light_dir = glm::normalize(glm::vec3(-1, -0.5f, -0.3f));
        s.lights = {{light_dir, {1, 1, 1}}};
        s.cylinders = {cylinder({0, -2, 0}, {0.5f, 2, 0.3f}, 1.3f, caps, {1, 1, 1})};
        DeviceScene device = prepare_scene(s);
        Frame f = CpuRenderer(2).render(device);
        int lit_pixels = 0, wrongly_dark = 0;
        for (std::size_t i = 0; i < f.pixels.size(); ++i) {
            const kernel::PixelOut &p = f.pixels[i];
            if (p.id == 0) continue;
            kernel::Ray view = kernel::camera_ray(device.frame.camera, unsigned(i % 96), unsigned(i / 96), 0.5f, 0.5f);
            if (glm::dot(view.dir, p.normal) > 0) continue;  // the inside of the tube
            float facing = glm::dot(p.normal, -light_dir);
            if (facing < 1e-3f) continue;  // facing away from the light
            if (p.color.r < 0.1f + 0.9f * facing) {
                ++wrongly_dark;
            } else {
                ++lit_pixels;
            }
        }
        EXPECT_GT(lit_pixels, 500) << "caps " << caps;
        EXPECT_EQ(wrongly_dark, 0) << "caps " << caps;
    }
}

TEST(CpuRenderer, SameBitsWithAnyThreadCount) {
    Scene s = test::random_scene(300, 30, 61, 47, 7);
    s.image.spp = 4;
    Frame one = render_cpu(s, 1);
    for (unsigned threads : {2u, 3u, 8u}) {
        Frame many = render_cpu(s, threads);
        ASSERT_EQ(std::memcmp(one.pixels.data(), many.pixels.data(), one.pixels.size() * sizeof(kernel::PixelOut)), 0)
            << threads << " threads";
    }
}

// With four samples the colour averages four rays, while the id comes from the
// pixel centre: on a uniform background both are exact.
TEST(CpuRenderer, MultisamplingAverages) {
    Scene s = empty_scene(9, 9);
    s.image.spp = 4;
    s.background = {0.5f, 0.25f, 0.125f};
    s.ambient = 1;
    s.cylinders = {cylinder({0, -1, 0}, {0, 1, 0}, 1.0f, true, {0.5f, 0.5f, 0.5f})};
    s.camera.fov_degrees = 10;  // the cylinder fills the view
    Frame f = render_cpu(s);
    for (const kernel::PixelOut &p : f.pixels) {
        EXPECT_EQ(p.id, 1u);
        EXPECT_EQ(p.color, glm::vec3(0.5f));
    }
}

}  // namespace
