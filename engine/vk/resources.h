#pragma once
// Buffers, images and one-shot command submission. Host-visible buffers stay mapped.
#include <vulkan/vulkan.h>

#include "vk/device.h"

namespace gim::vk {

struct Buffer {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize size = 0;
  void* data = nullptr;  // mapped when host visible
};

struct Texture {
  VkImage image = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkFormat format = VK_FORMAT_UNDEFINED;
  uint32_t width = 0, height = 0, layers = 0;
};

// `hostVisible`: host-visible and coherent memory, mapped; else device-local.
void createBuffer(Buffer& buffer, const Device& device, VkDeviceSize size, VkBufferUsageFlags usage, bool hostVisible);
void destroyBuffer(Buffer& buffer, VkDevice device);

// A 2D image (layers == 1) or 2D array image, with a view of the matching type.
void createTexture(Texture& texture, const Device& device, uint32_t width, uint32_t height, uint32_t layers,
                   VkFormat format, VkImageUsageFlags usage, VkImageAspectFlags aspect);
void destroyTexture(Texture& texture, VkDevice device);

// One command buffer and its fence.
struct Commands {
  VkCommandPool pool = VK_NULL_HANDLE;
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;
};
void createCommands(Commands& commands, const Device& device);
void destroyCommands(Commands& commands, VkDevice device);
void beginCommands(const Commands& commands, VkDevice device);
void submitAndWait(const Commands& commands, const Device& device);

// Records: whole image UNDEFINED -> TRANSFER_DST, copy from `staging` (tightly packed, layer
// after layer), -> SHADER_READ_ONLY for the given stages.
void recordUpload(VkCommandBuffer cmd, const Texture& texture, const Buffer& staging, VkPipelineStageFlags readStages);

void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, uint32_t layers, VkImageLayout from,
                  VkImageLayout to, VkAccessFlags srcAccess, VkAccessFlags dstAccess, VkPipelineStageFlags srcStage,
                  VkPipelineStageFlags dstStage);
void memoryBarrier(VkCommandBuffer cmd, VkAccessFlags srcAccess, VkAccessFlags dstAccess, VkPipelineStageFlags srcStage,
                   VkPipelineStageFlags dstStage);

}  // namespace gim::vk
