#version 450
#extension GL_GOOGLE_include_directive : require
// Conventional path: an indexed mesh from vertex buffers, same outputs as image.vert.
#include "gim_bindings.glsl"
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;

layout(location = 0) out vec3 worldPosition;
layout(location = 1) out vec3 worldNormal;

void main() {
  worldPosition = position;
  worldNormal = normal;
  gl_Position = pc.viewProj * vec4(position, 1.0);
}
