// What is decided before a render starts (src/render): the resource limits, and the
// work profile that the time left is weighed by.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <algorithm>
#include <cstdio>
#include <string>

#include "cylcast/session.h"
#include "import/import.h"
#include "kernel/kernel.h"
#include "render/resource_limits.h"
#include "render/work_profile.h"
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

// 100000 cylinders, 1000x1000 in one band, phase by phase; arrays of a megabyte or
// more in whole 2 MiB pages.
TEST(ResourceLimits, MemoryEstimateFollowsTheDesign) {
    const std::uint64_t n = 100000, mib = kMiB;
    const std::uint64_t record = sizeof(kernel::PixelOut);  // a band's bytes a pixel
    const ImageDesc image{1000, 1000, 1};
    auto pages = [](std::uint64_t bytes) { return bytes < mib ? bytes : (bytes + 2 * mib - 1) / (2 * mib) * 2 * mib; };
    // A colour PNG: its image held as a byte a sample.
    RenderShape cpu{.image_channels = 3, .image_sample_bytes = 1, .png = true, .vulkan = false, .wide_layout = true,
                    .text_bytes = 18500000};
    MemoryEstimate e = estimate_memory(n, image, cpu);
    EXPECT_EQ(e.load, kProcessBytes + pages(18500000) + pages(n * sizeof(CylinderDesc)) + kParserBytes);
    const std::uint64_t device = pages(n * sizeof(kernel::Cylinder)), nodes = pages(2 * n * sizeof(kernel::BvhNode));
    const std::uint64_t wide = pages(2 * n * 24);
    // The scene given back as it is converted, then the nodes beside the cylinders and
    // the wide layout made from them; the CPU alone renders without the binary nodes.
    EXPECT_EQ(e.build, kProcessBytes + std::max(pages(n * sizeof(CylinderDesc)), device + nodes + wide));
    EXPECT_EQ(e.render, kProcessBytes + kRenderBytes + device + wide + pages(1000000 * record) + 2 * pages(1000000 * 3));
    EXPECT_EQ(e.encode, kProcessBytes + kWriterBytes + pages(1000000 * 3) + 2 * pages(1000000 * 3));
    RenderShape pfm = cpu;  // a PFM: floats, and the file as large
    pfm.image_sample_bytes = 4;
    pfm.png = false;
    EXPECT_EQ(estimate_memory(n, image, pfm).encode, kProcessBytes + kWriterBytes + 2 * pages(1000000 * 12));
    RenderShape api = pfm;  // the API's image, handed over: nothing is encoded
    api.encodes = false;
    EXPECT_EQ(estimate_memory(n, image, api).encode, 0u);
    EXPECT_EQ(e.peak(), std::max({e.load, e.build, e.render, e.encode}));

    RenderShape vulkan = cpu;
    vulkan.vulkan = true;
    vulkan.wide_layout = false;
    // Vulkan's pixel buffer: a chunk of 2^18 pixel records, 12 MiB.
    const std::uint64_t chunk = pages((std::uint64_t(1) << 18) * record);
    // Before the build the shader's features are not known: the full shader's compile is counted.
    EXPECT_EQ(estimate_memory(n, image, vulkan).render, e.render - wide + nodes + kVulkanBytes + kFullShaderBytes + chunk);
    RenderShape built = vulkan;  // the BVH as built: 110000 nodes, and the plain shader
    built.bvh_nodes = 110000;
    built.full_shader = false;
    EXPECT_EQ(estimate_memory(n, image, built).render,
              e.render - wide + kVulkanBytes + chunk + pages(110000 * sizeof(kernel::BvhNode)));
    RenderShape held = cpu;  // the caller's scene kept: beside its device form throughout
    held.scene_held = true;
    EXPECT_EQ(estimate_memory(n, image, held).build,
              kProcessBytes + pages(n * sizeof(CylinderDesc)) + device + nodes + wide);
    RenderShape whole = cpu;  // a file read in one piece: simdjson's index of all of it
    whole.chunked = false;
    EXPECT_EQ(estimate_memory(n, image, whole).load, e.load - kParserBytes + pages(18500000));
    RenderShape check{.bands_held = 2, .vulkan = true, .wide_layout = true, .compares = true};
    EXPECT_EQ(estimate_memory(0, image, check).render,
              kProcessBytes + kRenderBytes + kVulkanBytes + kFullShaderBytes + chunk + 2 * pages(1000000 * record) +
                  pages(1000000 * kCompareBytesPerPixel));
    EXPECT_EQ(estimate_memory(0, image, check).encode, 0u);  // no image is written
}

TEST(ResourceLimits, TooLittleMemorySaysWhatWouldFit) {
    Scene s = with_cylinders(1000, 1000, 100000);
    const RenderShape shape{.image_channels = 3, .vulkan = false, .wide_layout = true};
    const std::uint64_t kAvailable = 80000000;
    std::string refused = input_error_of(s, shape, kAvailable);
    EXPECT_EQ(refused.find("s.json: the render needs 77.0 MiB"), 0u) << refused;
    EXPECT_NE(refused.find(" more but 76.3 MiB of memory is available; at most "), std::string::npos) << refused;
    // The suggestions do fit, and one cylinder or row more would not.
    auto number_after = [&](const std::string &what) {
        std::size_t at = refused.find(what);
        return at == std::string::npos ? 0ul : std::stoul(refused.substr(at + what.size()));
    };
    const std::uint64_t cylinders = number_after("at most "), rows = number_after("--band-rows ");
    ASSERT_GT(cylinders, 0u) << refused;
    ASSERT_GT(rows, 0u) << refused;
    EXPECT_EQ(input_error_of(with_cylinders(1000, 1000, cylinders), shape, kAvailable), "(accepted)");
    EXPECT_NE(input_error_of(with_cylinders(1000, 1000, cylinders + 1), shape, kAvailable), "(accepted)");
    RenderShape narrower = shape;
    narrower.band_rows = unsigned(rows);
    EXPECT_EQ(input_error_of(s, narrower, kAvailable).find("--band-rows"), std::string::npos);
    EXPECT_EQ(input_error_of(s, shape, 1000000).find("only a smaller image fits") != std::string::npos, true);
    EXPECT_EQ(input_error_of(s, shape, std::nullopt), "(accepted)");  // unknown: not checked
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

// ---- the work profile (render/work_profile.h): a time left that holds --------------

// Each row's true work: every pixel's loop passes.
std::vector<double> true_rows(const DeviceScene &scene) {
    std::vector<double> rows(scene.height(), 0.0);
    for (unsigned y = 0; y < scene.height(); ++y)
        for (unsigned x = 0; x < scene.width(); ++x) rows[y] += double(pixel_work(scene, x, y));
    return rows;
}

// The worst relative error of the time left, from 10% done on the bar until the last
// row, for a render whose rows take their true work in time, rows in order: the
// progress a renderer reports, recorded, fed to the estimator.
double worst_time_left_error(const DeviceScene &scene, const WorkProfile &profile) {
    const std::vector<double> rows = true_rows(scene);
    double total = 0;
    for (double r : rows) total += r;
    const std::uint64_t pixels = std::uint64_t(scene.width()) * scene.height();
    double worst = 0, spent = 0;
    for (unsigned y = 0; y + 1 < scene.height(); ++y) {
        spent += rows[y];
        api::Progress progress{.done = std::uint64_t(y + 1) * scene.width(), .total = pixels};
        progress.work = profile.share_done(progress.done, progress.total);
        const double left = total - spent;
        if (progress.work < 0.1 || !(left > 0)) continue;
        worst = std::max(worst, std::abs(api::seconds_left(progress, spent) - left) / left);
    }
    return worst;
}

// Shipped scenes and imports, small enough that the truth is quick to count, tall
// enough that the profile interpolates between its 128 rows of 32 pixels: from 10% done on, the time
// left is within 30% of the truth. The estimate by rows (a flat profile) is far off
// for some of them, or the test would tell nothing.
TEST(WorkProfile, TimeLeftHoldsOnShippedScenesAndImports) {
    const fs::path scenes = fs::path(CYLCAST_SOURCE_DIR) / "scenes";
    std::vector<fs::path> inputs;
    for (const fs::directory_entry &entry : fs::directory_iterator(scenes))
        if (entry.path().extension() != ".md") inputs.push_back(entry.path());
    std::sort(inputs.begin(), inputs.end());
    double worst_by_rows = 0;
    for (const fs::path &input : inputs) {
        Scene s = load_input(input, {});
        s.image = {240, 400, 1};
        const DeviceScene device = prepare_scene(s, 2, false);
        const double error = worst_time_left_error(device, WorkProfile::sampled(device, 2));
        EXPECT_LE(error, 0.3) << input.filename();
        const double by_rows = worst_time_left_error(device, WorkProfile(std::vector<double>(400, 1.0), 240));
        worst_by_rows = std::max(worst_by_rows, by_rows);
        std::printf("%-24s worst error of the time left from 10%%: %5.1f%% (by rows: %6.1f%%)\n",
                    input.filename().c_str(), 100 * error, 100 * by_rows);
    }
    EXPECT_GT(worst_by_rows, 0.5);
}

// The share done, frame by frame and within a row: a profile of rows costing 1 and 3.
TEST(WorkProfile, ShareDoneWeighsRowsAndFrames) {
    const WorkProfile profile({1, 3}, 4);
    EXPECT_DOUBLE_EQ(profile.share_done(0, 8), 0);
    EXPECT_DOUBLE_EQ(profile.share_done(4, 8), 0.25);
    EXPECT_DOUBLE_EQ(profile.share_done(6, 8), 0.625);  // half the costly row
    EXPECT_DOUBLE_EQ(profile.share_done(8, 8), 1);
    EXPECT_DOUBLE_EQ(profile.share_done(12, 16), 0.625);  // the second of two frames, its first row done
    EXPECT_DOUBLE_EQ(profile.share_done(3, 10), 0.3);   // not whole frames of it: pixels
    EXPECT_DOUBLE_EQ(WorkProfile({0, 0}, 4).share_done(2, 8), 0.25);  // no work to weigh by
}
