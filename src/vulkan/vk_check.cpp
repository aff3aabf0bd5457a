#include "vulkan/vk_check.h"

#include <string>

#include "util/error.h"

namespace cylcast {

const char *vk_result_name(VkResult result) {
    switch (result) {
#define CYLCAST_RESULT(name) \
    case name:               \
        return #name;
        CYLCAST_RESULT(VK_SUCCESS)
        CYLCAST_RESULT(VK_NOT_READY)
        CYLCAST_RESULT(VK_TIMEOUT)
        CYLCAST_RESULT(VK_EVENT_SET)
        CYLCAST_RESULT(VK_EVENT_RESET)
        CYLCAST_RESULT(VK_INCOMPLETE)
        CYLCAST_RESULT(VK_ERROR_OUT_OF_HOST_MEMORY)
        CYLCAST_RESULT(VK_ERROR_OUT_OF_DEVICE_MEMORY)
        CYLCAST_RESULT(VK_ERROR_INITIALIZATION_FAILED)
        CYLCAST_RESULT(VK_ERROR_DEVICE_LOST)
        CYLCAST_RESULT(VK_ERROR_MEMORY_MAP_FAILED)
        CYLCAST_RESULT(VK_ERROR_LAYER_NOT_PRESENT)
        CYLCAST_RESULT(VK_ERROR_EXTENSION_NOT_PRESENT)
        CYLCAST_RESULT(VK_ERROR_FEATURE_NOT_PRESENT)
        CYLCAST_RESULT(VK_ERROR_INCOMPATIBLE_DRIVER)
        CYLCAST_RESULT(VK_ERROR_TOO_MANY_OBJECTS)
        CYLCAST_RESULT(VK_ERROR_FORMAT_NOT_SUPPORTED)
        CYLCAST_RESULT(VK_ERROR_FRAGMENTED_POOL)
        CYLCAST_RESULT(VK_ERROR_UNKNOWN)
        CYLCAST_RESULT(VK_ERROR_OUT_OF_POOL_MEMORY)
        CYLCAST_RESULT(VK_ERROR_INVALID_EXTERNAL_HANDLE)
        CYLCAST_RESULT(VK_ERROR_FRAGMENTATION)
        CYLCAST_RESULT(VK_ERROR_INVALID_OPAQUE_CAPTURE_ADDRESS)
        CYLCAST_RESULT(VK_PIPELINE_COMPILE_REQUIRED)
        CYLCAST_RESULT(VK_ERROR_VALIDATION_FAILED_EXT)
        CYLCAST_RESULT(VK_ERROR_INVALID_SHADER_NV)
        CYLCAST_RESULT(VK_ERROR_NOT_PERMITTED_KHR)
#undef CYLCAST_RESULT
        default:
            return "unknown VkResult";
    }
}

void vk_check(VkResult result, const char *call) {
    if (result == VK_SUCCESS) return;
    std::string message = std::string(call) + ": " + vk_result_name(result);
    if (message.ends_with("unknown VkResult")) message += " " + std::to_string(int(result));
    throw RenderError(message);
}

}  // namespace cylcast
