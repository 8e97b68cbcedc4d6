#pragma once
// The renderer's fixed objects: samplers, the descriptor set layouts of shaders/gim_layout.h,
// one pipeline layout for every pipeline, the render pass and the compute and graphics
// pipelines. Built once per renderer.
#include <cstdint>

#include <glm/glm.hpp>
#include <vulkan/vulkan.h>

#include "vk/device.h"
#include "vk/renderer.h"
#include "vk/resources.h"

namespace gim::vk {

inline constexpr VkFormat kColorFormat = VK_FORMAT_R8G8B8A8_UNORM;
inline constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;
inline constexpr VkFormat kBaseColorFormat = VK_FORMAT_R8G8B8A8_UNORM;
inline constexpr VkShaderStageFlags kAllStages =
    VK_SHADER_STAGE_COMPUTE_BIT | VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;

// Mirrors the push constant block of shaders/gim_bindings.glsl.
struct Push {
  glm::vec4 model[3]{};         // rows of the affine model matrix
  glm::vec4 normalMatrix[3]{};  // rows of its inverse transpose
  glm::vec4 baseColorFactor{1.0f};
  uint32_t size = 0;  // geometry image width | height << 16 (0 for a mesh draw)
  uint32_t mode = 0;
  uint32_t idXBits = 0;
  uint32_t flags = 0;
};
static_assert(sizeof(Push) == 128 && offsetof(Push, normalMatrix) == 48 && offsetof(Push, baseColorFactor) == 96 &&
                  offsetof(Push, size) == 112 && offsetof(Push, flags) == 124,
              "Push must match shaders/gim_bindings.glsl (std430, at most 128 bytes)");

// Mirrors the Frame uniform block of shaders/gim_bindings.glsl.
struct FrameUniform {
  glm::mat4 viewProj;
  glm::vec4 eye;
  glm::vec4 light;
};
static_assert(sizeof(FrameUniform) == 96, "FrameUniform must match shaders/gim_bindings.glsl");

struct Pipelines {
  OwnedSampler nearest;  // geometry images: texelFetch only
  OwnedSampler linear;   // base colour: linear, clamp to edge
  // Mesh textures: [wrap U][wrap V][nearest], TextureWrap order.
  OwnedSampler mesh[3][3][2];
  VkSampler meshSampler(const TextureSampling& s) const {
    return mesh[size_t(s.wrapU)][size_t(s.wrapV)][s.nearest ? 1 : 0];
  }
  OwnedSetLayout frameLayout, chartLayout, colorLayout, lodLayout;
  OwnedPipelineLayout layout;
  OwnedRenderPass renderPass;
  OwnedPipeline streamCount, streamRows, streamTotal, streamEmit;
  OwnedPipeline lodSelect, lodBorder, lodCount, lodRows, lodTotal, lodEmit;  // shaders/lod.glsl
  OwnedPipeline imageFill, imageWire, meshFill, meshWire;  // wire: null without fillModeNonSolid
};

void createPipelines(Pipelines& pipelines, const Device& device);

}  // namespace gim::vk
