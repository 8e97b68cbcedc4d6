#include "bake/bake.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <unistd.h>

#include "core/error.h"
#include "gim_conventions.h"
#include "charts/charts.h"
#include "cut/cut.h"
#include "eval/eval.h"
#include "eval/lod_bounds.h"
#include "lod/lod.h"
#include "remesh/remesh.h"
#include "seam/seam.h"

namespace gim {

namespace {

class Stopwatch {
public:
  Stopwatch(BakeReport& report, const std::function<void(const StageTime&)>& progress)
      : report_(report), progress_(progress) {}
  void lap(const char* stage) {
    const auto now = std::chrono::steady_clock::now();
    StageTime t{stage, std::chrono::duration<double>(now - last_).count()};
    last_ = now;
    report_.times.push_back(t);
    if (progress_) progress_(t);
  }

private:
  BakeReport& report_;
  const std::function<void(const StageTime&)>& progress_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace

double BakeReport::totalSeconds() const {
  double s = 0;
  for (const StageTime& t : times) s += t.seconds;
  return s;
}

size_t estimateBakeBytes(int n) {
  // Image: 12 (position) + 8 (uv) + 96 (8 normals) + 4 (flags) + 4 (feature); grid: 16 (uv) +
  // 1 + 4 + 1; sampling and the file writer hold roughly one more copy of the image.
  const size_t perPixel = 2 * (12 + 8 + 96 + 4 + 4) + 16 + 6;
  return size_t(n) * size_t(n) * perPixel;
}

void checkResolution(int n) {
  if (n < 3) throw Error(ErrorKind::InvalidArgument, "resolution " + std::to_string(n) + " is too small (need N >= 3)");
  const long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGE_SIZE);
  const double physical = pages > 0 && pageSize > 0 ? double(pages) * double(pageSize) : 8e9;
  const double need = double(estimateBakeBytes(n));
  if (need > 0.5 * physical) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "resolution %d needs about %.1f GiB, more than half of this machine's %.1f GiB",
                  n, need / (1 << 30), physical / (1 << 30));
    throw Error(ErrorKind::Resource, buf);
  }
}

namespace {

bool isDisk(const SurfaceMesh& mesh) {
  return mesh.numComponents() == 1 && mesh.boundaryLoops().size() == 1 && mesh.eulerCharacteristic() == 1;
}

// The input vertex off the cut whose incident triangles stretch most (area-weighted L2 stretch of
// the disk's parameterization, Sander et al. 2001); invalid when every vertex is on the cut.
Vertex worstStretchVertex(const SurfaceMesh& input, const CutGraph& graph, const SeamLayout& layout,
                          const Parameterization& param) {
  const SurfaceMesh& disk = param.mesh;
  std::vector<double> sum(input.numVertices(), 0.0), area(input.numVertices(), 0.0);
  for (uint32_t f = 0; f < disk.numFaces(); ++f) {
    const auto v = disk.vertices(Face(f));
    const Vec3 q0 = disk.position(v[0]), q1 = disk.position(v[1]), q2 = disk.position(v[2]);
    const Vec2 p0 = param.uv[v[0].idx], p1 = param.uv[v[1].idx], p2 = param.uv[v[2].idx];
    const double a2 = (p1.x - p0.x) * (p2.y - p0.y) - (p2.x - p0.x) * (p1.y - p0.y);  // twice the uv area
    const double a3 = disk.faceArea(Face(f));
    double l2sq = std::numeric_limits<double>::max();
    if (a2 > 0) {
      const Vec3 ss = (q0 * (p1.y - p2.y) + q1 * (p2.y - p0.y) + q2 * (p0.y - p1.y)) / a2;
      const Vec3 st = (q0 * (p2.x - p1.x) + q1 * (p0.x - p2.x) + q2 * (p1.x - p0.x)) / a2;
      l2sq = 0.5 * (glm::dot(ss, ss) + glm::dot(st, st));
    }
    for (Vertex w : v) {
      const uint32_t o = layout.original[w.idx];
      if (o == kInvalid) continue;
      sum[o] = std::min(std::numeric_limits<double>::max(), sum[o] + a3 * l2sq);
      area[o] += a3;
    }
  }
  std::vector<uint8_t> onCut(input.numVertices(), 0);
  for (uint32_t e = 0; e < input.numEdges(); ++e)
    if (graph.onCut[e] || input.isBoundary(Edge(e)))
      for (int i = 0; i < 2; ++i) onCut[input.toVertex(input.halfedge(Edge(e), i)).idx] = 1;
  Vertex worst;
  double worstStretch = -1;
  for (uint32_t o = 0; o < input.numVertices(); ++o) {
    if (onCut[o] || !(area[o] > 0)) continue;
    const double s = sum[o] / area[o];
    if (s > worstStretch) {
      worstStretch = s;
      worst = Vertex(o);
    }
  }
  return worst;
}

// The sharp features of `mesh` with the bake's options, counted in the report.
Features findFeatures(const SurfaceMesh& mesh, const BakeOptions& options, BakeReport& report) {
  FeatureOptions fo;
  fo.sharpAngleDeg = options.sharpAngleDeg;
  fo.userEdges = options.userEdges;
  Features features = detectFeatures(mesh, fo);
  report.sharpEdges = features.numSharpEdges;
  report.corners = features.corners.size();
  report.segments = features.segments.size();
  return features;
}

// Cut -> seamless square boundary -> interior parameterization -> snapping with mates ->
// sampling with the seam post-process.
GeometryImage bakeCut(const SurfaceMesh& input, const BakeOptions& options, BakeReport& report, Stopwatch& watch,
                      Parameterization* paramOut, LodChain* lod, const ChartBorder* border = nullptr) {
  const Features inputFeatures = findFeatures(input, options, report);
  CutGraph graph = computeCut(input, inputFeatures);
  watch.lap("cut");

  // A chain lays the cut nodes out on the tiles' grid, so that every level has samples there.
  int layoutN = options.resolution;
  const bool rectangle = border && !lod && options.rectangles;
  SeamLayout layout;
  if (lod) {
    for (int tiles = kLodTiles;; tiles *= 2) {
      layoutN = tiles + 1;
      try {
        layout = layoutSeams(input, inputFeatures, cutAlong(input, graph), layoutN, border);
        break;
      } catch (const Error& e) {
        if (e.kind() != ErrorKind::InvalidArgument || 2 * tiles + 1 > options.resolution) throw;
      }
    }
  } else {
    layout = layoutSeams(input, inputFeatures, cutAlong(input, graph), layoutN, border, rectangle);
  }
  Parameterization param = parameterizeWithBoundary(layout.disk, layout.boundaryUv, options.param, layout.shape().extent());
  watch.lap("parameterize");

  report.stretchBeforeAugment = param.stretchFinal;
  // Gu et al. 2002: while it lowers the stretch, extend the cut from its worst-stretched vertex.
  report.augmentations = 0;
  for (int k = 0; k < options.cutAugmentations; ++k) {
    const Vertex worst = worstStretchVertex(input, graph, layout, param);
    if (!worst.valid()) break;
    CutGraph trial = graph;
    if (!augmentCut(input, inputFeatures, trial, worst)) break;
    SeamLayout trialLayout;
    try {
      trialLayout = layoutSeams(input, inputFeatures, cutAlong(input, trial), layoutN, border, rectangle);
    } catch (const Error&) {
      break;  // too many segments for the border at this resolution
    }
    Parameterization trialParam =
        parameterizeWithBoundary(trialLayout.disk, trialLayout.boundaryUv, options.param, trialLayout.shape().extent());
    if (!(trialParam.stretchFinal < param.stretchFinal) || countFlipped(trialParam.mesh, trialParam.uv) != 0) break;
    graph = std::move(trial);
    layout = std::move(trialLayout);
    param = std::move(trialParam);
    ++report.augmentations;
  }
  watch.lap("augment");

  report.cutPaths = 0;
  for (const auto& path : graph.paths)
    if (!path.empty() && !input.isBoundary(path.front())) ++report.cutPaths;
  report.cutEdges = layout.cutEdges;
  report.seamLength = layout.seamLength;
  report.splitEdges = layout.cornerSplits + layout.sideSplits;
  const SurfaceMesh& mesh = param.mesh;
  report.stretchFloater = param.stretchFloater;
  report.stretchFinal = param.stretchFinal;
  report.flipped = countFlipped(mesh, param.uv);

  // The input's sharp edges carry over (edges on the cut become border edges, never sharp).
  FeatureOptions diskOptions;
  diskOptions.sharpAngleDeg = options.sharpAngleDeg;
  diskOptions.userEdges = std::move(layout.sharpEdges);
  const Features features = detectFeatures(mesh, diskOptions);
  watch.lap("features");

  // Level 0 (and each level of a chain): snapping with mates, sampling with the seam post-process.
  SeamLayout level0 = layoutN == options.resolution ? std::move(layout) : refineLayout(layout, options.resolution);
  SeamInfo& seams = level0.seams;
  SnapOptions snapOptions;
  snapOptions.tiles = lod ? layoutN - 1 : 0;  // tile borders: the same curves at every level
  const SampleGrid grid = options.snap ? alignGrid(mesh, features, param.uv, level0.shape(), snapOptions, &seams)
                                       : regularGrid(level0.shape());
  report.snap = grid.stats;
  finishSeams(input, level0, grid, seams);
  watch.lap("snap");

  GeometryImage image = sampleGeometryImage(mesh, features, param.uv, grid, options.snap, &report.sample, &seams);
  report.seams = seams;
  report.seams.vertexNormal.clear();
  watch.lap("sample");
  if (lod) {
    lod->tiles = layoutN - 1;
    const std::vector<int> sizes = lodLevelSizes(options.resolution, options.levels, std::max(kLodMinSize, layoutN));
    for (size_t l = 1; l < sizes.size(); ++l) {
      SeamLayout level = refineLayout(layout, sizes[l]);
      const SampleGrid g = options.snap ? alignGrid(mesh, features, param.uv, sizes[l], snapOptions, &level.seams)
                                        : regularGrid(sizes[l]);
      report.lodSnap.push_back(g.stats);
      finishSeams(input, level, g, level.seams);
      lod->levels.push_back(sampleGeometryImage(mesh, features, param.uv, g, options.snap, nullptr, &level.seams));
    }
    watch.lap("levels");
  }
  report.vertices = mesh.numVertices();
  report.faces = mesh.numFaces();
  if (paramOut) *paramOut = std::move(param);
  return image;
}

}  // namespace

GeometryImage bake(const SurfaceMesh& input, const BakeOptions& options, BakeReport* reportOut,
                   const std::function<void(const StageTime&)>& progress, Parameterization* paramOut, LodChain* lodOut) {
  checkResolution(options.resolution);
  LodChain* lod = options.levels != 1 ? lodOut : nullptr;
  if (options.levels < 0)
    throw Error(ErrorKind::InvalidArgument, "levels " + std::to_string(options.levels) + " is negative");
  if (lod) {
    if (!isLodSize(options.resolution))
      throw Error(ErrorKind::InvalidArgument, "a LOD chain needs resolution 2^k + 1 >= " + std::to_string(kLodMinSize) +
                                                  " (got " + std::to_string(options.resolution) + ")");
    *lod = LodChain{};
  }
  BakeReport report;
  Stopwatch watch(report, progress);
  GeometryImage image;
  if (!isDisk(input)) {
    image = bakeCut(input, options, report, watch, paramOut, lod);
  } else {
    // The parameterization may split edges so that no triangle lies along a side of the square;
    // features are found on the mesh it returns (the splits keep the geometry exactly).
    Parameterization param = parameterizeDisk(input, options.param);
    const SurfaceMesh& mesh = param.mesh;
    report.splitEdges = param.splitEdges;
    report.stretchFloater = param.stretchFloater;
    report.stretchFinal = param.stretchFinal;
    report.flipped = countFlipped(mesh, param.uv);
    watch.lap("parameterize");

    const Features features = findFeatures(mesh, options, report);
    watch.lap("features");

    SnapOptions snapOptions;
    snapOptions.tiles = lod ? kLodTiles : 0;  // tile borders: the same curves at every level
    const auto gridAt = [&](int n) {
      return options.snap ? alignGrid(mesh, features, param.uv, n, snapOptions) : regularGrid(n);
    };
    const SampleGrid grid = gridAt(options.resolution);
    report.snap = grid.stats;
    watch.lap("snap");

    image = sampleGeometryImage(mesh, features, param.uv, grid, options.snap, &report.sample);
    watch.lap("sample");
    if (lod) {
      lod->tiles = kLodTiles;
      const std::vector<int> sizes = lodLevelSizes(options.resolution, options.levels, kLodMinSize);
      for (size_t l = 1; l < sizes.size(); ++l) {
        const SampleGrid g = gridAt(sizes[l]);
        report.lodSnap.push_back(g.stats);
        lod->levels.push_back(sampleGeometryImage(mesh, features, param.uv, g, options.snap));
      }
      watch.lap("levels");
    }
    report.vertices = mesh.numVertices();
    report.faces = mesh.numFaces();
    if (paramOut) *paramOut = std::move(param);
  }
  image.sharpAngleDeg = options.sharpAngleDeg;
  image.snapped = options.snap;
  image.source = options.source;
  if (lod) {
    for (GeometryImage& level : lod->levels) {
      level.sharpAngleDeg = options.sharpAngleDeg;
      level.snapped = options.snap;
      level.source = options.source;
    }
    if (lod->levels.empty()) {
      *lod = LodChain{};
    } else {
      lod->bounds = lodTileBounds(image, *lod);
      report.lodTiles = lod->tiles;
      watch.lap("bounds");
    }
  }
  if (reportOut) *reportOut = std::move(report);
  return image;
}

RenderMesh remeshCharts(const std::vector<ChartBake>& charts) {
  RenderMesh all;
  for (const ChartBake& c : charts) {
    const RenderMesh m = remesh(c.image).mesh;
    const uint32_t base = uint32_t(all.positions.size());
    all.positions.insert(all.positions.end(), m.positions.begin(), m.positions.end());
    all.normals.insert(all.normals.end(), m.normals.begin(), m.normals.end());
    for (uint32_t i : m.indices) all.indices.push_back(base + i);
  }
  return all;
}

std::vector<int> chartSizes(const ChartSet& charts) {
  const std::vector<uint32_t> perimeter = chartPerimeters(charts);
  std::vector<int> n(charts.count);
  for (uint32_t c = 0; c < charts.count; ++c) {
    if (!charts.disk[c]) throw Error(ErrorKind::Topology, "chartSizes: chart " + std::to_string(c) + " is not a disk");
    n[c] = int(perimeter[c] / 4) + 1;
  }
  return n;
}

constexpr size_t kMaxPlanarCuts = 256;
// refineSpacings: a chart whose rms distance to its surface is below this share of the mesh's
// bounding-box diagonal is exact.
constexpr double kExactRms = 1e-7;
// refineSpacings' second candidate: the measured charts' spacings this much finer against the
// exact ones' (fandisk at 65^2: 77.1 dB with 1 alone, 78.0 with 0.6).
constexpr double kRefineFiner = 0.6;
// bakeCharts splits the charts whose folds (flipped share, measured) cover more than this share of
// their area, and keeps that bake where it folds less and the component's PSNR (evaluate(),
// kSplitSamples surface samples, as bakeScene's choice of one chart) is at most kFoldPsnrSlack
// lower.
constexpr double kFoldedChart = 1e-3;
constexpr size_t kSplitSamples = 20000;
constexpr double kFoldPsnrSlack = 0.5;
// Chart border chords stay within this share of the mesh's bounding-box diagonal of the paths
// they stand for, where the budget affords it: 0.3% (block at 65^2: recall 0.982 -> 0.996).
constexpr double kChordTolerance = 0.003;
// bakeCharts keeps the planar-only plan where the full one's spacing is more than this times its.
constexpr double kStarved = 1.5;
// Charts with less area than this times the square of the uniform spacing are merged into a neighbour.
constexpr double kTinyChart = 0.25;
// Where no plan fits the budget, charts are bordered by edges sharper than these (degrees) in turn.
constexpr double kSegmentAngles[] = {50.0, 70.0, 100.0};

namespace {

// A multi-chart layout for a budget: the mesh cut and refined, its charts, and the spacings and
// sizes of the largest total of samples that does not exceed it.
struct ChartPlan {
  SurfaceMesh mesh;
  std::vector<std::pair<uint32_t, uint32_t>> userEdges;
  ChartSet charts;
  std::vector<int> sizes;
  double spacing = 0;
  bool chordFloor = false;  // the border paths keep kChordTolerance (assignChartSpacings)
  std::vector<double> scales;  // per chart: its spacing scale (fitSpacings)
  Features borders;           // the edges that border charts (at the plan's segment angle)
  std::vector<uint8_t> inner;  // per edge: sharp edges the charts' bakes snap, where borders are sharper
};

// The plan's border spacings and chart sizes for the largest total of samples that does not
// exceed `samples`, with per-chart spacing `scales` (assignChartSpacings): the spacing from the
// area, then bracketed and bisected (the total falls as the spacing grows, up to the rounding of
// paths). Border paths get chords within kChordTolerance of the diagonal where the budget affords
// it, else only what the spacing gives. Throws gim::Error(InvalidArgument) when even the coarsest
// spacing needs more samples. `area`: the charts' total.
void fitSpacings(ChartPlan& plan, const std::vector<double>& scales, size_t samples, double area) {
  ChartSet& charts = plan.charts;
  const auto box = plan.mesh.bounds();
  double chordTolerance = kChordTolerance * glm::length(box[1] - box[0]);
  auto totalFor = [&](double spacing) {
    assignChartSpacings(charts, spacing, scales, chordTolerance);
    plan.sizes = chartSizes(charts);
    double total = 0;
    for (int n : plan.sizes) total += double(n) * double(n);
    return total;
  };
  const double budget = double(samples);
  double fits = 0, over = 0, total = 0;
  for (bool first = true;; first = false) {
    fits = over = std::sqrt(area / budget);
    total = totalFor(fits);
    for (int i = 0; i < 60 && total > budget; ++i) over = fits, total = totalFor(fits *= 1.25);
    if (total <= budget || !first) break;
    chordTolerance = 0;
  }
  if (total > budget)
    throw OverBudget("the " + std::to_string(charts.count) + " charts need at least " + std::to_string(size_t(total)) +
                         " samples, more than the " + std::to_string(samples) + " asked for",
                     size_t(total));
  if (over == fits)
    for (int i = 0; i < 60 && totalFor(over) <= budget; ++i) over /= 1.25;
  for (int i = 0; i < 24; ++i) {
    const double mid = std::sqrt(fits * over);
    (totalFor(mid) <= budget ? fits : over) = mid;
  }
  totalFor(fits);
  plan.scales = scales.empty() ? std::vector<double>(charts.count, 1.0) : scales;
  plan.spacing = fits;
  plan.chordFloor = chordTolerance > 0;
}

// Charts smaller than kTinyChart grid cells are merged into a neighbour (mergeCharts); with
// `merge` the charts are then merged until the budget affords them at kStarved times the uniform
// spacing (the last plan bakeCharts tries).
// `segmentAngleDeg` (at least options.sharpAngleDeg): the dihedral angle over which an edge
// borders charts. Where it is larger, the sharp edges below it stay inside their charts (snapped
// there as in a single chart, with their octant normals; ChartSet::crease stays the borders'),
// and where one meets a chart border the border gets a node, so that it lands on a sample of
// both charts. `fit` (where set): the spacings are fitted to that many samples, the charts
// planned for `samples` (bakeCharts over the budget: planned for more samples, the charts would
// be others, and more).
ChartPlan planCharts(const SurfaceMesh& input, const BakeOptions& options, size_t samples, double inputArea, bool curved,
                     double segmentAngleDeg, bool merge = false, size_t fit = 0) {
  ChartPlan plan;
  // Planar faces cut straight at their reflex corners and holes (and with `curved` the curved
  // regions too), then no edge longer than twice the grid spacing the budget gives.
  plan.userEdges = options.userEdges;
  const double spacing0 = std::sqrt(inputArea / double(samples));
  PlanarCuts planar = cutCharts(input, segmentAngleDeg, kMaxPlanarCuts, spacing0, &plan.userEdges, curved);
  plan.mesh = inputArea > 0 ? refineLongEdges(planar.mesh, 2 * spacing0, std::max(planar.mesh.numFaces(), 8 * samples),
                                              {&plan.userEdges, &planar.borders})
                            : std::move(planar.mesh);
  const SurfaceMesh& mesh = plan.mesh;
  FeatureOptions fo;
  fo.sharpAngleDeg = segmentAngleDeg;
  fo.userEdges = plan.userEdges;
  plan.borders = detectFeatures(mesh, fo);
  const Features& borders = plan.borders;
  ChartSet& charts = plan.charts;
  charts = segmentCharts(mesh, borders, {}, true, planar.borders);  // every chart a disk
  std::vector<uint8_t>& inner = plan.inner;  // the sharp edges the charts' bakes snap, where borders are sharper
  if (segmentAngleDeg > options.sharpAngleDeg) {
    fo.sharpAngleDeg = options.sharpAngleDeg;
    inner = detectFeatures(mesh, fo).sharp;
    // A border vertex with a sharp edge inside a chart is a node.
    const std::vector<uint8_t> nodes = innerCreaseNodes(mesh, inner, charts.chartOf);
    if (std::find(nodes.begin(), nodes.end(), 1) != nodes.end())
      charts = segmentCharts(mesh, borders, nodes, true, planar.borders);
  }
  double area = 0;
  for (double a : charts.area) area += a;
  if (!(area > 0)) throw Error(ErrorKind::EmptyMesh, "multi-chart bake: the mesh has no area");
  // Charts far smaller than a grid cell (slivers between creases: their smallest image of 3 x 3
  // samples would crowd their neighbours' sides) are merged into a neighbour.
  // Where the merged charts' spacings cannot be settled, the charts stay as they were.
  const double tiny = kTinyChart * spacing0 * spacing0;
  if (std::any_of(charts.area.begin(), charts.area.end(), [&](double a) { return a < tiny; })) {
    ChartSet merged = charts;
    try {
      mergeCharts(
          mesh, borders, merged,
          [&](ChartSet& set) {
            assignChartSpacings(set, spacing0, chartSpacingScales(mesh, set));
            return std::none_of(set.area.begin(), set.area.end(), [&](double a) { return a < tiny; });
          },
          [&](const ChartSet& set, uint32_t c) { return set.area[c] < tiny; }, inner);
      charts = std::move(merged);
    } catch (const Error&) {
    }
  }
  if (merge) {
    // Charts merged until the budget affords them at kStarved times the uniform spacing.
    const double target = kStarved * std::sqrt(area / double(samples));
    mergeCharts(mesh, borders, charts, [&](ChartSet& set) {
      assignChartSpacings(set, target, chartSpacingScales(mesh, set));
      double total = 0;
      for (int n : chartSizes(set)) total += double(n) * double(n);
      return total <= double(samples);
    }, {}, inner);
  }
  fitSpacings(plan, chartSpacingScales(mesh, charts), fit > 0 ? fit : samples, area);
  return plan;
}

// Two charts whose corner quads span the same two border samples (the two halves of a tube whose
// rims got one spacing each at a starved budget: the round bar at 17^2) would both split them
// along that chord, four triangles on one edge after welding. A quad whose diagonal joins two
// border samples that an earlier chart's quad already joins takes its other diagonal, unless
// that one is taken too. Returns the flips.
size_t separateSharedDiagonals(std::vector<ChartBake>& charts) {
  using Key = std::array<float, 6>;
  const auto keyOf = [](const glm::vec3& p, const glm::vec3& q) {
    const std::array<float, 3> a{p.x, p.y, p.z}, b{q.x, q.y, q.z};
    const auto& [lo, hi] = std::minmax(a, b);
    return Key{lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]};
  };
  std::map<Key, uint32_t> taken;  // diagonal -> chart
  size_t flips = 0;
  for (uint32_t c = 0; c < charts.size(); ++c) {
    GeometryImage& img = charts[c].image;
    const auto border = [&](int x, int y) { return (img.flags[img.index(x, y)] & conv::kFlagBoundary) != 0; };
    const auto at = [&](int x, int y) { return img.position[img.index(x, y)]; };
    for (int y = 0; y + 1 < img.height; ++y)
      for (int x = 0; x + 1 < img.width; ++x) {
        uint32_t& flags = img.flags[img.index(x, y)];
        // The quad's diagonal and its other one: (A, C) and (B, D), swapped for bit B-D.
        std::array<std::array<int, 4>, 2> diagonal{{{x, y, x + 1, y + 1}, {x + 1, y, x, y + 1}}};
        if (flags & conv::kFlagDiagonalBD) std::swap(diagonal[0], diagonal[1]);
        const auto onBorder = [&](const std::array<int, 4>& d) { return border(d[0], d[1]) && border(d[2], d[3]); };
        const auto keyOfDiagonal = [&](const std::array<int, 4>& d) { return keyOf(at(d[0], d[1]), at(d[2], d[3])); };
        if (!onBorder(diagonal[0])) continue;  // a diagonal to an inner sample is this chart's alone
        const Key mine = keyOfDiagonal(diagonal[0]);
        const auto it = taken.find(mine);
        const bool otherOnBorder = onBorder(diagonal[1]);
        if (it == taken.end() || it->second == c || (otherOnBorder && taken.count(keyOfDiagonal(diagonal[1])))) {
          taken.emplace(mine, c);
          continue;
        }
        flags ^= conv::kFlagDiagonalBD;
        ++flips;
        if (otherOnBorder) taken.emplace(keyOfDiagonal(diagonal[1]), c);
      }
  }
  return flips;
}

// Chart bakes by what they are baked from: the chart's faces (of the plan's mesh), its border
// (nodes, paths with their spacings, shading normals) and its size. bakeCut is deterministic, so
// a chart of a later plan with the same key is the same bake: refineSpacings' and
// splitFoldedCharts' candidates bake only the charts they change. Bakes before
// separateSharedDiagonals, which depends on the other charts. With each, its measurements
// (chartErrors) by the flags it was measured with (after separateSharedDiagonals) and the samples.
struct CachedChart {
  ChartBake bake;
  struct Measure {
    std::vector<uint32_t> flags;
    size_t samples = 0;
    double rms = 0, flippedShare = 0;  // rms in model units
  };
  std::vector<Measure> measures;
};
using BakeCache = std::map<std::string, CachedChart>;
std::string bakeKey(const ChartMesh& chart, int size) {
  std::string key;
  const auto put = [&](const void* p, size_t n) { key.append(static_cast<const char*>(p), n); };
  const auto putVector = [&](const auto& v) {
    const size_t n = v.size();
    put(&n, sizeof n);
    if (n > 0) put(v.data(), n * sizeof v[0]);
  };
  put(&size, sizeof size);
  putVector(chart.faceOf);
  putVector(chart.border.node);
  putVector(chart.border.vertexNormal);
  const size_t paths = chart.border.paths.size();
  put(&paths, sizeof paths);
  for (const ChartBorderPath& p : chart.border.paths) {
    putVector(p.vertices);
    putVector(p.fraction);
    put(&p.spacings, sizeof p.spacings);
  }
  return key;
}

// Bakes each chart of the plan at its size (bakeCut on its border; a chart `cache` holds is taken
// from it, and each new one is added), then separates the diagonals two charts would share
// (separateSharedDiagonals). `keys` receives each chart's entry in the cache.
using CacheKeys = std::vector<const std::string*>;
std::vector<ChartBake> bakePlan(const ChartPlan& plan, const BakeOptions& options, BakeCache& cache, CacheKeys& keys) {
  const SurfaceMesh& mesh = plan.mesh;
  const ChartSet& charts = plan.charts;
  const std::vector<std::pair<uint32_t, uint32_t>>& userEdges = plan.userEdges;
  const std::vector<int>& sizes = plan.sizes;
  std::vector<ChartBake> out(charts.count);
  keys.assign(charts.count, nullptr);
  for (uint32_t c = 0; c < charts.count; ++c) {
    ChartMesh chart = extractChart(mesh, charts, c);
    std::string key = bakeKey(chart, sizes[c]);
    if (const auto known = cache.find(key); known != cache.end()) {
      out[c] = known->second.bake;
      keys[c] = &known->first;
      continue;
    }
    BakeOptions bo = options;
    bo.levels = 1;
    bo.param.curvatureDensity = true;
    bo.param.sharpAngleDeg = options.sharpAngleDeg;
    bo.userEdges.clear();
    std::vector<uint32_t> local(mesh.numVertices(), kInvalid);
    for (uint32_t v = 0; v < chart.vertexOf.size(); ++v) local[chart.vertexOf[v]] = v;
    for (auto [a, b] : userEdges)
      if (a < local.size() && b < local.size() && local[a] != kInvalid && local[b] != kInvalid)
        bo.userEdges.push_back({local[a], local[b]});
    flipPlanarChart(chart, bo.userEdges);
    ChartBake& cb = out[c];
    bo.resolution = sizes[c];
    checkResolution(sizes[c]);
    try {
      const std::function<void(const StageTime&)> quiet;
      Stopwatch watch(cb.report, quiet);
      cb.image = bakeCut(chart.mesh, bo, cb.report, watch, &cb.param, nullptr, &chart.border);
    } catch (const Error& e) {
      throw Error(e.kind(), "chart " + std::to_string(c) + " (" + std::to_string(chart.faceOf.size()) + " faces): " + e.what());
    }
    cb.image.sharpAngleDeg = options.sharpAngleDeg;
    cb.image.snapped = options.snap;
    cb.image.source = options.source;
    cb.faceOf = chart.faceOf;
    keys[c] = &cache.emplace(std::move(key), CachedChart{cb, {}}).first->first;
  }
  separateSharedDiagonals(out);
  return out;
}

// The plan's mesh lent to another plan of the same mesh (a candidate bake) and given back
// however that ends.
struct Borrow {
  SurfaceMesh &from, &to;
  Borrow(SurfaceMesh& f, SurfaceMesh& t) : from(f), to(t) { std::swap(from, to); }
  ~Borrow() { std::swap(from, to); }
  Borrow(const Borrow&) = delete;
  Borrow& operator=(const Borrow&) = delete;
};

// A candidate's charts, spacings and sizes (of the same mesh) taken into the plan.
void adoptLayout(ChartPlan& plan, ChartPlan&& candidate) {
  plan.charts = std::move(candidate.charts);
  plan.sizes = std::move(candidate.sizes);
  plan.scales = std::move(candidate.scales);
  plan.spacing = candidate.spacing;
  plan.chordFloor = candidate.chordFloor;
}

double totalArea(const ChartSet& charts) {
  double area = 0;
  for (double a : charts.area) area += a;
  return area;
}

// Each chart against its own surface (evaluate(): 20000 surface samples over all charts by
// area, at least 256 a chart): its squared distance integrated over its area (the mean square of
// the symmetric distances times the chart's area), and the area of its folds (flipped share
// times that area). A chart measured before (the same cache entry, flags and samples) is not
// measured again.
struct ChartErrors {
  std::vector<double> squared, flipped;
  double squaredTotal = 0, flippedArea = 0;
};
ChartErrors chartErrors(const ChartPlan& plan, const std::vector<ChartBake>& charts, BakeCache& cache,
                        const CacheKeys& keys) {
  const double area = totalArea(plan.charts);
  ChartErrors out;
  out.squared.assign(charts.size(), 0.0);
  out.flipped.assign(charts.size(), 0.0);
  for (size_t c = 0; c < charts.size(); ++c) {
    EvalOptions eo;
    eo.sharpAngleDeg = charts[c].image.sharpAngleDeg;
    eo.samplesPerMesh = std::max<size_t>(256, size_t(20000 * plan.charts.area[c] / area));
    std::vector<CachedChart::Measure>& measures = cache.at(*keys[c]).measures;
    const auto known = std::find_if(measures.begin(), measures.end(), [&](const CachedChart::Measure& m) {
      return m.samples == eo.samplesPerMesh && m.flags == charts[c].image.flags;
    });
    CachedChart::Measure m;
    if (known != measures.end()) {
      m = *known;
    } else {
      const EvalResult e = evaluate(charts[c].param.mesh, remesh(charts[c].image).mesh, eo);
      m = {charts[c].image.flags, eo.samplesPerMesh, e.rms * e.diagonal, e.flippedShare};
      measures.push_back(m);
    }
    out.squared[c] = m.rms * m.rms * plan.charts.area[c];
    out.squaredTotal += out.squared[c];
    out.flipped[c] = m.flippedShare * plan.charts.area[c];
    out.flippedArea += out.flipped[c];
  }
  return out;
}

// bakeCharts' second bake (options.refineSpacings; its comment has the rule): `plan` and `out`
// become the refined ones where that is kept. `first` (when set) receives the measurement of the
// bake given (empty where none was made: one chart, or not measurable).
SpacingRefinement refineSpacings(ChartPlan& plan, const BakeOptions& options, size_t samples, std::vector<ChartBake>& out,
                                 BakeCache& cache, CacheKeys& keys, ChartErrors* first = nullptr) {
  SpacingRefinement result;
  const ChartSet& charts = plan.charts;
  if (charts.count < 2) return result;
  ChartErrors before;
  try {
    before = chartErrors(plan, out, cache, keys);
  } catch (const Error& e) {
    if (e.kind() == ErrorKind::Resource) throw;
    return result;  // not measurable (a reconstruction without area): the first bake stands
  }
  if (first) *first = before;
  result.measured = true;
  result.before = result.after = before.squaredTotal;
  result.flippedBefore = result.flippedAfter = before.flippedArea;
  // A chart off its surface by less than kExactRms of the component's bounding-box diagonal (rms)
  // is exact (a planar face on its plane: float round-off): its border sets its size.
  // Positions are float32 in model space, so far from the origin round-off grows with the
  // coordinates rather than the diagonal: the larger of the two.
  const auto box = plan.mesh.bounds();
  const double reach = std::max(glm::length(box[0]), glm::length(box[1]));
  const double exact = std::max(kExactRms * glm::length(box[1] - box[0]),
                                double(std::numeric_limits<float>::epsilon()) * reach);
  const double area = totalArea(charts);
  result.area = area;
  const std::vector<double> old = plan.scales;  // as the plan was fitted
  std::vector<double> target(charts.count, 0.0);
  double sumOld = 0, sumNew = 0;
  for (uint32_t c = 0; c < charts.count; ++c) {
    const double a = charts.area[c], e = before.squared[c];
    if (!(a > 0) || !(e > exact * exact * a)) continue;
    const double h = std::sqrt(a / (double(out[c].image.width - 1) * double(out[c].image.height - 1)));  // per cell
    target[c] = std::pow(h, 2.0 / 3.0) * std::pow(e / a, -1.0 / 6.0);
    sumOld += a * old[c];
    sumNew += a * target[c];
  }
  if (!(sumNew > 0)) return result;
  // Two candidates: the measured charts' scales at their old mean, and at kRefineFiner of it
  // (the exact charts, at their old scales, then give more of their samples to the others).
  for (const double finer : {1.0, kRefineFiner}) {
    std::vector<double> scales = old;
    for (uint32_t c = 0; c < charts.count; ++c)
      if (target[c] > 0) scales[c] = std::clamp(finer * target[c] * sumOld / sumNew, 0.25, 2.0);
    // The same charts (after a kept candidate, with its path spacings, which fitSpacings assigns
    // anew), the plan's mesh borrowed for the bake and given back however it ends.
    ChartPlan refined;
    refined.charts = charts;
    refined.userEdges = plan.userEdges;
    std::vector<ChartBake> again;
    CacheKeys againKeys;
    ChartErrors after;
    try {
      const Borrow borrow(plan.mesh, refined.mesh);
      fitSpacings(refined, scales, samples, area);
      again = bakePlan(refined, options, cache, againKeys);
      after = chartErrors(refined, again, cache, againKeys);
    } catch (const Error& e) {
      // A chart that does not bake at its new size (a solver failure, a cut that needs more
      // border samples): that candidate is dropped. Out of memory is not retried.
      if (e.kind() == ErrorKind::Resource) throw;
      again.clear();
    }
    if (again.empty()) continue;
    // Kept: lower than the first bake's error and any kept candidate's, and no more folded area.
    const bool better = after.squaredTotal < (result.kept ? result.after : before.squaredTotal) &&
                        after.flippedArea <= before.flippedArea;
    if (!result.tried || (!result.kept && after.squaredTotal < result.after)) {  // reported when none is kept
      result.after = after.squaredTotal;
      result.flippedAfter = after.flippedArea;
    }
    result.tried = true;
    if (better) {
      result.kept = true;
      result.after = after.squaredTotal;
      result.flippedAfter = after.flippedArea;
      adoptLayout(plan, std::move(refined));
      out = std::move(again);
      keys = std::move(againKeys);
    }
  }
  return result;
}

// The sum of E and the folded area of the bake a refinement leaves standing.
std::pair<double, double> standing(const SpacingRefinement& r) {
  return r.kept ? std::pair{r.after, r.flippedAfter} : std::pair{r.before, r.flippedBefore};
}

// bakeCharts' split of folded charts (options.refineSpacings; its comment has the rule). `first`
// measured the first bake, on `plan`'s chart set (the refinement changes only spacings);
// `result` is the refinement that stands, which the split bake replaces where it is kept.
void splitFoldedCharts(ChartPlan& plan, const BakeOptions& options, size_t samples, const ChartErrors& first,
                       std::vector<ChartBake>& out, BakeCache& cache, CacheKeys& keys, SpacingRefinement& result) {
  const ChartSet& charts = plan.charts;
  if (first.flipped.size() != charts.count) return;
  std::vector<uint32_t> folded;
  for (uint32_t c = 0; c < charts.count; ++c)
    if (first.flipped[c] > kFoldedChart * charts.area[c]) folded.push_back(c);
  if (folded.empty()) return;
  const double area = totalArea(charts);
  const auto [error, flipped] = standing(result);
  ChartPlan split;
  split.userEdges = plan.userEdges;
  split.borders = plan.borders;
  split.inner = plan.inner;
  std::vector<ChartBake> again;
  CacheKeys againKeys;
  SpacingRefinement refined;
  try {
    split.charts = splitCharts(plan.mesh, plan.borders, charts, folded, plan.inner);
    if (split.charts.count == charts.count) return;  // none could be split into disks
    const Borrow borrow(plan.mesh, split.mesh);
    fitSpacings(split, chartSpacingScales(split.mesh, split.charts), samples, area);
    again = bakePlan(split, options, cache, againKeys);
    refined = refineSpacings(split, options, samples, again, cache, againKeys);
  } catch (const Error& e) {
    // A piece that does not bake, or charts the budget cannot afford: the split is dropped.
    if (e.kind() == ErrorKind::Resource) throw;
    return;
  }
  if (!refined.measured) return;
  const auto [splitError, splitFlipped] = standing(refined);
  if (!(splitFlipped < flipped)) return;
  // The error by the component's own measure: the charts' sum of E can disagree with it (the angle
  // block at 129^2: +2.1 dB by the charts, 86.4 -> 88.1 dB PSNR by the component).
  // Both above kExactPsnrDb are exact (float round-off apart): a tie.
  EvalOptions eo;
  eo.sharpAngleDeg = options.sharpAngleDeg;
  eo.samplesPerMesh = kSplitSamples;
  double psnr = 0, splitPsnr = 0;
  try {
    psnr = evaluate(plan.mesh, remeshCharts(out), eo).psnr;
    splitPsnr = evaluate(plan.mesh, remeshCharts(again), eo).psnr;
  } catch (const Error& e) {
    if (e.kind() == ErrorKind::Resource) throw;
    return;  // not measurable: the split is dropped
  }
  if (!(std::min(splitPsnr, kExactPsnrDb) >= std::min(psnr, kExactPsnrDb) - kFoldPsnrSlack)) return;
  result.tried = result.kept = true;
  result.after = splitError;
  result.flippedAfter = splitFlipped;
  result.split = 0;  // the folded charts that were split (splitCharts keeps a chart no k makes disks)
  std::vector<uint8_t> changed(charts.count, 0);
  for (uint32_t f = 0; f < split.charts.chartOf.size(); ++f)
    if (split.charts.chartOf[f] != charts.chartOf[f]) changed[charts.chartOf[f]] = 1;
  for (uint8_t c : changed) result.split += c;
  result.flippedUnsplit = flipped;
  result.unsplit = error;
  result.psnrUnsplit = psnr;
  result.psnrSplit = splitPsnr;
  adoptLayout(plan, std::move(split));
  out = std::move(again);
  keys = std::move(againKeys);
}

}  // namespace

std::vector<ChartBake> bakeCharts(const SurfaceMesh& input, const BakeOptions& options, size_t samples,
                                  ChartSet* chartsOut, SpacingRefinement* refinement) {
  if (samples < 9) throw Error(ErrorKind::InvalidArgument, "multi-chart bake: " + std::to_string(samples) + " samples is below 9");
  if (input.numComponents() != 1)
    throw Error(ErrorKind::Topology, "multi-chart bake: the mesh has " + std::to_string(input.numComponents()) + " components");
  double inputArea = 0;
  for (uint32_t f = 0; f < input.numFaces(); ++f) inputArea += input.faceArea(Face(f));
  // With the curved regions' steps (crease continuations, straight cuts of tubes and strips) the
  // charts are better shaped but more. Where the budget cannot afford them (the uniform spacing
  // comes out more than kStarved times the planar-only plan's: the charts' minimum sizes take
  // the samples), the planar-only plan is baked.
  ChartPlan plan;
  const double angle = options.sharpAngleDeg;
  // Of the plans that need more than `samples`, the one that needs the fewest (for
  // options.chartsCeiling).
  struct Cheapest {
    size_t needed = 0;
    bool curved = false, merge = false;
    double angle = 0;
  } cheapest;
  const auto attempt = [&](bool curved, double segmentAngle, bool merge = false) {
    try {
      return planCharts(input, options, samples, inputArea, curved, segmentAngle, merge);
    } catch (const OverBudget& e) {
      if (cheapest.needed == 0 || e.needed < cheapest.needed) cheapest = {e.needed, curved, merge, segmentAngle};
      throw;
    }
  };
  std::string planError;  // why the plan of the sharp edges' charts does not fit
  try {
    plan = attempt(true, angle);
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::InvalidArgument) throw;
  }
  if (plan.spacing == 0 || plan.spacing > kStarved * std::sqrt(inputArea / double(samples))) {
    try {
      ChartPlan planar = attempt(false, angle);
      // A plan whose border chords keep the tolerance beats one that could not afford it, however
      // coarse its spacing: planar charts need samples only on their borders (block at 65^2: the
      // curved plan keeps it at 10 times the ideal spacing, 61.9 dB against 59.7 for the
      // planar-only plan without it).
      if (plan.spacing == 0 || planar.chordFloor > plan.chordFloor ||
          (planar.chordFloor == plan.chordFloor && plan.spacing > kStarved * planar.spacing))
        plan = std::move(planar);
    } catch (const Error& e) {
      if (plan.spacing == 0 && e.kind() != ErrorKind::InvalidArgument) throw;
      planError = e.what();
    }
  }
  // Still more charts than the budget affords (a part whose holes are a few facets each, every
  // facet's edge sharp: the perforated plate with 8-sided holes at 65^2 made 591 charts needing
  // 11941 samples): charts are bordered only by sharper edges, kSegmentAngles in turn, and the
  // others are snapped inside them.
  std::string widerError;
  for (const double wider : kSegmentAngles) {
    if (plan.spacing > 0) break;
    if (wider <= angle) continue;
    try {
      plan = attempt(false, wider);
    } catch (const Error& e) {
      widerError = "; bordered by edges over " + std::to_string(int(wider)) + " degrees: " + e.what();
    }
  }
  // Still none: the sharp edges' charts merged two at a time until the budget affords them.
  if (plan.spacing == 0) {
    try {
      plan = attempt(false, angle, true);
    } catch (const Error& e) {
      widerError += std::string("; merged: ") + e.what();
    }
  }
  // Over the budget: the cheapest plan, fitted to the samples it needs, where options.chartsCeiling
  // affords them.
  if (plan.spacing == 0 && cheapest.needed > 0 && cheapest.needed <= options.chartsCeiling) {
    plan = planCharts(input, options, samples, inputArea, cheapest.curved, cheapest.angle, cheapest.merge, cheapest.needed);
    samples = cheapest.needed;
  }
  if (plan.spacing == 0) {
    if (cheapest.needed > 0) throw OverBudget(planError + widerError, cheapest.needed);
    throw Error(ErrorKind::InvalidArgument, planError + widerError);
  }
  BakeCache cache;
  CacheKeys keys;
  std::vector<ChartBake> out = bakePlan(plan, options, cache, keys);
  SpacingRefinement refined;
  if (options.refineSpacings) {
    ChartErrors first;
    refined = refineSpacings(plan, options, samples, out, cache, keys, &first);
    splitFoldedCharts(plan, options, samples, first, out, cache, keys, refined);
  }
  if (refinement) *refinement = refined;
  if (chartsOut) *chartsOut = std::move(plan.charts);
  return out;
}

}  // namespace gim
