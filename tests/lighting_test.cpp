// What makes a figure readable (src/kernel/lighting.h, src/kernel/occlusion.h and
// their scene keys): ambient occlusion, point lights, highlights, fog and a
// transparent background, each bit for bit the same on both backends, and each
// doing what it says where a reader would look.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "cpu/cpu_renderer.h"
#include "image/image.h"
#include "image/image_file.h"
#include "scene/scene_file.h"
#include "scene/scene_writer.h"
#include "test_scenes.h"
#include "util/error.h"
#include "vulkan/vulkan_renderer.h"

namespace {

using namespace cylcast;
namespace fs = std::filesystem;

std::size_t differing(const Frame &a, const Frame &b) {
    std::size_t count = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i)
        count += std::memcmp(&a.pixels[i], &b.pixels[i], sizeof(kernel::PixelOut)) != 0;
    return count;
}

VulkanRenderer validated_vulkan() {
    VulkanOptions o;
    o.validate = true;
    return VulkanRenderer(o);
}

// The CPU's frame, after checking that Vulkan's, one CPU thread's, and each backend's
// frame rendered as two bands are the very same bytes.
Frame expect_identical_everywhere(const Scene &scene) {
    DeviceScene device = prepare_scene(scene);
    Frame cpu = CpuRenderer(2).render(device);
    EXPECT_EQ(differing(cpu, CpuRenderer(1).render(device)), 0u);
    VulkanRenderer vulkan = validated_vulkan();
    EXPECT_EQ(differing(cpu, vulkan.render(device)), 0u);
    const unsigned split = device.height() / 3;
    for (Renderer *r : {static_cast<Renderer *>(&vulkan), static_cast<Renderer *>(nullptr)}) {
        CpuRenderer banded_cpu(2);
        Renderer &renderer = r != nullptr ? *r : banded_cpu;
        if (r == nullptr) banded_cpu.set_scene(device);
        Frame top = renderer.render_rows({0, split});
        Frame bottom = renderer.render_rows({split, device.height() - split});
        EXPECT_EQ(std::memcmp(top.pixels.data(), cpu.pixels.data(), top.pixels.size() * sizeof(kernel::PixelOut)), 0);
        EXPECT_EQ(std::memcmp(bottom.pixels.data(), cpu.pixels.data() + top.pixels.size(),
                              bottom.pixels.size() * sizeof(kernel::PixelOut)), 0);
    }
    EXPECT_EQ(validation_message_count(), 0u);
    return cpu;
}

Frame cpu_frame(const Scene &scene) {
    return CpuRenderer(2).render(prepare_scene(scene));
}

glm::vec3 color_at(const Frame &f, unsigned x, unsigned y) {
    return f.pixels[std::size_t(y) * f.width + x].color;
}

// The figure settings, one at a time and all together.
enum class Feature { occlusion, point_light, falloff, specular, fog, auto_fog, transparent, count };

void add(Scene &s, Feature feature) {
    switch (feature) {
    case Feature::occlusion: s.occlusion = {8, 1.5f}; break;
    case Feature::point_light: s.lights.push_back({.color = {0.6f, 0.6f, 0.6f}, .positional = true, .position = {0, 0, 8}}); break;
    case Feature::falloff:
        s.lights.push_back({.color = {20, 20, 20}, .positional = true, .position = {2, 3, 7}, .falloff = Falloff::inverse_square});
        break;
    case Feature::specular:
        s.material = {0.6f, 24};
        for (std::size_t i = 0; i < s.cylinders.size(); i += 3) s.cylinders[i].specular = float(i % 7) * 0.25f;
        break;
    case Feature::fog: s.fog = {.enabled = true, .start = 24, .end = 36}; break;
    case Feature::auto_fog: s.fog = {.enabled = true, .automatic = true, .has_color = true, .color = {0.2f, 0.3f, 0.9f}}; break;
    case Feature::transparent: s.transparent = true; break;
    case Feature::count: break;
    }
}

TEST(Figure, EachSettingAloneAndAllTogetherGiveTheSameBytesEverywhere) {
    for (int spp : {1, 4}) {
        Scene base = test::random_scene(1500, 60, 40, 30, 31);
        base.image.spp = spp;
        base.background = {0.9f, 0.9f, 0.8f};
        const Frame plain = cpu_frame(base);
        Scene all = base;
        for (int f = 0; f < int(Feature::count); ++f) {
            Scene s = base;
            add(s, Feature(f));
            add(all, Feature(f));
            EXPECT_GT(differing(expect_identical_everywhere(s), plain), 0u) << "feature " << f << " changed nothing";
        }
        expect_identical_everywhere(all);
    }
}

// One renderer for scenes with different features: its pipeline is specialized anew
// for each (vulkan_renderer.cpp: specialize_for), and each frame is the CPU's.
TEST(Figure, OneVulkanRendererFollowsEachScenesFeatures) {
    VulkanRenderer vulkan = validated_vulkan();
    Scene plain = test::random_scene(400, 40, 32, 24, 36);
    for (int f : {-1, int(Feature::occlusion), int(Feature::specular), -1, int(Feature::falloff), int(Feature::fog)}) {
        Scene s = plain;
        if (f >= 0) add(s, Feature(f));
        DeviceScene device = prepare_scene(s);
        EXPECT_EQ(differing(vulkan.render(device), CpuRenderer(2).render(device)), 0u) << "feature " << f;
    }
    EXPECT_EQ(validation_message_count(), 0u);
}

// Identical cylinders defeat the hierarchy, so each occlusion ray's walk visits every
// node and outlasts a dispatch's loop budget: its tasks are stored and resumed
// (layout.h: MAX_STEP_BUDGET) and must still give the CPU's bytes.
TEST(AmbientOcclusion, RaysLongerThanADispatchAreResumed) {
    Scene s = test::empty_scene(8, 6);
    s.camera.fov_degrees = 20;
    s.lights = {{{0.3f, -1, -0.5f}, {1, 1, 1}}};
    s.cylinders.assign(30000, test::cylinder({-1, -1, 0}, {1, 1, 0}, 1.5f));
    s.cylinders.push_back(test::cylinder({-1, -1, 2}, {1, 1, 2}, 0.2f));  // in front: it occludes
    s.occlusion = {4, 5};
    DeviceScene scene = prepare_scene(s);
    VulkanRenderer vulkan = validated_vulkan();
    const Frame gpu = vulkan.render(scene);
    EXPECT_GT(vulkan.timings().submissions, 4u);
    EXPECT_EQ(differing(gpu, CpuRenderer(2).render(scene)), 0u);
    EXPECT_EQ(validation_message_count(), 0u);
}

// Seen from straight above, orthographically: a floor (the top cap of a wide, flat
// cylinder at y = 0) with a log of radius 0.5 lying along x at z = 0. No lights, an
// ambient of 1 and a white albedo: a pixel's colour is the share of open rays.
Scene floor_with_a_log(bool occlusion) {
    Scene s = test::empty_scene(100, 100);
    s.camera = {.eye = {0, 10, 0}, .target = {0, 0, 0}, .up = {0, 0, -1}, .projection = Projection::orthographic,
                .height = 10};
    s.ambient = 1;
    s.cylinders = {test::cylinder({0, -1, 0}, {0, 0, 0}, 50, true, {1, 1, 1}),
                   test::cylinder({-3, 0.5f, 0}, {3, 0.5f, 0}, 0.5f, true, {1, 1, 1})};
    if (occlusion) s.occlusion = {64, 2};
    return s;
}

TEST(AmbientOcclusion, DarkensTheFloorBesideALogAndNowhereFarFromIt) {
    const Frame occluded = cpu_frame(floor_with_a_log(true));
    const Frame open = cpu_frame(floor_with_a_log(false));
    // Pixel (50, 56) is the floor 0.65 from the log's axis, below its flank; row 95 is
    // 4.5 away, beyond the reach of 2.
    const glm::vec3 beside = color_at(occluded, 50, 56), far = color_at(occluded, 50, 95);
    EXPECT_LT(beside.x, 0.8f);
    EXPECT_GT(beside.x, 0.0f);
    const glm::vec3 far_without = color_at(open, 50, 95);
    EXPECT_EQ(std::memcmp(&far, &far_without, sizeof far), 0) << far.x;
    EXPECT_EQ(far, glm::vec3(1)) << "an unoccluded surface gets the plain ambient exactly";
    // The log's top sees the open sky: nothing above it occludes.
    EXPECT_EQ(color_at(occluded, 50, 50), color_at(open, 50, 50));
}

// Two upright cylinders at x = -2 and x = 2 with a point light between them, seen
// orthographically from +z, 0.1 a pixel; no ambient light.
TEST(PointLights, LightTheSidesFacingThemAndNotTheFarSides) {
    Scene s = test::empty_scene(80, 40);
    s.camera = {.eye = {0, 0, 10}, .target = {0, 0, 0}, .projection = Projection::orthographic, .height = 4};
    s.ambient = 0;
    s.cylinders = {test::cylinder({-2, -2, 0}, {-2, 2, 0}, 0.5f), test::cylinder({2, -2, 0}, {2, 2, 0}, 0.5f)};
    for (Falloff falloff : {Falloff::none, Falloff::inverse_square}) {
        s.lights = {{.positional = true, .position = {0, 0, 0}, .falloff = falloff}};
        const Frame f = expect_identical_everywhere(s);
        // x = -1.65 and 1.65 face the light; -2.35 and 2.35 face away from it.
        EXPECT_GT(color_at(f, 23, 20).x, 0.0f);
        EXPECT_GT(color_at(f, 56, 20).x, 0.0f);
        EXPECT_EQ(color_at(f, 16, 20), glm::vec3(0));
        EXPECT_EQ(color_at(f, 63, 20), glm::vec3(0));
        EXPECT_NEAR(color_at(f, 23, 20).x, color_at(f, 56, 20).x, 1e-4f) << "the scene is symmetric";
    }
    // The fall-off: 1 / d^2 with d > 1.5 on the lit side, so dimmer than without it.
    s.lights = {{.positional = true, .position = {0, 0, 0}}};
    const float without = color_at(cpu_frame(s), 23, 20).x;
    s.lights[0].falloff = Falloff::inverse_square;
    EXPECT_LT(color_at(cpu_frame(s), 23, 20).x, without);
}

// A point light's shadow stops at the light: a cylinder behind the light does not
// shade what the light falls on.
TEST(PointLights, ACylinderBeyondTheLightCastsNoShadow) {
    Scene s = test::empty_scene(40, 40);
    s.camera = {.eye = {0, 0, 10}, .target = {0, 0, 0}, .projection = Projection::orthographic, .height = 4};
    s.ambient = 0;
    s.cylinders = {test::cylinder({0, -2, -1}, {0, 2, -1}, 0.5f)};
    s.lights = {{.positional = true, .position = {0, 0, 3}}};
    const Frame lit = cpu_frame(s);
    s.cylinders.push_back(test::cylinder({-3, -3, 5}, {3, 3, 5}, 0.2f));  // behind the light, in line with it
    s.camera.eye = {0, 0, 4.5f};  // in front of the new one: the view is unchanged
    const Frame with_far_one = cpu_frame(s);
    EXPECT_EQ(color_at(lit, 20, 20), color_at(with_far_one, 20, 20));
    EXPECT_GT(color_at(lit, 20, 20).x, 0.5f);
}

// Two cylinders, one 6 from the eye and one 30, with fog from 10 to 20.
TEST(Fog, MovesAFarCylinderToTheFogsColourAndLeavesANearOneAlone) {
    Scene s = test::empty_scene(60, 20);
    s.camera.fov_degrees = 30;
    s.background = {0.1f, 0.2f, 0.9f};
    s.lights = {{{0, 0, -1}, {1, 1, 1}}};
    s.cylinders = {test::cylinder({-1.5f, -1, 4}, {-1.5f, 1, 4}, 0.5f), test::cylinder({5, -5, -20}, {5, 5, -20}, 2)};
    const Frame clear = cpu_frame(s);
    s.fog = {.enabled = true, .start = 10, .end = 20};
    const Frame fogged = cpu_frame(s);
    // The near one at column 20 of row 10, the far one at column 36.
    ASSERT_EQ(clear.pixels[10 * 60 + 20].id, 1u);
    ASSERT_EQ(clear.pixels[10 * 60 + 36].id, 2u);
    EXPECT_EQ(color_at(fogged, 20, 10), color_at(clear, 20, 10));
    EXPECT_NE(color_at(clear, 36, 10), s.background);
    EXPECT_EQ(color_at(fogged, 36, 10), s.background);
    // Halfway into the fog, halfway to its colour.
    s.fog = {.enabled = true, .start = 0, .end = 2 * clear.pixels[10 * 60 + 36].depth};
    const glm::vec3 half = color_at(cpu_frame(s), 36, 10), was = color_at(clear, 36, 10);
    EXPECT_NEAR(half.z, (was.z + s.background.z) / 2, 1e-5);
}

TEST(TransparentBackground, AlphaIsEachPixelsCoverage) {
    Scene s = test::empty_scene(40, 30);
    s.image.spp = 4;
    s.transparent = true;
    s.background = {1, 0, 0};  // not seen
    s.lights = {{{0, 0, -1}, {1, 1, 1}}};
    s.cylinders = {test::cylinder({-2, -2, 0}, {2, 2, 0}, 0.7f)};
    const Frame f = expect_identical_everywhere(s);
    Image image = aov_image(f, Aov::color, true);
    ASSERT_EQ(image.channels, 4u);
    std::size_t partial = 0;
    for (std::size_t i = 0; i < image.pixel_count(); ++i) {
        const float p[4] = {image.sample(i, 0), image.sample(i, 1), image.sample(i, 2), image.sample(i, 3)};
        const unsigned coverage = f.pixels[i].coverage;
        EXPECT_EQ(p[3], float((coverage * 255 + 2) / 4)) << i;  // 255 coverage / 4, rounded
        if (coverage == 0) {
            EXPECT_EQ(p[0] + p[1] + p[2], 0.0f) << "no background colour leaks in";
        }
        partial += coverage > 0 && coverage < 4;
    }
    EXPECT_GT(partial, 0u);
    EXPECT_EQ(image.sample(0, 3), 0.0f);
    EXPECT_EQ(image.sample(15 * 40 + 20, 3), 255.0f);
    // Written as RGBA; PFM, which has no alpha, is refused.
    const fs::path dir = fs::path(testing::TempDir()) / "cylcast_transparent";
    fs::create_directories(dir);
    write_image(dir / "t.png", image);
    EXPECT_EQ(read_image(dir / "t.png").channels, 4u);
    EXPECT_THROW(write_image(dir / "t.pfm", aov_image(f, Aov::color, false)), InputError);
    fs::remove_all(dir);
}

TEST(Specular, HighlightsFollowTheMaterialAndEachCylindersOwnWeight) {
    Scene s = test::random_scene(300, 30, 40, 30, 33);
    const Frame matte = cpu_frame(s);
    s.material = {0, 50};
    EXPECT_EQ(differing(cpu_frame(s), matte), 0u) << "a weight of 0 adds nothing";
    s.material = {0.8f, 50};
    for (CylinderDesc &c : s.cylinders) c.specular = 0;
    EXPECT_EQ(differing(cpu_frame(s), matte), 0u) << "every cylinder's own 0 overrides the scene's";
    for (CylinderDesc &c : s.cylinders) c.specular = -1;
    const Frame shiny = cpu_frame(s);
    std::size_t brighter = 0;
    for (std::size_t i = 0; i < shiny.pixels.size(); ++i) {
        EXPECT_GE(shiny.pixels[i].color.x, matte.pixels[i].color.x);
        brighter += shiny.pixels[i].color.x > matte.pixels[i].color.x;
    }
    EXPECT_GT(brighter, 0u);
}

TEST(Specular, AtMost128WeightsAScene) {
    Scene s = test::random_scene(200, 20, 8, 6, 34);
    for (std::size_t i = 0; i < s.cylinders.size(); ++i) s.cylinders[i].specular = float(i) / 1000;
    try {
        prepare_scene(s);
        ADD_FAILURE() << "accepted";
    } catch (const InputError &e) {
        EXPECT_EQ(std::string(e.what()), "cylinders[128].specular: a scene may use at most 128 specular weights, the "
                                         "material's included; this cylinder's 0.128 is one more");
    }
    s.cylinders.resize(128);
    EXPECT_NO_THROW(prepare_scene(s));
}

// The scene file's loader refuses what the table cannot hold, before any render.
TEST(Specular, TheLoaderRefusesA129thWeight) {
    std::string cylinders;
    for (int i = 0; i < 129; ++i) {
        cylinders += std::string(i ? "," : "") + R"({"base": [0, 0, 0], "top": [0, 1, 0], "radius": 1, "specular": )" +
                     std::to_string(i + 1) + "}";
    }
    try {
        parse_scene(R"({"cylinders": [)" + cylinders + "]}", "s.json");
        ADD_FAILURE() << "accepted";
    } catch (const InputError &e) {
        EXPECT_EQ(std::string(e.what()), "s.json: cylinders[127].specular: a scene may use at most 128 specular "
                                         "weights, the material's included; this cylinder's 128 is one more");
    }
}

std::string error_of(const std::string &json) {
    try {
        parse_scene(json, "s.json");
    } catch (const InputError &e) {
        return e.what();
    }
    return "(accepted)";
}

std::string scene_with(const std::string &keys, const std::string &light = R"({"direction": [0, -1, 0]})") {
    return R"({"lights": [)" + light + "], " + keys + (keys.empty() ? "" : ", ") +
           R"("cylinders": [{"base": [0, 0, 0], "top": [0, 1, 0], "radius": 1}]})";
}

TEST(FigureKeys, BadValuesNameTheFieldAndTheValue) {
    EXPECT_EQ(error_of(scene_with(R"("ambient_occlusion": {"samples": 0})")),
              "s.json: ambient_occlusion.samples must be in 1..1024, got 0");
    EXPECT_EQ(error_of(scene_with(R"("ambient_occlusion": {"samples": 4, "distance": -1})")),
              "s.json: ambient_occlusion.distance must be > 0, got -1");
    EXPECT_EQ(error_of(scene_with(R"("ambient_occlusion": {"distance": 1})")),
              "s.json: ambient_occlusion.samples is missing");
    EXPECT_EQ(error_of(scene_with(R"("fog": {"start": 5, "end": 2})")), "s.json: fog.start must be <= fog.end (2), got 5");
    EXPECT_EQ(error_of(scene_with(R"("fog": {"start": 5})")), "s.json: fog.end is missing");
    EXPECT_EQ(error_of(scene_with(R"("fog": "yes")")), "s.json: fog must be an object, got \"yes\"");
    EXPECT_EQ(error_of(scene_with(R"("material": {"shininess": 0})")),
              "s.json: material.shininess must be in 1..4096, got 0");
    EXPECT_EQ(error_of(scene_with(R"("material": {"specular": -0.5})")), "s.json: material.specular must be >= 0, got -0.5");
    EXPECT_EQ(error_of(scene_with(R"("background": "clear")")),
              "s.json: background must be an array of 3 numbers or \"transparent\", got \"clear\"");
    EXPECT_EQ(error_of(scene_with("", R"({"position": [0, 1, 0], "falloff": "linear"})")),
              "s.json: lights[0].falloff must be \"none\" or \"inverse_square\", got \"linear\"");
    EXPECT_EQ(error_of(scene_with("", R"({"direction": [0, 1, 0], "falloff": "inverse_square"})")),
              "s.json: lights[0].falloff is for a point light (one with a position) only, got \"inverse_square\"");
    EXPECT_EQ(error_of(scene_with("", R"({"direction": [0, 1, 0], "position": [1, 2, 3]})")),
              "s.json: lights[0].position and direction exclude each other: a light is a point or has a direction, got [1,2,3]");
    EXPECT_EQ(error_of(R"({"cylinders": [{"base": [0, 0, 0], "top": [0, 1, 0], "radius": 1, "specular": "high"}]})"),
              "s.json: cylinders[0].specular must be a number, got \"high\"");
}

TEST(FigureKeys, ShorthandsAndDefaults) {
    Scene s = parse_scene(scene_with(R"("ambient_occlusion": true, "fog": true)"), "s.json");
    EXPECT_EQ(s.occlusion.samples, kDefaultOcclusionSamples);
    EXPECT_EQ(s.occlusion.distance, 0.0f);
    EXPECT_TRUE(s.fog.enabled && s.fog.automatic);
    s = parse_scene(scene_with(R"("ambient_occlusion": false, "fog": false)"), "s.json");
    EXPECT_EQ(s.occlusion.samples, 0);
    EXPECT_FALSE(s.fog.enabled);
    s = parse_scene(scene_with(R"("background": "transparent")"), "s.json");
    EXPECT_TRUE(s.transparent);
}

// convert writes every figure key so that reading it back renders the same bytes.
TEST(FigureKeys, WrittenSceneRendersTheSameBytes) {
    Scene s = test::random_scene(100, 10, 24, 18, 35);
    for (int f = 0; f < int(Feature::count); ++f) add(s, Feature(f));
    s.lights[0].space = LightSpace::camera;
    s.lights.push_back({.space = LightSpace::camera, .positional = true, .position = {1, 1, 1}});
    const Scene back = parse_scene(scene_json(s), "written.json");
    EXPECT_EQ(differing(cpu_frame(back), cpu_frame(s)), 0u);
    EXPECT_EQ(scene_json(back), scene_json(s));
}

}  // namespace
