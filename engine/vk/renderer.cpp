#include "vk/renderer.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <map>
#include <optional>

#include <glm/gtc/matrix_transform.hpp>

#include "core/error.h"
#include "gim_conventions.h"
#include "gim_layout.h"
#include "vk/check.h"
#include "vk/device.h"
#include "vk/lod_draw.h"
#include "vk/pipelines.h"
#include "vk/resources.h"
#include "vk/uploads.h"

namespace gim::vk {

namespace {

constexpr float kAmbient = 0.2f;

struct Target {
  Texture color, depth;
  OwnedFramebuffer framebuffer;
  Buffer readback;
  uint32_t width = 0, height = 0;
};

// A draw with its resources found and its push constants filled; `lod` set (by prepareLod) when
// it goes through the LOD passes.
struct Resolved {
  const GpuChart* chart = nullptr;
  const GpuMesh* mesh = nullptr;
  Push push;
  uint32_t chartId = 0;
  GpuLodDraw* lod = nullptr;
};

// Optional per-frame queries: timestamps 2i, 2i + 1 around the draws, statistics query i.
struct FrameQueries {
  VkQueryPool timestamps = VK_NULL_HANDLE, statistics = VK_NULL_HANDLE;
  uint32_t index = 0;
};

void checkOptions(const RenderOptions& options) {
  if (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384)
    throw Error(ErrorKind::InvalidArgument, "render size " + std::to_string(options.width) + "x" +
                                                std::to_string(options.height) + " out of range (1..16384)");
  if (!std::isfinite(options.background.x) || !std::isfinite(options.background.y) || !std::isfinite(options.background.z))
    throw Error(ErrorKind::InvalidArgument, "render background colour is not finite");
  if (!(options.lod.pixelError > 0.0f) || !std::isfinite(options.lod.pixelError))
    throw Error(ErrorKind::InvalidArgument, "LOD pixel error must be a positive finite number");
}

void checkCamera(const Camera& camera) {
  if (const std::string problem = cameraProblem(camera); !problem.empty())
    throw Error(ErrorKind::InvalidArgument, "camera: " + problem);
}

uint32_t shadingMode(Shading shading) {
  switch (shading) {
    case Shading::Lit: return GIM_MODE_LIT;
    case Shading::Normals: return GIM_MODE_NORMALS;
    case Shading::Flat: return GIM_MODE_FLAT;
  }
  return GIM_MODE_LIT;
}

// Push constants of one draw: rows of the model matrix and of its normal matrix.
Push drawPush(const glm::mat4& model, const glm::vec4& factor, const std::string& what) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(model[c][r])) throw Error(ErrorKind::InvalidArgument, what + ": model matrix is not finite");
  if (model[0][3] != 0.0f || model[1][3] != 0.0f || model[2][3] != 0.0f || model[3][3] != 1.0f)
    throw Error(ErrorKind::InvalidArgument, what + ": model matrix is not affine (last row must be 0 0 0 1)");
  if (!std::isfinite(factor.x) || !std::isfinite(factor.y) || !std::isfinite(factor.z) || !std::isfinite(factor.w))
    throw Error(ErrorKind::InvalidArgument, what + ": base colour factor is not finite");
  const glm::dmat3 linear{glm::dmat4(model)};
  const double det = glm::determinant(linear);
  if (!(std::abs(det) > 0.0) || !std::isfinite(det))
    throw Error(ErrorKind::InvalidArgument, what + ": model matrix is singular");
  const glm::mat3 normal(glm::transpose(glm::inverse(linear)));
  Push push{};
  for (int r = 0; r < 3; ++r) {
    push.model[r] = glm::vec4(model[0][r], model[1][r], model[2][r], model[3][r]);
    push.normalMatrix[r] = glm::vec4(normal[0][r], normal[1][r], normal[2][r], 0.0f);
    if (!std::isfinite(push.normalMatrix[r].x) || !std::isfinite(push.normalMatrix[r].y) ||
        !std::isfinite(push.normalMatrix[r].z))
      throw Error(ErrorKind::InvalidArgument, what + ": model matrix is too close to singular");
  }
  push.baseColorFactor = factor;
  return push;
}

Resolved resolveChart(const GpuChart& chart, const glm::mat4& model, const glm::vec4& factor, const std::string& what) {
  Resolved r{&chart, nullptr, drawPush(model, factor, what)};
  r.push.size = pushSize(chart);
  r.push.idXBits = chart.xBits;
  r.push.flags = (chart.textured ? GIM_DRAW_TEXTURED : 0u) | (chart.levels << GIM_DRAW_LEVELS_SHIFT);
  return r;
}

Resolved resolveMesh(const GpuMesh& mesh, const glm::mat4& model, const glm::vec4& factor, const std::string& what) {
  Resolved r{nullptr, &mesh, drawPush(model, factor, what)};
  r.push.flags = mesh.textured ? GIM_DRAW_TEXTURED : 0u;
  return r;
}

}  // namespace

struct Renderer::Impl {
  // Declaration order is destruction order reversed: every owner before the device.
  Device device;
  Commands commands;
  Pipelines pipelines;
  Texture white;
  Buffer frameUniform;
  OwnedDescriptorPool framePool;
  VkDescriptorSet frameSet = VK_NULL_HANDLE;
  std::optional<Target> target;
  std::map<uint32_t, GpuChart> charts;
  std::map<uint32_t, GpuMesh> meshes;
  uint32_t nextId = 1;
  std::deque<GpuLodDraw> lodDraws;  // slot k: the k-th LOD draw of a frame (a deque: slots stay put as it grows)
  OwnedQueryPool frameQueries;       // timestamps: 0, 1 around the LOD passes, 2, 3 around the draws
  FrameStats stats;
  uint32_t lodWorkgroupsPerTile = 0;
  bool compact = true;

  explicit Impl(const RendererOptions& options);
  ~Impl() {
    if (device.device) vkDeviceWaitIdle(device.device);
  }

  UploadContext context() const { return {device, commands, pipelines, white, compact}; }
  // The uploaded chart or mesh of a handle; `what` starts the message for an unknown one.
  const GpuChart& chart(ChartHandle handle, const std::string& what) const;
  const GpuMesh& mesh(MeshHandle handle, const std::string& what) const;
  void checkWire(const RenderOptions& options) const;
  const Target& ensureTarget(uint32_t width, uint32_t height);
  void writeFrame(const Camera& camera, const Target& target);
  std::vector<Resolved> resolve(std::span<const Draw> draws) const;
  // Gives every chart draw with a chain a LOD slot and writes its inputs (when options.lod.enabled).
  void prepareLod(std::vector<Resolved>& resolved, std::span<const Draw> draws, const Camera& camera,
                  const RenderOptions& options);
  void recordLod(VkCommandBuffer cmd, std::span<const Resolved> draws) const;
  void recordFrame(VkCommandBuffer cmd, const Target& target, std::span<const Resolved> draws,
                   const RenderOptions& options, const FrameQueries& queries = {});
  Image render(std::span<const Resolved> draws, const Camera& camera, const RenderOptions& options);
  OwnedQueryPool createQueries(VkQueryType type, uint32_t count) const;
  // Timestamp pairs (2i, 2i + 1) of `queries` as milliseconds, waiting for them.
  std::vector<double> intervalsMs(VkQueryPool queries, uint32_t intervals) const;
};

Renderer::Impl::Impl(const RendererOptions& options)
    : lodWorkgroupsPerTile(options.lodWorkgroupsPerTile), compact(options.compact) {
  createDevice(device, DeviceOptions{options.validation, options.preferDiscrete});
  commands = createCommands(device);
  createPipelines(pipelines, device);
  white = uploadColorImage(context(), Rgba8Image{1, 1, {255, 255, 255, 255}}, "white");
  frameUniform = createBuffer(device, sizeof(FrameUniform), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, true);
  const VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1};
  VkDescriptorPoolCreateInfo poolInfo{};
  poolInfo.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  poolInfo.maxSets = 1;
  poolInfo.poolSizeCount = 1;
  poolInfo.pPoolSizes = &size;
  VK_CREATE(framePool, device.device, vkCreateDescriptorPool, device.device, &poolInfo, nullptr);
  const VkDescriptorSetLayout layout = pipelines.frameLayout;
  VkDescriptorSetAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  alloc.descriptorPool = framePool;
  alloc.descriptorSetCount = 1;
  alloc.pSetLayouts = &layout;
  VK_CHECK(vkAllocateDescriptorSets(device.device, &alloc, &frameSet));
  if (device.timestampValidBits != 0 && device.properties.limits.timestampComputeAndGraphics == VK_TRUE)
    frameQueries = createQueries(VK_QUERY_TYPE_TIMESTAMP, 4);
  const VkDescriptorBufferInfo buffer{frameUniform.buffer, 0, sizeof(FrameUniform)};
  VkWriteDescriptorSet write{};
  write.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
  write.dstSet = frameSet;
  write.dstBinding = GIM_BINDING_FRAME;
  write.descriptorCount = 1;
  write.descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
  write.pBufferInfo = &buffer;
  vkUpdateDescriptorSets(device.device, 1, &write, 0, nullptr);
}

const GpuChart& Renderer::Impl::chart(ChartHandle handle, const std::string& what) const {
  const auto it = charts.find(handle.id);
  if (it == charts.end())
    throw Error(ErrorKind::InvalidArgument, what + ": chart " + std::to_string(handle.id) + " is not uploaded (or was released)");
  return it->second;
}

const GpuMesh& Renderer::Impl::mesh(MeshHandle handle, const std::string& what) const {
  const auto it = meshes.find(handle.id);
  if (it == meshes.end())
    throw Error(ErrorKind::InvalidArgument, what + ": mesh " + std::to_string(handle.id) + " is not uploaded (or was released)");
  return it->second;
}

void Renderer::Impl::checkWire(const RenderOptions& options) const {
  if (options.wireframe && !pipelines.imageWire)
    throw Error(ErrorKind::Vulkan, "wireframe needs the fillModeNonSolid feature, which this device lacks");
}

const Target& Renderer::Impl::ensureTarget(uint32_t width, uint32_t height) {
  if (target && target->width == width && target->height == height) return *target;
  target.reset();
  Target t;
  t.width = width;
  t.height = height;
  t.color = createTexture(device, width, height, 1, kColorFormat,
                          VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT, VK_IMAGE_ASPECT_COLOR_BIT);
  t.depth = createTexture(device, width, height, 1, kDepthFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                          VK_IMAGE_ASPECT_DEPTH_BIT);
  const VkImageView views[2] = {t.color.view, t.depth.view};
  VkFramebufferCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO;
  info.renderPass = pipelines.renderPass;
  info.attachmentCount = 2;
  info.pAttachments = views;
  info.width = width;
  info.height = height;
  info.layers = 1;
  VK_CREATE(t.framebuffer, device.device, vkCreateFramebuffer, device.device, &info, nullptr);
  t.readback = createBuffer(device, size_t(width) * height * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  target = std::move(t);
  return *target;
}

void Renderer::Impl::writeFrame(const Camera& camera, const Target& t) {
  FrameUniform frame{};
  glm::mat4 projection = glm::perspectiveRH_ZO(glm::radians(camera.fovYDeg), float(t.width) / float(t.height),
                                               camera.zNear, camera.zFar);
  projection[1][1] *= -1.0f;  // Vulkan's framebuffer y points down
  frame.viewProj = projection * glm::lookAtRH(camera.eye, camera.target, camera.up);
  frame.eye = glm::vec4(camera.eye, 1.0f);
  // A light over the viewer's left shoulder.
  const glm::vec3 forward = glm::normalize(camera.target - camera.eye);
  const glm::vec3 right = glm::normalize(glm::cross(forward, camera.up));
  const glm::vec3 up = glm::cross(right, forward);
  frame.light = glm::vec4(glm::normalize(-forward + 0.6f * up - 0.4f * right), kAmbient);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(frame.viewProj[c][r]))
        throw Error(ErrorKind::InvalidArgument, "camera: view-projection matrix is not finite (eye, target or planes too large)");
  std::memcpy(frameUniform.data, &frame, sizeof(frame));
}

std::vector<Resolved> Renderer::Impl::resolve(std::span<const Draw> draws) const {
  std::vector<Resolved> out;
  out.reserve(draws.size());
  for (size_t i = 0; i < draws.size(); ++i) {
    const Draw& d = draws[i];
    const std::string what = "draw " + std::to_string(i);
    if (const ChartHandle* h = std::get_if<ChartHandle>(&d.what)) {
      out.push_back(resolveChart(chart(*h, what), d.model, d.baseColorFactor, what));
      out.back().chartId = h->id;
    } else
      out.push_back(resolveMesh(mesh(std::get<MeshHandle>(d.what), what), d.model, d.baseColorFactor, what));
  }
  return out;
}

void Renderer::Impl::prepareLod(std::vector<Resolved>& resolved, std::span<const Draw> draws, const Camera& camera,
                                const RenderOptions& options) {
  if (!options.lod.enabled) return;
  size_t slot = 0;
  for (size_t i = 0; i < resolved.size(); ++i) {
    Resolved& r = resolved[i];
    if (!r.chart || r.chart->levels < 2) continue;
    const std::vector<uint8_t>& given = draws[i].lodLevels;
    if (!given.empty()) {
      const std::string what = "draw " + std::to_string(i) + ": LOD levels";
      if (given.size() != size_t(r.chart->tiles) * r.chart->tiles)
        throw Error(ErrorKind::InvalidArgument, what + ": " + std::to_string(given.size()) + " for " +
                                                    std::to_string(r.chart->tiles * r.chart->tiles) + " tiles");
      for (size_t t = 0; t < given.size(); ++t)
        if (given[t] >= r.chart->levels)
          throw Error(ErrorKind::InvalidArgument, what + ": tile " + std::to_string(t) + " at level " + std::to_string(given[t]) +
                                                      " of a chain of " + std::to_string(r.chart->levels));
    }
    if (slot == lodDraws.size()) lodDraws.emplace_back();
    GpuLodDraw& d = lodDraws[slot++];
    if (d.chart != r.chartId) d = createLodDraw(context(), *r.chart, r.chartId, lodWorkgroupsPerTile);
    writeLodParams(d, *r.chart, lodView(camera, options, draws[i].model), given);
    r.lod = &d;
  }
}

void Renderer::Impl::recordLod(VkCommandBuffer cmd, std::span<const Resolved> draws) const {
  for (const Resolved& d : draws)
    if (d.lod) recordLodPasses(context(), cmd, *d.chart, *d.lod, d.push);
}

void Renderer::Impl::recordFrame(VkCommandBuffer cmd, const Target& t, std::span<const Resolved> draws,
                                 const RenderOptions& options, const FrameQueries& queries) {
  if (queries.timestamps) vkCmdResetQueryPool(cmd, queries.timestamps, queries.index * 2, 2);
  if (queries.statistics) vkCmdResetQueryPool(cmd, queries.statistics, queries.index, 1);
  VkClearValue clears[2]{};
  clears[0].color = {{options.background.x, options.background.y, options.background.z, 1.0f}};
  clears[1].depthStencil = {1.0f, 0};
  VkRenderPassBeginInfo begin{};
  begin.sType = VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO;
  begin.renderPass = pipelines.renderPass;
  begin.framebuffer = t.framebuffer;
  begin.renderArea = {{0, 0}, {t.width, t.height}};
  begin.clearValueCount = 2;
  begin.pClearValues = clears;
  vkCmdBeginRenderPass(cmd, &begin, VK_SUBPASS_CONTENTS_INLINE);
  const VkViewport viewport{0.0f, 0.0f, float(t.width), float(t.height), 0.0f, 1.0f};
  const VkRect2D scissor{{0, 0}, {t.width, t.height}};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &scissor);
  if (queries.timestamps) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries.timestamps, queries.index * 2);
  if (queries.statistics) vkCmdBeginQuery(cmd, queries.statistics, queries.index, 0);
  const VkPipelineLayout layout = pipelines.layout;
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout, GIM_SET_FRAME, 1, &frameSet, 0, nullptr);
  const uint32_t fillMode = shadingMode(options.shading);
  for (int overlay = 0; overlay < (options.wireframe ? 2 : 1); ++overlay) {
    VkPipeline bound = VK_NULL_HANDLE;
    for (const Resolved& d : draws) {
      const VkPipeline pipeline = d.chart ? (overlay ? pipelines.imageWire : pipelines.imageFill)
                                          : (overlay ? pipelines.meshWire : pipelines.meshFill);
      if (pipeline != bound) vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, bound = pipeline);
      Push push = d.push;
      push.mode = overlay ? GIM_MODE_WIRE : fillMode;
      vkCmdPushConstants(cmd, layout, kAllStages, 0, sizeof(Push), &push);
      if (d.chart) {
        const VkDescriptorSet sets[2] = {d.chart->chartSet, d.chart->colorSet};
        static_assert(GIM_SET_COLOR == GIM_SET_CHART + 1, "chart and colour sets are bound together");
        vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout, GIM_SET_CHART, 2, sets, 0, nullptr);
        vkCmdBindIndexBuffer(cmd, d.lod ? d.lod->stream.buffer : d.chart->stream.buffer, 0, VK_INDEX_TYPE_UINT32);
        vkCmdDrawIndexedIndirect(cmd, d.lod ? d.lod->indirect.buffer : d.chart->indirect.buffer, 0, 1,
                                 sizeof(VkDrawIndexedIndirectCommand));
      } else {
        vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout, GIM_SET_COLOR, 1, &d.mesh->colorSet, 0, nullptr);
        const VkBuffer buffers[3] = {d.mesh->positions.buffer, d.mesh->normals.buffer, d.mesh->texcoords.buffer};
        const VkDeviceSize offsets[3] = {0, 0, 0};
        vkCmdBindVertexBuffers(cmd, 0, 3, buffers, offsets);
        vkCmdBindIndexBuffer(cmd, d.mesh->indices.buffer, 0, VK_INDEX_TYPE_UINT32);
        vkCmdDrawIndexed(cmd, d.mesh->indexCount, 1, 0, 0, 0);
      }
    }
  }
  if (queries.statistics) vkCmdEndQuery(cmd, queries.statistics, queries.index);
  if (queries.timestamps)
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries.timestamps, queries.index * 2 + 1);
  vkCmdEndRenderPass(cmd);
}

Image Renderer::Impl::render(std::span<const Resolved> draws, const Camera& camera, const RenderOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const Target& t = ensureTarget(uint32_t(options.width), uint32_t(options.height));
  writeFrame(camera, t);
  beginCommands(commands, device.device);
  VkCommandBuffer cmd = commands.cmd;
  if (frameQueries) {
    vkCmdResetQueryPool(cmd, frameQueries, 0, 2);
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, frameQueries, 0);
  }
  recordLod(cmd, draws);
  if (frameQueries) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, frameQueries, 1);
  recordFrame(cmd, t, draws, options, FrameQueries{frameQueries, VK_NULL_HANDLE, 1});
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {t.width, t.height, 1};
  vkCmdCopyImageToBuffer(cmd, t.color.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, t.readback.buffer, 1, &region);
  memoryBarrier(cmd, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_HOST_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                VK_PIPELINE_STAGE_HOST_BIT);
  submitAndWait(commands, device);
  Image image;
  image.width = int(t.width);
  image.height = int(t.height);
  image.rgba.resize(size_t(t.width) * t.height * 4);
  std::memcpy(image.rgba.data(), t.readback.data, image.rgba.size());
  FrameStats s;
  for (const Resolved& d : draws) {
    if (d.mesh) {
      s.triangles += d.mesh->indexCount / 3;
    } else if (!d.lod) {
      s.triangles += d.chart->triangles;
    } else {
      s.triangles += readLodIndexCount(*d.lod, *d.chart) / 3;
      ++s.lodDraws;
      if (s.tilesPerLevel.size() < d.chart->levels) s.tilesPerLevel.resize(d.chart->levels, 0);
      for (uint8_t level : readTileLevels(*d.lod, *d.chart)) ++s.tilesPerLevel[level];
    }
  }
  if (frameQueries) {
    const std::vector<double> ms = intervalsMs(frameQueries, 2);
    s.selectGpuMs = ms[0];
    s.drawGpuMs = ms[1];
  }
  s.wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  stats = std::move(s);
  return image;
}

OwnedQueryPool Renderer::Impl::createQueries(VkQueryType type, uint32_t count) const {
  VkQueryPoolCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
  info.queryType = type;
  info.queryCount = count;
  if (type == VK_QUERY_TYPE_PIPELINE_STATISTICS)
    info.pipelineStatistics = VK_QUERY_PIPELINE_STATISTIC_INPUT_ASSEMBLY_PRIMITIVES_BIT;
  OwnedQueryPool pool;
  VK_CREATE(pool, device.device, vkCreateQueryPool, device.device, &info, nullptr);
  return pool;
}

std::vector<double> Renderer::Impl::intervalsMs(VkQueryPool queries, uint32_t intervals) const {
  std::vector<uint64_t> stamps(size_t(intervals) * 2);
  VK_CHECK(vkGetQueryPoolResults(device.device, queries, 0, intervals * 2, stamps.size() * 8, stamps.data(), 8,
                                 VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
  const uint64_t mask = device.timestampValidBits >= 64 ? ~0ull : (1ull << device.timestampValidBits) - 1;
  std::vector<double> ms;
  for (uint32_t i = 0; i < intervals; ++i) {
    const uint64_t ticks = (stamps[size_t(i) * 2 + 1] - stamps[size_t(i) * 2]) & mask;
    ms.push_back(double(ticks) * double(device.properties.limits.timestampPeriod) * 1e-6);
  }
  return ms;
}

Renderer::Renderer(const RendererOptions& options) : impl_(std::make_unique<Impl>(options)) {}
Renderer::~Renderer() = default;

std::string Renderer::deviceName() const { return impl_->device.properties.deviceName; }
uint32_t Renderer::validationMessages() const { return impl_->device.log->count.load(); }

LodView lodView(const Camera& camera, const RenderOptions& options, const glm::mat4& model) {
  LodView view;
  view.model = model;
  view.eye = camera.eye;
  view.projScale = 1.0f / std::tan(glm::radians(camera.fovYDeg) * 0.5f);
  view.viewportHeight = float(options.height);
  view.zNear = camera.zNear;
  view.pixelError = options.lod.pixelError;
  return view;
}

ChartHandle Renderer::uploadChart(const GeometryImage& image, const Rgba8Image* baseColor, const LodChain* lod) {
  Impl& r = *impl_;
  GpuChart chart = vk::uploadChart(r.context(), image, baseColor, lod);
  const uint32_t id = r.nextId++;
  r.charts.emplace(id, std::move(chart));
  return ChartHandle{id};
}

MeshHandle Renderer::uploadMesh(const RenderMesh& mesh, const Rgba8Image* texture, const TextureSampling& sampling) {
  Impl& r = *impl_;
  GpuMesh gpu = vk::uploadMesh(r.context(), mesh, texture, sampling);
  const uint32_t id = r.nextId++;
  r.meshes.emplace(id, std::move(gpu));
  return MeshHandle{id};
}

void Renderer::release(ChartHandle chart) {
  (void)impl_->chart(chart, "release");
  for (GpuLodDraw& d : impl_->lodDraws)
    if (d.chart == chart.id) d = GpuLodDraw{};
  impl_->charts.erase(chart.id);
}

void Renderer::release(MeshHandle mesh) {
  (void)impl_->mesh(mesh, "release");
  impl_->meshes.erase(mesh.id);
}

size_t Renderer::chartCount() const { return impl_->charts.size(); }
size_t Renderer::meshCount() const { return impl_->meshes.size(); }

Image Renderer::render(std::span<const Draw> draws, const Camera& camera, const RenderOptions& options) {
  checkOptions(options);
  checkCamera(camera);
  impl_->checkWire(options);
  std::vector<Resolved> resolved = impl_->resolve(draws);
  impl_->prepareLod(resolved, draws, camera, options);
  return impl_->render(resolved, camera, options);
}

FrameStats Renderer::lastFrameStats() const { return impl_->stats; }

uint32_t Renderer::lodLevelCount(ChartHandle chart) const { return impl_->chart(chart, "lodLevelCount").levels; }

ChartDeviceBytes Renderer::deviceBytes(ChartHandle chart) const { return impl_->chart(chart, "deviceBytes").bytes; }

std::vector<LodCorner> Renderer::lodStream(const Draw& draw, const Camera& camera, const RenderOptions& options,
                                           std::vector<uint8_t>* tileLevels) {
  checkOptions(options);
  checkCamera(camera);
  Impl& r = *impl_;
  const ChartHandle* handle = std::get_if<ChartHandle>(&draw.what);
  if (!handle) throw Error(ErrorKind::InvalidArgument, "lodStream: the draw is a mesh, not a chart");
  std::vector<Resolved> resolved = r.resolve({&draw, 1});
  if (resolved[0].chart->levels < 2)
    throw Error(ErrorKind::InvalidArgument, "lodStream: chart " + std::to_string(handle->id) + " has no LOD chain");
  RenderOptions lodOptions = options;
  lodOptions.lod.enabled = true;
  r.prepareLod(resolved, {&draw, 1}, camera, lodOptions);
  beginCommands(r.commands, r.device.device);
  r.recordLod(r.commands.cmd, resolved);
  submitAndWait(r.commands, r.device);
  if (tileLevels) *tileLevels = readTileLevels(*resolved[0].lod, *resolved[0].chart);
  return readLodStream(r.context(), *resolved[0].lod, *resolved[0].chart);
}

Image Renderer::renderGeometryImage(const GeometryImage& image, const Camera& camera, const RenderOptions& options) {
  checkOptions(options);
  checkCamera(camera);
  impl_->checkWire(options);
  const GpuChart chart = vk::uploadChart(impl_->context(), image, nullptr);
  const Resolved draw = resolveChart(chart, glm::mat4(1.0f), kDefaultBaseColor, "draw 0");
  return impl_->render({&draw, 1}, camera, options);
}

Image Renderer::renderMesh(const RenderMesh& mesh, const Camera& camera, const RenderOptions& options) {
  return renderMesh(mesh, nullptr, camera, options);
}

Image Renderer::renderMesh(const RenderMesh& mesh, const Rgba8Image* texture, const Camera& camera,
                           const RenderOptions& options) {
  checkOptions(options);
  checkCamera(camera);
  impl_->checkWire(options);
  const GpuMesh gpu = vk::uploadMesh(impl_->context(), mesh, texture, {});
  const Resolved draw = resolveMesh(gpu, glm::mat4(1.0f), texture ? glm::vec4(1.0f) : kDefaultBaseColor, "draw 0");
  return impl_->render({&draw, 1}, camera, options);
}

std::vector<uint32_t> Renderer::triangleStream(const GeometryImage& image) {
  const GpuChart chart = vk::uploadChart(impl_->context(), image, nullptr);
  std::vector<uint32_t> stream = readStream(impl_->context(), chart);
  for (uint32_t& id : stream) id = fromDeviceId(id, chart.width, chart.xBits);
  return stream;
}

std::vector<uint32_t> Renderer::triangleStream(ChartHandle handle) {
  const GpuChart& chart = impl_->chart(handle, "triangleStream");
  std::vector<uint32_t> stream = readStream(impl_->context(), chart);
  for (uint32_t& id : stream) id = fromDeviceId(id, chart.width, chart.xBits);
  return stream;
}

uint32_t Renderer::triangleCount(ChartHandle handle) {
  return readIndexCount(impl_->context(), impl_->chart(handle, "triangleCount")) / 3;
}

Renderer::DrawTimes Renderer::drawTimes(const GeometryImage& image, const RenderMesh& mesh, const Camera& camera,
                                        const RenderOptions& options, int frames) {
  checkOptions(options);
  checkCamera(camera);
  Impl& r = *impl_;
  r.checkWire(options);
  if (frames < 1 || frames > 100000) throw Error(ErrorKind::InvalidArgument, "frame count " + std::to_string(frames) + " out of range");
  if (r.device.timestampValidBits == 0 || r.device.properties.limits.timestampComputeAndGraphics == VK_FALSE)
    throw Error(ErrorKind::Vulkan, std::string(r.device.properties.deviceName) + " has no timestamp queries");

  const GpuMesh gpuMesh = vk::uploadMesh(r.context(), mesh, nullptr, {});
  DrawTimes times;
  const OwnedQueryPool streamQueries = r.createQueries(VK_QUERY_TYPE_TIMESTAMP, 2);
  const GpuChart chart = vk::uploadChart(r.context(), image, nullptr, nullptr, streamQueries);
  times.streamGpuMs = r.intervalsMs(streamQueries, 1)[0];
  const Resolved draws[2] = {resolveChart(chart, glm::mat4(1.0f), kDefaultBaseColor, "image"),
                             resolveMesh(gpuMesh, glm::mat4(1.0f), kDefaultBaseColor, "mesh")};

  const Target& t = r.ensureTarget(uint32_t(options.width), uint32_t(options.height));
  r.writeFrame(camera, t);
  const uint32_t total = uint32_t(frames) * 2;
  const OwnedQueryPool timestamps = r.createQueries(VK_QUERY_TYPE_TIMESTAMP, total * 2);
  OwnedQueryPool statistics;
  if (r.device.pipelineStatistics) statistics = r.createQueries(VK_QUERY_TYPE_PIPELINE_STATISTICS, total);
  PathTimes* out[2] = {&times.image, &times.mesh};
  // One submit per frame keeps each command buffer short and lets frames run back to back.
  for (uint32_t f = 0; f < total; ++f) {
    const auto start = std::chrono::steady_clock::now();
    beginCommands(r.commands, r.device.device);
    r.recordFrame(r.commands.cmd, t, {&draws[f % 2], 1}, options, FrameQueries{timestamps, statistics, f});
    submitAndWait(r.commands, r.device);
    out[f % 2]->wallMs.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  const std::vector<double> gpu = r.intervalsMs(timestamps, total);
  for (uint32_t f = 0; f < total; ++f) out[f % 2]->gpuMs.push_back(gpu[f]);
  if (statistics) {
    std::vector<uint64_t> primitives(total);
    VK_CHECK(vkGetQueryPoolResults(r.device.device, statistics, 0, total, primitives.size() * 8, primitives.data(), 8,
                                   VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    for (uint32_t f = 0; f < total; ++f) out[f % 2]->primitives.push_back(primitives[f]);
  }
  return times;
}

}  // namespace gim::vk
