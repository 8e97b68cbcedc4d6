#version 450
#extension GL_GOOGLE_include_directive : require
// Shading modes shared by both vertex paths. Output is written to an RGBA8 UNORM target as is
// (no sRGB encoding), so read-back bytes are round(255 * colour).
#include "gim_bindings.glsl"
layout(location = 0) in vec3 worldPosition;
layout(location = 1) in vec3 worldNormal;
layout(location = 0) out vec4 colour;

void main() {
  if (pc.mode == kModeWire) {
    colour = vec4(0.05, 0.05, 0.05, 1.0);
    return;
  }
  if (pc.mode == kModeNormals) {
    colour = vec4(normalize(worldNormal) * 0.5 + 0.5, 1.0);
    return;
  }
  vec3 toEye = normalize(pc.eye.xyz - worldPosition);
  vec3 n;
  if (pc.mode == kModeFlat) {
    n = normalize(cross(dFdx(worldPosition), dFdy(worldPosition)));
  } else {
    n = normalize(worldNormal);
  }
  // Two-sided: open surfaces show their back side.
  if (dot(n, toEye) < 0.0) n = -n;
  float diffuse = max(dot(n, normalize(pc.light.xyz)), 0.0);
  vec3 base = vec3(0.80, 0.78, 0.74);
  colour = vec4(base * (pc.light.w + (1.0 - pc.light.w) * diffuse), 1.0);
}
