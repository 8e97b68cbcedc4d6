#version 450
#extension GL_GOOGLE_include_directive : require
// Image-driven vertex pulling: no vertex buffers, gl_VertexIndex indexes the triangle stream.
#include "gim_bindings.glsl"
layout(std430, set = 0, binding = 5) readonly buffer Stream { uint stream[]; };

layout(location = 0) out vec3 worldPosition;
layout(location = 1) out vec3 worldNormal;

void main() {
  uint id = stream[gl_VertexIndex];
  uint pixel = id >> kOctantBits;
  ivec2 p = ivec2(pixel % pc.n, pixel / pc.n);
  worldPosition = texelFetch(positionImage, p, 0).xyz;
  worldNormal = texelFetch(normalImage, ivec3(p, int(id & (kOctants - 1u))), 0).xyz;
  gl_Position = pc.viewProj * vec4(worldPosition, 1.0);
}
