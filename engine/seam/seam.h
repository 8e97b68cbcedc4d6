#pragma once
// Seamless square boundary for a disk cut from a closed mesh or one of higher genus (paper §3:
// "a parameterization inside the unit square that respects the relative lengths of cut paths").
//
// The disk's boundary is split at the copies of cut nodes (cut-graph vertices of valence != 2)
// into segments: each cut path appears twice, as a segment and its mate running the other way;
// an input boundary path appears once. Resolution n gives the square's perimeter 4(n-1) grid
// spacings. Every segment gets a whole number of spacings (at least 1) in proportion to its 3D
// length (a loop, input boundary or cut, at least 3; two cut paths between the same two nodes
// at least 2 each, else both are one chord and the welded reconstruction non-manifold; where
// those do not fit, an input boundary loop 3 and the rest 1), its mate the same number (largest
// remainders, ties to the lower segment), so every cut node lands on a border sample. Inside a
// segment vertices are placed by arc length, measured along the lower segment of a pair for
// both. Then:
//  - each square corner not at a vertex splits the boundary edge under it (the four image
//    corners lie on mesh vertices);
//  - every interior edge with both ends on one side of the square is split at its midpoint
//    (no triangle then has all three vertices on one side).
// The first segment starts at uv (0, 0), at the copy of the node with the lowest input index.
#include <cstdint>
#include <utility>
#include <vector>

#include "cut/cut.h"
#include "features/features.h"
#include "mesh/mesh.h"
#include "snap/snap.h"

namespace gim {

struct SeamSegment {
  uint32_t start = 0;      // perimeter position of its first node (grid spacings)
  uint32_t spacings = 0;   // grid spacings it spans
  uint32_t mate = kInvalid;  // the other side of the same cut path, kInvalid on an input boundary
  bool canonical = true;   // positions along a pair are measured along its canonical segment
  // Canonical segments only: input vertices along it in boundary order, and their arc-length
  // fractions (0 at the first, exactly 1 at the last).
  std::vector<uint32_t> path;
  std::vector<double> fraction;
  // A chart border (ChartBorder): its spacings were given, its samples never move, and `path`
  // runs the other way (from the segment's last node to its first) when `reversed`.
  bool prescribed = false;
  bool reversed = false;
};

// One chart of a multi-chart bake (engine/charts): the input is the chart's own mesh, and the
// parts of its boundary shared with other charts are border paths whose grid spacings, nodes and
// arc-length fractions are given, the same for the chart on either side, so that both sample
// each path at bit-identical points.
struct ChartBorderPath {
  std::vector<uint32_t> vertices;   // input vertices along the input boundary, nodes at both ends
  std::vector<double> fraction;     // arc length fractions, 0 at the front, exactly 1 at the back
  uint32_t spacings = 0;            // >= 1
};
struct ChartBorder {
  std::vector<uint8_t> node;        // per input vertex: a cut node whatever its valence
  std::vector<ChartBorderPath> paths;
  // Per input vertex (or empty): the normal to shade with, taken over the faces on this side of
  // the creases in the whole mesh, so that charts meeting at a border that is not a crease get
  // the same normals there.
  std::vector<Vec3> vertexNormal;
};

struct SeamLayout {
  int width = 0, height = 0;        // the grid: n x n, or with `rectangle` the chart's own
  GridShape shape() const { return {width, height}; }
  SurfaceMesh disk;                 // the cut mesh after the splits: what later stages work on
  std::vector<Vec2> boundaryUv;     // per disk vertex: its uv on the square's border (0 inside)
  std::vector<uint32_t> original;   // per disk vertex: the input vertex it copies, kInvalid if new
  std::vector<Vec3> vertexNormal;   // per disk vertex: the uncut input's normal there
  // Interior edges of `disk` that are sharp in the input (vertex pairs), for detectFeatures.
  std::vector<std::pair<uint32_t, uint32_t>> sharpEdges;
  std::vector<SeamSegment> segments;
  // The final boundary counter-clockwise from uv (0,0): perimeter coordinate of each vertex, and
  // for each edge (ring[i] -> ring[i+1]) whether its input edge is sharp.
  std::vector<double> ringCoordinate;
  std::vector<uint8_t> ringSharp;
  std::vector<uint32_t> segmentOf;  // per border position: the segment it lies in
  SeamInfo seams;                   // mate, fixed and ahead; position and aheadSharp: finishSeams
  size_t cornerSplits = 0, sideSplits = 0;
  size_t cutEdges = 0;              // input edges cut (each once; input boundary edges excluded)
  double seamLength = 0;            // their 3D length
};

// `features` are the input's (their sharp edges carry over to the disk). Throws gim::Error:
// (InvalidArgument) for n < 3 or a cut or features of another mesh, (Topology) for a cut mesh that
// is not one disk or whose mates do not pair up, (InvalidArgument) when the 4(n-1) border spacings
// are fewer than the boundary's segments. Deterministic.
// With `border`: every input boundary segment (between nodes, border.node included) must be one of
// its paths, in either direction; those keep their spacings and points, the cut's pairs share
// the rest of the 4(n-1) (InvalidArgument when that does not come out). The border starts at uv
// (0,0) from the node with the lowest input vertex, except for a chart with no cut: from the
// node that puts the four square corners (every n - 1 spacings) on the most convex border points
// (least sum of the chart's interior angles there, pi inside an edge, a reflex one counted 10
// more; ties: the lowest vertex). A square corner on a reflex point folded its corner quad over
// the neighbouring chart's.
// `rectangle` (with `border`, for a chart with no cut): the same 4(n - 1) border spacings on a
// w x h rectangle, w + h = 2n, its width chosen with the start (convexStart in seam.cpp) so that
// the corners land on the chart's most convex border points; layout.width / height say which.
SeamLayout layoutSeams(const SurfaceMesh& input, const Features& features, const CutMesh& cut, int n,
                       const ChartBorder* border = nullptr, bool rectangle = false);

// The 3D point of segment `segment` at offset `along` (grid spacings from its start, clamped to
// [0, spacings]), interpolated on the input edge under it from its lower-index vertex. Mates at
// mirrored offsets (along + along' = spacings) with integer offsets give bit-identical points.
Vec3 seamPoint(const SurfaceMesh& input, const SeamLayout& layout, uint32_t segment, double along);

// `coarse` (square) on an n x n grid, (n - 1) a multiple of (coarse's n - 1): the same disk, uv and cut
// nodes (segment starts and spacings, ring coordinates scaled), the border arrays for n. What a
// level-of-detail chain bakes every level with. Throws gim::Error(InvalidArgument) otherwise.
SeamLayout refineLayout(const SeamLayout& coarse, int n);

// After snapping (grid of the layout's shape): fills seams.position (mates copied from the lower border
// position, so they are bit-identical even when snapping moved them) and seams.aheadSharp.
void finishSeams(const SurfaceMesh& input, const SeamLayout& layout, const SampleGrid& grid, SeamInfo& seams);

}  // namespace gim
