#include "render/renderer.h"

#include "cpu/cpu_renderer.h"
#include "vulkan/vulkan_renderer.h"

namespace cylcast {

std::unique_ptr<Renderer> make_renderer(const RendererOptions &options) {
    if (options.backend == Backend::cpu) {
        return std::make_unique<CpuRenderer>(options.threads);
    }
    return std::make_unique<VulkanRenderer>(options.vulkan);
}

}  // namespace cylcast
