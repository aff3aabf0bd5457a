// volk's function pointers and loader, compiled once (libvulkan-volk-dev ships it as
// source). vk_context.cpp calls volkInitialize before the first Vulkan call.
#define VOLK_IMPLEMENTATION
#include <volk.h>
