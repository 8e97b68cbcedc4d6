#include "vk/lod_draw.h"

#include <algorithm>
#include <cstring>
#include <iterator>
#include <string>

#include "core/error.h"
#include "gim_conventions.h"
#include "gim_layout.h"
#include "vk/check.h"

namespace gim::vk {

namespace {

uint32_t groups(uint32_t count, uint32_t size) { return (count + size - 1) / size; }

}  // namespace

GpuLodDraw createLodDraw(const UploadContext& c, const GpuChart& chart, uint32_t chartId, uint32_t workgroupsPerTile) {
  const Device& device = c.device;
  const size_t T = chart.tiles, q0 = (chart.width - 1) / chart.tiles;
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  GpuLodDraw d;
  d.chart = chartId;
  // One workgroup per tile on a CPU device (lavapipe: a workgroup costs more than the quads of a
  // coarse tile), else about 4096 level-0 quads each, for parallelism where tiles are fine.
  const bool cpu = device.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
  d.workgroupsPerTile = workgroupsPerTile ? workgroupsPerTile : cpu ? 1u : std::max<uint32_t>(1u, uint32_t(q0 * q0 / 4096));
  d.params = createBuffer(device, sizeof(LodParams), storage, true);
  d.tileLevel = createBuffer(device, T * T * 4, storage, true);
  d.borderLevel = createBuffer(device, ((T + 1) * (T + 1) + 2 * T * (T + 1)) * 4, storage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
  d.quadInfo = createBuffer(device, T * T * q0 * q0 * 4, storage, false);
  d.rowInfo = createBuffer(device, T * T * q0 * 4, storage, false);
  d.stream = createBuffer(device, chart.maxTriangles * 3 * 4,
                          storage | VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false);
  d.indirect = createBuffer(device, sizeof(VkDrawIndexedIndirectCommand), storage | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT, true);
  d.pool = createPool(device, 0, GIM_LOD_BINDINGS, 1);
  d.set = allocateSet(device, d.pool, c.pipelines.lodLayout);
  const VkBuffer buffers[GIM_LOD_BINDINGS] = {d.params.buffer,    chart.lodBounds.buffer, chart.cornerGroup.buffer,
                                              chart.edgeGroup.buffer, d.tileLevel.buffer,  d.borderLevel.buffer,
                                              d.quadInfo.buffer,  d.rowInfo.buffer,       d.stream.buffer,
                                              d.indirect.buffer};
  VkDescriptorBufferInfo infos[GIM_LOD_BINDINGS];
  VkWriteDescriptorSet writes[GIM_LOD_BINDINGS]{};
  for (uint32_t i = 0; i < GIM_LOD_BINDINGS; ++i) {
    infos[i] = {buffers[i], 0, VK_WHOLE_SIZE};
    writes[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    writes[i].dstSet = d.set;
    writes[i].dstBinding = i;
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[i].pBufferInfo = &infos[i];
  }
  vkUpdateDescriptorSets(device.device, GIM_LOD_BINDINGS, writes, 0, nullptr);
  return d;
}

void writeLodParams(const GpuLodDraw& d, const GpuChart& chart, const LodView& view, std::span<const uint8_t> given) {
  // The host's share of selectLodLevels' arithmetic, done as it does it.
  const glm::mat4& m = view.model;
  LodParams p;
  p.eye = glm::vec4(view.eye, 1.0f);
  p.pixels = view.projScale * view.viewportHeight * 0.5f;
  p.zNear = view.zNear;
  p.pixelError = view.pixelError;
  p.scale = std::max({glm::length(glm::vec3(m[0])), glm::length(glm::vec3(m[1])), glm::length(glm::vec3(m[2]))});
  p.levels = chart.levels;
  p.tiles = chart.tiles;
  p.given = given.empty() ? 0u : 1u;
  std::memcpy(d.params.data, &p, sizeof(p));
  if (!given.empty()) {
    auto* levels = static_cast<uint32_t*>(d.tileLevel.data);
    for (size_t t = 0; t < given.size(); ++t) levels[t] = given[t];
  }
}

void recordLodPasses(const UploadContext& c, VkCommandBuffer cmd, const GpuChart& chart, const GpuLodDraw& d, const Push& push) {
  const Pipelines& p = c.pipelines;
  const uint32_t T = chart.tiles;
  const uint32_t perTile = d.workgroupsPerTile;
  const VkPipelineStageFlags compute = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
  const VkAccessFlags rw = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdFillBuffer(cmd, d.borderLevel.buffer, 0, VK_WHOLE_SIZE, 0u);
  memoryBarrier(cmd, VK_ACCESS_TRANSFER_WRITE_BIT, rw, VK_PIPELINE_STAGE_TRANSFER_BIT, compute);
  const VkDescriptorSet chartSet = chart.chartSet;
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout, GIM_SET_CHART, 1, &chartSet, 0, nullptr);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout, GIM_SET_LOD, 1, &d.set, 0, nullptr);
  vkCmdPushConstants(cmd, p.layout, kAllStages, 0, sizeof(Push), &push);
  const struct {
    VkPipeline pipeline;
    uint32_t x, y;
  } passes[] = {{p.lodSelect, groups(T * T, GIM_GROUP_TILES), 1},
                {p.lodBorder, groups(T * T, GIM_GROUP_TILES), 1},
                {p.lodCount, T * T, perTile},
                {p.lodRows, T * T, 1},
                {p.lodTotal, 1, 1},
                {p.lodEmit, T * T, perTile}};
  for (size_t i = 0; i < std::size(passes); ++i) {
    if (i > 0) memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT, rw, compute, compute);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, passes[i].pipeline);
    vkCmdDispatch(cmd, passes[i].x, passes[i].y, 1);
  }
  memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT,
                VK_ACCESS_INDEX_READ_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                    VK_ACCESS_HOST_READ_BIT,
                compute,
                VK_PIPELINE_STAGE_VERTEX_INPUT_BIT | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT |
                    VK_PIPELINE_STAGE_HOST_BIT);
}

std::vector<uint8_t> readTileLevels(const GpuLodDraw& d, const GpuChart& chart) {
  std::vector<uint8_t> out(size_t(chart.tiles) * chart.tiles);
  const auto* levels = static_cast<const uint32_t*>(d.tileLevel.data);
  for (size_t t = 0; t < out.size(); ++t) {
    if (levels[t] >= chart.levels) throw Error(ErrorKind::Vulkan, "LOD selection wrote level " + std::to_string(levels[t]));
    out[t] = uint8_t(levels[t]);
  }
  return out;
}

uint32_t readLodIndexCount(const GpuLodDraw& d, const GpuChart& chart) {
  VkDrawIndexedIndirectCommand command;
  std::memcpy(&command, d.indirect.data, sizeof(command));
  if (command.indexCount > chart.maxTriangles * 3 || command.indexCount % 3 != 0)
    throw Error(ErrorKind::Vulkan, "LOD triangle stream overflow (" + std::to_string(command.indexCount) + " indices)");
  return command.indexCount;
}

LodCorner decodeLodId(uint32_t id, const GpuChart& chart) {
  const uint32_t x = conv::deviceIdX(id, chart.xBits), y = conv::deviceIdY(id, chart.xBits);
  const uint32_t level = conv::lodAtlasLevel(x, y, chart.width, chart.levels);
  return LodCorner{level, x - conv::lodAtlasX(chart.width, level), y - conv::lodAtlasY(chart.width, level),
                   conv::deviceIdOctant(id, chart.xBits)};
}

std::vector<LodCorner> readLodStream(const UploadContext& c, const GpuLodDraw& d, const GpuChart& chart) {
  const uint32_t count = readLodIndexCount(d, chart);
  std::vector<LodCorner> out;
  if (count == 0) return out;
  const Buffer readback = createBuffer(c.device, size_t(count) * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  beginCommands(c.commands, c.device.device);
  const VkBufferCopy region{0, 0, VkDeviceSize(count) * 4};
  vkCmdCopyBuffer(c.commands.cmd, d.stream.buffer, readback.buffer, 1, &region);
  memoryBarrier(c.commands.cmd, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_HOST_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                VK_PIPELINE_STAGE_HOST_BIT);
  submitAndWait(c.commands, c.device);
  const auto* ids = static_cast<const uint32_t*>(readback.data);
  out.reserve(count);
  for (uint32_t i = 0; i < count; ++i) out.push_back(decodeLodId(ids[i], chart));
  return out;
}

}  // namespace gim::vk
