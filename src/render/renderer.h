// What a backend is: it turns a DeviceScene into a Frame. The CPU backend
// (cpu/cpu_renderer.h) and the Vulkan backend (vulkan/vulkan_renderer.h) run the
// same kernel, so their frames can be compared bit for bit (image/image_diff.h).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/frame_setup.h"
#include "util/huge_pages.h"
#include "vulkan/vulkan_options.h"

namespace cylcast {

// Rows [first, first + count) of the image.
struct RowRange {
    unsigned first = 0;
    unsigned count = 0;
};

// Rendered pixels with every AOV, row-major from the top-left of the rows rendered.
struct Frame {
    unsigned width = 0;
    unsigned height = 0;     // rows in this frame
    unsigned first_row = 0;  // of the image
    // Behind a transparent background, a pixel's alpha is its coverage over this many
    // colour samples; 0: the background is opaque.
    unsigned alpha_samples = 0;
    LargeVector<kernel::PixelOut> pixels;
};

// What a long render reports and obeys while it runs: progress in pixels finished
// (increments, from the rendering thread), and a flag that stops it with Cancelled.
struct RenderControl {
    std::function<void(std::uint64_t pixels)> progress;
    const std::atomic<bool> *cancel = nullptr;
    bool cancelled() const { return cancel != nullptr && cancel->load(std::memory_order_relaxed); }
};

class Renderer {
public:
    virtual ~Renderer() = default;
    RenderControl control;
    virtual std::string description() const = 0;  // "cpu, 2 threads", "vulkan: llvmpipe (LLVM 15.0.6, 256 bits)"
    // Whether it walks the scene's wide layout (add_wide_layout), where the scene has one.
    virtual bool walks_wide_layout() const { return false; }

    // The scene it renders until the next set_scene. The CPU backend reads the scene
    // where it is, so it must live on; the Vulkan backend copies it to the device here,
    // after which the caller may free it (holds_own_copy).
    void set_scene(const DeviceScene &scene) {
        frame_ = scene.frame;
        adopt(scene);
    }
    virtual bool holds_own_copy() const { return false; }
    // Another view of the scene set (frame_setup.h: set_view): only the camera and
    // the lights differ. The CPU backend reads `scene` where it is; the Vulkan backend
    // needs only its frame and lights.
    void set_view(const DeviceScene &scene) {
        frame_ = scene.frame;
        adopt_view(scene);
    }
    // Rows of the scene set.
    virtual Frame render_rows(RowRange rows) = 0;
    // Whether work it submitted may still run, after a failure: a device that outlived
    // a submission's timeout may still read and write the renderer's memory, which
    // must then never be freed.
    virtual bool may_still_be_running() const { return false; }
    Frame render(const DeviceScene &scene) {
        set_scene(scene);
        return render_rows({0, frame_.height});
    }

protected:
    virtual void adopt(const DeviceScene &scene) = 0;
    virtual void adopt_view(const DeviceScene &scene) = 0;
    kernel::FrameParams frame_{};  // of the scene set
};

// The image cut into bands of `rows` rows; by default (0) each band's Frame (32 bytes
// a pixel) stays near `budget` bytes, so a 16384x16384 image is never held whole in
// that form.
inline constexpr std::size_t kCheckBandBytes = std::size_t(256) << 20;
// `render` keeps one AOV of each band, so smaller bands cost it nothing but memory.
inline constexpr std::size_t kRenderBandBytes = std::size_t(16) << 20;
std::vector<RowRange> bands(unsigned width, unsigned height, unsigned rows = 0, std::size_t budget = kCheckBandBytes);

// automatic: Vulkan on a GPU; the CPU backend where the only Vulkan device is a CPU
// implementation such as lavapipe (the CPU backend is faster there), or, with a
// warning on stderr, where this machine has no Vulkan loader, driver or device
// (NoDeviceError). A device named with --device is used.
enum class Backend { automatic, vulkan, cpu };

struct RendererOptions {
    Backend backend = Backend::vulkan;
    unsigned threads = 0;  // cpu: 0 means one per hardware thread
    VulkanOptions vulkan;
    std::string *choice = nullptr;  // where set, automatic says what it chose and why
};

std::unique_ptr<Renderer> make_renderer(const RendererOptions &options);

}  // namespace cylcast
