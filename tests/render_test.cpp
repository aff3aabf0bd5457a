// What is decided before a render starts (src/render): the resource limits.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "render/resource_limits.h"
#include "test_scenes.h"
#include "util/error.h"

namespace {

using namespace cylcast;
namespace fs = std::filesystem;

std::string input_error_of(const Scene &scene, const RenderShape &shape, std::optional<std::uint64_t> available) {
    try {
        check_resource_limits("s.json", scene, shape, available);
    } catch (const InputError &e) {
        return e.what();
    }
    return "(accepted)";
}

Scene with_cylinders(int width, int height, std::size_t count) {
    Scene s = test::empty_scene(width, height);
    s.cylinders.resize(count);
    return s;
}

TEST(ResourceLimits, TotalSamplesAreCapped) {
    Scene s = test::empty_scene(16384, 16384);
    s.image.spp = 64;
    EXPECT_EQ(input_error_of(s, {}, std::nullopt), "(accepted)");
    s.image.spp = 65;
    EXPECT_EQ(input_error_of(s, {}, std::nullopt),
              "s.json: 16384x16384 at 65 spp is 17448304640 samples, more than the limit of 17179869184; "
              "at most --spp 64 fits this image");
}

TEST(ResourceLimits, CylinderCountIsCapped) {
    EXPECT_NO_THROW(check_cylinder_count("s.json", kMaxCylinders));
    try {
        check_cylinder_count("s.json", kMaxCylinders + 1);
        FAIL() << "accepted";
    } catch (const InputError &e) {
        EXPECT_STREQ(e.what(), "s.json: 16777216 cylinders, more than the limit of 16777215 (ids are 24-bit)");
    }
}

// 100000 cylinders: 48 + 2 x 32 + 64 bytes each, less 32 for the BVH's 2N - 1 nodes.
// 1000x1000 in one band of 32-byte pixel records.
TEST(ResourceLimits, MemoryEstimateFollowsTheDesign) {
    Scene s = with_cylinders(1000, 1000, 100000);
    EXPECT_EQ(render_memory_bytes(s, {}), 100000u * 176 + 1000u * 1000 * 32);
    EXPECT_EQ(render_memory_bytes(s, {.bands_held = 2}), 100000u * 176 + 2u * 1000 * 1000 * 32);
    EXPECT_EQ(render_memory_bytes(s, {.band_rows = 10}), 100000u * 176 + 1000u * 10 * 32);
    EXPECT_EQ(render_memory_bytes(s, {.image_bytes_per_pixel = 18}), 100000u * 176 + 1000u * 1000 * (32 + 18));
    EXPECT_EQ(render_memory_bytes(with_cylinders(1000, 1000, 0), {}), 1000u * 1000 * 32);
    EXPECT_EQ(image_bytes_per_pixel(3, true), 18u);   // floats, bytes, the PNG
    EXPECT_EQ(image_bytes_per_pixel(1, false), 8u);   // floats, the PFM
}

TEST(ResourceLimits, TooLittleMemorySaysWhatWouldFit) {
    Scene s = with_cylinders(1000, 1000, 100000);
    std::uint64_t needed = render_memory_bytes(s, {});
    EXPECT_EQ(input_error_of(s, {}, needed), "(accepted)");
    EXPECT_EQ(input_error_of(s, {}, 40000000),
              "s.json: the render needs 47.3 MiB but 38.1 MiB of memory is available; "
              "at most 45454 cylinders or --band-rows 700 fit");
    // The suggestions do fit.
    EXPECT_LE(render_memory_bytes(with_cylinders(1000, 1000, 45454), {}), 40000000u);
    EXPECT_LE(render_memory_bytes(s, {.band_rows = 700}), 40000000u);
    EXPECT_EQ(input_error_of(with_cylinders(1000, 1000, 1000), {}, 10000000),
              "s.json: the render needs 30.7 MiB but 9.5 MiB of memory is available; at most --band-rows 307 fit");
    EXPECT_EQ(input_error_of(s, {.image_bytes_per_pixel = 24}, 1000000),
              "s.json: the render needs 70.2 MiB but 1.0 MiB of memory is available; only a smaller image fits");
    EXPECT_EQ(input_error_of(s, {}, std::nullopt), "(accepted)");  // unknown: not checked
}

TEST(ResourceLimits, AvailableMemoryFromMeminfo) {
    fs::path file = fs::temp_directory_path() / "cylcast_meminfo_test";
    std::ofstream(file) << "MemTotal:       24000000 kB\nMemFree:        1000 kB\nMemAvailable:   20971520 kB\n";
    EXPECT_EQ(available_memory(file), std::uint64_t(20) << 30);
    std::ofstream(file) << "MemTotal:       24000000 kB\n";
    EXPECT_EQ(available_memory(file), std::nullopt);
    std::ofstream(file) << "MemAvailable: lots\n";
    EXPECT_EQ(available_memory(file), std::nullopt);
    fs::remove(file);
    EXPECT_EQ(available_memory(file), std::nullopt);
    EXPECT_GT(available_memory().value_or(0), 0u);  // this machine's
}

}  // namespace
