#version 450
#extension GL_GOOGLE_include_directive : require
// LOD pass 3: which of each quad's two triangles survive placement (no two bit-identical
// positions). Workgroup (tile, g) of a (T^2, G) dispatch: its invocations take the tile's quads
// k = local index + 64 g, + 64 G, ... (quad (k mod q_a, k / q_a) of the tile's level a). A few
// workgroups per tile rather than one per 8 x 8 quads: on a CPU device (lavapipe) each
// workgroup costs far more than an idle invocation.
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
    uvec2 quad = t * q + uvec2(k % q, k / q);
    uint d = sampleFlagBits(lodAtlas(uvec3(a, quad))) & kFlagDiagonalBD;
    uvec3 s[4];
    lodQuadCorners(t, a, quad, s);
    uvec3 p[4];
    for (uint c = 0u; c < 4u; ++c) p[c] = positionKey(lodAtlas(s[c]));
    uint mask = 0u;
    for (uint tri = 0u; tri < 2u; ++tri) {
      uint i = d * 6u + tri * 3u;
      uvec3 p0 = p[kTriCorner[i]], p1 = p[kTriCorner[i + 1u]], p2 = p[kTriCorner[i + 2u]];
      if (p0 != p1 && p1 != p2 && p0 != p2) mask |= 1u << tri;
    }
    lodQuadInfo[tile * q0 * q0 + k] = mask;
  }
}
