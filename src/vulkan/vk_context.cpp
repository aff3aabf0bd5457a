#include "vulkan/vk_context.h"

#include <dlfcn.h>
#include <link.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <tuple>

#include "util/error.h"
#include "util/huge_pages.h"
#include "vulkan/vk_check.h"

namespace cylcast {
namespace {

constexpr const char *kValidationLayer = "VK_LAYER_KHRONOS_validation";
// Every instance's messages together, for validation_message_count.
std::atomic<std::size_t> g_validation_messages{0};

bool layer_available(const char *name) {
    uint32_t count = 0;
    vk_check(vkEnumerateInstanceLayerProperties(&count, nullptr), "vkEnumerateInstanceLayerProperties");
    std::vector<VkLayerProperties> layers(count);
    vk_check(vkEnumerateInstanceLayerProperties(&count, layers.data()), "vkEnumerateInstanceLayerProperties");
    return std::any_of(layers.begin(), layers.end(),
                       [&](const VkLayerProperties &l) { return std::strcmp(l.layerName, name) == 0; });
}

VKAPI_ATTR VkBool32 VKAPI_CALL on_validation_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                     VkDebugUtilsMessageTypeFlagsEXT,
                                                     const VkDebugUtilsMessengerCallbackDataEXT *data, void *log) {
    if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) static_cast<ValidationLog *>(log)->report(data->pMessage);
    return VK_FALSE;
}

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
// Sanitized builds only. The loader unloads the driver and the layers at
// vkDestroyInstance, and LeakSanitizer, which runs at exit, then cannot tell which
// library leaked: it prints an unknown module, or whatever is mapped there later;
// ThreadSanitizer stops at once when a library that tests/tsan.supp names unloads.
// Every library loaded by now is made never to unload, so that tests/lsan.supp and
// tests/tsan.supp can name the third-party libraries and nothing else. RTLD_NOLOAD:
// no second copy.
// The names are collected first: dlopen must not run inside dl_iterate_phdr.
void pin_loaded_libraries() {
    std::vector<std::string> names;
    dl_iterate_phdr(
        [](dl_phdr_info *info, std::size_t, void *out) {
            if (info->dlpi_name[0] != '\0') static_cast<std::vector<std::string> *>(out)->push_back(info->dlpi_name);
            return 0;
        },
        &names);
    for (const std::string &name : names) (void)dlopen(name.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
}
#else
void pin_loaded_libraries() {}
#endif

VkDebugUtilsMessengerCreateInfoEXT messenger_info(ValidationLog *log) {
    VkDebugUtilsMessengerCreateInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    info.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                       VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    info.pfnUserCallback = on_validation_message;
    info.pUserData = log;
    return info;
}

// cylcast does not link libvulkan: volk opens it here, once, so that a machine
// without the loader gets a message instead of a binary that cannot start. The only
// volk globals written are set here, under the static's initialization, never again:
// the loader's functions, and vkGetDeviceProcAddr, which volkLoadDeviceTable calls.
// That one is the loader's exported trampoline, which serves every device of every
// instance (vkGetInstanceProcAddr would name it for one instance).
void load_vulkan_loader() {
    static const VkResult loaded = [] {
        VkResult result = volkInitialize();
        if (result != VK_SUCCESS) return result;
        void *loader = dlopen("libvulkan.so.1", RTLD_NOW | RTLD_NOLOAD);
        if (loader == nullptr) loader = dlopen("libvulkan.so", RTLD_NOW | RTLD_NOLOAD);
        if (loader != nullptr) {
            vkGetDeviceProcAddr = reinterpret_cast<PFN_vkGetDeviceProcAddr>(dlsym(loader, "vkGetDeviceProcAddr"));
            dlclose(loader);  // volk's own handle keeps it loaded
        }
        return vkGetDeviceProcAddr != nullptr ? VK_SUCCESS : VK_ERROR_INITIALIZATION_FAILED;
    }();
    if (loaded != VK_SUCCESS) {
        throw NoDeviceError("the Vulkan loader libvulkan.so.1 cannot be opened (Debian package libvulkan1)");
    }
}

InstanceTable load_instance_table(VkInstance instance) {
    InstanceTable fn;
#define CYLCAST_LOAD(name) fn.name = reinterpret_cast<PFN_##name>(vkGetInstanceProcAddr(instance, #name));
    CYLCAST_INSTANCE_FUNCTIONS(CYLCAST_LOAD)
    CYLCAST_DEBUG_FUNCTIONS(CYLCAST_LOAD)
#undef CYLCAST_LOAD
    return fn;
}

// The first function cylcast needs that the instance lacks, or nullptr.
const char *missing_function(const InstanceTable &fn, bool validate) {
#define CYLCAST_REQUIRE(name) \
    if (fn.name == nullptr) return #name;
    CYLCAST_INSTANCE_FUNCTIONS(CYLCAST_REQUIRE)
    if (!validate) return nullptr;
    CYLCAST_DEBUG_FUNCTIONS(CYLCAST_REQUIRE)
#undef CYLCAST_REQUIRE
    return nullptr;
}

std::optional<uint32_t> compute_family(const InstanceTable &fn, VkPhysicalDevice device) {
    uint32_t count = 0;
    fn.vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    fn.vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
    // Any family with compute will do; lavapipe has exactly one (graphics|compute|transfer).
    for (uint32_t i = 0; i < count; ++i) {
        if (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) return i;
    }
    return std::nullopt;
}

// Vulkan 1.1's subgroup arithmetic (subgroupMax) in compute shaders.
bool has_subgroup_max(const InstanceTable &fn, VkPhysicalDevice device, uint32_t api_version) {
    if (api_version < VK_API_VERSION_1_1) return false;
    VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
    VkPhysicalDeviceProperties2 props2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    props2.pNext = &subgroup;
    fn.vkGetPhysicalDeviceProperties2(device, &props2);
    return (subgroup.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT) &&
           (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_ARITHMETIC_BIT);
}

VkDriverId driver_id(const InstanceTable &fn, VkPhysicalDevice device, const VkPhysicalDeviceProperties &props) {
    if (props.apiVersion < VK_API_VERSION_1_2) return VkDriverId(0);
    VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
    VkPhysicalDeviceProperties2 props2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    props2.pNext = &driver;
    fn.vkGetPhysicalDeviceProperties2(device, &props2);
    return driver.driverID;
}

// maxMemoryAllocationSize and maxBufferSize, where the device's Vulkan version has them.
std::pair<VkDeviceSize, VkDeviceSize> size_limits(const InstanceTable &fn, VkPhysicalDevice device,
                                                  uint32_t api_version) {
    VkDeviceSize none = ~VkDeviceSize(0);
    if (api_version < VK_API_VERSION_1_1) return {none, none};
    VkPhysicalDeviceMaintenance4Properties four{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_4_PROPERTIES};
    VkPhysicalDeviceMaintenance3Properties three{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
    if (api_version >= VK_API_VERSION_1_3) three.pNext = &four;
    VkPhysicalDeviceProperties2 props2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    props2.pNext = &three;
    fn.vkGetPhysicalDeviceProperties2(device, &props2);
    return {three.maxMemoryAllocationSize, api_version >= VK_API_VERSION_1_3 ? four.maxBufferSize : none};
}

bool has_extension(const InstanceTable &fn, VkPhysicalDevice device, const char *name) {
    uint32_t count = 0;
    vk_check(fn.vkEnumerateDeviceExtensionProperties(device, nullptr, &count, nullptr),
             "vkEnumerateDeviceExtensionProperties");
    std::vector<VkExtensionProperties> extensions(count);
    vk_check(fn.vkEnumerateDeviceExtensionProperties(device, nullptr, &count, extensions.data()),
             "vkEnumerateDeviceExtensionProperties");
    return std::any_of(extensions.begin(), extensions.end(),
                       [&](const VkExtensionProperties &e) { return std::strcmp(e.extensionName, name) == 0; });
}

// minImportedHostPointerAlignment where host memory is worth importing: on a CPU
// device, whose memory is the process's anyway (a GPU would read it across the bus).
VkDeviceSize host_import_alignment(const InstanceTable &fn, VkPhysicalDevice device,
                                   const VkPhysicalDeviceProperties &props) {
    if (props.deviceType != VK_PHYSICAL_DEVICE_TYPE_CPU || props.apiVersion < VK_API_VERSION_1_1 ||
        !has_extension(fn, device, VK_EXT_EXTERNAL_MEMORY_HOST_EXTENSION_NAME)) {
        return 0;
    }
    VkPhysicalDeviceExternalMemoryHostPropertiesEXT host{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_EXTERNAL_MEMORY_HOST_PROPERTIES_EXT};
    VkPhysicalDeviceProperties2 props2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    props2.pNext = &host;
    fn.vkGetPhysicalDeviceProperties2(device, &props2);
    return host.minImportedHostPointerAlignment;
}

int preference(VkPhysicalDeviceType type) {
    switch (type) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
        default: return 4;
    }
}

}  // namespace

namespace {

// The largest device-local heap.
std::optional<uint32_t> main_device_heap(const VkPhysicalDeviceMemoryProperties &props) {
    std::optional<uint32_t> best;
    for (uint32_t h = 0; h < props.memoryHeapCount; ++h) {
        if (!(props.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)) continue;
        if (!best || props.memoryHeaps[h].size > props.memoryHeaps[*best].size) best = h;
    }
    return best;
}

}  // namespace

std::optional<uint32_t> memory_type(const VkPhysicalDeviceMemoryProperties &props, uint32_t allowed, Memory memory) {
    const VkMemoryPropertyFlags visible = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
    const VkMemoryPropertyFlags coherent = VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    const VkMemoryPropertyFlags local = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
    const std::optional<uint32_t> main_heap = main_device_heap(props);
    // How much a type suits the kind: 0 not at all, higher better.
    auto score = [&](const VkMemoryType &t) {
        const VkMemoryPropertyFlags f = t.propertyFlags;
        switch (memory) {
            case Memory::mapped:
                return (f & (visible | coherent)) != (visible | coherent) ? 0 : (f & local) ? 2 : 1;
            case Memory::device:
                return (f & local) && t.heapIndex == main_heap ? 3 : (f & local) ? 2 : 1;
            case Memory::readback:
                return !(f & visible) ? 0 : (f & VK_MEMORY_PROPERTY_HOST_CACHED_BIT) ? 2 : 1;
            case Memory::staging:
                return (f & (visible | coherent)) != (visible | coherent) ? 0 : (f & local) ? 1 : 2;
        }
        return 0;
    };
    std::optional<uint32_t> found;
    for (uint32_t i = 0; i < props.memoryTypeCount; ++i) {
        if (!(allowed & (1u << i)) || score(props.memoryTypes[i]) == 0) continue;
        if (!found || score(props.memoryTypes[i]) > score(props.memoryTypes[*found])) found = i;
    }
    return found;
}

bool needs_staging(const VkPhysicalDeviceMemoryProperties &props) {
    std::optional<uint32_t> heap = main_device_heap(props);
    if (!heap) return false;  // no device-local memory at all: everything is mapped
    const VkMemoryPropertyFlags visible = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    for (uint32_t i = 0; i < props.memoryTypeCount; ++i) {
        const VkMemoryType &t = props.memoryTypes[i];
        if (t.heapIndex == *heap && (t.propertyFlags & visible) == visible) return false;
    }
    return true;
}

std::optional<std::string> heap_shortfall(const VkPhysicalDeviceMemoryProperties &props,
                                          const std::vector<BufferRequest> &requests) {
    std::vector<VkDeviceSize> needed(props.memoryHeapCount, 0);
    std::vector<std::string> largest(props.memoryHeapCount);
    std::vector<VkDeviceSize> largest_size(props.memoryHeapCount, 0);
    const bool staged = needs_staging(props);
    for (const BufferRequest &r : requests) {
        Memory kind = r.memory == Memory::device && !staged ? Memory::mapped : r.memory;
        std::optional<uint32_t> type = memory_type(props, ~0u, kind);
        if (!type) return std::string("no memory type for the ") + r.what + " buffer";
        uint32_t heap = props.memoryTypes[*type].heapIndex;
        needed[heap] += r.size;
        if (r.size > largest_size[heap]) {
            largest_size[heap] = r.size;
            largest[heap] = r.what;
        }
    }
    for (uint32_t h = 0; h < props.memoryHeapCount; ++h) {
        if (needed[h] <= props.memoryHeaps[h].size) continue;
        return "the buffers need " + std::to_string(needed[h]) + " bytes of memory heap " + std::to_string(h) +
               ", which holds " + std::to_string(props.memoryHeaps[h].size) + " (the largest, the " + largest[h] +
               " buffer, " + std::to_string(largest_size[h]) + " bytes)";
    }
    return std::nullopt;
}

std::size_t validation_message_count() {
    return g_validation_messages;
}

void ValidationLog::report(const char *message) {
    {
        std::lock_guard lock(mutex_);
        if (held_) {
            held_->emplace_back(message);
            return;
        }
    }
    ++count_;
    ++g_validation_messages;
    std::fprintf(stderr, "cylcast: vulkan validation: %s\n", message);
}

// Messages that arrive while vkCreateInstance runs are held back: when it fails (no
// driver), they are the loader's account of the failure that cylcast reports itself,
// and `--backend auto` must print one line of warning, not the loader's log.
void ValidationLog::hold() {
    std::lock_guard lock(mutex_);
    held_.emplace();
}

// Reports the held messages, or drops them when `keep` is false.
void ValidationLog::release(bool keep) {
    std::vector<std::string> held;
    {
        std::lock_guard lock(mutex_);
        held = std::move(*held_);
        held_.reset();
    }
    if (!keep) return;
    for (const std::string &m : held) report(m.c_str());
}

const char *device_type_name(VkPhysicalDeviceType type) {
    switch (type) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
        default: return "other";
    }
}

const char *PhysicalDeviceInfo::unusable() const {
    if (!compute_family) return "no compute queue";
    if (!subgroup_max) return "no subgroup arithmetic (subgroupMax) in compute shaders";
    return nullptr;
}

unsigned default_device(const std::vector<PhysicalDeviceInfo> &devices) {
    std::optional<unsigned> best;
    for (unsigned i = 0; i < devices.size(); ++i) {
        if (devices[i].unusable()) continue;
        if (!best || preference(devices[i].type) < preference(devices[*best].type)) best = i;
    }
    if (!best) {
        throw NoDeviceError("no Vulkan device with a compute queue and subgroup arithmetic "
                            "(is mesa-vulkan-drivers installed?)");
    }
    return *best;
}

Instance::Instance(bool validate) {
    load_vulkan_loader();
    if (validate && !layer_available(kValidationLayer)) {
        throw RenderError(std::string("validation requested but ") + kValidationLayer +
                          " is not installed (Debian package vulkan-validationlayers)");
    }
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "cylcast";
    app.apiVersion = VK_API_VERSION_1_2;  // devices below 1.2 still work; 1.2 adds the driver id

    std::array<VkValidationFeatureEnableEXT, 1> enables{VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
    VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
    features.enabledValidationFeatureCount = uint32_t(enables.size());
    features.pEnabledValidationFeatures = enables.data();
    // Chained on the instance too, so instance creation and destruction are checked.
    VkDebugUtilsMessengerCreateInfoEXT messenger = messenger_info(log_.get());
    features.pNext = &messenger;

    const char *extensions[] = {VK_EXT_DEBUG_UTILS_EXTENSION_NAME};
    VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    info.pApplicationInfo = &app;
    if (validate) {
        info.pNext = &features;
        info.enabledLayerCount = 1;
        info.ppEnabledLayerNames = &kValidationLayer;
        info.enabledExtensionCount = 1;
        info.ppEnabledExtensionNames = extensions;
    }
    log_->hold();
    VkResult created = vkCreateInstance(&info, nullptr, &instance_);
    log_->release(created == VK_SUCCESS);
    if (created == VK_ERROR_INCOMPATIBLE_DRIVER) {
        throw NoDeviceError("vkCreateInstance: VK_ERROR_INCOMPATIBLE_DRIVER: no Vulkan driver found, "
                            "install mesa-vulkan-drivers; VK_LOADER_DEBUG=error,warn explains");
    }
    vk_check(created, "vkCreateInstance");
    fn_ = load_instance_table(instance_);
    pin_loaded_libraries();
    if (const char *missing = missing_function(fn_, validate)) {
        if (fn_.vkDestroyInstance != nullptr) fn_.vkDestroyInstance(instance_, nullptr);
        throw RenderError(std::string("vkGetInstanceProcAddr: ") + missing + " is missing");
    }
    if (validate) create_messenger(messenger);
}

void Instance::create_messenger(const VkDebugUtilsMessengerCreateInfoEXT &info) {
    VkResult made = fn_.vkCreateDebugUtilsMessengerEXT(instance_, &info, nullptr, &messenger_);
    if (made != VK_SUCCESS) fn_.vkDestroyInstance(instance_, nullptr);
    vk_check(made, "vkCreateDebugUtilsMessengerEXT");
}

Instance::~Instance() {
    if (messenger_ != VK_NULL_HANDLE) fn_.vkDestroyDebugUtilsMessengerEXT(instance_, messenger_, nullptr);
    fn_.vkDestroyInstance(instance_, nullptr);
}

std::vector<PhysicalDeviceInfo> Instance::physical_devices() const {
    uint32_t count = 0;
    vk_check(fn_.vkEnumeratePhysicalDevices(instance_, &count, nullptr), "vkEnumeratePhysicalDevices");
    std::vector<VkPhysicalDevice> handles(count);
    vk_check(fn_.vkEnumeratePhysicalDevices(instance_, &count, handles.data()), "vkEnumeratePhysicalDevices");
    if (handles.empty()) throw NoDeviceError("vkEnumeratePhysicalDevices found no device (is mesa-vulkan-drivers installed?)");
    std::vector<PhysicalDeviceInfo> devices;
    for (VkPhysicalDevice handle : handles) {
        VkPhysicalDeviceProperties props;
        fn_.vkGetPhysicalDeviceProperties(handle, &props);
        devices.push_back({handle, props.deviceName, props.deviceType, props.apiVersion, driver_id(fn_, handle, props),
                           compute_family(fn_, handle), has_subgroup_max(fn_, handle, props.apiVersion)});
    }
    return devices;
}

Device::Device(const Instance &instance, const PhysicalDeviceInfo &physical)
    : physical_(physical.handle), queue_family_(physical.compute_family.value()) {
    const InstanceTable &fn = instance.fn();
    fn.vkGetPhysicalDeviceProperties(physical_, &properties_);
    fn.vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
    std::tie(max_allocation_, max_buffer_) = size_limits(fn, physical_, properties_.apiVersion);
    import_alignment_ = host_import_alignment(fn, physical_, properties_);
    const char *extensions[] = {VK_EXT_EXTERNAL_MEMORY_HOST_EXTENSION_NAME};
    float priority = 1.0f;
    VkDeviceQueueCreateInfo queue{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    queue.queueFamilyIndex = queue_family_;
    queue.queueCount = 1;
    queue.pQueuePriorities = &priority;
    VkDeviceCreateInfo info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    info.queueCreateInfoCount = 1;
    info.pQueueCreateInfos = &queue;
    info.enabledExtensionCount = import_alignment_ != 0 ? 1 : 0;
    info.ppEnabledExtensionNames = extensions;
    VkResult created = fn.vkCreateDevice(physical_, &info, nullptr, &device_);
    if (created != VK_SUCCESS) throw NoDeviceError(std::string("vkCreateDevice: ") + vk_result_name(created));
    // Straight to the driver, past the loader's dispatch, and this device's own: no
    // process-wide pointer is written, so devices on other threads are untouched.
    volkLoadDeviceTable(&fn_, device_);
    fn_.vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
}

Device::~Device() {
    fn_.vkDestroyDevice(device_, nullptr);
}

uint32_t Device::pick_memory_type(uint32_t allowed_types, Memory memory, const char *what) const {
    std::optional<uint32_t> found = memory_type(memory_, allowed_types, memory);
    if (!found) throw RenderError(std::string("no suitable Vulkan memory type for the ") + what + " buffer");
    return *found;
}

void Device::check_size(VkDeviceSize size, VkDeviceSize limit, const char *limit_name, const char *what) const {
    if (size <= limit) return;
    throw RenderError(std::string("the ") + what + " buffer needs " + std::to_string(size) + " bytes, more than " +
                      name() + "'s " + limit_name + " of " + std::to_string(limit) + " bytes");
}

// A buffer with no memory yet, and what memory it needs.
Buffer Device::unbound_buffer(VkDeviceSize size, VkBufferUsageFlags usage, const void *next,
                              VkMemoryRequirements &needs) const {
    Buffer out;
    out.size = size;
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.pNext = next;
    info.size = size;
    info.usage = usage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    VkBuffer buffer = VK_NULL_HANDLE;
    vk_check(fn_.vkCreateBuffer(device_, &info, nullptr, &buffer), "vkCreateBuffer");
    out.buffer = {*this, buffer};
    fn_.vkGetBufferMemoryRequirements(device_, buffer, &needs);
    return out;
}

Buffer Device::create_buffer(VkDeviceSize size, VkBufferUsageFlags usage, const char *what, Memory memory) const {
    check_size(size, max_buffer_, "maxBufferSize", what);
    check_size(size, max_allocation_, "maxMemoryAllocationSize", what);
    VkMemoryRequirements needs;
    Buffer out = unbound_buffer(size, usage, nullptr, needs);
    const VkBuffer buffer = out.buffer.get();
    VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    alloc.allocationSize = needs.size;
    alloc.memoryTypeIndex = pick_memory_type(needs.memoryTypeBits, memory, what);
    check_size(needs.size, memory_.memoryHeaps[memory_.memoryTypes[alloc.memoryTypeIndex].heapIndex].size,
               "memory heap size", what);
    VkDeviceMemory memory_handle = VK_NULL_HANDLE;
    VkResult allocated = fn_.vkAllocateMemory(device_, &alloc, nullptr, &memory_handle);
    if (allocated != VK_SUCCESS) {
        throw RenderError(std::string("vkAllocateMemory: ") + vk_result_name(allocated) + " for the " + what +
                          " buffer (" + std::to_string(needs.size) + " bytes)");
    }
    out.memory = {*this, memory_handle};
    vk_check(fn_.vkBindBufferMemory(device_, buffer, memory_handle, 0), "vkBindBufferMemory");
    const VkMemoryPropertyFlags flags = memory_.memoryTypes[alloc.memoryTypeIndex].propertyFlags;
    out.coherent = (flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT) != 0;
    if (!(flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT)) return out;
    vk_check(fn_.vkMapMemory(device_, memory_handle, 0, VK_WHOLE_SIZE, 0, &out.mapped), "vkMapMemory");
    // lavapipe's memory is the process's own, mapped as it is: still untouched here.
    prefer_huge_pages(out.mapped, size);
    return out;
}

Buffer Device::import_buffer(void *host, VkDeviceSize size, VkDeviceSize allocation, VkBufferUsageFlags usage,
                             const char *what) const {
    const auto address = reinterpret_cast<std::uintptr_t>(host);
    if (import_alignment_ == 0 || address % import_alignment_ != 0 || allocation % import_alignment_ != 0 ||
        size > allocation || size == 0) {
        return {};
    }
    check_size(size, max_buffer_, "maxBufferSize", what);
    check_size(allocation, max_allocation_, "maxMemoryAllocationSize", what);
    const auto handle_type = VK_EXTERNAL_MEMORY_HANDLE_TYPE_HOST_ALLOCATION_BIT_EXT;
    VkMemoryHostPointerPropertiesEXT pointer{VK_STRUCTURE_TYPE_MEMORY_HOST_POINTER_PROPERTIES_EXT};
    vk_check(fn_.vkGetMemoryHostPointerPropertiesEXT(device_, handle_type, host, &pointer), "vkGetMemoryHostPointerPropertiesEXT");

    VkExternalMemoryBufferCreateInfo external{VK_STRUCTURE_TYPE_EXTERNAL_MEMORY_BUFFER_CREATE_INFO};
    external.handleTypes = handle_type;
    VkMemoryRequirements needs;
    Buffer out = unbound_buffer(size, usage, &external, needs);
    const VkBuffer buffer = out.buffer.get();
    if (needs.size > allocation) return {};
    VkImportMemoryHostPointerInfoEXT import{VK_STRUCTURE_TYPE_IMPORT_MEMORY_HOST_POINTER_INFO_EXT};
    import.handleType = handle_type;
    import.pHostPointer = host;
    VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    alloc.pNext = &import;
    alloc.allocationSize = allocation;
    alloc.memoryTypeIndex = pick_memory_type(needs.memoryTypeBits & pointer.memoryTypeBits, Memory::mapped, what);
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkResult allocated = fn_.vkAllocateMemory(device_, &alloc, nullptr, &memory);
    if (allocated != VK_SUCCESS) {
        throw RenderError(std::string("vkAllocateMemory: ") + vk_result_name(allocated) + " importing the " + what +
                          " array (" + std::to_string(allocation) + " bytes)");
    }
    out.memory = {*this, memory};
    vk_check(fn_.vkBindBufferMemory(device_, buffer, memory, 0), "vkBindBufferMemory");
    out.mapped = host;
    return out;
}

}  // namespace cylcast
