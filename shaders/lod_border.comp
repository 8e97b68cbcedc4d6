#version 450
#extension GL_GOOGLE_include_directive : require
// LOD pass 2, one invocation per tile: the coarsest level around every corner and edge group
// (lodBorderLevels): the tile's level into the groups of its 4 corners and 4 edges.
#include "gim_bindings.glsl"
#include "lod.glsl"
layout(local_size_x = GIM_GROUP_TILES) in;

void main() {
  uint T = lod.tiles;
  uint tile = gl_GlobalInvocationID.x;
  if (tile >= T * T) return;
  uint i = tile % T, j = tile / T, a = tileLevel[tile];
  uint corners = (T + 1u) * (T + 1u);
  atomicMax(borderLevel[cornerGroup[j * (T + 1u) + i]], a);
  atomicMax(borderLevel[cornerGroup[j * (T + 1u) + i + 1u]], a);
  atomicMax(borderLevel[cornerGroup[(j + 1u) * (T + 1u) + i]], a);
  atomicMax(borderLevel[cornerGroup[(j + 1u) * (T + 1u) + i + 1u]], a);
  atomicMax(borderLevel[corners + edgeGroup[j * T + i]], a);
  atomicMax(borderLevel[corners + edgeGroup[(j + 1u) * T + i]], a);
  atomicMax(borderLevel[corners + edgeGroup[T * (T + 1u) + j * (T + 1u) + i]], a);
  atomicMax(borderLevel[corners + edgeGroup[T * (T + 1u) + j * (T + 1u) + i + 1u]], a);
}
