#include "render/resource_limits.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "kernel/kernel.h"
#include "frame/frame.h"
#include "util/error.h"
#include "util/huge_pages.h"

static_assert(cylcast::kDeviceBytesPerCylinder == sizeof(cylcast::kernel::Cylinder) &&
              cylcast::kShapeBytesPerCylinder == sizeof(cylcast::kernel::SegmentShape));

namespace cylcast {
namespace {

std::string size_text(std::uint64_t bytes) {
    const double gib = double(std::uint64_t(1) << 30), mib = double(std::uint64_t(1) << 20);
    char text[32];
    if (double(bytes) >= gib) std::snprintf(text, sizeof text, "%.1f GiB", double(bytes) / gib);
    else std::snprintf(text, sizeof text, "%.1f MiB", double(bytes) / mib);
    return text;
}

// Arrays of a megabyte or more are whole huge pages (util/huge_pages.h).
std::uint64_t pages(std::uint64_t bytes) {
    return bytes < kHugePage / 2 ? bytes : (bytes + kHugePage - 1) / kHugePage * kHugePage;
}

// Rows of the first band, which is the largest.
std::uint64_t band_rows(const ImageDesc &image, const RenderShape &shape) {
    return bands(unsigned(image.width), unsigned(image.height), shape.band_rows, shape.band_budget).front().count;
}

void check_samples(const std::string &file, const ImageDesc &image) {
    std::uint64_t pixels = std::uint64_t(image.width) * std::uint64_t(image.height);
    std::uint64_t samples = pixels * std::uint64_t(image.spp);
    if (samples <= kMaxTotalSamples) return;
    throw InputError(file + ": " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                     " at " + std::to_string(image.spp) + " spp is " + std::to_string(samples) +
                     " samples, more than the limit of " + std::to_string(kMaxTotalSamples) + "; at most --spp " +
                     std::to_string(std::max<std::uint64_t>(1, kMaxTotalSamples / pixels)) + " fits this image");
}

// The largest n in [0, most] for which fits(n) holds (fits(0) assumed), by bisection:
// what the run holds grows with n.
template <class Fits>
std::uint64_t largest_fitting(std::uint64_t most, Fits fits) {
    std::uint64_t lo = 0, hi = most;
    while (lo < hi) {
        std::uint64_t mid = lo + (hi - lo + 1) / 2;
        if (fits(mid)) lo = mid; else hi = mid - 1;
    }
    return lo;
}

// What the run would hold beyond what it holds once the scene is loaded.
std::uint64_t needed_after_load(std::uint64_t cylinders, const ImageDesc &image, const RenderShape &shape) {
    const std::uint64_t held = kProcessBytes + pages(cylinders * kSceneBytesPerCylinder);
    const std::uint64_t rest = estimate_memory(cylinders, image, shape).after_load();
    return rest > held ? rest - held : 0;
}

// What would fit instead: fewer cylinders, or narrower bands, where either can.
std::string what_fits(std::uint64_t count, const ImageDesc &image, const RenderShape &shape, std::uint64_t available) {
    const std::uint64_t cylinders = largest_fitting(count, [&](std::uint64_t n) {
        return needed_after_load(n, image, shape) <= available;
    });
    RenderShape narrower = shape;
    const std::uint64_t rows = largest_fitting(std::uint64_t(image.height), [&](std::uint64_t r) {
        narrower.band_rows = unsigned(std::max<std::uint64_t>(r, 1));
        return needed_after_load(count, image, narrower) <= available;
    });
    std::string fits;
    if (cylinders > 0 && cylinders < count) fits = std::to_string(cylinders) + " cylinders";
    if (rows >= 1) fits += (fits.empty() ? "" : " or ") + std::string("--band-rows ") + std::to_string(rows);
    return fits.empty() ? "only a smaller image fits" : "at most " + fits + " fit";
}

}  // namespace

void check_cylinder_count(const std::string &file, std::uint64_t count) {
    if (count <= kMaxCylinders) return;
    throw InputError(file + ": " + std::to_string(count) + " cylinders, more than the limit of " +
                     std::to_string(kMaxCylinders) + " (ids are 24-bit)");
}

std::uint64_t MemoryEstimate::after_load() const {
    return std::max({build, render, encode});
}

std::uint64_t MemoryEstimate::peak() const {
    return std::max(load, after_load());
}

MemoryEstimate estimate_memory(std::uint64_t n, const ImageDesc &image, const RenderShape &shape) {
    const std::uint64_t pixels = std::uint64_t(image.width) * std::uint64_t(image.height);
    const std::uint64_t vulkan = !shape.vulkan ? 0 : kVulkanBytes + (shape.full_shader ? kFullShaderBytes : 0);
    const std::uint64_t scene_bytes = pages(n * kSceneBytesPerCylinder);
    const std::uint64_t device = pages(n * (kDeviceBytesPerCylinder + (shape.shapes ? kShapeBytesPerCylinder : 0)));
    const std::uint64_t node_count = shape.bvh_nodes != 0 ? shape.bvh_nodes : 2 * n;
    const std::uint64_t nodes = pages(node_count * kBvhNodeBytes);
    const std::uint64_t wide = !shape.wide_layout ? 0
                               : shape.wide_nodes != 0 ? pages(shape.wide_nodes * sizeof(kernel::WideNode))
                                                       : pages(node_count * kWideBytesPerBinaryNode);
    const std::uint64_t band_pixels = std::uint64_t(image.width) * band_rows(image, shape);
    const std::uint64_t chunk = shape.vulkan ? pages(std::min(band_pixels, shape.vulkan_chunk_pixels) * kBandBytesPerPixel) : 0;
    // A band's pixel records, and its image before it joins the whole one, or check's
    // comparison of the two renders' bands.
    const std::uint64_t sample_bytes = shape.image_sample_bytes;
    const std::uint64_t band = shape.bands_held * pages(band_pixels * kBandBytesPerPixel) +
                               pages(band_pixels * shape.image_channels * sample_bytes) +
                               (shape.compares ? pages(band_pixels * kCompareBytesPerPixel) : 0);
    // The image as it is held: a byte a sample for a PNG, a float for a PFM, the depth
    // ramp (made of floats) and the API's images.
    const std::uint64_t held = pages(pixels * shape.image_channels * sample_bytes);
    // PNG: beside the image, stb's filtered copy and the compressed stream, then the
    // stream, the file and its copy; each at most about a byte a sample, and the
    // stream far less for an image that compresses well (so the estimate is up to 1.5x
    // the peak there: bench/memory.py). PFM: the file.
    const std::uint64_t encoded = shape.png ? 2 * pages(pixels * shape.image_channels) : held;

    MemoryEstimate e;
    const std::uint64_t text = pages(shape.text_bytes);
    e.load = kProcessBytes + text + scene_bytes +
             (shape.chunked ? shape.threads * kParserBytes : pages(shape.text_bytes * kIndexBytesPerTextByte));
    // The scene given back as it is converted (where it is not kept), then the nodes
    // beside the cylinders, which the builder sorts in place, then the wide layout,
    // made as the binary nodes go where only the CPU walks them.
    const std::uint64_t kept = shape.scene_held ? scene_bytes : 0;
    const std::uint64_t conversion = shape.scene_held ? device : std::max(scene_bytes, device);
    const std::uint64_t binary = shape.wide_layout && !shape.vulkan ? 0 : nodes;
    e.build = kProcessBytes + vulkan + kept + std::max(conversion, device + nodes + wide);
    e.render = kProcessBytes + kRenderBytes + vulkan + chunk + kept + device + binary + wide + band + held;
    // The driver's libraries and heap outlive the renderer's scene.
    e.encode = shape.image_channels == 0 || !shape.encodes ? 0
                                                           : kProcessBytes + kWriterBytes + vulkan + kept + held + encoded;
    return e;
}

std::optional<std::uint64_t> available_memory(const std::filesystem::path &meminfo) {
    std::ifstream in(meminfo);
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream fields(line);
        std::string key, unit;
        std::uint64_t kib = 0;
        if (fields >> key >> kib >> unit && key == "MemAvailable:" && unit == "kB") return kib * 1024;
    }
    return std::nullopt;
}

void check_resource_limits(const std::string &file, const ImageDesc &image, std::uint64_t cylinders,
                           const RenderShape &shape, std::optional<std::uint64_t> available) {
    check_samples(file, image);
    check_cylinder_count(file, cylinders);
    if (!available) return;
    std::uint64_t needed = needed_after_load(cylinders, image, shape);
    if (needed <= *available) return;
    throw InputError(file + ": the render needs " + size_text(needed) + " more but " + size_text(*available) +
                     " of memory is available; " + what_fits(cylinders, image, shape, *available));
}

}  // namespace cylcast
