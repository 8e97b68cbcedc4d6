#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 1, one invocation per quad: which of its two triangles are kept.
#include "gim_bindings.glsl"
#include "stream.glsl"
layout(local_size_x = 8, local_size_y = 8) in;

bool samePosition(ivec2 a, ivec2 b) {
  return floatBitsToUint(texelFetch(positionImage, a, 0).xyz) == floatBitsToUint(texelFetch(positionImage, b, 0).xyz);
}

void main() {
  uint q = pc.n - 1u;
  uvec2 quad = gl_GlobalInvocationID.xy;
  if (quad.x >= q || quad.y >= q) return;
  ivec2 p = ivec2(quad);
  uint d = texelFetch(flagsImage, p, 0).x & kFlagDiagonalBD;
  uint mask = 0u;
  for (uint t = 0u; t < 2u; ++t) {
    ivec2 c[3];
    for (uint i = 0u; i < 3u; ++i) {
      uint corner = kTriCorner[d * 6u + t * 3u + i];
      c[i] = p + ivec2(kCornerDx[corner], kCornerDy[corner]);
    }
    if (!samePosition(c[0], c[1]) && !samePosition(c[1], c[2]) && !samePosition(c[2], c[0])) mask |= 1u << t;
  }
  quadInfo[quad.y * q + quad.x] = mask;
}
