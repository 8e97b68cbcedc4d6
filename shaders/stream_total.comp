#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 3, a single invocation: row counts -> row offsets, and the indexed indirect draw.
#include "gim_bindings.glsl"
#include "stream.glsl"
layout(local_size_x = 1) in;

void main() {
  uint sum = 0u;
  for (uint row = 0u; row + 1u < imageHeight(); ++row) {
    uint count = rowInfo[row];
    rowInfo[row] = sum;
    sum += count;
  }
  draw.indexCount = 3u * sum;
  draw.instanceCount = 1u;
  draw.firstIndex = 0u;
  draw.vertexOffset = 0;
  draw.firstInstance = 0u;
}
