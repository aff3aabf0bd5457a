// What the command line chooses about the Vulkan backend.
#pragma once

#include <optional>

namespace cylcast {

struct VulkanOptions {
    std::optional<unsigned> device;  // index in `cylcast devices`; default: a GPU before a CPU device
    bool validate = false;           // Khronos validation layer; any message fails the run
    double timeout_seconds = 120;    // longest wait for one submission
    // Device-local buffers filled and read through staging copies even where the host
    // could map them: the tests run the path a discrete GPU takes on lavapipe.
    bool force_staging = false;
};

}  // namespace cylcast
