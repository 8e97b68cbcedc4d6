#version 450
#extension GL_GOOGLE_include_directive : require
// LOD pass 3, one invocation per quad of the finest grid (those beyond their tile's level are
// idle): which of the quad's two triangles survive placement (no two bit-identical positions).
#include "gim_bindings.glsl"
#include "lod.glsl"
layout(local_size_x = GIM_GROUP_2D, local_size_y = GIM_GROUP_2D) in;

bool samePosition(ivec2 a, ivec2 b) {
  return floatBitsToUint(texelFetch(positionImage, a, 0).xyz) == floatBitsToUint(texelFetch(positionImage, b, 0).xyz);
}

void main() {
  uint tile, a;
  uvec2 t, local;
  if (!lodQuadOf(gl_GlobalInvocationID.xy, tile, t, a, local)) return;
  uint q = lodQuads(a), q0 = lodQuads(0u);
  uvec2 quad = t * q + local;
  uint d = texelFetch(flagsImage, lodAtlas(uvec3(a, quad)), 0).x & kFlagDiagonalBD;
  uint mask = 0u;
  for (uint tri = 0u; tri < 2u; ++tri) {
    uvec3 s[3];
    uint octant[3];
    lodTriangle(t, a, quad, d, tri, s, octant);
    ivec2 p0 = lodAtlas(s[0]), p1 = lodAtlas(s[1]), p2 = lodAtlas(s[2]);
    if (!samePosition(p0, p1) && !samePosition(p1, p2) && !samePosition(p0, p2)) mask |= 1u << tri;
  }
  lodQuadInfo[tile * q0 * q0 + local.y * q + local.x] = mask;
}
