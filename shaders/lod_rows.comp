#version 450
#extension GL_GOOGLE_include_directive : require
// LOD pass 4, one workgroup per tile, its invocations striding over the tile's quad rows:
// exclusive prefix sum of kept triangles along each row, the row's total in lodRowInfo.
#include "gim_bindings.glsl"
#include "lod.glsl"
layout(local_size_x = GIM_GROUP_TILES) in;

void main() {
  uint tile = gl_WorkGroupID.x;
  if (tile >= lod.tiles * lod.tiles) return;
  uint q0 = lodQuads(0u), q = lodQuads(tileLevel[tile]);
  for (uint y = gl_LocalInvocationIndex; y < q; y += GIM_GROUP_TILES) {
    uint base = tile * q0 * q0 + y * q, sum = 0u;
    for (uint x = 0u; x < q; ++x) {
      uint mask = lodQuadInfo[base + x] & 3u;
      lodQuadInfo[base + x] = (sum << 2) | mask;
      sum += bitCount(mask);
    }
    lodRowInfo[tile * q0 + y] = sum;
  }
}
