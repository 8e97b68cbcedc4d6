#include "vk/device.h"

#include <cstdio>
#include <cstring>

#if defined(__SANITIZE_ADDRESS__)
#include <dlfcn.h>
#include <link.h>
#endif

#include "core/error.h"
#include "vk/check.h"

namespace gim::vk {

const char* resultName(VkResult result) {
  switch (result) {
#define GIM_RESULT(r) \
  case r:             \
    return #r;
    GIM_RESULT(VK_SUCCESS)
    GIM_RESULT(VK_NOT_READY)
    GIM_RESULT(VK_TIMEOUT)
    GIM_RESULT(VK_INCOMPLETE)
    GIM_RESULT(VK_ERROR_OUT_OF_HOST_MEMORY)
    GIM_RESULT(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    GIM_RESULT(VK_ERROR_INITIALIZATION_FAILED)
    GIM_RESULT(VK_ERROR_DEVICE_LOST)
    GIM_RESULT(VK_ERROR_MEMORY_MAP_FAILED)
    GIM_RESULT(VK_ERROR_LAYER_NOT_PRESENT)
    GIM_RESULT(VK_ERROR_EXTENSION_NOT_PRESENT)
    GIM_RESULT(VK_ERROR_FEATURE_NOT_PRESENT)
    GIM_RESULT(VK_ERROR_INCOMPATIBLE_DRIVER)
    GIM_RESULT(VK_ERROR_TOO_MANY_OBJECTS)
    GIM_RESULT(VK_ERROR_FORMAT_NOT_SUPPORTED)
    GIM_RESULT(VK_ERROR_FRAGMENTED_POOL)
    GIM_RESULT(VK_ERROR_OUT_OF_POOL_MEMORY)
    GIM_RESULT(VK_ERROR_UNKNOWN)
#undef GIM_RESULT
    default:
      return "VK_ERROR_(unnamed)";
  }
}

void throwVulkan(const char* call, VkResult result) {
  std::string name(call);
  name = name.substr(0, name.find('('));
  throw Error(ErrorKind::Vulkan, name + " failed: " + resultName(result));
}

namespace {

const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

VKAPI_ATTR VkBool32 VKAPI_CALL debugCallback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                             VkDebugUtilsMessageTypeFlagsEXT,
                                             const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  if (severity < VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) return VK_FALSE;
  auto* log = static_cast<ValidationLog*>(user);
  log->count++;
  std::lock_guard lock(log->mutex);
  if (log->messages.size() < 16) log->messages.push_back(data->pMessage ? data->pMessage : "");
  std::fprintf(stderr, "vulkan validation: %s\n", data->pMessage ? data->pMessage : "");
  return VK_FALSE;
}

bool hasLayer(const char* name) {
  uint32_t count = 0;
  VK_CHECK(vkEnumerateInstanceLayerProperties(&count, nullptr));
  std::vector<VkLayerProperties> layers(count);
  VK_CHECK(vkEnumerateInstanceLayerProperties(&count, layers.data()));
  for (const VkLayerProperties& layer : layers)
    if (std::strcmp(layer.layerName, name) == 0) return true;
  return false;
}

// The first queue family that does graphics and compute, or UINT32_MAX.
uint32_t findQueueFamily(VkPhysicalDevice physical) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, families.data());
  for (uint32_t i = 0; i < count; ++i)
    if ((families[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) && (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT))
      return i;
  return UINT32_MAX;
}

#if defined(__SANITIZE_ADDRESS__)
// Drivers (lavapipe's LLVM caches) keep global state that the loader's dlclose makes
// unreachable, which LeakSanitizer then reports as leaks in an unknown module. Sanitizer builds
// pin the loaded driver and layer libraries so that state stays reachable.
void pinVulkanLibraries() {
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void*) {
        const std::string name = info->dlpi_name ? info->dlpi_name : "";
        const std::string base = name.substr(name.find_last_of('/') + 1);
        if (base.rfind("libvulkan_", 0) == 0 || base.rfind("libVkLayer_", 0) == 0)
          dlopen(name.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
        return 0;
      },
      nullptr);
}
#else
void pinVulkanLibraries() {}
#endif

}  // namespace

void createDevice(Device& device, const DeviceOptions& options) {
  if (device.instance) throw Error(ErrorKind::InvalidArgument, "createDevice: device already created");
  device.log = std::make_unique<ValidationLog>();

  if (options.validation && !hasLayer(kValidationLayer))
    throw Error(ErrorKind::Vulkan, std::string("validation requested but layer ") + kValidationLayer + " is not installed");

  VkApplicationInfo app{};

  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "gim";
  app.apiVersion = VK_API_VERSION_1_1;

  VkDebugUtilsMessengerCreateInfoEXT messengerInfo{};

  messengerInfo.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
  messengerInfo.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  messengerInfo.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                              VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  messengerInfo.pfnUserCallback = debugCallback;
  messengerInfo.pUserData = device.log.get();

  const char* extension = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
  VkInstanceCreateInfo instanceInfo{};
  instanceInfo.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  instanceInfo.pApplicationInfo = &app;
  if (options.validation) {
    instanceInfo.enabledLayerCount = 1;
    instanceInfo.ppEnabledLayerNames = &kValidationLayer;
    instanceInfo.enabledExtensionCount = 1;
    instanceInfo.ppEnabledExtensionNames = &extension;
    instanceInfo.pNext = &messengerInfo;  // also reports instance creation and destruction
  }
  // Created into locals: a failed vkCreate* leaves its output undefined.
  VkInstance instance = VK_NULL_HANDLE;
  VkResult result = vkCreateInstance(&instanceInfo, nullptr, &instance);
  if (result == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw Error(ErrorKind::Vulkan, "no Vulkan driver found (vkCreateInstance failed: VK_ERROR_INCOMPATIBLE_DRIVER)");
  VK_CHECK(result);
  device.instance = instance;

  {
    if (options.validation) {
      auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
          vkGetInstanceProcAddr(device.instance, "vkCreateDebugUtilsMessengerEXT"));
      if (!create) throw Error(ErrorKind::Vulkan, "vkCreateDebugUtilsMessengerEXT is not available");
      VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
      VK_CHECK(create(device.instance, &messengerInfo, nullptr, &messenger));
      device.messenger = messenger;
    }

    uint32_t count = 0;
    VK_CHECK(vkEnumeratePhysicalDevices(device.instance, &count, nullptr));
    std::vector<VkPhysicalDevice> physicals(count);
    VK_CHECK(vkEnumeratePhysicalDevices(device.instance, &count, physicals.data()));
    for (VkPhysicalDevice physical : physicals) {
      if (findQueueFamily(physical) == UINT32_MAX) continue;
      VkPhysicalDeviceProperties properties;
      vkGetPhysicalDeviceProperties(physical, &properties);
      if (properties.apiVersion < VK_API_VERSION_1_1) continue;
      bool discrete = properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU;
      if (device.physical == VK_NULL_HANDLE || (options.preferDiscrete && discrete &&
                                                device.properties.deviceType != VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU)) {
        device.physical = physical;
        device.properties = properties;
      }
    }
    if (device.physical == VK_NULL_HANDLE)
      throw Error(ErrorKind::Vulkan, "no Vulkan 1.1 device with a graphics and compute queue found (" +
                                         std::to_string(count) + " devices)");

    device.queueFamily = findQueueFamily(device.physical);
    vkGetPhysicalDeviceMemoryProperties(device.physical, &device.memory);
    VkPhysicalDeviceFeatures available;
    vkGetPhysicalDeviceFeatures(device.physical, &available);
    device.fillModeNonSolid = available.fillModeNonSolid;
    // 0xFFFFFFFF is the primitive restart index, never a vertex, even with restart off.
    device.maxIndexValue = available.fullDrawIndexUint32 ? 0xFFFFFFFEu : device.properties.limits.maxDrawIndexedIndexValue;
    {
      uint32_t familyCount = 0;
      vkGetPhysicalDeviceQueueFamilyProperties(device.physical, &familyCount, nullptr);
      std::vector<VkQueueFamilyProperties> families(familyCount);
      vkGetPhysicalDeviceQueueFamilyProperties(device.physical, &familyCount, families.data());
      device.timestampValidBits = families[device.queueFamily].timestampValidBits;
    }

    float priority = 1.0f;
    VkDeviceQueueCreateInfo queueInfo{};
    queueInfo.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
    queueInfo.queueFamilyIndex = device.queueFamily;
    queueInfo.queueCount = 1;
    queueInfo.pQueuePriorities = &priority;

    VkPhysicalDeviceFeatures features{};
    features.fillModeNonSolid = available.fillModeNonSolid;
    features.fullDrawIndexUint32 = available.fullDrawIndexUint32;
    features.pipelineStatisticsQuery = available.pipelineStatisticsQuery;
    device.pipelineStatistics = available.pipelineStatisticsQuery;
    VkDeviceCreateInfo deviceInfo{};
    deviceInfo.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
    deviceInfo.queueCreateInfoCount = 1;
    deviceInfo.pQueueCreateInfos = &queueInfo;
    deviceInfo.pEnabledFeatures = &features;
    VkDevice created = VK_NULL_HANDLE;
    VK_CHECK(vkCreateDevice(device.physical, &deviceInfo, nullptr, &created));
    device.device = created;
    vkGetDeviceQueue(device.device, device.queueFamily, 0, &device.queue);
    pinVulkanLibraries();
  }
}

Device::~Device() {
  Device& device = *this;
  if (device.device) vkDestroyDevice(device.device, nullptr);
  if (device.messenger) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(device.instance, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(device.instance, device.messenger, nullptr);
  }
  if (device.instance) vkDestroyInstance(device.instance, nullptr);
  device.device = VK_NULL_HANDLE;
  device.messenger = VK_NULL_HANDLE;
  device.instance = VK_NULL_HANDLE;
}

}  // namespace gim::vk
