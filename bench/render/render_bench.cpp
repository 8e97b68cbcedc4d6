// gim_render_bench: GPU time of the draw (timestamps) and wall time of the frame, image-driven
// (triangle stream + vertex pulling from the geometry image) against conventional (indexed
// vertex buffers of remesh() of the same image: the same triangles in the same order, the same
// pipeline state and fragment shader), 1024 x 1024 output. Prints a markdown table of medians.
//   gim_render_bench [--frames F] [--warmup W] [--size S]... [--scene wavy|openbox]... [--instances K] [--validate]
// Scenes: `openbox`, the bundled open box baked at each size (sharp edges: pixels on them hold
// several octant normals, so remesh() makes several vertices there); `wavy`, a smooth synthetic
// height field (one normal per pixel, one vertex per pixel).
// Frames alternate between the two paths (Renderer::drawTimes), W warm-up frames each, then F
// measured ones each, so load from other processes drifting over time hits both paths alike.
// The stream is built once per image, outside the frames: its compute time is its own column.
// Second table (skipped with --instances 0): a scene of the two charts at the first size drawn
// as a K x K grid of instances (turned, every third mirrored): the one upload, a frame of the
// uploaded draw list (render(), read-back included) and a frame that uploads every time
// (renderScene()), wall-clock medians.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "bake/bake.h"
#include "core/error.h"
#include "gimage/scene.h"
#include "remesh/remesh.h"
#include "scenes/scenes.h"
#include "vk/renderer.h"

using namespace gim;

namespace {

// A smooth wavy height field over the unit square with analytic normals, the same in all 8
// octants (so remesh() welds one vertex per pixel, like a conventional indexed mesh).
GeometryImage wavyImage(int n) {
  GeometryImage image;
  image.width = image.height = n;
  image.position.resize(image.pixels());
  image.normal.resize(image.pixels() * 8);
  image.flags.resize(image.pixels());
  const float k = 6.0f * 3.14159265f, a = 0.05f;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float u = float(x) / float(n - 1), v = float(y) / float(n - 1);
      const size_t p = size_t(y) * n + x;
      image.position[p] = glm::vec3(u, v, a * std::sin(k * u) * std::cos(k * v));
      const glm::vec3 normal = glm::normalize(
          glm::vec3(-a * k * std::cos(k * u) * std::cos(k * v), a * k * std::sin(k * u) * std::sin(k * v), 1.0f));
      for (int o = 0; o < 8; ++o) image.normal[p * 8 + o] = normal;
      image.flags[p] = ((x + y) & 1) ? 1u : 0u;
    }
  image.bounds = {glm::vec3(0, 0, -a), glm::vec3(1, 1, a)};
  return image;
}

GeometryImage sceneImage(const std::string& scene, int n) {
  if (scene == "wavy") return wavyImage(n);
  BakeOptions options;
  options.resolution = n;
  return bake(scenes::openBox(), options);
}

// Charts 0 (openbox) and 1 (wavy) at size n, instanced on a k x k grid with a 90 degree turn
// per step and every third instance mirrored in x.
Scene instancedScene(int n, int k) {
  Scene scene;
  scene.source = "instanced";
  for (const char* name : {"openbox", "wavy"}) {
    scene.meshes.push_back(SceneMesh{name, {uint32_t(scene.charts.size())}});
    scene.charts.push_back(Chart{sceneImage(name, n), uint32_t(scene.charts.size()), uint32_t(scene.charts.size()), {}, {}});
    Material material{name};
    material.baseColorFactor = scene.charts.size() == 1 ? glm::vec4(0.9f, 0.6f, 0.3f, 1.0f) : glm::vec4(0.4f, 0.6f, 0.9f, 1.0f);
    scene.materials.push_back(material);
  }
  for (int i = 0; i < k * k; ++i) {
    Node node;
    node.name = "instance " + std::to_string(i);
    node.mesh = i % 2;
    node.translation = glm::dvec3(1.5 * (i % k), 1.5 * (i / k), 0.0);
    node.rotation = glm::angleAxis(glm::radians(90.0 * i), glm::dvec3(0.0, 0.0, 1.0));
    if (i % 3 == 2) node.scale = glm::dvec3(-1.0, 1.0, 1.0);
    scene.roots.push_back(uint32_t(scene.nodes.size()));
    scene.nodes.push_back(node);
  }
  return scene;
}

template <class F>
double wallMs(F&& f) {
  const auto start = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

int parsePositive(const char* option, const char* value) {
  char* end = nullptr;
  const long v = std::strtol(value, &end, 10);
  if (!*value || *end || v < 1 || v > 100000)
    throw Error(ErrorKind::InvalidArgument, std::string(option) + ": '" + value + "' is not a positive integer");
  return int(v);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    int frames = 50, warmup = 10, instances = 4;
    bool validate = false;
    std::vector<int> sizes;
    std::vector<std::string> sceneNames;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--instances" && i + 1 < argc && std::string(argv[i + 1]) == "0") {
        instances = 0;
        ++i;
      } else if ((a == "--frames" || a == "--warmup" || a == "--size" || a == "--instances") && i + 1 < argc) {
        const int v = parsePositive(argv[i], argv[i + 1]);
        ++i;
        if (a == "--frames") frames = v;
        else if (a == "--warmup") warmup = v;
        else if (a == "--instances") instances = std::min(v, 64);
        else sizes.push_back(v);
      } else if (a == "--scene" && i + 1 < argc && (std::string(argv[i + 1]) == "wavy" || std::string(argv[i + 1]) == "openbox")) {
        sceneNames.push_back(argv[++i]);
      } else if (a == "--validate") {
        validate = true;
      } else {
        std::fprintf(stderr, "usage: gim_render_bench [--frames F] [--warmup W] [--size S]... "
                             "[--scene wavy|openbox]... [--instances K] [--validate]\n");
        return a == "--help" ? 0 : 1;
      }
    }
    if (sizes.empty()) sizes = {129, 257, 1025};
    if (sceneNames.empty()) sceneNames = {"openbox", "wavy"};

    vk::Renderer renderer(vk::RendererOptions{.validation = validate});
    vk::RenderOptions options;
    options.width = options.height = 1024;
    std::printf("device: %s; output %dx%d, lit; medians over %d frames per path after %d warm-up, paths alternating\n\n",
                renderer.deviceName().c_str(), options.width, options.height, frames, warmup);
    std::printf("| scene | image | triangles | vertices | stream build, once (ms) | draw, image-driven (ms) "
                "| draw, conventional (ms) | ratio | frame, image-driven (ms) | frame, conventional (ms) | ratio |\n");
    std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const std::string& sceneName : sceneNames)
      for (int n : sizes) {
        const GeometryImage image = sceneImage(sceneName, n);
        const RemeshResult cpu = remesh(image);
        const vk::Camera camera = vk::frame(image.bounds);
        const vk::Renderer::DrawTimes t = renderer.drawTimes(image, cpu.mesh, camera, options, warmup + frames);
        auto measured = [&](const std::vector<double>& v) {
          return median(std::vector<double>(v.begin() + warmup, v.end()));
        };
        const double gpuA = measured(t.image.gpuMs), gpuB = measured(t.mesh.gpuMs);
        const double wallA = measured(t.image.wallMs), wallB = measured(t.mesh.wallMs);
        std::printf("| %s | %dx%d | %zu | %zu | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n", sceneName.c_str(), n, n,
                    cpu.mesh.indices.size() / 3, cpu.mesh.positions.size(), t.streamGpuMs, gpuA, gpuB, gpuA / gpuB, wallA,
                    wallB, wallA / wallB);
        std::fflush(stdout);
      }
    if (instances > 0) {
      const int n = sizes.front();
      const Scene scene = instancedScene(n, instances);
      const vk::Camera camera = vk::frame(scene.worldBounds());
      std::printf("\n| scene | charts | draws | triangles | upload, once (ms) | frame, uploaded (ms) "
                  "| frame, uploading (ms) |\n|---|---:|---:|---:|---:|---:|---:|\n");
      std::vector<double> uploaded, uploading;
      double uploadMs = 0.0;
      size_t triangles = 0, draws = 0;
      {
        std::optional<vk::SceneUpload> upload;
        uploadMs = wallMs([&] { upload.emplace(renderer, scene); });
        draws = upload->draws().size();
        for (const vk::Draw& draw : upload->draws()) triangles += renderer.triangleCount(std::get<vk::ChartHandle>(draw.what));
        for (int f = 0; f < warmup + frames; ++f) {
          const double ms = wallMs([&] { (void)renderer.render(upload->draws(), camera, options); });
          if (f >= warmup) uploaded.push_back(ms);
        }
      }
      const int slowFrames = std::max(1, frames / 5);
      for (int f = 0; f < 1 + slowFrames; ++f) {
        const double ms = wallMs([&] { (void)vk::renderScene(renderer, scene, camera, options); });
        if (f >= 1) uploading.push_back(ms);
      }
      std::printf("| openbox + wavy %dx%d, %d x %d instances | %zu | %zu | %zu | %.2f | %.2f | %.2f |\n", n, n, instances,
                  instances, scene.charts.size(), draws, triangles, uploadMs, median(uploaded), median(uploading));
    }
    if (validate && renderer.validationMessages() != 0) {
      std::fprintf(stderr, "gim_render_bench: %u validation messages\n", renderer.validationMessages());
      return 1;
    }
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "gim_render_bench: %s\n", e.what());
    return 1;
  }
}
