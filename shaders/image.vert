#version 450
#extension GL_GOOGLE_include_directive : require
// Image-driven vertex pulling: no vertex buffers. The draw is indexed by the triangle stream,
// so gl_VertexIndex is the vertex id (gim_bindings.glsl deviceId) and the fixed-function
// vertex reuse runs this shader once per distinct id.
#include "gim_bindings.glsl"

layout(location = 0) out vec3 worldPosition;
layout(location = 1) out vec3 worldNormal;
layout(location = 2) out vec2 texcoord;

void main() {
  uint id = uint(gl_VertexIndex);
  uint octant = deviceIdOctant(id, pc.idXBits);
  ivec2 p = ivec2(deviceIdX(id, pc.idXBits), deviceIdY(id, pc.idXBits));
  worldPosition = toWorld(samplePosition(p));
  worldNormal = normalToWorld(sampleNormal(p, octant));
  // Pixel (x, y) of a level of n_l samples lies at (x, y) / (n_l - 1) of the chart's domain; the
  // base colour image covers the domain with texel centres at i / (size - 1) (gimage/scene.h
  // Rgba8Image). A chart with a LOD chain is an atlas of its levels (gim_conventions.h
  // lodAtlasX/Y, pc.n = n0, levels in pc.flags); without one, level 0 is the whole image.
  uint levels = max(pc.flags >> GIM_DRAW_LEVELS_SHIFT, 1u);
  uint level = lodAtlasLevel(uint(p.x), uint(p.y), pc.n, levels);
  ivec2 origin = ivec2(lodAtlasX(pc.n, level), lodAtlasY(pc.n, level));
  vec2 domain = vec2(p - origin) / float(lodLevelSize(pc.n, level) - 1u);
  vec2 size = vec2(textureSize(baseColorImage, 0));
  texcoord = (domain * (size - 1.0) + 0.5) / size;
  gl_Position = frame.viewProj * vec4(worldPosition, 1.0);
}
