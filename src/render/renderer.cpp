#include "render/renderer.h"

#include "cpu/cpu_renderer.h"
#include "vulkan/vulkan_renderer.h"

namespace cylcast {

std::unique_ptr<Renderer> make_renderer(const RendererOptions &options) {
    if (options.backend == Backend::cpu) {
        return std::make_unique<CpuRenderer>(options.threads);
    }
    VulkanOptions vk;
    vk.device = options.device;
    vk.validate = options.validate;
    vk.timeout_seconds = options.timeout_seconds;
    return std::make_unique<VulkanRenderer>(vk);
}

}  // namespace cylcast
