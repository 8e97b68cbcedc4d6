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
  // Pixel (x, y) of a width x height image lies at (x / (width - 1), y / (height - 1)) of the
  // chart's domain; the base colour image covers the domain with texel centres at i / (size - 1)
  // (gimage/scene.h Rgba8Image). A chart with a LOD chain is an atlas of its square levels
  // (gim_conventions.h lodAtlasX/Y, imageWidth() = n0, levels in pc.flags); without one, level 0
  // is the whole image.
  uint levels = max(pc.flags >> GIM_DRAW_LEVELS_SHIFT, 1u);
  vec2 domain;
  if (levels == 1u) {
    domain = vec2(p) / vec2(imageWidth() - 1u, imageHeight() - 1u);
  } else {
    uint n0 = imageWidth();
    uint level = lodAtlasLevel(uint(p.x), uint(p.y), n0, levels);
    ivec2 origin = ivec2(lodAtlasX(n0, level), lodAtlasY(n0, level));
    domain = vec2(p - origin) / float(lodLevelSize(n0, level) - 1u);
  }
  vec2 size = vec2(textureSize(baseColorImage, 0));
  texcoord = (domain * (size - 1.0) + 0.5) / size;
  gl_Position = frame.viewProj * vec4(worldPosition, 1.0);
}
