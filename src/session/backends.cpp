#include "session/backends.h"

#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

#include "cpu/cpu_renderer.h"
#include "util/error.h"
#include "vulkan/vk_context.h"

namespace cylcast::session {
namespace {

// automatic's question to Vulkan: the CPU backend when the device Vulkan would use is
// itself a CPU implementation (lavapipe), which the CPU backend outruns at every
// scene size the benchmark measures (README); nullopt: render on Vulkan. A device
// named is a device wanted.
std::optional<std::string> cpu_device_instead(const VulkanOptions &options, ValidationLogs &logs) {
    if (options.device) return std::nullopt;
    const Instance probe(options.validate);
    logs.add(probe.validation_log());
    const std::vector<PhysicalDeviceInfo> devices = probe.physical_devices();
    const PhysicalDeviceInfo &chosen = devices[default_device(devices)];
    if (chosen.unusable() != nullptr || chosen.type != VK_PHYSICAL_DEVICE_TYPE_CPU) return std::nullopt;
    return "the only Vulkan device, " + chosen.name + ", runs on the CPU, where the CPU backend is faster";
}

}  // namespace

bool validation_wanted(const api::RenderOptions &options) {
    const char *env = std::getenv("CYLCAST_VALIDATE");
    return options.validate || (env != nullptr && std::string(env) == "1");
}

VulkanOptions vulkan_options(const api::RenderOptions &options) {
    VulkanOptions vulkan;
    vulkan.device = options.device;
    vulkan.validate = validation_wanted(options);
    vulkan.timeout_seconds = options.timeout_seconds;
    return vulkan;
}

void ValidationLogs::add(std::shared_ptr<const ValidationLog> log) {
    const std::lock_guard<std::mutex> hold(lock_);
    logs_.push_back(std::move(log));
}

std::size_t ValidationLogs::count() const {
    const std::lock_guard<std::mutex> hold(lock_);
    std::size_t total = 0;
    for (const auto &log : logs_) total += log->count();
    return total;
}

BackendRegistry backend_registry(const api::RenderOptions &options, ValidationLogs &logs) {
    const VulkanOptions vulkan = vulkan_options(options);
    const unsigned threads = options.threads;
    BackendRegistry registry;
    registry.add(Backend::cpu, {[threads] { return std::make_unique<CpuRenderer>(threads); }, nullptr});
    registry.add(Backend::vulkan, {[vulkan, &logs]() -> std::unique_ptr<Renderer> {
                                       auto renderer = std::make_unique<VulkanRenderer>(vulkan);
                                       logs.add(renderer->validation_log());
                                       return renderer;
                                   },
                                   [vulkan, &logs] { return cpu_device_instead(vulkan, logs); }});
    return registry;
}

std::unique_ptr<VulkanRenderer> make_vulkan_for_check(const api::RenderOptions &options, ValidationLogs &logs) {
    try {
        auto renderer = std::make_unique<VulkanRenderer>(vulkan_options(options));
        logs.add(renderer->validation_log());
        return renderer;
    } catch (const NoDeviceError &e) {
        throw NoDeviceError(std::string("check needs a Vulkan device: ") + e.what());
    }
}

void discard(std::unique_ptr<Renderer> renderer) {
    if (!renderer || !renderer->may_still_be_running()) return;
    static std::mutex lock;
    static auto *kept = new std::vector<std::unique_ptr<Renderer>>;  // never freed, on purpose
    const std::lock_guard<std::mutex> hold(lock);
    kept->push_back(std::move(renderer));
}

}  // namespace cylcast::session
