// The backends a session renders with: the CPU and Vulkan renderers registered
// (render/backends.h) with the session's options, and the Vulkan one alone for check.
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include "cylcast/session.h"
#include "render/backends.h"
#include "vulkan/vulkan_renderer.h"

namespace cylcast::session {

// CYLCAST_VALIDATE=1 validates every Vulkan run, as if validation were asked for:
// the tests set it for everything they run.
bool validation_wanted(const api::RenderOptions &options);

// The validation logs of every Vulkan instance a session made (its renderers', and
// the probe of Backend::automatic), kept past the instances: their destruction's
// messages (leaks) count too. Instances are made on the build's thread.
class ValidationLogs {
public:
    void add(std::shared_ptr<const ValidationLog> log);
    std::size_t count() const;

private:
    mutable std::mutex lock_;
    std::vector<std::shared_ptr<const ValidationLog>> logs_;
};

VulkanOptions vulkan_options(const api::RenderOptions &options);
BackendRegistry backend_registry(const api::RenderOptions &options, ValidationLogs &logs);
// check's renderer: NoDeviceError says that check needs one.
std::unique_ptr<VulkanRenderer> make_vulkan_for_check(const api::RenderOptions &options, ValidationLogs &logs);

// A renderer whose render failed is freed, unless a submission may still be running
// on the device (past the timeout): that one is kept, never destroyed under the
// device, until the process exits.
void discard(std::unique_ptr<Renderer> renderer);

}  // namespace cylcast::session
