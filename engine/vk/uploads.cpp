#include "vk/uploads.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <unordered_set>

#include "core/error.h"
#include "gim_conventions.h"
#include "gim_layout.h"
#include "gim_packing.h"
#include "lod/lod.h"
#include "vk/check.h"

namespace gim::vk {

namespace {

constexpr uint32_t kMaxImageSize = 8193;
constexpr int kMaxColorImageSize = 16384;

void checkImage(const GeometryImage& image) {
  if (const std::string problem = sizeProblem(image); !problem.empty())
    throw Error(ErrorKind::InvalidArgument, "geometry image: " + problem);
  if (uint32_t(image.width) > kMaxImageSize || uint32_t(image.height) > kMaxImageSize)
    throw Error(ErrorKind::Resource, "geometry image " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                                         " is too large to render");
  for (size_t p = 0; p < image.pixels(); ++p) {
    const glm::vec3& v = image.position[p];
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
      throw Error(ErrorKind::InvalidArgument, "geometry image: position of pixel (" + std::to_string(p % size_t(image.width)) +
                                                  ", " + std::to_string(p / size_t(image.width)) + ") is not finite");
  }
}

// Vertex ids are index values of the indexed draw: the largest must fit.
void checkIndexRange(uint32_t width, uint32_t height, const Device& device) {
  const uint64_t maxId = (uint64_t(height) << (idXBits(width) + conv::kOctantBits)) - 1;
  if (maxId > device.maxIndexValue)
    throw Error(ErrorKind::Resource, "geometry image " + std::to_string(width) + "x" + std::to_string(height) +
                                         " needs vertex index " + std::to_string(maxId) + ", above this device's limit " +
                                         std::to_string(device.maxIndexValue));
}

void checkColorImage(const Rgba8Image& image, const char* what) {
  if (image.width < 1 || image.height < 1 || image.width > kMaxColorImageSize || image.height > kMaxColorImageSize ||
      image.rgba.size() != size_t(image.width) * size_t(image.height) * 4)
    throw Error(ErrorKind::InvalidArgument, std::string(what) + ": " + std::to_string(image.width) + "x" +
                                                std::to_string(image.height) + " with " + std::to_string(image.rgba.size()) +
                                                " bytes is not an RGBA8 image of 1..16384 pixels a side");
}

void checkMesh(const RenderMesh& mesh, const Rgba8Image* texture) {
  if (mesh.positions.empty() || mesh.indices.empty() || mesh.normals.size() != mesh.positions.size() ||
      mesh.indices.size() % 3 != 0 || (!mesh.texcoords.empty() && mesh.texcoords.size() != mesh.positions.size()))
    throw Error(ErrorKind::InvalidArgument, "render mesh is empty or inconsistent (" + std::to_string(mesh.positions.size()) +
                                                " positions, " + std::to_string(mesh.normals.size()) + " normals, " +
                                                std::to_string(mesh.texcoords.size()) + " texcoords, " +
                                                std::to_string(mesh.indices.size()) + " indices)");
  if (texture && mesh.texcoords.empty())
    throw Error(ErrorKind::InvalidArgument, "render mesh has a texture but no texcoords");
  for (uint32_t index : mesh.indices)
    if (index >= mesh.positions.size())
      throw Error(ErrorKind::IndexOutOfRange, "render mesh index " + std::to_string(index) + " out of range (" +
                                                  std::to_string(mesh.positions.size()) + " vertices)");
}

void writeColorSet(const UploadContext& c, VkDescriptorSet set, const Texture& texture, VkSampler sampler) {
  const VkDescriptorImageInfo image{sampler, texture.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
  VkWriteDescriptorSet write{};
  write.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
  write.dstSet = set;
  write.dstBinding = GIM_BINDING_BASE_COLOR;
  write.descriptorCount = 1;
  write.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
  write.pImageInfo = &image;
  vkUpdateDescriptorSets(c.device.device, 1, &write, 0, nullptr);
}

void writeChartSet(const UploadContext& c, const GpuChart& chart) {
  const VkSampler sampler = c.pipelines.nearest;
  const VkDescriptorImageInfo images[GIM_CHART_IMAGES] = {
      {sampler, chart.position.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
      {sampler, chart.normal.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
      {sampler, chart.flags.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL}};
  const VkDescriptorBufferInfo buffers[GIM_CHART_BINDINGS - GIM_CHART_IMAGES] = {
      {chart.quadInfo.buffer, 0, VK_WHOLE_SIZE},
      {chart.rowInfo.buffer, 0, VK_WHOLE_SIZE},
      {chart.stream.buffer, 0, VK_WHOLE_SIZE},
      {chart.indirect.buffer, 0, VK_WHOLE_SIZE},
      {chart.firstOctant.buffer, 0, VK_WHOLE_SIZE},
      {chart.table.buffer, 0, VK_WHOLE_SIZE}};
  VkWriteDescriptorSet writes[GIM_CHART_BINDINGS]{};
  for (uint32_t i = 0; i < GIM_CHART_BINDINGS; ++i) {
    writes[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    writes[i].dstSet = chart.chartSet;
    writes[i].dstBinding = i;
    writes[i].descriptorCount = 1;
    if (i < GIM_CHART_IMAGES) {
      writes[i].descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
      writes[i].pImageInfo = &images[i];
    } else {
      writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      writes[i].pBufferInfo = &buffers[i - GIM_CHART_IMAGES];
    }
  }
  vkUpdateDescriptorSets(c.device.device, GIM_CHART_BINDINGS, writes, 0, nullptr);
}

// The sample layout of a chart on the device (gim_bindings.glsl): float32 (today's 148 bytes a
// sample) or compact, with positions quantized where that is exact enough and keeps the stream.
using PositionBits = std::array<uint32_t, 3>;
struct ChartLayout {
  bool compact = false, quantized = false;
  glm::vec3 lo{0.0f}, hi{0.0f};  // the box of all levels' positions
  // Positions whose nearest words another position took: the neighbouring words they take instead.
  std::map<PositionBits, uint64_t> moved;
};

uint32_t quantize16(float v, float lo, float hi) {
  if (!(hi > lo)) return 0u;
  const double t = (double(v) - lo) / (double(hi) - lo) * pack::kQuantMax;
  return uint32_t(std::clamp(std::floor(t + 0.5), 0.0, double(pack::kQuantMax)));
}

// The two position words of gim_packing.h dequantizeWords, (qx | qy << 16) | qz << 32.
uint64_t packWords(uint32_t qx, uint32_t qy, uint32_t qz) { return uint64_t(qx | (qy << 16)) | (uint64_t(qz) << 32); }
uint64_t nearestWords(const glm::vec3& v, const ChartLayout& layout) {
  return packWords(quantize16(v.x, layout.lo.x, layout.hi.x), quantize16(v.y, layout.lo.y, layout.hi.y),
                   quantize16(v.z, layout.lo.z, layout.hi.z));
}
double wordsError(uint64_t w, const glm::vec3& v, const ChartLayout& layout) {
  const glm::vec3 d = pack::dequantizeWords(uint32_t(w), uint32_t(w >> 32), layout.lo, layout.hi);
  return glm::length(glm::dvec3(d) - glm::dvec3(v));
}
uint64_t positionWords(const glm::vec3& v, const ChartLayout& layout) {
  if (!layout.moved.empty())
    if (const auto it = layout.moved.find(std::bit_cast<PositionBits>(v)); it != layout.moved.end()) return it->second;
  return nearestWords(v, layout);
}

// Positions go in 16 bits per axis when every decoded position lies within 1e-5 of the box's
// diagonal of its float32 value and positions with different float32 bits get different words:
// the stream passes compare the stored words (positionKey) where remesh() and lodStream()
// compare the float32 bits, so both then drop the same triangles. Where two distinct positions
// round to the same words (closer than a quantization step: snapped samples a hair apart), the
// later takes the nearest free neighbouring words still within 1e-5 of the diagonal; where
// there is none, positions stay float32.
ChartLayout chooseLayout(const std::vector<const GeometryImage*>& levels, bool compact) {
  ChartLayout layout;
  layout.compact = compact;
  if (!compact) return layout;
  layout.lo = layout.hi = levels[0]->position[0];
  for (const GeometryImage* image : levels)
    for (const glm::vec3& p : image->position) layout.lo = glm::min(layout.lo, p), layout.hi = glm::max(layout.hi, p);
  const double tolerance = 1e-5 * glm::length(glm::dvec3(layout.hi) - glm::dvec3(layout.lo));
  std::vector<std::pair<uint64_t, PositionBits>> keys;
  for (const GeometryImage* image : levels)
    for (const glm::vec3& p : image->position) {
      const uint64_t w = nearestWords(p, layout);
      if (!(wordsError(w, p, layout) < tolerance) && tolerance > 0.0) return layout;
      keys.push_back({w, std::bit_cast<PositionBits>(p)});
    }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::unordered_set<uint64_t> used;
  for (const auto& k : keys) used.insert(k.first);
  for (size_t i = 1; i < keys.size(); ++i) {
    if (keys[i].first != keys[i - 1].first) continue;
    const glm::vec3 p = std::bit_cast<glm::vec3>(keys[i].second);
    const uint64_t w = keys[i].first;
    const int q[3] = {int(w & 0xffffu), int((w >> 16) & 0xffffu), int((w >> 32) & 0xffffu)};
    uint64_t best = 0;
    double bestError = tolerance;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = q[0] + dx, y = q[1] + dy, z = q[2] + dz;
          if (x < 0 || y < 0 || z < 0 || x > int(pack::kQuantMax) || y > int(pack::kQuantMax) || z > int(pack::kQuantMax))
            continue;
          const uint64_t c = packWords(uint32_t(x), uint32_t(y), uint32_t(z));
          const double e = wordsError(c, p, layout);
          if (e < bestError && !used.count(c)) best = c, bestError = e;
        }
    if (bestError >= tolerance) return layout;
    used.insert(best);
    layout.moved[keys[i].second] = best;
  }
  layout.quantized = true;
  return layout;
}

// Staging for a chart (atlas width x height; texels no level covers are zero): positions
// (RGBA32_UINT float bits, or RG32_UINT words when quantized), the octant normals layer by layer
// (RGBA32F; compact: one zero texel per layer), the samples (R32_UINT flags, or RG32_UINT sample
// word and normal base), then the base colour image (RGBA8) when there is one; and the chart
// table (gim_bindings.glsl ChartTable). `levels`: level 0 first. Compact: a sample's distinct
// normals are its octant normals with distinct float32 bits, in order of first use, so octants
// share an index exactly where their float32 normals are bit-identical (stream_count.comp's
// first octants, and so the vertex ids, are those of the float32 layout).
struct ChartStaging {
  Buffer buffer;
  VkDeviceSize normalOffset = 0, sampleOffset = 0, colorOffset = 0;
  std::vector<uint32_t> table;
};

constexpr size_t kTableHeaderWords = 12;  // boxLo, boxHi, info (uvec4)

ChartStaging stageChart(const Device& device, const std::vector<const GeometryImage*>& levels, uint32_t width,
                        uint32_t height, const Rgba8Image* baseColor, const ChartLayout& layout) {
  const size_t pixels = size_t(width) * height;
  const size_t positionBytes = layout.quantized ? 8 : 16;
  ChartStaging s;
  s.normalOffset = (pixels * positionBytes + 15) / 16 * 16;  // copies start at a multiple of the texel size
  s.sampleOffset = s.normalOffset + (layout.compact ? 16 : pixels * 16) * conv::kOctants;
  s.colorOffset = s.sampleOffset + pixels * (layout.compact ? 8 : 4);
  const size_t bytes = s.colorOffset + (baseColor ? baseColor->rgba.size() : 0);
  s.buffer = createBuffer(device, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
  char* base = static_cast<char*>(s.buffer.data);
  if (levels.size() > 1 || layout.compact) std::memset(base, 0, s.colorOffset);
  auto* positions = reinterpret_cast<uint32_t*>(base);
  auto* normals = reinterpret_cast<float*>(base + s.normalOffset);
  auto* samples = reinterpret_cast<uint32_t*>(base + s.sampleOffset);
  s.table.assign(kTableHeaderWords, 0u);
  std::memcpy(&s.table[0], &layout.lo, sizeof(glm::vec3));
  std::memcpy(&s.table[4], &layout.hi, sizeof(glm::vec3));
  s.table[8] = (layout.quantized ? GIM_TABLE_QUANTIZED : 0u) | (layout.compact ? GIM_TABLE_COMPACT : 0u);
  const uint32_t n0 = uint32_t(levels[0]->width);  // a chain's levels are square
  for (uint32_t l = 0; l < levels.size(); ++l) {
    const GeometryImage& image = *levels[l];
    const size_t iw = size_t(image.width), ih = size_t(image.height);
    const size_t ox = conv::lodAtlasX(n0, l), oy = conv::lodAtlasY(n0, l);
    for (size_t y = 0; y < ih; ++y)
      for (size_t x = 0; x < iw; ++x) {
        const size_t p = y * iw + x, a = (oy + y) * width + ox + x;
        const glm::vec3& v = image.position[p];
        if (layout.quantized) {
          const uint64_t w = positionWords(v, layout);
          positions[a * 2] = uint32_t(w), positions[a * 2 + 1] = uint32_t(w >> 32);
        } else {
          std::memcpy(positions + a * 4, &v, sizeof v);
          positions[a * 4 + 3] = std::bit_cast<uint32_t>(1.0f);
        }
        if (!layout.compact) {
          for (uint32_t o = 0; o < conv::kOctants; ++o) {
            const glm::vec3& m = image.octantNormal(p, o);
            float* nout = normals + (o * pixels + a) * 4;
            nout[0] = m.x, nout[1] = m.y, nout[2] = m.z, nout[3] = 0.0f;
          }
          samples[a] = image.flags[p];
          continue;
        }
        const uint32_t first = uint32_t(s.table.size() - kTableHeaderWords);
        std::array<uint32_t, 3> distinct[conv::kOctants];
        uint32_t count = 0, indices = 0;
        for (uint32_t o = 0; o < conv::kOctants; ++o) {
          const glm::vec3& m = image.octantNormal(p, o);
          const auto bits = std::bit_cast<std::array<uint32_t, 3>>(m);
          uint32_t j = 0;
          while (j < count && distinct[j] != bits) ++j;
          if (j == count) {
            distinct[count++] = bits;
            const float len = std::abs(m.x) + std::abs(m.y) + std::abs(m.z);
            s.table.push_back(std::isfinite(len) && len > 0.0f ? pack::octEncodeNearest(m) : pack::octPack(0, 0));
          }
          indices |= j << (pack::kIndexBits * o);
        }
        samples[a * 2] = pack::packSampleWord(indices, image.flags[p] & 0x7fu);
        samples[a * 2 + 1] = first;
      }
  }
  if (baseColor) std::memcpy(base + s.colorOffset, baseColor->rgba.data(), baseColor->rgba.size());
  return s;
}

// The triangle stream: count, scan rows, scan over rows (+ indirect command), emit.
void recordStream(const UploadContext& c, VkCommandBuffer cmd, const GpuChart& chart, VkQueryPool queries) {
  const Pipelines& p = c.pipelines;
  const uint32_t w = chart.width, h = chart.height;
  Push push{};
  push.size = pushSize(chart);
  push.idXBits = chart.xBits;
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout, GIM_SET_CHART, 1, &chart.chartSet, 0, nullptr);
  vkCmdPushConstants(cmd, p.layout, kAllStages, 0, sizeof(Push), &push);
  const auto groups = [](uint32_t count, uint32_t size) { return (count + size - 1) / size; };
  const VkPipelineStageFlags compute = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
  const VkAccessFlags rw = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  if (queries) {
    vkCmdResetQueryPool(cmd, queries, 0, 2);
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries, 0);
  }
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.streamCount);
  vkCmdDispatch(cmd, groups(w, GIM_GROUP_2D), groups(h, GIM_GROUP_2D), 1);
  memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT, rw, compute, compute);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.streamRows);
  vkCmdDispatch(cmd, groups(h - 1, GIM_GROUP_ROWS), 1, 1);
  memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT, rw, compute, compute);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.streamTotal);
  vkCmdDispatch(cmd, 1, 1, 1);
  memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT, rw, compute, compute);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.streamEmit);
  vkCmdDispatch(cmd, groups(w - 1, GIM_GROUP_2D), groups(h - 1, GIM_GROUP_2D), 1);
  if (queries) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries, 1);
  memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT,
                VK_ACCESS_INDEX_READ_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT, compute,
                VK_PIPELINE_STAGE_VERTEX_INPUT_BIT | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT);
}

}  // namespace

OwnedDescriptorPool createPool(const Device& device, uint32_t samplers, uint32_t storageBuffers, uint32_t sets) {
  VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, samplers},
                                   {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, storageBuffers}};
  VkDescriptorPoolCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  info.maxSets = sets;
  info.poolSizeCount = samplers ? (storageBuffers ? 2 : 1) : 1;
  info.pPoolSizes = samplers ? sizes : sizes + 1;
  OwnedDescriptorPool pool;
  VK_CREATE(pool, device.device, vkCreateDescriptorPool, device.device, &info, nullptr);
  return pool;
}

VkDescriptorSet allocateSet(const Device& device, VkDescriptorPool pool, VkDescriptorSetLayout layout) {
  VkDescriptorSetAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  alloc.descriptorPool = pool;
  alloc.descriptorSetCount = 1;
  alloc.pSetLayouts = &layout;
  VkDescriptorSet set = VK_NULL_HANDLE;
  VK_CHECK(vkAllocateDescriptorSets(device.device, &alloc, &set));
  return set;
}

Buffer hostBuffer(const Device& device, const void* data, size_t bytes, VkBufferUsageFlags usage) {
  Buffer buffer = createBuffer(device, bytes, usage, true);
  std::memcpy(buffer.data, data, bytes);
  return buffer;
}

// The vertex ids of the index buffer (shaders/gim_bindings.glsl deviceId, mirrored here):
//   id = y << (xBits + kOctantBits) | octant << xBits | (x ^ ((y & 1) << 7) ^ (octant << 4)),
// with 2^xBits >= max(n, 256), not the (pixel << kOctantBits) | octant of gim_conventions.h
// (triangleStream() converts back). Why: lavapipe's vertex reuse (Mesa's draw module) is a
// cache slotted by id mod 256. With octant bits at the bottom only 32 slots would be left for
// pixels, too few to keep a row of vertices until the next quad row; with a plain row stride
// near 0 mod 256 (n = 257, 1025: 2^k + 1) two corners of one quad, (x, y + 1) and (x + 1, y)
// or (x, y), would share a slot. The low 8 bits are x swizzled by row parity (rows y and y + 1
// take opposite halves of the cache) and by octant (a pixel's octants take distinct slots).
// Decoding is shifts and masks, no division in the vertex shader.
uint32_t idXBits(uint32_t n) {
  uint32_t bits = 8;
  while ((1u << bits) < n) ++bits;
  return bits;
}

uint32_t fromDeviceId(uint32_t id, uint32_t width, uint32_t xBits) {
  const uint32_t x = conv::deviceIdX(id, xBits), y = conv::deviceIdY(id, xBits);
  return ((y * width + x) << conv::kOctantBits) | conv::deviceIdOctant(id, xBits);
}

Texture uploadColorImage(const UploadContext& c, const Rgba8Image& image, const char* what) {
  checkColorImage(image, what);
  Texture texture = createTexture(c.device, uint32_t(image.width), uint32_t(image.height), 1, kBaseColorFormat,
                                  VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT, VK_IMAGE_ASPECT_COLOR_BIT);
  const Buffer staging = createBuffer(c.device, image.rgba.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
  std::memcpy(staging.data, image.rgba.data(), image.rgba.size());
  beginCommands(c.commands, c.device.device);
  recordUpload(c.commands.cmd, texture, staging.buffer, 0, VK_PIPELINE_STAGE_VERTEX_SHADER_BIT | VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT);
  submitAndWait(c.commands, c.device);
  return texture;
}

GpuChart uploadChart(const UploadContext& c, const GeometryImage& image, const Rgba8Image* baseColor, const LodChain* lod,
                     VkQueryPool queries) {
  checkImage(image);
  if (lod && lod->empty()) lod = nullptr;
  std::vector<const GeometryImage*> levels{&image};
  LodTopology topology;
  if (lod) {
    if (const std::string problem = lodProblem(image, *lod); !problem.empty())
      throw Error(ErrorKind::InvalidArgument, "LOD chain: " + problem);
    for (const GeometryImage& level : lod->levels) {
      checkImage(level);
      levels.push_back(&level);
    }
    if (levels.size() > 255) throw Error(ErrorKind::InvalidArgument, "LOD chain of more than 255 levels");
    topology = lodTopology(image, *lod);
  }
  if (baseColor) checkColorImage(*baseColor, "chart base colour image");
  const Device& device = c.device;
  GpuChart chart;
  chart.width = uint32_t(image.width);
  chart.height = uint32_t(image.height);
  const uint32_t quads = (chart.width - 1) * (chart.height - 1);
  chart.levels = uint32_t(levels.size());
  chart.tiles = lod ? uint32_t(lod->tiles) : 0u;
  if (lod) {  // square (lodProblem): the atlas of its levels
    const uint32_t n = chart.width;
    chart.atlasWidth = n + conv::lodLevelSize(n, 1);
    chart.atlasHeight = std::max(n, conv::lodAtlasY(n, chart.levels));
  } else {
    chart.atlasWidth = chart.width;
    chart.atlasHeight = chart.height;
  }
  chart.xBits = idXBits(chart.atlasWidth);
  checkIndexRange(chart.atlasWidth, chart.atlasHeight, device);
  chart.maxTriangles = size_t(quads) * 2;
  chart.textured = baseColor != nullptr;
  const uint32_t w = chart.atlasWidth, h = chart.atlasHeight;
  const VkImageUsageFlags usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  const ChartLayout layout = chooseLayout(levels, c.compact);
  const VkFormat positionFormat = layout.quantized ? VK_FORMAT_R32G32_UINT : VK_FORMAT_R32G32B32A32_UINT;
  chart.position = createTexture(device, w, h, 1, positionFormat, usage, VK_IMAGE_ASPECT_COLOR_BIT);
  chart.normal = layout.compact ? createTexture(device, 1, 1, conv::kOctants, VK_FORMAT_R32G32B32A32_SFLOAT, usage,
                                                VK_IMAGE_ASPECT_COLOR_BIT)
                                : createTexture(device, w, h, conv::kOctants, VK_FORMAT_R32G32B32A32_SFLOAT, usage,
                                                VK_IMAGE_ASPECT_COLOR_BIT);
  chart.flags = createTexture(device, w, h, 1, layout.compact ? VK_FORMAT_R32G32_UINT : VK_FORMAT_R32_UINT, usage,
                              VK_IMAGE_ASPECT_COLOR_BIT);
  if (baseColor)
    chart.baseColor = createTexture(device, uint32_t(baseColor->width), uint32_t(baseColor->height), 1, kBaseColorFormat,
                                    usage, VK_IMAGE_ASPECT_COLOR_BIT);
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  chart.quadInfo = createBuffer(device, size_t(quads) * 4, storage, false);
  chart.rowInfo = createBuffer(device, size_t(chart.height - 1) * 4, storage, false);
  chart.stream = createBuffer(device, chart.maxTriangles * 3 * 4,
                              storage | VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false);
  chart.indirect = createBuffer(device, sizeof(VkDrawIndexedIndirectCommand),
                                storage | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false);
  chart.firstOctant = createBuffer(device, image.pixels() * 4, storage, false);
  if (lod) {
    // shaders/lod.glsl LodBound: (centre, radius), (error, normal error, 0, 0).
    std::vector<glm::vec4> bounds;
    for (const LodTile& t : lod->bounds) {
      bounds.emplace_back(t.center, t.radius);
      bounds.emplace_back(t.error, t.normalErrorDeg, 0.0f, 0.0f);
    }
    chart.lodBounds = hostBuffer(device, bounds.data(), bounds.size() * sizeof(glm::vec4), storage);
    chart.cornerGroup = hostBuffer(device, topology.cornerGroup.data(), topology.cornerGroup.size() * 4, storage);
    chart.edgeGroup = hostBuffer(device, topology.edgeGroup.data(), topology.edgeGroup.size() * 4, storage);
  }

  const ChartStaging staging = stageChart(device, levels, w, h, baseColor, layout);
  // Device-local (the vertex shader reads it for every vertex), filled from a staging copy.
  const Buffer tableStaging = hostBuffer(device, staging.table.data(), staging.table.size() * 4, VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
  chart.table = createBuffer(device, staging.table.size() * 4, storage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
  ChartDeviceBytes& bytes = chart.bytes;
  bytes.texels = size_t(w) * h;
  for (const GeometryImage* level : levels) bytes.levelSamples += level->pixels();
  bytes.compact = layout.compact;
  bytes.quantized = layout.quantized;
  bytes.movedPositions = layout.moved.size();
  bytes.positions = bytes.texels * (layout.quantized ? 8 : 16);
  bytes.normals = (layout.compact ? 1 : bytes.texels) * 16 * conv::kOctants;
  bytes.samples = bytes.texels * (layout.compact ? 8 : 4);
  bytes.table = staging.table.size() * 4;

  chart.pool = createPool(device, GIM_CHART_IMAGES + 1, GIM_CHART_BINDINGS - GIM_CHART_IMAGES, 2);
  chart.chartSet = allocateSet(device, chart.pool, c.pipelines.chartLayout);
  chart.colorSet = allocateSet(device, chart.pool, c.pipelines.colorLayout);
  writeChartSet(c, chart);
  writeColorSet(c, chart.colorSet, baseColor ? chart.baseColor : c.white, c.pipelines.linear);

  beginCommands(c.commands, device.device);
  VkCommandBuffer cmd = c.commands.cmd;
  const VkPipelineStageFlags readers = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_VERTEX_SHADER_BIT;
  recordUpload(cmd, chart.position, staging.buffer.buffer, 0, readers);
  recordUpload(cmd, chart.normal, staging.buffer.buffer, staging.normalOffset, readers);
  recordUpload(cmd, chart.flags, staging.buffer.buffer, staging.sampleOffset, readers);
  const VkBufferCopy tableCopy{0, 0, staging.table.size() * 4};
  vkCmdCopyBuffer(cmd, tableStaging.buffer, chart.table.buffer, 1, &tableCopy);
  memoryBarrier(cmd, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_SHADER_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, readers);
  if (baseColor)
    recordUpload(cmd, chart.baseColor, staging.buffer.buffer, staging.colorOffset,
                 VK_PIPELINE_STAGE_VERTEX_SHADER_BIT | VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT);
  recordStream(c, cmd, chart, queries);
  submitAndWait(c.commands, device);
  chart.triangles = readIndexCount(c, chart) / 3;
  return chart;
}

GpuMesh uploadMesh(const UploadContext& c, const RenderMesh& mesh, const Rgba8Image* texture,
                   const TextureSampling& sampling) {
  checkMesh(mesh, texture);
  GpuMesh gpu;
  // Host-visible vertex buffers: the benchmark measures the draw, and on a CPU device (the
  // usual test device) all memory is host memory anyway.
  auto fill = [&](Buffer& buffer, const void* data, size_t bytes, VkBufferUsageFlags usage) {
    buffer = createBuffer(c.device, bytes, usage, true);
    if (data) std::memcpy(buffer.data, data, bytes);
    else std::memset(buffer.data, 0, bytes);
  };
  fill(gpu.positions, mesh.positions.data(), mesh.positions.size() * sizeof(glm::vec3), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
  fill(gpu.normals, mesh.normals.data(), mesh.normals.size() * sizeof(glm::vec3), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
  // Without texcoords the attribute reads zeros (the shader does not sample then).
  fill(gpu.texcoords, mesh.texcoords.empty() ? nullptr : mesh.texcoords.data(), mesh.positions.size() * sizeof(glm::vec2),
       VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
  fill(gpu.indices, mesh.indices.data(), mesh.indices.size() * 4, VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
  gpu.indexCount = uint32_t(mesh.indices.size());
  gpu.textured = texture != nullptr;
  if (texture) gpu.baseColor = uploadColorImage(c, *texture, "mesh texture");
  gpu.pool = createPool(c.device, 1, 0, 1);
  gpu.colorSet = allocateSet(c.device, gpu.pool, c.pipelines.colorLayout);
  writeColorSet(c, gpu.colorSet, texture ? gpu.baseColor : c.white,
                texture ? c.pipelines.meshSampler(sampling) : c.pipelines.linear);
  return gpu;
}

namespace {

// Copies the indirect command and the first `streamBytes` of the stream to the host.
Buffer readBack(const UploadContext& c, const GpuChart& chart, VkDeviceSize streamBytes) {
  const VkDeviceSize commandBytes = sizeof(VkDrawIndexedIndirectCommand);
  Buffer readback = createBuffer(c.device, commandBytes + streamBytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  beginCommands(c.commands, c.device.device);
  const VkBufferCopy regions[2] = {{0, 0, commandBytes}, {0, commandBytes, streamBytes}};
  vkCmdCopyBuffer(c.commands.cmd, chart.indirect.buffer, readback.buffer, 1, &regions[0]);
  if (streamBytes) vkCmdCopyBuffer(c.commands.cmd, chart.stream.buffer, readback.buffer, 1, &regions[1]);
  memoryBarrier(c.commands.cmd, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_HOST_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                VK_PIPELINE_STAGE_HOST_BIT);
  submitAndWait(c.commands, c.device);
  return readback;
}

uint32_t indexCountOf(const Buffer& readback, const GpuChart& chart) {
  VkDrawIndexedIndirectCommand command;
  std::memcpy(&command, readback.data, sizeof(command));
  if (command.indexCount > chart.maxTriangles * 3 || command.indexCount % 3 != 0)
    throw Error(ErrorKind::Vulkan, "triangle stream overflow (" + std::to_string(command.indexCount) + " indices)");
  return command.indexCount;
}

}  // namespace

std::vector<uint32_t> readStream(const UploadContext& c, const GpuChart& chart) {
  const Buffer readback = readBack(c, chart, chart.stream.size);
  std::vector<uint32_t> stream(indexCountOf(readback, chart));
  if (!stream.empty())
    std::memcpy(stream.data(), static_cast<const char*>(readback.data) + sizeof(VkDrawIndexedIndirectCommand), stream.size() * 4);
  return stream;
}

uint32_t readIndexCount(const UploadContext& c, const GpuChart& chart) { return indexCountOf(readBack(c, chart, 0), chart); }

}  // namespace gim::vk
