// gim_bench: bake time per stage, peak memory and reconstruction quality, snap vs. --no-snap,
// printed as a markdown table. Each configuration runs in a child process so that its peak
// resident memory is its own (getrusage of the child).
//
//   gim_bench [--resolutions 17,33,65,129] [--samples K] [--models DIR] [MESH ...]
//
// Generated disk scenes always run; mesh files named on the command line (disks) join them.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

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
#include "io/io.h"
#include "remesh/remesh.h"
#include "scenes/scenes.h"

using namespace gim;

namespace {

struct Model {
  std::string name;
  std::function<SurfaceMesh()> make;
};

struct Row {
  double read = 0, param = 0, features = 0, snap = 0, sample = 0, remesh = 0, total = 0;
  double peakMiB = 0;
  size_t faces = 0, outTriangles = 0;
  EvalResult snapped, plain;
  char error[200] = {0};
};

double stage(const BakeReport& r, const char* name) {
  for (const StageTime& t : r.times)
    if (t.stage == name) return t.seconds;
  return 0;
}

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
  } catch (const std::exception& e) {
    std::snprintf(row.error, sizeof row.error, "%s", e.what());
  }
}

Row runIsolated(const Model& model, int n, size_t samples) {
  Row row;
  int fd[2];
  if (pipe(fd) != 0) {
    std::snprintf(row.error, sizeof row.error, "pipe failed");
    return row;
  }
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    Row r;
    measure(model, n, samples, r);
    const char* p = reinterpret_cast<const char*>(&r);
    size_t left = sizeof r;
    while (left > 0) {
      const ssize_t w = write(fd[1], p, left);
      if (w <= 0) break;
      p += w;
      left -= size_t(w);
    }
    close(fd[1]);
    _exit(0);
  }
  close(fd[1]);
  char* p = reinterpret_cast<char*>(&row);
  size_t got = 0;
  while (got < sizeof row) {
    const ssize_t r = read(fd[0], p + got, sizeof row - got);
    if (r <= 0) break;
    got += size_t(r);
  }
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (got != sizeof row) std::snprintf(row.error, sizeof row.error, "child died (status %d)", status);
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

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> resolutions = {17, 33, 65, 129};
  size_t samples = 50000;
  std::vector<Model> models = {
      {"figure4 (sub 4)", [] { return scenes::figure4Patch(4); }},
      {"open box (sub 8)", [] { return scenes::openBox(8); }},
      {"open box (sub 32)", [] { return scenes::openBox(32); }},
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
    else if (a == "--samples" && i + 1 < argc) samples = size_t(std::stoul(argv[++i]));
    else if (a == "--help" || a == "-h") {
      std::printf("usage: gim_bench [--resolutions 17,33,65,129] [--samples K] [MESH ...]\n");
      return 0;
    } else {
      const std::string path = a;
      models.push_back({std::filesystem::path(path).filename().string(), [path] { return readMesh(path); }});
    }
  }

  std::printf("| model | N | faces | out tris | param s | features s | snap s | sample s | remesh s | total s | "
              "peak MiB | RMS snap / plain | Hausdorff snap / plain | normal mean deg snap / plain | "
              "sharp recall snap / plain |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (const Model& m : models) {
    for (int n : resolutions) {
      const Row r = runIsolated(m, n, samples);
      if (r.error[0]) {
        std::printf("| %s | %d | error: %s |\n", m.name.c_str(), n, r.error);
        continue;
      }
      std::printf("| %s | %d | %zu | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.1f | %.5f / %.5f | "
                  "%.4f / %.4f | %.2f / %.2f | %.3f / %.3f |\n",
                  m.name.c_str(), n, r.faces, r.outTriangles, r.param, r.features, r.snap, r.sample, r.remesh,
                  r.total, r.peakMiB, r.snapped.rms, r.plain.rms, r.snapped.hausdorff, r.plain.hausdorff,
                  r.snapped.normalMeanDeg, r.plain.normalMeanDeg, r.snapped.sharpRecall, r.plain.sharpRecall);
      std::fflush(stdout);
    }
  }
  return 0;
}
