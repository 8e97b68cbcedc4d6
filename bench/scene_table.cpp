// The scene table (scene_table.h). Stages: read = readScene; repair = bakeScene's time outside
// its charts (repair, budget); bake = the charts' bake stages (cut, parameterize, snap, sample);
// attrib = the rest of the charts' time (base-colour attribute images); write = .gim.exr
// (writeSceneFile) / .glb (writeSceneGlb). Peak memory: ru_maxrss of the child after the writes,
// next to its resident memory when it started (what it shares with the parent: libraries).
//
// Fidelity, both sides the same way, from the .glb each tool wrote: geometry = evaluate(
// repairedWorldMesh(input), readTriangleSoup(glb)); colour = evaluateColor(coloredSurface(input),
// coloredSurface(readScene(glb))). Vertex counts are stored vertices (sum over the file's
// primitives, instances counted once). The peer is gltfpack -noq -vc 16 -si R -se 1 (positions
// and normals as floats, colours as 16-bit: not rounded to the point of showing in the figures;
// no error limit, so that the count can be reached), R searched until
// its vertex count is within 2% of gim's (R = 1 when the input has no more vertices than gim).
#include "scene_table.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>

#include "core/error.h"
#include "eval/eval.h"
#include "export/export.h"
#include "format/format.h"
#include "io/input_scene.h"
#include "io/io.h"
#include "isolate.h"
#include "scene_glb.h"
#include "scenebake/scenebake.h"
#include "sceneeval/sceneeval.h"

namespace gim::bench {

namespace {

namespace fs = std::filesystem;

struct SceneRow {
  char name[96] = {0};
  size_t budget = 0;
  size_t nodes = 0, instances = 0, meshes = 0, inputTriangles = 0, inputVertices = 0;
  size_t charts = 0, textured = 0, samples = 0, gimVertices = 0;
  double read = 0, repair = 0, bake = 0, attrib = 0, writeExr = 0, writeGlb = 0, total = 0, peakMiB = 0;
  double startMiB = 0;  // the child's resident memory when it starts (the parent's pages, libraries)
  EvalResult gim;
  double gimColor = 0;
  // The peer.
  bool peerRan = false;
  double ratio = 0, peerSeconds = 0, peerColor = 0;
  size_t peerVertices = 0;
  int peerTries = 0;
  EvalResult peer;
  char peerNote[160] = {0};
  char error[240] = {0};
};

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void copyText(char* dst, size_t size, const std::string& s) { std::snprintf(dst, size, "%s", s.c_str()); }

// VmRSS of this process in MiB, 0 where /proc does not say.
double residentMiB() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0;
  char line[256];
  double kib = 0;
  while (std::fgets(line, sizeof line, f))
    if (std::strncmp(line, "VmRSS:", 6) == 0) kib = std::atof(line + 6);
  std::fclose(f);
  return kib / 1024.0;
}

size_t storedVertices(const InputScene& s, size_t* triangles = nullptr) {
  size_t v = 0, t = 0;
  for (const InputMesh& m : s.meshes)
    for (const InputPrimitive& p : m.primitives) v += p.points.size(), t += p.triangles.size();
  if (triangles) *triangles = t;
  return v;
}

// Runs `args` (argv[0] looked up in PATH) with stdout and stderr captured; the exit status, or
// -1 when it did not exit normally.
int runProgram(const std::vector<std::string>& args, std::string& output) {
  int fd[2];
  if (pipe(fd) != 0) return -1;
  const pid_t pid = fork();
  if (pid < 0) {
    close(fd[0]);
    close(fd[1]);
    return -1;
  }
  if (pid == 0) {
    dup2(fd[1], 1);
    dup2(fd[1], 2);
    close(fd[0]);
    close(fd[1]);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  close(fd[1]);
  output.clear();
  char buf[4096];
  for (ssize_t r; (r = read(fd[0], buf, sizeof buf)) > 0;) output.append(buf, size_t(r));
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string lastLine(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  const size_t nl = s.rfind('\n');
  return nl == std::string::npos ? s : s.substr(nl + 1);
}

// gltfpack's cli.js in the npm cache, or "" when it is not installed or node does not run.
std::string findGltfpack() {
  const char* cache = std::getenv("GIM_NPM_CACHE");
  const char* home = std::getenv("HOME");
  const std::string dir = cache && *cache ? cache : home ? std::string(home) + "/.cache/gim-npm" : "";
  const std::string cli = dir + "/node_modules/gltfpack/cli.js";
  if (dir.empty() || !fs::exists(cli)) return "";
  std::string out;
  return runProgram({"node", "--version"}, out) == 0 ? cli : "";
}

struct Input {
  std::string name;
  std::string path;
};

void measure(const Input& in, size_t budget, size_t samples, const std::string& gltfpack, const fs::path& work,
             SceneRow& row) {
  row.startMiB = residentMiB();
  const std::string stem = (work / ("row" + std::to_string(getpid()))).string();
  InputScene input;
  Scene scene;
  try {
    auto t0 = std::chrono::steady_clock::now();
    input = readScene(in.path);
    row.read = since(t0);
    row.nodes = input.nodes.size();
    row.meshes = input.meshes.size();
    row.inputVertices = storedVertices(input, &row.inputTriangles);
    SceneBakeOptions o;
    o.budget = budget;
    SceneBakeReport report;
    scene = bakeScene(input, o, &report);
    double charts = 0;
    for (const ChartReport& c : report.charts) {
      charts += c.seconds;
      row.bake += c.bake.totalSeconds();
      row.textured += c.textured;
    }
    row.attrib = charts - row.bake;
    row.repair = report.seconds - charts;
    row.instances = scene.instances().size();
    row.charts = scene.charts.size();
    row.samples = scene.totalSamples();
    t0 = std::chrono::steady_clock::now();
    writeSceneFile(stem + ".gim.exr", scene);
    row.writeExr = since(t0);
    t0 = std::chrono::steady_clock::now();
    writeSceneGlb(stem + ".glb", scene);
    row.writeGlb = since(t0);
    row.total = row.read + report.seconds + row.writeExr + row.writeGlb;
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    row.peakMiB = double(usage.ru_maxrss) / 1024.0;  // before evaluation, which is not gim's cost
  } catch (const std::exception& e) {
    copyText(row.error, sizeof row.error, e.what());
    return;
  }
  SurfaceMesh original;
  ColoredSurface originalColor;
  EvalOptions eo;
  eo.samplesPerMesh = samples;
  try {
    original = repairedWorldMesh(input);
    originalColor = coloredSurface(input);
    row.gimVertices = storedVertices(readScene(stem + ".glb"));
    row.gim = evaluate(original, readTriangleSoup(stem + ".glb"), eo);
    row.gimColor = evaluateColor(originalColor, coloredSurface(readScene(stem + ".glb")), samples).psnr;
  } catch (const std::exception& e) {
    copyText(row.error, sizeof row.error, std::string("evaluation: ") + e.what());
    return;
  }
  if (gltfpack.empty()) {
    copyText(row.peerNote, sizeof row.peerNote, "gltfpack not installed");
    return;
  }
  try {
    // gltfpack reads .gltf, .glb and .obj; anything else goes to it as the .glb of what gim read.
    std::string packInput = in.path;
    std::string ext = fs::path(in.path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".gltf" && ext != ".glb" && ext != ".obj") {
      packInput = stem + ".input.glb";
      writeFileAtomic(packInput, encodeSceneGlb(input));
    }
    // One gltfpack run at ratio r; its stored vertex count and seconds.
    auto pack = [&](double r, const std::string& out, double& seconds) {
      char ratio[32];
      std::snprintf(ratio, sizeof ratio, "%.6g", r);
      std::string log;
      const auto t0 = std::chrono::steady_clock::now();
      const int rc =
          runProgram({"node", gltfpack, "-i", packInput, "-o", out, "-noq", "-vc", "16", "-si", ratio, "-se", "1"}, log);
      seconds = since(t0);
      if (rc != 0) throw Error(ErrorKind::Io, "gltfpack -si " + std::string(ratio) + " exited " + std::to_string(rc) + ": " + lastLine(log));
      return storedVertices(readScene(out));
    };
    const double target = double(row.gimVertices);
    std::string best = stem + ".peer0.glb";
    double seconds = 0;
    size_t v = pack(1.0, best, seconds);
    row.ratio = 1.0, row.peerVertices = v, row.peerSeconds = seconds, row.peerTries = 1;
    if (double(v) > target) {
      double lo = 0, hi = 1, r = target / double(v);
      for (int i = 1; i <= 14; ++i) {
        const std::string out = stem + ".peer" + std::to_string(i) + ".glb";
        v = pack(r, out, seconds);
        ++row.peerTries;
        if (std::abs(std::log(double(v) / target)) < std::abs(std::log(double(row.peerVertices) / target)))
          best = out, row.ratio = r, row.peerVertices = v, row.peerSeconds = seconds;
        if (std::abs(double(v) / target - 1.0) < 0.02) break;
        (double(v) > target ? hi : lo) = r;
        r = 0.5 * (lo + hi);
      }
    }
    row.peer = evaluate(original, readTriangleSoup(best), eo);
    row.peerColor = evaluateColor(originalColor, coloredSurface(readScene(best)), samples).psnr;
    row.peerRan = true;
  } catch (const std::exception& e) {
    copyText(row.peerNote, sizeof row.peerNote, e.what());
  }
}

std::string fmt(const char* f, double v) {
  if (std::isinf(v)) return "inf";
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

int printSceneTable(const SceneTableOptions& options) {
  std::error_code ec;
  std::string tmpl = (fs::temp_directory_path(ec) / "gim_bench_XXXXXX").string();
  if (!mkdtemp(tmpl.data())) {
    std::printf("scene table: cannot make a temporary folder (%s)\n", std::strerror(errno));
    return 0;
  }
  const fs::path work = tmpl;
  std::vector<Input> inputs;
  for (const char* name : {"BoxTextured", "BoxInterleaved", "Duck"})
    for (const char* ext : {".gltf", ".glb"}) {
      const fs::path p = fs::path(options.gltfDir) / name / (std::string(name) + ext);
      if (!options.gltfDir.empty() && fs::exists(p)) inputs.push_back({p.filename().string(), p.string()});
    }
  for (const auto& [name, make] : std::vector<std::pair<std::string, std::function<InputScene()>>>{
           {"components.glb", componentsScene}, {"instanced.glb", instancedScene}}) {
    const std::string path = (work / name).string();
    try {
      writeFileAtomic(path, encodeSceneGlb(make()));
      inputs.push_back({name + " (generated)", path});
    } catch (const std::exception& e) {
      std::printf("scene table: %s not generated: %s\n", name.c_str(), e.what());
    }
  }
  for (const std::string& f : options.files) inputs.push_back({fs::path(f).filename().string(), f});

  const std::string gltfpack = findGltfpack();
  std::printf("\nScenes: gim = bakeScene at the budget (grid cells of all charts) -> writeSceneGlb; gp = gltfpack "
              "-noq -vc 16 -si R -se 1 with R searched for gim's stored vertex count%s. Both .glb files are read back and "
              "compared in world space with the input (geometry PSNR = 20 log10(diagonal / RMS), Hausdorff / diagonal, "
              "normal error p95, base-colour PSNR over sRGB bytes; %zu samples). Stages: repair = bakeScene outside its "
              "charts, bake = the charts' bake stages, attrib = the rest of the charts' time (base-colour images); "
              "peak = the child's ru_maxrss before evaluation (its resident memory at start in parentheses); gp s = the chosen gltfpack run, node start included.\n\n",
              gltfpack.empty() ? " (gltfpack not installed: bash tools/install-gltfpack.sh)" : "", options.samples);
  std::printf("| scene | budget | nodes / inst / meshes | input tris / verts | charts (tex) | samples | read s | repair s | "
              "bake s | attrib s | write s exr / glb | total s | peak MiB | verts gim / gp (R) | gp s | PSNR dB gim / gp | "
              "Hausdorff gim / gp | normal p95 deg gim / gp | colour PSNR dB gim / gp |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (const Input& in : inputs)
    for (size_t budget : options.budgets) {
      SceneRow row;
      const std::string died = runIsolated(row, [&](SceneRow& r) { measure(in, budget, options.samples, gltfpack, work, r); });
      if (!died.empty()) copyText(row.error, sizeof row.error, died);
      if (row.error[0] && row.gimVertices == 0 && row.charts == 0) {
        std::printf("| %s | %zu | error: %s |\n", in.name.c_str(), budget, row.error);
        std::fflush(stdout);
        continue;
      }
      if (row.error[0]) {
        std::printf("| %s | %zu | %zu charts; error: %s |\n", in.name.c_str(), budget, row.charts, row.error);
        std::fflush(stdout);
        continue;
      }
      auto both = [&](double g, double p, const char* f) {
        return fmt(f, g) + " / " + (row.peerRan ? fmt(f, p) : std::string("-"));
      };
      std::string peerVerts =
          row.peerRan ? std::to_string(row.peerVertices) + " (" + fmt("%.4g", row.ratio) + ")" : std::string(row.peerNote);
      std::printf("| %s | %zu | %zu / %zu / %zu | %zu / %zu | %zu (%zu) | %zu | %.3f | %.3f | %.3f | %.3f | %.3f / %.3f | "
                  "%.3f | %.1f (%.1f) | %zu / %s | %s | %s | %s | %s | %s |\n",
                  in.name.c_str(), budget, row.nodes, row.instances, row.meshes, row.inputTriangles, row.inputVertices,
                  row.charts, row.textured, row.samples, row.read, row.repair, row.bake, row.attrib, row.writeExr,
                  row.writeGlb, row.total, row.peakMiB, row.startMiB, row.gimVertices, peerVerts.c_str(),
                  row.peerRan ? fmt("%.2f", row.peerSeconds).c_str() : "-",
                  both(row.gim.psnr, row.peer.psnr, "%.1f").c_str(),
                  both(row.gim.hausdorff, row.peer.hausdorff, "%.4f").c_str(),
                  both(row.gim.normalP95Deg, row.peer.normalP95Deg, "%.1f").c_str(),
                  both(row.gimColor, row.peerColor, "%.1f").c_str());
      std::fflush(stdout);
    }
  fs::remove_all(work, ec);
  return 0;
}

}  // namespace gim::bench
