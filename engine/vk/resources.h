#pragma once
// Owners of Vulkan handles, buffers, images and one-shot command submission. Every owner is
// move-only and destroys its handle in its destructor, so a gim::Error thrown anywhere leaves
// nothing behind. Host-visible buffers stay mapped.
#include <cstdint>
#include <utility>

#include <vulkan/vulkan.h>

#include "vk/check.h"
#include "vk/device.h"

namespace gim::vk {

// One handle made by a VkDevice, destroyed with Destroy(device, handle, nullptr). Filled by
// VK_CREATE below (a failed vkCreate* leaves its output undefined, so nothing is adopted then).
template <class T, auto Destroy>
class Owned {
public:
  Owned() = default;
  Owned(const Owned&) = delete;
  Owned& operator=(const Owned&) = delete;
  Owned(Owned&& o) noexcept : device_(o.device_), handle_(std::exchange(o.handle_, T{})) {}
  Owned& operator=(Owned&& o) noexcept {
    if (this != &o) {
      reset();
      device_ = o.device_;
      handle_ = std::exchange(o.handle_, T{});
    }
    return *this;
  }
  ~Owned() { reset(); }

  void adopt(VkDevice device, T handle) {
    reset();
    device_ = device;
    handle_ = handle;
  }
  void reset() {
    if (handle_) Destroy(device_, handle_, nullptr);
    handle_ = T{};
  }
  T get() const { return handle_; }
  operator T() const { return handle_; }
  explicit operator bool() const { return handle_ != T{}; }

private:
  VkDevice device_ = VK_NULL_HANDLE;
  T handle_{};
};

// VK_CREATE(owner, device, vkCreateX, args...): calls vkCreateX(args..., &handle) under VK_CHECK,
// then `owner` adopts the handle.
#define VK_CREATE(owner, device, fn, ...)      \
  do {                                         \
    decltype((owner).get()) vkCreated_{};      \
    VK_CHECK(fn(__VA_ARGS__, &vkCreated_));    \
    (owner).adopt((device), vkCreated_);       \
  } while (0)

using OwnedSampler = Owned<VkSampler, vkDestroySampler>;
using OwnedSetLayout = Owned<VkDescriptorSetLayout, vkDestroyDescriptorSetLayout>;
using OwnedPipelineLayout = Owned<VkPipelineLayout, vkDestroyPipelineLayout>;
using OwnedDescriptorPool = Owned<VkDescriptorPool, vkDestroyDescriptorPool>;
using OwnedPipeline = Owned<VkPipeline, vkDestroyPipeline>;
using OwnedRenderPass = Owned<VkRenderPass, vkDestroyRenderPass>;
using OwnedFramebuffer = Owned<VkFramebuffer, vkDestroyFramebuffer>;
using OwnedShaderModule = Owned<VkShaderModule, vkDestroyShaderModule>;
using OwnedQueryPool = Owned<VkQueryPool, vkDestroyQueryPool>;

// A buffer and its own memory; `data` is the mapping when host visible.
struct Buffer {
  Owned<VkDeviceMemory, vkFreeMemory> memory;
  Owned<VkBuffer, vkDestroyBuffer> buffer;  // destroyed before its memory
  VkDeviceSize size = 0;
  void* data = nullptr;
};

// A 2D image (layers == 1) or 2D array image, its memory and a view of the matching type.
struct Texture {
  Owned<VkDeviceMemory, vkFreeMemory> memory;
  Owned<VkImage, vkDestroyImage> image;
  Owned<VkImageView, vkDestroyImageView> view;
  VkFormat format = VK_FORMAT_UNDEFINED;
  uint32_t width = 0, height = 0, layers = 0;
};

// `hostVisible`: host-visible and coherent memory, mapped; else device-local.
Buffer createBuffer(const Device& device, VkDeviceSize size, VkBufferUsageFlags usage, bool hostVisible);
Texture createTexture(const Device& device, uint32_t width, uint32_t height, uint32_t layers, VkFormat format,
                      VkImageUsageFlags usage, VkImageAspectFlags aspect);

// One command buffer (freed with its pool) and its fence.
struct Commands {
  Owned<VkCommandPool, vkDestroyCommandPool> pool;
  Owned<VkFence, vkDestroyFence> fence;
  VkCommandBuffer cmd = VK_NULL_HANDLE;
};
Commands createCommands(const Device& device);
void beginCommands(const Commands& commands, VkDevice device);
void submitAndWait(const Commands& commands, const Device& device);

// Records: image layers UNDEFINED -> TRANSFER_DST, copy from `staging` at `offset` (tightly
// packed, layer after layer), -> SHADER_READ_ONLY for the given stages.
void recordUpload(VkCommandBuffer cmd, const Texture& texture, VkBuffer staging, VkDeviceSize offset,
                  VkPipelineStageFlags readStages);

void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, uint32_t layers, VkImageLayout from,
                  VkImageLayout to, VkAccessFlags srcAccess, VkAccessFlags dstAccess, VkPipelineStageFlags srcStage,
                  VkPipelineStageFlags dstStage);
void memoryBarrier(VkCommandBuffer cmd, VkAccessFlags srcAccess, VkAccessFlags dstAccess, VkPipelineStageFlags srcStage,
                   VkPipelineStageFlags dstStage);

}  // namespace gim::vk
