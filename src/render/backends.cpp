#include "render/backends.h"

#include "util/error.h"

namespace cylcast {

void BackendRegistry::add(Backend backend, BackendEntry entry) {
    if (backend == Backend::cpu) cpu_ = std::move(entry);
    if (backend == Backend::vulkan) vulkan_ = std::move(entry);
}

const BackendEntry &BackendRegistry::entry(Backend backend) const {
    const std::optional<BackendEntry> &e = backend == Backend::cpu ? cpu_ : vulkan_;
    if (!e) throw RenderError("no backend registered for this choice");
    return *e;
}

std::unique_ptr<Renderer> BackendRegistry::make(Backend backend, BackendChoice &choice) const {
    if (backend != Backend::automatic) return entry(backend).make();
    const BackendEntry &vulkan = entry(Backend::vulkan);
    try {
        if (std::optional<std::string> why = vulkan.defers_to_cpu ? vulkan.defers_to_cpu() : std::nullopt) {
            choice.why = "auto chose the CPU backend: " + *why;
            return entry(Backend::cpu).make();
        }
        std::unique_ptr<Renderer> renderer = vulkan.make();
        choice.why = "auto chose Vulkan: a GPU is there";
        return renderer;
    } catch (const NoDeviceError &e) {
        choice.why = "auto chose the CPU backend: no Vulkan device";
        choice.warning = std::string("no Vulkan device (") + e.what() + "); rendering on the CPU";
        return entry(Backend::cpu).make();
    }
}

}  // namespace cylcast
