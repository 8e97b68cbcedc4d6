#include "vk/shaders.h"

#include "vk/check.h"

#include "image_vert.spv.h"
#include "lod_border_comp.spv.h"
#include "lod_count_comp.spv.h"
#include "lod_emit_comp.spv.h"
#include "lod_rows_comp.spv.h"
#include "lod_select_comp.spv.h"
#include "lod_total_comp.spv.h"
#include "mesh_vert.spv.h"
#include "shade_frag.spv.h"
#include "stream_count_comp.spv.h"
#include "stream_emit_comp.spv.h"
#include "stream_rows_comp.spv.h"
#include "stream_total_comp.spv.h"

namespace gim::vk {

Spirv spirv(Shader shader) {
  switch (shader) {
    case Shader::StreamCount: return {gim_spv_stream_count_comp, sizeof(gim_spv_stream_count_comp)};
    case Shader::StreamRows: return {gim_spv_stream_rows_comp, sizeof(gim_spv_stream_rows_comp)};
    case Shader::StreamTotal: return {gim_spv_stream_total_comp, sizeof(gim_spv_stream_total_comp)};
    case Shader::StreamEmit: return {gim_spv_stream_emit_comp, sizeof(gim_spv_stream_emit_comp)};
    case Shader::LodSelect: return {gim_spv_lod_select_comp, sizeof(gim_spv_lod_select_comp)};
    case Shader::LodBorder: return {gim_spv_lod_border_comp, sizeof(gim_spv_lod_border_comp)};
    case Shader::LodCount: return {gim_spv_lod_count_comp, sizeof(gim_spv_lod_count_comp)};
    case Shader::LodRows: return {gim_spv_lod_rows_comp, sizeof(gim_spv_lod_rows_comp)};
    case Shader::LodTotal: return {gim_spv_lod_total_comp, sizeof(gim_spv_lod_total_comp)};
    case Shader::LodEmit: return {gim_spv_lod_emit_comp, sizeof(gim_spv_lod_emit_comp)};
    case Shader::ImageVert: return {gim_spv_image_vert, sizeof(gim_spv_image_vert)};
    case Shader::MeshVert: return {gim_spv_mesh_vert, sizeof(gim_spv_mesh_vert)};
    case Shader::ShadeFrag: return {gim_spv_shade_frag, sizeof(gim_spv_shade_frag)};
  }
  return {};
}

OwnedShaderModule createShaderModule(VkDevice device, Shader shader) {
  Spirv code = spirv(shader);
  VkShaderModuleCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
  info.codeSize = code.bytes;
  info.pCode = code.code;
  OwnedShaderModule module;
  VK_CREATE(module, device, vkCreateShaderModule, device, &info, nullptr);
  return module;
}

}  // namespace gim::vk
