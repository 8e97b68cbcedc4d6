#include "vk/resources.h"

#include <string>

#include "core/error.h"
#include "vk/check.h"

namespace gim::vk {

namespace {

uint32_t findMemoryType(const Device& device, uint32_t typeBits, VkMemoryPropertyFlags wanted) {
  for (uint32_t i = 0; i < device.memory.memoryTypeCount; ++i)
    if ((typeBits & (1u << i)) && (device.memory.memoryTypes[i].propertyFlags & wanted) == wanted) return i;
  throw Error(ErrorKind::Vulkan, "no Vulkan memory type with properties " + std::to_string(wanted));
}

void allocate(const Device& device, const VkMemoryRequirements& requirements, VkMemoryPropertyFlags wanted,
              Owned<VkDeviceMemory, vkFreeMemory>& memory) {
  VkMemoryAllocateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  info.allocationSize = requirements.size;
  info.memoryTypeIndex = findMemoryType(device, requirements.memoryTypeBits, wanted);
  VkDeviceMemory allocated = VK_NULL_HANDLE;
  VkResult result = vkAllocateMemory(device.device, &info, nullptr, &allocated);
  if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY || result == VK_ERROR_OUT_OF_HOST_MEMORY)
    throw Error(ErrorKind::Resource, "vkAllocateMemory failed: " + std::string(resultName(result)) + " (" +
                                         std::to_string(requirements.size) + " bytes)");
  VK_CHECK(result);
  memory.adopt(device.device, allocated);
}

}  // namespace

Buffer createBuffer(const Device& device, VkDeviceSize size, VkBufferUsageFlags usage, bool hostVisible) {
  Buffer buffer;
  VkBufferCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  info.size = size;
  info.usage = usage;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VK_CREATE(buffer.buffer, device.device, vkCreateBuffer, device.device, &info, nullptr);
  buffer.size = size;
  VkMemoryRequirements requirements;
  vkGetBufferMemoryRequirements(device.device, buffer.buffer, &requirements);
  const VkMemoryPropertyFlags wanted = hostVisible ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                                                   : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
  allocate(device, requirements, wanted, buffer.memory);
  VK_CHECK(vkBindBufferMemory(device.device, buffer.buffer, buffer.memory, 0));
  if (hostVisible) VK_CHECK(vkMapMemory(device.device, buffer.memory, 0, size, 0, &buffer.data));
  return buffer;
}

Texture createTexture(const Device& device, uint32_t width, uint32_t height, uint32_t layers, VkFormat format,
                      VkImageUsageFlags usage, VkImageAspectFlags aspect) {
  Texture texture;
  VkImageCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO;
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = format;
  info.extent = {width, height, 1};
  info.mipLevels = 1;
  info.arrayLayers = layers;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = usage;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  VK_CREATE(texture.image, device.device, vkCreateImage, device.device, &info, nullptr);
  texture.format = format;
  texture.width = width;
  texture.height = height;
  texture.layers = layers;
  VkMemoryRequirements requirements;
  vkGetImageMemoryRequirements(device.device, texture.image, &requirements);
  allocate(device, requirements, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, texture.memory);
  VK_CHECK(vkBindImageMemory(device.device, texture.image, texture.memory, 0));
  VkImageViewCreateInfo view{};
  view.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO;
  view.image = texture.image;
  view.viewType = layers == 1 ? VK_IMAGE_VIEW_TYPE_2D : VK_IMAGE_VIEW_TYPE_2D_ARRAY;
  view.format = format;
  view.subresourceRange = {aspect, 0, 1, 0, layers};
  VK_CREATE(texture.view, device.device, vkCreateImageView, device.device, &view, nullptr);
  return texture;
}

Commands createCommands(const Device& device) {
  Commands commands;
  VkCommandPoolCreateInfo pool{};
  pool.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  pool.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pool.queueFamilyIndex = device.queueFamily;
  VK_CREATE(commands.pool, device.device, vkCreateCommandPool, device.device, &pool, nullptr);
  VkCommandBufferAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  alloc.commandPool = commands.pool;
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  VK_CHECK(vkAllocateCommandBuffers(device.device, &alloc, &commands.cmd));
  VkFenceCreateInfo fence{};
  fence.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
  VK_CREATE(commands.fence, device.device, vkCreateFence, device.device, &fence, nullptr);
  return commands;
}

void beginCommands(const Commands& commands, VkDevice device) {
  const VkFence fence = commands.fence;
  VK_CHECK(vkResetFences(device, 1, &fence));
  VK_CHECK(vkResetCommandBuffer(commands.cmd, 0));
  VkCommandBufferBeginInfo begin{};
  begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(commands.cmd, &begin));
}

void submitAndWait(const Commands& commands, const Device& device) {
  VK_CHECK(vkEndCommandBuffer(commands.cmd));
  VkSubmitInfo submit{};
  submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &commands.cmd;
  const VkFence fence = commands.fence;
  VK_CHECK(vkQueueSubmit(device.queue, 1, &submit, fence));
  VK_CHECK(vkWaitForFences(device.device, 1, &fence, VK_TRUE, UINT64_MAX));
}

void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, uint32_t layers, VkImageLayout from,
                  VkImageLayout to, VkAccessFlags srcAccess, VkAccessFlags dstAccess, VkPipelineStageFlags srcStage,
                  VkPipelineStageFlags dstStage) {
  VkImageMemoryBarrier barrier{};
  barrier.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER;
  barrier.srcAccessMask = srcAccess;
  barrier.dstAccessMask = dstAccess;
  barrier.oldLayout = from;
  barrier.newLayout = to;
  barrier.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.image = image;
  barrier.subresourceRange = {aspect, 0, 1, 0, layers};
  vkCmdPipelineBarrier(cmd, srcStage, dstStage, 0, 0, nullptr, 0, nullptr, 1, &barrier);
}

void memoryBarrier(VkCommandBuffer cmd, VkAccessFlags srcAccess, VkAccessFlags dstAccess, VkPipelineStageFlags srcStage,
                   VkPipelineStageFlags dstStage) {
  VkMemoryBarrier barrier{};
  barrier.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  barrier.srcAccessMask = srcAccess;
  barrier.dstAccessMask = dstAccess;
  vkCmdPipelineBarrier(cmd, srcStage, dstStage, 0, 1, &barrier, 0, nullptr, 0, nullptr);
}

void recordUpload(VkCommandBuffer cmd, const Texture& texture, VkBuffer staging, VkDeviceSize offset,
                  VkPipelineStageFlags readStages) {
  imageBarrier(cmd, texture.image, VK_IMAGE_ASPECT_COLOR_BIT, texture.layers, VK_IMAGE_LAYOUT_UNDEFINED,
               VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT,
               VK_PIPELINE_STAGE_TRANSFER_BIT);
  VkBufferImageCopy region{};
  region.bufferOffset = offset;
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, texture.layers};
  region.imageExtent = {texture.width, texture.height, 1};
  vkCmdCopyBufferToImage(cmd, staging, texture.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
  imageBarrier(cmd, texture.image, VK_IMAGE_ASPECT_COLOR_BIT, texture.layers, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
               VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_SHADER_READ_BIT,
               VK_PIPELINE_STAGE_TRANSFER_BIT, readStages);
}

}  // namespace gim::vk
