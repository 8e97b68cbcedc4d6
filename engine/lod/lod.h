#pragma once
// Level of detail for geometry images (docs/lod.md): the tile bounds of a chain, which tile
// borders are the same surface points, the selection policy and the crack-free triangle stream.
// Every function here is the CPU reference of a GPU pass (shaders/lod_*.comp); the renderer's
// read-back must equal it. The tile bounds are computed at bake time (eval/lod_bounds.h).
//
// Levels are numbered from 0 (the chart's image, finest) to L - 1 (coarsest), see
// gimage/scene.h LodChain. A tile at level l holds q_l x q_l quads, q_l = (n_l - 1) / tiles.
//
// Tile lattice: corner (cx, cy), 0 <= cx, cy <= tiles, index cy * (tiles + 1) + cx, is the sample
// (cx q_l, cy q_l) of every level. Edges: horizontal edge (cx, cy) from corner (cx, cy) to
// (cx + 1, cy), index cy * tiles + cx (cx < tiles, cy <= tiles); vertical edge (cx, cy) from
// (cx, cy) to (cx, cy + 1), index tiles (tiles + 1) + cy (tiles + 1) + cx (cx <= tiles, cy < tiles).
//
// Crack-free stream (lodStream), for one level per tile: per group of corners and edges that
// are one surface curve (the same lattice element, or the two sides of a cut seam), the border
// level is the coarsest level of the tiles around it. Tile t at level a emits its quads' two
// triangles (diagonal bit and octants of level a, gim_conventions.h), each corner (x, y, octant)
// placed as:
//  - a lattice corner: the sample of that corner at its corner group's border level m;
//  - on a tile edge whose border level c is coarser than a: collapsed onto the level-c sample of
//    the same edge nearest along it (i / 2^(c - a) rounded, halves down; an end is the corner);
//  - anything else: the level-a sample itself.
// The octant stays the triangle corner's (the normal is read at the placed sample). Triangles
// with two bit-identical corner positions are dropped (as remesh() does). Where two tiles meet at
// different levels the finer side's border vertices so become the coarser side's: after welding
// by position every border edge is shared, without T-junctions.
#include <cstdint>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "gimage/gimage.h"
#include "gimage/scene.h"

namespace gim {

// Tiles per side of a chain (8 x 8 tiles per chart), unless the cut needs more (bake.h).
inline constexpr int kLodTiles = 8;
// The coarsest level a chain goes down to by default.
inline constexpr int kLodMinSize = 9;
// Whether an n x n image can hold a chain: n = 2^k + 1 >= kLodMinSize.
constexpr bool isLodSize(int n) { return n >= kLodMinSize && ((n - 1) & (n - 2)) == 0; }

// Sizes n0, (n0 - 1) / 2 + 1, ... while at least minSize, at most maxLevels of them (0: no
// limit). Only n0 itself when n0 - 1 is not a power of two or n0 < minSize.
std::vector<int> lodLevelSizes(int n0, int maxLevels = 0, int minSize = kLodMinSize);

// The image of level `level` (0: `finest`).
const GeometryImage& lodLevel(const GeometryImage& finest, const LodChain& chain, size_t level);

// Which lattice corners and edges of a chain are the same surface points: group ids (the
// smallest index of the group). Corners on the image border whose samples are bit-identical at
// every level are one group (the copies of a cut node, mates on a seam); a border edge and the
// border edge whose samples are those of its own in reverse order at every level (its seam mate)
// are one group. Everything else is a group of one.
struct LodTopology {
  int tiles = 0;
  std::vector<uint32_t> cornerGroup;  // (tiles + 1)^2
  std::vector<uint32_t> edgeGroup;    // 2 tiles (tiles + 1)
};
LodTopology lodTopology(const GeometryImage& finest, const LodChain& chain);

// Border levels for one level per tile (`tileLevel`: tiles^2, row-major, each < L): per corner
// and edge index, the coarsest level of the tiles around its group (entries of non-representative
// indices hold their group's value too).
struct LodBorderLevels {
  std::vector<uint8_t> corner, edge;
};
LodBorderLevels lodBorderLevels(const LodTopology& topology, std::span<const uint8_t> tileLevel);

// One triangle corner of the stream: the sample (x, y) of `level` and the octant whose normal it
// takes.
struct LodCorner {
  uint32_t level = 0, x = 0, y = 0, octant = 0;
  bool operator==(const LodCorner&) const = default;
};

// The crack-free stream above: 3 corners per kept triangle, tile by tile (row-major), within a
// tile quad by quad (row-major), t0 then t1. Throws gim::Error(InvalidArgument) for a chain that
// does not fit the image (lodProblem), a topology of another chain or tileLevel of another size
// or with a level >= L.
std::vector<LodCorner> lodStream(const GeometryImage& finest, const LodChain& chain, const LodTopology& topology,
                                 std::span<const uint8_t> tileLevel);

// The stream as a mesh (one vertex per corner: its sample's position and octant normal).
RenderMesh lodMesh(const GeometryImage& finest, const LodChain& chain, std::span<const LodCorner> stream);

// The selection policy (shaders/lod_select.comp): for every tile the coarsest level whose
// projected error is at most pixelError pixels,
//   error * scale / max(distance(eye, centre) - radius * scale, zNear) * projScale * viewportHeight / 2,
// centre in world space (model * centre), scale the model matrix's largest axis scale, projScale
// the projection's vertical scale (cot(fovY / 2)). Level 0 when none fits.
struct LodView {
  glm::mat4 model{1.0f};
  glm::vec3 eye{0.0f};
  float projScale = 1.0f;
  float viewportHeight = 512.0f;
  float zNear = 0.01f;
  float pixelError = 1.0f;
};
std::vector<uint8_t> selectLodLevels(const LodChain& chain, const LodView& view);

}  // namespace gim
