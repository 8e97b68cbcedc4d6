#version 450
#extension GL_GOOGLE_include_directive : require
// Shading modes shared by both vertex paths. Output is written to an RGBA8 UNORM target as is
// (no sRGB encoding), so read-back bytes are round(255 * colour); the base colour image is
// sampled as UNORM likewise (its bytes are display values, like the output's).
#include "gim_bindings.glsl"
layout(location = 0) in vec3 worldPosition;
layout(location = 1) in vec3 worldNormal;
layout(location = 2) in vec2 texcoord;
layout(location = 0) out vec4 colour;

void main() {
  if (pc.mode == GIM_MODE_WIRE) {
    colour = vec4(0.05, 0.05, 0.05, 1.0);
    return;
  }
  if (pc.mode == GIM_MODE_NORMALS) {
    colour = vec4(normalize(worldNormal) * 0.5 + 0.5, 1.0);
    return;
  }
  vec3 toEye = normalize(frame.eye.xyz - worldPosition);
  vec3 n;
  if (pc.mode == GIM_MODE_FLAT) {
    n = normalize(cross(dFdx(worldPosition), dFdy(worldPosition)));
  } else {
    n = normalize(worldNormal);
  }
  // Two-sided: open surfaces show their back side (and mirrored instances need no flip).
  if (dot(n, toEye) < 0.0) n = -n;
  float diffuse = max(dot(n, normalize(frame.light.xyz)), 0.0);
  vec3 base = pc.baseColorFactor.rgb;
  if ((pc.flags & GIM_DRAW_TEXTURED) != 0u) base *= texture(baseColorImage, texcoord).rgb;
  colour = vec4(base * (frame.light.w + (1.0 - frame.light.w) * diffuse), 1.0);
}
