#version 450
#extension GL_GOOGLE_include_directive : require
// LOD pass 1, one invocation per tile: its level, the policy of selectLodLevels
// (engine/lod/lod.h), unless the host gave the levels (lod.given). Inputs:
//   lodBounds[l * T^2 + tile]: the tile's bounding sphere (object space) and error at level l;
//   pc.model: the draw's model matrix (rows); lod.eye: camera position (world);
//   lod.pixels = projScale * viewportHeight / 2 (projScale = cot(fovY / 2)); lod.zNear;
//   lod.scale: the model's largest axis scale; lod.pixelError: the threshold in pixels.
// Level: the coarsest l >= 1 with
//   error * scale / max(|model * centre - eye| - radius * scale, zNear) * pixels <= pixelError,
// else 0. The arithmetic is the CPU's, operation for operation (precise: no fused multiply-add),
// so on a device with IEEE division and square root (lavapipe) the levels are the CPU's.
#include "gim_bindings.glsl"
#include "lod.glsl"
layout(local_size_x = GIM_GROUP_TILES) in;

void main() {
  uint tile = gl_GlobalInvocationID.x;
  uint tiles = lod.tiles * lod.tiles;
  if (tile >= tiles || lod.given != 0u) return;
  uint level = 0u;
  for (uint l = lod.levels - 1u; l >= 1u; --l) {
    LodBound b = lodBounds[l * tiles + tile];
    precise vec3 c;
    for (int r = 0; r < 3; ++r) {
      vec4 m = pc.model[r];
      precise float xy = m.x * b.sphere.x + m.y * b.sphere.y;
      precise float zw = m.z * b.sphere.z + m.w;
      c[r] = xy + zw;
    }
    precise vec3 v = c - lod.eye.xyz;
    precise float len = sqrt((v.x * v.x + v.y * v.y) + v.z * v.z);
    precise float distance = max(len - b.sphere.w * lod.scale, lod.zNear);
    precise float projected = b.error.x * lod.scale / distance * lod.pixels;
    if (projected <= lod.pixelError) {
      level = l;
      break;
    }
  }
  tileLevel[tile] = level;
}
