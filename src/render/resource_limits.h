// Limits checked before a render allocates anything: the samples it would trace,
// its cylinders, and the memory it would hold against what this machine has free.
// A render past them is refused up front as bad input (exit code 2), with what would
// fit, instead of running for days or dying part way for want of memory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "frame/frame.h"
#include "scene/scene.h"

namespace cylcast {

// width x height x spp. 2^34 is a 16384x16384 image at 64 samples or 4096x4096 at
// 1024. At the fastest rate measured on the reference 2-core machine (12 M samples/s:
// one cylinder, CPU backend) that is 24 minutes, and hours for a scene of hundreds of
// cylinders; the largest the scene file allows (16384^2 x 4096) would be a day even
// at that rate, which is a mistyped --spp far more often than a wish.
inline constexpr std::uint64_t kMaxTotalSamples = std::uint64_t(1) << 34;

// What a run holds, by the parts it allocates, measured with Mesa 22.3's lavapipe and
// GCC 12 on x86-64 (bench/memory.py sets the estimate against measured peaks).
inline constexpr std::uint64_t kMiB = std::uint64_t(1) << 20;
inline constexpr std::uint64_t kProcessBytes = 10 * kMiB;  // the program, its libraries, stacks and heap (a 1-cylinder 16x16 render: 12 MiB)
inline constexpr std::uint64_t kRenderBytes = 1 * kMiB;    // the render's threads and small allocations
inline constexpr std::uint64_t kWriterBytes = 6 * kMiB;    // the writer's thread and the file's header
inline constexpr std::uint64_t kVulkanBytes = 112 * kMiB;  // the loader, lavapipe, LLVM, the pipeline, the lane slots
// lavapipe's compile of the shader with the figure's features, at its height, over the
// plain one's: 1-cylinder scenes at 64x64 peak at 168 MiB against 104.
inline constexpr std::uint64_t kFullShaderBytes = 64 * kMiB;
inline constexpr std::uint64_t kParserBytes = 2 * kMiB;    // a thread's parser of 256 KiB chunks (scene_file.cpp)
inline constexpr std::uint64_t kIndexBytesPerTextByte = 1; // simdjson's index of a file read in one piece
inline constexpr std::uint64_t kSceneBytesPerCylinder = sizeof(CylinderDesc);
inline constexpr std::uint64_t kDeviceBytesPerCylinder = 48;   // kernel::Cylinder
inline constexpr std::uint64_t kShapeBytesPerCylinder = 32;    // kernel::SegmentShape, where a scene has shapes but capsules
inline constexpr std::uint64_t kBvhNodeBytes = 32;             // at most 2 nodes a cylinder
inline constexpr std::uint64_t kWideBytesPerBinaryNode = 29;   // the 8-wide layout: 31 MB for 35 MB of binary nodes
inline constexpr std::uint64_t kBandBytesPerPixel = kPixelRecordBytes;  // kernel::PixelOut
// check's comparison of a band (image/frame_compare.cpp): two id arrays, a mask, and
// the two renders' images of one AOV at a time.
inline constexpr std::uint64_t kCompareBytesPerPixel = 2 * 4 + 1 + 2 * 12;

// What a command holds besides the scene.
struct RenderShape {
    unsigned band_rows = 0;              // 0: the default bands of render/renderer.h
    std::size_t band_budget = kCheckBandBytes;  // bytes a default band aims at (render: kRenderBandBytes)
    unsigned bands_held = 1;             // check holds a Vulkan and a CPU band at once
    unsigned image_channels = 0;         // of the image held; 0: none (check)
    unsigned image_sample_bytes = 4;     // 1: 8-bit samples (a PNG's), 4: floats or ids
    bool encodes = true;                 // the image is encoded to a file (not the API's image)
    bool scene_held = false;             // the scene's cylinders live on (a scene the caller keeps)
    bool png = true;                     // the image is encoded as a PNG, else a PFM
    bool vulkan = true;                  // a Vulkan renderer is made
    bool full_shader = true;             // its shader has the figure's features (layout.h: FEATURE_*): unknown before the build
    // The most pixels one Vulkan dispatch writes (vulkan_renderer.h: kChunkPixels): its
    // pixel buffer, in host memory on lavapipe, beside the band.
    std::uint64_t vulkan_chunk_pixels = std::uint64_t(1) << 18;
    bool wide_layout = false;            // the CPU renderer walks the wide layout
    bool compares = false;               // check: the two renders' bands are compared
    std::uint64_t text_bytes = 0;        // of the scene file, as read (LoadReport)
    bool chunked = true;                 // the file's cylinders were read in chunks
    bool shapes = false;                 // SegmentShapes, one a cylinder (render/shape_setup.h: needs_shape_records)
    unsigned threads = 1;
    // The BVH as built, once it is: before, at most 2 nodes a cylinder, and the wide
    // layout kWideBytesPerBinaryNode a binary node.
    std::uint64_t bvh_nodes = 0;
    std::uint64_t wide_nodes = 0;
};

// The most a run holds in each of its phases, in bytes; the peak is the largest.
// load: the file's text, the parsed scene and the parsers; build: the device arrays
// and the builder's, beside Vulkan's set-up; render: the device scene, the bands, the
// image; encode: the image and its encodings.
struct MemoryEstimate {
    std::uint64_t load = 0, build = 0, render = 0, encode = 0;
    std::uint64_t peak() const;
    std::uint64_t after_load() const;  // the most of build, render and encode
};
MemoryEstimate estimate_memory(std::uint64_t cylinders, const ImageDesc &image, const RenderShape &shape);

// The scene loader holds files to kMaxCylinders already; scenes built in code, such
// as the benchmark's, meet the same limit here.
void check_cylinder_count(const std::string &file, std::uint64_t count);

// MemAvailable of a /proc/meminfo-format file, in bytes; none when it cannot be read.
std::optional<std::uint64_t> available_memory(const std::filesystem::path &meminfo = "/proc/meminfo");

// Throws InputError naming `file`, the limit hit and what would fit. `available` is
// compared, after the load, with what the rest of the run will hold beyond the scene
// it has loaded; with no `available` figure the memory check is skipped.
void check_resource_limits(const std::string &file, const ImageDesc &image, std::uint64_t cylinders,
                           const RenderShape &shape, std::optional<std::uint64_t> available);
inline void check_resource_limits(const std::string &file, const Scene &scene, const RenderShape &shape,
                                  std::optional<std::uint64_t> available) {
    check_resource_limits(file, scene.image, scene.cylinders.size(), shape, available);
}

}  // namespace cylcast
