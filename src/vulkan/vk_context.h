// A thin RAII layer over the Vulkan objects cylcast needs for headless compute: an
// instance (with the validation layer when asked), a physical device choice, a
// logical device with its compute queue, and host-visible buffers.
#pragma once

#include <volk.h>

#include <atomic>
#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cylcast {

class Device;

// Owns one handle created from a VkDevice; destroyed with `destroy`, a member of the
// device's own function table (VolkDeviceTable), so that devices on several threads
// never share a function pointer that another one loaded.
template <typename T, auto destroy>
class DeviceHandle {
public:
    DeviceHandle() = default;
    DeviceHandle(const Device &device, T handle);
    DeviceHandle(DeviceHandle &&other) noexcept
        : fn_(other.fn_), device_(other.device_), handle_(std::exchange(other.handle_, VK_NULL_HANDLE)) {}
    DeviceHandle &operator=(DeviceHandle &&other) noexcept {
        std::swap(fn_, other.fn_);
        std::swap(device_, other.device_);
        std::swap(handle_, other.handle_);
        return *this;
    }
    ~DeviceHandle() {
        if (handle_ != VK_NULL_HANDLE) (fn_->*destroy)(device_, handle_, nullptr);
    }
    T get() const { return handle_; }

private:
    const VolkDeviceTable *fn_ = nullptr;
    VkDevice device_ = VK_NULL_HANDLE;
    T handle_ = VK_NULL_HANDLE;
};

struct PhysicalDeviceInfo {
    VkPhysicalDevice handle = VK_NULL_HANDLE;
    std::string name;
    VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
    uint32_t api_version = 0;
    VkDriverId driver = VkDriverId(0);  // 0 where the device predates Vulkan 1.2 and does not say
    std::optional<uint32_t> compute_family;  // none: the device cannot run cylcast
    bool subgroup_max = false;  // subgroupMax in compute shaders, which render.comp's loop budget needs

    // Why cylcast cannot run on this device, or nullptr when it can.
    const char *unusable() const;
};

const char *device_type_name(VkPhysicalDeviceType type);

// The device used when --device is not given: a discrete GPU, else an integrated
// or virtual one, else a CPU implementation such as lavapipe. Throws if none is usable.
unsigned default_device(const std::vector<PhysicalDeviceInfo> &devices);

// The validation layer's warnings and errors about one instance and all that was
// made from it: counted, and printed on stderr. Shared, so that it outlives the
// instance, whose destruction may still report (objects leaked), and so that
// instances created at once on several threads each count their own.
class ValidationLog {
public:
    std::size_t count() const { return count_.load(); }
    void report(const char *message);
    // Held messages are kept apart, neither counted nor printed, until release: those
    // of vkCreateInstance (vk_context.cpp says why).
    void hold();
    void release(bool keep);

private:
    std::atomic<std::size_t> count_{0};
    std::mutex mutex_;
    std::optional<std::vector<std::string>> held_;
};

// The instance-level functions cylcast calls, loaded for each instance from
// vkGetInstanceProcAddr: volk 239 has no instance table, and volkLoadInstance writes
// process-wide pointers that another thread may be calling through.
#define CYLCAST_INSTANCE_FUNCTIONS(X)          \
    X(vkDestroyInstance)                       \
    X(vkEnumeratePhysicalDevices)              \
    X(vkGetPhysicalDeviceProperties)           \
    X(vkGetPhysicalDeviceProperties2)          \
    X(vkGetPhysicalDeviceMemoryProperties)     \
    X(vkGetPhysicalDeviceQueueFamilyProperties) \
    X(vkEnumerateDeviceExtensionProperties)    \
    X(vkCreateDevice)
// Those of VK_EXT_debug_utils, loaded where validation enabled it.
#define CYLCAST_DEBUG_FUNCTIONS(X) \
    X(vkCreateDebugUtilsMessengerEXT) \
    X(vkDestroyDebugUtilsMessengerEXT)

struct InstanceTable {
#define CYLCAST_DECLARE(name) PFN_##name name = nullptr;
    CYLCAST_INSTANCE_FUNCTIONS(CYLCAST_DECLARE)
    CYLCAST_DEBUG_FUNCTIONS(CYLCAST_DECLARE)
#undef CYLCAST_DECLARE
};

class Instance {
public:
    // With `validate`, enables VK_LAYER_KHRONOS_validation (synchronization checks
    // included) and counts every warning or error it reports in validation_log().
    explicit Instance(bool validate);
    ~Instance();
    Instance(const Instance &) = delete;
    Instance &operator=(const Instance &) = delete;

    VkInstance get() const { return instance_; }
    const InstanceTable &fn() const { return fn_; }
    std::shared_ptr<const ValidationLog> validation_log() const { return log_; }
    std::vector<PhysicalDeviceInfo> physical_devices() const;

private:
    void create_messenger(const VkDebugUtilsMessengerCreateInfoEXT &info);

    std::shared_ptr<ValidationLog> log_ = std::make_shared<ValidationLog>();
    VkInstance instance_ = VK_NULL_HANDLE;
    InstanceTable fn_;
    VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
};

// Warnings and errors the validation layer reported in this process so far, by any
// instance, including those reported while objects were destroyed (leaks): the sum
// of every ValidationLog's count.
std::size_t validation_message_count();

// Where a buffer's memory lies.
enum class Memory {
    mapped,    // host-visible and coherent, device-local where such memory exists: both write and read it
    device,    // device-local: the fastest for the device; host-visible too where the device has only that
    readback,  // host-visible, cached where possible: the host reads what the device wrote
    staging,   // host-visible and coherent, not device-local where possible: the host fills it for a copy
};

// The memory type a buffer of kind `memory` takes, among the `allowed` types, or none.
std::optional<uint32_t> memory_type(const VkPhysicalDeviceMemoryProperties &props, uint32_t allowed, Memory memory);

// Whether device-local buffers need a staging copy to be filled and read: the largest
// device-local heap has no memory type the host can map, as on a discrete GPU without
// resizable BAR, whose mappable device-local memory is a 256 MiB window. Not on
// lavapipe, integrated GPUs, or a GPU whose whole memory is mappable.
bool needs_staging(const VkPhysicalDeviceMemoryProperties &props);

// A buffer a render will create, for heap_shortfall.
struct BufferRequest {
    VkDeviceSize size;
    Memory memory;
    const char *what;
};

// The first heap the requests together do not fit in ("the buffers need N bytes of
// heap H's M bytes: ..."), or nothing when all fit. Checked before any allocation, so
// a scene too large fails with this message rather than part way through its upload.
std::optional<std::string> heap_shortfall(const VkPhysicalDeviceMemoryProperties &props,
                                          const std::vector<BufferRequest> &requests);

// Memory that the host can map and the device can read and write (Memory::mapped):
// the only kind lavapipe has. A device-local buffer that needs staging has no mapping.
struct Buffer {
    DeviceHandle<VkDeviceMemory, &VolkDeviceTable::vkFreeMemory> memory;  // declared first: freed after the buffer
    DeviceHandle<VkBuffer, &VolkDeviceTable::vkDestroyBuffer> buffer;
    void *mapped = nullptr;
    VkDeviceSize size = 0;
    bool coherent = true;  // false: what the device wrote is read after vkInvalidateMappedMemoryRanges
};

class Device {
public:
    Device(const Instance &instance, const PhysicalDeviceInfo &physical);
    ~Device();
    Device(const Device &) = delete;
    Device &operator=(const Device &) = delete;

    VkDevice get() const { return device_; }
    // This device's functions, straight to its driver (volkLoadDeviceTable).
    const VolkDeviceTable &fn() const { return fn_; }
    VkQueue queue() const { return queue_; }
    uint32_t queue_family() const { return queue_family_; }
    const VkPhysicalDeviceLimits &limits() const { return properties_.limits; }
    std::string name() const { return properties_.deviceName; }

    const VkPhysicalDeviceMemoryProperties &memory_properties() const { return memory_; }

    // Throws RenderError, naming the limit, for a buffer larger than the device
    // allows: the limits are checked before any call, which would be invalid usage.
    // Mapped unless the memory chosen for `memory` is not host-visible.
    Buffer create_buffer(VkDeviceSize size, VkBufferUsageFlags usage, const char *what,
                         Memory memory = Memory::mapped) const;

    // A buffer over the process's own memory (VK_EXT_external_memory_host), where the
    // device is a CPU implementation that offers it (lavapipe): it then reads the
    // array where it lies, with no copy. `allocation`, the bytes at `host` that the
    // process owns, must outlive the buffer. An empty Buffer when it cannot be done
    // (another kind of device, or `host` or `allocation` not aligned to the device's
    // minImportedHostPointerAlignment).
    Buffer import_buffer(void *host, VkDeviceSize size, VkDeviceSize allocation, VkBufferUsageFlags usage,
                         const char *what) const;

private:
    uint32_t pick_memory_type(uint32_t allowed_types, Memory memory, const char *what) const;
    void check_size(VkDeviceSize size, VkDeviceSize limit, const char *limit_name, const char *what) const;
    Buffer unbound_buffer(VkDeviceSize size, VkBufferUsageFlags usage, const void *next,
                          VkMemoryRequirements &needs) const;

    VkPhysicalDevice physical_ = VK_NULL_HANDLE;
    VkPhysicalDeviceProperties properties_{};
    VkPhysicalDeviceMemoryProperties memory_{};
    VkDeviceSize max_allocation_ = ~VkDeviceSize(0);  // maxMemoryAllocationSize (Vulkan 1.1)
    VkDeviceSize max_buffer_ = ~VkDeviceSize(0);      // maxBufferSize (Vulkan 1.3)
    VkDeviceSize import_alignment_ = 0;               // 0: no imports of host memory
    VkDevice device_ = VK_NULL_HANDLE;
    VolkDeviceTable fn_{};
    VkQueue queue_ = VK_NULL_HANDLE;
    uint32_t queue_family_ = 0;
};

template <typename T, auto destroy>
DeviceHandle<T, destroy>::DeviceHandle(const Device &device, T handle)
    : fn_(&device.fn()), device_(device.get()), handle_(handle) {}

}  // namespace cylcast
