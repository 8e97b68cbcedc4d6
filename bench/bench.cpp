// gim_bench: bake time per stage, peak memory and reconstruction quality, snap vs. --no-snap,
// printed as a markdown table. Each configuration runs in a child process so that its peak
// resident memory is its own (getrusage of the child).
//
//   gim_bench [--resolutions 17,33,65,129,257] [--samples K] [--models DIR] [--big] [MESH ...]
//   gim_bench --scenes [--budgets 1024,4096,16384,262144] [--samples K] [SCENE ...]
//
// Generated scenes (disks and the paper's solids) and the bundled scene always run; the models
// of ../shared/data/models (or --models DIR) join them when present, and so do mesh files named
// on the command line. --big adds a 1M-triangle open box at 257 x 257. Next to the geometry
// images, meshoptimizer's simplifier (when built with it) reduces the original to the geometry
// image's vertex count (N x N) for the same quality figures.
//
// After it comes the scene table (scene_table.h): the Khronos samples of ../shared/data/gltf
// when present, two generated scenes and the .gltf/.glb files named on the command line, each
// baked at every budget of --budgets, next to gltfpack -si R at the same vertex count.
// --scenes prints the scene table alone (and takes every file named as a scene); --no-scenes
// the single-mesh table alone.
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "bake/bake.h"
#include "core/error.h"
#include "eval/eval.h"
#include "io/input_scene.h"
#include "io/io.h"
#include "remesh/remesh.h"
#include "repair/repair.h"
#include "scenes/scenes.h"
#include "scenes/solids.h"
#include "isolate.h"
#include "scene_table.h"
#if GIM_HAVE_MESHOPT
#include <meshoptimizer.h>
#endif

using namespace gim;

namespace {

struct Model {
  std::string name;
  std::function<SurfaceMesh()> make;
};

// A one-mesh file read as gim bake reads it (readScene), its one component repaired (repairSoup).
SurfaceMesh readRepaired(const std::string& path) {
  const InputScene scene = readScene(path);
  if (scene.meshes.size() != 1 || scene.meshes[0].primitives.size() != 1)
    throw Error(ErrorKind::InvalidArgument, path + ": not one mesh of one primitive, the benchmark bakes one");
  const InputPrimitive& prim = scene.meshes[0].primitives[0];
  std::vector<RepairedComponent> parts = repairSoup(prim.points, prim.triangles, path);
  if (parts.size() != 1)
    throw Error(ErrorKind::InvalidArgument, path + ": " + std::to_string(parts.size()) + " components after repair, the benchmark bakes one");
  return std::move(parts[0].mesh);
}

struct Row {
  double read = 0, param = 0, features = 0, snap = 0, sample = 0, remesh = 0, total = 0;
  double peakMiB = 0;
  size_t faces = 0, outTriangles = 0, cutEdges = 0;
  EvalResult snapped, plain, simplified;
  size_t simplifiedVertices = 0;  // 0: no meshoptimizer, or nothing to simplify
  // --charts auto at the same sample count (bakeCharts with N x N samples).
  EvalResult multi;
  size_t multiCharts = 0, multiSamples = 0;
  double multiSeconds = 0;
  char multiError[160] = {0};
  char error[200] = {0};
};

double stage(const BakeReport& r, const char* name) {
  for (const StageTime& t : r.times)
    if (t.stage == name) return t.seconds;
  return 0;
}

#if GIM_HAVE_MESHOPT
// meshoptimizer's simplifier down to at most `target` vertices, with smooth (area-weighted)
// vertex normals: the conventional way to reach a vertex budget.
RenderMesh simplifyTo(const SurfaceMesh& mesh, size_t target) {
  std::vector<float> xyz;
  xyz.reserve(mesh.numVertices() * 3);
  for (const Vec3& p : mesh.positions()) xyz.insert(xyz.end(), {float(p.x), float(p.y), float(p.z)});
  std::vector<uint32_t> indices;
  for (const Triangle& t : mesh.triangles()) indices.insert(indices.end(), t.begin(), t.end());
  // Aim at the index count of a mesh with `target` vertices (about 2 triangles a vertex), then
  // shrink the aim until the vertex count fits.
  size_t targetIndices = std::min(indices.size(), target * 6);
  std::vector<uint32_t> out(indices.size());
  size_t count = 0;
  for (int attempt = 0; attempt < 12; ++attempt) {
    count = meshopt_simplify(out.data(), indices.data(), indices.size(), xyz.data(), mesh.numVertices(),
                             sizeof(float) * 3, targetIndices, 1.0f, 0, nullptr);
    std::vector<uint8_t> used(mesh.numVertices(), 0);
    size_t vertices = 0;
    for (size_t i = 0; i < count; ++i)
      if (!used[out[i]]) used[out[i]] = 1, ++vertices;
    if (vertices <= target) break;
    targetIndices = size_t(double(targetIndices) * double(target) / double(vertices) * 0.98);
  }
  out.resize(count);
  RenderMesh simple;
  std::vector<uint32_t> remap(mesh.numVertices(), kInvalid);
  std::vector<glm::dvec3> normalSum;
  for (uint32_t v : out)
    if (remap[v] == kInvalid) {
      remap[v] = uint32_t(simple.positions.size());
      simple.positions.push_back(glm::vec3(mesh.position(Vertex(v))));
      normalSum.push_back(glm::dvec3(0));
    }
  for (size_t t = 0; t + 2 < out.size(); t += 3) {
    const Vec3 a = mesh.position(Vertex(out[t])), b = mesh.position(Vertex(out[t + 1])),
               c = mesh.position(Vertex(out[t + 2]));
    const Vec3 areaNormal = glm::cross(b - a, c - a);
    for (size_t k = 0; k < 3; ++k) {
      simple.indices.push_back(remap[out[t + k]]);
      normalSum[remap[out[t + k]]] += areaNormal;
    }
  }
  for (const glm::dvec3& ns : normalSum) {
    const double len = glm::length(ns);
    simple.normals.push_back(len > 0 ? glm::vec3(ns / len) : glm::vec3(0, 0, 1));
  }
  return simple;
}
#endif

// Runs in the child: bake with snapping (timed), remesh, evaluate; bake without snapping, evaluate.
void measure(const Model& model, int n, size_t samples, Row& row) {
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const SurfaceMesh mesh = model.make();
    row.read = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    row.faces = mesh.numFaces();
    BakeOptions o;
    o.resolution = n;
    BakeReport report;
    const GeometryImage image = bake(mesh, o, &report);
    row.param = stage(report, "parameterize");
    row.features = stage(report, "features");
    row.snap = stage(report, "snap");
    row.sample = stage(report, "sample");
    const auto t1 = std::chrono::steady_clock::now();
    const RemeshResult rm = remesh(image);
    row.remesh = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    row.total = report.totalSeconds() + row.remesh;
    row.outTriangles = rm.mesh.indices.size() / 3;
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    row.peakMiB = double(usage.ru_maxrss) / 1024.0;  // before evaluation, which is not the baker's cost
    EvalOptions eo;
    eo.samplesPerMesh = samples;
    row.snapped = evaluate(mesh, rm.mesh, eo);
    o.snap = false;
    row.plain = evaluate(mesh, remesh(bake(mesh, o)).mesh, eo);
    row.cutEdges = report.cutEdges;
    try {
      const auto t2 = std::chrono::steady_clock::now();
      BakeOptions mo;
      const std::vector<ChartBake> charts = bakeCharts(mesh, mo, size_t(n) * size_t(n));
      const RenderMesh all = remeshCharts(charts);
      for (const ChartBake& c : charts) row.multiSamples += c.image.pixels();
      row.multiSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t2).count();
      row.multiCharts = charts.size();
      row.multi = evaluate(mesh, all, eo);
    } catch (const std::exception& e) {
      std::snprintf(row.multiError, sizeof row.multiError, "%s", e.what());
    }
#if GIM_HAVE_MESHOPT
    const size_t target = size_t(n) * size_t(n);
    if (mesh.numVertices() > target) {
      const RenderMesh simple = simplifyTo(mesh, target);
      row.simplifiedVertices = simple.positions.size();
      row.simplified = evaluate(mesh, simple, eo);
    }
#endif
  } catch (const std::exception& e) {
    std::snprintf(row.error, sizeof row.error, "%s", e.what());
  }
}

Row runIsolated(const Model& model, int n, size_t samples) {
  Row row;
  const std::string died = bench::runIsolated(row, [&](Row& r) { measure(model, n, samples, r); });
  if (!died.empty()) std::snprintf(row.error, sizeof row.error, "%s", died.c_str());
  return row;
}

std::vector<int> parseList(const std::string& s) {
  std::vector<int> out;
  size_t i = 0;
  while (i < s.size()) {
    const size_t j = s.find(',', i);
    out.push_back(std::stoi(s.substr(i, j == std::string::npos ? std::string::npos : j - i)));
    if (j == std::string::npos) break;
    i = j + 1;
  }
  return out;
}

// A meshoptimizer figure of a row, or "-" where there was nothing to simplify.
std::string moptText(const Row& r, double v, const char* fmt) {
  if (!r.simplifiedVertices) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> resolutions = {17, 33, 65, 129, 257};
  size_t samples = 50000;
  bool big = false, scenesOnly = false, meshesOnly = false;
  bench::SceneTableOptions sceneOptions;
  sceneOptions.gltfDir = GIM_SOURCE_DIR "/../shared/data/gltf";
  std::vector<std::string> files;
  std::string modelsDir = GIM_SOURCE_DIR "/../shared/data/models";
  std::vector<Model> models = {
      {"figure4 (sub 4)", [] { return scenes::figure4Patch(4); }},
      {"open box (sub 8)", [] { return scenes::openBox(8); }},
      {"open box (sub 32)", [] { return scenes::openBox(32); }},
      {"square torus (32)", [] { return scenes::squareTorus(32); }},
      {"pipe-hole (32)", [] { return scenes::pipeHole(32); }},
      {"holed slab (genus 3)", [] { return scenes::holedSlab(3); }},
      {"perforated plate (genus 23)", [] { return scenes::perforatedPlate(); }},
  };
  // The bundled default scene, when run from a source tree.
  for (const char* bundled : {"scenes/open_box.obj", GIM_SOURCE_DIR "/scenes/open_box.obj"})
    if (std::filesystem::exists(bundled)) {
      const std::string path = bundled;
      models.push_back({"scenes/open_box.obj", [path] { return readMesh(path); }});
      break;
    }
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--resolutions" && i + 1 < argc) resolutions = parseList(argv[++i]);
    else if (a == "--models" && i + 1 < argc) modelsDir = argv[++i];
    else if (a == "--big") big = true;
    else if (a == "--samples" && i + 1 < argc) samples = size_t(std::stoul(argv[++i]));
    else if (a == "--scenes") scenesOnly = true;
    else if (a == "--no-scenes") meshesOnly = true;
    else if (a == "--budgets" && i + 1 < argc) {
      sceneOptions.budgets.clear();
      for (int b : parseList(argv[++i])) sceneOptions.budgets.push_back(size_t(std::max(b, 1)));
    } else if (a == "--help" || a == "-h") {
      std::printf("usage: gim_bench [--resolutions 17,33,65,129,257] [--samples K] [--models DIR] [--big] [--no-scenes] "
                  "[MESH ...]\n       gim_bench --scenes [--budgets 1024,4096,16384,262144] [--samples K] [SCENE ...]\n");
      return 0;
    } else files.push_back(a);
  }
  sceneOptions.samples = samples;
  for (const std::string& path : files) {
    const std::string ext = std::filesystem::path(path).extension().string();
    if (scenesOnly || ext == ".gltf" || ext == ".glb" || ext == ".GLTF" || ext == ".GLB") sceneOptions.files.push_back(path);
    else models.push_back({std::filesystem::path(path).filename().string(), [path] { return readMesh(path); }});
  }
  if (scenesOnly) return bench::printSceneTable(sceneOptions);

  for (const char* name : {"fandisk.off", "block.off", "trimesh_plate_holes.obj", "trimesh_round.obj",
                           "rocker_arm_2500.off", "sharp_sphere.off", "bunny.off", "spot.obj"}) {
    const std::string path = modelsDir + "/" + name;
    if (std::filesystem::exists(path)) models.push_back({name, [path] { return readMesh(path); }});
  }
  // CAD parts whose files need gim bake's repair (vertices where several boundary fans meet).
  for (const char* name : {"trimesh_angle_block.obj", "trimesh_featuretype.obj"}) {
    const std::string path = modelsDir + "/" + name;
    if (std::filesystem::exists(path)) models.push_back({name, [path] { return readRepaired(path); }});
  }
  if (big) models.push_back({"open box 1M (sub 317)", [] { return scenes::openBox(317); }});

  std::printf("gim = snapped geometry image, plain = --no-snap, mopt = meshoptimizer's meshopt_simplify to at most "
              "N x N vertices (smooth normals)%s\n\n",
#if GIM_HAVE_MESHOPT
              "");
#else
              " (not built: no meshoptimizer)");
#endif
  std::printf("| model | N | faces | cut edges | out tris | param s | features s | snap s | sample s | remesh s | total s | "
              "peak MiB | open edges gim / plain | RMS gim / plain / mopt | Hausdorff gim / plain / mopt | "
              "normal mean deg gim / plain / mopt | sharp recall gim / plain / mopt |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  std::vector<std::pair<std::string, std::pair<int, Row>>> done;
  for (const Model& m : models) {
    const bool isBig = m.name.rfind("open box 1M", 0) == 0;
    for (int n : resolutions) {
      if (isBig && n != 257) continue;
      const Row r = runIsolated(m, n, samples);
      done.push_back({m.name, {n, r}});
      if (r.error[0]) {
        std::printf("| %s | %d | error: %s |\n", m.name.c_str(), n, r.error);
        std::fflush(stdout);
        continue;
      }
      std::printf("| %s | %d | %zu | %zu | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.1f | %zu / %zu | "
                  "%.5f / %.5f / %s | %.4f / %.4f / %s | %.2f / %.2f / %s | %.3f / %.3f / %s |\n",
                  m.name.c_str(), n, r.faces, r.cutEdges, r.outTriangles, r.param, r.features, r.snap, r.sample,
                  r.remesh, r.total, r.peakMiB, r.snapped.openEdges, r.plain.openEdges, r.snapped.rms, r.plain.rms,
                  moptText(r, r.simplified.rms, "%.5f").c_str(), r.snapped.hausdorff, r.plain.hausdorff,
                  moptText(r, r.simplified.hausdorff, "%.4f").c_str(), r.snapped.normalMeanDeg, r.plain.normalMeanDeg,
                  moptText(r, r.simplified.normalMeanDeg, "%.2f").c_str(), r.snapped.sharpRecall, r.plain.sharpRecall,
                  moptText(r, r.simplified.sharpRecall, "%.3f").c_str());
      std::fflush(stdout);
    }
  }
  // Multi-chart (issue 9): --charts 1, --charts auto and meshoptimizer at the same sample count.
  std::printf("\n1 = one square chart (the paper), auto = a chart per region bounded by sharp edges (bakeCharts, "
              "N x N samples in all), mopt = meshopt_simplify to N x N vertices; PSNR = 20 log10(1 / rms), rms a "
              "fraction of the diagonal; flipped = share of the area facing against the original\n\n");
  std::printf("| model | N | charts | samples 1 / auto | bake s 1 / auto | PSNR 1 / auto / mopt | Hausdorff 1 / auto / mopt | "
              "normal p95 deg 1 / auto / mopt | sharp recall 1 / auto / mopt | flipped 1 / auto | "
              "open + non-manifold edges 1 / auto |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& [name, nr] : done) {
    const auto& [n, r] = nr;
    if (r.error[0]) continue;
    if (r.multiError[0]) {
      std::printf("| %s | %d | auto: %s |\n", name.c_str(), n, r.multiError);
      continue;
    }
    std::printf("| %s | %d | %zu | %d / %zu | %.2f / %.2f | %.1f / %.1f / %s | %.5f / %.5f / %s | %.2f / %.2f / %s | "
                "%.4f / %.4f / %s | %.1e / %.1e | %zu / %zu |\n",
                name.c_str(), n, r.multiCharts, n * n, r.multiSamples, r.total, r.multiSeconds, r.snapped.psnr,
                r.multi.psnr, moptText(r, r.simplified.psnr, "%.1f").c_str(), r.snapped.hausdorff, r.multi.hausdorff,
                moptText(r, r.simplified.hausdorff, "%.5f").c_str(), r.snapped.normalP95Deg, r.multi.normalP95Deg,
                moptText(r, r.simplified.normalP95Deg, "%.2f").c_str(), r.snapped.sharpRecall, r.multi.sharpRecall,
                moptText(r, r.simplified.sharpRecall, "%.4f").c_str(), r.snapped.flippedShare, r.multi.flippedShare,
                r.snapped.openEdges + r.snapped.nonManifoldEdges, r.multi.openEdges + r.multi.nonManifoldEdges);
  }
  std::fflush(stdout);
  if (!meshesOnly) bench::printSceneTable(sceneOptions);
  return 0;
}
