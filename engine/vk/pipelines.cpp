#include "vk/pipelines.h"

#include "gim_conventions.h"
#include "gim_layout.h"
#include "vk/check.h"
#include "vk/shaders.h"

namespace gim::vk {

namespace {

VkSamplerAddressMode addressMode(TextureWrap wrap) {
  switch (wrap) {
    case TextureWrap::Repeat: return VK_SAMPLER_ADDRESS_MODE_REPEAT;
    case TextureWrap::MirroredRepeat: return VK_SAMPLER_ADDRESS_MODE_MIRRORED_REPEAT;
    case TextureWrap::ClampToEdge: break;
  }
  return VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
}

OwnedSampler createSampler(const Device& device, VkFilter filter, TextureWrap wrapU = TextureWrap::ClampToEdge,
                           TextureWrap wrapV = TextureWrap::ClampToEdge) {
  VkSamplerCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO;
  info.magFilter = filter;
  info.minFilter = filter;
  info.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
  info.addressModeU = addressMode(wrapU);
  info.addressModeV = addressMode(wrapV);
  info.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  OwnedSampler sampler;
  VK_CREATE(sampler, device.device, vkCreateSampler, device.device, &info, nullptr);
  return sampler;
}

OwnedSetLayout createSetLayout(const Device& device, const VkDescriptorSetLayoutBinding* bindings, uint32_t count) {
  VkDescriptorSetLayoutCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
  info.bindingCount = count;
  info.pBindings = bindings;
  OwnedSetLayout layout;
  VK_CREATE(layout, device.device, vkCreateDescriptorSetLayout, device.device, &info, nullptr);
  return layout;
}

void createLayouts(Pipelines& p, const Device& device) {
  p.nearest = createSampler(device, VK_FILTER_NEAREST);
  p.linear = createSampler(device, VK_FILTER_LINEAR);
  for (int u = 0; u < 3; ++u)
    for (int v = 0; v < 3; ++v)
      for (int n = 0; n < 2; ++n)
        p.mesh[u][v][n] = createSampler(device, n ? VK_FILTER_NEAREST : VK_FILTER_LINEAR, TextureWrap(u), TextureWrap(v));

  const VkDescriptorSetLayoutBinding frame{GIM_BINDING_FRAME, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1,
                                           VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
  p.frameLayout = createSetLayout(device, &frame, 1);

  VkDescriptorSetLayoutBinding chart[GIM_CHART_BINDINGS]{};
  for (uint32_t i = 0; i < GIM_CHART_BINDINGS; ++i) {
    chart[i].binding = i;
    chart[i].descriptorType = i < GIM_CHART_IMAGES ? VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    chart[i].descriptorCount = 1;
    chart[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT | VK_SHADER_STAGE_VERTEX_BIT;
  }
  p.chartLayout = createSetLayout(device, chart, GIM_CHART_BINDINGS);

  // The vertex stage reads the image's size (image.vert's texcoord), the fragment stage samples.
  const VkDescriptorSetLayoutBinding color{GIM_BINDING_BASE_COLOR, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1,
                                           VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
  p.colorLayout = createSetLayout(device, &color, 1);

  VkDescriptorSetLayoutBinding lod[GIM_LOD_BINDINGS]{};
  for (uint32_t i = 0; i < GIM_LOD_BINDINGS; ++i)
    lod[i] = {i, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  p.lodLayout = createSetLayout(device, lod, GIM_LOD_BINDINGS);

  VkDescriptorSetLayout sets[4]{};
  sets[GIM_SET_FRAME] = p.frameLayout;
  sets[GIM_SET_CHART] = p.chartLayout;
  sets[GIM_SET_COLOR] = p.colorLayout;
  sets[GIM_SET_LOD] = p.lodLayout;
  const VkPushConstantRange range{kAllStages, 0, sizeof(Push)};
  VkPipelineLayoutCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  info.setLayoutCount = 4;
  info.pSetLayouts = sets;
  info.pushConstantRangeCount = 1;
  info.pPushConstantRanges = &range;
  VK_CREATE(p.layout, device.device, vkCreatePipelineLayout, device.device, &info, nullptr);
}

void createRenderPass(Pipelines& p, const Device& device) {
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
  VK_CREATE(p.renderPass, device.device, vkCreateRenderPass, device.device, &info, nullptr);
}

OwnedPipeline createCompute(const Pipelines& p, const Device& device, Shader shader) {
  const OwnedShaderModule module = createShaderModule(device.device, shader);
  VkComputePipelineCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
  info.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = module;
  info.stage.pName = "main";
  info.layout = p.layout;
  OwnedPipeline pipeline;
  VK_CREATE(pipeline, device.device, vkCreateComputePipelines, device.device, VK_NULL_HANDLE, 1, &info, nullptr);
  return pipeline;
}

OwnedPipeline createGraphics(const Pipelines& p, const Device& device, Shader vertex, bool meshInput, bool wire) {
  const OwnedShaderModule vs = createShaderModule(device.device, vertex);
  const OwnedShaderModule fs = createShaderModule(device.device, Shader::ShadeFrag);
  VkPipelineShaderStageCreateInfo stages[2]{};
  stages[0] = {};
  stages[0].sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
  stages[0].module = vs;
  stages[0].pName = "main";
  stages[1] = stages[0];
  stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
  stages[1].module = fs;

  // shaders/mesh.vert: position, normal, texcoord, one buffer each.
  VkVertexInputBindingDescription vertexBindings[3] = {{0, sizeof(glm::vec3), VK_VERTEX_INPUT_RATE_VERTEX},
                                                       {1, sizeof(glm::vec3), VK_VERTEX_INPUT_RATE_VERTEX},
                                                       {2, sizeof(glm::vec2), VK_VERTEX_INPUT_RATE_VERTEX}};
  VkVertexInputAttributeDescription attributes[3] = {{0, 0, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                     {1, 1, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                     {2, 2, VK_FORMAT_R32G32_SFLOAT, 0}};
  VkPipelineVertexInputStateCreateInfo vertexInput{};
  vertexInput.sType = VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO;
  if (meshInput) {
    vertexInput.vertexBindingDescriptionCount = 3;
    vertexInput.pVertexBindingDescriptions = vertexBindings;
    vertexInput.vertexAttributeDescriptionCount = 3;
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
  // No culling: open surfaces show both sides, and mirrored instances (det < 0, clockwise on
  // screen) need no front-face flip; shade.frag is two-sided.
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
  info.layout = p.layout;
  info.renderPass = p.renderPass;
  OwnedPipeline pipeline;
  VK_CREATE(pipeline, device.device, vkCreateGraphicsPipelines, device.device, VK_NULL_HANDLE, 1, &info, nullptr);
  return pipeline;
}

}  // namespace

void createPipelines(Pipelines& p, const Device& device) {
  createLayouts(p, device);
  createRenderPass(p, device);
  p.streamCount = createCompute(p, device, Shader::StreamCount);
  p.streamRows = createCompute(p, device, Shader::StreamRows);
  p.streamTotal = createCompute(p, device, Shader::StreamTotal);
  p.streamEmit = createCompute(p, device, Shader::StreamEmit);
  p.lodSelect = createCompute(p, device, Shader::LodSelect);
  p.lodBorder = createCompute(p, device, Shader::LodBorder);
  p.lodCount = createCompute(p, device, Shader::LodCount);
  p.lodRows = createCompute(p, device, Shader::LodRows);
  p.lodTotal = createCompute(p, device, Shader::LodTotal);
  p.lodEmit = createCompute(p, device, Shader::LodEmit);
  p.imageFill = createGraphics(p, device, Shader::ImageVert, false, false);
  p.meshFill = createGraphics(p, device, Shader::MeshVert, true, false);
  if (device.fillModeNonSolid) {
    p.imageWire = createGraphics(p, device, Shader::ImageVert, false, true);
    p.meshWire = createGraphics(p, device, Shader::MeshVert, true, true);
  }
}

}  // namespace gim::vk
