// The Vulkan backend: uploads the device scene, runs shaders/render.comp over the
// image tile by tile, and reads the pixels back.
#pragma once

#include <memory>
#include <optional>

#include "render/renderer.h"
#include "vulkan/vk_context.h"
#include "vulkan/vulkan_options.h"

namespace cylcast {

// Where the time of a Vulkan render goes, in milliseconds; the benchmark prints it.
struct VulkanTimings {
    double instance = 0;        // vkCreateInstance (and the validation layer)
    double device = 0;          // vkCreateDevice
    double pipeline = 0;        // shader module, layouts, vkCreateComputePipelines
    double upload = 0;          // buffers created and filled
    double first_dispatch = 0;  // an empty dispatch: the driver's compile (lavapipe JITs here)
    double trace = 0;           // submissions of the real work, waited for
    double readback = 0;        // copying pixels out of mapped memory
};

// lavapipe silently ends an invocation after 65535 loop iterations, all loops
// counted. Scenes whose whole pixel fits under this bound run in one dispatch per
// tile, those whose sample fits one dispatch per sample; larger ones run stage by
// stage, each dispatch over a slice of the cylinders.
inline constexpr std::uint64_t kMaxLoopIterations = 60000;
inline constexpr unsigned kCylindersPerDispatch = 16384;

// As much of a pixel per dispatch as that limit allows.
enum class DispatchPlan { whole_pixel, whole_sample, staged };
DispatchPlan plan_dispatches(const kernel::FrameParams &frame);
// Pixels per tile side: buffers stay small and each submission short.
inline constexpr unsigned kTileSide = 512;

class VulkanRenderer final : public Renderer {
public:
    explicit VulkanRenderer(const VulkanOptions &options);
    ~VulkanRenderer() override;
    std::string description() const override;
    Frame render_rows(const DeviceScene &scene, RowRange rows) override;
    const VulkanTimings &timings() const { return timings_; }
    // lavapipe rounds every operation as IEEE single precision does and never fuses
    // a multiply-add: its frames match the CPU backend's bit for bit.
    bool is_lavapipe() const { return driver_ == VK_DRIVER_ID_MESA_LLVMPIPE; }

private:
    struct Pipeline;
    struct SceneBuffers;
    void upload(const DeviceScene &scene, std::size_t tile_pixels);
    void warm_up();
    void begin_commands(kernel::DispatchParams &d, unsigned x, unsigned y, unsigned w, unsigned h);
    void dispatch(const kernel::DispatchParams &d);
    void record_tile(const DeviceScene &scene, unsigned x, unsigned y, unsigned w, unsigned h);
    void submit_and_wait();

    VulkanOptions options_;
    VulkanTimings timings_;
    VkDriverId driver_ = VkDriverId(0);
    std::unique_ptr<Instance> instance_;
    std::unique_ptr<Device> device_;
    std::unique_ptr<Pipeline> pipeline_;
    std::unique_ptr<SceneBuffers> buffers_;  // kept: a timed-out submission may still read them
    bool warmed_up_ = false;
};

}  // namespace cylcast
