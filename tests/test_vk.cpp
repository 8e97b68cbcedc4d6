// The Vulkan renderer on whatever device the machine has (lavapipe on CI): the GPU triangle
// stream against remesh(), image-driven against conventional rendering, golden images, errors.
// Validation is on throughout and any message fails.
//
// Golden images live in tests/golden/*.png (128 x 128). To regenerate them on purpose after an
// intended change to shading or to the baker, run the test with GIM_UPDATE_GOLDEN=1:
//   GIM_UPDATE_GOLDEN=1 build-vk/tests/test_vk -tc="*golden*"
#include <doctest/doctest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "bake/bake.h"
#include "core/error.h"
#include "gim_conventions.h"
#include "remesh/remesh.h"
#include "scenes/scenes.h"
#include "vk/check.h"
#include "vk/renderer.h"

using namespace gim;
namespace conv = gim::conv;

namespace {

vk::Renderer& gpu() {
  static vk::Renderer renderer(vk::RendererOptions{.validation = true});
  return renderer;
}

bool sameBits(const glm::vec3& a, const glm::vec3& b) {
  return std::bit_cast<glm::uvec3>(a) == std::bit_cast<glm::uvec3>(b);
}

void setBounds(GeometryImage& image) {
  image.bounds = {image.position[0], image.position[0]};
  for (const glm::vec3& p : image.position) {
    image.bounds[0] = glm::min(image.bounds[0], p);
    image.bounds[1] = glm::max(image.bounds[1], p);
  }
}

// A geometry image of a piecewise-flat surface: every octant holds the face normal of the
// triangle it lies in, so sharp creases may run along any triangle edge.
GeometryImage facetedImage(int n, const std::function<glm::vec3(int, int)>& position,
                           const std::function<bool(int, int)>& diagonalBD) {
  GeometryImage image;
  image.n = n;
  image.position.resize(image.pixels());
  image.flags.assign(image.pixels(), 0u);
  image.normal.assign(image.pixels() * 8, glm::vec3(NAN));
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) image.position[size_t(y) * n + x] = position(x, y);
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const uint32_t d = diagonalBD(x, y) ? 1u : 0u;
      image.flags[size_t(y) * n + x] = d ? conv::kFlagDiagonalBD : 0u;
      int uses[4] = {0, 0, 0, 0};
      for (uint32_t i = 0; i < 6; ++i) uses[conv::kTriCorner[d * 6 + i]]++;
      for (uint32_t t = 0; t < 2; ++t) {
        size_t pix[3];
        for (uint32_t i = 0; i < 3; ++i) {
          const uint32_t c = conv::kTriCorner[d * 6 + t * 3 + i];
          pix[i] = size_t(y + conv::kCornerDy[c]) * n + x + conv::kCornerDx[c];
        }
        glm::vec3 face = glm::cross(image.position[pix[1]] - image.position[pix[0]], image.position[pix[2]] - image.position[pix[0]]);
        face = glm::length(face) > 0.0f ? glm::normalize(face) : glm::vec3(0, 0, 1);
        for (uint32_t i = 0; i < 3; ++i) {
          const uint32_t c = conv::kTriCorner[d * 6 + t * 3 + i];
          const uint32_t octant = conv::kTriOctant[d * 6 + t * 3 + i];
          image.normal[pix[i] * 8 + octant] = face;
          // Corner off the diagonal: both of the quad's octants there lie in this triangle.
          if (uses[c] == 1) image.normal[pix[i] * 8 + (octant ^ 1u)] = face;
        }
      }
    }
  // Octants outside the square copy one inside.
  for (size_t p = 0; p < image.pixels(); ++p) {
    glm::vec3 fill(0, 0, 1);
    for (int k = 7; k >= 0; --k)
      if (!std::isnan(image.normal[p * 8 + k].x)) fill = image.normal[p * 8 + k];
    for (int k = 0; k < 8; ++k)
      if (std::isnan(image.normal[p * 8 + k].x)) image.normal[p * 8 + k] = fill;
  }
  setBounds(image);
  return image;
}

// A 9 x 9 tent over the unit square (crease along x = 0.5) whose top row collapses to one
// point, like a cone apex: each quad of the last row keeps one triangle, drops the one with
// both top corners. Diagonals alternate in a non-periodic pattern so both splits and both
// triangle tables are exercised. Kept triangles: 8 * 8 * 2 - 8 = 120.
GeometryImage tentImage() {
  const int n = 9;
  return facetedImage(
      n,
      [&](int x, int y) {
        if (y == n - 1) return glm::vec3(0.5f, 1.0f, 0.0f);
        const float u = float(x) / float(n - 1), v = float(y) / float(n - 1);
        return glm::vec3(u, v, 0.4f * (0.5f - std::abs(u - 0.5f)));
      },
      [](int x, int y) { return (x * 7 + y * 3) % 5 < 2; });
}

GeometryImage bakedScene(const std::string& name) {
  BakeOptions options;
  options.resolution = 33;
  return bake(name == "figure4" ? scenes::figure4Patch(2) : scenes::openBox(4), options);
}

// The CPU triangles as (pixel, octant) per corner, mapped through vertexOctantId. Both sides
// take the first octant of a pixel with a given normal, so the ids are equal, and so are the
// position and normal the vertex shader fetches by id.
void checkStreamMatchesRemesh(const GeometryImage& image) {
  const std::vector<uint32_t> stream = gpu().triangleStream(image);
  const RemeshResult cpu = remesh(image);
  REQUIRE(stream.size() == cpu.mesh.indices.size());
  for (size_t i = 0; i < stream.size(); ++i) {
    const uint32_t gpuPixel = stream[i] >> conv::kOctantBits, octant = stream[i] & 7u;
    const uint32_t v = cpu.mesh.indices[i];
    REQUIRE(stream[i] == cpu.vertexOctantId[v]);
    const uint32_t cpuPixel = cpu.vertexOctantId[v] >> conv::kOctantBits;
    REQUIRE(gpuPixel == cpuPixel);
    REQUIRE(sameBits(image.position[gpuPixel], cpu.mesh.positions[v]));
    REQUIRE(sameBits(image.octantNormal(gpuPixel, octant), cpu.mesh.normals[v]));
  }
}

vk::RenderOptions small(vk::Shading shading) {
  vk::RenderOptions options;
  options.width = options.height = 128;
  options.shading = shading;
  return options;
}

struct EnvGuard {
  std::string name;
  std::optional<std::string> old;
  EnvGuard(const char* n, const char* value) : name(n) {
    if (const char* v = std::getenv(n)) old = v;
    setenv(n, value, 1);
  }
  ~EnvGuard() {
    if (old) setenv(name.c_str(), old->c_str(), 1);
    else unsetenv(name.c_str());
  }
};

}  // namespace

TEST_CASE("device: validation layer is on and silent") {
  // The device is created with validation; pipelines and layouts exist by now.
  CHECK(!gpu().deviceName().empty());
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("VK_CHECK message names the call and the result") {
  auto vkFakeCall = [](int) { return VK_ERROR_DEVICE_LOST; };
  try {
    VK_CHECK(vkFakeCall(1));
    FAIL("no throw");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Vulkan);
    CHECK(std::string(e.what()) == "vkFakeCall failed: VK_ERROR_DEVICE_LOST");
  }
  try {
    vk::throwVulkan("vkCreateBuffer(device.device, &info, nullptr, &buffer)", VK_ERROR_FORMAT_NOT_SUPPORTED);
  } catch (const Error& e) {
    CHECK(std::string(e.what()) == "vkCreateBuffer failed: VK_ERROR_FORMAT_NOT_SUPPORTED");
  }
}

TEST_CASE("triangle stream: tent with a collapsed row equals remesh() in order") {
  const GeometryImage image = tentImage();
  const std::vector<uint32_t> stream = gpu().triangleStream(image);
  CHECK(stream.size() == 120 * 3);
  // Quad (0, 0) has diagonal bit 1 ((0 * 7 + 0) % 5 < 2): t0 = (A, B, D) = pixels 0, 1, 9 with
  // table octants 0, 3, 6. The id carries the first octant with the same normal bits, which for
  // B and D depends on float rounding of the face normals: checkStreamMatchesRemesh checks it.
  REQUIRE(stream.size() >= 3);
  CHECK(stream[0] == ((0u << 3) | 0u));
  CHECK((stream[1] >> 3) == 1u);
  CHECK((stream[2] >> 3) == 9u);
  checkStreamMatchesRemesh(image);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("triangle stream: corners with the same normal share the id of its first octant") {
  // One flat quad split A-C: t0 = (A, B, C) reads octants 0, 2, 5, t1 = (A, C, D) octants 1, 4, 6.
  // Tricky: A's octant 1 repeats octant 0 (id of octant 0); B's octant 2 has x = +0.0 where
  // octants 0 and 1 have -0.0, equal as floats but not as bits (its own id, as remesh() makes two
  // vertices); C's octants 4 and 5 match each other but none before (both triangles share id
  // 3 * 8 + 4); D's octant 6 repeats octant 3, not 0 (id 2 * 8 + 3).
  GeometryImage image;
  image.n = 2;
  image.position = {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(0, 1, 0), glm::vec3(1, 1, 0)};
  image.flags.assign(4, 0u);
  image.normal.assign(4 * 8, glm::vec3(0, 0, 1));
  const glm::vec3 tilted = glm::normalize(glm::vec3(1, 0, 1)), other = glm::normalize(glm::vec3(0, 1, 1));
  image.normal[1 * 8 + 0] = image.normal[1 * 8 + 1] = glm::vec3(-0.0f, 0, 1);
  for (int k = 0; k < 8; ++k) image.normal[3 * 8 + k] = other;
  image.normal[3 * 8 + 4] = image.normal[3 * 8 + 5] = tilted;
  image.normal[2 * 8 + 3] = image.normal[2 * 8 + 6] = tilted;
  setBounds(image);
  const std::vector<uint32_t> stream = gpu().triangleStream(image);
  const std::vector<uint32_t> expected = {0u << 3 | 0u, 1u << 3 | 2u, 3u << 3 | 4u, 0u << 3 | 0u, 3u << 3 | 4u, 2u << 3 | 3u};
  CHECK(stream == expected);
  checkStreamMatchesRemesh(image);
  // remesh(): A 1 vertex, B 2 (-0.0 and +0.0), C 2, D 2.
  CHECK(remesh(image).mesh.positions.size() == 7);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("triangle stream: a fully collapsed image has no triangles") {
  // Every position equal: all triangles degenerate, the indirect draw must be empty.
  GeometryImage image = facetedImage(4, [](int, int) { return glm::vec3(0.25f); }, [](int, int) { return false; });
  CHECK(gpu().triangleStream(image).empty());
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("triangle stream: baked scenes equal remesh()") {
  for (const std::string name : {"figure4", "openbox"}) {
    CAPTURE(name);
    checkStreamMatchesRemesh(bakedScene(name));
  }
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("257 x 257: stream and render survive the device id layout") {
  // Above 256 pixels a row, the renderer's device-side vertex ids (renderer.cpp idXBits) use a
  // row stride of 512, not n, and swizzle x by row parity and octant: the read-back conversion
  // and the vertex shader's decoding both get exercised beyond the 128-slot swizzle. A tilted,
  // crinkled sheet with mixed diagonals, creased along every triangle edge so that octants
  // other than 0 carry vertices; any decoding slip moves vertices and shows in stream or image.
  const int n = 257;
  const GeometryImage image = facetedImage(
      n,
      [&](int x, int y) {
        const float u = float(x) / float(n - 1), v = float(y) / float(n - 1);
        return glm::vec3(u, v, 0.3f * u + 0.02f * float((x * 5 + y * 3) % 7) / 7.0f);
      },
      [](int x, int y) { return (x + 2 * y) % 3 == 0; });
  checkStreamMatchesRemesh(image);
  const RemeshResult cpu = remesh(image);
  const vk::Camera camera = vk::frame(image.bounds);
  const vk::Image a = gpu().renderGeometryImage(image, camera, small(vk::Shading::Normals));
  const vk::Image b = gpu().renderMesh(cpu.mesh, camera, small(vk::Shading::Normals));
  CHECK(vk::compareImages(a, b).psnr >= 45.0);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("image-driven render equals conventional render of the CPU remesh") {
  for (const std::string name : {"tent", "figure4", "openbox"}) {
    CAPTURE(name);
    const GeometryImage image = name == "tent" ? tentImage() : bakedScene(name);
    const RemeshResult cpu = remesh(image);
    const vk::Camera camera = vk::frame(image.bounds);
    for (vk::Shading shading : {vk::Shading::Lit, vk::Shading::Normals, vk::Shading::Flat}) {
      vk::RenderOptions options = small(shading);
      options.width = 160;  // not square: the aspect ratio goes through both paths
      const vk::Image a = gpu().renderGeometryImage(image, camera, options);
      const vk::Image b = gpu().renderMesh(cpu.mesh, camera, options);
      const vk::ImageDiff diff = vk::compareImages(a, b);
      CHECK(diff.psnr >= 45.0);
      if (std::getenv("GIM_VK_DUMP")) vk::writePng(std::string(GIM_BINARY_DIR) + "/vk_" + name + "_" + std::to_string(int(shading)) + ".png", a);
      // Something was drawn: not every pixel is background.
      size_t drawn = 0;
      for (size_t i = 0; i < a.rgba.size(); i += 4) drawn += a.rgba[i] != 255 || a.rgba[i + 1] != 255 || a.rgba[i + 2] != 255;
      CHECK(drawn > a.rgba.size() / 4 / 50);
    }
  }
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("drawTimes: both paths, frame for frame, validation silent") {
  const GeometryImage image = tentImage();
  const vk::Renderer::DrawTimes t = gpu().drawTimes(image, remesh(image).mesh, vk::frame(image.bounds), small(vk::Shading::Lit), 3);
  CHECK(t.image.gpuMs.size() == 3);
  CHECK(t.image.wallMs.size() == 3);
  CHECK(t.mesh.gpuMs.size() == 3);
  CHECK(t.mesh.wallMs.size() == 3);
  for (const auto* v : {&t.image.gpuMs, &t.image.wallMs, &t.mesh.gpuMs, &t.mesh.wallMs})
    for (double ms : *v) CHECK((ms >= 0.0 && ms < 60000.0));
  CHECK(t.streamGpuMs >= 0.0);
  CHECK_THROWS_AS(gpu().drawTimes(image, remesh(image).mesh, vk::Camera{}, small(vk::Shading::Lit), 0), Error);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("wireframe overlay draws dark edges over the surface") {
  const GeometryImage image = tentImage();
  const vk::Camera camera = vk::frame(image.bounds, 0.0f, 89.0f);
  vk::RenderOptions options = small(vk::Shading::Normals);
  options.wireframe = true;
  const vk::Image wire = gpu().renderGeometryImage(image, camera, options);
  options.wireframe = false;
  const vk::Image plain = gpu().renderGeometryImage(image, camera, options);
  size_t dark = 0;
  for (size_t i = 0; i < wire.rgba.size(); i += 4) dark += wire.rgba[i] < 32 && wire.rgba[i + 1] < 32 && wire.rgba[i + 2] < 32;
  // 8 x 8 quads seen from above at 128 x 128: edge lines cover far more than 1% of the pixels.
  CHECK(dark > 128 * 128 / 100);
  CHECK(vk::compareImages(wire, plain).maxAbsDiff > 100);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("golden images: baked scenes, lit and normals") {
  const bool update = std::getenv("GIM_UPDATE_GOLDEN") && std::string(std::getenv("GIM_UPDATE_GOLDEN")) == "1";
  for (const char* name : {"figure4", "openbox"}) {
    const GeometryImage image = bakedScene(name);
    for (auto [shading, mode] : {std::pair{vk::Shading::Lit, "lit"}, std::pair{vk::Shading::Normals, "normals"}}) {
      const std::string path = std::string(GIM_SOURCE_DIR) + "/tests/golden/vk_" + name + "_" + mode + ".png";
      CAPTURE(path);
      const vk::Image rendered = gpu().renderGeometryImage(image, vk::frame(image.bounds), small(shading));
      if (update) {
        vk::writePng(path, rendered);
        MESSAGE("updated " << path);
        continue;
      }
      REQUIRE_MESSAGE(std::filesystem::exists(path), "missing golden image; regenerate with GIM_UPDATE_GOLDEN=1");
      const vk::ImageDiff diff = vk::compareImages(rendered, vk::readPng(path));
      CHECK(diff.psnr >= 40.0);
      CHECK(diff.maxAbsDiff <= 64);
    }
  }
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("no Vulkan driver gives a clean gim::Error") {
  EnvGuard icd("VK_ICD_FILENAMES", "/nonexistent/gim_no_driver.json");
  EnvGuard driver("VK_DRIVER_FILES", "/nonexistent/gim_no_driver.json");
  try {
    vk::Renderer renderer(vk::RendererOptions{.validation = false});
    FAIL("a renderer was created without a driver");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Vulkan);
    CHECK(std::string(e.what()).find('\n') == std::string::npos);
    CHECK(std::string(e.what()).find("no Vulkan") != std::string::npos);
  }
}

TEST_CASE("bad input is refused with InvalidArgument") {
  GeometryImage tiny;
  tiny.n = 1;
  tiny.position.resize(1);
  tiny.normal.resize(8);
  tiny.flags.resize(1);
  CHECK_THROWS_AS(gpu().triangleStream(tiny), Error);
  GeometryImage wrong = tentImage();
  wrong.normal.pop_back();  // one octant normal short
  try {
    gpu().triangleStream(wrong);
    FAIL("no throw");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidArgument);
  }
  RenderMesh mesh;
  mesh.positions = {glm::vec3(0), glm::vec3(1, 0, 0), glm::vec3(0, 1, 0)};
  mesh.normals = mesh.positions;
  mesh.indices = {0, 1, 3};  // index 3 is out of range
  CHECK_THROWS_AS(gpu().renderMesh(mesh, vk::Camera{}, small(vk::Shading::Lit)), Error);
  vk::RenderOptions zero = small(vk::Shading::Lit);
  zero.width = 0;
  CHECK_THROWS_AS(gpu().renderGeometryImage(tentImage(), vk::Camera{}, zero), Error);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("compareImages: hand-computed PSNR") {
  // One pixel, R differs by 1: MSE over RGB = 1/3, PSNR = 10 log10(255^2 * 3) = 52.9 dB; alpha
  // counts for the max difference only.
  vk::Image a{1, 1, {10, 20, 30, 255}}, b{1, 1, {11, 20, 30, 0}};
  const vk::ImageDiff d = vk::compareImages(a, b);
  CHECK(d.maxAbsDiff == 255);
  CHECK(d.psnr == doctest::Approx(10.0 * std::log10(255.0 * 255.0 * 3.0)));
  CHECK(std::isinf(vk::compareImages(a, a).psnr));
  CHECK_THROWS_AS(vk::compareImages(a, vk::Image{2, 1, std::vector<uint8_t>(8)}), Error);
}

TEST_CASE("camera frame: looks at the box centre from the given angles") {
  const vk::Camera c = vk::frame({glm::vec3(0), glm::vec3(2, 2, 0)}, 90.0f, 0.0f, 5.0f);
  CHECK(c.target.x == doctest::Approx(1.0f));
  CHECK(c.target.y == doctest::Approx(1.0f));
  // Azimuth 90 degrees, elevation 0: on the +y side at distance 5.
  CHECK(c.eye.x == doctest::Approx(1.0f));
  CHECK(c.eye.y == doctest::Approx(6.0f));
  CHECK(c.eye.z == doctest::Approx(0.0f));
  const vk::Camera top = vk::frame({glm::vec3(0), glm::vec3(1)}, 0.0f, 90.0f);
  CHECK(top.up.y == 1.0f);
  CHECK(top.zNear > 0.0f);
  CHECK(top.zFar > top.zNear);
}

TEST_CASE("writePng: atomic write and read back") {
  const std::string dir = std::string(GIM_BINARY_DIR) + "/test_vk_png";
  std::filesystem::create_directories(dir);
  const vk::Image image{2, 1, {255, 0, 0, 255, 0, 128, 255, 255}};
  vk::writePng(dir + "/two.png", image);
  CHECK(vk::readPng(dir + "/two.png").rgba == image.rgba);
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) files += entry.is_regular_file();
  CHECK(files == 1);  // no temporary left behind
  CHECK_THROWS_AS(vk::writePng(dir + "/missing/dir/x.png", image), Error);
}
