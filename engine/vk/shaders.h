#pragma once
// The SPIR-V of shaders/, compiled at build time and embedded (cmake/vulkan.cmake).
#include <cstddef>
#include <cstdint>

#include <vulkan/vulkan.h>

#include "vk/resources.h"

namespace gim::vk {

enum class Shader {
  StreamCount, StreamRows, StreamTotal, StreamEmit,
  LodSelect, LodBorder, LodCount, LodRows, LodTotal, LodEmit,
  ImageVert, MeshVert, ShadeFrag
};

struct Spirv {
  const uint32_t* code = nullptr;
  size_t bytes = 0;
};

Spirv spirv(Shader shader);
OwnedShaderModule createShaderModule(VkDevice device, Shader shader);

}  // namespace gim::vk
