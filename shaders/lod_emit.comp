#version 450
#extension GL_GOOGLE_include_directive : require
// LOD pass 6, one invocation per quad of a tile's level: the device ids of its kept triangles,
// deviceId(atlas pixel of the placed sample, the triangle corner's octant).
#include "gim_bindings.glsl"
#include "lod.glsl"
layout(local_size_x = GIM_GROUP_2D, local_size_y = GIM_GROUP_2D) in;

void main() {
  uint tile, a;
  uvec2 t, local;
  if (!lodQuadOf(gl_GlobalInvocationID.xy, tile, t, a, local)) return;
  uint q = lodQuads(a), q0 = lodQuads(0u);
  uint info = lodQuadInfo[tile * q0 * q0 + local.y * q + local.x];
  uint triangle = lodRowInfo[tile * q0 + local.y] + (info >> 2);
  uvec2 quad = t * q + local;
  uint d = texelFetch(flagsImage, lodAtlas(uvec3(a, quad)), 0).x & kFlagDiagonalBD;
  for (uint tri = 0u; tri < 2u; ++tri) {
    if ((info & (1u << tri)) == 0u) continue;
    uvec3 s[3];
    uint octant[3];
    lodTriangle(t, a, quad, d, tri, s, octant);
    for (uint i = 0u; i < 3u; ++i) lodStream[triangle * 3u + i] = deviceId(uvec2(lodAtlas(s[i])), octant[i]);
    ++triangle;
  }
}
