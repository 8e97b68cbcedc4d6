// Descriptor set 0 and push constants shared by the compute passes and the image-driven vertex
// shader (engine/vk/renderer.cpp creates the matching layouts; keep the two in step).
#include "gim_conventions.h"

layout(set = 0, binding = 0) uniform sampler2D positionImage;       // RGBA32F, xyz = position
layout(set = 0, binding = 1) uniform sampler2DArray normalImage;    // RGBA32F, layer = octant
layout(set = 0, binding = 2) uniform usampler2D flagsImage;         // R32_UINT, kFlag* bits

layout(push_constant) uniform Push {
  mat4 viewProj;
  vec4 eye;          // xyz: camera position (world)
  vec4 light;        // xyz: direction towards the light (world), w: ambient
  uint n;            // geometry image size
  uint mode;         // kMode* below
  uint idXBits;      // vertex ids of the index buffer, deviceId below
} pc;

// The id of vertex (x, y, octant) in the index buffer (gim_conventions.h deviceVertexId).
uint deviceId(uvec2 p, uint octant) { return deviceVertexId(p.x, p.y, octant, pc.idXBits); }

const uint kModeLit = 0u;
const uint kModeNormals = 1u;
const uint kModeFlat = 2u;
const uint kModeWire = 3u;
