#!/bin/sh
# Every device-level Vulkan call in src/vulkan/ goes through its device's own table
# (Device::fn), every instance-level one through its instance's (Instance::fn), so
# that devices and instances on several threads never share a function pointer.
# volk's process-wide pointers are written once, at start-up (vk_context.cpp:
# load_vulkan_loader); the others stay null, so a bare call would crash. Only the
# loader's global functions are called bare. Run by ctest with the source directory.
set -eu
cd "$1"
bare=$(grep -noE '(^|[^.>[:alnum:]_])vk[A-Z][A-Za-z0-9]*[[:space:]]*\(' src/vulkan/*.cpp src/vulkan/*.h |
       grep -vE ':.?(vkCreateInstance|vkEnumerateInstanceLayerProperties|vkGetInstanceProcAddr)[[:space:]]*\($' || true)
reloads=$(grep -nE 'volkLoad(Instance|InstanceOnly|Device)[[:space:]]*\(' src/vulkan/*.cpp src/vulkan/*.h || true)
if [ -n "$bare$reloads" ]; then
    echo "Vulkan calls through volk's process-wide pointers (call them through Device::fn or Instance::fn):"
    printf '%s\n' "$bare" "$reloads" | grep .
    exit 1
fi
echo "every Vulkan call in src/vulkan/ goes through a device's or an instance's table"
