#pragma once
// What the renderer keeps on the device per uploaded chart and per uploaded mesh, and the
// uploads that make them. A chart's triangle stream and indexed indirect command are built by
// the compute passes once, in the upload's submit; drawing reads them as they are.
#include <cstdint>
#include <vector>

#include <vulkan/vulkan.h>

#include "gimage/gimage.h"
#include "gimage/scene.h"
#include "vk/renderer.h"
#include "vk/device.h"
#include "vk/pipelines.h"
#include "vk/resources.h"

namespace gim::vk {

struct UploadContext {
  const Device& device;
  const Commands& commands;
  const Pipelines& pipelines;
  const Texture& white;  // 1x1 white base colour, for charts and meshes without one
  bool compact = true;   // RendererOptions::compact
};

// A chart. Without a LOD chain its images are the geometry image; with one they are the atlas of
// its levels (gim_conventions.h lodAtlasX/Y), level 0 at (0, 0), so the level-0 stream passes
// and the full draw read the atlas as they read a plain image.
struct GpuChart {
  uint32_t width = 0, height = 0;          // of level 0 (square with a chain: n0 x n0)
  uint32_t levels = 1, tiles = 0;          // of the chain (1, 0 without one)
  uint32_t atlasWidth = 0, atlasHeight = 0;
  uint32_t xBits = 0;                      // idXBits(atlasWidth)
  uint32_t triangles = 0;                  // of the level-0 stream
  size_t maxTriangles = 0;
  bool textured = false;  // has its own base colour image
  Texture position, normal, flags, baseColor;
  Buffer quadInfo, rowInfo, stream, indirect, firstOctant;
  Buffer table;  // gim_bindings.glsl ChartTable
  Buffer lodBounds, cornerGroup, edgeGroup;  // with a chain: shaders/lod.glsl's chart buffers
  ChartDeviceBytes bytes;
  OwnedDescriptorPool pool;  // owns chartSet and colorSet
  VkDescriptorSet chartSet = VK_NULL_HANDLE, colorSet = VK_NULL_HANDLE;
};

struct GpuMesh {
  uint32_t indexCount = 0;
  bool textured = false;
  Buffer positions, normals, texcoords, indices;
  Texture baseColor;
  OwnedDescriptorPool pool;  // owns colorSet
  VkDescriptorSet colorSet = VK_NULL_HANDLE;
};

// Bits of x in the device-side vertex ids (renderer.cpp explains the layout).
uint32_t idXBits(uint32_t n);
// Device-side id of level 0 (`width` samples a row) -> gim_conventions.h id
// ((pixel << kOctantBits) | octant).
uint32_t fromDeviceId(uint32_t id, uint32_t width, uint32_t xBits);
// The push constants' size word of a chart (gim_bindings.glsl imageWidth / imageHeight).
inline uint32_t pushSize(const GpuChart& chart) { return chart.width | (chart.height << 16); }

// Throws gim::Error(InvalidArgument) for a malformed image or base colour image (sizes, a
// non-finite position) and gim::Error(Resource) where the device's index range is too small.
// With `lod` (non-empty), every level goes to the device as an atlas, with the chain's tile
// bounds and lodTopology(); a chain that does not fit (lodProblem) is refused with
// InvalidArgument. With `queries`, timestamps 0 and 1 of it bracket the compute passes.
GpuChart uploadChart(const UploadContext& context, const GeometryImage& image, const Rgba8Image* baseColor,
                     const LodChain* lod = nullptr, VkQueryPool queries = VK_NULL_HANDLE);
// A host-visible buffer holding `bytes` of `data`.
Buffer hostBuffer(const Device& device, const void* data, size_t bytes, VkBufferUsageFlags usage);
OwnedDescriptorPool createPool(const Device& device, uint32_t samplers, uint32_t storageBuffers, uint32_t sets);
VkDescriptorSet allocateSet(const Device& device, VkDescriptorPool pool, VkDescriptorSetLayout layout);
// `texture` needs mesh.texcoords (one per position).
GpuMesh uploadMesh(const UploadContext& context, const RenderMesh& mesh, const Rgba8Image* texture,
                   const TextureSampling& sampling);
// An RGBA8 image as a sampled kBaseColorFormat texture, rows in order (row 0 at t = 0).
Texture uploadColorImage(const UploadContext& context, const Rgba8Image& image, const char* what);

// The stream's ids read back (device-side ids, as in the index buffer).
std::vector<uint32_t> readStream(const UploadContext& context, const GpuChart& chart);
// The indexCount of the chart's indirect command.
uint32_t readIndexCount(const UploadContext& context, const GpuChart& chart);

}  // namespace gim::vk
