#include "render/renderer.h"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>

#include "cpu/cpu_renderer.h"
#include "util/error.h"
#include "vulkan/vk_context.h"
#include "vulkan/vulkan_renderer.h"

namespace cylcast {

std::vector<RowRange> bands(unsigned width, unsigned height, unsigned rows, std::size_t budget) {
    if (rows == 0) rows = unsigned(std::max<std::size_t>(1, budget / (std::size_t(width) * sizeof(kernel::PixelOut))));
    std::vector<RowRange> out;
    for (unsigned first = 0; first < height; first += rows) out.push_back({first, std::min(rows, height - first)});
    return out;
}

namespace {

// auto's choice where Vulkan loads: the CPU backend when the device Vulkan would use is
// itself a CPU implementation (lavapipe), which the CPU backend outruns at every scene
// size the benchmark measures (README: 1.2-2x); the Vulkan device otherwise. nullopt:
// render on Vulkan.
std::optional<std::string> cpu_device_instead(const RendererOptions &options) {
    if (options.vulkan.device) return std::nullopt;  // a device named is a device wanted
    const Instance probe(options.vulkan.validate);
    const std::vector<PhysicalDeviceInfo> devices = probe.physical_devices();
    const PhysicalDeviceInfo &chosen = devices[default_device(devices)];
    if (chosen.unusable() != nullptr || chosen.type != VK_PHYSICAL_DEVICE_TYPE_CPU) return std::nullopt;
    return "the only Vulkan device, " + chosen.name + ", runs on the CPU, where the CPU backend is faster";
}

}  // namespace

std::unique_ptr<Renderer> make_renderer(const RendererOptions &options) {
    if (options.backend == Backend::cpu) {
        return std::make_unique<CpuRenderer>(options.threads);
    }
    if (options.backend == Backend::vulkan) return std::make_unique<VulkanRenderer>(options.vulkan);
    try {
        if (std::optional<std::string> why = cpu_device_instead(options)) {
            if (options.choice != nullptr) *options.choice = "auto chose the CPU backend: " + *why;
            return std::make_unique<CpuRenderer>(options.threads);
        }
        if (options.choice != nullptr) *options.choice = "auto chose Vulkan: a GPU is there";
        return std::make_unique<VulkanRenderer>(options.vulkan);
    } catch (const NoDeviceError &e) {
        std::fprintf(stderr, "cylcast: warning: no Vulkan device (%s); rendering on the CPU\n", e.what());
        if (options.choice != nullptr) *options.choice = std::string("auto chose the CPU backend: no Vulkan device");
        return std::make_unique<CpuRenderer>(options.threads);
    }
}

}  // namespace cylcast
