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
    // Tests only, so that a small frame takes many dispatches: the lanes of a dispatch
    // (a multiple of WORKGROUP_SIZE; 0: the device's default) and the most loop passes
    // one may take (at least 64; 0: MAX_STEP_BUDGET).
    unsigned test_lanes = 0;
    unsigned test_max_step_budget = 0;
    // Tests only: every submission first waits for an event that only
    // VulkanRenderer::test_release_submissions sets, so that one certainly outlives
    // its timeout.
    bool test_hold_submissions = false;
};

}  // namespace cylcast
