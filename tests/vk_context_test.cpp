// The thin Vulkan layer (src/vulkan/vk_context, vk_check) on lavapipe: faults are
// reported by name, and the validation layer's messages, synchronization hazards
// included, are really seen and counted.
#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <memory>
#include <string>

#include "util/error.h"
#include "vulkan/vk_check.h"
#include "vulkan/vk_context.h"

namespace {

using namespace cylcast;

// An instance with the validation layer and the default device on it.
struct Gpu {
    Instance instance{true};
    std::vector<PhysicalDeviceInfo> devices = instance.physical_devices();
    Device device{instance, devices[default_device(devices)]};
};

std::string render_error_of(const std::function<void()> &call) {
    try {
        call();
    } catch (const RenderError &e) {
        return e.what();
    }
    return "(no RenderError)";
}

// lavapipe cannot lose its device, so the naming is tested on the result itself.
TEST(VkCheck, DeviceLossIsReportedByName) {
    EXPECT_EQ(render_error_of([] { vk_check(VK_ERROR_DEVICE_LOST, "vkQueueSubmit"); }),
              "vkQueueSubmit: VK_ERROR_DEVICE_LOST");
    EXPECT_EQ(render_error_of([] { vk_check(VkResult(-12345), "vkWaitForFences"); }),
              "vkWaitForFences: unknown VkResult -12345");
    EXPECT_NO_THROW(vk_check(VK_SUCCESS, "vkCreateFence"));
}

// lavapipe: maxBufferSize 4 GiB - 1, maxMemoryAllocationSize 2 GiB. The limits are
// checked before the calls, which would otherwise be invalid usage.
TEST(VkContext, BufferBeyondTheDeviceLimitsIsAClearError) {
    Gpu gpu;
    std::size_t before = validation_message_count();
    std::string huge = render_error_of(
        [&] { gpu.device.create_buffer(VkDeviceSize(1) << 50, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, "absurd"); });
    EXPECT_NE(huge.find("the absurd buffer needs 1125899906842624 bytes"), std::string::npos) << huge;
    EXPECT_NE(huge.find("maxBufferSize of 4294967295 bytes"), std::string::npos) << huge;
    std::string large = render_error_of(
        [&] { gpu.device.create_buffer(VkDeviceSize(3) << 30, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, "large"); });
    EXPECT_NE(large.find("maxMemoryAllocationSize of 2147483648 bytes"), std::string::npos) << large;
    EXPECT_EQ(validation_message_count(), before);
    Buffer fine = gpu.device.create_buffer(4096, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, "small");
    EXPECT_NE(fine.mapped, nullptr);
}

// The default skips devices cylcast cannot run on, a preferred kind among them.
TEST(VkContext, DefaultDeviceIsTheBestUsableOne) {
    PhysicalDeviceInfo gpu_without_subgroups{.name = "gpu", .type = VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU,
                                             .compute_family = 0u, .subgroup_max = false};
    PhysicalDeviceInfo cpu{.name = "cpu", .type = VK_PHYSICAL_DEVICE_TYPE_CPU, .compute_family = 0u, .subgroup_max = true};
    PhysicalDeviceInfo graphics_only{.name = "gfx", .type = VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU, .subgroup_max = true};
    EXPECT_STREQ(gpu_without_subgroups.unusable(), "no subgroup arithmetic (subgroupMax) in compute shaders");
    EXPECT_STREQ(graphics_only.unusable(), "no compute queue");
    EXPECT_EQ(cpu.unusable(), nullptr);
    EXPECT_EQ(default_device({gpu_without_subgroups, graphics_only, cpu}), 2u);
    EXPECT_THROW(default_device({gpu_without_subgroups, graphics_only}), NoDeviceError);
    Gpu real;
    EXPECT_EQ(real.devices[default_device(real.devices)].unusable(), nullptr);
}

// Memory layouts as devices report them: lavapipe; a discrete GPU without resizable
// BAR (8 GiB of video memory, its mappable part a 256 MiB window) and with it; an
// integrated GPU.
VkPhysicalDeviceMemoryProperties layout(std::vector<VkMemoryHeap> heaps, std::vector<VkMemoryType> types) {
    VkPhysicalDeviceMemoryProperties p{};
    p.memoryHeapCount = uint32_t(heaps.size());
    for (std::size_t i = 0; i < heaps.size(); ++i) p.memoryHeaps[i] = heaps[i];
    p.memoryTypeCount = uint32_t(types.size());
    for (std::size_t i = 0; i < types.size(); ++i) p.memoryTypes[i] = types[i];
    return p;
}
constexpr VkMemoryPropertyFlags kLocal = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
constexpr VkMemoryPropertyFlags kMapped = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
constexpr VkMemoryPropertyFlags kCached = VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
constexpr VkDeviceSize kGiB = VkDeviceSize(1) << 30;

const VkPhysicalDeviceMemoryProperties kLavapipe = layout({{2 * kGiB, VK_MEMORY_HEAP_DEVICE_LOCAL_BIT}},
                                                          {{kLocal | kMapped | kCached, 0}});
const VkPhysicalDeviceMemoryProperties kDiscrete =
    layout({{8 * kGiB, VK_MEMORY_HEAP_DEVICE_LOCAL_BIT}, {16 * kGiB, 0}, {kGiB / 4, VK_MEMORY_HEAP_DEVICE_LOCAL_BIT}},
           {{kLocal, 0}, {kMapped, 1}, {kMapped | kCached, 1}, {kLocal | kMapped, 2}});
const VkPhysicalDeviceMemoryProperties kResizableBar =
    layout({{8 * kGiB, VK_MEMORY_HEAP_DEVICE_LOCAL_BIT}, {16 * kGiB, 0}},
           {{kLocal, 0}, {kMapped, 1}, {kMapped | kCached, 1}, {kLocal | kMapped, 0}});
const VkPhysicalDeviceMemoryProperties kIntegrated =
    layout({{4 * kGiB, VK_MEMORY_HEAP_DEVICE_LOCAL_BIT}}, {{kLocal, 0}, {kLocal | kMapped, 0}, {kLocal | kMapped | kCached, 0}});

TEST(VkContext, MemoryKindsFindTheirTypes) {
    EXPECT_FALSE(needs_staging(kLavapipe));
    for (Memory m : {Memory::mapped, Memory::device, Memory::readback, Memory::staging}) EXPECT_EQ(memory_type(kLavapipe, ~0u, m), 0u);
    EXPECT_TRUE(needs_staging(kDiscrete));
    EXPECT_EQ(memory_type(kDiscrete, ~0u, Memory::device), 0u);     // video memory, not the window
    EXPECT_EQ(memory_type(kDiscrete, ~0u, Memory::mapped), 3u);     // the window, for small buffers
    EXPECT_EQ(memory_type(kDiscrete, ~0u, Memory::readback), 2u);   // cached system memory
    EXPECT_EQ(memory_type(kDiscrete, ~0u, Memory::staging), 1u);    // system memory
    EXPECT_EQ(memory_type(kDiscrete, 0b1000u, Memory::device), 3u);  // only what the buffer allows
    EXPECT_EQ(memory_type(kDiscrete, 0b0001u, Memory::mapped), std::nullopt);
    EXPECT_FALSE(needs_staging(kResizableBar));
    EXPECT_FALSE(needs_staging(kIntegrated));
    EXPECT_EQ(memory_type(kIntegrated, ~0u, Memory::readback), 2u);
}

// All the buffers of a render together, before any is allocated: a scene that fits
// each heap buffer by buffer but not all together is refused at once.
TEST(VkContext, BuffersAreCheckedTogetherAgainstTheirHeaps) {
    std::vector<BufferRequest> scene{{1200u << 20, Memory::device, "cylinder"}, {900u << 20, Memory::device, "BVH node"},
                                     {16, Memory::mapped, "lane counters"}};
    std::optional<std::string> lavapipe = heap_shortfall(kLavapipe, scene);
    ASSERT_TRUE(lavapipe.has_value());  // 2.1 GB of a 2 GiB heap, though each buffer fits
    EXPECT_NE(lavapipe->find("the buffers need 2202009616 bytes of memory heap 0, which holds 2147483648"),
              std::string::npos) << *lavapipe;
    EXPECT_NE(lavapipe->find("the largest, the cylinder buffer"), std::string::npos) << *lavapipe;
    EXPECT_EQ(heap_shortfall(kDiscrete, scene), std::nullopt);  // video memory holds both
    std::vector<BufferRequest> window{{300u << 20, Memory::mapped, "cylinder"}};
    EXPECT_TRUE(heap_shortfall(kDiscrete, window).has_value());  // the 256 MiB window does not
}

// With no driver, the error says so and is the kind `--backend auto` falls back on;
// the loader's own messages about it are not counted as validation failures.
TEST(VkContext, NoDriverIsANoDeviceError) {
    std::string saved = std::getenv("VK_DRIVER_FILES");
    setenv("VK_DRIVER_FILES", "/nonexistent.json", 1);
    std::size_t before = validation_message_count();
    EXPECT_THROW(Instance{true}, NoDeviceError);
    EXPECT_EQ(validation_message_count(), before);
    setenv("VK_DRIVER_FILES", saved.c_str(), 1);
}

// Two writes to one buffer with no barrier between them, recorded on the device of
// `gpu`: only synchronization validation sees this hazard.
void record_write_after_write(const Gpu &gpu) {
    VkDevice dev = gpu.device.get();
    const VolkDeviceTable &fn = gpu.device.fn();
    Buffer buffer = gpu.device.create_buffer(256, VK_BUFFER_USAGE_TRANSFER_DST_BIT, "hazard");
    VkCommandPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pool_info.queueFamilyIndex = gpu.device.queue_family();
    VkCommandPool raw_pool = VK_NULL_HANDLE;
    vk_check(fn.vkCreateCommandPool(dev, &pool_info, nullptr, &raw_pool), "vkCreateCommandPool");
    DeviceHandle<VkCommandPool, &VolkDeviceTable::vkDestroyCommandPool> pool(gpu.device, raw_pool);
    VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    alloc.commandPool = pool.get();
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    VkCommandBuffer commands = VK_NULL_HANDLE;
    vk_check(fn.vkAllocateCommandBuffers(dev, &alloc, &commands), "vkAllocateCommandBuffers");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    vk_check(fn.vkBeginCommandBuffer(commands, &begin), "vkBeginCommandBuffer");
    fn.vkCmdFillBuffer(commands, buffer.buffer.get(), 0, 256, 1);
    fn.vkCmdFillBuffer(commands, buffer.buffer.get(), 0, 256, 2);
    vk_check(fn.vkEndCommandBuffer(commands), "vkEndCommandBuffer");
}

// The hazard must be reported on stderr and counted, which is what makes a cylcast
// run with a validation message fail.
TEST(Validation, SynchronizationHazardIsCountedAndReported) {
    Gpu gpu;
    std::size_t before = validation_message_count();
    ::testing::internal::CaptureStderr();
    record_write_after_write(gpu);
    std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(validation_message_count(), before + 1);
    EXPECT_EQ(gpu.instance.validation_log()->count(), 1u);
    EXPECT_NE(err.find("cylcast: vulkan validation:"), std::string::npos) << err;
    EXPECT_NE(err.find("SYNC-HAZARD-WRITE-AFTER-WRITE"), std::string::npos) << err;
}

// Each instance counts its own messages: a hazard on one device is in its instance's
// log only, though another instance with the validation layer lives beside it.
TEST(Validation, EachInstanceCountsItsOwnMessages) {
    Gpu quiet, noisy;
    ::testing::internal::CaptureStderr();
    record_write_after_write(noisy);
    (void)::testing::internal::GetCapturedStderr();
    EXPECT_EQ(noisy.instance.validation_log()->count(), 1u);
    EXPECT_EQ(quiet.instance.validation_log()->count(), 0u);
}

// A buffer never destroyed is reported while its device is destroyed, after which
// the instance goes too: the log, shared, still has the message.
TEST(Validation, MessagesWhileDestroyingAreCountedInTheLog) {
    std::shared_ptr<const ValidationLog> log;
    ::testing::internal::CaptureStderr();
    {
        Gpu gpu;
        log = gpu.instance.validation_log();
        VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
        info.size = 256;
        info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
        VkBuffer leaked = VK_NULL_HANDLE;
        vk_check(gpu.device.fn().vkCreateBuffer(gpu.device.get(), &info, nullptr, &leaked), "vkCreateBuffer");
        EXPECT_EQ(log->count(), 0u);
    }
    std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_GE(log->count(), 1u);
    EXPECT_NE(err.find("VkBuffer"), std::string::npos) << err;
}

}  // namespace
