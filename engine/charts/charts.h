#pragma once
// Multi-chart segmentation (issue 9, after Sander et al. 2003 and Carr et al. 2006): a component
// is split into charts, regions of faces bounded by its sharp edges (on a CAD part a chart is then
// one face of the part, and every chart border is a crease). The borders between charts and the
// component's own boundary form border paths between nodes; each path gets one whole number of
// grid spacings that both charts beside it lay out on their square, so the two sample it at the
// same points and the reconstruction is watertight without T-junctions.
//
// Each chart is a disk (segmentCharts) baked as a square n x n image (engine/bake bakeCharts)
// whose border paths keep the spacings given here: the chart's perimeter 4(n - 1) is the sum of
// its paths' spacings, so that sum is a multiple of 4. (assignChartSpacings also takes charts
// that are not disks, for which an even sum does: a cut would take the rest in pairs.)
#include <cstdint>
#include <functional>
#include <utility>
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

// Regions cut straight into pieces a square image samples well. First, a crease (chain of sharp
// edges) at least 4 x `minWidth` long that ends inside a region is continued to the next sharp
// edge or the boundary along the edges that turn least, by at most its own length: the crease is
// then a chart border. Then, inside each region
// bounded by sharp edges, a patch of faces on one plane (normals within 0.1 degree) at least
// 5 x `minWidth` wide (area >= 16 w^2, 2 area / perimeter >= w) is bordered off from the rest: a
// CAD face blended into its neighbours by fillets becomes a chart of its own, sampled on its
// plane, beside the fillet's. Then, one plane a round, at most `maxCuts`, a planar region (all
// faces within 0.1 degree of one plane) is split by a plane through:
//  - its border vertex with the largest interior angle over 180 + max(30, sharpAngleDeg) degrees
//    (a border that turns by less is no corner: a polygonal round hole's), along its longer
//    border edge and the region's normal (a square hole's corner, an L-shaped face: a reflex
//    corner mapped onto a straight side of the square folds the grid beside it);
//  - else, on a region of at least 64 w^2 whose outer border has more than 4 corners (turns
//    over 45 degrees), the vertex in the middle of a run of border vertices that turns concavely
//    by over 60 degrees in all without turning convexly, between ends at least 4 w apart, across
//    the border there (a round notch, a filleted inner corner, a half hole left by a hole cut:
//    the square put the run and the corners beside it on one side, and its grid folded);
//  - else, for a region with holes, the centre of its longest hole, across the region's principal
//    axis (a face with round holes, split into farthest-point pieces with jagged borders, folded
//    around them);
//  - else, for a region longer than twice its width (and at least `minWidth` wide), the middle of
//    its principal axis, across it (a square image would sample it anisotropically and fold).
// Then curved regions (not planar):
//  - a region with exactly two border loops (a tube: the wall of a cylinder or a hole, a ring) by
//    the plane through its smaller loop's centre whose normal is the region's middle principal
//    axis (3-D, of its vertices): it holds the tube's axis, whether the tube is long or short,
//    and opens it lengthwise into two disks;
//  - a disk region more than 4 times longer than wide (isoperimetric aspect, as segmentCharts
//    reads it) and at least `minWidth` wide, in the middle of its major principal axis, across it
//    (a half cylinder, a fillet strip).
//  A curved region's plane that runs along its faces rather than across them (area-weighted mean
//  |normal . plane normal| over the faces it meets above 0.7) is not used, nor tried again.
// `curved` false leaves out the crease continuations and the curved regions' cuts (planar steps
// only: fewer, larger charts, which a small budget can afford).
// The plane splits the region's faces it crosses (edge splits, conforming with the neighbours).
// `borders` receives the new chart borders (vertex pairs on the cut planes and patch borders: not
// creases); `edges` (may be null) are mapped onto the split mesh. The surface is unchanged.
struct PlanarCuts {
  SurfaceMesh mesh;
  std::vector<std::pair<uint32_t, uint32_t>> borders;
  size_t cuts = 0;
};
PlanarCuts cutCharts(const SurfaceMesh& mesh, double sharpAngleDeg, size_t maxCuts, double minWidth,
                     std::vector<std::pair<uint32_t, uint32_t>>* edges = nullptr, bool curved = true);

struct ChartPath {
  std::vector<uint32_t> vertices;  // mesh vertices in order; a closed loop repeats its node
  std::vector<double> fraction;    // arc-length fractions: 0 at the front, exactly 1 at the back
  double length = 0;
  // The chart of the faces left of the path (each edge vertices[i] -> vertices[i + 1] is a
  // half-edge of a face of chart `left`) and right of it (kInvalid on the mesh's boundary).
  uint32_t left = kInvalid, right = kInvalid;
  double turning = 0;              // the sum of the angles between consecutive edges
  uint32_t spacings = 0;           // assignChartSpacings
};

struct ChartSet {
  uint32_t count = 0;
  std::vector<uint32_t> chartOf;   // per face
  std::vector<uint8_t> node;       // per vertex: a node of the border network
  std::vector<ChartPath> paths;    // ordered by their first vertex, then their second
  std::vector<double> area;        // per chart
  std::vector<uint8_t> disk;       // per chart: its faces form a topological disk
  // Per edge: sharp (the features'; after mergeCharts only on borders). Other borders are not
  // creases.
  std::vector<uint8_t> crease;
};

// Charts = connected regions of faces across non-sharp edges. Nodes: vertices with a number of
// border edges other than 2 (border edges: between two charts, or on the boundary), corners of
// `features`, and on a closed loop without either its lowest vertex. Deterministic.
// Throws gim::Error(InvalidArgument) for features of another mesh.
// `splitToDisks`: every chart ends a disk. A region touching itself at a vertex is halved there
// (grown from two faces of different fans); any other that is not a manifold disk (a face with
// holes, an annulus) is split into k regions of the faces nearest to k farthest-point seeds
// (centroid distances across its edges), k = 2, 3, ... until each is a disk (at most 256), and
// where no k works, halved; each half that is not a disk is split the same way again. Such a split
// border is not a crease. Then a curved disk chart longer than 8 times its width (aspect a from the isoperimetric
// ratio Q = perimeter^2 / (16 area) = (a + 1)^2 / (4 a) of an a x 1 rectangle: a fillet strip,
// walls blended around a part) is split the same way into at least ceil(a / 2) pieces (at most
// 64): a square image would sample it with cells that many times longer than wide, and fold. `extraNodes` (empty, or one flag per vertex) adds nodes on the border: where a sharp
// edge inside a chart meets it (bakeCharts' plans with fewer borders), so that it lands on a
// sample of both charts.
// `borders` (vertex pairs that are edges of the mesh) separate charts like sharp edges do.
ChartSet segmentCharts(const SurfaceMesh& mesh, const Features& features, const std::vector<uint8_t>& extraNodes = {},
                       bool splitToDisks = true, const std::vector<std::pair<uint32_t, uint32_t>>& borders = {});

// The chart set of given labels (chartOf per face, each below `count`): nodes, border paths,
// areas and disk flags as segmentCharts makes them (it calls this), crease = features.sharp.
// Throws gim::Error(InvalidArgument) for labels or features not of this mesh.
ChartSet chartSetOf(const SurfaceMesh& mesh, const Features& features, std::vector<uint32_t> chartOf, uint32_t count,
                    const std::vector<uint8_t>& extraNodes = {});

// Vertices on a chart border (or the mesh's boundary) where an edge of `sharp` (per edge) inside a
// chart ends: nodes (segmentCharts' extraNodes), so that the crease lands on a sample of both
// charts. Throws gim::Error(InvalidArgument) for arrays not of this mesh.
std::vector<uint8_t> innerCreaseNodes(const SurfaceMesh& mesh, const std::vector<uint8_t>& sharp,
                                      const std::vector<uint32_t>& chartOf);

// For budgets that cannot afford one chart per region (MCGIM's merge step, greedy): while
// `fits(charts)` is false (it may assign spacings: the paths' spacings it leaves are read), a
// round of merges: in order of the samples their smallest square image, (perimeter / 4 + 1)^2,
// costs per unit of their area, most first, each chart (of those `candidate` names, when given;
// it sees the set as the round began) not merged yet this round is merged into the neighbour not
// merged yet it shares the most border spacings with (then the longest border; ties: lower
// chart) whose union with it is a disk, at most max(1, charts / 16) merges a round. The sharp
// edges of `features` inside a merged chart are snapped there by its bake: they are no longer
// creases (ChartSet::crease is cleared inside charts), and each end on the border is a node
// (innerCreaseNodes of `inner`, per edge, when given: the sharp edges the bake snaps, where the
// features that border charts are only the sharper ones). Charts are renumbered by first face
// after each round. Stops when `fits` holds or a round merges none. Returns the merges.
// Deterministic. Throws gim::Error(InvalidArgument) for charts or arrays not of this mesh; what
// `fits` throws passes through, with `charts` as the last round left it.
size_t mergeCharts(const SurfaceMesh& mesh, const Features& features, ChartSet& charts,
                   const std::function<bool(ChartSet&)>& fits,
                   const std::function<bool(const ChartSet&, uint32_t)>& candidate = {},
                   const std::vector<uint8_t>& inner = {});

// Each chart of `which` (disks) split into two or more disks: farthest-point pieces grown from its
// faces as segmentCharts splits charts that are not disks (k = 2, 3, ... until each is a disk;
// a chart where no k works is kept). The new borders are not creases unless they run along a
// sharp edge of `features`; a vertex where an edge of `inner` (per edge, or features.sharp when
// empty) inside a chart meets a border is a node, and creases inside a chart are cleared, as
// mergeCharts leaves them. A split chart keeps its number for one piece, the others are numbered
// after the last chart; the other charts keep their numbers.
// Deterministic. Throws gim::Error(InvalidArgument) for charts or arrays not of this mesh, or a
// chart index out of range.
ChartSet splitCharts(const SurfaceMesh& mesh, const Features& features, const ChartSet& charts,
                     const std::vector<uint32_t>& which, const std::vector<uint8_t>& inner = {});

// Per chart, its grid spacing relative to the others', from its curvature: a grid of spacing h
// on a surface of curvature k is off by about k h^2 / 8, so the squared error over the component,
// the sum of area x k^2 h^4 for a fixed total of area / h^2 samples, is least with h ~ k^(-1/3).
// k^2 is the chart's mean of (dihedral angle / distance between face centroids)^2 over its inner
// edges that are not creases; k_mean the component's. A curved chart gets (k_mean / k)^(1/3)
// clamped to [1/2, 1] (never coarser than the uniform spacing: the estimate misses stretch), a
// flat one (k below 1% of k_mean) 2: its grid only has to carry its border. All 1 when every
// chart is flat. Throws gim::Error(InvalidArgument) for charts of another mesh.
std::vector<double> chartSpacingScales(const SurfaceMesh& mesh, const ChartSet& charts);

// Spacings per path: round(length / spacing), at least 1, with spacing the finer of the two
// charts' (spacing x scale; `scales` empty: 1 each); with chordTolerance > 0 also at least one
// per 40 degrees the path turns and enough that its chords stay within chordTolerance of it (an
// arc of length L turning T in m chords: L T / (8 m^2)), at most one per edge; every chart's total raised to at least 8
// (a 3 x 3 image) and then to a multiple of 4 (disk charts) or 2 (others), pushed along a
// spanning tree of the chart graph; an odd cycle of the graph or a path on the boundary settles
// the last chart. Throws gim::Error(InvalidArgument) for spacing <= 0 or a scale count other
// than the charts', (Topology) when the totals cannot be settled.
void assignChartSpacings(ChartSet& charts, double spacing, const std::vector<double>& scales = {}, double chordTolerance = 0);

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

// A planar chart (every face normal within 0.1 degree of the first's) re-triangulated on its own
// vertices by Lawson edge flips to the Delaunay triangulation: an edge whose two opposite angles
// add up to more than pi is flipped when both new triangles keep the orientation. The boundary
// and the edges in `keep` (chart vertex pairs: user edges) are never flipped. CAD tessellations
// of planar faces (fans of needles from the vertices of their holes, cut and split further) so
// get triangles the parameterization can map smoothly: with needles of 0.01 degree a map onto the
// square was thousands of times stretched and its grid folded. Vertices, positions and the face
// count are unchanged, so vertexOf, border and faceOf (then: the input face with that index's
// place in the chart) stay valid. Returns the number of flips; 0 for a chart that is not planar.
size_t flipPlanarChart(ChartMesh& chart, const std::vector<std::pair<uint32_t, uint32_t>>& keep = {});

}  // namespace gim
