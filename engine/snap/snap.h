#pragma once
// Grid alignment to sharp features (paper §3.1), exactly as the paper orders it:
//  1. corners: each corner moves its closest sample (of the regular grid; Euclidean in uv, ties
//     to the lowest sample index) onto itself; a sample closest to several corners takes the
//     closest one (ties: lowest vertex index); corner samples never move again;
//  2. edge pass 1: for every intersection of a sharp edge with a grid edge (grid edges as
//     displaced by step 1), the closer of the grid edge's two end samples (ties: lower index) is
//     the candidate; each sample keeps its closest intersection (ties: lowest mesh edge); then
//     all candidates move at once, in sample index order, and are marked;
//  3. edge pass 2: the same against the grid after pass 1, but where the closer end sample was
//     marked in pass 1 (or is a corner sample) the other end sample may take the intersection.
// Details the paper leaves open, decided here:
//  - Intersections at a sharp edge's end that is a corner vertex are ignored (corners are step 1's
//    business). Intersections within 1e-12 of an already snapped sample are captured: skipped.
//  - A sharp edge collinear with a grid edge meets it at the two ends of their overlap.
//  - The four image corners never move. Other samples on the square's border move along their
//    side only: they take a corner or an intersection only if it lies on their side (within
//    1e-12; it is then placed exactly on the side), else it is not theirs. A corner whose closest
//    sample may not take it goes to the closest of the four around it that may (a corner just
//    inside the border: its closest border sample lies on the side, the next inner one takes it),
//    and is dropped where none may (one exactly on an image corner too: labelling that sample a
//    corner changed the diagonals beside a cut's node, and the cube's seam came out
//    non-manifold). For a disk this is where a sharp segment reaches the border. A corner that a
//    fixed sample stands on already (a chart border's node where a crease inside the chart ends)
//    is not dropped: SnapStats::cornersAtSamples.
//  - Seams (a disk cut from a closed mesh or one of higher genus, `seam` given): a border sample
//    and its mate move together, the mate by the same distance along its own side in the
//    opposite perimeter direction (the seam runs the other way there), and neither moves if the
//    other is fixed or would fold a quad. The mate takes the corner or sharp edge at its new
//    point if its mesh vertex there has one (else it is moved but unsnapped). Samples listed as
//    fixed (cut nodes, image corners and their mates) never move.
//  - Beyond the paper: a move after which one of the sample's (up to 4) grid quads would not be
//    strictly convex in uv (every corner cross product > 1e-14, so both triangulations keep
//    positive area) is refused: the sample stays, unsnapped and unmarked, counted in refusedFold.
// Cost: O(n^2 + sum over sharp edges of their uv length in grid cells, at least 1).
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "features/features.h"
#include "mesh/mesh.h"

namespace gim {

enum class SnapKind : uint8_t { None = 0, Corner = 1, Edge = 2 };  // values = gim_conventions.h

struct SnapOptions {
  bool corners = true;
  bool pass1 = true;
  bool pass2 = true;  // pass2 requires pass1
  // > 0 (a level-of-detail chain): the lines of a tiles x tiles lattice (x or y a multiple of
  // (n - 1) / tiles) are treated like the square's sides: their samples move only along them
  // and the lattice corners never move, so tile borders are the same curves at every level.
  int tiles = 0;
  // Pass 4 (ours, not the paper's) without tiles: untangleGrid.
  bool untangle = true;
};

struct SnapStats {
  size_t cornersSnapped = 0;
  size_t cornersDropped = 0;     // corners that got no sample: lost it to a closer corner, or
                                 // none of the four around them may take them (a move refused
                                 // for a fold counts in refusedFold instead)
  size_t cornersAtSamples = 0;   // corners that a fixed sample stands on already (a chart
                                 // border's node: a crease inside the chart ends there)
  size_t edgePass1 = 0;
  size_t edgePass2 = 0;
  size_t refusedFold = 0;        // moves refused because a quad would fold
  size_t intersections = 0;      // (point, grid edge) intersections found by pass 1
  size_t mateMoves = 0;          // border samples moved with their mate across a seam
  size_t untangled = 0;          // moves of pass 4 (untangleGrid; a Tutte placement counts
                                 // every free sample)
};

// The seams of a disk cut from a closed mesh (or one of higher genus), as the grid's border sees
// them. Border position p in [0, 2(w-1) + 2(h-1)) numbers the border samples counter-clockwise
// from pixel (0, 0) (borderPixel). The seam module fills it; snapping reads mate and fixed,
// sampling the rest. Every array has one entry per border position except vertexNormal.
struct SeamInfo {
  int width = 0, height = 0;         // the grid these positions number (0: not recorded)
  bool laidOutFor(int w, int h) const { return width == 0 || (width == w && height == h); }
  // The border position on the other side of the seam at the same 3D point, kInvalid for cut
  // nodes (several copies) and samples on an input boundary.
  std::vector<uint32_t> mate;
  std::vector<uint8_t> fixed;        // never moves: cut nodes, image corners and their mates
  // The border position across the seam edge ahead (towards p + 1) at the same 3D point: the
  // mate, or for a cut node the copy at the far end of the mate path; kInvalid on an input
  // boundary.
  std::vector<uint32_t> ahead;
  std::vector<uint8_t> aheadSharp;   // the mesh edge under the seam just ahead is sharp
  std::vector<Vec3> position;        // exact 3D position of each border sample (mates bit-identical)
  std::vector<Vec3> vertexNormal;    // per mesh vertex: normals of the uncut mesh; empty: the mesh's own
};

// A grid of width x height samples (a square n x n one for the paper's single chart). Its cells
// are square in the parameter domain: sample (x, y) of the regular grid sits at
// (x, y) / (max(width, height) - 1), so the domain is [0, extent.x] x [0, extent.y] with
// extent = (width - 1, height - 1) / (max - 1), the unit square for a square grid. A geometry
// image stores uv / extent, in [0,1]^2 (engine/sample).
struct GridShape {
  int width = 0, height = 0;
  static GridShape square(int n) { return {n, n}; }
  int cells() const { return std::max(width, height) - 1; }  // spacings along the longer side
  Vec2 extent() const { return Vec2(width - 1, height - 1) / double(cells()); }
  uint32_t perimeter() const { return 2 * uint32_t(width - 1) + 2 * uint32_t(height - 1); }
  // The perimeter positions of the domain's corners counter-clockwise from (0, 0): k = 0 .. 3.
  uint32_t corner(int k) const {
    const uint32_t w = uint32_t(width - 1), h = uint32_t(height - 1);
    return k == 0 ? 0 : k == 1 ? w : k == 2 ? w + h : 2 * w + h;
  }
  bool isCorner(uint32_t p) const { return p == 0 || p == corner(1) || p == corner(2) || p == corner(3); }
  bool operator==(const GridShape&) const = default;
};

// Border position <-> pixel: p = x on the bottom row, then up the right column, left along the
// top row and down the left column. borderPosition returns kInvalid for an inner pixel.
std::array<int, 2> borderPixel(GridShape shape, uint32_t p);
uint32_t borderPosition(GridShape shape, int x, int y);
// Perimeter coordinate (in grid spacings, 0 at uv (0,0), counter-clockwise) of a point `uv` on
// the side of border pixel (x, y) that its position p belongs to, and back.
double perimeterCoordinate(GridShape shape, int x, int y, Vec2 uv);
Vec2 perimeterPoint(GridShape shape, double coordinate);

struct SampleGrid {
  int width = 0, height = 0;     // sample (x, y) has index y * width + x
  std::vector<Vec2> uv;          // sample positions in the parameter domain
  std::vector<SnapKind> kind;    // what each sample snapped to
  std::vector<uint32_t> feature; // corner: vertex index; edge: edge index; else kInvalid
  std::vector<uint8_t> pass;     // 0 = not moved, 1 = corner, 2 = edge pass 1, 3 = edge pass 2
  SnapStats stats;
  GridShape shape() const { return {width, height}; }
  size_t index(int x, int y) const { return size_t(y) * size_t(width) + size_t(x); }
  Vec2 regular(int x, int y) const { return Vec2(x, y) / double(shape().cells()); }
};

// The regular grid (no snapping): the Gu et al. 2002 baseline.
SampleGrid regularGrid(GridShape shape);
inline SampleGrid regularGrid(int n) { return regularGrid(GridShape::square(n)); }

// Deforms the regular grid. `uv` is the per-vertex parameterization in the grid's domain
// ([0,1]^2 for a square, GridShape::extent for a rectangle). Throws
// gim::Error: a side below 2 or pass2 without pass1 (InvalidArgument), a side over 32768
// (Resource), uv or features not of this mesh (InvalidArgument), non-finite uv (NonFinite).
// Deterministic. With `seam`, also throws gim::Error(InvalidArgument) when its arrays do not have
// one entry per border position or it was laid out for another shape (SeamInfo::width, height).
SampleGrid alignGrid(const SurfaceMesh& mesh, const Features& features, const std::vector<Vec2>& uv,
                     GridShape shape, const SnapOptions& options = {}, const SeamInfo* seam = nullptr);
inline SampleGrid alignGrid(const SurfaceMesh& mesh, const Features& features, const std::vector<Vec2>& uv, int n,
                            const SnapOptions& options = {}, const SeamInfo* seam = nullptr) {
  return alignGrid(mesh, features, uv, GridShape::square(n), options, seam);
}

// Pass 4 (ours, not the paper's). A regular grid mapped through a map far from affine (a face
// with notches mapped onto the square, a fillet beside a snapped crease) folds: grid triangles
// face against the surface, and a quad folds when both its diagonals give such a triangle. On a
// planar mesh without sharp edges inside, the free samples are first placed by Tutte's
// barycentric embedding of the grid on the plane (each the mean of its 4 neighbours, the others
// fixed: no quad folds where the fixed border is convex), kept when every one lands on the mesh
// and fewer triangles fold (counted per quad with its better diagonal). Then each
// free sample (not snapped, not on the square's border) of a folded quad, then each within 1,
// 2, 3 samples of one where a round moved none, moves on the surface when that lowers its quads'
// folds, or raises their smallest triangle without adding one. Tries: towards the mean of its 8
// and of its 4 neighbours (the whole way, half, a quarter), then a compass search in the tangent
// plane. A planar mesh (SurfaceMesh::flatNormal) moves samples on its plane, their uv by point
// location there; a curved one through the faces' affine maps, with area-weighted normals per
// face corner over its wedge (the faces around the vertex between two sharp edges) as the side a
// triangle should face. A move whose uv segment meets a sharp edge is refused: samples never
// cross a crease. May leave quads non-convex in uv. At most 64 rounds. Returns the moves. Throws
// gim::Error(InvalidArgument) when uv or features are not of this mesh. Deterministic.
size_t untangleGrid(const SurfaceMesh& mesh, const Features& features, const std::vector<Vec2>& uv, SampleGrid& grid);

// Quality: the number of (sharp edge, grid edge) intersections farther than `tolerance` from both
// of the grid edge's samples, i.e. sharp crossings the grid will sample incorrectly (0 is the
// paper's ideal). A crossing at a sharp vertex counts once per sharp edge there; a sharp edge
// lying along a grid edge is no crossing.
size_t countUncapturedCrossings(const SurfaceMesh& mesh, const Features& features,
                                const std::vector<Vec2>& uv, const SampleGrid& grid,
                                double tolerance = 1e-9);

}  // namespace gim
