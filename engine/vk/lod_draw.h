#pragma once
// Per-draw LOD resources and passes (shaders/lod.glsl explains the passes and the buffers): a
// chart with a LodChain drawn with RenderOptions::lod gets its tile levels chosen and its
// crack-free triangle stream written on the GPU every frame, into buffers of its own draw slot
// (each instance of a chart its own, since each has its own model matrix). Slots are kept by
// the renderer and reused frame after frame while they serve the same chart.
#include <cstdint>
#include <span>
#include <vector>

#include <glm/glm.hpp>
#include <vulkan/vulkan.h>

#include "lod/lod.h"
#include "vk/pipelines.h"
#include "vk/resources.h"
#include "vk/uploads.h"

namespace gim::vk {

// Mirrors shaders/lod.glsl's LodParams.
struct LodParams {
  glm::vec4 eye{0.0f};
  float pixels = 0.0f, zNear = 0.0f, pixelError = 0.0f, scale = 0.0f;
  uint32_t levels = 0, tiles = 0, given = 0, pad = 0;
};
static_assert(sizeof(LodParams) == 48, "LodParams must match shaders/lod.glsl");

struct GpuLodDraw {
  uint32_t chart = 0;  // id of the chart the slot serves (0: none)
  uint32_t workgroupsPerTile = 1;  // of the per-quad passes (lod_count.comp, lod_emit.comp)
  Buffer params, tileLevel, borderLevel, quadInfo, rowInfo, stream, indirect;  // params, tileLevel, indirect host-visible
  OwnedDescriptorPool pool;  // owns set
  VkDescriptorSet set = VK_NULL_HANDLE;
};

// `workgroupsPerTile`: RendererOptions::lodWorkgroupsPerTile (0: automatic).
GpuLodDraw createLodDraw(const UploadContext& context, const GpuChart& chart, uint32_t chartId, uint32_t workgroupsPerTile);

// This frame's inputs: the view of selectLodLevels, or the caller's levels (`given`, tiles^2,
// each < levels; checked by the caller) when not empty.
void writeLodParams(const GpuLodDraw& draw, const GpuChart& chart, const LodView& view, std::span<const uint8_t> given);

// The passes, outside a render pass; the stream and the indirect command are ready for the
// draw, a copy and the host afterwards. `push`: the draw's push constants (model, n, idXBits).
void recordLodPasses(const UploadContext& context, VkCommandBuffer cmd, const GpuChart& chart, const GpuLodDraw& draw,
                     const Push& push);

// After the frame's fence: the levels the passes used, the indexCount they wrote.
std::vector<uint8_t> readTileLevels(const GpuLodDraw& draw, const GpuChart& chart);
uint32_t readLodIndexCount(const GpuLodDraw& draw, const GpuChart& chart);
// The stream read back (its own submit), decoded to (level, x, y, octant).
std::vector<LodCorner> readLodStream(const UploadContext& context, const GpuLodDraw& draw, const GpuChart& chart);
// A device id of the LOD stream as (level, x, y, octant) of the chart's chain.
LodCorner decodeLodId(uint32_t id, const GpuChart& chart);

}  // namespace gim::vk
