#include "bake/bake.h"

#include <chrono>
#include <unistd.h>

#include "core/error.h"
#include "cut/cut.h"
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

// Cut -> seamless square boundary -> interior parameterization -> snapping with mates ->
// sampling with the seam post-process.
GeometryImage bakeCut(const SurfaceMesh& input, const BakeOptions& options, BakeReport& report, Stopwatch& watch) {
  FeatureOptions fo;
  fo.sharpAngleDeg = options.sharpAngleDeg;
  fo.userEdges = options.userEdges;
  const Features inputFeatures = detectFeatures(input, fo);
  report.sharpEdges = inputFeatures.numSharpEdges;
  report.corners = inputFeatures.corners.size();
  report.segments = inputFeatures.segments.size();
  const CutGraph graph = computeCut(input, inputFeatures);
  const CutMesh cut = cutAlong(input, graph);
  report.cutPaths = 0;
  for (const auto& path : graph.paths)
    if (!path.empty() && !input.isBoundary(path.front())) ++report.cutPaths;
  watch.lap("cut");

  SeamLayout layout = layoutSeams(input, inputFeatures, cut, options.resolution);
  report.cutEdges = layout.cutEdges;
  report.seamLength = layout.seamLength;
  report.splitEdges = layout.cornerSplits + layout.sideSplits;
  Parameterization param = parameterizeWithBoundary(layout.disk, layout.boundaryUv, options.param);
  const SurfaceMesh& mesh = param.mesh;
  report.stretchFloater = param.stretchFloater;
  report.stretchFinal = param.stretchFinal;
  report.flipped = countFlipped(mesh, param.uv);
  watch.lap("parameterize");

  // The input's sharp edges carry over (edges on the cut become border edges, never sharp).
  FeatureOptions diskOptions;
  diskOptions.sharpAngleDeg = options.sharpAngleDeg;
  diskOptions.userEdges = std::move(layout.sharpEdges);
  const Features features = detectFeatures(mesh, diskOptions);
  watch.lap("features");

  SeamInfo& seams = layout.seams;
  const SampleGrid grid = options.snap ? alignGrid(mesh, features, param.uv, options.resolution, {}, &seams)
                                       : regularGrid(options.resolution);
  report.snap = grid.stats;
  finishSeams(input, layout, grid, seams);
  watch.lap("snap");

  GeometryImage image = sampleGeometryImage(mesh, features, param.uv, grid, options.snap, &report.sample, &seams);
  watch.lap("sample");
  report.vertices = mesh.numVertices();
  report.faces = mesh.numFaces();
  return image;
}

}  // namespace

GeometryImage bake(const SurfaceMesh& input, const BakeOptions& options, BakeReport* reportOut,
                   const std::function<void(const StageTime&)>& progress) {
  checkResolution(options.resolution);
  BakeReport report;
  Stopwatch watch(report, progress);
  if (!isDisk(input)) {
    GeometryImage image = bakeCut(input, options, report, watch);
    image.sharpAngleDeg = options.sharpAngleDeg;
    image.snapped = options.snap;
    image.source = options.source;
    if (reportOut) *reportOut = std::move(report);
    return image;
  }

  // The parameterization may split edges so that no triangle lies along a side of the square;
  // features are found on the mesh it returns (the splits keep the geometry exactly).
  Parameterization param = parameterizeDisk(input, options.param);
  const SurfaceMesh& mesh = param.mesh;
  report.splitEdges = param.splitEdges;
  report.stretchFloater = param.stretchFloater;
  report.stretchFinal = param.stretchFinal;
  report.flipped = countFlipped(mesh, param.uv);
  watch.lap("parameterize");

  FeatureOptions fo;
  fo.sharpAngleDeg = options.sharpAngleDeg;
  fo.userEdges = options.userEdges;
  const Features features = detectFeatures(mesh, fo);
  report.sharpEdges = features.numSharpEdges;
  report.corners = features.corners.size();
  report.segments = features.segments.size();
  watch.lap("features");

  const SampleGrid grid =
      options.snap ? alignGrid(mesh, features, param.uv, options.resolution) : regularGrid(options.resolution);
  report.snap = grid.stats;
  watch.lap("snap");

  GeometryImage image = sampleGeometryImage(mesh, features, param.uv, grid, options.snap, &report.sample);
  image.sharpAngleDeg = options.sharpAngleDeg;
  image.snapped = options.snap;
  image.source = options.source;
  watch.lap("sample");

  report.vertices = mesh.numVertices();
  report.faces = mesh.numFaces();
  if (reportOut) *reportOut = std::move(report);
  return image;
}

}  // namespace gim
