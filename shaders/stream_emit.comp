#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 4, one invocation per quad: writes the vertex ids of its kept triangles.
#include "gim_bindings.glsl"
#include "stream.glsl"
layout(local_size_x = GIM_GROUP_2D, local_size_y = GIM_GROUP_2D) in;

void main() {
  uint w = imageWidth(), q = w - 1u;  // quads per row
  uvec2 quad = gl_GlobalInvocationID.xy;
  if (quad.x >= q || quad.y + 1u >= imageHeight()) return;
  uint info = quadInfo[quad.y * q + quad.x];
  uint triangle = rowInfo[quad.y] + (info >> 2);
  uint d = sampleFlagBits(ivec2(quad)) & kFlagDiagonalBD;
  for (uint t = 0u; t < 2u; ++t) {
    if ((info & (1u << t)) == 0u) continue;
    for (uint i = 0u; i < 3u; ++i) {
      uint k = d * 6u + t * 3u + i;
      uint corner = kTriCorner[k];
      uvec2 p = quad + uvec2(kCornerDx[corner], kCornerDy[corner]);
      uint octant = (firstOctant[p.y * w + p.x] >> (kTriOctant[k] * kOctantBits)) & (kOctants - 1u);
      stream[triangle * 3u + i] = deviceId(p, octant);
    }
    ++triangle;
  }
}
