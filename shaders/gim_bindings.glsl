// Descriptor sets and push constants shared by the compute passes and the shaders of both
// vertex paths (gim_layout.h has the numbers; engine/vk/renderer.cpp mirrors the blocks).
#include "gim_conventions.h"
#include "gim_layout.h"
#include "gim_packing.h"

layout(set = GIM_SET_FRAME, binding = GIM_BINDING_FRAME) uniform Frame {
  mat4 viewProj;
  vec4 eye;          // xyz: camera position (world)
  vec4 light;        // xyz: direction towards the light (world), w: ambient
} frame;

// A chart's samples in one of two layouts (engine/vk/uploads.h ChartLayout), told by
// chartTable.info:
//   float32: positionImage RGBA32_UINT (the float bits of xyz), normalImage the 8 octant normals
//            (RGBA32F, layer = octant), sampleImage R32_UINT (the kFlag* bits);
//   compact: positionImage RGBA32_UINT as above or, GIM_TABLE_QUANTIZED, RG32_UINT (qx | qy << 16,
//            qz) in [boxLo, boxHi] (gim_packing.h dequantizeWords); sampleImage RG32_UINT (the
//            gim_packing.h sample word: an index per octant and the flags byte; the sample's first
//            entry in normalCodes), normalCodes octahedral 2x16 codes (gim_packing.h octDecode).
// Positions compare by their stored texels (positionKey): the upload quantizes only where
// distinct float32 positions keep distinct words, so equal keys are bit-identical positions.
layout(set = GIM_SET_CHART, binding = GIM_BINDING_POSITION) uniform usampler2D positionImage;
layout(set = GIM_SET_CHART, binding = GIM_BINDING_NORMAL) uniform sampler2DArray normalImage;
layout(set = GIM_SET_CHART, binding = GIM_BINDING_FLAGS) uniform usampler2D sampleImage;
layout(std430, set = GIM_SET_CHART, binding = GIM_BINDING_CHART_TABLE) readonly buffer ChartTable {
  vec4 boxLo;    // xyz: the position box (GIM_TABLE_QUANTIZED)
  vec4 boxHi;
  uvec4 info;    // x: GIM_TABLE_* bits
  uint normalCodes[];
} chartTable;

layout(set = GIM_SET_COLOR, binding = GIM_BINDING_BASE_COLOR) uniform sampler2D baseColorImage;

// 128 bytes: the most every device is required to offer.
layout(push_constant) uniform Push {
  vec4 model[3];         // rows of the model matrix (affine, world = model * (p, 1))
  vec4 normalMatrix[3];  // rows of its inverse transpose (xyz)
  vec4 baseColorFactor;
  uint size;             // geometry image width | height << 16 (0 for a mesh draw)
  uint mode;             // GIM_MODE_*
  uint idXBits;          // vertex ids of the index buffer, deviceId below
  uint flags;            // GIM_DRAW_*
} pc;

// The geometry image's width and height in samples (a LOD chain's atlas: its square level 0).
uint imageWidth() { return pc.size & 0xffffu; }
uint imageHeight() { return pc.size >> 16; }

// The id of vertex (x, y, octant) in the index buffer (gim_conventions.h deviceVertexId).
uint deviceId(uvec2 p, uint octant) { return deviceVertexId(p.x, p.y, octant, pc.idXBits); }

bool compactSamples() { return (chartTable.info.x & GIM_TABLE_COMPACT) != 0u; }

// The stored position texel of pixel p: equal keys <=> bit-identical float32 positions.
uvec3 positionKey(ivec2 p) { return texelFetch(positionImage, p, 0).xyz; }
vec3 samplePosition(ivec2 p) {
  uvec4 t = texelFetch(positionImage, p, 0);
  if ((chartTable.info.x & GIM_TABLE_QUANTIZED) != 0u) return dequantizeWords(t.x, t.y, chartTable.boxLo.xyz, chartTable.boxHi.xyz);
  return uintBitsToFloat(t.xyz);
}
// gim_conventions.h kFlag* bits of pixel p.
uint sampleFlagBits(ivec2 p) {
  uint w = texelFetch(sampleImage, p, 0).x;
  return compactSamples() ? sampleFlags(w) : w;
}
// Octant k -> the first octant of pixel p with a bit-identical normal, in bits 3k..3k+2.
uint firstOctants(ivec2 p) {
  uint first = 0u;
  if (compactSamples()) {
    uint w = texelFetch(sampleImage, p, 0).x;
    for (uint k = 0u; k < kOctants; ++k) {
      uint j = 0u;
      while (sampleNormalIndex(w, j) != sampleNormalIndex(w, k)) ++j;  // stops at j == k at the latest
      first |= j << (k * kOctantBits);
    }
    return first;
  }
  uvec3 normals[kOctants];
  for (uint k = 0u; k < kOctants; ++k) {
    normals[k] = floatBitsToUint(texelFetch(normalImage, ivec3(p, int(k)), 0).xyz);
    uint j = 0u;
    while (normals[j] != normals[k]) ++j;
    first |= j << (k * kOctantBits);
  }
  return first;
}
vec3 sampleNormal(ivec2 p, uint octant) {
  if (compactSamples()) {
    uvec2 s = texelFetch(sampleImage, p, 0).xy;
    return octDecode(chartTable.normalCodes[s.y + sampleNormalIndex(s.x, octant)]);
  }
  return texelFetch(normalImage, ivec3(p, int(octant)), 0).xyz;
}

vec3 toWorld(vec3 p) {
  vec4 q = vec4(p, 1.0);
  return vec3(dot(pc.model[0], q), dot(pc.model[1], q), dot(pc.model[2], q));
}
vec3 normalToWorld(vec3 n) {
  return vec3(dot(pc.normalMatrix[0].xyz, n), dot(pc.normalMatrix[1].xyz, n), dot(pc.normalMatrix[2].xyz, n));
}
