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
#include <vector>

#include "features/features.h"
#include "mesh/mesh.h"
#include "seam/seam.h"

namespace gim {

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
};

// Charts = connected regions of faces across non-sharp edges. Nodes: vertices with a number of
// border edges other than 2 (border edges: between two charts, or on the boundary), corners of
// `features`, and on a closed loop without either its lowest vertex. Deterministic.
// Throws gim::Error(InvalidArgument) for features of another mesh.
// `extraNodes` (empty, or one flag per vertex) adds nodes on the border: where a chart's own cut
// meets its boundary, so that every cut node lands on a sample.
ChartSet segmentCharts(const SurfaceMesh& mesh, const Features& features, const std::vector<uint8_t>& extraNodes = {});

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
struct ChartMesh {
  SurfaceMesh mesh;
  std::vector<uint32_t> vertexOf;  // chart vertex -> mesh vertex
  std::vector<uint32_t> faceOf;    // chart face -> mesh face
  ChartBorder border;
};
ChartMesh extractChart(const SurfaceMesh& mesh, const ChartSet& charts, uint32_t chart);

}  // namespace gim
