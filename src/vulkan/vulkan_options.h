// What the command line chooses about the Vulkan backend.
#pragma once

#include <optional>

namespace cylcast {

struct VulkanOptions {
    std::optional<unsigned> device;  // index in `cylcast devices`; default: a GPU before a CPU device
    bool validate = false;           // Khronos validation layer; any message fails the run
    double timeout_seconds = 120;    // longest wait for one submission
};

}  // namespace cylcast
