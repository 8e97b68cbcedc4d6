// Descriptor sets and push constants shared by the compute passes and the shaders of both
// vertex paths (gim_layout.h has the numbers; engine/vk/renderer.cpp mirrors the blocks).
#include "gim_conventions.h"
#include "gim_layout.h"

layout(set = GIM_SET_FRAME, binding = GIM_BINDING_FRAME) uniform Frame {
  mat4 viewProj;
  vec4 eye;          // xyz: camera position (world)
  vec4 light;        // xyz: direction towards the light (world), w: ambient
} frame;

layout(set = GIM_SET_CHART, binding = GIM_BINDING_POSITION) uniform sampler2D positionImage;
layout(set = GIM_SET_CHART, binding = GIM_BINDING_NORMAL) uniform sampler2DArray normalImage;
layout(set = GIM_SET_CHART, binding = GIM_BINDING_FLAGS) uniform usampler2D flagsImage;

layout(set = GIM_SET_COLOR, binding = GIM_BINDING_BASE_COLOR) uniform sampler2D baseColorImage;

// 128 bytes: the most every device is required to offer.
layout(push_constant) uniform Push {
  vec4 model[3];         // rows of the model matrix (affine, world = model * (p, 1))
  vec4 normalMatrix[3];  // rows of its inverse transpose (xyz)
  vec4 baseColorFactor;
  uint n;                // geometry image size (0 for a mesh draw)
  uint mode;             // GIM_MODE_*
  uint idXBits;          // vertex ids of the index buffer, deviceId below
  uint flags;            // GIM_DRAW_*
} pc;

// The id of vertex (x, y, octant) in the index buffer (gim_conventions.h deviceVertexId).
uint deviceId(uvec2 p, uint octant) { return deviceVertexId(p.x, p.y, octant, pc.idXBits); }

vec3 toWorld(vec3 p) {
  vec4 q = vec4(p, 1.0);
  return vec3(dot(pc.model[0], q), dot(pc.model[1], q), dot(pc.model[2], q));
}
vec3 normalToWorld(vec3 n) {
  return vec3(dot(pc.normalMatrix[0].xyz, n), dot(pc.normalMatrix[1].xyz, n), dot(pc.normalMatrix[2].xyz, n));
}
