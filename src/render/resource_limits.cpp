#include "render/resource_limits.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "render/renderer.h"
#include "util/error.h"

namespace cylcast {
namespace {

std::string size_text(std::uint64_t bytes) {
    const double gib = double(std::uint64_t(1) << 30), mib = double(std::uint64_t(1) << 20);
    char text[32];
    if (double(bytes) >= gib) std::snprintf(text, sizeof text, "%.1f GiB", double(bytes) / gib);
    else std::snprintf(text, sizeof text, "%.1f MiB", double(bytes) / mib);
    return text;
}

std::uint64_t cylinder_bytes(std::uint64_t count) {
    if (count == 0) return 0;
    return count * kSceneBytesPerCylinder + 2 * count * kBvhNodeBytes + count * kBvhScratchBytesPerCylinder;
}

// Rows of the first band, which is the largest.
std::uint64_t band_rows(const Scene &scene, const RenderShape &shape) {
    return bands(unsigned(scene.image.width), unsigned(scene.image.height), shape.band_rows, shape.band_budget)
        .front()
        .count;
}

std::uint64_t band_bytes(std::uint64_t width, std::uint64_t rows, const RenderShape &shape) {
    return width * rows * kBandBytesPerPixel * shape.bands_held;
}

std::uint64_t image_bytes(const Scene &scene, const RenderShape &shape) {
    return std::uint64_t(scene.image.width) * std::uint64_t(scene.image.height) * shape.image_bytes_per_pixel;
}

void check_samples(const std::string &file, const Scene &scene) {
    std::uint64_t pixels = std::uint64_t(scene.image.width) * std::uint64_t(scene.image.height);
    std::uint64_t samples = pixels * std::uint64_t(scene.image.spp);
    if (samples <= kMaxTotalSamples) return;
    throw InputError(file + ": " + std::to_string(scene.image.width) + "x" + std::to_string(scene.image.height) +
                     " at " + std::to_string(scene.image.spp) + " spp is " + std::to_string(samples) +
                     " samples, more than the limit of " + std::to_string(kMaxTotalSamples) + "; at most --spp " +
                     std::to_string(std::max<std::uint64_t>(1, kMaxTotalSamples / pixels)) + " fits this image");
}

// What would fit instead: fewer cylinders, or narrower bands, where either can.
std::string what_fits(const Scene &scene, const RenderShape &shape, std::uint64_t available) {
    std::uint64_t width = std::uint64_t(scene.image.width);
    std::uint64_t fixed = image_bytes(scene, shape);
    std::uint64_t band = band_bytes(width, band_rows(scene, shape), shape);
    std::uint64_t per_cylinder = kSceneBytesPerCylinder + 2 * kBvhNodeBytes + kBvhScratchBytesPerCylinder;
    std::string fits;
    if (available > fixed + band) fits = std::to_string((available - fixed - band) / per_cylinder) + " cylinders";
    std::uint64_t rest = fixed + cylinder_bytes(scene.cylinders.size());
    std::uint64_t rows = available > rest ? (available - rest) / band_bytes(width, 1, shape) : 0;
    if (rows >= 1) fits += (fits.empty() ? "" : " or ") + std::string("--band-rows ") + std::to_string(rows);
    return fits.empty() ? "only a smaller image fits" : "at most " + fits + " fit";
}

}  // namespace

void check_cylinder_count(const std::string &file, std::uint64_t count) {
    if (count <= kMaxCylinders) return;
    throw InputError(file + ": " + std::to_string(count) + " cylinders, more than the limit of " +
                     std::to_string(kMaxCylinders) + " (ids are 24-bit)");
}

unsigned image_bytes_per_pixel(unsigned channels, bool eight_bit) {
    // PNG: the floats, then a byte a sample and the compressed file (at most about as
    // large); PFM: the floats and the file, a copy of them.
    return channels * unsigned(sizeof(float)) + channels * (eight_bit ? 2 : unsigned(sizeof(float)));
}

std::uint64_t render_memory_bytes(const Scene &scene, const RenderShape &shape) {
    return cylinder_bytes(scene.cylinders.size()) +
           band_bytes(std::uint64_t(scene.image.width), band_rows(scene, shape), shape) + image_bytes(scene, shape);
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

void check_resource_limits(const std::string &file, const Scene &scene, const RenderShape &shape,
                           std::optional<std::uint64_t> available) {
    check_samples(file, scene);
    check_cylinder_count(file, scene.cylinders.size());
    if (!available) return;
    std::uint64_t needed = render_memory_bytes(scene, shape);
    if (needed <= *available) return;
    throw InputError(file + ": the render needs " + size_text(needed) + " but " + size_text(*available) +
                     " of memory is available; " + what_fits(scene, shape, *available));
}

}  // namespace cylcast
