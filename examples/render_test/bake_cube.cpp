// Render test on gim::gim: the bundled cube.obj read with gim::readMesh, baked into a geometry
// image with gim::bake, drawn headless (validation layer on) image-driven and, reconstructed on
// the CPU with gim::remesh, as a conventional mesh; the two must agree and match golden/cube.png.
// Usage: bake_cube CUBE_OBJ GOLDEN_DIR. Exit 0 passed, 1 failed.
#include <cstdio>
#include <exception>
#include <string>

#include <gim/gim.h>

#include "coverage.h"

namespace {

bool check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok" : "FAILED", what.c_str());
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: bake_cube CUBE_OBJ GOLDEN_DIR\n");
    return 2;
  }
  try {
    const gim::SurfaceMesh mesh = gim::readMesh(argv[1]);
    gim::BakeOptions options;
    options.resolution = 33;
    options.source = "cube.obj";
    gim::BakeReport report;
    const gim::GeometryImage image = gim::bake(mesh, options, &report);
    bool ok = check(report.corners == 8, "corners: " + std::to_string(report.corners) + " (8)");
    ok &= check(report.flipped == 0, "flipped parameter triangles: " + std::to_string(report.flipped) + " (0)");

    gim::vk::Renderer renderer(gim::vk::RendererOptions{.validation = true});
    std::printf("device: %s\n", renderer.deviceName().c_str());
    const gim::vk::Camera camera = gim::vk::frame(image.bounds);
    const gim::vk::RenderOptions renderOptions{.width = 160, .height = 120};
    const gim::vk::Image chart = renderer.renderGeometryImage(image, camera, renderOptions);
    const gim::vk::Image mesh3d = renderer.renderMesh(gim::remesh(image).mesh, camera, renderOptions);
    ok &= check(renderer.validationMessages() == 0,
                "validation messages: " + std::to_string(renderer.validationMessages()));

    const double covered = rt::coverage(chart, 255, 255, 255);
    ok &= check(covered > 0.1 && covered < 0.9, "covered " + std::to_string(covered) + " of the image (0.1 .. 0.9)");
    const gim::vk::ImageDiff paths = gim::vk::compareImages(chart, mesh3d);
    ok &= check(paths.psnr >= 40.0, "image-driven vs remesh()'s mesh: PSNR " + std::to_string(paths.psnr) + " dB (>= 40)");

    const gim::vk::GoldenResult golden = gim::vk::checkGolden(std::string(argv[2]) + "/cube.png", chart, {.minPsnr = 40.0});
    ok &= check(golden.passed, golden.message);
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bake_cube: %s\n", e.what());
    return 1;
  }
}
