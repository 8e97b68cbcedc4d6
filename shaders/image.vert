#version 450
#extension GL_GOOGLE_include_directive : require
// Image-driven vertex pulling: no vertex buffers. The draw is indexed by the triangle stream,
// so gl_VertexIndex is the vertex id (gim_bindings.glsl deviceId) and the fixed-function
// vertex reuse runs this shader once per distinct id.
#include "gim_bindings.glsl"

layout(location = 0) out vec3 worldPosition;
layout(location = 1) out vec3 worldNormal;

void main() {
  uint id = uint(gl_VertexIndex);
  uint octant = deviceIdOctant(id, pc.idXBits);
  ivec2 p = ivec2(deviceIdX(id, pc.idXBits), deviceIdY(id, pc.idXBits));
  worldPosition = texelFetch(positionImage, p, 0).xyz;
  worldNormal = texelFetch(normalImage, ivec3(p, int(octant)), 0).xyz;
  gl_Position = pc.viewProj * vec4(worldPosition, 1.0);
}
