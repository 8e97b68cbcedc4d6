#pragma once
// Multi-chart segmentation (issue 9, after Sander et al. 2003 and Carr et al. 2006): a component
// is split into charts, regions of faces bounded by its sharp edges (on a CAD part a chart is then
// one face of the part, and every chart border is a crease). The borders between charts and the
// component's own boundary form border paths between nodes; each path gets one whole number of
// grid spacings that both charts beside it lay out on their square, so the two sample it at the
// same points and the reconstruction is watertight without T-junctions.
//
// Each chart is baked as a square n x n image (engine/bake bakeCharts): the chart's own mesh is
// cut to a disk if it is not one, and its border paths keep the spacings given here. A disk
// chart's perimeter 4(n - 1) is the sum of its paths' spacings, so that sum is a multiple of 4;
// a chart that needs cutting only needs it even (its cut's pairs take the rest, two at a time).
#include <cstdint>
#include <utility>
#include <vector>
#include <vector>

#include "features/features.h"
#include "mesh/mesh.h"
#include "seam/seam.h"

namespace gim {

// Splits edges longer than `maxLength` at their midpoints, longest edge of a triangle first and
// both triangles beside it, until none is or the mesh has `maxFaces` faces: the same surface with
// better-shaped triangles for the charts' parameterizations (long needles make the grid fold).
// Each list of `lists` (vertex pairs) has its split edges replaced by their halves. Deterministic.
SurfaceMesh refineLongEdges(const SurfaceMesh& mesh, double maxLength, size_t maxFaces,
                            const std::vector<std::vector<std::pair<uint32_t, uint32_t>>*>& lists = {});

// Planar regions (bounded by sharp edges, all faces within 0.1 degree of one plane) are cut
// straight where their border turns inward, and then, with no such corner left, a region longer
// than twice its width (and at least `minWidth` wide) in the middle across its principal axis (a
// square image would sample it anisotropically and fold): at the vertex with the largest interior angle over
// 180 + 30 degrees (or over 180 + 1 when the region is not a disk: a round hole), the plane through
// it, along its longer border edge and the region's normal, splits the region's faces (edge
// splits, conforming with the neighbours), one cut per region per round, at most `maxCuts`.
// A square hole's corner or an L-shaped face so becomes convex pieces; a reflex corner mapped
// onto a straight side of the square would fold the grid beside it. `borders` receives the new
// chart borders (vertex pairs on the cut planes: not creases); `edges` (may be null) are mapped
// onto the split mesh. The surface is unchanged.
struct PlanarCuts {
  SurfaceMesh mesh;
  std::vector<std::pair<uint32_t, uint32_t>> borders;
  size_t cuts = 0;
};
PlanarCuts cutPlanarCharts(const SurfaceMesh& mesh, double sharpAngleDeg, size_t maxCuts, double minWidth,
                           std::vector<std::pair<uint32_t, uint32_t>>* edges = nullptr);

struct ChartPath {
  std::vector<uint32_t> vertices;  // mesh vertices in order; a closed loop repeats its node
  std::vector<double> fraction;    // arc-length fractions: 0 at the front, exactly 1 at the back
  double length = 0;
  // The chart of the faces left of the path (each edge vertices[i] -> vertices[i + 1] is a
  // half-edge of a face of chart `left`) and right of it (kInvalid on the mesh's boundary).
  uint32_t left = kInvalid, right = kInvalid;
  uint32_t spacings = 0;           // assignChartSpacings
};

struct ChartSet {
  uint32_t count = 0;
  std::vector<uint32_t> chartOf;   // per face
  std::vector<uint8_t> node;       // per vertex: a node of the border network
  std::vector<ChartPath> paths;    // ordered by their first vertex, then their second
  std::vector<double> area;        // per chart
  std::vector<uint8_t> disk;       // per chart: its faces form a topological disk
  std::vector<uint8_t> crease;     // per edge: sharp (the features'); other borders are not creases
};

// Charts = connected regions of faces across non-sharp edges. Nodes: vertices with a number of
// border edges other than 2 (border edges: between two charts, or on the boundary), corners of
// `features`, and on a closed loop without either its lowest vertex. Deterministic.
// Throws gim::Error(InvalidArgument) for features of another mesh.
// `splitToDisks`: a region that is not a manifold disk (a face with holes, an annulus, a region
// touching itself at a vertex) is split into k regions of the faces nearest to k farthest-point
// seeds (centroid distances across its edges), k = 2, 3, ... until each is a disk (at most 256);
// such a split border is not a crease. A region no k splits stays whole and is cut open by its
// bake. `extraNodes` (empty, or one flag per vertex) adds nodes on the border: where a chart's
// own cut meets its boundary, so that every cut node lands on a sample.
// `borders` (vertex pairs that are edges of the mesh) separate charts like sharp edges do.
ChartSet segmentCharts(const SurfaceMesh& mesh, const Features& features, const std::vector<uint8_t>& extraNodes = {},
                       bool splitToDisks = true, const std::vector<std::pair<uint32_t, uint32_t>>& borders = {});

// Spacings per path: round(length / spacing), at least 1; every chart's total raised to at
// least 8 (a 3 x 3 image) and then to a multiple of 4 (disk charts) or 2 (others), pushed along
// a spanning tree of the chart graph; an odd cycle of the graph or a path on the boundary settles
// the last chart. Throws gim::Error(InvalidArgument) for spacing <= 0, (Topology) when the
// totals cannot be settled.
void assignChartSpacings(ChartSet& charts, double spacing);

// The total spacings of each chart's border paths (a path counts for both of its charts).
std::vector<uint32_t> chartPerimeters(const ChartSet& charts);

// One chart as a mesh of its own: its faces in order, its vertices in mesh order (so an edge's
// lower-index end is the same in both), and the border paths on it with chart vertex indices.
// border.vertexNormal: at each vertex the angle-weighted normal of the faces around it reached
// from the chart's own without crossing a crease (across a border that is not a crease, both
// charts so shade alike).
struct ChartMesh {
  SurfaceMesh mesh;
  std::vector<uint32_t> vertexOf;  // chart vertex -> mesh vertex
  std::vector<uint32_t> faceOf;    // chart face -> mesh face
  ChartBorder border;
};
ChartMesh extractChart(const SurfaceMesh& mesh, const ChartSet& charts, uint32_t chart);

}  // namespace gim
