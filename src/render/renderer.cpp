#include "render/renderer.h"

#include <algorithm>
#include <cstdio>

#include "cpu/cpu_renderer.h"
#include "util/error.h"
#include "vulkan/vulkan_renderer.h"

namespace cylcast {

std::vector<RowRange> bands(unsigned width, unsigned height, unsigned rows, std::size_t budget) {
    if (rows == 0) rows = unsigned(std::max<std::size_t>(1, budget / (std::size_t(width) * sizeof(kernel::PixelOut))));
    std::vector<RowRange> out;
    for (unsigned first = 0; first < height; first += rows) out.push_back({first, std::min(rows, height - first)});
    return out;
}

std::unique_ptr<Renderer> make_renderer(const RendererOptions &options) {
    if (options.backend == Backend::cpu) {
        return std::make_unique<CpuRenderer>(options.threads);
    }
    if (options.backend == Backend::vulkan) return std::make_unique<VulkanRenderer>(options.vulkan);
    try {
        return std::make_unique<VulkanRenderer>(options.vulkan);
    } catch (const NoDeviceError &e) {
        std::fprintf(stderr, "cylcast: warning: no Vulkan device (%s); rendering on the CPU\n", e.what());
        return std::make_unique<CpuRenderer>(options.threads);
    }
}

}  // namespace cylcast
