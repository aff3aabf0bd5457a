#include "vulkan/vulkan_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <malloc.h>

#include "render_comp_spv.h"        // generated at build time from shaders/render.comp
#include "render_plain_comp_spv.h"  // the same without the figure's features
#include "util/error.h"
#include "util/text.h"
#include "util/stopwatch.h"
#include "vulkan/vk_check.h"

namespace cylcast {
namespace {

constexpr uint32_t kBindingCount = 9;
// frame, cylinders, lights, nodes, lane slots, pixels, lane counters, dispatch, shapes. The
// frame's and the dispatch's parameters are storage buffers, not a uniform buffer and
// push constants: lavapipe compiles a shader anew, for every dispatch, with the
// values of the uniforms that its branches test put in as constants. lavapipe turns an
// SSBO load at an address that differs between lanes into a loop over the lanes, but
// a texel fetch into a gather: the BVH walk, all incoherent loads, took about 10% less
// time with cylinders and nodes in texel buffers. Their range is far larger too:
// lavapipe allows 2^27 texels (2 GiB) against 128 MiB for a storage buffer.
constexpr VkDescriptorType kBindingTypes[kBindingCount] = {
    VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,       VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
    VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
    VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,       VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER};
constexpr VkFormat kTexelFormat = VK_FORMAT_R32G32B32A32_UINT;  // exact bits, reinterpreted in the shader
constexpr std::size_t kTexelSize = 16;

// A command buffer being recorded, with the functions of its device.
struct Recording {
    const VolkDeviceTable &fn;
    VkCommandBuffer commands;
};

}  // namespace

struct VulkanRenderer::Pipeline {
    DeviceHandle<VkDescriptorSetLayout, &VolkDeviceTable::vkDestroyDescriptorSetLayout> set_layout;
    DeviceHandle<VkPipelineLayout, &VolkDeviceTable::vkDestroyPipelineLayout> layout;
    DeviceHandle<VkPipeline, &VolkDeviceTable::vkDestroyPipeline> pipeline;
    DeviceHandle<VkDescriptorPool, &VolkDeviceTable::vkDestroyDescriptorPool> descriptor_pool;
    VkDescriptorSet descriptor_set = VK_NULL_HANDLE;  // freed with the pool
    DeviceHandle<VkCommandPool, &VolkDeviceTable::vkDestroyCommandPool> command_pool;
    VkCommandBuffer commands = VK_NULL_HANDLE;  // freed with the pool
    DeviceHandle<VkFence, &VolkDeviceTable::vkDestroyFence> fence;
    bool stuck = false;  // a submission outlived its timeout: the device may still use everything
    std::vector<Buffer> kept;  // buffers of a staged upload that a stuck submission may still read
    DeviceHandle<VkEvent, &VolkDeviceTable::vkDestroyEvent> hold;  // VulkanOptions::test_hold_submissions
    std::uint32_t features = 0;  // the shader's specialization: none until a scene asks for them
};

struct VulkanRenderer::SceneBuffers {
    Buffer frame, cylinders, lights, nodes, slots, pixels, counters, dispatch;
    Buffer readback;  // where the pixels are device-local: their copy in cached host memory
    Buffer shapes;    // one unread texel's worth in a scene without any
    // Declared after the buffers: destroyed before them.
    DeviceHandle<VkBufferView, &VolkDeviceTable::vkDestroyBufferView> cylinder_texels, light_texels, node_texels,
        shape_texels;
};

namespace {

DeviceHandle<VkDescriptorSetLayout, &VolkDeviceTable::vkDestroyDescriptorSetLayout> make_set_layout(const Device &device) {
    VkDescriptorSetLayoutBinding bindings[kBindingCount]{};
    for (uint32_t i = 0; i < kBindingCount; ++i) {
        bindings[i].binding = i;
        bindings[i].descriptorType = kBindingTypes[i];
        bindings[i].descriptorCount = 1;
        bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    }
    VkDescriptorSetLayoutCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    info.bindingCount = kBindingCount;
    info.pBindings = bindings;
    VkDescriptorSetLayout layout;
    vk_check(device.fn().vkCreateDescriptorSetLayout(device.get(), &info, nullptr, &layout), "vkCreateDescriptorSetLayout");
    return {device, layout};
}

DeviceHandle<VkPipelineLayout, &VolkDeviceTable::vkDestroyPipelineLayout> make_pipeline_layout(const Device &device,
                                                                              VkDescriptorSetLayout set_layout) {
    VkPipelineLayoutCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    info.setLayoutCount = 1;
    info.pSetLayouts = &set_layout;
    VkPipelineLayout layout;
    vk_check(device.fn().vkCreatePipelineLayout(device.get(), &info, nullptr, &layout), "vkCreatePipelineLayout");
    return {device, layout};
}

// The shader for the figure's features (render.comp: FIGURE_FEATURES): the plain
// build where the scene uses none, else the full one specialized.
DeviceHandle<VkPipeline, &VolkDeviceTable::vkDestroyPipeline> compile_compute_pipeline(const Device &device,
                                                                     VkPipelineLayout layout, std::uint32_t features) {
    const bool plain = features == 0;
    VkShaderModuleCreateInfo module_info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    module_info.codeSize = plain ? sizeof(render_plain_comp_spv) : sizeof(render_comp_spv);
    module_info.pCode = plain ? render_plain_comp_spv : render_comp_spv;
    VkShaderModule raw_module;
    vk_check(device.fn().vkCreateShaderModule(device.get(), &module_info, nullptr, &raw_module), "vkCreateShaderModule");
    DeviceHandle<VkShaderModule, &VolkDeviceTable::vkDestroyShaderModule> module(device, raw_module);

    VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    info.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    info.stage.module = module.get();
    info.stage.pName = "main";
    const VkSpecializationMapEntry entry{0, 0, sizeof features};
    const VkSpecializationInfo specialization{1, &entry, sizeof features, &features};
    info.stage.pSpecializationInfo = plain ? nullptr : &specialization;
    info.layout = layout;
    VkPipeline pipeline;
    vk_check(device.fn().vkCreateComputePipelines(device.get(), VK_NULL_HANDLE, 1, &info, nullptr, &pipeline), "vkCreateComputePipelines");
    return {device, pipeline};
}

// lavapipe's compile of the full shader (LLVM) frees about 90 MiB of heap as it ends,
// which glibc keeps for reuse: handed back, it no longer stands beside the scene's
// arrays and the render's buffers (10^7 tractogram segments: peak 904 to 841 MiB).
DeviceHandle<VkPipeline, &VolkDeviceTable::vkDestroyPipeline> make_compute_pipeline(const Device &device,
                                                                  VkPipelineLayout layout, std::uint32_t features) {
    DeviceHandle<VkPipeline, &VolkDeviceTable::vkDestroyPipeline> pipeline =
        compile_compute_pipeline(device, layout, features);
#ifdef __GLIBC__
    malloc_trim(0);
#endif
    return pipeline;
}

DeviceHandle<VkDescriptorPool, &VolkDeviceTable::vkDestroyDescriptorPool> make_descriptor_pool(const Device &device) {
    VkDescriptorPoolSize sizes[kBindingCount];
    for (uint32_t i = 0; i < kBindingCount; ++i) sizes[i] = {kBindingTypes[i], 1};
    VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    info.maxSets = 1;
    info.poolSizeCount = kBindingCount;
    info.pPoolSizes = sizes;
    VkDescriptorPool pool;
    vk_check(device.fn().vkCreateDescriptorPool(device.get(), &info, nullptr, &pool), "vkCreateDescriptorPool");
    return {device, pool};
}

VkDescriptorSet allocate_descriptor_set(const Device &device, VkDescriptorPool pool, VkDescriptorSetLayout layout) {
    VkDescriptorSetAllocateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    info.descriptorPool = pool;
    info.descriptorSetCount = 1;
    info.pSetLayouts = &layout;
    VkDescriptorSet set;
    vk_check(device.fn().vkAllocateDescriptorSets(device.get(), &info, &set), "vkAllocateDescriptorSets");
    return set;
}

DeviceHandle<VkCommandPool, &VolkDeviceTable::vkDestroyCommandPool> make_command_pool(const Device &device, uint32_t family) {
    VkCommandPoolCreateInfo info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    info.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    info.queueFamilyIndex = family;
    VkCommandPool pool;
    vk_check(device.fn().vkCreateCommandPool(device.get(), &info, nullptr, &pool), "vkCreateCommandPool");
    return {device, pool};
}

VkCommandBuffer allocate_command_buffer(const Device &device, VkCommandPool pool) {
    VkCommandBufferAllocateInfo info{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    info.commandPool = pool;
    info.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    info.commandBufferCount = 1;
    VkCommandBuffer commands;
    vk_check(device.fn().vkAllocateCommandBuffers(device.get(), &info, &commands), "vkAllocateCommandBuffers");
    return commands;
}

DeviceHandle<VkEvent, &VolkDeviceTable::vkDestroyEvent> make_event(const Device &device) {
    VkEventCreateInfo info{VK_STRUCTURE_TYPE_EVENT_CREATE_INFO};
    VkEvent event;
    vk_check(device.fn().vkCreateEvent(device.get(), &info, nullptr, &event), "vkCreateEvent");
    return {device, event};
}

DeviceHandle<VkFence, &VolkDeviceTable::vkDestroyFence> make_fence(const Device &device) {
    VkFenceCreateInfo info{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    VkFence fence;
    vk_check(device.fn().vkCreateFence(device.get(), &info, nullptr, &fence), "vkCreateFence");
    return {device, fence};
}

// Makes the writes of `src_stage` before it visible to `dst_stage` after it, in this
// submission and the later ones.
void barrier(const Recording &r, VkPipelineStageFlags src_stage, VkAccessFlags src_access,
             VkPipelineStageFlags dst_stage, VkAccessFlags dst_access) {
    VkMemoryBarrier memory{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    memory.srcAccessMask = src_access;
    memory.dstAccessMask = dst_access;
    r.fn.vkCmdPipelineBarrier(r.commands, src_stage, dst_stage, 0, 1, &memory, 0, nullptr, 0, nullptr);
}

constexpr VkPipelineStageFlags kCompute = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
constexpr VkPipelineStageFlags kTransfer = VK_PIPELINE_STAGE_TRANSFER_BIT;
constexpr VkAccessFlags kShaderAccess = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;

// Staging copies go a piece at a time, so a scene of 16.7 million cylinders needs no
// second 800 MB of host memory on its way to the device.
constexpr std::size_t kStagingBytes = std::size_t(64) << 20;

void check_fits(std::size_t bytes, std::size_t limit, std::size_t element_size, const char *what, const char *limit_name) {
    if (bytes > limit) {
        throw RenderError(std::string("the scene's ") + what + " need " + std::to_string(bytes) + " bytes, over this device's " +
                          limit_name + " of " + std::to_string(limit) + " bytes: at most " +
                          std::to_string(limit / element_size) + " fit");
    }
}

// The array as a texel buffer of R32G32B32A32_UINT texels, checked against the
// device's texel and allocation limits before anything is allocated.
template <typename T>
void check_texels(const Device &device, std::size_t count, const char *what) {
    static_assert(sizeof(T) % kTexelSize == 0);
    const VkPhysicalDeviceLimits &limits = device.limits();
    check_fits(count * sizeof(T), std::size_t(limits.maxTexelBufferElements) * kTexelSize, sizeof(T), what,
               "maxTexelBufferElements (in 16-byte texels)");
}

DeviceHandle<VkBufferView, &VolkDeviceTable::vkDestroyBufferView> texel_view(const Device &device, const Buffer &buffer) {
    VkBufferViewCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
    info.buffer = buffer.buffer.get();
    info.format = kTexelFormat;
    info.offset = 0;
    info.range = VK_WHOLE_SIZE;
    VkBufferView view;
    vk_check(device.fn().vkCreateBufferView(device.get(), &info, nullptr, &view), "vkCreateBufferView");
    return {device, view};
}

// What binding i is given: a buffer, or a texel view of one.
struct Binding {
    const Buffer *buffer;
    VkBufferView view = VK_NULL_HANDLE;
};

void write_descriptors(const Device &device, VkDescriptorSet set, const Binding (&bindings)[kBindingCount]) {
    VkDescriptorBufferInfo infos[kBindingCount];
    VkWriteDescriptorSet writes[kBindingCount];
    for (uint32_t i = 0; i < kBindingCount; ++i) {
        infos[i] = {bindings[i].buffer->buffer.get(), 0, VK_WHOLE_SIZE};
        writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[i].dstSet = set;
        writes[i].dstBinding = i;
        writes[i].descriptorCount = 1;
        writes[i].descriptorType = kBindingTypes[i];
        if (kBindingTypes[i] == VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER) {
            writes[i].pTexelBufferView = &bindings[i].view;
        } else {
            writes[i].pBufferInfo = &infos[i];
        }
    }
    device.fn().vkUpdateDescriptorSets(device.get(), kBindingCount, writes, 0, nullptr);
}

}  // namespace

VulkanRenderer::VulkanRenderer(const VulkanOptions &options) : options_(options) {
    Stopwatch watch;
    instance_ = std::make_unique<Instance>(options.validate);
    timings_.instance = watch.milliseconds();

    std::vector<PhysicalDeviceInfo> devices = instance_->physical_devices();  // throws NoDeviceError when empty
    unsigned index = options.device ? *options.device : default_device(devices);
    if (index >= devices.size()) {
        throw InputError("--device " + std::to_string(index) + " does not exist: " +
                         (devices.size() == 1 ? "there is " : "there are ") + count_of(devices.size(), "device") +
                         " (see `cylcast devices`)");
    }
    if (const char *why = devices[index].unusable()) {
        throw InputError("--device " + std::to_string(index) + " (" + devices[index].name + ") cannot run cylcast: " + why);
    }
    driver_ = devices[index].driver;
    // lavapipe runs each SIMD vector of lanes to the end of its budget, so a few dozen
    // a thread keep it busy; a GPU needs tens of thousands of lanes in flight.
    lanes_ = devices[index].type == VK_PHYSICAL_DEVICE_TYPE_CPU ? 16 * WORKGROUP_SIZE : 2048 * WORKGROUP_SIZE;
    if (options.test_lanes != 0) lanes_ = (options.test_lanes + WORKGROUP_SIZE - 1) / WORKGROUP_SIZE * WORKGROUP_SIZE;
    if (options.test_max_step_budget != 0) step_budget_ = std::min(step_budget_, max_step_budget());
    watch.restart();
    device_ = std::make_unique<Device>(*instance_, devices[index]);
    timings_.device = watch.milliseconds();
    staged_ = options.force_staging || needs_staging(device_->memory_properties());

    watch.restart();
    const Device &dev = *device_;
    pipeline_ = std::make_unique<Pipeline>();
    Pipeline &p = *pipeline_;
    p.set_layout = make_set_layout(dev);
    p.layout = make_pipeline_layout(dev, p.set_layout.get());
    p.pipeline = make_compute_pipeline(dev, p.layout.get(), p.features);
    p.descriptor_pool = make_descriptor_pool(dev);
    p.descriptor_set = allocate_descriptor_set(dev, p.descriptor_pool.get(), p.set_layout.get());
    p.command_pool = make_command_pool(dev, device_->queue_family());
    p.commands = allocate_command_buffer(dev, p.command_pool.get());
    p.fence = make_fence(dev);
    if (options.test_hold_submissions) p.hold = make_event(dev);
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

bool VulkanRenderer::may_still_be_running() const {
    return pipeline_ && pipeline_->stuck;
}

void VulkanRenderer::release_scene() {
    if (!may_still_be_running()) buffers_.reset();
}

// Nothing more is submitted after a timeout: the fence, the command buffer and the
// buffers may all still be in use.
void VulkanRenderer::refuse_if_stuck() const {
    if (may_still_be_running()) {
        throw RenderError("an earlier Vulkan submission outlived its timeout and may still run: "
                          "this renderer cannot be used again");
    }
}

void VulkanRenderer::test_release_submissions() {
    Pipeline &p = *pipeline_;
    const VolkDeviceTable &fn = device_->fn();
    vk_check(fn.vkSetEvent(device_->get(), p.hold.get()), "vkSetEvent");
    VkFence fence = p.fence.get();
    vk_check(fn.vkWaitForFences(device_->get(), 1, &fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    p.stuck = false;
    p.kept.clear();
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
    vk_check(device_->fn().vkResetFences(device_->get(), 1, &fence), "vkResetFences");
    vk_check(device_->fn().vkQueueSubmit(device_->queue(), 1, &submit, fence), "vkQueueSubmit");
    auto timeout = uint64_t(options_.timeout_seconds * 1e9);
    VkResult waited = device_->fn().vkWaitForFences(device_->get(), 1, &fence, VK_TRUE, timeout);
    if (waited == VK_TIMEOUT) {
        p.stuck = true;
        char limit[32];
        std::snprintf(limit, sizeof limit, "%g", options_.timeout_seconds);
        throw RenderError(std::string("vkWaitForFences: VK_TIMEOUT: a submission ran longer than ") + limit +
                          " s (raise --timeout)");
    }
    vk_check(waited, "vkWaitForFences");
}

// One dispatch, on its own in the command buffer. The barrier before it orders it
// after the last dispatch's writes of the tasks; the host's reset of the suspended
// count is made visible by the submission itself.
void VulkanRenderer::record_dispatch(const kernel::DispatchParams &d) {
    const uint32_t workgroups = lanes_ / WORKGROUP_SIZE;
    const Pipeline &p = *pipeline_;
    record([&](const Recording &r) {
        r.fn.vkCmdBindPipeline(r.commands, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline.get());
        r.fn.vkCmdBindDescriptorSets(r.commands, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout.get(), 0, 1,
                                     &p.descriptor_set, 0, nullptr);
        barrier(r, kCompute, VK_ACCESS_SHADER_WRITE_BIT, kCompute, kShaderAccess);
        std::memcpy(buffers_->dispatch.mapped, &d, sizeof d);  // seen by the device at the submission
        r.fn.vkCmdDispatch(r.commands, workgroups, 1, 1);
        barrier(r, kCompute, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
    });
}

// Records what `fill` puts in the command buffer, on its own.
template <class Fill>
void VulkanRenderer::record(Fill fill) {
    const VolkDeviceTable &fn = device_->fn();
    VkCommandBuffer commands = pipeline_->commands;
    vk_check(fn.vkResetCommandBuffer(commands, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vk_check(fn.vkBeginCommandBuffer(commands, &begin), "vkBeginCommandBuffer");
    if (VkEvent hold = pipeline_->hold.get(); hold != VK_NULL_HANDLE) {
        fn.vkCmdWaitEvents(commands, 1, &hold, VK_PIPELINE_STAGE_HOST_BIT, kTransfer | kCompute, 0, nullptr, 0, nullptr,
                           0, nullptr);
    }
    fill(Recording{fn, commands});
    vk_check(fn.vkEndCommandBuffer(commands), "vkEndCommandBuffer");
}

// Records what `fill` puts in the command buffer, on its own, submits it and waits.
template <class Fill>
void VulkanRenderer::run_commands(Fill fill) {
    record(fill);
    submit_and_wait();
}

// A buffer the shader reads, filled from `data`: mapped and written where the host
// can map device-local memory, else device-local and filled through a staging buffer.
Buffer VulkanRenderer::filled_buffer(const void *data, std::size_t bytes, VkBufferUsageFlags usage, const char *what) {
    // Vulkan has no empty buffers: an empty array still gets one (unread) element.
    const std::size_t size = std::max<std::size_t>(bytes, 16);
    if (!staged_) {
        Buffer buffer = device_->create_buffer(size, usage, what, Memory::mapped);
        if (bytes > 0) std::memcpy(buffer.mapped, data, bytes);
        return buffer;
    }
    Buffer buffer = device_->create_buffer(size, usage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, what, Memory::device);
    if (bytes == 0) return buffer;
    Buffer staging = device_->create_buffer(std::min(bytes, kStagingBytes), VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                                            "staging", Memory::staging);
    try {
        copy_through(staging, data, bytes, buffer);
    } catch (...) {
        // A copy that outlived its timeout may still read the one and write the other.
        if (pipeline_->stuck) {
            pipeline_->kept.push_back(std::move(staging));
            pipeline_->kept.push_back(std::move(buffer));
        }
        throw;
    }
    return buffer;
}

// Copies `bytes` at `data` into `buffer`, a staging buffer's size at a time.
void VulkanRenderer::copy_through(const Buffer &staging, const void *data, std::size_t bytes, const Buffer &buffer) {
    for (std::size_t offset = 0; offset < bytes; offset += kStagingBytes) {
        const std::size_t piece = std::min(kStagingBytes, bytes - offset);
        std::memcpy(staging.mapped, static_cast<const char *>(data) + offset, piece);
        run_commands([&](const Recording &r) {
            VkBufferCopy region{0, offset, piece};
            r.fn.vkCmdCopyBuffer(r.commands, staging.buffer.get(), buffer.buffer.get(), 1, &region);
            barrier(r, kTransfer, VK_ACCESS_TRANSFER_WRITE_BIT, kCompute, kShaderAccess);
        });
    }
}

// A large array of the scene: on lavapipe the array itself, imported where it lies
// (imported_ is then set: the scene must outlive the buffer); else filled_buffer.
template <typename T, typename Allocator>
Buffer VulkanRenderer::scene_array(const std::vector<T, Allocator> &array, VkBufferUsageFlags usage, const char *what) {
    if (!staged_ && !array.empty()) {
        Buffer buffer = device_->import_buffer(const_cast<T *>(array.data()), array.size() * sizeof(T),
                                               LargeAllocator<T>::rounded(array.capacity()), usage, what);
        if (buffer.buffer.get() != VK_NULL_HANDLE) {
            imported_ = true;
            return buffer;
        }
    }
    return filled_buffer(array.data(), array.size() * sizeof(T), usage, what);
}

// The lights with the material table after them (render.comp: load_material).
Buffer VulkanRenderer::light_buffer(const DeviceScene &scene, VkBufferUsageFlags usage) {
    const std::vector<std::uint32_t> texels = light_texels(scene);
    return filled_buffer(texels.data(), texels.size() * sizeof(std::uint32_t), usage, "light");
}

// The chunk's outputs where the host reads them: the pixel buffer itself, or where
// it is device-local, a copy in cached host memory.
const kernel::PixelOut *VulkanRenderer::read_back(std::uint32_t pixels) {
    SceneBuffers &b = *buffers_;
    if (!staged_) return static_cast<const kernel::PixelOut *>(b.pixels.mapped);
    run_commands([&](const Recording &r) {
        barrier(r, kCompute, VK_ACCESS_SHADER_WRITE_BIT, kTransfer, VK_ACCESS_TRANSFER_READ_BIT);
        VkBufferCopy region{0, 0, VkDeviceSize(pixels) * sizeof(kernel::PixelOut)};
        r.fn.vkCmdCopyBuffer(r.commands, b.pixels.buffer.get(), b.readback.buffer.get(), 1, &region);
        barrier(r, kTransfer, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
    });
    if (!b.readback.coherent) {
        VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
        range.memory = b.readback.memory.get();
        range.size = VK_WHOLE_SIZE;
        vk_check(device_->fn().vkInvalidateMappedMemoryRanges(device_->get(), 1, &range), "vkInvalidateMappedMemoryRanges");
    }
    return static_cast<const kernel::PixelOut *>(b.readback.mapped);
}

// A chunk's queries into the pixel buffer, where the shader reads them (render.comp):
// written where it is mapped, else copied through a staging buffer.
void VulkanRenderer::write_queries(std::span<const kernel::PixelOut> queries) {
    SceneBuffers &b = *buffers_;
    if (!staged_) {
        std::memcpy(b.pixels.mapped, queries.data(), queries.size_bytes());
        return;
    }
    Buffer staging = device_->create_buffer(std::min(queries.size_bytes(), kStagingBytes),
                                            VK_BUFFER_USAGE_TRANSFER_SRC_BIT, "staging", Memory::staging);
    copy_through(staging, queries.data(), queries.size_bytes(), b.pixels);
}

// One dispatch over an empty chunk: every lane finds no pixel and stops, so what it
// costs is the driver's work on first use of the pipeline.
void VulkanRenderer::warm_up() {
    Stopwatch watch;
    kernel::DispatchParams d{};
    record_dispatch(d);
    submit_and_wait();
    timings_.first_dispatch = watch.milliseconds();
    warmed_up_ = true;
}

// What adopt creates, for the check of all buffers together against the device's heaps.
std::vector<BufferRequest> VulkanRenderer::requests(const DeviceScene &scene) const {
    std::vector<BufferRequest> r{
        {sizeof(kernel::FrameParams), Memory::device, "frame parameters"},
        {scene.cylinders.size() * sizeof(kernel::Cylinder), Memory::device, "cylinder"},
        {light_texels(scene).size() * sizeof(std::uint32_t), Memory::device, "light"},
        {scene.nodes.size() * sizeof(kernel::BvhNode), Memory::device, "BVH node"},
        {scene.shapes.size() * sizeof(kernel::SegmentShape), Memory::device, "shape"},
        {std::size_t(lanes_) * sizeof(kernel::LaneSlot), Memory::device, "lane slot"},
        {kChunkPixels * sizeof(kernel::PixelOut), Memory::device, "pixel"},
        {sizeof(kernel::LaneCounters), Memory::mapped, "lane counters"},
        {sizeof(kernel::DispatchParams), Memory::mapped, "dispatch parameters"}};
    if (staged_) {
        r.push_back({kChunkPixels * sizeof(kernel::PixelOut), Memory::readback, "pixel readback"});
        r.push_back({kStagingBytes, Memory::staging, "staging"});
    }
    return r;
}

// The scene's buffers, created and filled: the device then holds all it needs.
void VulkanRenderer::adopt(const DeviceScene &scene) {
    refuse_if_stuck();
    const Device &dev = *device_;
    check_texels<kernel::Cylinder>(dev, scene.cylinders.size(), "cylinders");
    check_texels<kernel::BvhNode>(dev, scene.nodes.size(), "BVH nodes");
    check_texels<kernel::SegmentShape>(dev, scene.shapes.size(), "shapes");
    check_texels<kernel::Light>(dev, scene.lights.size(), "lights");
    if (std::optional<std::string> why = heap_shortfall(dev.memory_properties(), requests(scene))) {
        throw RenderError("the scene does not fit in " + dev.name() + "'s memory: " + *why);
    }
    Stopwatch watch;
    const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    const VkBufferUsageFlags texels = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT;
    const VkBufferUsageFlags transfer = VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    const Memory local = staged_ ? Memory::device : Memory::mapped;
    buffers_.reset();  // the last submission was waited for: nothing uses them
    imported_ = false;
    buffers_ = std::make_unique<SceneBuffers>(SceneBuffers{
        filled_buffer(&scene.frame, sizeof scene.frame, storage, "frame parameters"),
        scene_array(scene.cylinders, texels, "cylinder"),
        light_buffer(scene, texels),
        scene_array(scene.nodes, texels, "BVH node"),
        dev.create_buffer(std::size_t(lanes_) * sizeof(kernel::LaneSlot), storage | transfer, "lane slot", local),
        dev.create_buffer(kChunkPixels * sizeof(kernel::PixelOut), storage | transfer, "pixel", local),
        dev.create_buffer(sizeof(kernel::LaneCounters), storage, "lane counters", Memory::mapped),
        dev.create_buffer(sizeof(kernel::DispatchParams), storage, "dispatch parameters", Memory::mapped),
        staged_ ? dev.create_buffer(kChunkPixels * sizeof(kernel::PixelOut), VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                    "pixel readback", Memory::readback)
                : Buffer{},
        scene_array(scene.shapes, texels, "shape"),
    });
    SceneBuffers &b = *buffers_;
    // Every slot's fields all ones: its pixel is NO_PIXEL, so no lane holds a task.
    run_commands([&](const Recording &r) {
        r.fn.vkCmdFillBuffer(r.commands, b.slots.buffer.get(), 0, VK_WHOLE_SIZE, kernel::NO_PIXEL);
        barrier(r, kTransfer, VK_ACCESS_TRANSFER_WRITE_BIT, kCompute, kShaderAccess);
    });
    b.cylinder_texels = texel_view(dev, b.cylinders);
    b.light_texels = texel_view(dev, b.lights);
    b.node_texels = texel_view(dev, b.nodes);
    b.shape_texels = texel_view(dev, b.shapes);
    bind_buffers();
    specialize_for(scene);
    timings_.upload = watch.milliseconds();
}

// The pipeline for the scene's features, made anew where it lacks one it uses or has
// one it does not (lavapipe pays for compiled-in work even where no lane takes it).
// Called after the last submission was waited for; the new shader is warmed up again.
void VulkanRenderer::specialize_for(const DeviceScene &scene) {
    Pipeline &p = *pipeline_;
    const std::uint32_t features = scene_features(scene);
    if (features == p.features) return;
    p.pipeline = make_compute_pipeline(*device_, p.layout.get(), features);
    p.features = features;
    warmed_up_ = false;
}

void VulkanRenderer::bind_buffers() {
    SceneBuffers &b = *buffers_;
    write_descriptors(*device_, pipeline_->descriptor_set,
                      {{&b.frame}, {&b.cylinders, b.cylinder_texels.get()}, {&b.lights, b.light_texels.get()},
                       {&b.nodes, b.node_texels.get()},
                       {&b.slots}, {&b.pixels}, {&b.counters}, {&b.dispatch}, {&b.shapes, b.shape_texels.get()}});
}

// A new camera and lights: their two small buffers made anew, the rest kept. The
// last submission was waited for, so neither old buffer is in use.
void VulkanRenderer::adopt_view(const DeviceScene &scene) {
    if (!buffers_) throw RenderError("set_view before set_scene");
    refuse_if_stuck();
    check_texels<kernel::Light>(*device_, scene.lights.size(), "lights");
    SceneBuffers &b = *buffers_;
    b.frame = filled_buffer(&scene.frame, sizeof scene.frame, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, "frame parameters");
    b.light_texels = {};  // before the buffer it views
    b.lights = light_buffer(scene, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    b.light_texels = texel_view(*device_, b.lights);
    bind_buffers();
    specialize_for(scene);
}

// Dispatches over the chunk of d until every pixel of it is done: each lane takes
// pixels until the chunk or its budget is used up, keeping an unfinished task for the
// next dispatch. The step budget adapts (adapt_step_budget); the pixels come out the
// same either way. Progress is reported as pixels finish.
void VulkanRenderer::trace_chunk(kernel::DispatchParams d) {
    auto *counters = static_cast<kernel::LaneCounters *>(buffers_->counters.mapped);
    *counters = kernel::LaneCounters{};
    std::uint32_t reported = 0;
    for (;;) {
        if (control.cancelled()) throw Cancelled();
        d.step_budget = step_budget_;
        counters->suspended = 0;
        // Every lane that finds the chunk used up still counts itself in `next`, once
        // a dispatch: pulled back, it stays within chunk_pixels + lanes however many
        // dispatches the chunk's last tasks take, where it would wrap after 2^32 / lanes.
        counters->next = std::min(counters->next, d.chunk_pixels);
        Stopwatch watch;
        record_dispatch(d);
        submit_and_wait();
        ++timings_.submissions;
        timings_.next_high_water = std::max(timings_.next_high_water, counters->next);
        adapt_step_budget(watch.milliseconds() / 1000, counters->suspended != 0);
        if (control.progress && counters->completed > reported) control.progress(counters->completed - reported);
        reported = counters->completed;
        if (counters->next >= d.chunk_pixels && counters->suspended == 0) return;
    }
}

// The step budget follows the time a submission took, so that each stays near
// kSubmissionSeconds whatever a pixel costs.
void VulkanRenderer::adapt_step_budget(double seconds, bool suspended) {
    if (!suspended && seconds <= kSubmissionSeconds) return;
    const double scale = std::clamp(kSubmissionSeconds / std::max(seconds, 1e-6), 0.25, 4.0);
    const double most = max_step_budget();
    step_budget_ = unsigned(std::clamp(step_budget_ * scale, std::min(64.0, most), most));
}

unsigned VulkanRenderer::max_step_budget() const {
    const unsigned cap = options_.test_max_step_budget;
    return cap != 0 ? std::min(cap, kernel::MAX_STEP_BUDGET) : kernel::MAX_STEP_BUDGET;
}

Frame VulkanRenderer::render_rows(RowRange rows) {
    if (!buffers_) throw RenderError("render_rows before set_scene");
    refuse_if_stuck();
    if (!warmed_up_) warm_up();

    Frame frame;
    frame.width = frame_.width;
    frame.height = rows.count;
    frame.first_row = rows.first;
    frame.alpha_samples = frame_.transparent != 0 ? frame_.samples : 0;
    frame.pixels.resize(std::size_t(frame.width) * frame.height);
    timings_.trace = timings_.readback = 0;
    timings_.submissions = 0;
    timings_.next_high_water = 0;
    for (std::size_t first = 0; first < frame.pixels.size(); first += kChunkPixels) {
        kernel::DispatchParams d{};
        d.first_row = rows.first;
        d.chunk_first = std::uint32_t(first);
        d.chunk_pixels = std::uint32_t(std::min(kChunkPixels, frame.pixels.size() - first));
        Stopwatch watch;
        trace_chunk(d);
        timings_.trace += watch.milliseconds();
        watch.restart();
        std::copy_n(read_back(d.chunk_pixels), d.chunk_pixels, frame.pixels.begin() + std::ptrdiff_t(first));
        timings_.readback += watch.milliseconds();
    }
    return frame;
}

void VulkanRenderer::answer(std::span<kernel::PixelOut> queries) {
    if (!buffers_) throw RenderError("answer before set_scene");
    refuse_if_stuck();
    if (!warmed_up_) warm_up();
    for (std::size_t first = 0; first < queries.size(); first += kChunkPixels) {
        const std::span<kernel::PixelOut> chunk = queries.subspan(first, std::min(kChunkPixels, queries.size() - first));
        write_queries(chunk);
        kernel::DispatchParams d{};
        d.chunk_pixels = std::uint32_t(chunk.size());
        trace_chunk(d);
        std::copy_n(read_back(d.chunk_pixels), chunk.size(), chunk.begin());
    }
}

}  // namespace cylcast
