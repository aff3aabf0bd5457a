// What a backend is: it turns a DeviceScene into Frames. The CPU backend
// (cpu/cpu_renderer.h) and the Vulkan backend (vulkan/vulkan_renderer.h) run the
// same kernel, so their frames can be compared bit for bit (image/image_diff.h).
// This layer knows neither: the session (session/backends.cpp) registers them
// (render/backends.h).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <span>
#include <string>

#include "frame/frame.h"
#include "render/frame_setup.h"

namespace cylcast {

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
    // Whether work it submitted may still be running (a wait that timed out): then
    // destroying it would free memory a device may still use, so it is kept instead.
    virtual bool may_still_be_running() const { return false; }
    // Whether its frames match the CPU backend's bit for bit, as lavapipe's do (it
    // rounds as IEEE single precision does and never fuses a multiply-add).
    virtual bool bit_exact_with_cpu() const { return true; }
    // Lets go of what set_scene gave it (the Vulkan backend's buffers); set_scene again
    // before the next render.
    virtual void release_scene() {}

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
    // Ray queries against the scene set, whose frame is in MODE_RAYS, each answered in
    // its place (kernel/trace.h: ray queries). Progress is not reported.
    virtual void answer(std::span<kernel::PixelOut> queries) = 0;
    Frame render(const DeviceScene &scene) {
        set_scene(scene);
        return render_rows({0, frame_.height});
    }

protected:
    virtual void adopt(const DeviceScene &scene) = 0;
    virtual void adopt_view(const DeviceScene &scene) = 0;
    kernel::FrameParams frame_{};  // of the scene set
};

}  // namespace cylcast
