#include "vulkan/vulkan_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>

#include "render_comp_spv.h"  // generated at build time from shaders/render.comp
#include "util/error.h"
#include "util/stopwatch.h"
#include "vulkan/vk_check.h"

namespace cylcast {
namespace {

constexpr uint32_t kBindingCount = 5;   // frame, cylinders, lights, states, pixels

// Rays traced per pixel: the colour samples, and the centre ray when there are several.
std::uint64_t passes(const kernel::FrameParams &f) {
    std::uint64_t samples = kernel::sample_count(f);
    return samples > 1 ? samples + 1 : samples;
}

// Bounds on the loop iterations of one invocation, counting each loop's exit test as
// one more. kernel::trace_sample: the nearest-hit loop (N + 1), the light loop
// (L + 1) and per light a shadow loop (N + 1), together (L + 1)(N + 2).
std::uint64_t sample_iterations(const kernel::FrameParams &f) {
    return (std::uint64_t(f.light_count) + 1) * (std::uint64_t(f.cylinder_count) + 2);
}

// kernel::trace_pixel: the sample loop around trace_sample.
std::uint64_t pixel_iterations(const kernel::FrameParams &f) {
    return passes(f) * (sample_iterations(f) + 1) + 1;
}

// Lights one shadow dispatch over all `cylinders` may test: the light loop (g + 1)
// and g shadow loops (N + 1), g (N + 2) + 1 in all.
unsigned lights_per_dispatch(unsigned cylinders) {
    return unsigned(std::max<std::uint64_t>(1, (kMaxLoopIterations - 1) / (std::uint64_t(cylinders) + 2)));
}

// A stride coprime to `count` near its golden section: neighbouring workgroups land
// far apart in lavapipe's contiguous split of workgroups over threads.
uint32_t shuffle_stride(uint32_t count) {
    uint32_t stride = std::max(1u, uint32_t(std::lround(count * 0.618)));
    while (std::gcd(stride, count) != 1) --stride;
    return stride;
}

}  // namespace

DispatchPlan plan_dispatches(const kernel::FrameParams &frame) {
    if (pixel_iterations(frame) <= kMaxLoopIterations) return DispatchPlan::whole_pixel;
    return sample_iterations(frame) <= kMaxLoopIterations ? DispatchPlan::whole_sample : DispatchPlan::staged;
}

struct VulkanRenderer::Pipeline {
    DeviceHandle<VkDescriptorSetLayout, vkDestroyDescriptorSetLayout> set_layout;
    DeviceHandle<VkPipelineLayout, vkDestroyPipelineLayout> layout;
    DeviceHandle<VkPipeline, vkDestroyPipeline> pipeline;
    DeviceHandle<VkDescriptorPool, vkDestroyDescriptorPool> descriptor_pool;
    VkDescriptorSet descriptor_set = VK_NULL_HANDLE;  // freed with the pool
    DeviceHandle<VkCommandPool, vkDestroyCommandPool> command_pool;
    VkCommandBuffer commands = VK_NULL_HANDLE;  // freed with the pool
    DeviceHandle<VkFence, vkDestroyFence> fence;
    bool stuck = false;  // a submission outlived its timeout: the device may still use everything
};

struct VulkanRenderer::SceneBuffers {
    Buffer frame, cylinders, lights, states, pixels;
};

namespace {

DeviceHandle<VkDescriptorSetLayout, vkDestroyDescriptorSetLayout> make_set_layout(VkDevice device) {
    VkDescriptorSetLayoutBinding bindings[kBindingCount]{};
    for (uint32_t i = 0; i < kBindingCount; ++i) {
        bindings[i].binding = i;
        bindings[i].descriptorType = i == 0 ? VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        bindings[i].descriptorCount = 1;
        bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    }
    VkDescriptorSetLayoutCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    info.bindingCount = kBindingCount;
    info.pBindings = bindings;
    VkDescriptorSetLayout layout;
    vk_check(vkCreateDescriptorSetLayout(device, &info, nullptr, &layout), "vkCreateDescriptorSetLayout");
    return {device, layout};
}

DeviceHandle<VkPipelineLayout, vkDestroyPipelineLayout> make_pipeline_layout(VkDevice device,
                                                                              VkDescriptorSetLayout set_layout) {
    VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(kernel::DispatchParams)};
    VkPipelineLayoutCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    info.setLayoutCount = 1;
    info.pSetLayouts = &set_layout;
    info.pushConstantRangeCount = 1;
    info.pPushConstantRanges = &push;
    VkPipelineLayout layout;
    vk_check(vkCreatePipelineLayout(device, &info, nullptr, &layout), "vkCreatePipelineLayout");
    return {device, layout};
}

DeviceHandle<VkPipeline, vkDestroyPipeline> make_compute_pipeline(VkDevice device, VkPipelineLayout layout) {
    VkShaderModuleCreateInfo module_info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    module_info.codeSize = sizeof(render_comp_spv);
    module_info.pCode = render_comp_spv;
    VkShaderModule raw_module;
    vk_check(vkCreateShaderModule(device, &module_info, nullptr, &raw_module), "vkCreateShaderModule");
    DeviceHandle<VkShaderModule, vkDestroyShaderModule> module(device, raw_module);

    VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    info.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    info.stage.module = module.get();
    info.stage.pName = "main";
    info.layout = layout;
    VkPipeline pipeline;
    vk_check(vkCreateComputePipelines(device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline), "vkCreateComputePipelines");
    return {device, pipeline};
}

DeviceHandle<VkDescriptorPool, vkDestroyDescriptorPool> make_descriptor_pool(VkDevice device) {
    VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1},
                                    {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kBindingCount - 1}};
    VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    info.maxSets = 1;
    info.poolSizeCount = 2;
    info.pPoolSizes = sizes;
    VkDescriptorPool pool;
    vk_check(vkCreateDescriptorPool(device, &info, nullptr, &pool), "vkCreateDescriptorPool");
    return {device, pool};
}

VkDescriptorSet allocate_descriptor_set(VkDevice device, VkDescriptorPool pool, VkDescriptorSetLayout layout) {
    VkDescriptorSetAllocateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    info.descriptorPool = pool;
    info.descriptorSetCount = 1;
    info.pSetLayouts = &layout;
    VkDescriptorSet set;
    vk_check(vkAllocateDescriptorSets(device, &info, &set), "vkAllocateDescriptorSets");
    return set;
}

DeviceHandle<VkCommandPool, vkDestroyCommandPool> make_command_pool(VkDevice device, uint32_t family) {
    VkCommandPoolCreateInfo info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    info.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    info.queueFamilyIndex = family;
    VkCommandPool pool;
    vk_check(vkCreateCommandPool(device, &info, nullptr, &pool), "vkCreateCommandPool");
    return {device, pool};
}

VkCommandBuffer allocate_command_buffer(VkDevice device, VkCommandPool pool) {
    VkCommandBufferAllocateInfo info{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    info.commandPool = pool;
    info.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    info.commandBufferCount = 1;
    VkCommandBuffer commands;
    vk_check(vkAllocateCommandBuffers(device, &info, &commands), "vkAllocateCommandBuffers");
    return commands;
}

DeviceHandle<VkFence, vkDestroyFence> make_fence(VkDevice device) {
    VkFenceCreateInfo info{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    VkFence fence;
    vk_check(vkCreateFence(device, &info, nullptr, &fence), "vkCreateFence");
    return {device, fence};
}

// Makes every shader write before it visible to what comes after: each dispatch
// reads and writes the per-pixel state the previous one left.
void barrier(VkCommandBuffer commands, VkPipelineStageFlags dst_stage, VkAccessFlags dst_access) {
    VkMemoryBarrier memory{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    memory.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    memory.dstAccessMask = dst_access;
    vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, dst_stage, 0, 1, &memory, 0, nullptr, 0,
                         nullptr);
}

template <typename T>
Buffer upload_array(const Device &device, const T *data, std::size_t count, VkBufferUsageFlags usage, const char *what) {
    // Vulkan has no empty buffers: an empty array still gets one (unread) element.
    Buffer buffer = device.create_buffer(std::max<std::size_t>(count, 1) * sizeof(T), usage, what);
    if (count > 0) std::memcpy(buffer.mapped, data, count * sizeof(T));
    return buffer;
}

void check_fits(const Device &device, std::size_t count, std::size_t element_size, const char *what) {
    std::size_t limit = device.limits().maxStorageBufferRange;
    if (count * element_size > limit) {
        throw RenderError(std::string("the scene's ") + what + " need " + std::to_string(count * element_size) +
                          " bytes, over this device's maxStorageBufferRange of " + std::to_string(limit) +
                          " bytes: at most " + std::to_string(limit / element_size) + " fit");
    }
}

void write_descriptors(VkDevice device, VkDescriptorSet set, const Buffer *const (&buffers)[kBindingCount]) {
    VkDescriptorBufferInfo infos[kBindingCount];
    VkWriteDescriptorSet writes[kBindingCount];
    for (uint32_t i = 0; i < kBindingCount; ++i) {
        infos[i] = {buffers[i]->buffer.get(), 0, VK_WHOLE_SIZE};
        writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[i].dstSet = set;
        writes[i].dstBinding = i;
        writes[i].descriptorCount = 1;
        writes[i].descriptorType = i == 0 ? VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        writes[i].pBufferInfo = &infos[i];
    }
    vkUpdateDescriptorSets(device, kBindingCount, writes, 0, nullptr);
}

// The dispatches of one sample taken apart: the nearest hit slice by slice over the
// cylinders, the shadow tests (as many lights a dispatch as the loop budget allows
// when one slice holds every cylinder, else one light slice by slice), the resolve.
template <typename Dispatch>
void record_stages(const DeviceScene &scene, kernel::DispatchParams &d, const Dispatch &dispatch) {
    const unsigned count = scene.frame.cylinder_count;
    auto over_slices = [&] {  // an empty list is still one dispatch: the first slice resets the state
        for (d.first = 0; d.first == 0 || d.first < count; d.first += kCylindersPerDispatch) {
            d.last = std::min(count, d.first + kCylindersPerDispatch);
            dispatch();
        }
    };
    d.stage = kernel::STAGE_NEAREST;
    over_slices();
    d.stage = kernel::STAGE_SHADOW;
    unsigned lights = d.sample_index == kernel::SAMPLE_CENTRE ? 0 : scene.frame.light_count;
    unsigned per_dispatch = count <= kCylindersPerDispatch ? lights_per_dispatch(count) : 1;
    for (d.first_light = 0; d.first_light < lights; d.first_light = d.last_light) {
        d.last_light = std::min(lights, d.first_light + per_dispatch);
        over_slices();
    }
    d.stage = kernel::STAGE_RESOLVE;
    d.first = d.last = 0;
    dispatch();
}

}  // namespace

VulkanRenderer::VulkanRenderer(const VulkanOptions &options) : options_(options) {
    Stopwatch watch;
    instance_ = std::make_unique<Instance>(options.validate);
    timings_.instance = watch.milliseconds();

    std::vector<PhysicalDeviceInfo> devices = instance_->physical_devices();
    if (devices.empty()) throw RenderError("no Vulkan device found (is mesa-vulkan-drivers installed?)");
    unsigned index = options.device.value_or(default_device(devices));
    if (index >= devices.size()) {
        throw InputError("--device " + std::to_string(index) + " does not exist: there are " +
                         std::to_string(devices.size()) + " devices (see `cylcast devices`)");
    }
    if (!devices[index].compute_family) {
        throw InputError("--device " + std::to_string(index) + " (" + devices[index].name + ") has no compute queue");
    }
    driver_ = devices[index].driver;
    watch.restart();
    device_ = std::make_unique<Device>(*instance_, devices[index]);
    timings_.device = watch.milliseconds();

    watch.restart();
    VkDevice dev = device_->get();
    pipeline_ = std::make_unique<Pipeline>();
    Pipeline &p = *pipeline_;
    p.set_layout = make_set_layout(dev);
    p.layout = make_pipeline_layout(dev, p.set_layout.get());
    p.pipeline = make_compute_pipeline(dev, p.layout.get());
    p.descriptor_pool = make_descriptor_pool(dev);
    p.descriptor_set = allocate_descriptor_set(dev, p.descriptor_pool.get(), p.set_layout.get());
    p.command_pool = make_command_pool(dev, device_->queue_family());
    p.commands = allocate_command_buffer(dev, p.command_pool.get());
    p.fence = make_fence(dev);
    timings_.pipeline = watch.milliseconds();
}

VulkanRenderer::~VulkanRenderer() {
    if (pipeline_ && pipeline_->stuck) {
        // Destroying objects a running submission uses is undefined; the process is
        // about to report the timeout and exit, so leave them to it.
        (void)buffers_.release();
        (void)pipeline_.release();
        (void)device_.release();
        (void)instance_.release();
    }
}

std::string VulkanRenderer::description() const {
    return "vulkan: " + device_->name();
}

void VulkanRenderer::submit_and_wait() {
    Pipeline &p = *pipeline_;
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &p.commands;
    VkFence fence = p.fence.get();
    vk_check(vkResetFences(device_->get(), 1, &fence), "vkResetFences");
    vk_check(vkQueueSubmit(device_->queue(), 1, &submit, fence), "vkQueueSubmit");
    auto timeout = uint64_t(options_.timeout_seconds * 1e9);
    VkResult waited = vkWaitForFences(device_->get(), 1, &fence, VK_TRUE, timeout);
    if (waited == VK_TIMEOUT) {
        p.stuck = true;
        char limit[32];
        std::snprintf(limit, sizeof limit, "%g", options_.timeout_seconds);
        throw RenderError(std::string("vkWaitForFences: VK_TIMEOUT: a submission ran longer than ") + limit +
                          " s (raise --timeout)");
    }
    vk_check(waited, "vkWaitForFences");
}

void VulkanRenderer::begin_commands(kernel::DispatchParams &d, unsigned x, unsigned y, unsigned w, unsigned h) {
    Pipeline &p = *pipeline_;
    vk_check(vkResetCommandBuffer(p.commands, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vk_check(vkBeginCommandBuffer(p.commands, &begin), "vkBeginCommandBuffer");
    vkCmdBindPipeline(p.commands, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline.get());
    vkCmdBindDescriptorSets(p.commands, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout.get(), 0, 1, &p.descriptor_set, 0,
                            nullptr);
    d = {};
    d.tile_x = x;
    d.tile_y = y;
    d.tile_width = w;
    d.tile_height = h;
    d.workgroups_x = std::max(1u, (w + WORKGROUP_WIDTH - 1) / WORKGROUP_WIDTH);
    d.workgroups_y = std::max(1u, (h + WORKGROUP_HEIGHT - 1) / WORKGROUP_HEIGHT);
    d.shuffle_stride = shuffle_stride(d.workgroups_x * d.workgroups_y);
}

void VulkanRenderer::dispatch(const kernel::DispatchParams &d) {
    Pipeline &p = *pipeline_;
    barrier(p.commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
    vkCmdPushConstants(p.commands, p.layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(d), &d);
    vkCmdDispatch(p.commands, d.workgroups_x, d.workgroups_y, 1);
}

void VulkanRenderer::record_tile(const DeviceScene &scene, unsigned x, unsigned y, unsigned w, unsigned h) {
    kernel::DispatchParams d;
    begin_commands(d, x, y, w, h);
    const kernel::FrameParams &f = scene.frame;
    DispatchPlan plan = plan_dispatches(f);
    if (plan == DispatchPlan::whole_pixel) {
        d.stage = kernel::STAGE_WHOLE_PIXEL;
        dispatch(d);
    }
    for (std::uint64_t s = 0; plan != DispatchPlan::whole_pixel && s < passes(f); ++s) {
        d.sample_index = s < kernel::sample_count(f) ? unsigned(s) : kernel::SAMPLE_CENTRE;
        if (plan == DispatchPlan::whole_sample) {
            d.stage = kernel::STAGE_WHOLE_SAMPLE;
            dispatch(d);
        } else {
            record_stages(scene, d, [&] { dispatch(d); });
        }
    }
    barrier(pipeline_->commands, VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
    vk_check(vkEndCommandBuffer(pipeline_->commands), "vkEndCommandBuffer");
}

// One dispatch over an empty tile: every invocation returns at once, so what it
// costs is the driver's work on first use of the pipeline.
void VulkanRenderer::warm_up() {
    Stopwatch watch;
    kernel::DispatchParams d;
    begin_commands(d, 0, 0, 0, 0);
    d.stage = kernel::STAGE_WHOLE_PIXEL;
    dispatch(d);
    vk_check(vkEndCommandBuffer(pipeline_->commands), "vkEndCommandBuffer");
    submit_and_wait();
    timings_.first_dispatch = watch.milliseconds();
    warmed_up_ = true;
}

void VulkanRenderer::upload(const DeviceScene &scene, std::size_t tile_pixels) {
    const Device &dev = *device_;
    check_fits(dev, scene.cylinders.size(), sizeof(kernel::Cylinder), "cylinders");
    check_fits(dev, scene.lights.size(), sizeof(kernel::Light), "lights");
    Stopwatch watch;
    const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    buffers_.reset();  // the last submission was waited for: nothing uses them
    buffers_ = std::make_unique<SceneBuffers>(SceneBuffers{
        upload_array(dev, &scene.frame, 1, VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, "frame parameters"),
        upload_array(dev, scene.cylinders.data(), scene.cylinders.size(), storage, "cylinder"),
        upload_array(dev, scene.lights.data(), scene.lights.size(), storage, "light"),
        dev.create_buffer(tile_pixels * sizeof(kernel::TraceState), storage, "trace state"),
        dev.create_buffer(tile_pixels * sizeof(kernel::PixelOut), storage, "pixel"),
    });
    const SceneBuffers &b = *buffers_;
    write_descriptors(dev.get(), pipeline_->descriptor_set, {&b.frame, &b.cylinders, &b.lights, &b.states, &b.pixels});
    timings_.upload = watch.milliseconds();
}

Frame VulkanRenderer::render_rows(const DeviceScene &scene, RowRange rows) {
    upload(scene, std::size_t(std::min(kTileSide, scene.width())) * std::min(kTileSide, std::max(1u, rows.count)));
    if (!warmed_up_) warm_up();

    Frame frame;
    frame.width = scene.width();
    frame.height = rows.count;
    frame.first_row = rows.first;
    frame.pixels.resize(std::size_t(frame.width) * frame.height);
    timings_.trace = timings_.readback = 0;
    for (unsigned y = 0; y < frame.height; y += kTileSide) {
        for (unsigned x = 0; x < frame.width; x += kTileSide) {
            unsigned w = std::min(kTileSide, frame.width - x);
            unsigned h = std::min(kTileSide, frame.height - y);
            Stopwatch watch;
            record_tile(scene, x, rows.first + y, w, h);
            submit_and_wait();
            timings_.trace += watch.milliseconds();

            watch.restart();
            auto *tile = static_cast<const kernel::PixelOut *>(buffers_->pixels.mapped);
            for (unsigned row = 0; row < h; ++row) {
                std::copy_n(tile + std::size_t(row) * w, w, frame.pixels.begin() + std::size_t(y + row) * frame.width + x);
            }
            timings_.readback += watch.milliseconds();
        }
    }
    return frame;
}

}  // namespace cylcast
