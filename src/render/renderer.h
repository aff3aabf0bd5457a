// What a backend is: it turns a DeviceScene into a Frame. The CPU backend
// (cpu/cpu_renderer.h) and the Vulkan backend (vulkan/vulkan_renderer.h) run the
// same kernel, so their frames can be compared bit for bit (image/image_diff.h).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/frame_setup.h"
#include "vulkan/vulkan_options.h"

namespace cylcast {

// The rendered pixels, row-major from the top-left, with every AOV.
struct Frame {
    unsigned width = 0;
    unsigned height = 0;
    std::vector<kernel::PixelOut> pixels;
};

class Renderer {
public:
    virtual ~Renderer() = default;
    virtual std::string description() const = 0;  // "cpu, 2 threads", "vulkan: llvmpipe (LLVM 15.0.6, 256 bits)"
    virtual Frame render(const DeviceScene &scene) = 0;
};

enum class Backend { vulkan, cpu };

struct RendererOptions {
    Backend backend = Backend::vulkan;
    unsigned threads = 0;  // cpu: 0 means one per hardware thread
    VulkanOptions vulkan;
};

std::unique_ptr<Renderer> make_renderer(const RendererOptions &options);

}  // namespace cylcast
