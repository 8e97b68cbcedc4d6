// gim: bake meshes into sharp-edge geometry images, reconstruct, inspect, evaluate, render.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <tuple>

#include "bake/bake.h"
#include "cli/args.h"
#include "cli/common.h"
#include "core/error.h"
#include "eval/eval.h"
#include "export/export.h"
#include "features/features.h"
#include "format/format.h"
#include "gim_conventions.h"
#include "io/input_scene.h"
#include "io/io.h"
#include "scenebake/scenebake.h"
#include "sceneeval/sceneeval.h"
#include "remesh/remesh.h"
#include "scenes/scenes.h"
#include "scenes/solids.h"
#if GIM_HAVE_VULKAN
#include "cli/render.h"
#endif

using namespace gim;
using gim::cli::Args;
using namespace gim::cli;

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

constexpr const char* kRemeshUsage = "gim remesh IN.gim.exr -o OUT.glb|OUT.obj";

int runRemesh(int argc, char** argv) {
  Args args(argc, argv, {"output"});
  if (args.flag("help")) {
    std::printf("%s\n\nReconstructs the mesh (paper section 3.3): one vertex per distinct octant normal of each\n"
                "pixel, quads split along their diagonal bit, each triangle corner with its octant's normal.\n"
                "  OUT.glb  the whole scene as glTF 2.0: the same nodes (names, transforms), one mesh per baked\n"
                "           mesh referenced by the same nodes, one primitive per chart, materials, and the base\n"
                "           colour as an embedded PNG with TEXCOORD_0 = the chart's grid\n"
                "  OUT.obj  every instance in world space, one triangle list\n",
                kRemeshUsage);
    return 0;
  }
  const std::string output = args.str("output");
  args.finish(1, 1, kRemeshUsage);
  if (output.empty()) throw Error(ErrorKind::InvalidArgument, "missing -o OUT.obj|OUT.glb");
  checkOutputFolder(output);
  const std::string ext = std::filesystem::path(output).extension().string();
  if (ext != ".glb" && ext != ".GLB" && ext != ".obj" && ext != ".OBJ")
    throw Error(ErrorKind::InvalidArgument, "output '" + output + "' must end in .glb or .obj");
  const Scene scene = readSceneFile(args.positional()[0]);
  size_t dropped = 0;
  for (const Chart& c : scene.charts) dropped += remesh(c.image).droppedTriangles;
  const RenderMesh world = flattenScene(scene);
  if (ext == ".glb" || ext == ".GLB") writeSceneGlb(output, scene);
  else writeMesh(output, world);
  std::printf("wrote %s: %zu charts, %zu instances, %zu vertices, %zu triangles in world space (%zu degenerate dropped)\n",
              output.c_str(), scene.charts.size(), scene.instances().size(), world.positions.size(),
              world.indices.size() / 3, dropped);
  return 0;
}

// ---------------------------------------------------------------------------------------------

struct ImageStats {
  size_t corner = 0, edge = 0, bd = 0, pass2 = 0;
  std::map<unsigned, size_t> histogram;  // distinct normals per pixel
};

ImageStats imageStats(const GeometryImage& img) {
  ImageStats st;
  for (size_t p = 0; p < img.pixels(); ++p) {
    const uint32_t snap = (img.flags[p] >> conv::kFlagSnapShift) & conv::kFlagSnapMask;
    st.corner += snap == conv::kSnapCorner;
    st.edge += snap == conv::kSnapEdge;
    st.pass2 += (img.flags[p] & conv::kFlagPass2) != 0;
    const int x = int(p % size_t(img.width)), y = int(p / size_t(img.width));
    if (x < img.width - 1 && y < img.height - 1) st.bd += (img.flags[p] & conv::kFlagDiagonalBD) != 0;
    std::set<std::tuple<float, float, float>> distinct;
    for (unsigned k = 0; k < 8; ++k) {
      const glm::vec3& nn = img.octantNormal(p, k);
      distinct.insert({nn.x, nn.y, nn.z});
    }
    ++st.histogram[unsigned(distinct.size())];
  }
  return st;
}

// Per level of a chart's LOD chain (level 0 is the chart's image): size, the bytes its part's
// pixels take uncompressed (31 channels of 4 bytes), the largest tile error and normal error.
struct LodLevelInfo {
  int n = 0;  // levels are square
  size_t samples = 0, bytes = 0;
  float maxError = 0, maxNormalErrorDeg = 0;
};

std::vector<LodLevelInfo> lodInfo(const Chart& chart) {
  std::vector<LodLevelInfo> out;
  const LodChain& lod = chart.lod;
  if (lod.empty()) return out;
  for (size_t l = 0; l < lod.levelCount(); ++l) {
    const GeometryImage& img = l == 0 ? chart.image : lod.levels[l - 1];
    LodLevelInfo li;
    li.n = img.width;
    li.samples = img.pixels();
    li.bytes = img.pixels() * 31 * 4;
    for (int j = 0; j < lod.tiles; ++j)
      for (int i = 0; i < lod.tiles; ++i) {
        const LodTile& t = lod.tile(l, i, j);
        if (t.error > li.maxError) li.maxError = t.error;
        if (t.normalErrorDeg > li.maxNormalErrorDeg) li.maxNormalErrorDeg = t.normalErrorDeg;
      }
    out.push_back(li);
  }
  return out;
}

// A finite float as a JSON number that reads back to the same float.
std::string floatJson(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", double(v));
  return buf;
}

constexpr const char* kInfoUsage = "gim info FILE [--json] [--sharp-angle DEG]";

int runInfo(int argc, char** argv) {
  Args args(argc, argv, {"sharp-angle"});
  if (args.flag("help")) {
    std::printf("%s\n\nFor a .gim.exr: resolution, metadata, snapped samples, normals per sample; per chart with a\n"
                "level-of-detail chain its levels: size, samples, bytes of the level's pixels (31 channels\n"
                "of 4 bytes, uncompressed), the largest tile error (object space) and normal error.\n"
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
    const Scene scene = readSceneFile(path);
    std::string charts = "[";
    for (size_t c = 0; c < scene.charts.size(); ++c) {
      const Chart& chart = scene.charts[c];
      const ImageStats st = imageStats(chart.image);
      JsonObject co;
      co.count("mesh", chart.mesh);
      co.count("material", chart.material);
      co.count("width", size_t(chart.image.width));
      co.count("height", size_t(chart.image.height));
      if (chart.image.square()) co.count("resolution", size_t(chart.image.width));
      co.count("samples", chart.image.pixels());
      co.count("cornerSamples", st.corner);
      co.count("edgeSamples", st.edge);
      co.add("baseColor", chart.baseColor.empty() ? std::string("null")
                                                   : "[" + std::to_string(chart.baseColor.width) + ", " +
                                                         std::to_string(chart.baseColor.height) + "]");
      std::string lod = "[";
      const std::vector<LodLevelInfo> levels = lodInfo(chart);
      for (size_t l = 0; l < levels.size(); ++l) {
        JsonObject lo;
        lo.count("level", l);
        lo.count("n", size_t(levels[l].n));
        lo.count("samples", levels[l].samples);
        lo.add("maxError", floatJson(levels[l].maxError));
        lo.add("maxNormalErrorDeg", floatJson(levels[l].maxNormalErrorDeg));
        lo.count("bytes", levels[l].bytes);
        lod += (l ? ", " : "") + lo.text();
      }
      co.add("lod", lod + "]");
      if (!levels.empty()) co.count("lodTiles", size_t(chart.lod.tiles));
      charts += (c ? ", " : "") + co.text();
      if (!json && scene.charts.size() > 1)
        std::printf("chart %zu: mesh %u '%s', material %u, %dx%d, %zu corner / %zu edge samples%s\n", c, chart.mesh,
                    printable(scene.meshes[chart.mesh].name).c_str(), chart.material, chart.image.width, chart.image.height,
                    st.corner, st.edge,
                    chart.baseColor.empty() ? "" : (", base colour " + std::to_string(chart.baseColor.width) + "x" +
                                                    std::to_string(chart.baseColor.height)).c_str());
    }
    charts += "]";
    o.str("kind", scene.charts.size() == 1 ? "geometry image" : "scene");
    const int version = readFormatVersion(path);
    o.count("version", size_t(version));
    o.count("samples", scene.totalSamples());
    o.count("charts", scene.charts.size());
    o.count("meshes", scene.meshes.size());
    o.count("nodes", scene.nodes.size());
    o.count("instances", scene.instances().size());
    o.count("materials", scene.materials.size());
    o.str("source", scene.source);
    const Bounds wb = scene.worldBounds();
    o.add("worldBboxMin", "[" + fixed(wb[0].x, 6) + ", " + fixed(wb[0].y, 6) + ", " + fixed(wb[0].z, 6) + "]");
    o.add("worldBboxMax", "[" + fixed(wb[1].x, 6) + ", " + fixed(wb[1].y, 6) + ", " + fixed(wb[1].z, 6) + "]");
    if (!json) {
      std::printf("%s: scene of %zu charts (%zu samples), %zu meshes, %zu nodes, %zu instances, %zu materials "
                  "(format version %d, source %s)\n",
                  printable(path).c_str(), scene.charts.size(), scene.totalSamples(), scene.meshes.size(),
                  scene.nodes.size(), scene.instances().size(), scene.materials.size(), version,
                  printable(scene.source).c_str());
      std::printf("world bounds (%g, %g, %g) - (%g, %g, %g)\n", wb[0].x, wb[0].y, wb[0].z, wb[1].x, wb[1].y, wb[1].z);
    }
    if (scene.charts.size() == 1) {
      // One chart: the single geometry image's details, as before scenes.
      const GeometryImage& img = scene.charts[0].image;
      const ImageStats st = imageStats(img);
      o.count("width", size_t(img.width));
      o.count("height", size_t(img.height));
      if (img.square()) o.count("resolution", size_t(img.width));
      o.num("sharpAngleDeg", img.sharpAngleDeg, 3);
      o.add("snapped", img.snapped ? "true" : "false");
      o.add("bboxMin", "[" + fixed(img.bounds[0].x, 6) + ", " + fixed(img.bounds[0].y, 6) + ", " + fixed(img.bounds[0].z, 6) + "]");
      o.add("bboxMax", "[" + fixed(img.bounds[1].x, 6) + ", " + fixed(img.bounds[1].y, 6) + ", " + fixed(img.bounds[1].z, 6) + "]");
      o.count("cornerSamples", st.corner);
      o.count("edgeSamples", st.edge);
      o.count("pass2Samples", st.pass2);
      o.count("quadsSplitBD", st.bd);
      std::string h = "{";
      for (auto [k, v] : st.histogram) h += (h.size() > 1 ? ", " : "") + jsonString(std::to_string(k)) + ": " + std::to_string(v);
      o.add("distinctNormalsPerPixel", h + "}");
      if (!json) {
        std::printf("geometry image %dx%d, sharp angle %g deg, %s\n", img.width, img.height, img.sharpAngleDeg,
                    img.snapped ? "snapped grid" : "regular grid (no snap)");
        std::printf("bounds (%g, %g, %g) - (%g, %g, %g)\n", img.bounds[0].x, img.bounds[0].y, img.bounds[0].z,
                    img.bounds[1].x, img.bounds[1].y, img.bounds[1].z);
        std::printf("samples: %zu on corners, %zu on sharp edges (%zu in pass 2); %zu quads split B-D\n", st.corner,
                    st.edge, st.pass2, st.bd);
        std::printf("distinct normals per pixel:");
        for (auto [k, v] : st.histogram) std::printf(" %u: %zu", k, v);
        std::printf("\n");
      }
    }
    if (!json)
      for (size_t c = 0; c < scene.charts.size(); ++c) {
        const std::vector<LodLevelInfo> levels = lodInfo(scene.charts[c]);
        if (levels.empty()) continue;
        std::printf("chart %zu LOD: %zu levels, %dx%d tiles\n", c, levels.size(), scene.charts[c].lod.tiles,
                    scene.charts[c].lod.tiles);
        for (size_t l = 0; l < levels.size(); ++l)
          std::printf("  level %zu: %dx%d, %zu samples, %zu bytes, max tile error %g, max normal error %g deg\n", l,
                      levels[l].n, levels[l].n, levels[l].samples, levels[l].bytes, double(levels[l].maxError),
                      double(levels[l].maxNormalErrorDeg));
      }
    o.add("chartList", charts);
  } else {
    // One clean mesh as it is; anything SurfaceMesh::build refuses as the baker repairs it.
    const InputScene input = readScene(path);
    RepairStats rs;
    const SurfaceMesh repaired = repairedWorldMesh(input, &rs);
    SurfaceMesh mesh;
    try {
      mesh = readMesh(path);
    } catch (const Error&) {
      mesh = repaired;
    }
    JsonObject ro;
    ro.count("weldedVertices", rs.weldedVertices);
    ro.count("degenerateFaces", rs.degenerateFaces);
    ro.count("duplicateFaces", rs.duplicateFaces);
    ro.count("nonManifoldEdges", rs.nonManifoldEdges);
    ro.count("nonManifoldVertices", rs.nonManifoldVertices);
    ro.count("reorientedFaces", rs.reorientedFaces);
    ro.count("flippedComponents", rs.flippedComponents);
    ro.count("components", rs.components);
    ro.count("tinyComponents", rs.tinyComponents);
    o.add("repair", ro.text());
    o.count("nodes", input.nodes.size());
    o.count("meshes", input.meshes.size());
    size_t instances = 0;
    for (const Node& n : input.nodes) instances += n.mesh >= 0;
    o.count("instances", instances);
    if (!json) {
      std::printf("%s: %zu nodes, %zu instances of %zu meshes, %zu materials, %zu textures\n", printable(path).c_str(),
                  input.nodes.size(), instances, input.meshes.size(), input.materials.size(), input.textures.size());
      std::printf("repair (as gim bake does it): %zu vertices welded, %zu degenerate and %zu duplicate faces, %zu "
                  "non-manifold edges and %zu vertices split, %zu faces reoriented, %zu components flipped, %zu "
                  "components (%zu tiny)\n",
                  rs.weldedVertices, rs.degenerateFaces, rs.duplicateFaces, rs.nonManifoldEdges, rs.nonManifoldVertices,
                  rs.reorientedFaces, rs.flippedComponents, rs.components, rs.tinyComponents);
      for (const std::string& n : input.notes) std::printf("note: %s\n", printable(n).c_str());
    }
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
      std::printf("%s: mesh with %zu vertices, %zu faces, %zu edges\n", printable(path).c_str(), mesh.numVertices(),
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
                "  open edges      boundary edges of the reconstruction after welding by position\n"
                "  colour psnr     where the original has a base-colour texture or COLOR_0: its colour at surface\n"
                "                  samples against the reconstruction's at the closest point (sRGB bytes)\n"
                "Both sides are taken in world space with every instance; scenes (.gltf .glb .gim.exr) included.\n",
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
  // Both sides in world space with every instance; an original that is not one clean mesh is
  // repaired as the baker repairs it.
  SurfaceMesh original;
  try {
    original = readMesh(originalPath);
  } catch (const Error& e) {
    if (e.kind() == ErrorKind::Io || e.kind() == ErrorKind::Parse || e.kind() == ErrorKind::InvalidArgument) throw;
    original = repairedWorldMesh(readScene(originalPath));
  }
  const RenderMesh recon = isGeometryImage(reconPath) ? flattenScene(readSceneFile(reconPath)) : readTriangleSoup(reconPath);
  const EvalResult r = evaluate(original, recon, eo);
  // Colour, where the original has any (a texture or COLOR_0): its colour at surface samples
  // against the reconstruction's at the closest point (white where it has none).
  std::optional<ColorEval> colour;
  {
    const ColoredSurface a = coloredSurface(readScene(originalPath));
    bool hasColour = false;
    for (size_t t = 0; t < a.triangles() && !hasColour; ++t) hasColour = a.texture[t] >= 0;
    for (size_t c = 0; c < a.colors.size() && !hasColour; ++c) hasColour = a.colors[c] != glm::vec4(1);
    if (hasColour) {
      const ColoredSurface b = isGeometryImage(reconPath) ? coloredSurface(readSceneFile(reconPath))
                                                          : coloredSurface(readScene(reconPath));
      colour = evaluateColor(a, b, eo.samplesPerMesh);
    }
  }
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
    o.count("nonManifoldEdges", r.nonManifoldEdges);
    o.num("flippedShare", r.flippedShare, 6);
    o.count("originalSharpEdges", r.originalSharpEdges);
    o.count("reconstructionSharpEdges", r.reconstructionSharpEdges);
    if (colour) o.num("colorPsnr", colour->psnr, 3);
    std::printf("%s\n", o.text().c_str());
  } else {
    std::printf("rms %.6f  hausdorff %.6f  psnr %s dB  (fractions of the diagonal %.6g)\n", r.rms, r.hausdorff,
                fixed(r.psnr, 2).c_str(), r.diagonal);
    std::printf("normal error: mean %.3f deg, 95th percentile %.3f deg\n", r.normalMeanDeg, r.normalP95Deg);
    std::printf("sharp-edge recall %.4f (%zu original / %zu reconstructed sharp edges), %zu open edges, "
                "%zu non-manifold edges, flipped share %.6f of the area\n",
                r.sharpRecall, r.originalSharpEdges, r.reconstructionSharpEdges, r.openEdges, r.nonManifoldEdges,
                r.flippedShare);
    if (colour) std::printf("base colour: psnr %s dB over sRGB bytes (rms %.2f)\n", fixed(colour->psnr, 2).c_str(), colour->rms);
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------

constexpr const char* kSceneUsage =
    "gim scene figure4|open-box|flat-grid|square-torus|pipe-hole|holed-slab|perforated-plate -o OUT.obj|OUT.glb [--subdivision K]";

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
                "  holed-slab a slab with K square through-holes: genus K (default 3)\n"
                "  perforated-plate  a 6 x 4 plate with 23 round holes fanned as CAD exports are: genus 23\n"
                "             (--subdivision K: 4K segments per hole, default 48)\n",
                kSceneUsage);
    return 0;
  }
  const std::string output = args.str("output");
  const int given = args.integer("subdivision", -1);
  args.finish(1, 1, kSceneUsage);
  if (output.empty()) throw Error(ErrorKind::InvalidArgument, "missing -o OUT");
  if (given != -1 && (given < 1 || given > 1024))
    throw Error(ErrorKind::InvalidArgument, "--subdivision must be between 1 and 1024");
  const int sub = given == -1 ? 0 : given;  // 0: the scene's default
  const std::string name = args.positional()[0];
  SurfaceMesh mesh;
  if (name == "figure4") mesh = scenes::figure4Patch(sub ? sub : 1);
  else if (name == "open-box") mesh = scenes::openBox(sub ? sub : 4);
  else if (name == "flat-grid") mesh = scenes::flatGrid(sub ? sub : 8);
  else if (name == "square-torus") mesh = scenes::squareTorus(sub ? sub : 32);
  else if (name == "pipe-hole") mesh = scenes::pipeHole(sub ? sub : 32);
  else if (name == "holed-slab") mesh = scenes::holedSlab(sub ? sub : 3);
  else if (name == "perforated-plate") mesh = scenes::perforatedPlate(6, 4, sub ? 4 * sub : 48);
  else
    throw Error(ErrorKind::InvalidArgument, "unknown scene '" + name +
                                                "' (figure4, open-box, flat-grid, square-torus, pipe-hole, holed-slab, "
                                                "perforated-plate)");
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
    if (command == "bake") return cli::runBake(argc - 2, argv + 2);
    if (command == "remesh") return runRemesh(argc - 2, argv + 2);
    if (command == "info") return runInfo(argc - 2, argv + 2);
    if (command == "eval") return runEval(argc - 2, argv + 2);
    if (command == "scene") return runScene(argc - 2, argv + 2);
#if GIM_HAVE_VULKAN
    if (command == "render") return runRender(argc - 2, argv + 2);
#endif
    std::fprintf(stderr, "gim: unknown command '%s' (try 'gim --help')\n", printable(command).c_str());
    return 1;
  } catch (const Error& e) {
    std::fprintf(stderr, "gim %s: %s\n", printable(command).c_str(), printable(e.what()).c_str());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "gim %s: out of memory (the input or the requested size is too large for this machine)\n",
                 printable(command).c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gim %s: %s\n", printable(command).c_str(), printable(e.what()).c_str());
    return 1;
  }
}
