// The backends behind a small registry: render/ knows how to choose among them, not
// what they are. The session (session/backends.cpp) registers the CPU and Vulkan ones.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "render/renderer.h"

namespace cylcast {

// automatic: Vulkan on a GPU; the CPU backend where the only Vulkan device is a CPU
// implementation such as lavapipe (the CPU backend is faster there), or, with a
// warning, where this machine has no Vulkan loader, driver or device (NoDeviceError).
enum class Backend { automatic, vulkan, cpu };

struct BackendEntry {
    std::function<std::unique_ptr<Renderer>()> make;
    // For automatic: why the CPU backend should render instead of this one (the
    // device it would use is itself a CPU), or nullopt. May throw NoDeviceError.
    std::function<std::optional<std::string>()> defers_to_cpu;
};

// What `automatic` chose and why ("auto chose the CPU backend: ..."), and the
// warning it gave where it fell back for want of a device; both empty otherwise.
struct BackendChoice {
    std::string why;
    std::string warning;
};

class BackendRegistry {
public:
    void add(Backend backend, BackendEntry entry);
    // Backend::automatic chooses as above and says so in `choice`.
    std::unique_ptr<Renderer> make(Backend backend, BackendChoice &choice) const;

private:
    const BackendEntry &entry(Backend backend) const;
    std::optional<BackendEntry> cpu_, vulkan_;
};

}  // namespace cylcast
