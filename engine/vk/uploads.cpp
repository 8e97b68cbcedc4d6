#include "vk/uploads.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "core/error.h"
#include "gim_conventions.h"
#include "gim_layout.h"
#include "lod/lod.h"
#include "vk/check.h"

namespace gim::vk {

namespace {

constexpr uint32_t kMaxImageSize = 8193;
constexpr int kMaxColorImageSize = 16384;

void checkImage(const GeometryImage& image) {
  if (const std::string problem = sizeProblem(image); !problem.empty())
    throw Error(ErrorKind::InvalidArgument, "geometry image: " + problem);
  if (uint32_t(image.n) > kMaxImageSize)
    throw Error(ErrorKind::Resource, "geometry image " + std::to_string(image.n) + "x" + std::to_string(image.n) + " is too large to render");
  for (size_t p = 0; p < image.pixels(); ++p) {
    const glm::vec3& v = image.position[p];
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
      throw Error(ErrorKind::InvalidArgument, "geometry image: position of pixel (" + std::to_string(p % size_t(image.n)) +
                                                  ", " + std::to_string(p / size_t(image.n)) + ") is not finite");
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
      {chart.firstOctant.buffer, 0, VK_WHOLE_SIZE}};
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

// Staging for a chart: positions (RGBA32F), normals layer by layer (RGBA32F), flags
// (R32_UINT) of the atlas (width x height; texels no level covers are zero), then the base
// colour image (RGBA8) when there is one. `levels`: level 0 first.
struct ChartStaging {
  Buffer buffer;
  VkDeviceSize normalOffset = 0, flagOffset = 0, colorOffset = 0;
};

ChartStaging stageChart(const Device& device, const std::vector<const GeometryImage*>& levels, uint32_t width,
                        uint32_t height, const Rgba8Image* baseColor) {
  const size_t pixels = size_t(width) * height;
  ChartStaging s;
  s.normalOffset = pixels * 16;
  s.flagOffset = s.normalOffset + pixels * 16 * conv::kOctants;
  s.colorOffset = s.flagOffset + pixels * 4;
  const size_t bytes = s.colorOffset + (baseColor ? baseColor->rgba.size() : 0);
  s.buffer = createBuffer(device, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
  char* base = static_cast<char*>(s.buffer.data);
  if (levels.size() > 1) std::memset(base, 0, s.colorOffset);
  auto* positions = reinterpret_cast<float*>(base);
  auto* normals = reinterpret_cast<float*>(base + s.normalOffset);
  auto* flags = reinterpret_cast<uint32_t*>(base + s.flagOffset);
  const uint32_t n0 = uint32_t(levels[0]->n);
  for (uint32_t l = 0; l < levels.size(); ++l) {
    const GeometryImage& image = *levels[l];
    const size_t n = size_t(image.n), ox = conv::lodAtlasX(n0, l), oy = conv::lodAtlasY(n0, l);
    for (size_t y = 0; y < n; ++y)
      for (size_t x = 0; x < n; ++x) {
        const size_t p = y * n + x, a = (oy + y) * width + ox + x;
        const glm::vec3& v = image.position[p];
        float* out = positions + a * 4;
        out[0] = v.x, out[1] = v.y, out[2] = v.z, out[3] = 1.0f;
        for (uint32_t o = 0; o < conv::kOctants; ++o) {
          const glm::vec3& m = image.octantNormal(p, o);
          float* nout = normals + (o * pixels + a) * 4;
          nout[0] = m.x, nout[1] = m.y, nout[2] = m.z, nout[3] = 0.0f;
        }
        flags[a] = image.flags[p];
      }
  }
  if (baseColor) std::memcpy(base + s.colorOffset, baseColor->rgba.data(), baseColor->rgba.size());
  return s;
}

// The triangle stream: count, scan rows, scan over rows (+ indirect command), emit.
void recordStream(const UploadContext& c, VkCommandBuffer cmd, const GpuChart& chart, VkQueryPool queries) {
  const Pipelines& p = c.pipelines;
  const uint32_t n = chart.n;
  Push push{};
  push.n = n;
  push.idXBits = chart.xBits;
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout, GIM_SET_CHART, 1, &chart.chartSet, 0, nullptr);
  vkCmdPushConstants(cmd, p.layout, kAllStages, 0, sizeof(Push), &push);
  const uint32_t quadGroups = (n - 1 + GIM_GROUP_2D - 1) / GIM_GROUP_2D, pixelGroups = (n + GIM_GROUP_2D - 1) / GIM_GROUP_2D;
  const VkPipelineStageFlags compute = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
  const VkAccessFlags rw = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  if (queries) {
    vkCmdResetQueryPool(cmd, queries, 0, 2);
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries, 0);
  }
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.streamCount);
  vkCmdDispatch(cmd, pixelGroups, pixelGroups, 1);
  memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT, rw, compute, compute);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.streamRows);
  vkCmdDispatch(cmd, (n - 1 + GIM_GROUP_ROWS - 1) / GIM_GROUP_ROWS, 1, 1);
  memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT, rw, compute, compute);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.streamTotal);
  vkCmdDispatch(cmd, 1, 1, 1);
  memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT, rw, compute, compute);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.streamEmit);
  vkCmdDispatch(cmd, quadGroups, quadGroups, 1);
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

uint32_t fromDeviceId(uint32_t id, uint32_t n, uint32_t xBits) {
  const uint32_t x = conv::deviceIdX(id, xBits), y = conv::deviceIdY(id, xBits);
  return ((y * n + x) << conv::kOctantBits) | conv::deviceIdOctant(id, xBits);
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
  const uint32_t n = uint32_t(image.n);
  GpuChart chart;
  chart.n = n;
  chart.levels = uint32_t(levels.size());
  chart.tiles = lod ? uint32_t(lod->tiles) : 0u;
  chart.atlasWidth = lod ? n + conv::lodLevelSize(n, 1) : n;
  chart.atlasHeight = std::max(n, conv::lodAtlasY(n, chart.levels));
  chart.xBits = idXBits(chart.atlasWidth);
  checkIndexRange(chart.atlasWidth, chart.atlasHeight, device);
  chart.maxTriangles = size_t(n - 1) * (n - 1) * 2;
  chart.textured = baseColor != nullptr;
  const uint32_t w = chart.atlasWidth, h = chart.atlasHeight;
  const VkImageUsageFlags usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  chart.position = createTexture(device, w, h, 1, VK_FORMAT_R32G32B32A32_SFLOAT, usage, VK_IMAGE_ASPECT_COLOR_BIT);
  chart.normal = createTexture(device, w, h, conv::kOctants, VK_FORMAT_R32G32B32A32_SFLOAT, usage, VK_IMAGE_ASPECT_COLOR_BIT);
  chart.flags = createTexture(device, w, h, 1, VK_FORMAT_R32_UINT, usage, VK_IMAGE_ASPECT_COLOR_BIT);
  if (baseColor)
    chart.baseColor = createTexture(device, uint32_t(baseColor->width), uint32_t(baseColor->height), 1, kBaseColorFormat,
                                    usage, VK_IMAGE_ASPECT_COLOR_BIT);
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  chart.quadInfo = createBuffer(device, size_t(n - 1) * (n - 1) * 4, storage, false);
  chart.rowInfo = createBuffer(device, size_t(n - 1) * 4, storage, false);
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

  chart.pool = createPool(device, GIM_CHART_IMAGES + 1, GIM_CHART_BINDINGS - GIM_CHART_IMAGES, 2);
  chart.chartSet = allocateSet(device, chart.pool, c.pipelines.chartLayout);
  chart.colorSet = allocateSet(device, chart.pool, c.pipelines.colorLayout);
  writeChartSet(c, chart);
  writeColorSet(c, chart.colorSet, baseColor ? chart.baseColor : c.white, c.pipelines.linear);

  const ChartStaging staging = stageChart(device, levels, w, h, baseColor);
  beginCommands(c.commands, device.device);
  VkCommandBuffer cmd = c.commands.cmd;
  const VkPipelineStageFlags readers = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_VERTEX_SHADER_BIT;
  recordUpload(cmd, chart.position, staging.buffer.buffer, 0, readers);
  recordUpload(cmd, chart.normal, staging.buffer.buffer, staging.normalOffset, readers);
  recordUpload(cmd, chart.flags, staging.buffer.buffer, staging.flagOffset, readers);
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
