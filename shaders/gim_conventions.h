// gim conventions shared by C++ (engine/) and GLSL (shaders/): octant numbering, the diagonal
// bit, the flags layout and the Figure 8 table. Included verbatim by both languages; change a
// value here and both sides change together.
//
// Pixel (x, y) of an N x N geometry image is the sample at parameter (u, v) = (x, y) / (N - 1)
// of the regular grid (before snapping moves it). u grows with x, v grows with y; "counter-
// clockwise" means counter-clockwise in the (u, v) plane with u to the right and v up, which is
// the front-face orientation of the mesh (the parameterization never flips a triangle).
//
// Directions from a sample to its 8 neighbours, and the 8 octants between them (paper Fig. 5:
// octant k here is the paper's n_{k+1}). Octant k is the sector from direction k to direction
// k+1, counter-clockwise:
//
/*
 *            dir 3      dir 2      dir 1
 *           (-1,+1)    ( 0,+1)    (+1,+1)
 *                 \       |       /
 *                  \  o2  |  o1  /
 *                   \     |     /
 *                o3  \    |    /  o0
 *                     \   |   /
 *    dir 4 (-1, 0) ------ s ------ dir 0 (+1, 0)
 *                     /   |   \
 *                o4  /    |    \  o7
 *                   /     |     \
 *                  /  o5  |  o6  \
 *                 /       |       \
 *           (-1,-1)    ( 0,-1)    (+1,-1)
 *            dir 5      dir 6      dir 7
 */
//
// Quad (x, y) is the cell with corners A = (x, y), B = (x+1, y), C = (x+1, y+1), D = (x, y+1),
// corner index 0..3 in that order. Its diagonal bit (flags bit 0 of pixel (x, y); unused on
// the last row and column) picks the split:
//
//      D ------- C         D ------- C
//      |       / |         | \       |
//      |  t1 /   |         |   \ t1  |
//      |   /  t0 |         | t0  \   |
//      | /       |         |       \ |
//      A ------- B         A ------- B
//    bit 0: diagonal A-C   bit 1: diagonal B-D
//    t0 = (A, B, C)        t0 = (A, B, D)
//    t1 = (A, C, D)        t1 = (B, C, D)
//
// Figure 8 (which octant normal a triangle corner uses): a corner of a triangle takes the octant
// whose first direction points at the next corner of the triangle, counter-clockwise. Where the
// triangle covers two octants of a corner (B in A-B-C, D in A-C-D, A in A-B-D, C in B-C-D) this
// picks the one beside the edge to the next corner; the other holds the same normal unless a
// sharp feature runs inside the quad, which the diagonal bit rules out.
//
// A reconstructed triangle is dropped when two of its corners have bit-identical positions
// (degenerate in 3D), by the CPU remesher and the GPU alike.
#ifndef GIM_CONVENTIONS_H
#define GIM_CONVENTIONS_H

#ifdef __cplusplus
#include <cstdint>
namespace gim::conv {
#define GIM_CONST inline constexpr
#define GIM_TABLE(T, name, n) inline constexpr T name[n] = {
#define GIM_TABLE_END }
#define GIM_FN inline constexpr
using uint = uint32_t;
#else
#define GIM_FN
#define GIM_CONST const
#define GIM_TABLE(T, name, n) const T name[n] = T[n](
#define GIM_TABLE_END )
#endif

GIM_CONST uint kOctants = 8u;

// Neighbour direction k as a pixel offset (dx, dy).
GIM_TABLE(int, kDirDx, 8) 1, 1, 0, -1, -1, -1, 0, 1 GIM_TABLE_END;
GIM_TABLE(int, kDirDy, 8) 0, 1, 1, 1, 0, -1, -1, -1 GIM_TABLE_END;

// Quad corner c (A, B, C, D) as a pixel offset from the quad's pixel (x, y).
GIM_TABLE(int, kCornerDx, 4) 0, 1, 1, 0 GIM_TABLE_END;
GIM_TABLE(int, kCornerDy, 4) 0, 0, 1, 1 GIM_TABLE_END;

// Flags image, one uint per pixel.
GIM_CONST uint kFlagDiagonalBD = 1u;      // bit 0: quad (x, y) is split along B-D (else A-C)
GIM_CONST uint kFlagSnapShift = 1u;       // bits 1-2: what the sample snapped to
GIM_CONST uint kFlagSnapMask = 3u;
GIM_CONST uint kSnapNone = 0u;
GIM_CONST uint kSnapCorner = 1u;          // a mesh corner vertex (feature id = vertex index)
GIM_CONST uint kSnapEdge = 2u;            // a sharp mesh edge (feature id = edge index)
GIM_CONST uint kFlagPass2 = 8u;           // bit 3: snapped in the second edge pass
GIM_CONST uint kFlagBoundary = 16u;       // bit 4: sample lies on the square's boundary

// Triangle corner i (0..5: t0 then t1, three corners each, counter-clockwise) of a quad split by
// diagonal bit d, entry [d * 6 + i]: the quad corner (0..3 = A, B, C, D) and the octant to read.
GIM_TABLE(uint, kTriCorner, 12)
  0u, 1u, 2u,  0u, 2u, 3u,   // bit 0: (A, B, C), (A, C, D)
  0u, 1u, 3u,  1u, 2u, 3u    // bit 1: (A, B, D), (B, C, D)
GIM_TABLE_END;
GIM_TABLE(uint, kTriOctant, 12)
  0u, 2u, 5u,  1u, 4u, 6u,
  0u, 3u, 6u,  2u, 4u, 7u
GIM_TABLE_END;

// Vertex id of the triangle stream: (pixel index y * N + x) * 8 + octant.
GIM_CONST uint kOctantBits = 3u;

// The renderer's index-buffer id of vertex (x, y, octant): y, then octant, then x in `xBits`
// (>= 8) bits, x scrambled by the row parity and the octant so that the ids of neighbouring
// vertices spread over a 256-entry direct-mapped vertex cache (lavapipe's) instead of
// colliding. The three functions after it decode it.
GIM_FN uint deviceVertexId(uint x, uint y, uint octant, uint xBits) {
  return (y << (xBits + kOctantBits)) | (octant << xBits) | (x ^ ((y & 1u) << 7) ^ (octant << 4));
}
GIM_FN uint deviceIdY(uint id, uint xBits) { return id >> (xBits + kOctantBits); }
GIM_FN uint deviceIdOctant(uint id, uint xBits) { return (id >> xBits) & (kOctants - 1u); }
GIM_FN uint deviceIdX(uint id, uint xBits) {
  return (id & ((1u << xBits) - 1u)) ^ ((deviceIdY(id, xBits) & 1u) << 7) ^ (deviceIdOctant(id, xBits) << 4);
}

// Level-of-detail atlas (the renderer's images of a chart with a LodChain, gimage/scene.h):
// every level of the chain in one image per kind. Level 0 (n0 x n0) at (0, 0), level l >= 1
// (n_l = ((n0 - 1) >> l) + 1 a side) at x = n0, y = n_1 + ... + n_{l-1}: the coarser levels are
// stacked in one column beside level 0. The device ids of the LOD stream are
// deviceVertexId(atlas x, atlas y, octant, xBits).
GIM_FN uint lodLevelSize(uint n0, uint level) { return ((n0 - 1u) >> level) + 1u; }
GIM_FN uint lodAtlasX(uint n0, uint level) { return level == 0u ? 0u : n0; }
GIM_FN uint lodAtlasY(uint n0, uint level) {
  return level == 0u ? 0u : (level - 1u) + (n0 - 1u) - ((n0 - 1u) >> (level - 1u));
}
// The level of atlas pixel (x, y) of a chain of `levels` levels.
GIM_FN uint lodAtlasLevel(uint x, uint y, uint n0, uint levels) {
  if (x < n0) return 0u;
  uint l = 1u;
  while (l + 1u < levels && y >= lodAtlasY(n0, l + 1u)) ++l;
  return l;
}

#ifdef __cplusplus
}  // namespace gim::conv
#endif
#undef GIM_CONST
#undef GIM_FN
#undef GIM_TABLE
#undef GIM_TABLE_END
#endif
