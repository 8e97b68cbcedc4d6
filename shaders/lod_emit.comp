#version 450
#extension GL_GOOGLE_include_directive : require
// LOD pass 6, dispatched and strided as lod_count.comp: the device ids of each quad's kept
// triangles, deviceId(atlas pixel of the placed sample, the triangle corner's octant).
#include "gim_bindings.glsl"
#include "lod.glsl"
layout(local_size_x = GIM_GROUP_TILES) in;

void main() {
  uint tile = gl_WorkGroupID.x, T = lod.tiles;
  if (tile >= T * T) return;
  uvec2 t = uvec2(tile % T, tile / T);
  uint a = tileLevel[tile], q = lodQuads(a), q0 = lodQuads(0u);
  uint stride = GIM_GROUP_TILES * gl_NumWorkGroups.y;
  for (uint k = gl_LocalInvocationIndex + GIM_GROUP_TILES * gl_WorkGroupID.y; k < q * q; k += stride) {
    uint info = lodQuadInfo[tile * q0 * q0 + k];
    if ((info & 3u) == 0u) continue;
    uvec2 local = uvec2(k % q, k / q), quad = t * q + local;
    uint triangle = lodRowInfo[tile * q0 + local.y] + (info >> 2);
    uint d = sampleFlagBits(lodAtlas(uvec3(a, quad))) & kFlagDiagonalBD;
    uvec3 s[4];
    lodQuadCorners(t, a, quad, s);
    for (uint tri = 0u; tri < 2u; ++tri) {
      if ((info & (1u << tri)) == 0u) continue;
      for (uint i = 0u; i < 3u; ++i) {
        uint j = d * 6u + tri * 3u + i;
        lodStream[triangle * 3u + i] = deviceId(uvec2(lodAtlas(s[kTriCorner[j]])), kTriOctant[j]);
      }
      ++triangle;
    }
  }
}
