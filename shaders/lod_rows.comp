#version 450
#extension GL_GOOGLE_include_directive : require
// LOD pass 4, one invocation per quad row of a tile (rows beyond the tile's level idle):
// exclusive prefix sum of kept triangles along the row, the row's total in lodRowInfo.
#include "gim_bindings.glsl"
#include "lod.glsl"
layout(local_size_x = GIM_GROUP_ROWS) in;

void main() {
  uint q0 = lodQuads(0u);
  uint row = gl_GlobalInvocationID.x;
  if (row >= lod.tiles * lod.tiles * q0) return;
  uint tile = row / q0, y = row % q0, q = lodQuads(tileLevel[tile]);
  if (y >= q) return;
  uint base = tile * q0 * q0 + y * q, sum = 0u;
  for (uint x = 0u; x < q; ++x) {
    uint mask = lodQuadInfo[base + x] & 3u;
    lodQuadInfo[base + x] = (sum << 2) | mask;
    sum += bitCount(mask);
  }
  lodRowInfo[row] = sum;
}
