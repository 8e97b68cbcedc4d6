// gim: bake meshes into sharp-edge geometry images, reconstruct, inspect, evaluate, render.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <tuple>

#include "bake/bake.h"
#include "cli/args.h"
#include "core/error.h"
#include "eval/eval.h"
#include "features/features.h"
#include "format/format.h"
#include "gim_conventions.h"
#include "io/io.h"
#include "remesh/remesh.h"
#include "scenes/scenes.h"
#include "scenes/solids.h"
#if GIM_HAVE_VULKAN
#include "cli/render.h"
#endif

using namespace gim;
using gim::cli::Args;

namespace {

constexpr const char* kUsage =
    "usage: gim <command> [options]\n"
    "\n"
    "commands:\n"
    "  bake IN -o OUT.gim.exr   bake a mesh (.obj .off .ply .gltf .glb) into a geometry image\n"
    "  remesh IN.gim.exr -o OUT reconstruct a mesh (.obj or .glb) from a geometry image\n"
    "  info FILE                describe a geometry image or a mesh\n"
    "  eval ORIGINAL RECON      distances, normal error and sharp-edge recall of a reconstruction\n"
    "  scene NAME -o OUT        write a generated scene (figure4, open-box, square-torus, ...)\n"
#if GIM_HAVE_VULKAN
    "  render IN -o OUT.png     render a geometry image or a mesh with Vulkan (headless)\n"
#endif
    "\n"
    "'gim <command> --help' describes each command.\n";

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Fails before any work when the output's folder does not exist.
void checkOutputFolder(const std::string& output) {
  const std::filesystem::path parent = std::filesystem::path(output).parent_path();
  std::error_code ec;
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
    throw Error(ErrorKind::Io, output + ": cannot write: folder " + parent.string() + " does not exist");
}

bool isGeometryImage(const std::string& path) { return endsWith(path, ".exr") || endsWith(path, ".EXR"); }

std::string fixed(double v, int digits) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\', out += c;
    else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else out += c;
  }
  return out + "\"";
}

// Keeps insertion order; values are already JSON.
struct JsonObject {
  std::vector<std::pair<std::string, std::string>> fields;
  void add(const std::string& k, const std::string& jsonValue) { fields.emplace_back(k, jsonValue); }
  void num(const std::string& k, double v, int digits = 6) {
    add(k, std::isfinite(v) ? fixed(v, digits) : std::string("null"));
  }
  void count(const std::string& k, size_t v) { add(k, std::to_string(v)); }
  void str(const std::string& k, const std::string& v) { add(k, jsonString(v)); }
  std::string text() const {
    std::string s = "{";
    for (size_t i = 0; i < fields.size(); ++i)
      s += (i ? ", " : "") + jsonString(fields[i].first) + ": " + fields[i].second;
    return s + "}";
  }
};

// ---------------------------------------------------------------------------------------------

constexpr const char* kBakeUsage =
    "gim bake IN -o OUT.gim.exr [--resolution N] [--sharp-angle DEG] [--no-snap] [--sharp-edges FILE] "
    "[--sharp-from-normals] [--stretch-iterations K] [--cut-augmentations K] [--quiet]";

int runBake(int argc, char** argv) {
  Args args(argc, argv, {"output", "resolution", "sharp-angle", "sharp-edges", "stretch-iterations", "cut-augmentations"});
  if (args.flag("help")) {
    std::printf("%s\n\n"
                "Bakes a mesh (one connected component, closed or open, any genus: it is cut to a disk\n"
                "first) into a geometry image whose\n"
                "sampling grid is snapped to the mesh's corners and sharp edges (paper section 3).\n"
                "  --resolution N         N x N samples, N >= 3 (default 129)\n"
                "  --sharp-angle DEG      dihedral angle above which an edge is sharp (default 30)\n"
                "  --no-snap              the plain Gu et al. 2002 geometry image (regular grid, one normal)\n"
                "  --sharp-edges FILE     extra sharp edges: one 'a b' vertex-index pair per line\n"
                "  --sharp-from-normals   also mark the edges where the input split its normals (OBJ vn, glTF)\n"
                "  --stretch-iterations K stretch-minimization rounds after the Floater map (default 10)\n"
                "  --cut-augmentations K  cut meshes: at most K stretch-lowering cut extensions (default 3)\n"
                "  --quiet                no report\n",
                kBakeUsage);
    return 0;
  }
  const bool quiet = args.flag("quiet");
  BakeOptions options;
  options.resolution = args.integer("resolution", 129);
  options.sharpAngleDeg = args.real("sharp-angle", 30.0);
  options.snap = !args.flag("no-snap");
  options.param.stretchIterations = args.integer("stretch-iterations", options.param.stretchIterations);
  options.cutAugmentations = args.integer("cut-augmentations", options.cutAugmentations);
  if (options.cutAugmentations < 0) throw Error(ErrorKind::InvalidArgument, "--cut-augmentations must be >= 0");
  const std::string edgesFile = args.str("sharp-edges");
  const bool fromNormals = args.flag("sharp-from-normals");
  const std::string output = args.str("output");
  args.finish(1, 1, kBakeUsage);
  if (output.empty()) throw Error(ErrorKind::InvalidArgument, "missing -o OUT.gim.exr (usage: " + std::string(kBakeUsage) + ")");
  if (!isGeometryImage(output)) throw Error(ErrorKind::InvalidArgument, "output '" + output + "' must end in .gim.exr");
  if (!(options.sharpAngleDeg > 0 && options.sharpAngleDeg < 180))
    throw Error(ErrorKind::InvalidArgument, "--sharp-angle must be between 0 and 180 degrees");
  if (options.param.stretchIterations < 0) throw Error(ErrorKind::InvalidArgument, "--stretch-iterations must be >= 0");
  checkResolution(options.resolution);  // before reading a large mesh
  checkOutputFolder(output);

  const std::string input = args.positional()[0];
  auto progress = [quiet](const StageTime& t) {
    if (!quiet) {
      std::printf("[bake] %-13s %8.3f s\n", t.stage.c_str(), t.seconds);
      std::fflush(stdout);
    }
  };
  const auto t0 = std::chrono::steady_clock::now();
  ReadInfo info;
  const SurfaceMesh mesh = readMesh(input, {}, &info);
  progress({"read", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()});
  if (!edgesFile.empty()) {
    auto extra = readEdgeList(edgesFile);
    options.userEdges.insert(options.userEdges.end(), extra.begin(), extra.end());
  }
  if (fromNormals) options.userEdges.insert(options.userEdges.end(), info.normalSeamEdges.begin(), info.normalSeamEdges.end());
  options.source = std::filesystem::path(input).filename().string();

  BakeReport report;
  const GeometryImage image = bake(mesh, options, &report, progress);
  const auto t1 = std::chrono::steady_clock::now();
  writeGeometryImage(output, image);
  progress({"write", std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count()});

  if (!quiet) {
    std::printf("%s: %zu vertices, %zu faces (%zu edges split for the square boundary)\n", options.source.c_str(),
                report.vertices, report.faces, report.splitEdges);
    std::printf("features: %zu sharp edges (> %g deg), %zu corners, %zu sharp segments\n", report.sharpEdges,
                options.sharpAngleDeg, report.corners, report.segments);
    if (report.cutEdges > 0)
      std::printf("cut: %zu edges in %zu paths, seam length %.6g (each path's two sides get equal grid spacings)\n",
                  report.cutEdges, report.cutPaths, report.seamLength);
    if (report.cutEdges > 0)
      std::printf("cut augmentation: %zu paths added, L2 stretch %.4f -> %.4f\n", report.augmentations,
                  report.stretchBeforeAugment, report.stretchFinal);
    else
      std::printf("cut: none (the mesh is a disk)\n");
    std::printf("parameterization: L2 stretch %.4f (Floater) -> %.4f, %zu flipped triangles\n",
                report.stretchFloater, report.stretchFinal, report.flipped);
    if (options.snap)
      std::printf("snapping %dx%d: %zu corner samples (%zu corners dropped), %zu + %zu edge samples (pass 1 + 2), "
                  "%zu moves refused (fold), %zu moved with their mate across a seam\n",
                  options.resolution, options.resolution, report.snap.cornersSnapped, report.snap.cornersDropped,
                  report.snap.edgePass1, report.snap.edgePass2, report.snap.refusedFold, report.snap.mateMoves);
    else
      std::printf("no snapping: regular %dx%d grid, one interpolated normal per sample\n", options.resolution,
                  options.resolution);
    std::printf("sampling: %zu corner / %zu edge samples, %zu fell back to the vertex normal, %zu feature diagonals\n",
                report.sample.cornerSamples, report.sample.edgeSamples, report.sample.fallbackSamples,
                report.sample.featureDiagonals);
    std::printf("wrote %s in %.3f s\n", output.c_str(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------

constexpr const char* kRemeshUsage = "gim remesh IN.gim.exr -o OUT.obj|OUT.glb";

int runRemesh(int argc, char** argv) {
  Args args(argc, argv, {"output"});
  if (args.flag("help")) {
    std::printf("%s\n\nReconstructs the mesh (paper section 3.3): one vertex per distinct octant normal of each\n"
                "pixel, quads split along their diagonal bit, each triangle corner with its octant's normal.\n",
                kRemeshUsage);
    return 0;
  }
  const std::string output = args.str("output");
  args.finish(1, 1, kRemeshUsage);
  if (output.empty()) throw Error(ErrorKind::InvalidArgument, "missing -o OUT.obj|OUT.glb");
  checkOutputFolder(output);
  const GeometryImage image = readGeometryImage(args.positional()[0]);
  const RemeshResult r = remesh(image);
  writeMesh(output, r.mesh);
  std::printf("wrote %s: %zu vertices, %zu triangles (%zu degenerate dropped)\n", output.c_str(),
              r.mesh.positions.size(), r.mesh.indices.size() / 3, r.droppedTriangles);
  return 0;
}

// ---------------------------------------------------------------------------------------------

constexpr const char* kInfoUsage = "gim info FILE [--json] [--sharp-angle DEG]";

int runInfo(int argc, char** argv) {
  Args args(argc, argv, {"sharp-angle"});
  if (args.flag("help")) {
    std::printf("%s\n\nFor a .gim.exr: resolution, metadata, snapped samples, normals per sample.\n"
                "For a mesh: counts, topology (boundary loops, components, genus) and sharp features.\n",
                kInfoUsage);
    return 0;
  }
  const bool json = args.flag("json");
  const double angle = args.real("sharp-angle", 30.0);
  args.finish(1, 1, kInfoUsage);
  const std::string path = args.positional()[0];
  JsonObject o;
  o.str("file", path);
  if (isGeometryImage(path)) {
    const GeometryImage img = readGeometryImage(path);
    size_t corner = 0, edge = 0, bd = 0, pass2 = 0;
    std::map<unsigned, size_t> histogram;  // distinct normals per pixel
    for (size_t p = 0; p < img.pixels(); ++p) {
      const uint32_t snap = (img.flags[p] >> conv::kFlagSnapShift) & conv::kFlagSnapMask;
      corner += snap == conv::kSnapCorner;
      edge += snap == conv::kSnapEdge;
      pass2 += (img.flags[p] & conv::kFlagPass2) != 0;
      const int x = int(p % size_t(img.n)), y = int(p / size_t(img.n));
      if (x < img.n - 1 && y < img.n - 1) bd += (img.flags[p] & conv::kFlagDiagonalBD) != 0;
      std::set<std::tuple<float, float, float>> distinct;
      for (unsigned k = 0; k < 8; ++k) {
        const glm::vec3& nn = img.octantNormal(p, k);
        distinct.insert({nn.x, nn.y, nn.z});
      }
      ++histogram[unsigned(distinct.size())];
    }
    o.str("kind", "geometry image");
    o.count("version", kFormatVersion);
    o.count("resolution", size_t(img.n));
    o.num("sharpAngleDeg", img.sharpAngleDeg, 3);
    o.add("snapped", img.snapped ? "true" : "false");
    o.str("source", img.source);
    o.add("bboxMin", "[" + fixed(img.bounds[0].x, 6) + ", " + fixed(img.bounds[0].y, 6) + ", " + fixed(img.bounds[0].z, 6) + "]");
    o.add("bboxMax", "[" + fixed(img.bounds[1].x, 6) + ", " + fixed(img.bounds[1].y, 6) + ", " + fixed(img.bounds[1].z, 6) + "]");
    o.count("cornerSamples", corner);
    o.count("edgeSamples", edge);
    o.count("pass2Samples", pass2);
    o.count("quadsSplitBD", bd);
    std::string h = "{";
    for (auto [k, v] : histogram) h += (h.size() > 1 ? ", " : "") + jsonString(std::to_string(k)) + ": " + std::to_string(v);
    o.add("distinctNormalsPerPixel", h + "}");
    if (!json) {
      std::printf("%s: geometry image %dx%d (format version %d)\n", path.c_str(), img.n, img.n, kFormatVersion);
      std::printf("source %s, sharp angle %g deg, %s\n", img.source.c_str(), img.sharpAngleDeg,
                  img.snapped ? "snapped grid" : "regular grid (no snap)");
      std::printf("bounds (%g, %g, %g) - (%g, %g, %g)\n", img.bounds[0].x, img.bounds[0].y, img.bounds[0].z,
                  img.bounds[1].x, img.bounds[1].y, img.bounds[1].z);
      std::printf("samples: %zu on corners, %zu on sharp edges (%zu in pass 2); %zu quads split B-D\n", corner, edge,
                  pass2, bd);
      std::printf("distinct normals per pixel:");
      for (auto [k, v] : histogram) std::printf(" %u: %zu", k, v);
      std::printf("\n");
    }
  } else {
    const SurfaceMesh mesh = readMesh(path);
    FeatureOptions fo;
    fo.sharpAngleDeg = angle;
    const Features f = detectFeatures(mesh, fo);
    const size_t loops = mesh.boundaryLoops().size(), comps = mesh.numComponents();
    const long chi = mesh.eulerCharacteristic();
    const long genus = (2 * long(comps) - long(loops) - chi) / 2;
    const auto b = mesh.bounds();
    o.str("kind", "mesh");
    o.count("vertices", mesh.numVertices());
    o.count("faces", mesh.numFaces());
    o.count("edges", mesh.numEdges());
    o.count("boundaryLoops", loops);
    o.count("components", comps);
    o.add("eulerCharacteristic", std::to_string(chi));
    o.add("genus", std::to_string(genus));
    o.add("disk", comps == 1 && loops == 1 && chi == 1 ? "true" : "false");
    o.count("sharpEdges", f.numSharpEdges);
    o.count("corners", f.corners.size());
    o.count("segments", f.segments.size());
    if (!json) {
      std::printf("%s: mesh with %zu vertices, %zu faces, %zu edges\n", path.c_str(), mesh.numVertices(),
                  mesh.numFaces(), mesh.numEdges());
      std::printf("topology: %zu component(s), %zu boundary loop(s), Euler characteristic %ld, genus %ld%s\n", comps,
                  loops, chi, genus, comps == 1 && loops == 1 && chi == 1 ? " (a disk: gim bake needs no cut)" : "");
      std::printf("features (> %g deg): %zu sharp edges, %zu corners, %zu sharp segments\n", angle, f.numSharpEdges,
                  f.corners.size(), f.segments.size());
      std::printf("bounds (%g, %g, %g) - (%g, %g, %g)\n", b[0].x, b[0].y, b[0].z, b[1].x, b[1].y, b[1].z);
    }
  }
  if (json) std::printf("%s\n", o.text().c_str());
  return 0;
}

// ---------------------------------------------------------------------------------------------

constexpr const char* kEvalUsage = "gim eval ORIGINAL RECONSTRUCTION [--json] [--sharp-angle DEG] [--samples K]";

int runEval(int argc, char** argv) {
  Args args(argc, argv, {"sharp-angle", "samples"});
  if (args.flag("help")) {
    std::printf("%s\n\nCompares a reconstruction (a mesh file, or a .gim.exr which is remeshed first) to the\n"
                "original mesh. Distances are fractions of the original's bounding-box diagonal:\n"
                "  rms, hausdorff  symmetric, over K surface samples per mesh (default 200000) and vertices\n"
                "  psnr            20 log10(1 / rms)\n"
                "  normal error    mean and 95th percentile angle to the closest original face (degrees)\n"
                "  sharp recall    share of the original's sharp-edge length within 0.5%% of the diagonal\n"
                "                  of a sharp edge of the reconstruction\n"
                "  open edges      boundary edges of the reconstruction after welding by position\n",
                kEvalUsage);
    return 0;
  }
  const bool json = args.flag("json");
  EvalOptions eo;
  eo.sharpAngleDeg = args.real("sharp-angle", eo.sharpAngleDeg);
  const int samples = args.integer("samples", int(eo.samplesPerMesh));
  if (samples < 1) throw Error(ErrorKind::InvalidArgument, "--samples must be >= 1");
  eo.samplesPerMesh = size_t(samples);
  args.finish(2, 2, kEvalUsage);
  const std::string originalPath = args.positional()[0], reconPath = args.positional()[1];
  const SurfaceMesh original = readMesh(originalPath);
  const RenderMesh recon = isGeometryImage(reconPath) ? remesh(readGeometryImage(reconPath)).mesh
                                                      : readTriangleSoup(reconPath);
  const EvalResult r = evaluate(original, recon, eo);
  if (json) {
    JsonObject o;
    o.str("original", originalPath);
    o.str("reconstruction", reconPath);
    o.num("rms", r.rms, 8);
    o.num("hausdorff", r.hausdorff, 8);
    o.num("psnr", r.psnr, 3);
    o.num("normalMeanDeg", r.normalMeanDeg, 4);
    o.num("normalP95Deg", r.normalP95Deg, 4);
    o.num("sharpRecall", r.sharpRecall, 4);
    o.count("openEdges", r.openEdges);
    o.count("originalSharpEdges", r.originalSharpEdges);
    o.count("reconstructionSharpEdges", r.reconstructionSharpEdges);
    std::printf("%s\n", o.text().c_str());
  } else {
    std::printf("rms %.6f  hausdorff %.6f  psnr %s dB  (fractions of the diagonal %.6g)\n", r.rms, r.hausdorff,
                fixed(r.psnr, 2).c_str(), r.diagonal);
    std::printf("normal error: mean %.3f deg, 95th percentile %.3f deg\n", r.normalMeanDeg, r.normalP95Deg);
    std::printf("sharp-edge recall %.4f (%zu original / %zu reconstructed sharp edges), %zu open edges\n",
                r.sharpRecall, r.originalSharpEdges, r.reconstructionSharpEdges, r.openEdges);
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------

constexpr const char* kSceneUsage =
    "gim scene figure4|open-box|flat-grid|square-torus|pipe-hole|holed-slab -o OUT.obj|OUT.glb [--subdivision K]";

int runScene(int argc, char** argv) {
  Args args(argc, argv, {"output", "subdivision"});
  if (args.flag("help")) {
    std::printf("%s\n\nWrites a scene generated in code:\n"
                "  figure4    the paper's Figure 4 height field: 1 corner, 4 sharp segments (a disk)\n"
                "  open-box   the unit cube without its bottom face: 4 corners, 8 sharp segments (a disk)\n"
                "  flat-grid  a flat square grid, no sharp edge (a disk)\n"
                "  square-torus  the paper's cube with a cylindrical through-hole: genus 1, 8 corners,\n"
                "             14 sharp segments (--subdivision: segments around the hole, default 32)\n"
                "  pipe-hole  the paper's cube with a boss and two drilled holes (default 32 segments)\n"
                "  holed-slab a slab with K square through-holes: genus K (default 3)\n",
                kSceneUsage);
    return 0;
  }
  const std::string output = args.str("output");
  const int sub = args.integer("subdivision", 0);
  args.finish(1, 1, kSceneUsage);
  if (output.empty()) throw Error(ErrorKind::InvalidArgument, "missing -o OUT");
  if (sub < 0 || sub > 1024) throw Error(ErrorKind::InvalidArgument, "--subdivision must be between 1 and 1024");
  const std::string name = args.positional()[0];
  SurfaceMesh mesh;
  if (name == "figure4") mesh = scenes::figure4Patch(sub ? sub : 1);
  else if (name == "open-box") mesh = scenes::openBox(sub ? sub : 4);
  else if (name == "flat-grid") mesh = scenes::flatGrid(sub ? sub : 8);
  else if (name == "square-torus") mesh = scenes::squareTorus(sub ? sub : 32);
  else if (name == "pipe-hole") mesh = scenes::pipeHole(sub ? sub : 32);
  else if (name == "holed-slab") mesh = scenes::holedSlab(sub ? sub : 3);
  else
    throw Error(ErrorKind::InvalidArgument,
                "unknown scene '" + name + "' (figure4, open-box, flat-grid, square-torus, pipe-hole, holed-slab)");
  writeMesh(output, toRenderMesh(mesh));
  std::printf("wrote %s: %zu vertices, %zu faces\n", output.c_str(), mesh.numVertices(), mesh.numFaces());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" || std::string(argv[1]) == "help") {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 1 : 0;
  }
  const std::string command = argv[1];
  try {
    if (command == "bake") return runBake(argc - 2, argv + 2);
    if (command == "remesh") return runRemesh(argc - 2, argv + 2);
    if (command == "info") return runInfo(argc - 2, argv + 2);
    if (command == "eval") return runEval(argc - 2, argv + 2);
    if (command == "scene") return runScene(argc - 2, argv + 2);
#if GIM_HAVE_VULKAN
    if (command == "render") return runRender(argc - 2, argv + 2);
#endif
    std::fprintf(stderr, "gim: unknown command '%s' (try 'gim --help')\n", command.c_str());
    return 1;
  } catch (const Error& e) {
    std::fprintf(stderr, "gim %s: %s\n", command.c_str(), e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "gim %s: out of memory\n", command.c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gim %s: %s\n", command.c_str(), e.what());
    return 1;
  }
}
