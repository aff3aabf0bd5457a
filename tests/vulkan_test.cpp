// The Vulkan backend (src/vulkan) under lavapipe with the validation layer: every
// frame must equal the CPU backend's bit for bit, and the layer must stay silent.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <thread>
#include <vector>

#include "cpu/cpu_renderer.h"
#include "scene/framing.h"
#include "test_scenes.h"
#include "util/error.h"
#include "vulkan/vulkan_renderer.h"

namespace {

using namespace cylcast;

VulkanOptions validated() {
    VulkanOptions o;
    o.validate = true;
    return o;
}

// Renders on both backends and expects the very same bytes.
Frame expect_identical(const Scene &scene) {
    DeviceScene device = prepare_scene(scene);
    Frame gpu = VulkanRenderer(validated()).render(device);
    Frame cpu = CpuRenderer(2).render(device);
    EXPECT_EQ(gpu.width, cpu.width);
    EXPECT_EQ(gpu.height, cpu.height);
    std::size_t differing = 0;
    for (std::size_t i = 0; i < cpu.pixels.size(); ++i) {
        differing += std::memcmp(&cpu.pixels[i], &gpu.pixels[i], sizeof(kernel::PixelOut)) != 0;
    }
    EXPECT_EQ(differing, 0u);
    EXPECT_EQ(validation_message_count(), 0u);
    return gpu;
}

std::size_t differing(const Frame &a, const Frame &b) {
    std::size_t count = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i)
        count += std::memcmp(&a.pixels[i], &b.pixels[i], sizeof(kernel::PixelOut)) != 0;
    return count;
}

TEST(VulkanRenderer, OrthographicFramedSceneWithCameraLights) {
    Scene s = test::random_scene(500, 50, 80, 60, 12);
    s.has_camera = false;
    frame_scene(s, {.orthographic = true, .view = glm::dvec2(40, 25)});
    s.lights.push_back({{1, -1, -1}, {0.5f, 0.5f, 0.5f}, LightSpace::camera});
    Frame f = expect_identical(s);
    EXPECT_TRUE(std::any_of(f.pixels.begin(), f.pixels.end(), [](const kernel::PixelOut &p) { return p.id != 0; }));
}

// set_view, as a turntable uses it: each view equals a fresh render of it, on both
// backends, with the cylinders uploaded once.
TEST(VulkanRenderer, NewViewsOfTheSceneSet) {
    Scene s = test::random_scene(300, 30, 64, 48, 13);
    s.has_camera = false;
    s.lights.push_back({{0, 0, -1}, {0.5f, 0.5f, 0.5f}, LightSpace::camera});
    const CameraDesc base = base_camera(s, false);
    float reach = 0;
    for (int k = 0; k < 3; ++k) reach = std::max(reach, ray_origin_reach(orbit(base, 120.0 * k, 10), s.image));
    s.camera = orbit(base, 0, 10);
    s.has_camera = true;
    DeviceScene device = prepare_scene(s, 0, true, reach);
    VulkanRenderer gpu(validated());
    CpuRenderer cpu(2);
    gpu.set_scene(device);
    cpu.set_scene(device);
    Frame first = gpu.render_rows({0, 48});
    for (int k = 1; k < 3; ++k) {
        Scene view = s;
        view.camera = orbit(base, 120.0 * k, 10);
        set_view(device, view.camera, view.lights);
        gpu.set_view(device);
        cpu.set_view(device);
        Frame g = gpu.render_rows({0, 48}), c = cpu.render_rows({0, 48});
        EXPECT_EQ(differing(g, c), 0u) << k;
        EXPECT_EQ(differing(g, CpuRenderer(2).render(prepare_scene(view))), 0u) << k;
        EXPECT_GT(differing(g, first), 100u) << k;  // another picture
    }
    EXPECT_EQ(validation_message_count(), 0u);
}

TEST(VulkanRenderer, RandomSceneWithShadowsAndTubes) {
    Frame f = expect_identical(test::random_scene(500, 50, 80, 60, 11));
    EXPECT_GT(std::count_if(f.pixels.begin(), f.pixels.end(), [](auto &p) { return p.id != 0; }), 300);
}

TEST(VulkanRenderer, RandomShapesWithShadowsAndOcclusion) {
    Scene s = test::random_shapes_scene(500, 50, 80, 60, 13);
    s.occlusion.samples = 3;
    Frame f = expect_identical(s);
    EXPECT_GT(std::count_if(f.pixels.begin(), f.pixels.end(), [](auto &p) { return p.id != 0; }), 300);
}

// Capsules alone, whose pieces the shader derives as the CPU does (no shape texels).
TEST(VulkanRenderer, CapsulesWithShadowsAndOcclusion) {
    Scene s = test::random_scene(500, 50, 80, 60, 14);
    for (CylinderDesc &c : s.cylinders) c.ends = {End::round, End::round};
    s.occlusion.samples = 3;
    Frame f = expect_identical(s);
    EXPECT_GT(std::count_if(f.pixels.begin(), f.pixels.end(), [](auto &p) { return p.id != 0; }), 300);
}

TEST(VulkanRenderer, Multisampling) {
    Scene s = test::random_scene(200, 20, 40, 30, 12);
    s.image.spp = 6;  // six colour samples, plus the centre ray for the AOVs
    expect_identical(s);
}

TEST(VulkanRenderer, EmptyScene) {
    Scene s = test::empty_scene(9, 7);
    s.background = {0.1f, 0.2f, 0.3f};
    Frame f = expect_identical(s);
    EXPECT_EQ(f.pixels[0].color, s.background);
    EXPECT_EQ(f.pixels[0].id, 0u);
}

// More pixels than two chunks hold, in a frame whose rows end mid-chunk.
TEST(VulkanRenderer, SeveralChunksAndRaggedEdges) {
    const int width = 253, height = 2 * int(kChunkPixels) / 253 + 5;
    VulkanRenderer vulkan(validated());
    DeviceScene scene = prepare_scene(test::random_scene(100, 20, width, height, 13));
    Frame gpu = vulkan.render(scene);
    Frame cpu = CpuRenderer(2).render(scene);
    EXPECT_GE(vulkan.timings().submissions, 3u);
    EXPECT_EQ(std::memcmp(gpu.pixels.data(), cpu.pixels.data(), cpu.pixels.size() * sizeof(kernel::PixelOut)), 0);
    EXPECT_EQ(validation_message_count(), 0u);
}

// The path of a discrete GPU without resizable BAR, run on lavapipe: device-local
// buffers filled through staging copies, pixels read back through a copy, over more
// than one chunk. Synchronization validation checks every barrier on the way.
TEST(VulkanRenderer, StagedBuffersGiveTheSameBits) {
    VulkanOptions options = validated();
    options.force_staging = true;
    VulkanRenderer vulkan(options);
    const int width = 256, height = int(kChunkPixels) / 256 + 40;
    DeviceScene scene = prepare_scene(test::random_scene(300, 30, width, height, 23));
    Frame gpu = vulkan.render(scene);
    EXPECT_TRUE(vulkan.holds_own_copy());  // staged: nothing imported
    Frame cpu = CpuRenderer(2).render(scene);
    EXPECT_EQ(std::memcmp(gpu.pixels.data(), cpu.pixels.data(), cpu.pixels.size() * sizeof(kernel::PixelOut)), 0);
    EXPECT_EQ(validation_message_count(), 0u);
}

// A scene copied and edited after another was rendered is rendered as edited: each
// set_scene uploads what it is given, and nothing is kept from an earlier one.
TEST(VulkanRenderer, AnEditedCopyIsRenderedAsEdited) {
    VulkanRenderer vulkan(validated());
    DeviceScene scene = prepare_scene(test::random_scene(40, 5, 24, 24, 19));
    Frame before = vulkan.render(scene);
    DeviceScene edited = scene;
    for (kernel::Cylinder &c : edited.cylinders) c.albedo = {1, 0, 0};
    Frame after = vulkan.render(edited);
    Frame cpu = CpuRenderer(2).render(edited);
    EXPECT_NE(std::memcmp(before.pixels.data(), after.pixels.data(), after.pixels.size() * sizeof(kernel::PixelOut)), 0);
    EXPECT_EQ(std::memcmp(after.pixels.data(), cpu.pixels.data(), cpu.pixels.size() * sizeof(kernel::PixelOut)), 0);
    EXPECT_EQ(validation_message_count(), 0u);
}

// On lavapipe a large array of the scene is the buffer itself (imported); the
// renderer then never says it holds its own copy, though another array, too small
// for the import, was copied: the caller must keep the scene.
TEST(VulkanRenderer, ImportedArraysKeepTheSceneNeeded) {
    VulkanRenderer vulkan(validated());
    ASSERT_TRUE(vulkan.is_lavapipe());
    Scene s = test::empty_scene(16, 12);
    s.cylinders.assign(40000, test::cylinder({-1, -1, 0}, {1, 1, 0}, 1.5f));  // 1.9 MB: imported
    DeviceScene scene = prepare_scene(s);
    ASSERT_LT(scene.nodes.size() * sizeof(kernel::BvhNode), std::size_t(1) << 20);  // too small: copied
    vulkan.set_scene(scene);
    EXPECT_FALSE(vulkan.holds_own_copy());
    Frame gpu = vulkan.render_rows({0, 12});
    Frame cpu = CpuRenderer(2).render(scene);
    EXPECT_EQ(std::memcmp(gpu.pixels.data(), cpu.pixels.data(), cpu.pixels.size() * sizeof(kernel::PixelOut)), 0);
}

// lavapipe silently stops a shader's loops after 65535 passes. Identical
// cylinders defeat any hierarchy: every ray that meets one visits all 2 x 40000
// nodes, so each pixel is suspended and resumed several times, and the ties all go
// to the cylinder first in the file, as the plain loop over the cylinders would have it.
TEST(VulkanRenderer, PixelsLongerThanOneInvocationMayLoopAreResumed) {
    Scene s = test::empty_scene(16, 12);
    s.camera.fov_degrees = 20;
    s.shadows = true;
    s.lights = {{{0.3f, -1, -0.5f}, {1, 1, 1}}};
    s.cylinders.assign(40000, test::cylinder({-1, -1, 0}, {1, 1, 0}, 1.5f));
    s.cylinders.push_back(test::cylinder({-9, -9, 0}, {-9, -8, 0}, 0.1f));  // outside the view
    VulkanRenderer vulkan(validated());
    DeviceScene scene = prepare_scene(s);
    Frame gpu = vulkan.render(scene);
    Frame cpu = CpuRenderer(2).render(scene);
    EXPECT_GT(vulkan.timings().submissions, 3u);
    EXPECT_EQ(std::memcmp(gpu.pixels.data(), cpu.pixels.data(), cpu.pixels.size() * sizeof(kernel::PixelOut)), 0);
    EXPECT_EQ(gpu.pixels[6 * 16 + 8].id, 1u);
    EXPECT_EQ(validation_message_count(), 0u);
}

// Many samples of few cylinders under several lights: thousands of passes per pixel.
TEST(VulkanRenderer, ManySamplesAndLights) {
    Scene s = test::empty_scene(3, 2);
    s.image.spp = 4096;
    s.camera.fov_degrees = 5;
    s.cylinders = {test::cylinder({0, -1, 0}, {0, 1, 0}, 1.0f)};
    for (int i = 0; i < 4; ++i) s.lights.push_back({{float(i) - 1.5f, -1, -1}, {0.2f, 0.2f, 0.2f}});
    Frame f = expect_identical(s);
    EXPECT_EQ(f.pixels[0].id, 1u);
}

TEST(VulkanRenderer, SamplesLightsAndManyCylinders) {
    Scene s = test::random_scene(20000, 200, 24, 16, 16, 3);
    s.image.spp = 4;
    expect_identical(s);
}

TEST(VulkanRenderer, ManyLights) {
    Scene s = test::random_scene(200, 20, 16, 12, 19, 400);
    s.image.spp = 2;
    expect_identical(s);
}

// A band of rows, as render and check use them, is those rows of the whole image.
TEST(VulkanRenderer, RowsOfTheImage) {
    DeviceScene scene = prepare_scene(test::random_scene(300, 30, 37, 29, 17));
    VulkanRenderer vulkan(validated());
    Frame whole = vulkan.render(scene);
    Frame band = vulkan.render_rows({11, 7});
    CpuRenderer cpu(2);
    cpu.set_scene(scene);
    Frame cpu_band = cpu.render_rows({11, 7});
    ASSERT_EQ(band.pixels.size(), 37u * 7u);
    EXPECT_EQ(band.first_row, 11u);
    EXPECT_EQ(std::memcmp(band.pixels.data(), whole.pixels.data() + 37 * 11, band.pixels.size() * sizeof(kernel::PixelOut)), 0);
    EXPECT_EQ(std::memcmp(band.pixels.data(), cpu_band.pixels.data(), band.pixels.size() * sizeof(kernel::PixelOut)), 0);
}

// Every lane that finds its chunk used up still adds itself to LaneCounters.next, once
// a dispatch; the host pulls it back before each one, so over the many dispatches of
// a chunk's last tasks it stays within the chunk's pixels plus the lanes. Unchecked it
// grew by the idle lanes at every dispatch, to wrap after 2^32 / lanes of them (out of
// a test's reach: 67 million dispatches with these 64 lanes) and hand pixels out again.
// One workgroup of lanes, 64 loop passes a dispatch: hundreds of dispatches.
TEST(VulkanRenderer, WorkCounterStaysWithinTheChunkOverManyDispatches) {
    VulkanOptions options = validated();
    options.test_lanes = WORKGROUP_SIZE;
    options.test_max_step_budget = 64;
    VulkanRenderer vulkan(options);
    ASSERT_EQ(vulkan.lanes(), std::uint32_t(WORKGROUP_SIZE));
    const unsigned width = 24, height = 16;
    Scene s = test::random_scene(300, 30, width, height, 29);
    s.image.spp = 32;  // hundreds of loop passes a pixel, more where it meets cylinders
    DeviceScene scene = prepare_scene(s);
    Frame gpu = vulkan.render(scene);
    EXPECT_GT(vulkan.timings().submissions, 100u);
    EXPECT_GE(vulkan.timings().next_high_water, width * height);
    EXPECT_LE(vulkan.timings().next_high_water, width * height + vulkan.lanes());
    EXPECT_EQ(differing(gpu, CpuRenderer(2).render(scene)), 0u);
    EXPECT_EQ(vulkan.validation_log()->count(), 0u);
}

// A staged upload whose copy outlives its timeout (held on an event that only the
// test sets): the error names VK_TIMEOUT, the renderer says its submission may still
// run and refuses more work, and the staging buffer and its destination are kept
// while the copy may use them (freed at the error, as they were, the released copy
// read freed memory: the test crashed). Released, the renderer is freed cleanly.
TEST(VulkanRenderer, StagedUploadThatOutlivesItsTimeoutKeepsItsBuffers) {
    VulkanOptions options = validated();
    options.force_staging = true;
    options.test_hold_submissions = true;
    options.timeout_seconds = 0;  // the held copy cannot be done: the wait times out at once
    std::shared_ptr<const ValidationLog> log;
    {
        VulkanRenderer vulkan(options);
        log = vulkan.validation_log();
        EXPECT_FALSE(vulkan.may_still_be_running());
        DeviceScene scene = prepare_scene(test::random_scene(50, 5, 16, 12, 37));
        try {
            vulkan.set_scene(scene);
            ADD_FAILURE() << "no timeout";
        } catch (const RenderError &e) {
            EXPECT_NE(std::string(e.what()).find("VK_TIMEOUT"), std::string::npos) << e.what();
        }
        EXPECT_TRUE(vulkan.may_still_be_running());
        EXPECT_EQ(log->count(), 0u);
        EXPECT_THROW(vulkan.set_scene(scene), RenderError);  // refused: nothing more is submitted
        EXPECT_TRUE(vulkan.may_still_be_running());
        vulkan.test_release_submissions();
        EXPECT_FALSE(vulkan.may_still_be_running());
    }
    EXPECT_EQ(log->count(), 0u);
    EXPECT_FALSE(CpuRenderer(1).may_still_be_running());
}

// Scenes unlike each other (features, sizes, staged buffers or not) for the
// concurrency test.
std::vector<DeviceScene> concurrent_scenes() {
    std::vector<DeviceScene> scenes;
    for (unsigned k = 0; k < 4; ++k) {
        Scene s = test::random_scene(150 + 150 * k, 20, 40 + 8 * k, 30, 41 + k, 1 + k);
        s.image.spp = 1 + k % 2;
        scenes.push_back(prepare_scene(s));
    }
    return scenes;
}

VulkanOptions concurrent_options(unsigned k) {
    VulkanOptions o = validated();
    o.force_staging = k == 1;
    return o;
}

// Four threads render at once, each with its own VulkanRenderer (instance, device,
// validation layer and log) and a CPU renderer: every frame equals the same render
// done alone, and no thread's validation log holds a message.
TEST(VulkanRenderer, ConcurrentRendersEqualTheSameRendersAlone) {
    const std::vector<DeviceScene> scenes = concurrent_scenes();
    std::vector<Frame> alone;
    for (unsigned k = 0; k < scenes.size(); ++k) alone.push_back(VulkanRenderer(concurrent_options(k)).render(scenes[k]));
    std::vector<Frame> gpu(scenes.size()), cpu(scenes.size());
    std::vector<std::size_t> messages(scenes.size(), 1);
    std::vector<std::string> errors(scenes.size());
    std::vector<std::thread> threads;
    for (unsigned k = 0; k < scenes.size(); ++k) {
        threads.emplace_back([&, k] {
            try {
                VulkanRenderer vulkan(concurrent_options(k));
                gpu[k] = vulkan.render(scenes[k]);
                cpu[k] = CpuRenderer(1).render(scenes[k]);
                messages[k] = vulkan.validation_log()->count();
            } catch (const std::exception &e) {
                errors[k] = e.what();
            }
        });
    }
    for (std::thread &t : threads) t.join();
    for (unsigned k = 0; k < scenes.size(); ++k) {
        EXPECT_EQ(errors[k], "") << k;
        ASSERT_EQ(gpu[k].pixels.size(), alone[k].pixels.size()) << k;
        ASSERT_EQ(cpu[k].pixels.size(), alone[k].pixels.size()) << k;
        EXPECT_EQ(differing(gpu[k], alone[k]), 0u) << k;
        EXPECT_EQ(differing(cpu[k], alone[k]), 0u) << k;
        EXPECT_EQ(messages[k], 0u) << k;
    }
    EXPECT_EQ(validation_message_count(), 0u);
}

TEST(VulkanRenderer, LavapipeIsRecognised) {
    EXPECT_TRUE(VulkanRenderer(validated()).is_lavapipe());  // the tests force lavapipe (test_main.cpp)
}

TEST(VulkanRenderer, MissingDeviceIsAnInputError) {
    VulkanOptions o = validated();
    o.device = 99;
    EXPECT_THROW(VulkanRenderer{o}, InputError);
}

TEST(VulkanRenderer, TimingsAreMeasured) {
    VulkanRenderer r(validated());
    r.render(prepare_scene(test::random_scene(50, 5, 32, 32, 15)));
    EXPECT_GT(r.timings().instance, 0);
    EXPECT_GT(r.timings().trace, 0);
    EXPECT_NE(r.description().find("vulkan: "), std::string::npos);
}

// The largest scene a file may hold, kMaxCylinders (ids are 24-bit), fits every
// buffer and texel limit of lavapipe: both backends render it, the same bits, and the
// last cylinder, placed in front, shows with the highest id. Several GB of memory:
// labelled "large" (tests/CMakeLists.txt), so the sanitized run leaves it out.
TEST(VulkanRenderer, LargestSceneRendersOnBothBackends) {
    Scene s = test::empty_scene(32, 24);
    s.camera.eye = {0, 0, 300};
    s.camera.fov_degrees = 30;
    s.lights = {{{-0.3f, -1, -0.6f}, {1, 1, 1}}};
    s.cylinders.resize(kMaxCylinders);
    const unsigned side = 4096;  // a 4096 x 4096 sheet of short rods, far behind
    for (unsigned i = 0; i + 1 < kMaxCylinders; ++i) {
        glm::vec3 base(float(i % side) / 40 - 51.2f, float(i / side) / 40 - 51.2f, -20);
        s.cylinders[i] = test::cylinder(base, base + glm::vec3(0.01f, 0, 0.02f), 0.01f);
    }
    s.cylinders.back() = test::cylinder({-5, 0, 50}, {5, 0, 50}, 3);
    DeviceScene scene = prepare_scene(s);
    s = Scene{};  // the renders need the device scene only
    VulkanRenderer vulkan(validated());
    Frame gpu = vulkan.render(scene);
    Frame cpu = CpuRenderer(2).render(scene);
    EXPECT_EQ(std::memcmp(gpu.pixels.data(), cpu.pixels.data(), cpu.pixels.size() * sizeof(kernel::PixelOut)), 0);
    EXPECT_EQ(gpu.pixels[12 * 32 + 16].id, kMaxCylinders);
    EXPECT_EQ(validation_message_count(), 0u);
}

}  // namespace
