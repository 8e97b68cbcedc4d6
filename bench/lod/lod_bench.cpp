// gim_lod_bench: level of detail on the GPU (engine/lod, docs/lod.md) against the full chain's
// finest level, and against a discrete meshoptimizer LOD chain as the peer. Prints two markdown
// tables of medians (wall time of a frame on this device, lavapipe in CI).
//   gim_lod_bench [--resolution N] [--frames K] [--grid G] [--pixel-error E] [--validate] [--dump DIR]
// (--dump: the full and LOD renders of table 2 as PNGs into DIR.)
// Table 1: one part (fandisk from ../shared/data when present, else the bundled square torus)
// baked at N (257) with its chain, framed, at 1024^2 and 128^2: triangles and frame time of the
// LOD render and of the full render, their ratios, the image PSNR of LOD against full, the share
// of pixels whose coverage differs (silhouette), and hole pixels (islands of background the LOD
// render encloses in surface where the full render has none: what a crack shows, holePixels).
// Table 2: a G x G grid of instances of the parts (fandisk when present, the square torus, the
// pipe-hole, a slab of genus 2), viewed from 1x to 64x the framing distance at 1024^2: the same
// columns, plus the triangles a discrete meshoptimizer chain needs for the same object-space
// error (per instance: the coarsest of meshopt_simplify's halvings whose reported error,
// meshopt_simplifyScale'd, is within the pixel error at that instance's distance).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <meshoptimizer.h>

#include "bake/bake.h"
#include "core/error.h"
#include "gimage/scene.h"
#include "io/io.h"
#include "lod/lod.h"
#include "scenes/solids.h"
#include "vk/renderer.h"

using namespace gim;

namespace {

struct Part {
  std::string name;
  SurfaceMesh mesh;
  GeometryImage image;
  LodChain lod;
  // meshoptimizer's chain: triangles and absolute error of each halving, finest first.
  std::vector<size_t> peerTriangles;
  std::vector<double> peerError;
};

Part makePart(const std::string& name, SurfaceMesh mesh, int n) {
  Part p;
  p.name = name;
  BakeOptions o;
  o.resolution = n;
  o.levels = 0;
  p.image = bake(mesh, o, nullptr, {}, nullptr, &p.lod);
  std::vector<float> xyz;
  for (const Vec3& v : mesh.positions()) xyz.insert(xyz.end(), {float(v.x), float(v.y), float(v.z)});
  std::vector<uint32_t> indices;
  for (const Triangle& t : mesh.triangles()) indices.insert(indices.end(), t.begin(), t.end());
  const float scale = meshopt_simplifyScale(xyz.data(), mesh.numVertices(), 12);
  p.peerTriangles.push_back(indices.size() / 3);
  p.peerError.push_back(0.0);
  std::vector<uint32_t> out(indices.size());
  for (size_t target = indices.size() / 2; target >= 3 * 8; target /= 2) {
    float error = 0;
    const size_t count = meshopt_simplify(out.data(), indices.data(), indices.size(), xyz.data(), mesh.numVertices(),
                                          12, target / 3 * 3, 1.0f, 0, &error);
    if (count / 3 >= p.peerTriangles.back()) continue;
    p.peerTriangles.push_back(count / 3);
    p.peerError.push_back(double(error) * scale);
  }
  p.mesh = std::move(mesh);
  return p;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

const glm::vec3 kBackground(1.0f, 0.0f, 1.0f);

bool isBackground(const vk::Image& img, size_t p) {
  return img.rgba[4 * p] == 255 && img.rgba[4 * p + 1] == 0 && img.rgba[4 * p + 2] == 255;
}

// Hole pixels of `lod` against `full`: background pixels of lod that are enclosed (not connected
// to the image border through background, 4-neighbours) in a component of which no pixel is
// background in full. A crack opens such an island; a through-hole whose rim moved a little
// does not count, as part of it is background in the full render too.
size_t holePixels(const vk::Image& lod, const vk::Image& full, std::vector<std::array<int, 4>>* boxes = nullptr) {
  const int w = lod.width, h = lod.height;
  std::vector<int> component(size_t(w) * size_t(h), -1);
  std::vector<size_t> stack;
  size_t holes = 0;
  for (size_t start = 0; start < component.size(); ++start) {
    if (component[start] >= 0 || !isBackground(lod, start)) continue;
    component[start] = int(start);
    stack.assign(1, start);
    std::vector<size_t> members;
    bool touchesBorder = false, backgroundInFull = false;
    while (!stack.empty()) {
      const size_t p = stack.back();
      stack.pop_back();
      members.push_back(p);
      const int x = int(p % size_t(w)), y = int(p / size_t(w));
      touchesBorder |= x == 0 || y == 0 || x == w - 1 || y == h - 1;
      backgroundInFull |= isBackground(full, p);
      const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
      for (int k = 0; k < 4; ++k) {
        if (nx[k] < 0 || ny[k] < 0 || nx[k] >= w || ny[k] >= h) continue;
        const size_t q = size_t(ny[k]) * size_t(w) + size_t(nx[k]);
        if (component[q] < 0 && isBackground(lod, q)) component[q] = int(start), stack.push_back(q);
      }
    }
    if (!touchesBorder && !backgroundInFull) {
      holes += members.size();
      if (boxes) {
        std::array<int, 4> b{w, h, -1, -1};
        for (size_t p : members) {
          const int x = int(p % size_t(w)), y = int(p / size_t(w));
          b = {std::min(b[0], x), std::min(b[1], y), std::max(b[2], x), std::max(b[3], y)};
        }
        boxes->push_back(b);
      }
    }
  }
  return holes;
}

struct Frame {
  vk::Image image;
  uint64_t triangles = 0;
  double ms = 0;
  std::vector<uint32_t> tilesPerLevel;
};

Frame renderFrames(vk::Renderer& r, const std::vector<vk::Draw>& draws, const vk::Camera& cam, int size, bool lod,
                   float pixelError, int frames) {
  vk::RenderOptions o;
  o.width = o.height = size;
  o.background = kBackground;
  o.lod.enabled = lod;
  o.lod.pixelError = pixelError;
  Frame f;
  f.image = r.render(draws, cam, o);  // warm-up
  std::vector<double> ms;
  for (int k = 0; k < frames; ++k) {
    f.image = r.render(draws, cam, o);
    ms.push_back(r.lastFrameStats().wallMs);
  }
  const vk::FrameStats s = r.lastFrameStats();
  f.triangles = s.triangles;
  f.tilesPerLevel = s.tilesPerLevel;
  f.ms = median(ms);
  return f;
}

struct Compared {
  double psnr = 0, silhouettePct = 0;
  size_t holes = 0;
};

Compared compare(const vk::Image& lod, const vk::Image& full) {
  Compared c;
  c.psnr = vk::compareImages(lod, full).psnr;
  const size_t pixels = size_t(lod.width) * size_t(lod.height);
  size_t differ = 0;
  for (size_t p = 0; p < pixels; ++p) differ += isBackground(lod, p) != isBackground(full, p);
  c.silhouettePct = 100.0 * double(differ) / double(pixels);
  c.holes = holePixels(lod, full);
  return c;
}

std::string levelsText(const std::vector<uint32_t>& tiles) {
  std::string s;
  for (size_t l = 0; l < tiles.size(); ++l) {
    if (l) s += '/';
    s += std::to_string(tiles[l]);
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  int n = 257, frames = 9, grid = 8;
  float pixelError = 1.0f;
  bool validate = false;
  std::string dump;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "gim_lod_bench: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--resolution") n = std::atoi(next());
    else if (a == "--frames") frames = std::atoi(next());
    else if (a == "--grid") grid = std::atoi(next());
    else if (a == "--pixel-error") pixelError = float(std::atof(next()));
    else if (a == "--validate") validate = true;
    else if (a == "--dump") dump = next();
    else {
      std::fprintf(stderr, "usage: gim_lod_bench [--resolution N] [--frames K] [--grid G] [--pixel-error E] [--validate] "
                           "[--dump DIR]\n");
      return 2;
    }
  }
  if (frames < 1 || grid < 1 || !(pixelError > 0)) {
    std::fprintf(stderr, "gim_lod_bench: --frames and --grid must be >= 1, --pixel-error > 0\n");
    return 2;
  }
  try {
    const std::filesystem::path fandisk = std::filesystem::path(GIM_SOURCE_DIR) / ".." / "shared" / "data" / "models" / "fandisk.off";
    std::vector<Part> parts;
    if (std::filesystem::exists(fandisk)) parts.push_back(makePart("fandisk", readMesh(fandisk.string()), n));
    else std::printf("(../shared/data absent: no fandisk; table 1 uses the square torus)\n");
    parts.push_back(makePart("square torus", scenes::squareTorus(32), n));
    parts.push_back(makePart("pipe-hole", scenes::pipeHole(32), n));
    parts.push_back(makePart("slab genus 2", scenes::holedSlab(2), n));

    vk::Renderer r({.validation = validate, .preferDiscrete = true});
    std::vector<vk::ChartHandle> handles;
    for (const Part& p : parts) handles.push_back(r.uploadChart(p.image, nullptr, &p.lod));
    std::printf("device: %s; %d frames after one warm-up, median wall time; pixel error %.2f; N = %d\n\n",
                r.deviceName().c_str(), frames, double(pixelError), n);

    // Table 1.
    {
      const Part& p = parts[0];
      std::printf("## %s, framed, LOD against the full %dx%d image (chain of %zu levels, %dx%d tiles)\n\n", p.name.c_str(), n, n,
                  p.lod.levelCount(), p.lod.tiles, p.lod.tiles);
      std::printf("| size | full tris | LOD tris | ratio | full ms | LOD ms | ms ratio | PSNR dB | silhouette %% | holes | tiles per level |\n");
      std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
      const std::vector<vk::Draw> draws{vk::Draw(handles[0])};
      const vk::Camera cam = vk::frame(p.image.bounds);
      for (int size : {1024, 128}) {
        const Frame full = renderFrames(r, draws, cam, size, false, pixelError, frames);
        const Frame lod = renderFrames(r, draws, cam, size, true, pixelError, frames);
        const Compared c = compare(lod.image, full.image);
        std::printf("| %d | %llu | %llu | %.2fx | %.2f | %.2f | %.2f | %.1f | %.3f | %zu | %s |\n", size,
                    (unsigned long long)full.triangles, (unsigned long long)lod.triangles,
                    double(full.triangles) / double(std::max<uint64_t>(lod.triangles, 1)), full.ms, lod.ms,
                    lod.ms / std::max(full.ms, 1e-9), c.psnr, c.silhouettePct, c.holes, levelsText(lod.tilesPerLevel).c_str());
      }
      std::printf("\n");
    }

    // Table 2: a grid of instances.
    {
      float spacing = 0;
      for (const Part& p : parts) spacing = std::max(spacing, glm::length(p.image.bounds[1] - p.image.bounds[0]));
      spacing *= 1.2f;
      std::vector<vk::Draw> draws;
      std::vector<size_t> partOf;
      Bounds all{glm::vec3(INFINITY), glm::vec3(-INFINITY)};
      for (int j = 0; j < grid; ++j)
        for (int i = 0; i < grid; ++i) {
          const size_t k = size_t(j * grid + i) % parts.size();
          const Part& p = parts[k];
          const glm::vec3 centre = 0.5f * (p.image.bounds[0] + p.image.bounds[1]);
          glm::mat4 model(1.0f);
          model[3] = glm::vec4(glm::vec3(float(i) * spacing, float(j) * spacing, 0.0f) - centre, 1.0f);
          draws.push_back(vk::Draw(handles[k], model));
          partOf.push_back(k);
          all = merge(all, Bounds{glm::vec3(model * glm::vec4(p.image.bounds[0], 1.0f)),
                                  glm::vec3(model * glm::vec4(p.image.bounds[1], 1.0f))});
        }
      const vk::Camera fit = vk::frame(all);
      const float d0 = glm::length(fit.eye - fit.target);
      std::printf("## %dx%d instances of %zu parts at 1024x1024, distance in framing distances\n\n", grid, grid, parts.size());
      std::printf("| distance | full tris | LOD tris | meshopt tris | full ms | LOD ms | PSNR dB | silhouette %% | holes | tiles per level |\n");
      std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
      for (float m : {1.0f, 2.0f, 4.0f, 8.0f, 16.0f, 32.0f, 64.0f}) {
        const vk::Camera cam = vk::frame(all, vk::kDefaultAzimuthDeg, vk::kDefaultElevationDeg, m * d0);
        const Frame full = renderFrames(r, draws, cam, 1024, false, pixelError, frames);
        const Frame lod = renderFrames(r, draws, cam, 1024, true, pixelError, frames);
        const Compared c = compare(lod.image, full.image);
        if (!dump.empty()) {
          vk::writePng(dump + "/grid_" + std::to_string(int(m)) + "x_full.png", full.image);
          vk::writePng(dump + "/grid_" + std::to_string(int(m)) + "x_lod.png", lod.image);
          std::vector<std::array<int, 4>> boxes;
          holePixels(lod.image, full.image, &boxes);
          for (const auto& b : boxes) std::printf("(hole at x %d..%d, y %d..%d)\n", b[0], b[2], b[1], b[3]);
        }
        // The peer: per instance the coarsest meshopt level within the same pixel error.
        size_t peer = 0;
        const float projScale = 1.0f / std::tan(0.5f * glm::radians(cam.fovYDeg));
        for (size_t d = 0; d < draws.size(); ++d) {
          const Part& p = parts[partOf[d]];
          const glm::vec3 c0 = glm::vec3(draws[d].model * glm::vec4(0.5f * (p.image.bounds[0] + p.image.bounds[1]), 1.0f));
          const float radius = 0.5f * glm::length(p.image.bounds[1] - p.image.bounds[0]);
          const float dist = std::max(glm::length(c0 - cam.eye) - radius, cam.zNear);
          const double allowed = double(pixelError) * dist / (projScale * 1024.0 * 0.5);
          size_t pick = 0;
          for (size_t l = 0; l < p.peerError.size(); ++l)
            if (p.peerError[l] <= allowed) pick = l;
          peer += p.peerTriangles[pick];
        }
        std::printf("| %gx | %llu | %llu | %zu | %.2f | %.2f | %.1f | %.3f | %zu | %s |\n", double(m),
                    (unsigned long long)full.triangles, (unsigned long long)lod.triangles, peer, full.ms, lod.ms, c.psnr,
                    c.silhouettePct, c.holes, levelsText(lod.tilesPerLevel).c_str());
      }
      std::printf("\nmeshopt tris: meshopt_simplify halvings of each part's input mesh, the coarsest whose reported error "
                  "(x meshopt_simplifyScale) is within the pixel error at the instance's distance (the input meshes are "
                  "the peer's finest level; the geometry images' finest level has %d x %d x 2 triangles)\n", n - 1, n - 1);
    }
    if (validate && r.validationMessages() != 0) {
      std::fprintf(stderr, "gim_lod_bench: %u validation messages\n", r.validationMessages());
      return 1;
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "gim_lod_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
