// Limits checked before a render allocates anything: the samples it would trace,
// its cylinders, and the memory it would hold against what this machine has free.
// A render past them is refused up front as bad input (exit code 2), with what would
// fit, instead of running for days or dying part way for want of memory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "render/renderer.h"
#include "scene/scene.h"

namespace cylcast {

// width x height x spp. 2^34 is a 16384x16384 image at 64 samples or 4096x4096 at
// 1024. At the fastest rate measured on the reference 2-core machine (12 M samples/s:
// one cylinder, CPU backend) that is 24 minutes, and hours for a scene of hundreds of
// cylinders; the largest the scene file allows (16384^2 x 4096) would be a day even
// at that rate, which is a mistyped --spp far more often than a wish.
inline constexpr std::uint64_t kMaxTotalSamples = std::uint64_t(1) << 34;

// Bytes held for each part of a render, by the estimate of the design: the scene
// arrays, a BVH of 2N nodes (2N - 1 and a padding node) with the scratch of its
// build, the bands of pixel records in flight, and the finished image while it is
// encoded.
inline constexpr std::uint64_t kSceneBytesPerCylinder = 48;
inline constexpr std::uint64_t kBvhNodeBytes = 32;
inline constexpr std::uint64_t kBvhScratchBytesPerCylinder = 64;
inline constexpr std::uint64_t kBandBytesPerPixel = 32;

// What a command holds besides the scene.
struct RenderShape {
    unsigned band_rows = 0;              // 0: the default bands of render/renderer.h
    std::size_t band_budget = kCheckBandBytes;  // bytes a default band aims at (render: kRenderBandBytes)
    unsigned bands_held = 1;             // check holds a Vulkan and a CPU band at once
    unsigned image_bytes_per_pixel = 0;  // the output image and its encoding; 0 for none
};

// The image written: `channels` floats a pixel, plus its encoding into a second buffer.
unsigned image_bytes_per_pixel(unsigned channels, bool eight_bit);

// The scene loader holds files to kMaxCylinders already; scenes built in code, such
// as the benchmark's, meet the same limit here.
void check_cylinder_count(const std::string &file, std::uint64_t count);

std::uint64_t render_memory_bytes(const Scene &scene, const RenderShape &shape);

// MemAvailable of a /proc/meminfo-format file, in bytes; none when it cannot be read.
std::optional<std::uint64_t> available_memory(const std::filesystem::path &meminfo = "/proc/meminfo");

// Throws InputError naming `file`, the limit hit and what would fit. With no
// `available` figure the memory check is skipped.
void check_resource_limits(const std::string &file, const Scene &scene, const RenderShape &shape,
                           std::optional<std::uint64_t> available);

}  // namespace cylcast
