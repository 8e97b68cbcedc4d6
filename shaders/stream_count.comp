#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 1, one invocation per pixel: for each octant, the first octant of the pixel with a
// bit-identical normal; and for each quad (pixels off the last row and column), which of its two
// triangles are kept.
#include "gim_bindings.glsl"
#include "stream.glsl"
layout(local_size_x = GIM_GROUP_2D, local_size_y = GIM_GROUP_2D) in;

bool samePosition(ivec2 a, ivec2 b) { return positionKey(a) == positionKey(b); }

void main() {
  uvec2 pixel = gl_GlobalInvocationID.xy;
  uint w = imageWidth(), h = imageHeight();
  if (pixel.x >= w || pixel.y >= h) return;
  ivec2 p = ivec2(pixel);

  firstOctant[pixel.y * w + pixel.x] = firstOctants(p);

  uint q = w - 1u;  // quads per row
  if (pixel.x >= q || pixel.y >= h - 1u) return;
  uint d = sampleFlagBits(p) & kFlagDiagonalBD;
  uint mask = 0u;
  for (uint t = 0u; t < 2u; ++t) {
    ivec2 c[3];
    for (uint i = 0u; i < 3u; ++i) {
      uint corner = kTriCorner[d * 6u + t * 3u + i];
      c[i] = p + ivec2(kCornerDx[corner], kCornerDy[corner]);
    }
    if (!samePosition(c[0], c[1]) && !samePosition(c[1], c[2]) && !samePosition(c[2], c[0])) mask |= 1u << t;
  }
  quadInfo[pixel.y * q + pixel.x] = mask;
}
