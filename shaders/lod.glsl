// Level of detail on the GPU: per draw and frame, the passes below choose a level per tile and
// write the crack-free triangle stream of engine/lod/lod.h (lodStream, its CPU reference; the
// renderer's read-back equals it bit for bit), then the draw is indexed indirect as for a full
// chart. Passes, each reading what the one before wrote (engine/vk/lod_draw.cpp records them):
//   lod_select.comp   per tile: the level (the policy of selectLodLevels), unless given
//   lod_border.comp   per tile: atomicMax of its level into its corners' and edges' groups
//   lod_count.comp    per tile (a few workgroups each, quads strided over the invocations):
//                     each quad's kept triangles
//   lod_rows.comp     per tile, invocations striding over its quad rows: prefix sums along them
//   lod_total.comp    one invocation: row sums -> offsets, tile by tile; the indirect command
//   lod_emit.comp     as lod_count: the vertex ids of each quad's kept triangles
// Images: the chart's atlas (gim_conventions.h lodAtlasX/Y): (level, x, y) lies at atlas pixel
// (lodAtlasX(n0, level) + x, lodAtlasY(n0, level) + y). imageWidth() is n0.
//
// Stream order: tile by tile (row-major, tile (i, j) = index j * tiles + i), within a tile quad
// by quad (row-major), t0 then t1; each corner placed as lod.h says (lodPlace below) with the
// triangle corner's own octant (kTriOctant); a triangle with two bit-identical placed positions
// is dropped.
struct LodBound {
  vec4 sphere;  // xyz centre (object space), w radius
  vec4 error;   // x error (object space), y normal error (degrees)
};

layout(std430, set = GIM_SET_LOD, binding = GIM_LOD_BINDING_PARAMS) readonly buffer LodParams {
  vec4 eye;             // xyz camera position (world)
  float pixels;         // projScale * viewportHeight * 0.5 (computed on the host as selectLodLevels does)
  float zNear;
  float pixelError;
  float scale;          // the model matrix's largest axis scale (host, as selectLodLevels)
  uint levels;          // L
  uint tiles;           // T
  uint given;           // 1: tileLevel was written by the host, no selection
  uint pad;
} lod;
layout(std430, set = GIM_SET_LOD, binding = GIM_LOD_BINDING_BOUNDS) readonly buffer LodBounds { LodBound lodBounds[]; };
layout(std430, set = GIM_SET_LOD, binding = GIM_LOD_BINDING_CORNER_GROUP) readonly buffer CornerGroup { uint cornerGroup[]; };
layout(std430, set = GIM_SET_LOD, binding = GIM_LOD_BINDING_EDGE_GROUP) readonly buffer EdgeGroup { uint edgeGroup[]; };
layout(std430, set = GIM_SET_LOD, binding = GIM_LOD_BINDING_TILE_LEVEL) buffer TileLevel { uint tileLevel[]; };
// (T + 1)^2 corner groups, then 2 T (T + 1) edge groups, indexed by the group's id; zeroed
// before lod_border.comp.
layout(std430, set = GIM_SET_LOD, binding = GIM_LOD_BINDING_BORDER_LEVEL) buffer BorderLevel { uint borderLevel[]; };
// Per tile q0^2 entries (q0 = quads per tile side at level 0), quad (qx, qy) of a tile at
// level a at qy * q_a + qx: (offset in its row << 2) | keep mask (bit t: triangle t kept).
layout(std430, set = GIM_SET_LOD, binding = GIM_LOD_BINDING_QUAD_INFO) buffer LodQuadInfo { uint lodQuadInfo[]; };
// Per tile q0 entries: the row's kept triangles, then (lod_total) the row's first triangle.
layout(std430, set = GIM_SET_LOD, binding = GIM_LOD_BINDING_ROW_INFO) buffer LodRowInfo { uint lodRowInfo[]; };
layout(std430, set = GIM_SET_LOD, binding = GIM_LOD_BINDING_STREAM) buffer LodStream { uint lodStream[]; };
layout(std430, set = GIM_SET_LOD, binding = GIM_LOD_BINDING_INDIRECT) buffer LodIndirect {
  uint indexCount; uint instanceCount; uint firstIndex; int vertexOffset; uint firstInstance;
} lodDraw;

// Quads per tile side at `level`.
uint lodQuads(uint level) { return ((imageWidth() - 1u) >> level) / lod.tiles; }

uint cornerBorder(uint cx, uint cy) { return borderLevel[cornerGroup[cy * (lod.tiles + 1u) + cx]]; }
uint edgeBorder(uint e) { return borderLevel[(lod.tiles + 1u) * (lod.tiles + 1u) + edgeGroup[e]]; }

// (level, x, y) of a lattice corner: its sample at the corner group's border level.
uvec3 lodCorner(uint cx, uint cy) {
  uint m = cornerBorder(cx, cy);
  uint q = lodQuads(m);
  return uvec3(m, cx * q, cy * q);
}

// Where tile (ti, tj) at level a puts its level-a sample p (lod.h, lodStream's place): a lattice
// corner at its border level; on a tile edge of coarser border level c, the nearest level-c
// sample along the edge (halves down, an end is the corner); else the sample itself.
uvec3 lodPlace(uint ti, uint tj, uint a, uvec2 p) {
  uint q = lodQuads(a), T = lod.tiles;
  uint lx = p.x - ti * q, ly = p.y - tj * q;
  bool onX = lx == 0u || lx == q, onY = ly == 0u || ly == q;
  uint cx = ti + lx / q, cy = tj + ly / q;
  if (onX && onY) return lodCorner(cx, cy);
  if (!onX && !onY) return uvec3(a, p);
  uint e = onX ? T * (T + 1u) + tj * (T + 1u) + cx : cy * T + ti;
  uint c = edgeBorder(e);
  if (c <= a) return uvec3(a, p);
  uint along = onX ? ly : lx, r = 1u << (c - a), qc = lodQuads(c);
  uint k = (2u * along + r - 1u) / (2u * r);
  if (k == 0u || k == qc) return onX ? lodCorner(cx, tj + k / qc) : lodCorner(ti + k / qc, cy);
  return onX ? uvec3(c, cx * qc, tj * qc + k) : uvec3(c, ti * qc + k, cy * qc);
}

ivec2 lodAtlas(uvec3 s) { return ivec2(lodAtlasX(imageWidth(), s.x) + s.y, lodAtlasY(imageWidth(), s.x) + s.z); }

// The placed corners A, B, C, D (gim_conventions.h kCornerDx/Dy order) of level-a quad `quad`
// of tile t.
void lodQuadCorners(uvec2 t, uint a, uvec2 quad, out uvec3 s[4]) {
  for (uint c = 0u; c < 4u; ++c) s[c] = lodPlace(t.x, t.y, a, quad + uvec2(kCornerDx[c], kCornerDy[c]));
}
