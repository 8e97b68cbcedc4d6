#pragma once
// Headless Vulkan instance and device: no surface extensions, one queue that does graphics and
// compute. A discrete GPU is preferred when asked, any device (lavapipe included) is accepted.
#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

namespace gim::vk {

struct DeviceOptions {
  bool validation = false;     // VK_LAYER_KHRONOS_validation + a debug messenger counting messages
  bool preferDiscrete = true;
};

// Every validation message (any severity of warning or error) is counted and kept.
struct ValidationLog {
  std::atomic<uint32_t> count{0};
  std::mutex mutex;
  std::vector<std::string> messages;  // the first few
};

// Owns the instance, the debug messenger and the device, destroyed in reverse order (after
// every object made from them: owners of those objects must go first).
struct Device {
  Device() = default;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;
  ~Device();

  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t queueFamily = 0;
  VkPhysicalDeviceProperties properties{};
  VkPhysicalDeviceMemoryProperties memory{};
  bool fillModeNonSolid = false;
  uint32_t timestampValidBits = 0;
  uint32_t maxIndexValue = 0;  // largest index value of an indexed draw (fullDrawIndexUint32 enabled where offered)
  bool pipelineStatistics = false;  // pipelineStatisticsQuery (enabled where offered)
  std::unique_ptr<ValidationLog> log;
};

// Fills an empty `device`. Throws gim::Error(Vulkan) when there is no Vulkan driver or no usable
// device; what was created by then is destroyed with `device`.
void createDevice(Device& device, const DeviceOptions& options);

}  // namespace gim::vk
