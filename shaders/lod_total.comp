#version 450
#extension GL_GOOGLE_include_directive : require
// LOD pass 5, a single invocation: row totals -> first triangle of each row, tile by tile
// (row-major), and the indexed indirect draw of the stream.
#include "gim_bindings.glsl"
#include "lod.glsl"
layout(local_size_x = 1) in;

void main() {
  uint q0 = lodQuads(0u), sum = 0u;
  for (uint tile = 0u; tile < lod.tiles * lod.tiles; ++tile) {
    uint q = lodQuads(tileLevel[tile]);
    for (uint y = 0u; y < q; ++y) {
      uint count = lodRowInfo[tile * q0 + y];
      lodRowInfo[tile * q0 + y] = sum;
      sum += count;
    }
  }
  lodDraw.indexCount = 3u * sum;
  lodDraw.instanceCount = 1u;
  lodDraw.firstIndex = 0u;
  lodDraw.vertexOffset = 0;
  lodDraw.firstInstance = 0u;
}
