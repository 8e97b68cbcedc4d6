#version 450
#extension GL_GOOGLE_include_directive : require
// Conventional path: an indexed mesh from vertex buffers, same outputs as image.vert. Texture
// coordinates are the usual ones (0 and 1 at the image's outer edges).
#include "gim_bindings.glsl"
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;

layout(location = 0) out vec3 worldPosition;
layout(location = 1) out vec3 worldNormal;
layout(location = 2) out vec2 texcoord;

void main() {
  worldPosition = toWorld(position);
  worldNormal = normalToWorld(normal);
  texcoord = uv;
  gl_Position = frame.viewProj * vec4(worldPosition, 1.0);
}
