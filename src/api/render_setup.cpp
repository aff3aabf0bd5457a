#include "api/render_setup.h"

#include <cstdlib>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "api/scene_data.h"
#include "scene/framing.h"
#include "util/error.h"
#include "vulkan/vk_context.h"

namespace cylcast::api {
namespace {

// CYLCAST_VALIDATE=1 validates every Vulkan render, as it does the command line's:
// the tests set it.
bool validation_requested_by_environment() {
    const char *env = std::getenv("CYLCAST_VALIDATE");
    return env != nullptr && std::string(env) == "1";
}

}  // namespace

cylcast::RendererOptions renderer_options(const RenderOptions &options, cylcast::Backend backend) {
    cylcast::RendererOptions o;
    o.backend = backend;
    o.threads = options.threads;
    o.vulkan.device = options.device;
    o.vulkan.validate = options.validate || validation_requested_by_environment();
    o.vulkan.timeout_seconds = options.timeout_seconds;
    return o;
}

cylcast::Scene framed_scene(const Scene &scene, const RenderShape &shape) {
    cylcast::Scene s = scene.data().scene;  // a copy: preparing a scene consumes it
    RenderShape completed = shape;
    completed.threads = shape.threads != 0 ? shape.threads : std::max(1u, std::thread::hardware_concurrency());
    check_resource_limits(scene.data().source, s, completed, available_memory());
    frame_scene(s, {});
    return s;
}

ValidationWatch::ValidationWatch(const RenderOptions &options)
    : on_(options.validate || validation_requested_by_environment()), before_(validation_message_count()) {}

void ValidationWatch::check() const {
    const std::size_t messages = validation_message_count() - before_;
    if (on_ && messages > 0) {
        throw RenderError("the Vulkan validation layer reported " + std::to_string(messages) + " message(s)");
    }
}

void keep(std::unique_ptr<cylcast::Renderer> renderer) {
    static std::mutex lock;
    static auto *kept = new std::vector<std::unique_ptr<cylcast::Renderer>>;  // never freed, on purpose
    const std::lock_guard<std::mutex> hold(lock);
    kept->push_back(std::move(renderer));
}

}  // namespace cylcast::api
