#pragma once
// The baker: mesh -> sharp features -> parameterization -> grid alignment -> sampling.
// One call per stage, in the order of the paper; bake() runs them all and reports each stage.
// A disk is parameterized as it is; any other single-component mesh (closed, or open with
// several boundary loops or genus) is first cut into a disk (engine/cut) whose boundary is laid
// out seamlessly on the square (engine/seam), and snapping and sampling keep its mates together.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "features/features.h"
#include "gimage/scene.h"
#include "mesh/mesh.h"
#include "param/param.h"
#include "sample/sample.h"
#include "snap/snap.h"

namespace gim {

struct BakeOptions {
  int resolution = 129;               // N x N samples, N >= 3
  double sharpAngleDeg = 30.0;
  bool snap = true;                   // false: the Gu et al. 2002 baseline (regular grid, one normal)
  std::vector<std::pair<uint32_t, uint32_t>> userEdges;  // extra sharp edges (vertex indices)
  ParamOptions param;
  int cutAugmentations = 3;           // cut meshes: at most this many Gu et al. cut extensions (0: none)
  // Level-of-detail chain (gimage/scene.h LodChain): 1 none, K > 1 at most K levels, 0 every level
  // down to lod.h kLodMinSize. Needs resolution = 2^k + 1 >= 9.
  int levels = 1;
  // Experimental (gim bake --rectangles): a multi-chart chart (bakeCharts, no LOD chain) on a
  // w x h rectangle with the 4(n - 1) spacings of its border (seam/seam.h layoutSeams), its
  // corners on the chart's most convex border points, at most a tenth fewer samples than n x n.
  // Measured (docs/charts.md) it folds less and loses PSNR: off by default.
  bool rectangles = false;
  // Multi-chart bakes (bakeCharts): bake the charts a second time at spacings from each chart's
  // measured errors and keep that bake where it errs less and folds no more (bakeCharts). About
  // twice the time.
  bool refineSpacings = true;
  // Multi-chart bakes: where no plan of charts fits the samples asked for, the plan that needs the
  // fewest is baked at what it needs, where that is at most this many (0: never, the error).
  // bakeScene sets it where one chart does not fit its budget either, or folds.
  size_t chartsCeiling = 0;
  std::string source;                 // recorded in the file's metadata
};

// bakeCharts' error where no plan of charts fits the samples asked for (kind InvalidArgument):
// `needed` is what the plan that needs the fewest takes at its coarsest spacing.
struct OverBudget : Error {
  size_t needed;
  OverBudget(const std::string& message, size_t n) : Error(ErrorKind::InvalidArgument, message), needed(n) {}
};

struct StageTime {
  std::string stage;
  double seconds = 0;
};

struct BakeReport {
  size_t vertices = 0, faces = 0;
  size_t sharpEdges = 0, corners = 0, segments = 0;
  size_t splitEdges = 0;              // edges split for the square boundary
  size_t cutEdges = 0;                // input edges cut open (0 for a disk)
  size_t cutPaths = 0;                // cut paths (each with two sides on the border)
  size_t augmentations = 0;           // cut extensions kept (each lowered the stretch)
  double stretchBeforeAugment = 0;    // L2 stretch of the initial cut's parameterization
  SeamInfo seams;                     // cut meshes: the border's seams as sampled (no vertexNormal)
  double seamLength = 0;              // 3D length of the cut edges
  double stretchFloater = 0, stretchFinal = 0;
  size_t flipped = 0;                 // parameter triangles with non-positive area (must be 0)
  SnapStats snap;
  SampleStats sample;
  std::vector<SnapStats> lodSnap;     // snapping of levels 1..L-1 of the chain
  int lodTiles = 0;                   // tiles per side of the chain (0: none)
  std::vector<StageTime> times;
  double totalSeconds() const;
};

// Bytes a bake at resolution n needs at its peak (images and grid), for refusing up front.
size_t estimateBakeBytes(int n);

// Throws gim::Error(InvalidArgument) for n < 3, gim::Error(Resource) when the estimate exceeds
// half the machine's physical memory.
void checkResolution(int n);

// Runs every stage. `progress`, when set, is called after each stage with its name and time.
// `param`, when set, receives the parameterization the image was sampled from (the disk mesh:
// the input cut open and with some edges split, geometry unchanged; its uv): what attribute
// images are sampled with (engine/attrib).
// `lod`, when set and options.levels != 1, receives the chain: every level from the same cut and
// parameterization, snapped and sampled on its own (corners, then the two edge passes), cut
// nodes on the border at samples of a (tiles + 1)^2 grid so that seams match on every level
// (tiles = lod.h kLodTiles, doubled while the cut's segments do not fit), and the tile bounds
// of eval/lod_bounds.h. The image returned is level 0. A chain changes level 0 of a cut mesh
// (its cut nodes sit on that coarser grid), so a chain bake differs from a plain one.
// Throws gim::Error(Topology) for a mesh of several connected components,
// gim::Error(InvalidArgument) for levels != 1 without resolution 2^k + 1 >= 9 or levels < 0.
struct ChartSet;

// One chart of a multi-chart bake.
struct ChartBake {
  GeometryImage image;
  Parameterization param;         // on the chart's own mesh (a disk)
  BakeReport report;
  std::vector<uint32_t> faceOf;   // chart mesh face -> input face
};

// Multi-chart bake of a one-component mesh (engine/charts): charts bounded by its sharp edges,
// each an n x n image, at most `samples` samples in all: the largest total the spacing gives
// (bisected), with each chart's spacing scaled by chartSpacingScales (finer where it bends,
// coarser on flat charts) and each path sampled at the finer of its two charts' spacings. Every
// border path is sampled at the same points by the two charts beside it, so their
// reconstructions meet without cracks or T-junctions. Planar disk charts are flipped to Delaunay
// (flipPlanarChart) and every chart is parameterized with curvature density
// (ParamOptions::curvatureDensity). Every chart is a disk (segmentCharts), so its border is the
// image's border and the total never exceeds `samples`. The charts come from cutCharts with its curved-region steps; where the budget
// cannot afford the charts they make (the spacing comes out more than 1.5 times the ideal
// sqrt(area / samples) and more than 1.5 times the planar-only plan's), from the planar steps
// only (fandisk at 33^2: 55 charts at 7.2 times the ideal spacing, 46 dB; planar-only 41 charts,
// 60 dB). Where neither plan fits the budget, charts are bordered only by edges sharper than 50,
// 70 or 100 degrees, the first that fits (planar steps only): the sharp edges below that stay
// inside their charts and are snapped there, with a node where one meets a chart border (a plate
// whose 8-sided holes made 591 charts needing 11941 samples bakes 118 charts at 65^2). Where none
// of those fits, the sharp edges' charts are merged (mergeCharts) until the budget affords them at
// 1.5 times the uniform spacing (block at 33^2: 37 charts for its 114 faces). In every plan,
// charts smaller than a quarter of a grid cell (slivers between creases, whose 3 x 3 images
// crowd their neighbours' sides into a point) are merged into a neighbour first. The error then
// names the sharp edges' plan, the widest one tried and the merged one. A quad whose diagonal
// joins two border samples that an earlier chart's quad already joins takes its other diagonal
// (two halves of a starved tube spanned the same chord: a non-manifold edge).
// options.resolution and options.levels are not used (no chain). `charts`, when set,
// receives the segmentation. Throws gim::Error like bake(), naming the chart that failed, and
// (InvalidArgument) when the charts need more than `samples` at any spacing (each at least 3 x 3,
// each border path at least one spacing), even merged: the caller then keeps one chart. Unless
// options.chartsCeiling affords the plan that needs the fewest: that plan's spacings are fitted
// to the samples it needs, and it is baked (and refined) at them, over `samples`. Where no plan
// fits, the error is an OverBudget.
// With options.refineSpacings the charts are then baked again at spacings from their measured
// errors. A chart's error against its own surface, integrated over its area, is about E = c / s^2
// for s samples (a grid of spacing h is off a surface of curvature k by about k h^2 / 8, and
// s = area / h^2), so for a fixed total the sum over charts is least with s ~ c^(1/3): spacing
// h' ~ h^(2/3) (E / area)^(-1/6), with h = sqrt(area) / (n - 1) as baked. E is measured with
// evaluate() (20000 surface samples over all charts by area, at least 256 a chart). A chart within
// 1e-7 of the component's bounding-box diagonal (rms; at least float round-off at its distance
// from the origin) is exact and keeps its scale (its border sets its size). The others' new scales
// take their old area-weighted mean, or (a second candidate) 0.6 of it, then are clamped to
// [1/4, 2]; for each the spacings are fitted to the same budget and the charts baked again. The
// candidate with the lowest total E is kept where that is lower than the first bake's and its
// folds (flipped share x area, at the measurement's resolution: 20000 samples see 5e-5 of the
// area) are no more. One chart, or every chart exact: no second bake. Then the charts whose
// folds in the first bake (flipped share x area, against their own surface) cover more than 1e-3
// of their area are split into disks (splitCharts), and the split set is fitted to the budget,
// baked and refined the same way; that bake is kept where it folds less than the one kept so far
// and the component's PSNR (evaluate() over 20000 surface samples of the whole component, not the
// charts' sum of E, which can disagree with it) is at most 0.5 dB lower than that one's.
// `refinement`, when set, receives the totals.
struct SpacingRefinement {
  bool measured = false;          // the first bake was measured
  bool tried = false;             // a second bake was made
  bool kept = false;              // and kept: the charts are not the first bake's
  double before = 0, after = 0;   // sum of E over the charts (model units^4: distance^2 x area)
  double flippedBefore = 0, flippedAfter = 0;  // folded area
  size_t split = 0;               // folded charts split into disks, in the bake kept (0: none)
  double flippedUnsplit = 0;      // with a split: the folded area of the best bake without it
  double unsplit = 0;             // and its sum of E
  double psnrUnsplit = 0, psnrSplit = 0;  // with a split: the component's PSNR without it and with it
  double area = 0;                // the charts' total area
};
std::vector<ChartBake> bakeCharts(const SurfaceMesh& mesh, const BakeOptions& options, size_t samples,
                                  ChartSet* charts = nullptr, SpacingRefinement* refinement = nullptr);
// Every chart's reconstruction (remesh()) in one mesh, in chart order, indices offset.
RenderMesh remeshCharts(const std::vector<ChartBake>& charts);
// n per chart: n - 1 is its perimeter / 4 (assignChartSpacings makes it a multiple of 4).
// Throws gim::Error(Topology) for a chart that is not a disk.
std::vector<int> chartSizes(const ChartSet& charts);

GeometryImage bake(const SurfaceMesh& mesh, const BakeOptions& options, BakeReport* report = nullptr,
                   const std::function<void(const StageTime&)>& progress = {}, Parameterization* param = nullptr,
                   LodChain* lod = nullptr);

}  // namespace gim
