// gim bake: a mesh or glTF scene -> a .gim.exr scene file (charts bounded by sharp edges, or one per repaired component).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include "cli/args.h"
#include "cli/common.h"
#include "format/format.h"
#include "io/input_scene.h"
#include "io/io.h"
#include "lod/lod.h"
#include "scenebake/scenebake.h"

namespace gim::cli {

namespace {

constexpr const char* kBakeUsage =
    "gim bake IN -o OUT.gim.exr [--budget S] [--resolution N] [--sharp-angle DEG] [--sharp auto|angle|normals|both] "
    "[--sharp-from-normals] [--sharp-edges FILE] [--no-snap] [--texture-scale K] [--scene K] [--stretch-iterations K] "
    "[--cut-augmentations K] [--lod] [--levels K] [--compact] [--charts auto|1] [--rectangles] [--no-refine] [--quiet]";

constexpr const char* kBakeHelp =
    "Bakes a mesh (.obj .off .ply) or a glTF 2.0 scene (.gltf .glb) into geometry images whose sampling\n"
    "grids are snapped to the corners and sharp edges (paper section 3). Every triangle primitive is\n"
    "repaired (welded; degenerate and duplicate faces removed; non-manifold edges and vertices split;\n"
    "orientation made consistent) and each connected component becomes charts bounded by its sharp edges\n"
    "(--charts auto), or one chart cut to a disk (--charts 1). A glTF mesh used by several nodes is baked once; nodes, materials and base colour\n"
    "(texture x COLOR_0, sampled into an attribute image per chart) are kept.\n"
    "  --budget S             grid cells of all charts together, shared by surface area and sharp-edge\n"
    "                         length (default 262144 = 512^2); each chart N x N, N = 2^k + 1, 9..1025\n"
    "  --resolution N         one-chart input: exactly N x N (N >= 3); several charts: the largest N\n"
    "  --sharp-angle DEG      dihedral angle above which an edge is sharp (default 30)\n"
    "  --sharp MODE           auto (default): where the input splits its normals somewhere, the edges where\n"
    "                         it splits them; otherwise the dihedral angle. angle | normals | both force\n"
    "                         one rule or both\n"
    "  --sharp-from-normals   the same as --sharp both\n"
    "  --sharp-edges FILE     extra sharp edges (one-chart input): 'a b' vertex-index pairs per line, the\n"
    "                         indices of the welded mesh as 'gim info' counts them\n"
    "  --no-snap              the plain Gu et al. 2002 geometry image (regular grid, one normal)\n"
    "  --texture-scale K      base-colour texels per grid spacing (default 4)\n"
    "  --scene K              glTF: bake scene K instead of the default scene\n"
    "  --stretch-iterations K stretch-minimization rounds after the Floater map (default 10)\n"
    "  --cut-augmentations K  cut meshes: at most K stretch-lowering cut extensions (default 3)\n"
    "  --lod                  store a level-of-detail chain per chart: levels N, (N+1)/2, ... down to 9,\n"
    "                         each snapped on its own, with per-tile error bounds (gim render --lod)\n"
    "  --levels K             the same with at most K levels (K >= 2)\n"
    "  --charts auto|1        auto (default): one chart per region bounded by sharp edges, each its own\n"
    "                         image, borders sampled alike on both sides (watertight); one chart, with\n"
    "                         a note, where the budget cannot afford them (unless that one does not fit\n"
    "                         it either or folds: then the charts at the samples they need, with a\n"
    "                         note), where the one chart measures better (PSNR, recall, folds) and for\n"
    "                         textured or coloured primitives;\n"
    "                         1: one square chart per component, the paper's method, and the default\n"
    "                         with --resolution, --lod or --levels\n"
    "  --rectangles           experimental, charts auto: each chart a W x H image of its border's\n"
    "                         samples, corners on its most convex points (docs/charts.md: folds less,\n"
    "                         about 1 dB lower PSNR today)\n"
    "  --no-refine            charts auto: bake the charts once, at spacings from their curvature, not a\n"
    "                         second time at spacings from their measured errors (kept where it errs\n"
    "                         less and folds no more), and split no chart that folds (split and baked\n"
    "                         again, kept where it folds less; about half the time)\n"
    "  --compact              compact geometry parts (file version 3): each sample's distinct normals\n"
    "                         only, octahedral 2 x 16 bits, positions 16 bits per axis in the chart's box\n"
    "                         where that errs less than 1e-5 of its diagonal (else float32)\n"
    "  --quiet                no report\n";

bool isSceneFileName(const std::string& path) {
  std::string lower = path;
  for (char& c : lower) c = char(std::tolower(static_cast<unsigned char>(c)));
  return endsWith(lower, ".gim.exr");
}

}  // namespace

int runBake(int argc, char** argv) {
  Args args(argc, argv, {"output", "resolution", "budget", "sharp-angle", "sharp", "sharp-edges", "stretch-iterations",
                         "cut-augmentations", "texture-scale", "scene", "levels", "charts"});
  if (args.flag("help")) {
    std::printf("%s\n\n%s", kBakeUsage, kBakeHelp);
    return 0;
  }
  const bool quiet = args.flag("quiet");
  const bool compact = args.flag("compact");
  const bool rectangles = args.flag("rectangles");
  const bool noRefine = args.flag("no-refine");
  SceneBakeOptions options;
  options.resolution = args.integer("resolution", 0);
  const double budget = args.real("budget", double(options.budget));
  options.sharpAngleDeg = args.real("sharp-angle", 30.0);
  options.snap = !args.flag("no-snap");
  options.param.stretchIterations = args.integer("stretch-iterations", options.param.stretchIterations);
  options.cutAugmentations = args.integer("cut-augmentations", options.cutAugmentations);
  options.textureScale = args.integer("texture-scale", options.textureScale);
  const int sceneIndex = args.integer("scene", -1);
  const int levels = args.integer("levels", 0);
  const bool lod = args.flag("lod") || levels != 0;
  const std::string sharp = args.str("sharp");
  const std::string edgesFile = args.str("sharp-edges");
  const bool fromNormals = args.flag("sharp-from-normals");
  const std::string output = args.str("output");
  const std::string charts = args.str("charts");
  const bool resolutionGiven = options.resolution != 0;
  options.rectangles = rectangles;
  options.refineSpacings = !noRefine;
  args.finish(1, 1, kBakeUsage);
  if (output.empty()) throw Error(ErrorKind::InvalidArgument, "missing -o OUT.gim.exr (usage: " + std::string(kBakeUsage) + ")");
  if (!isSceneFileName(output)) throw Error(ErrorKind::InvalidArgument, "output '" + output + "' must end in .gim.exr");
  if (!(options.sharpAngleDeg > 0 && options.sharpAngleDeg < 180))
    throw Error(ErrorKind::InvalidArgument, "--sharp-angle must be between 0 and 180 degrees");
  if (options.param.stretchIterations < 0) throw Error(ErrorKind::InvalidArgument, "--stretch-iterations must be >= 0");
  if (options.cutAugmentations < 0) throw Error(ErrorKind::InvalidArgument, "--cut-augmentations must be >= 0");
  if (options.textureScale < 1 || options.textureScale > 16)
    throw Error(ErrorKind::InvalidArgument, "--texture-scale must be between 1 and 16");
  if (!(budget >= 64 && budget <= 1e9)) throw Error(ErrorKind::InvalidArgument, "--budget must be between 64 and 1e9 cells");
  options.budget = size_t(budget);
  if (sceneIndex < -1) throw Error(ErrorKind::InvalidArgument, "--scene must be >= 0");
  if (!charts.empty() && charts != "1" && charts != "auto")
    throw Error(ErrorKind::InvalidArgument, "--charts must be 1 or auto (got '" + charts + "')");
  // auto unless an option asks for one square chart (an N x N image, a LOD chain).
  options.charts = charts.empty() ? (resolutionGiven || lod ? 1 : 0) : charts == "auto" ? 0 : 1;
  if (options.charts == 0 && lod) throw Error(ErrorKind::InvalidArgument, "--charts auto keeps no LOD chain: drop --lod");
  if (rectangles && options.charts != 0)
    throw Error(ErrorKind::InvalidArgument, "--rectangles needs --charts auto (the one chart of --charts 1, --resolution, "
                                            "--lod or --levels is square)");
  if (noRefine && options.charts != 0)
    throw Error(ErrorKind::InvalidArgument, "--no-refine needs --charts auto (one chart has no spacings to refine)");
  if (levels == 1 || levels < 0) throw Error(ErrorKind::InvalidArgument, "--levels must be at least 2");
  if (lod) {
    options.levels = levels;  // 0: every level down to 9
    if (resolutionGiven && !isLodSize(options.resolution))
      throw Error(ErrorKind::InvalidArgument, "--lod needs --resolution 2^k + 1 >= 9 (got " +
                                                  std::to_string(options.resolution) + ")");
  }
  if (fromNormals) options.sharp = SharpSource::Both;
  if (!sharp.empty()) {
    if (sharp == "auto") options.sharp = SharpSource::Auto;
    else if (sharp == "angle") options.sharp = SharpSource::Dihedral;
    else if (sharp == "normals") options.sharp = SharpSource::Normals;
    else if (sharp == "both") options.sharp = SharpSource::Both;
    else throw Error(ErrorKind::InvalidArgument, "--sharp must be auto, angle, normals or both (got '" + sharp + "')");
  }
  if (resolutionGiven) {
    checkResolution(options.resolution);  // before reading a large mesh
    if (options.resolution > options.maxResolution) options.maxResolution = options.resolution;
  }
  checkResolution(options.maxResolution);
  checkOutputFolder(output);

  const std::string input = args.positional()[0];
  auto say = [quiet](const std::string& line) {
    if (!quiet) {
      std::printf("[bake] %s\n", line.c_str());
      std::fflush(stdout);
    }
  };
  const auto t0 = std::chrono::steady_clock::now();
  auto since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  const InputScene scene = readScene(input, {sceneIndex});
  {
    size_t prims = 0, tris = 0;
    for (const InputMesh& m : scene.meshes)
      for (const InputPrimitive& p : m.primitives) ++prims, tris += p.triangles.size();
    char buf[200];
    std::snprintf(buf, sizeof buf, "read %zu nodes, %zu meshes, %zu primitives, %zu triangles, %zu textures in %.3f s",
                  scene.nodes.size(), scene.meshes.size(), prims, tris, scene.textures.size(), since(t0));
    say(buf);
  }
  if (!edgesFile.empty()) {
    // The pairs index the welded mesh as readMesh numbers it: take their positions.
    const auto pairs = readEdgeList(edgesFile);
    const SurfaceMesh mesh = readMesh(input);
    for (const auto& [a, b] : pairs) {
      if (a >= mesh.numVertices() || b >= mesh.numVertices())
        throw Error(ErrorKind::IndexOutOfRange, edgesFile + ": vertex pair (" + std::to_string(a) + ", " + std::to_string(b) +
                                                    ") out of range (" + std::to_string(mesh.numVertices()) + " vertices)");
      options.userEdges.emplace_back(mesh.position(Vertex(a)), mesh.position(Vertex(b)));
    }
  }

  SceneBakeReport report;
  const Scene baked = namingOutOfMemory(input + ": ", "while baking (try a smaller --budget or --resolution)",
                                        [&] { return bakeScene(scene, options, &report, say); });
  const auto t1 = std::chrono::steady_clock::now();
  writeSceneFile(output, baked, WriteOptions{compact});
  {
    char buf[120];
    std::snprintf(buf, sizeof buf, "write %.3f s", since(t1));
    say(buf);
  }
  if (quiet) return 0;

  const RepairStats& r = report.repair;
  std::printf("%s: %zu nodes (%zu instances of %zu meshes), %zu charts, %zu samples\n", baked.source.c_str(),
              baked.nodes.size(), report.instances, report.meshes, baked.charts.size(), baked.totalSamples());
  std::printf("repair: %zu vertices welded, %zu degenerate and %zu duplicate faces removed, %zu non-manifold edges and "
              "%zu vertices split, %zu faces reoriented, %zu components flipped outward, %zu components (%zu tiny)\n",
              r.weldedVertices, r.degenerateFaces, r.duplicateFaces, r.nonManifoldEdges, r.nonManifoldVertices,
              r.reorientedFaces, r.flippedComponents, r.components, r.tinyComponents);
  for (const std::string& n : report.notes) std::printf("note: %s\n", n.c_str());
  const bool one = report.charts.size() == 1;
  for (size_t i = 0; i < report.charts.size(); ++i) {
    const ChartReport& c = report.charts[i];
    const BakeReport& b = c.bake;
    if (!one)
      std::printf("chart %zu: mesh %u primitive %u component %u: %dx%d, %zu faces, %zu sharp edges (%zu from normals), "
                  "%zu corners, %zu corner + %zu edge samples, %zu corners on border nodes, %zu corners dropped, "
                  "%zu flipped%s\n",
                  i, c.mesh, c.primitive, c.component, c.width, c.height, b.faces, b.sharpEdges, c.normalSeams,
                  b.corners, b.snap.cornersSnapped, b.snap.edgePass1 + b.snap.edgePass2, b.snap.cornersAtSamples,
                  b.snap.cornersDropped, b.flipped,
                  c.textured ? ", base colour" : "");
    if (!one) continue;
    // One chart: the full single-mesh report.
    std::printf("%s: %zu vertices, %zu faces (%zu edges split for the square boundary)\n", baked.source.c_str(),
                b.vertices, b.faces, b.splitEdges);
    std::printf("features: %zu sharp edges (%s), %zu corners, %zu sharp segments\n", b.sharpEdges,
                c.normalSeams ? (std::to_string(c.normalSeams) + " where the input splits its normals").c_str()
                              : ("> " + fixed(options.sharpAngleDeg, 1) + " deg").c_str(),
                b.corners, b.segments);
    if (b.cutEdges > 0) {
      std::printf("cut: %zu edges in %zu paths, seam length %.6g (each path's two sides get equal grid spacings)\n",
                  b.cutEdges, b.cutPaths, b.seamLength);
      std::printf("cut augmentation: %zu paths added, L2 stretch %.4f -> %.4f\n", b.augmentations, b.stretchBeforeAugment,
                  b.stretchFinal);
    } else {
      std::printf("cut: none (the mesh is a disk)\n");
    }
    std::printf("parameterization: L2 stretch %.4f (Floater) -> %.4f, %zu flipped triangles\n", b.stretchFloater,
                b.stretchFinal, b.flipped);
    if (options.snap)
      std::printf("snapping %dx%d: %zu corner samples (%zu corners on fixed samples, %zu dropped), %zu + %zu edge samples "
                  "(pass 1 + 2), %zu moves refused (fold), %zu moved with their mate across a seam\n",
                  c.width, c.height, b.snap.cornersSnapped, b.snap.cornersAtSamples, b.snap.cornersDropped, b.snap.edgePass1,
                  b.snap.edgePass2, b.snap.refusedFold, b.snap.mateMoves);
    else
      std::printf("no snapping: regular %dx%d grid, one interpolated normal per sample\n", c.width, c.height);
    std::printf("sampling: %zu corner / %zu edge samples, %zu fell back to the vertex normal, %zu feature diagonals\n",
                b.sample.cornerSamples, b.sample.edgeSamples, b.sample.fallbackSamples, b.sample.featureDiagonals);
    const LodChain& chain = baked.charts[0].lod;
    for (size_t l = 1; l < chain.levelCount(); ++l) {
      const SnapStats& s = b.lodSnap[l - 1];
      float error = 0, normal = 0;
      for (int t = 0; t < chain.tiles * chain.tiles; ++t) {
        error = std::max(error, chain.bounds[l * size_t(chain.tiles * chain.tiles) + size_t(t)].error);
        normal = std::max(normal, chain.bounds[l * size_t(chain.tiles * chain.tiles) + size_t(t)].normalErrorDeg);
      }
      std::printf("lod level %zu %dx%d: %zu corner (%zu dropped) + %zu edge samples, tile error <= %.6g, normal error <= "
                  "%.2f deg\n",
                  l, chain.levels[l - 1].width, chain.levels[l - 1].height, s.cornersSnapped, s.cornersDropped,
                  s.edgePass1 + s.edgePass2, double(error), double(normal));
    }
  }
  if (lod) {
    size_t chains = 0, levelsTotal = 0;
    for (const Chart& c : baked.charts) chains += !c.lod.empty(), levelsTotal += c.lod.empty() ? 0 : c.lod.levelCount();
    std::printf("lod: %zu of %zu charts with a chain, %zu levels, %d x %d tiles a chart\n", chains, baked.charts.size(),
                levelsTotal, baked.charts.empty() || baked.charts[0].lod.empty() ? 0 : baked.charts[0].lod.tiles,
                baked.charts.empty() || baked.charts[0].lod.empty() ? 0 : baked.charts[0].lod.tiles);
  }
  std::printf("wrote %s in %.3f s\n", output.c_str(), since(t0));
  return 0;
}

}  // namespace gim::cli
