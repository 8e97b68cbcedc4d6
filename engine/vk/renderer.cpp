#include "vk/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>

#include <glm/gtc/matrix_transform.hpp>

#include "core/error.h"
#include "gim_conventions.h"
#include "vk/check.h"
#include "vk/device.h"
#include "vk/resources.h"
#include "vk/shaders.h"

namespace gim::vk {

namespace {

// Mirrors the push constant block of shaders/gim_bindings.glsl.
struct Push {
  glm::mat4 viewProj;
  glm::vec4 eye;
  glm::vec4 light;
  uint32_t n = 0;
  uint32_t mode = 0;
  uint32_t idXBits = 0;
};
constexpr uint32_t kModeWire = 3;  // shaders/gim_bindings.glsl kModeWire
constexpr float kAmbient = 0.2f;

constexpr VkFormat kColorFormat = VK_FORMAT_R8G8B8A8_UNORM;
constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;
constexpr uint32_t kBindings = 8;  // 3 images, then the buffers of shaders/stream.glsl
constexpr VkShaderStageFlags kAllStages = VK_SHADER_STAGE_COMPUTE_BIT | VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;

// The geometry image on the device, with the triangle stream computed from it.
struct ImageScene {
  uint32_t n = 0;
  Texture position, normal, flags;
  Buffer quadInfo, rowInfo, stream, indirect, firstOctant;
  size_t maxTriangles = 0;
};

struct MeshScene {
  Buffer positions, normals, indices;
  uint32_t indexCount = 0;
};

struct Target {
  Texture color, depth;
  VkFramebuffer framebuffer = VK_NULL_HANDLE;
  Buffer readback;
  uint32_t width = 0, height = 0;
};

void checkImage(const GeometryImage& image) {
  if (const std::string problem = sizeProblem(image); !problem.empty())
    throw Error(ErrorKind::InvalidArgument, "geometry image: " + problem);
  if (image.n > 8193) throw Error(ErrorKind::Resource, "geometry image " + std::to_string(image.n) + "x" + std::to_string(image.n) + " is too large to render");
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

uint32_t fromDeviceId(uint32_t id, uint32_t n) {
  const uint32_t xBits = idXBits(n);
  const uint32_t x = conv::deviceIdX(id, xBits), y = conv::deviceIdY(id, xBits);
  return ((y * n + x) << conv::kOctantBits) | conv::deviceIdOctant(id, xBits);
}

// Vertex ids are index values of the indexed draw: the largest must fit.
void checkIndexRange(const GeometryImage& image, const Device& device) {
  const uint64_t maxId = (uint64_t(image.n) << (idXBits(uint32_t(image.n)) + conv::kOctantBits)) - 1;
  if (maxId > device.maxIndexValue)
    throw Error(ErrorKind::Resource, "geometry image " + std::to_string(image.n) + "x" + std::to_string(image.n) +
                                         " needs vertex index " + std::to_string(maxId) + ", above this device's limit " +
                                         std::to_string(device.maxIndexValue));
}

void checkOptions(const RenderOptions& options) {
  if (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384)
    throw Error(ErrorKind::InvalidArgument, "render size " + std::to_string(options.width) + "x" +
                                                std::to_string(options.height) + " out of range (1..16384)");
}

uint32_t shadingMode(Shading shading) {
  switch (shading) {
    case Shading::Lit: return 0;
    case Shading::Normals: return 1;
    case Shading::Flat: return 2;
  }
  return 0;
}

}  // namespace

struct Renderer::Impl {
  Device device;
  Commands commands;
  VkSampler sampler = VK_NULL_HANDLE;
  VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  VkDescriptorSet set = VK_NULL_HANDLE;
  VkPipeline streamCount = VK_NULL_HANDLE, streamRows = VK_NULL_HANDLE, streamTotal = VK_NULL_HANDLE,
             streamEmit = VK_NULL_HANDLE;
  VkRenderPass renderPass = VK_NULL_HANDLE;
  VkPipeline imageFill = VK_NULL_HANDLE, imageWire = VK_NULL_HANDLE, meshFill = VK_NULL_HANDLE,
             meshWire = VK_NULL_HANDLE;

  explicit Impl(const RendererOptions& options);
  ~Impl() { release(); }
  void release();

  VkPipeline createCompute(Shader shader);
  VkPipeline createGraphics(Shader vertex, bool meshInput, bool wire);
  void createLayouts();
  void createRenderPass();

  // With `queries`, timestamps 0 and 1 of it bracket the compute pass.
  void uploadImage(ImageScene& scene, const GeometryImage& image, VkQueryPool queries = VK_NULL_HANDLE);
  void destroyScene(ImageScene& scene);
  void uploadMesh(MeshScene& scene, const RenderMesh& mesh);
  void destroyScene(MeshScene& scene);
  void createTarget(Target& target, uint32_t width, uint32_t height);
  void destroyTarget(Target& target);

  // Records one render pass drawing with `draw(fill)`, then `draw(wire)` when asked.
  void recordPass(VkCommandBuffer cmd, const Target& target, const Camera& camera, const RenderOptions& options,
                  uint32_t n, VkPipeline fill, VkPipeline wire, const std::function<void(VkCommandBuffer)>& draw,
                  VkQueryPool queries = VK_NULL_HANDLE, uint32_t query = 0);
  Image readback(VkCommandBuffer cmd, const Target& target);
  Image finishReadback(const Target& target);

  void drawImage(VkCommandBuffer cmd, const ImageScene& scene) const;
  void drawMesh(VkCommandBuffer cmd, const MeshScene& scene) const;
  void checkTimestamps(int frames) const;
  VkQueryPool createTimestamps(uint32_t count) const;
  // Timestamp pairs (2i, 2i + 1) of `queries` as milliseconds, waiting for them.
  std::vector<double> intervalsMs(VkQueryPool queries, uint32_t intervals) const;
  // What recordPass draws for one path.
  struct Pass {
    uint32_t n = 0;
    VkPipeline fill = VK_NULL_HANDLE, wire = VK_NULL_HANDLE;
    std::function<void(VkCommandBuffer)> draw;
  };
  // One frame of `pass` into a new target of the options' size, read back.
  Image render(const Camera& camera, const RenderOptions& options, const Pass& pass);
  // 2 * frames frames, alternating passes[0], passes[1], ...; times of passes[i] go to out i.
  void drawTimes(const Camera& camera, const RenderOptions& options, int frames, const Pass (&passes)[2],
                 PathTimes* image, PathTimes* mesh);
};

Renderer::Impl::Impl(const RendererOptions& options) {
  createDevice(device, DeviceOptions{options.validation, options.preferDiscrete});
  try {
    createCommands(commands, device);
    createLayouts();
    createRenderPass();
    streamCount = createCompute(Shader::StreamCount);
    streamRows = createCompute(Shader::StreamRows);
    streamTotal = createCompute(Shader::StreamTotal);
    streamEmit = createCompute(Shader::StreamEmit);
    imageFill = createGraphics(Shader::ImageVert, false, false);
    meshFill = createGraphics(Shader::MeshVert, true, false);
    if (device.fillModeNonSolid) {
      imageWire = createGraphics(Shader::ImageVert, false, true);
      meshWire = createGraphics(Shader::MeshVert, true, true);
    }
  } catch (...) {
    release();
    throw;
  }
}

void Renderer::Impl::release() {
  VkDevice d = device.device;
  if (d) {
    vkDeviceWaitIdle(d);
    for (VkPipeline p : {streamCount, streamRows, streamTotal, streamEmit, imageFill, imageWire, meshFill, meshWire})
      if (p) vkDestroyPipeline(d, p, nullptr);
    if (renderPass) vkDestroyRenderPass(d, renderPass, nullptr);
    if (pool) vkDestroyDescriptorPool(d, pool, nullptr);
    if (layout) vkDestroyPipelineLayout(d, layout, nullptr);
    if (setLayout) vkDestroyDescriptorSetLayout(d, setLayout, nullptr);
    if (sampler) vkDestroySampler(d, sampler, nullptr);
    destroyCommands(commands, d);
  }
  streamCount = streamRows = streamTotal = streamEmit = imageFill = imageWire = meshFill = meshWire = VK_NULL_HANDLE;
  renderPass = VK_NULL_HANDLE;
  pool = VK_NULL_HANDLE;
  layout = VK_NULL_HANDLE;
  setLayout = VK_NULL_HANDLE;
  sampler = VK_NULL_HANDLE;
  destroyDevice(device);
}

void Renderer::Impl::createLayouts() {
  VkSamplerCreateInfo samplerInfo{};
  samplerInfo.sType = VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO;
  samplerInfo.magFilter = VK_FILTER_NEAREST;
  samplerInfo.minFilter = VK_FILTER_NEAREST;
  samplerInfo.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
  samplerInfo.addressModeU = samplerInfo.addressModeV = samplerInfo.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  VK_CHECK(vkCreateSampler(device.device, &samplerInfo, nullptr, &sampler));

  // shaders/gim_bindings.glsl and shaders/stream.glsl: 3 images, 5 storage buffers.
  VkDescriptorSetLayoutBinding bindings[kBindings]{};
  for (uint32_t i = 0; i < kBindings; ++i) {
    bindings[i].binding = i;
    bindings[i].descriptorType = i < 3 ? VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    bindings[i].descriptorCount = 1;
    bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT | VK_SHADER_STAGE_VERTEX_BIT;
  }
  VkDescriptorSetLayoutCreateInfo setInfo{};
  setInfo.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
  setInfo.bindingCount = kBindings;
  setInfo.pBindings = bindings;
  VK_CHECK(vkCreateDescriptorSetLayout(device.device, &setInfo, nullptr, &setLayout));

  VkPushConstantRange range{kAllStages, 0, sizeof(Push)};
  VkPipelineLayoutCreateInfo layoutInfo{};
  layoutInfo.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  layoutInfo.setLayoutCount = 1;
  layoutInfo.pSetLayouts = &setLayout;
  layoutInfo.pushConstantRangeCount = 1;
  layoutInfo.pPushConstantRanges = &range;
  VK_CHECK(vkCreatePipelineLayout(device.device, &layoutInfo, nullptr, &layout));

  VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 3}, {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kBindings - 3}};
  VkDescriptorPoolCreateInfo poolInfo{};
  poolInfo.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  poolInfo.maxSets = 1;
  poolInfo.poolSizeCount = 2;
  poolInfo.pPoolSizes = sizes;
  VK_CHECK(vkCreateDescriptorPool(device.device, &poolInfo, nullptr, &pool));
  VkDescriptorSetAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  alloc.descriptorPool = pool;
  alloc.descriptorSetCount = 1;
  alloc.pSetLayouts = &setLayout;
  VK_CHECK(vkAllocateDescriptorSets(device.device, &alloc, &set));
}

void Renderer::Impl::createRenderPass() {
  VkAttachmentDescription attachments[2]{};
  attachments[0].format = kColorFormat;
  attachments[0].samples = VK_SAMPLE_COUNT_1_BIT;
  attachments[0].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  attachments[0].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  attachments[0].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  attachments[0].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  attachments[0].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  attachments[0].finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
  attachments[1] = attachments[0];
  attachments[1].format = kDepthFormat;
  attachments[1].storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  attachments[1].finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
  VkAttachmentReference colorRef{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  VkAttachmentReference depthRef{1, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
  VkSubpassDescription subpass{};
  subpass.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  subpass.colorAttachmentCount = 1;
  subpass.pColorAttachments = &colorRef;
  subpass.pDepthStencilAttachment = &depthRef;
  // In: the previous pass's attachment writes and copy (repeated frames). Out: the copy to the buffer.
  VkSubpassDependency deps[2]{};
  deps[0].srcSubpass = VK_SUBPASS_EXTERNAL;
  deps[0].dstSubpass = 0;
  deps[0].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT |
                         VK_PIPELINE_STAGE_TRANSFER_BIT;
  deps[0].dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT;
  deps[0].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
  deps[0].dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT |
                          VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT;
  deps[1].srcSubpass = 0;
  deps[1].dstSubpass = VK_SUBPASS_EXTERNAL;
  deps[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  deps[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
  deps[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  deps[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
  VkRenderPassCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO;
  info.attachmentCount = 2;
  info.pAttachments = attachments;
  info.subpassCount = 1;
  info.pSubpasses = &subpass;
  info.dependencyCount = 2;
  info.pDependencies = deps;
  VK_CHECK(vkCreateRenderPass(device.device, &info, nullptr, &renderPass));
}

VkPipeline Renderer::Impl::createCompute(Shader shader) {
  VkShaderModule module = createShaderModule(device.device, shader);
  VkComputePipelineCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
  info.stage = {};
  info.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = module;
  info.stage.pName = "main";
  info.layout = layout;
  VkPipeline pipeline = VK_NULL_HANDLE;
  VkResult result = vkCreateComputePipelines(device.device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline);
  vkDestroyShaderModule(device.device, module, nullptr);
  VK_CHECK(result);
  return pipeline;
}

VkPipeline Renderer::Impl::createGraphics(Shader vertex, bool meshInput, bool wire) {
  VkShaderModule vs = createShaderModule(device.device, vertex);
  VkShaderModule fs = VK_NULL_HANDLE;
  try {
    fs = createShaderModule(device.device, Shader::ShadeFrag);
  } catch (...) {
    vkDestroyShaderModule(device.device, vs, nullptr);
    throw;
  }
  VkPipelineShaderStageCreateInfo stages[2]{};
  stages[0] = {};
  stages[0].sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
  stages[0].module = vs;
  stages[0].pName = "main";
  stages[1] = stages[0];
  stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
  stages[1].module = fs;

  VkVertexInputBindingDescription vertexBindings[2] = {{0, sizeof(glm::vec3), VK_VERTEX_INPUT_RATE_VERTEX},
                                                       {1, sizeof(glm::vec3), VK_VERTEX_INPUT_RATE_VERTEX}};
  VkVertexInputAttributeDescription attributes[2] = {{0, 0, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                     {1, 1, VK_FORMAT_R32G32B32_SFLOAT, 0}};
  VkPipelineVertexInputStateCreateInfo vertexInput{};
  vertexInput.sType = VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO;
  if (meshInput) {
    vertexInput.vertexBindingDescriptionCount = 2;
    vertexInput.pVertexBindingDescriptions = vertexBindings;
    vertexInput.vertexAttributeDescriptionCount = 2;
    vertexInput.pVertexAttributeDescriptions = attributes;
  }
  VkPipelineInputAssemblyStateCreateInfo assembly{};
  assembly.sType = VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO;
  assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  VkPipelineViewportStateCreateInfo viewport{};
  viewport.sType = VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO;
  viewport.viewportCount = 1;
  viewport.scissorCount = 1;
  VkPipelineRasterizationStateCreateInfo raster{};
  raster.sType = VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO;
  raster.polygonMode = wire ? VK_POLYGON_MODE_LINE : VK_POLYGON_MODE_FILL;
  raster.cullMode = VK_CULL_MODE_NONE;
  raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  raster.lineWidth = 1.0f;
  // Lines are pulled towards the camera so that they win the depth test against their own faces.
  raster.depthBiasEnable = wire ? VK_TRUE : VK_FALSE;
  raster.depthBiasConstantFactor = wire ? -4.0f : 0.0f;
  raster.depthBiasSlopeFactor = wire ? -1.5f : 0.0f;
  VkPipelineMultisampleStateCreateInfo multisample{};
  multisample.sType = VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO;
  multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  VkPipelineDepthStencilStateCreateInfo depth{};
  depth.sType = VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO;
  depth.depthTestEnable = VK_TRUE;
  depth.depthWriteEnable = wire ? VK_FALSE : VK_TRUE;
  depth.depthCompareOp = wire ? VK_COMPARE_OP_LESS_OR_EQUAL : VK_COMPARE_OP_LESS;
  VkPipelineColorBlendAttachmentState blendAttachment{};
  blendAttachment.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT |
                                   VK_COLOR_COMPONENT_A_BIT;
  VkPipelineColorBlendStateCreateInfo blend{};
  blend.sType = VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO;
  blend.attachmentCount = 1;
  blend.pAttachments = &blendAttachment;
  VkDynamicState dynamicStates[2] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
  VkPipelineDynamicStateCreateInfo dynamic{};
  dynamic.sType = VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO;
  dynamic.dynamicStateCount = 2;
  dynamic.pDynamicStates = dynamicStates;

  VkGraphicsPipelineCreateInfo info{};

  info.sType = VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO;
  info.stageCount = 2;
  info.pStages = stages;
  info.pVertexInputState = &vertexInput;
  info.pInputAssemblyState = &assembly;
  info.pViewportState = &viewport;
  info.pRasterizationState = &raster;
  info.pMultisampleState = &multisample;
  info.pDepthStencilState = &depth;
  info.pColorBlendState = &blend;
  info.pDynamicState = &dynamic;
  info.layout = layout;
  info.renderPass = renderPass;
  VkPipeline pipeline = VK_NULL_HANDLE;
  VkResult result = vkCreateGraphicsPipelines(device.device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline);
  vkDestroyShaderModule(device.device, vs, nullptr);
  vkDestroyShaderModule(device.device, fs, nullptr);
  VK_CHECK(result);
  return pipeline;
}

void Renderer::Impl::uploadImage(ImageScene& scene, const GeometryImage& image, VkQueryPool queries) {
  checkImage(image);
  checkIndexRange(image, device);
  const uint32_t n = uint32_t(image.n);
  const size_t pixels = image.pixels();
  scene = ImageScene{};
  scene.n = n;
  scene.maxTriangles = size_t(n - 1) * (n - 1) * 2;
  Buffer staging;
  try {
    const VkImageUsageFlags usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    createTexture(scene.position, device, n, n, 1, VK_FORMAT_R32G32B32A32_SFLOAT, usage, VK_IMAGE_ASPECT_COLOR_BIT);
    createTexture(scene.normal, device, n, n, conv::kOctants, VK_FORMAT_R32G32B32A32_SFLOAT, usage, VK_IMAGE_ASPECT_COLOR_BIT);
    createTexture(scene.flags, device, n, n, 1, VK_FORMAT_R32_UINT, usage, VK_IMAGE_ASPECT_COLOR_BIT);
    const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    createBuffer(scene.quadInfo, device, size_t(n - 1) * (n - 1) * 4, storage, false);
    createBuffer(scene.rowInfo, device, size_t(n - 1) * 4, storage, false);
    createBuffer(scene.stream, device, scene.maxTriangles * 3 * 4,
                 storage | VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false);
    createBuffer(scene.indirect, device, sizeof(VkDrawIndexedIndirectCommand),
                 storage | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false);
    createBuffer(scene.firstOctant, device, pixels * 4, storage, false);

    // Staging: positions (RGBA32F), normals layer by layer (RGBA32F), flags (R32_UINT).
    const size_t positionBytes = pixels * 16, normalBytes = pixels * 16 * conv::kOctants, flagBytes = pixels * 4;
    createBuffer(staging, device, positionBytes + normalBytes + flagBytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
    auto* floats = static_cast<float*>(staging.data);
    for (size_t p = 0; p < pixels; ++p) {
      const glm::vec3& v = image.position[p];
      float* out = floats + p * 4;
      out[0] = v.x, out[1] = v.y, out[2] = v.z, out[3] = 1.0f;
    }
    float* normals = floats + pixels * 4;
    for (uint32_t o = 0; o < conv::kOctants; ++o)
      for (size_t p = 0; p < pixels; ++p) {
        const glm::vec3& v = image.octantNormal(p, o);
        float* out = normals + (o * pixels + p) * 4;
        out[0] = v.x, out[1] = v.y, out[2] = v.z, out[3] = 0.0f;
      }
    std::memcpy(static_cast<char*>(staging.data) + positionBytes + normalBytes, image.flags.data(), flagBytes);

    VkDescriptorImageInfo images[3] = {
        {sampler, scene.position.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
        {sampler, scene.normal.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
        {sampler, scene.flags.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL}};
    VkDescriptorBufferInfo buffers[kBindings - 3] = {{scene.quadInfo.buffer, 0, VK_WHOLE_SIZE},
                                                     {scene.rowInfo.buffer, 0, VK_WHOLE_SIZE},
                                                     {scene.stream.buffer, 0, VK_WHOLE_SIZE},
                                                     {scene.indirect.buffer, 0, VK_WHOLE_SIZE},
                                                     {scene.firstOctant.buffer, 0, VK_WHOLE_SIZE}};
    VkWriteDescriptorSet writes[kBindings]{};
    for (uint32_t i = 0; i < kBindings; ++i) {
      writes[i] = {};
      writes[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
      writes[i].dstSet = set;
      writes[i].dstBinding = i;
      writes[i].descriptorCount = 1;
      writes[i].descriptorType = i < 3 ? VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      if (i < 3) writes[i].pImageInfo = &images[i];
      else writes[i].pBufferInfo = &buffers[i - 3];
    }
    vkUpdateDescriptorSets(device.device, kBindings, writes, 0, nullptr);

    beginCommands(commands, device.device);
    VkCommandBuffer cmd = commands.cmd;
    const VkPipelineStageFlags readers = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_VERTEX_SHADER_BIT;
    {
      // One staging buffer, three regions.
      Buffer view = staging;
      recordUpload(cmd, scene.position, view, readers);
      imageBarrier(cmd, scene.normal.image, VK_IMAGE_ASPECT_COLOR_BIT, conv::kOctants, VK_IMAGE_LAYOUT_UNDEFINED,
                   VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0, VK_ACCESS_TRANSFER_WRITE_BIT,
                   VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
      VkBufferImageCopy region{};
      region.bufferOffset = positionBytes;
      region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, conv::kOctants};
      region.imageExtent = {n, n, 1};
      vkCmdCopyBufferToImage(cmd, staging.buffer, scene.normal.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
      imageBarrier(cmd, scene.normal.image, VK_IMAGE_ASPECT_COLOR_BIT, conv::kOctants,
                   VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
                   VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_SHADER_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, readers);
      imageBarrier(cmd, scene.flags.image, VK_IMAGE_ASPECT_COLOR_BIT, 1, VK_IMAGE_LAYOUT_UNDEFINED,
                   VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0, VK_ACCESS_TRANSFER_WRITE_BIT,
                   VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
      region.bufferOffset = positionBytes + normalBytes;
      region.imageSubresource.layerCount = 1;
      vkCmdCopyBufferToImage(cmd, staging.buffer, scene.flags.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
      imageBarrier(cmd, scene.flags.image, VK_IMAGE_ASPECT_COLOR_BIT, 1, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                   VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_SHADER_READ_BIT,
                   VK_PIPELINE_STAGE_TRANSFER_BIT, readers);
    }

    // The triangle stream: count, scan rows, scan over rows (+ indirect command), emit.
    Push push{};
    push.n = n;
    push.idXBits = idXBits(n);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout, 0, 1, &set, 0, nullptr);
    vkCmdPushConstants(cmd, layout, kAllStages, 0, sizeof(Push), &push);
    const uint32_t quadGroups = (n - 1 + 7) / 8, pixelGroups = (n + 7) / 8;
    const VkPipelineStageFlags compute = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
    const VkAccessFlags rw = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
    if (queries) {
      vkCmdResetQueryPool(cmd, queries, 0, 2);
      vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries, 0);
    }
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, streamCount);
    vkCmdDispatch(cmd, pixelGroups, pixelGroups, 1);
    memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT, rw, compute, compute);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, streamRows);
    vkCmdDispatch(cmd, (n - 1 + 63) / 64, 1, 1);
    memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT, rw, compute, compute);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, streamTotal);
    vkCmdDispatch(cmd, 1, 1, 1);
    memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT, rw, compute, compute);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, streamEmit);
    vkCmdDispatch(cmd, quadGroups, quadGroups, 1);
    if (queries) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries, 1);
    memoryBarrier(cmd, VK_ACCESS_SHADER_WRITE_BIT,
                  VK_ACCESS_INDEX_READ_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT, compute,
                  VK_PIPELINE_STAGE_VERTEX_INPUT_BIT | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT);
    submitAndWait(commands, device);
    destroyBuffer(staging, device.device);
  } catch (...) {
    destroyBuffer(staging, device.device);
    destroyScene(scene);
    throw;
  }
}

void Renderer::Impl::destroyScene(ImageScene& scene) {
  VkDevice d = device.device;
  destroyTexture(scene.position, d);
  destroyTexture(scene.normal, d);
  destroyTexture(scene.flags, d);
  destroyBuffer(scene.quadInfo, d);
  destroyBuffer(scene.rowInfo, d);
  destroyBuffer(scene.stream, d);
  destroyBuffer(scene.indirect, d);
  destroyBuffer(scene.firstOctant, d);
}

void Renderer::Impl::uploadMesh(MeshScene& scene, const RenderMesh& mesh) {
  if (mesh.positions.empty() || mesh.indices.empty() || mesh.normals.size() != mesh.positions.size() ||
      mesh.indices.size() % 3 != 0)
    throw Error(ErrorKind::InvalidArgument, "render mesh is empty or inconsistent (" + std::to_string(mesh.positions.size()) +
                                                " positions, " + std::to_string(mesh.normals.size()) + " normals, " +
                                                std::to_string(mesh.indices.size()) + " indices)");
  for (uint32_t index : mesh.indices)
    if (index >= mesh.positions.size())
      throw Error(ErrorKind::IndexOutOfRange, "render mesh index " + std::to_string(index) + " out of range (" +
                                                  std::to_string(mesh.positions.size()) + " vertices)");
  scene = MeshScene{};
  try {
    // Host-visible vertex buffers: the benchmark measures the draw, and on a CPU device (the
    // usual test device) all memory is host memory anyway.
    auto fill = [&](Buffer& buffer, const void* data, size_t bytes, VkBufferUsageFlags usage) {
      createBuffer(buffer, device, bytes, usage, true);
      std::memcpy(buffer.data, data, bytes);
    };
    fill(scene.positions, mesh.positions.data(), mesh.positions.size() * sizeof(glm::vec3), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    fill(scene.normals, mesh.normals.data(), mesh.normals.size() * sizeof(glm::vec3), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    fill(scene.indices, mesh.indices.data(), mesh.indices.size() * 4, VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
    scene.indexCount = uint32_t(mesh.indices.size());
  } catch (...) {
    destroyScene(scene);
    throw;
  }
}

void Renderer::Impl::destroyScene(MeshScene& scene) {
  destroyBuffer(scene.positions, device.device);
  destroyBuffer(scene.normals, device.device);
  destroyBuffer(scene.indices, device.device);
}

void Renderer::Impl::createTarget(Target& target, uint32_t width, uint32_t height) {
  target = Target{};
  target.width = width;
  target.height = height;
  try {
    createTexture(target.color, device, width, height, 1, kColorFormat,
                  VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT, VK_IMAGE_ASPECT_COLOR_BIT);
    createTexture(target.depth, device, width, height, 1, kDepthFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                  VK_IMAGE_ASPECT_DEPTH_BIT);
    VkImageView views[2] = {target.color.view, target.depth.view};
    VkFramebufferCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO;
    info.renderPass = renderPass;
    info.attachmentCount = 2;
    info.pAttachments = views;
    info.width = width;
    info.height = height;
    info.layers = 1;
    VK_CHECK(vkCreateFramebuffer(device.device, &info, nullptr, &target.framebuffer));
    createBuffer(target.readback, device, size_t(width) * height * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  } catch (...) {
    destroyTarget(target);
    throw;
  }
}

void Renderer::Impl::destroyTarget(Target& target) {
  if (target.framebuffer) vkDestroyFramebuffer(device.device, target.framebuffer, nullptr);
  target.framebuffer = VK_NULL_HANDLE;
  destroyTexture(target.color, device.device);
  destroyTexture(target.depth, device.device);
  destroyBuffer(target.readback, device.device);
}

void Renderer::Impl::recordPass(VkCommandBuffer cmd, const Target& target, const Camera& camera,
                                const RenderOptions& options, uint32_t n, VkPipeline fill, VkPipeline wire,
                                const std::function<void(VkCommandBuffer)>& draw, VkQueryPool queries, uint32_t query) {
  VkClearValue clears[2]{};
  clears[0].color = {{options.background.x, options.background.y, options.background.z, 1.0f}};
  clears[1].depthStencil = {1.0f, 0};
  VkRenderPassBeginInfo begin{};
  begin.sType = VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO;
  begin.renderPass = renderPass;
  begin.framebuffer = target.framebuffer;
  begin.renderArea = {{0, 0}, {target.width, target.height}};
  begin.clearValueCount = 2;
  begin.pClearValues = clears;
  vkCmdBeginRenderPass(cmd, &begin, VK_SUBPASS_CONTENTS_INLINE);

  VkViewport viewport{0.0f, 0.0f, float(target.width), float(target.height), 0.0f, 1.0f};
  VkRect2D scissor{{0, 0}, {target.width, target.height}};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &scissor);

  Push push{};
  glm::mat4 projection = glm::perspectiveRH_ZO(glm::radians(camera.fovYDeg), float(target.width) / float(target.height),
                                               camera.zNear, camera.zFar);
  projection[1][1] *= -1.0f;  // Vulkan's framebuffer y points down
  push.viewProj = projection * glm::lookAtRH(camera.eye, camera.target, camera.up);
  push.eye = glm::vec4(camera.eye, 1.0f);
  // A light over the viewer's left shoulder.
  glm::vec3 forward = glm::normalize(camera.target - camera.eye);
  glm::vec3 right = glm::normalize(glm::cross(forward, camera.up));
  glm::vec3 up = glm::cross(right, forward);
  push.light = glm::vec4(glm::normalize(-forward + 0.6f * up - 0.4f * right), kAmbient);
  push.n = n;
  push.idXBits = n ? idXBits(n) : 0;
  push.mode = shadingMode(options.shading);

  if (queries) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries, query);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, fill);
  vkCmdPushConstants(cmd, layout, kAllStages, 0, sizeof(Push), &push);
  draw(cmd);
  if (options.wireframe) {
    push.mode = kModeWire;
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, wire);
    vkCmdPushConstants(cmd, layout, kAllStages, 0, sizeof(Push), &push);
    draw(cmd);
  }
  if (queries) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries, query + 1);
  vkCmdEndRenderPass(cmd);
}

void Renderer::Impl::drawImage(VkCommandBuffer cmd, const ImageScene& scene) const {
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout, 0, 1, &set, 0, nullptr);
  vkCmdBindIndexBuffer(cmd, scene.stream.buffer, 0, VK_INDEX_TYPE_UINT32);
  vkCmdDrawIndexedIndirect(cmd, scene.indirect.buffer, 0, 1, sizeof(VkDrawIndexedIndirectCommand));
}

void Renderer::Impl::drawMesh(VkCommandBuffer cmd, const MeshScene& scene) const {
  VkBuffer buffers[2] = {scene.positions.buffer, scene.normals.buffer};
  VkDeviceSize offsets[2] = {0, 0};
  vkCmdBindVertexBuffers(cmd, 0, 2, buffers, offsets);
  vkCmdBindIndexBuffer(cmd, scene.indices.buffer, 0, VK_INDEX_TYPE_UINT32);
  vkCmdDrawIndexed(cmd, scene.indexCount, 1, 0, 0, 0);
}

Image Renderer::Impl::readback(VkCommandBuffer cmd, const Target& target) {
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {target.width, target.height, 1};
  vkCmdCopyImageToBuffer(cmd, target.color.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, target.readback.buffer, 1, &region);
  memoryBarrier(cmd, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_HOST_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                VK_PIPELINE_STAGE_HOST_BIT);
  submitAndWait(commands, device);
  return finishReadback(target);
}

Image Renderer::Impl::finishReadback(const Target& target) {
  Image image;
  image.width = int(target.width);
  image.height = int(target.height);
  image.rgba.resize(size_t(target.width) * target.height * 4);
  std::memcpy(image.rgba.data(), target.readback.data, image.rgba.size());
  return image;
}

void Renderer::Impl::checkTimestamps(int frames) const {
  if (frames < 1 || frames > 100000) throw Error(ErrorKind::InvalidArgument, "frame count " + std::to_string(frames) + " out of range");
  if (device.timestampValidBits == 0 || device.properties.limits.timestampComputeAndGraphics == VK_FALSE)
    throw Error(ErrorKind::Vulkan, std::string(device.properties.deviceName) + " has no timestamp queries");
}

VkQueryPool Renderer::Impl::createTimestamps(uint32_t count) const {
  VkQueryPoolCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
  info.queryType = VK_QUERY_TYPE_TIMESTAMP;
  info.queryCount = count;
  VkQueryPool queries = VK_NULL_HANDLE;
  VK_CHECK(vkCreateQueryPool(device.device, &info, nullptr, &queries));
  return queries;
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

void Renderer::Impl::drawTimes(const Camera& camera, const RenderOptions& options, int frames, const Pass (&passes)[2],
                               PathTimes* image, PathTimes* mesh) {
  Target target;
  createTarget(target, uint32_t(options.width), uint32_t(options.height));
  VkQueryPool queries = VK_NULL_HANDLE;
  PathTimes* out[2] = {image, mesh};
  try {
    const uint32_t total = uint32_t(frames) * 2;
    queries = createTimestamps(total * 2);
    // One submit per frame keeps each command buffer short and lets frames run back to back.
    for (uint32_t f = 0; f < total; ++f) {
      const Pass& pass = passes[f % 2];
      const auto start = std::chrono::steady_clock::now();
      beginCommands(commands, device.device);
      vkCmdResetQueryPool(commands.cmd, queries, f * 2, 2);
      recordPass(commands.cmd, target, camera, options, pass.n, pass.fill, pass.wire, pass.draw, queries, f * 2);
      submitAndWait(commands, device);
      out[f % 2]->wallMs.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    }
    const std::vector<double> gpu = intervalsMs(queries, total);
    for (uint32_t f = 0; f < total; ++f) out[f % 2]->gpuMs.push_back(gpu[f]);
  } catch (...) {
    if (queries) vkDestroyQueryPool(device.device, queries, nullptr);
    destroyTarget(target);
    throw;
  }
  vkDestroyQueryPool(device.device, queries, nullptr);
  destroyTarget(target);
}

Renderer::Renderer(const RendererOptions& options) : impl_(std::make_unique<Impl>(options)) {}
Renderer::~Renderer() = default;

std::string Renderer::deviceName() const { return impl_->device.properties.deviceName; }
uint32_t Renderer::validationMessages() const { return impl_->device.log->count.load(); }

namespace {

void checkWire(const RenderOptions& options, VkPipeline wire) {
  if (options.wireframe && !wire)
    throw Error(ErrorKind::Vulkan, "wireframe needs the fillModeNonSolid feature, which this device lacks");
}

}  // namespace

Image Renderer::Impl::render(const Camera& camera, const RenderOptions& options, const Pass& pass) {
  Target target;
  try {
    createTarget(target, uint32_t(options.width), uint32_t(options.height));
    beginCommands(commands, device.device);
    recordPass(commands.cmd, target, camera, options, pass.n, pass.fill, pass.wire, pass.draw);
    Image result = readback(commands.cmd, target);
    destroyTarget(target);
    return result;
  } catch (...) {
    destroyTarget(target);
    throw;
  }
}

Image Renderer::renderGeometryImage(const GeometryImage& image, const Camera& camera, const RenderOptions& options) {
  checkOptions(options);
  checkWire(options, impl_->imageWire);
  Impl& r = *impl_;
  ImageScene scene;
  r.uploadImage(scene, image);
  try {
    Image result = r.render(camera, options, {scene.n, r.imageFill, r.imageWire, [&](VkCommandBuffer cmd) {
                                                r.drawImage(cmd, scene);
                                              }});
    r.destroyScene(scene);
    return result;
  } catch (...) {
    r.destroyScene(scene);
    throw;
  }
}

Image Renderer::renderMesh(const RenderMesh& mesh, const Camera& camera, const RenderOptions& options) {
  checkOptions(options);
  checkWire(options, impl_->meshWire);
  Impl& r = *impl_;
  MeshScene scene;
  r.uploadMesh(scene, mesh);
  try {
    Image result = r.render(camera, options, {0, r.meshFill, r.meshWire, [&](VkCommandBuffer cmd) {
                                                r.drawMesh(cmd, scene);
                                              }});
    r.destroyScene(scene);
    return result;
  } catch (...) {
    r.destroyScene(scene);
    throw;
  }
}

std::vector<uint32_t> Renderer::triangleStream(const GeometryImage& image) {
  Impl& r = *impl_;
  ImageScene scene;
  r.uploadImage(scene, image);
  Buffer readback;
  try {
    const VkDeviceSize commandBytes = sizeof(VkDrawIndexedIndirectCommand);
    createBuffer(readback, r.device, scene.stream.size + commandBytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
    beginCommands(r.commands, r.device.device);
    VkBufferCopy regions[2] = {{0, 0, commandBytes}, {0, commandBytes, scene.stream.size}};
    vkCmdCopyBuffer(r.commands.cmd, scene.indirect.buffer, readback.buffer, 1, &regions[0]);
    vkCmdCopyBuffer(r.commands.cmd, scene.stream.buffer, readback.buffer, 1, &regions[1]);
    memoryBarrier(r.commands.cmd, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_HOST_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                  VK_PIPELINE_STAGE_HOST_BIT);
    submitAndWait(r.commands, r.device);
    VkDrawIndexedIndirectCommand command;
    std::memcpy(&command, readback.data, sizeof(command));
    if (command.indexCount > scene.maxTriangles * 3)
      throw Error(ErrorKind::Vulkan, "triangle stream overflow (" + std::to_string(command.indexCount) + " indices)");
    std::vector<uint32_t> stream(command.indexCount);
    if (!stream.empty()) std::memcpy(stream.data(), static_cast<const char*>(readback.data) + sizeof(command), stream.size() * 4);
    for (uint32_t& id : stream) id = fromDeviceId(id, scene.n);
    destroyBuffer(readback, r.device.device);
    r.destroyScene(scene);
    return stream;
  } catch (...) {
    destroyBuffer(readback, r.device.device);
    r.destroyScene(scene);
    throw;
  }
}

Renderer::DrawTimes Renderer::drawTimes(const GeometryImage& image, const RenderMesh& mesh, const Camera& camera,
                                        const RenderOptions& options, int frames) {
  checkOptions(options);
  checkWire(options, impl_->imageWire);
  checkWire(options, impl_->meshWire);
  Impl& r = *impl_;
  r.checkTimestamps(frames);
  ImageScene imageScene;
  MeshScene meshScene;
  VkQueryPool queries = VK_NULL_HANDLE;
  try {
    r.uploadMesh(meshScene, mesh);
    queries = r.createTimestamps(2);
    r.uploadImage(imageScene, image, queries);
    DrawTimes times;
    times.streamGpuMs = r.intervalsMs(queries, 1)[0];
    vkDestroyQueryPool(r.device.device, queries, nullptr);
    queries = VK_NULL_HANDLE;
    const Impl::Pass passes[2] = {
        {imageScene.n, r.imageFill, r.imageWire, [&](VkCommandBuffer cmd) { r.drawImage(cmd, imageScene); }},
        {0, r.meshFill, r.meshWire, [&](VkCommandBuffer cmd) { r.drawMesh(cmd, meshScene); }}};
    r.drawTimes(camera, options, frames, passes, &times.image, &times.mesh);
    r.destroyScene(imageScene);
    r.destroyScene(meshScene);
    return times;
  } catch (...) {
    if (queries) vkDestroyQueryPool(r.device.device, queries, nullptr);
    r.destroyScene(imageScene);
    r.destroyScene(meshScene);
    throw;
  }
}

}  // namespace gim::vk
