// Every VkResult is checked, in every build type, and a failure names the call
// and the result: "vkCreateDevice: VK_ERROR_INITIALIZATION_FAILED".
#pragma once

#include <volk.h>

namespace cylcast {

const char *vk_result_name(VkResult result);

// Throws RenderError unless result is VK_SUCCESS.
void vk_check(VkResult result, const char *call);

}  // namespace cylcast
