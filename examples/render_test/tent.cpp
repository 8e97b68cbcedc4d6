// Render test on gim::render alone: a geometry image made in code (a tent: two planes meeting
// in a sharp ridge along u = 1/2), drawn headless with the Khronos validation layer,
// checked for validation messages, a plausible image and against golden/tent.png.
// Usage: tent GOLDEN_DIR. Exit 0 passed, 1 failed.
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <string>

#include <gim/gim_render.h>

#include "coverage.h"

namespace {

// n x n samples (n odd) of z = h (1 - |2u - 1|) over the unit square: two planes meeting in a
// sharp ridge along u = 1/2 (pixel column (n - 1) / 2). Every octant normal of a pixel off the
// ridge is its plane's; a ridge pixel takes the right plane (u > 1/2) in octants 6, 7, 0, 1 and
// the left one in octants 2-5 (gim_conventions.h: octant k lies between neighbour directions k
// and k + 1, direction 0 = +x, 2 = +y), which is what the triangles on each side read.
gim::GeometryImage tent(int n, float h) {
  gim::GeometryImage image;
  image.width = image.height = n;
  const glm::vec3 left = glm::normalize(glm::vec3(-2.0f * h, 0.0f, 1.0f));  // z = 2 h u
  const glm::vec3 right = glm::normalize(glm::vec3(2.0f * h, 0.0f, 1.0f));  // z = 2 h (1 - u)
  const int ridge = (n - 1) / 2;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float u = float(x) / float(n - 1), v = float(y) / float(n - 1);
      image.position.push_back({u, v, h * (1.0f - std::abs(2.0f * u - 1.0f))});
      image.uv.push_back({u, v});
      for (unsigned octant = 0; octant < gim::conv::kOctants; ++octant) {
        const bool onLeft = x < ridge || (x == ridge && octant >= 2 && octant <= 5);
        image.normal.push_back(onLeft ? left : right);
      }
      const bool border = x == 0 || y == 0 || x == n - 1 || y == n - 1;
      image.flags.push_back(border ? gim::conv::kFlagBoundary : 0u);
      image.feature.push_back(gim::kInvalid);
    }
  image.source = "tent";
  image.updateBounds();
  return image;
}

bool check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok" : "FAILED", what.c_str());
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: tent GOLDEN_DIR\n");
    return 2;
  }
  try {
    const gim::GeometryImage image = tent(33, 0.35f);
    if (const std::string problem = gim::sizeProblem(image, true); !problem.empty()) {
      std::fprintf(stderr, "tent: %s\n", problem.c_str());
      return 1;
    }
    gim::vk::Renderer renderer(gim::vk::RendererOptions{.validation = true});
    std::printf("device: %s\n", renderer.deviceName().c_str());
    const gim::vk::Camera camera = gim::vk::frame(image.bounds);
    const gim::vk::RenderOptions options{.width = 160, .height = 120};
    const gim::vk::Image rendered = renderer.renderGeometryImage(image, camera, options);

    bool ok = check(renderer.validationMessages() == 0,
                    "validation messages: " + std::to_string(renderer.validationMessages()));
    const double covered = rt::coverage(rendered, 255, 255, 255);
    ok &= check(covered > 0.1 && covered < 0.9, "covered " + std::to_string(covered) + " of the image (0.1 .. 0.9)");
    // Two planes under a directional light: two flat colours, each on a good share of the tent.
    std::map<uint32_t, size_t> colours;
    for (size_t i = 0; i < rendered.rgba.size(); i += 4)
      if (rendered.rgba[i] != 255 || rendered.rgba[i + 1] != 255 || rendered.rgba[i + 2] != 255)
        ++colours[uint32_t(rendered.rgba[i]) << 16 | uint32_t(rendered.rgba[i + 1]) << 8 | rendered.rgba[i + 2]];
    size_t large = 0;
    const size_t coveredPixels = size_t(covered * rendered.width * rendered.height + 0.5);
    for (const auto& [colour, count] : colours) large += count * 10 >= coveredPixels;
    ok &= check(large == 2, "flat colours covering >= 10% of the tent each: " + std::to_string(large) + " (2)");

    const gim::vk::GoldenResult golden = gim::vk::checkGolden(std::string(argv[1]) + "/tent.png", rendered, {.minPsnr = 40.0});
    ok &= check(golden.passed, golden.message);
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tent: %s\n", e.what());
    return 1;
  }
}
