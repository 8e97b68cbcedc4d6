#pragma once
// VK_CHECK: every VkResult is checked, in every build type; a failure throws
// gim::Error(ErrorKind::Vulkan, "vkCreateX failed: VK_ERROR_...").
#include <vulkan/vulkan.h>

namespace gim::vk {

const char* resultName(VkResult result);
[[noreturn]] void throwVulkan(const char* call, VkResult result);

}  // namespace gim::vk

#define VK_CHECK(call)                                                             \
  do {                                                                             \
    VkResult vkCheckResult_ = (call);                                              \
    if (vkCheckResult_ != VK_SUCCESS) ::gim::vk::throwVulkan(#call, vkCheckResult_); \
  } while (0)
