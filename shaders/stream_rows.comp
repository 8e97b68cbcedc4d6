#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 2, one invocation per quad row: exclusive prefix sum of kept triangles along the row.
#include "gim_bindings.glsl"
#include "stream.glsl"
layout(local_size_x = GIM_GROUP_ROWS) in;

void main() {
  uint q = imageWidth() - 1u;  // quads per row
  uint row = gl_GlobalInvocationID.x;
  if (row >= imageHeight() - 1u) return;
  uint sum = 0u;
  for (uint x = 0u; x < q; ++x) {
    uint mask = quadInfo[row * q + x] & 3u;
    quadInfo[row * q + x] = (sum << 2) | mask;
    sum += bitCount(mask);
  }
  rowInfo[row] = sum;
}
