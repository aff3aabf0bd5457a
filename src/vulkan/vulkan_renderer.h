// The Vulkan backend: uploads the device scene, runs shaders/render.comp over the
// image a dispatch of scattered workgroups at a time, resuming the pixels that ran
// out of steps, and reads the pixels back.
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
    std::uint64_t submissions = 0;  // of the last render_rows, resumptions included
    // The largest LaneCounters.next the host saw after a dispatch of the last
    // render_rows: at most the chunk's pixels plus the lanes (trace_chunk).
    std::uint32_t next_high_water = 0;
};

// Pixels of a chunk (DispatchParams): 12 MiB of outputs in the pixel buffer, with a
// tail of lanes finishing their last pixels that is a fraction of a percent of it.
inline constexpr std::size_t kChunkPixels = std::size_t(1) << 18;
// About how long one submission may run: short enough to answer Ctrl-C at once and to
// stay clear of the watchdogs of desktop drivers.
inline constexpr double kSubmissionSeconds = 0.05;

class VulkanRenderer final : public Renderer {
public:
    explicit VulkanRenderer(const VulkanOptions &options);
    ~VulkanRenderer() override;
    std::string description() const override;
    // lavapipe reads the scene's large arrays where they lie (vk_context.h: import_buffer).
    bool holds_own_copy() const override { return !imported_; }
    Frame render_rows(RowRange rows) override;
    void answer(std::span<kernel::PixelOut> queries) override;
    const VulkanTimings &timings() const { return timings_; }
    // lavapipe rounds every operation as IEEE single precision does and never fuses
    // a multiply-add: its frames match the CPU backend's bit for bit.
    bool is_lavapipe() const { return driver_ == VK_DRIVER_ID_MESA_LLVMPIPE; }
    bool bit_exact_with_cpu() const override { return is_lavapipe(); }
    // The buffers freed; the last submission was waited for.
    void release_scene() override;
    // A submission outlived its timeout: the renderer keeps everything it may use.
    bool may_still_be_running() const override;
    // The validation layer's messages about this renderer's instance (none without
    // VulkanOptions::validate), those of its destruction included.
    std::shared_ptr<const ValidationLog> validation_log() const { return instance_->validation_log(); }
    std::uint32_t lanes() const { return lanes_; }
    // Tests only (VulkanOptions::test_hold_submissions): lets the held submission run
    // and waits for it, after which nothing is in use and the renderer may be freed.
    void test_release_submissions();

private:
    struct Pipeline;
    struct SceneBuffers;
    void adopt(const DeviceScene &scene) override;
    void adopt_view(const DeviceScene &scene) override;
    void bind_buffers();
    void specialize_for(const DeviceScene &scene);
    std::vector<BufferRequest> requests(const DeviceScene &scene) const;
    template <class Fill>
    void record(Fill fill);
    template <class Fill>
    void run_commands(Fill fill);
    Buffer filled_buffer(const void *data, std::size_t bytes, VkBufferUsageFlags usage, const char *what);
    void copy_through(const Buffer &staging, const void *data, std::size_t bytes, const Buffer &buffer);
    void refuse_if_stuck() const;
    Buffer light_buffer(const DeviceScene &scene, VkBufferUsageFlags usage);
    template <typename T, typename Allocator>
    Buffer scene_array(const std::vector<T, Allocator> &array, VkBufferUsageFlags usage, const char *what);
    const kernel::PixelOut *read_back(std::uint32_t pixels);
    void write_queries(std::span<const kernel::PixelOut> queries);
    void warm_up();
    void record_dispatch(const kernel::DispatchParams &d);
    void submit_and_wait();
    void trace_chunk(kernel::DispatchParams d);
    void adapt_step_budget(double seconds, bool suspended);
    unsigned max_step_budget() const;

    VulkanOptions options_;
    VulkanTimings timings_;
    VkDriverId driver_ = VkDriverId(0);
    std::unique_ptr<Instance> instance_;
    std::unique_ptr<Device> device_;
    std::unique_ptr<Pipeline> pipeline_;
    std::unique_ptr<SceneBuffers> buffers_;  // kept: a timed-out submission may still read them
    bool warmed_up_ = false;
    unsigned step_budget_ = 4096;  // adapted to the submissions' times
    std::uint32_t lanes_ = 0;      // of a dispatch: a multiple of WORKGROUP_SIZE
    bool imported_ = false;        // the buffers hold some of the scene's own arrays
    bool staged_ = false;          // device-local buffers, filled and read through copies
};

}  // namespace cylcast
