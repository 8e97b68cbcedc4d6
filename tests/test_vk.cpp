// The Vulkan renderer on whatever device the machine has (lavapipe on CI): the GPU triangle
// stream against remesh(), image-driven against conventional rendering, golden images, errors.
// Validation is on throughout and any message fails.
//
// Golden images live in tests/golden/*.png (128 x 128). To regenerate them on purpose after an
// intended change to shading or to the baker, run the test with GIM_UPDATE_GOLDEN=1:
//   GIM_UPDATE_GOLDEN=1 build-vk/tests/test_vk -tc="*golden*"
// That run still compares each image with the one it replaces, reports the difference and fails
// (so a regenerating run never passes as a test run); rerun without it.
#include <doctest/doctest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "bake/bake.h"
#include "core/error.h"
#include "gim_conventions.h"
#include "io/io.h"
#include "eval/lod_bounds.h"
#include "lod/lod.h"
#include "remesh/remesh.h"
#include "scenes/scenes.h"
#include "scenes/solids.h"
#include "vk/check.h"
#include "vk/golden.h"
#include "vk/renderer.h"

using namespace gim;
namespace conv = gim::conv;

namespace {

vk::Renderer& gpu() {
  static vk::Renderer renderer(vk::RendererOptions{.validation = true});
  return renderer;
}

// Today's float32 layout (RendererOptions::compact = false), the reference of the compact one
// (gpu(), the default).
vk::Renderer& gpuFloat() {
  static vk::Renderer renderer(vk::RendererOptions{.validation = true, .compact = false});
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
GeometryImage facetedImage(int w, int h, const std::function<glm::vec3(int, int)>& position,
                           const std::function<bool(int, int)>& diagonalBD) {
  GeometryImage image;
  image.width = w;
  image.height = h;
  image.position.resize(image.pixels());
  image.flags.assign(image.pixels(), 0u);
  image.normal.assign(image.pixels() * 8, glm::vec3(NAN));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) image.position[image.index(x, y)] = position(x, y);
  for (int y = 0; y + 1 < h; ++y)
    for (int x = 0; x + 1 < w; ++x) {
      const uint32_t d = diagonalBD(x, y) ? 1u : 0u;
      image.flags[image.index(x, y)] = d ? conv::kFlagDiagonalBD : 0u;
      int uses[4] = {0, 0, 0, 0};
      for (uint32_t i = 0; i < 6; ++i) uses[conv::kTriCorner[d * 6 + i]]++;
      for (uint32_t t = 0; t < 2; ++t) {
        size_t pix[3];
        for (uint32_t i = 0; i < 3; ++i) {
          const uint32_t c = conv::kTriCorner[d * 6 + t * 3 + i];
          pix[i] = image.index(x + conv::kCornerDx[c], y + conv::kCornerDy[c]);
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
GeometryImage facetedImage(int n, const std::function<glm::vec3(int, int)>& position,
                           const std::function<bool(int, int)>& diagonalBD) {
  return facetedImage(n, n, position, diagonalBD);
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

size_t drawnPixels(const vk::Image& image) {
  size_t drawn = 0;
  for (size_t i = 0; i < image.rgba.size(); i += 4)
    drawn += image.rgba[i] != 255 || image.rgba[i + 1] != 255 || image.rgba[i + 2] != 255;
  return drawn;
}

// Compares `rendered` with tests/golden/<name>.png through the library's checkGolden (PSNR >= 40
// dB, no channel off by more than 64); on failure the .actual and .diff PNGs lie beside it.
void expectGolden(const std::string& name, const vk::Image& rendered) {
  const vk::GoldenResult golden =
      vk::checkGolden(std::string(GIM_SOURCE_DIR) + "/tests/golden/" + name + ".png", rendered, {40.0, 64});
  CHECK_MESSAGE(golden.passed, golden.message);
}

// `image` with model applied on the CPU: positions by model, normals by its inverse transpose.
GeometryImage transformed(GeometryImage image, const glm::mat4& model) {
  const glm::mat3 normalMatrix = glm::transpose(glm::inverse(glm::mat3(model)));
  for (glm::vec3& p : image.position) p = glm::vec3(model * glm::vec4(p, 1.0f));
  for (glm::vec3& n : image.normal) n = normalMatrix * n;
  setBounds(image);
  return image;
}

// The unit square in the z = 0 plane, n x n samples, normal +z.
GeometryImage flatSquare(int w, int h) {
  return facetedImage(
      w, h, [&](int x, int y) { return glm::vec3(float(x) / float(w - 1), float(y) / float(h - 1), 0.0f); },
      [](int x, int y) { return (x + y) % 2 == 1; });
}
GeometryImage flatSquare(int n) { return flatSquare(n, n); }

// Four distinct colours, texel (x, y) at index y * 2 + x: red (0, 0), green (1, 0), blue (0, 1),
// white (1, 1). Distinct colours show a flip or a transposition of either axis.
Rgba8Image fourColours() {
  return Rgba8Image{2, 2, {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255}};
}

// A 2 x 2 checkerboard of the four colours at `scale` x `scale` texels a square (then
// non-square for scaleX != scaleY): quadrant (i, j) takes fourColours() texel (i, j).
Rgba8Image checkerboard(int scaleX, int scaleY) {
  const Rgba8Image four = fourColours();
  Rgba8Image image{2 * scaleX, 2 * scaleY, {}};
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      for (int c = 0; c < 4; ++c) image.rgba.push_back(four.rgba[(size_t(y / scaleY) * 2 + size_t(x / scaleX)) * 4 + c]);
  return image;
}

// Linear filtering with clamp to edge at continuous texel coordinates (texel i's centre at i).
glm::dvec3 filtered(const Rgba8Image& image, double x, double y) {
  x = std::clamp(x, 0.0, double(image.width - 1));
  y = std::clamp(y, 0.0, double(image.height - 1));
  const int x0 = std::min(int(x), image.width - 1), y0 = std::min(int(y), image.height - 1);
  const int x1 = std::min(x0 + 1, image.width - 1), y1 = std::min(y0 + 1, image.height - 1);
  const double fx = x - x0, fy = y - y0;
  auto texel = [&](int tx, int ty) {
    const uint8_t* p = &image.rgba[(size_t(ty) * image.width + tx) * 4];
    return glm::dvec3(p[0], p[1], p[2]);
  };
  return (1 - fx) * (1 - fy) * texel(x0, y0) + fx * (1 - fy) * texel(x1, y0) + (1 - fx) * fy * texel(x0, y1) +
         fx * fy * texel(x1, y1);
}
// A chart's attribute image at domain point (u, v): texel centres at i / (size - 1).
glm::dvec3 atDomain(const Rgba8Image& image, double u, double v) {
  return filtered(image, u * (image.width - 1), v * (image.height - 1));
}
// A texture at ordinary texcoords (s, t): texel centres at (i + 0.5) / size.
glm::dvec3 atTexcoord(const Rgba8Image& image, double s, double t) {
  return filtered(image, s * image.width - 0.5, t * image.height - 0.5);
}

// Straight down on the unit square: x to the right, +y up the image.
vk::Camera topCamera() {
  vk::Camera camera;
  camera.eye = glm::vec3(0.5f, 0.5f, 2.5f);
  camera.target = glm::vec3(0.5f, 0.5f, 0.0f);
  camera.up = glm::vec3(0.0f, 1.0f, 0.0f);
  camera.zNear = 0.5f;
  camera.zFar = 5.0f;
  return camera;
}

// Where the centre of pixel (px, py) sees the z = 0 plane (the renderer's projection).
glm::dvec2 planePoint(const vk::Camera& camera, int width, int height, int px, int py) {
  glm::dmat4 projection = glm::perspectiveRH_ZO(glm::radians(double(camera.fovYDeg)), double(width) / double(height),
                                                double(camera.zNear), double(camera.zFar));
  projection[1][1] *= -1.0;
  const glm::dmat4 inverse = glm::inverse(projection * glm::lookAtRH(glm::dvec3(camera.eye), glm::dvec3(camera.target),
                                                                     glm::dvec3(camera.up)));
  const glm::dvec2 ndc(2.0 * (px + 0.5) / width - 1.0, 2.0 * (py + 0.5) / height - 1.0);
  const glm::dvec4 a = inverse * glm::dvec4(ndc, 0.0, 1.0), b = inverse * glm::dvec4(ndc, 1.0, 1.0);
  const glm::dvec3 p = glm::dvec3(a) / a.w, q = glm::dvec3(b) / b.w;
  const glm::dvec3 hit = p + (q - p) * (p.z / (p.z - q.z));
  return {hit.x, hit.y};
}

// The lit shading factor of a +z facing surface under topCamera(): ambient 0.2 + 0.8 * n.L,
// with L = normalize(-forward + 0.6 up - 0.4 right) = normalize(-0.4, 0.6, 1) (renderer.cpp).
double topLight() { return 0.2 + 0.8 / std::sqrt(0.16 + 0.36 + 1.0); }

// Every pixel whose centre sees the square's inside (margin `margin`) against `expected(u, v)`
// (0..255 RGB); returns the largest channel difference and counts the probes.
int probeSquare(const vk::Image& image, const vk::Camera& camera, double margin,
                const std::function<glm::dvec3(double, double)>& expected, int* probes) {
  int worst = 0;
  *probes = 0;
  for (int py = 0; py < image.height; ++py)
    for (int px = 0; px < image.width; ++px) {
      const glm::dvec2 uv = planePoint(camera, image.width, image.height, px, py);
      if (uv.x < margin || uv.y < margin || uv.x > 1.0 - margin || uv.y > 1.0 - margin) continue;
      const glm::dvec3 want = expected(uv.x, uv.y);
      const uint8_t* got = &image.rgba[(size_t(py) * image.width + px) * 4];
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(int(got[c]) - int(std::lround(want[c]))));
      ++*probes;
    }
  return worst;
}

Node meshNode(const std::string& name, int parent, const glm::dmat4& matrix) {
  Node node;
  node.name = name;
  node.parent = parent;
  node.mesh = 0;
  node.hasMatrix = true;
  node.matrix = matrix;
  return node;
}

// One chart (the tent) under a root translated by +0.5 in x, instanced by three children:
// translated, rotated 90 degrees about z, mirrored in x (det < 0). Every matrix entry is 0,
// +-1 or a multiple of 1/2, so world positions and normals are exact in floats whichever way
// the products are summed: drawing the chart with the instance matrices and drawing copies
// transformed on the CPU must give the same bits.
Scene tentInstances() {
  Scene scene;
  scene.source = "tent instances";
  Material blue{"blue"};
  blue.baseColorFactor = glm::vec4(0.6f, 0.7f, 0.9f, 1.0f);
  scene.materials.push_back(blue);
  scene.charts.push_back(Chart{tentImage(), 0, 0, {}, {}});
  scene.meshes.push_back(SceneMesh{"tent", {0}});
  Node root;
  root.name = "root";
  root.translation = glm::dvec3(0.5, 0.0, 0.0);
  root.children = {1, 2, 3};
  const glm::dmat4 rotate(glm::dvec4(0, 1, 0, 0), glm::dvec4(-1, 0, 0, 0), glm::dvec4(0, 0, 1, 0), glm::dvec4(0, 0, 0, 1));
  scene.nodes = {root, meshNode("moved", 0, glm::translate(glm::dmat4(1.0), glm::dvec3(-2.0, 0.0, 0.0))),
                 meshNode("turned", 0, rotate),
                 meshNode("mirrored", 0, glm::translate(glm::dmat4(1.0), glm::dvec3(1.5, 0.0, 0.0)) *
                                              glm::scale(glm::dmat4(1.0), glm::dvec3(-1.0, 1.0, 1.0)))};
  scene.roots = {0};
  return scene;
}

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
  image.width = image.height = 2;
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

TEST_CASE("triangle stream: rectangular images equal remesh(), wide and tall, and render like it") {
  // Creased along every triangle edge with mixed diagonals; 300 samples a row take the wide
  // device id layout (idXBits 9), 3 x 300 runs more rows than a row group.
  for (const std::pair<int, int>& size : {std::pair{37, 5}, std::pair{300, 3}, std::pair{3, 300}, std::pair{2, 9}}) {
    const int w = size.first, h = size.second;  // plain locals: the lambdas below capture them
    CAPTURE(w);
    CAPTURE(h);
    const GeometryImage image = facetedImage(
        w, h,
        [&](int x, int y) {
          const float u = float(x) / float(w - 1), v = float(y) / float(h - 1);
          return glm::vec3(u, v, 0.2f * u * v + 0.01f * float((x * 3 + y * 5) % 7) / 7.0f);
        },
        [](int x, int y) { return (2 * x + y) % 3 == 0; });
    checkStreamMatchesRemesh(image);
    CHECK(gpu().triangleStream(image).size() == size_t(w - 1) * size_t(h - 1) * 6);
    const vk::Camera camera = vk::frame(image.bounds);
    const vk::Image a = gpuFloat().renderGeometryImage(image, camera, small(vk::Shading::Normals));
    const vk::Image b = gpuFloat().renderMesh(remesh(image).mesh, camera, small(vk::Shading::Normals));
    CHECK(vk::compareImages(a, b).psnr >= 45.0);
  }
  CHECK(gpu().validationMessages() == 0);
  CHECK(gpuFloat().validationMessages() == 0);
}

TEST_CASE("triangle stream: the rectangular charts of a baked slab equal remesh() (bake --rectangles)") {
  BakeOptions options;
  options.rectangles = true;
  const std::vector<ChartBake> charts = bakeCharts(scenes::holedSlab(2), options, 2048);
  size_t rectangles = 0;
  for (const ChartBake& c : charts) {
    if (c.image.square()) continue;
    ++rectangles;
    CAPTURE(c.image.width);
    CAPTURE(c.image.height);
    checkStreamMatchesRemesh(c.image);
  }
  CHECK(rectangles >= 1);
  CHECK(gpu().validationMessages() == 0);
}

// 257 x 257: a tilted, crinkled sheet with mixed diagonals, creased along every triangle edge.
GeometryImage crinkledSheet() {
  const int n = 257;
  return facetedImage(
      n,
      [&](int x, int y) {
        const float u = float(x) / float(n - 1), v = float(y) / float(n - 1);
        return glm::vec3(u, v, 0.3f * u + 0.02f * float((x * 5 + y * 3) % 7) / 7.0f);
      },
      [](int x, int y) { return (x + 2 * y) % 3 == 0; });
}

TEST_CASE("257 x 257: stream and render survive the device id layout") {
  // Above 256 pixels a row, the renderer's device-side vertex ids (renderer.cpp idXBits) use a
  // row stride of 512, not n, and swizzle x by row parity and octant: the read-back conversion
  // and the vertex shader's decoding both get exercised beyond the 128-slot swizzle. A tilted,
  // crinkled sheet with mixed diagonals, creased along every triangle edge so that octants
  // other than 0 carry vertices; any decoding slip moves vertices and shows in stream or image.
  const GeometryImage image = crinkledSheet();
  checkStreamMatchesRemesh(image);
  const RemeshResult cpu = remesh(image);
  const vk::Camera camera = vk::frame(image.bounds);
  const vk::Image b = gpu().renderMesh(cpu.mesh, camera, small(vk::Shading::Normals));
  // The float32 layout draws the CPU's vertices exactly.
  const vk::Image a = gpuFloat().renderGeometryImage(image, camera, small(vk::Shading::Normals));
  CHECK(vk::compareImages(a, b).psnr >= 45.0);
  // The compact layout's 16-bit positions move vertices by up to 8e-6 of the diagonal; with about
  // 8 creased triangles a pixel that moves an edge across a few pixel centres (4 of 16384 here),
  // each taking its neighbour facet's normal: 42 dB. A decoding slip would move whole rows.
  const vk::Image c = gpu().renderGeometryImage(image, camera, small(vk::Shading::Normals));
  size_t differ = 0;
  for (size_t i = 0; i < c.rgba.size(); i += 4) differ += std::memcmp(&c.rgba[i], &b.rgba[i], 4) != 0;
  CHECK(vk::compareImages(c, b).psnr >= 40.0);
  CHECK(differ * 1000 <= c.rgba.size() / 4);
  CHECK(gpu().validationMessages() == 0);
  CHECK(gpuFloat().validationMessages() == 0);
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

TEST_CASE("drawTimes: both paths draw the same triangles, frame for frame, GPU time within the frame") {
  const GeometryImage image = tentImage();
  const vk::Renderer::DrawTimes t = gpu().drawTimes(image, remesh(image).mesh, vk::frame(image.bounds), small(vk::Shading::Lit), 3);
  for (const vk::Renderer::PathTimes* path : {&t.image, &t.mesh}) {
    CHECK(path->gpuMs.size() == 3);
    REQUIRE(path->wallMs.size() == 3);
    // lavapipe and the GPUs the tests run on offer pipeline statistics; the tent keeps 120
    // triangles (tentImage), and both paths must draw exactly those in every frame.
    REQUIRE(path->primitives.size() == 3);
    for (size_t f = 0; f < 3; ++f) {
      CAPTURE(f);
      CHECK(path->primitives[f] == 120);
      // The timestamps bracket the draws inside the frame's submit, which the wall time covers.
      CHECK(path->gpuMs[f] >= 0.0);
      CHECK(path->gpuMs[f] <= path->wallMs[f] * 1.05 + 0.05);
    }
  }
  CHECK(t.streamGpuMs > 0.0);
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
  for (const char* name : {"figure4", "openbox"}) {
    const GeometryImage image = bakedScene(name);
    for (auto [shading, mode] : {std::pair{vk::Shading::Lit, "lit"}, std::pair{vk::Shading::Normals, "normals"}})
      expectGolden(std::string("vk_") + name + "_" + mode, gpu().renderGeometryImage(image, vk::frame(image.bounds), small(shading)));
  }
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("scene: one chart instanced three times (one mirrored) equals its copies transformed on the CPU") {
  const Scene scene = tentInstances();
  const std::vector<Instance> instances = scene.instances();
  REQUIRE(instances.size() == 3);
  const vk::Camera camera = vk::frame(scene.worldBounds(), -60.0f, 50.0f);
  vk::RenderOptions options = small(vk::Shading::Lit);
  options.width = 192;
  const size_t before = gpu().chartCount();
  vk::Image fromScene;
  std::vector<vk::Image> single;
  {
    const vk::SceneUpload upload(gpu(), scene);
    CHECK(gpu().chartCount() == before + 1);  // uploaded once for three instances
    REQUIRE(upload.draws().size() == 3);
    for (const vk::Draw& draw : upload.draws()) CHECK(draw.baseColorFactor == scene.materials[0].baseColorFactor);
    fromScene = gpu().render(upload.draws(), camera, options);
    for (const vk::Draw& draw : upload.draws()) single.push_back(gpu().render({&draw, 1}, camera, options));
  }
  CHECK(gpu().chartCount() == before);
  CHECK(vk::renderScene(gpu(), scene, camera, options).rgba == fromScene.rgba);

  std::vector<vk::ChartHandle> copies;
  std::vector<vk::Draw> draws;
  for (const Instance& instance : instances) {
    copies.push_back(gpu().uploadChart(transformed(scene.charts[0].image, glm::mat4(instance.world))));
    draws.push_back(vk::Draw{copies.back(), glm::mat4(1.0f), scene.materials[0].baseColorFactor});
  }
  const vk::Image fromCopies = gpu().render(draws, camera, options);
  for (vk::ChartHandle h : copies) gpu().release(h);
  CHECK(vk::compareImages(fromScene, fromCopies).maxAbsDiff == 0);
  if (std::getenv("GIM_VK_DUMP")) vk::writePng(std::string(GIM_BINARY_DIR) + "/vk_instances.png", fromScene);

  // Each instance alone covers a good share of the view; the mirrored one (clockwise on
  // screen) too, so nothing culls it. Together they cover at least the largest of them.
  size_t largest = 0;
  for (size_t i = 0; i < single.size(); ++i) {
    CAPTURE(i);
    const size_t drawn = drawnPixels(single[i]);
    CHECK(drawn > size_t(options.width) * size_t(options.height) / 100);
    largest = std::max(largest, drawn);
  }
  CHECK(drawnPixels(fromScene) >= largest);
  // The mirrored instance is not the unmirrored one moved: its pixels differ from both others'.
  CHECK(vk::compareImages(single[2], single[0]).maxAbsDiff > 0);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("chart base colour: attribute images land on the chart's domain, texel centres at i / (size - 1)") {
  // A 2x2 image: texel (0, 0) at the chart's corner u = v = 0, texel (1, 1) at u = v = 1, so the
  // square shows the bilinear blend of the four colours; an 8x4 checkerboard of the same
  // colours: pure quadrants with a blend one texel wide between them. Row 0 is v = 0 (the
  // bottom of the view, +y up), x is u. Lit: colour = factor * texel * lighting of a +z plane.
  const vk::Camera camera = topCamera();
  const vk::RenderOptions options = small(vk::Shading::Lit);
  for (const Rgba8Image& colours : {fourColours(), checkerboard(4, 2)}) {
    CAPTURE(colours.width);
    const vk::ChartHandle chart = gpu().uploadChart(flatSquare(5), &colours);
    const vk::Draw draw{chart, glm::mat4(1.0f), glm::vec4(1.0f)};
    const vk::Image image = gpu().render({&draw, 1}, camera, options);
    int probes = 0;
    const int worst = probeSquare(image, camera, 0.01, [&](double u, double v) { return atDomain(colours, u, v) * topLight(); }, &probes);
    CHECK(probes > 1500);  // the square covers about a sixth of the view
    CHECK(worst <= 3);
    // By hand: near u = v = 0 red only, in the lower left of the image.
    int px = -1, py = -1;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) {
        const glm::dvec2 uv = planePoint(camera, image.width, image.height, x, y);
        if (uv.x > 0.01 && uv.y > 0.01 && uv.x < 0.03 && uv.y < 0.03) px = x, py = y;
      }
    REQUIRE(px >= 0);
    const uint8_t* corner = &image.rgba[(size_t(py) * image.width + px) * 4];
    CHECK(corner[0] > 200);
    CHECK(corner[1] < 12);
    CHECK(corner[2] < 12);
    CHECK(py > image.height / 2);
    CHECK(px < image.width / 2);
    // The factor multiplies: half red, full green and blue.
    const vk::Draw halfRed{chart, glm::mat4(1.0f), glm::vec4(0.5f, 1.0f, 1.0f, 1.0f)};
    const vk::Image tinted = gpu().render({&halfRed, 1}, camera, options);
    const int tintWorst = probeSquare(tinted, camera, 0.01, [&](double u, double v) {
      return atDomain(colours, u, v) * glm::dvec3(0.5, 1.0, 1.0) * topLight();
    }, &probes);
    CHECK(tintWorst <= 3);
    gpu().release(chart);
    expectGolden("vk_chart_basecolor_" + std::to_string(colours.width) + "x" + std::to_string(colours.height), image);
  }
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("chart base colour: a rectangular chart's attribute image spans its domain on both axes") {
  // A 9 x 3 chart over the unit square: pixel (x, y) at (x / 8, y / 2) of the domain, so each
  // axis has its own spacing; a wrong one would shift the checkerboard's quadrant borders.
  const vk::Camera camera = topCamera();
  const Rgba8Image colours = checkerboard(4, 2);
  const vk::ChartHandle chart = gpu().uploadChart(flatSquare(9, 3), &colours);
  const vk::Draw draw{chart, glm::mat4(1.0f), glm::vec4(1.0f)};
  const vk::Image image = gpu().render({&draw, 1}, camera, small(vk::Shading::Lit));
  int probes = 0;
  const int worst = probeSquare(image, camera, 0.01, [&](double u, double v) { return atDomain(colours, u, v) * topLight(); }, &probes);
  CHECK(probes > 1500);
  CHECK(worst <= 3);
  gpu().release(chart);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("mesh texture: sampled at texcoords, the same picture as the chart's attribute image") {
  // The chart's remesh() with texcoords that put pixel (x, y) where the chart path samples it:
  // ((x / (n - 1)) * (w - 1) + 0.5) / w.
  const int n = 5;
  const GeometryImage image = flatSquare(n);
  const Rgba8Image colours = fourColours();
  RemeshResult cpu = remesh(image);
  for (uint32_t id : cpu.vertexOctantId) {
    const uint32_t pixel = id >> conv::kOctantBits;
    const glm::vec2 domain(float(pixel % n) / float(n - 1), float(pixel / n) / float(n - 1));
    cpu.mesh.texcoords.push_back((domain * 1.0f + 0.5f) / 2.0f);
  }
  const vk::Camera camera = topCamera();
  const vk::RenderOptions options = small(vk::Shading::Lit);
  const vk::Image meshImage = gpu().renderMesh(cpu.mesh, &colours, camera, options);
  const vk::ChartHandle chart = gpu().uploadChart(image, &colours);
  const vk::Draw draw{chart, glm::mat4(1.0f), glm::vec4(1.0f)};
  const vk::Image chartImage = gpu().render({&draw, 1}, camera, options);
  gpu().release(chart);
  const vk::ImageDiff diff = vk::compareImages(meshImage, chartImage);
  CHECK(diff.psnr >= 45.0);
  CHECK(diff.maxAbsDiff <= 4);
  // Ordinary texcoords (0..1 at the image's edges) on the conventional path: texel centres at
  // 1/4 and 3/4, pure colours outside them.
  for (size_t i = 0; i < cpu.mesh.texcoords.size(); ++i) cpu.mesh.texcoords[i] = glm::vec2(cpu.mesh.positions[i]);
  const vk::Image plain = gpu().renderMesh(cpu.mesh, &colours, camera, options);
  int probes = 0;
  const int worst = probeSquare(plain, camera, 0.01, [&](double u, double v) { return atTexcoord(colours, u, v) * topLight(); }, &probes);
  CHECK(probes > 1500);
  CHECK(worst <= 3);
  // No texture: the default grey, whatever the texcoords.
  const vk::Image grey = gpu().renderMesh(cpu.mesh, camera, options);
  const int greyWorst = probeSquare(grey, camera, 0.01, [&](double, double) {
    return glm::dvec3(vk::kDefaultBaseColor) * 255.0 * topLight();
  }, &probes);
  CHECK(greyWorst <= 1);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("mesh texture: repeat, mirrored repeat and clamp to edge outside [0, 1], nearest texels") {
  // The unit square with texcoords 0..2: 4 texel columns and rows across it, which the wrap mode
  // maps back to the 2 x 2 image (repeat 0 1 0 1, mirror 0 1 1 0, clamp 0 1 1 1).
  const GeometryImage image = flatSquare(5);
  RemeshResult cpu = remesh(image);
  for (const glm::vec3& p : cpu.mesh.positions) cpu.mesh.texcoords.push_back(2.0f * glm::vec2(p));
  const Rgba8Image colours = fourColours();
  const vk::Camera camera = topCamera();
  const vk::RenderOptions options = small(vk::Shading::Lit);
  const struct {
    vk::TextureWrap wrap;
    int texel[4];
  } cases[] = {{vk::TextureWrap::Repeat, {0, 1, 0, 1}},
               {vk::TextureWrap::MirroredRepeat, {0, 1, 1, 0}},
               {vk::TextureWrap::ClampToEdge, {0, 1, 1, 1}}};
  for (const auto& c : cases) {
    CAPTURE(int(c.wrap));
    const vk::MeshHandle mesh = gpu().uploadMesh(cpu.mesh, &colours, {c.wrap, c.wrap, true});
    const vk::Draw draw{mesh, glm::mat4(1.0f), glm::vec4(1.0f)};
    const vk::Image rendered = gpu().render({&draw, 1}, camera, options);
    gpu().release(mesh);
    int worst = 0, probes = 0;
    for (int py = 0; py < rendered.height; ++py)
      for (int px = 0; px < rendered.width; ++px) {
        const glm::dvec2 uv = planePoint(camera, rendered.width, rendered.height, px, py);
        const double x = 4.0 * uv.x, y = 4.0 * uv.y;  // texel columns and rows before wrapping
        if (uv.x < 0.01 || uv.y < 0.01 || uv.x > 0.99 || uv.y > 0.99) continue;
        if (std::abs(x - std::round(x)) < 0.1 || std::abs(y - std::round(y)) < 0.1) continue;  // texel borders
        const int tx = c.texel[int(x)], ty = c.texel[int(y)];
        const glm::dvec3 want = glm::dvec3(colours.rgba[size_t(ty * 2 + tx) * 4], colours.rgba[size_t(ty * 2 + tx) * 4 + 1],
                                           colours.rgba[size_t(ty * 2 + tx) * 4 + 2]) * topLight();
        const uint8_t* got = &rendered.rgba[(size_t(py) * size_t(rendered.width) + size_t(px)) * 4];
        for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(int(got[k]) - int(std::lround(want[k]))));
        ++probes;
      }
    CHECK(probes > 1000);
    CHECK(worst <= 3);
  }
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("upload once, render twice: identical images, released handles are refused") {
  const vk::ChartHandle chart = gpu().uploadChart(tentImage());
  RenderMesh quad;
  quad.positions = {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(1, 1, 0), glm::vec3(0, 1, 0)};
  quad.normals.assign(4, glm::vec3(0, 0, 1));
  quad.indices = {0, 1, 2, 0, 2, 3};
  const vk::MeshHandle mesh = gpu().uploadMesh(quad);
  const std::vector<vk::Draw> draws = {
      {chart, glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 0.0f, 0.3f)), glm::vec4(0.9f, 0.5f, 0.2f, 1.0f)},
      {mesh, glm::scale(glm::mat4(1.0f), glm::vec3(1.2f)), glm::vec4(0.3f, 0.6f, 0.9f, 1.0f)}};
  const vk::Camera camera = vk::frame({glm::vec3(0.0f), glm::vec3(1.2f, 1.2f, 0.7f)});
  vk::RenderOptions options = small(vk::Shading::Lit);
  options.wireframe = true;
  const vk::Image first = gpu().render(draws, camera, options);
  // Something else in between: another size, another camera, the one-call path.
  vk::RenderOptions other = small(vk::Shading::Normals);
  other.width = 64;
  (void)gpu().render(draws, vk::frame({glm::vec3(-1.0f), glm::vec3(2.0f)}, 10.0f, 60.0f), other);
  (void)gpu().renderGeometryImage(tentImage(), camera, other);
  const vk::Image second = gpu().render(draws, camera, options);
  CHECK(first.rgba == second.rgba);
  CHECK(drawnPixels(first) > size_t(128 * 128) / 10);
  // The stream built at upload is the one drawn, and is still the one remesh() gives.
  CHECK(gpu().triangleStream(chart) == gpu().triangleStream(tentImage()));
  CHECK(gpu().triangleCount(chart) == 120);
  gpu().release(chart);
  gpu().release(mesh);
  for (const vk::Draw& draw : draws) {
    try {
      (void)gpu().render({&draw, 1}, camera, options);
      FAIL("a released handle was drawn");
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::InvalidArgument);
      CHECK(std::string(e.what()).find("is not uploaded") != std::string::npos);
    }
  }
  CHECK_THROWS_AS(gpu().release(chart), Error);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("draws and uploads with bad values are refused with InvalidArgument") {
  auto refused = [](const std::function<void()>& f, const std::string& words) {
    try {
      f();
      FAIL("no throw: " << words);
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::InvalidArgument);
      CHECK_MESSAGE(std::string(e.what()).find(words) != std::string::npos, e.what());
      CHECK(std::string(e.what()).find('\n') == std::string::npos);
    }
  };
  const vk::ChartHandle chart = gpu().uploadChart(tentImage());
  const vk::Camera camera = vk::frame(tentImage().bounds);
  const vk::RenderOptions options = small(vk::Shading::Lit);
  auto drawWith = [&](const glm::mat4& model, const glm::vec4& factor) {
    const vk::Draw draw{chart, model, factor};
    (void)gpu().render({&draw, 1}, camera, options);
  };
  glm::mat4 nan(1.0f);
  nan[3][0] = NAN;
  refused([&] { drawWith(nan, glm::vec4(1.0f)); }, "draw 0: model matrix is not finite");
  glm::mat4 projective(1.0f);
  projective[2][3] = 1.0f;
  refused([&] { drawWith(projective, glm::vec4(1.0f)); }, "not affine");
  refused([&] { drawWith(glm::scale(glm::mat4(1.0f), glm::vec3(1.0f, 0.0f, 1.0f)), glm::vec4(1.0f)); }, "singular");
  refused([&] { drawWith(glm::mat4(1.0f), glm::vec4(INFINITY)); }, "base colour factor is not finite");
  vk::Camera still = camera;
  still.eye = still.target;
  refused([&] { (void)gpu().renderGeometryImage(tentImage(), still, options); }, "camera: eye and target coincide");
  vk::Camera infinite = camera;
  infinite.eye.x = INFINITY;
  refused([&] { (void)gpu().render({}, infinite, options); }, "camera: eye, target or up is not finite");
  vk::Camera huge = camera;
  huge.eye = glm::vec3(3e38f, 3e38f, 3e38f);
  huge.zFar = 3e38f;
  refused([&] { (void)gpu().render({}, huge, options); }, "camera");
  gpu().release(chart);

  GeometryImage bad = tentImage();
  bad.position[10].y = NAN;
  refused([&] { (void)gpu().uploadChart(bad); }, "position of pixel (1, 1) is not finite");
  const Rgba8Image shortImage{2, 2, std::vector<uint8_t>(15)};
  refused([&] { (void)gpu().uploadChart(tentImage(), &shortImage); }, "chart base colour image: 2x2 with 15 bytes");
  RenderMesh quad;
  quad.positions = {glm::vec3(0), glm::vec3(1, 0, 0), glm::vec3(0, 1, 0)};
  quad.normals.assign(3, glm::vec3(0, 0, 1));
  quad.indices = {0, 1, 2};
  const Rgba8Image colours = fourColours();
  refused([&] { (void)gpu().uploadMesh(quad, &colours); }, "texture but no texcoords");
  quad.texcoords.resize(2);
  refused([&] { (void)gpu().uploadMesh(quad); }, "2 texcoords");
  CHECK(gpu().chartCount() == 0);
  CHECK(gpu().meshCount() == 0);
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
  tiny.width = tiny.height = 1;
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

TEST_CASE("camera frame: up axes y and x turn the z-up frame") {
  const Bounds box{glm::vec3(0), glm::vec3(2, 2, 2)};
  // y up: e1 = +x, e2 = -z. Azimuth 0, elevation 0: on +x; azimuth 90: on -z; elevation 90: on
  // +y, with the view's up e2 = -z.
  const vk::Camera a = vk::frame(box, 0.0f, 0.0f, 5.0f, vk::UpAxis::Y);
  CHECK(a.eye.x == doctest::Approx(6.0f));
  CHECK(a.eye.y == doctest::Approx(1.0f));
  CHECK(a.eye.z == doctest::Approx(1.0f));
  CHECK(a.up == glm::vec3(0, 1, 0));
  const vk::Camera b = vk::frame(box, 90.0f, 0.0f, 5.0f, vk::UpAxis::Y);
  CHECK(b.eye.x == doctest::Approx(1.0f));
  CHECK(b.eye.z == doctest::Approx(-4.0f));
  const vk::Camera c = vk::frame(box, 0.0f, 90.0f, 5.0f, vk::UpAxis::Y);
  CHECK(c.eye.y == doctest::Approx(6.0f));
  CHECK(c.up == glm::vec3(0, 0, -1));
  // x up: e1 = +y, e2 = +z.
  const vk::Camera d = vk::frame(box, 90.0f, 30.0f, 4.0f, vk::UpAxis::X);
  CHECK(d.eye.x == doctest::Approx(1.0f + 4.0f * 0.5f));
  CHECK(d.eye.y == doctest::Approx(1.0f).epsilon(1e-5));
  CHECK(d.eye.z == doctest::Approx(1.0f + 4.0f * std::sqrt(3.0f) / 2.0f));
  CHECK(d.up == glm::vec3(1, 0, 0));
  // The same y-up scene turned z-up (+90 degrees about x: (x, y, z) -> (x, -z, y)) frames the same.
  const vk::Camera zUp = vk::frame({glm::vec3(0, -2, 0), glm::vec3(2, 0, 2)}, -60.0f, 35.0f, 0.0f, vk::UpAxis::Z);
  const vk::Camera yUp = vk::frame(box, -60.0f, 35.0f, 0.0f, vk::UpAxis::Y);
  CHECK(zUp.eye.x == doctest::Approx(yUp.eye.x));
  CHECK(zUp.eye.y == doctest::Approx(-yUp.eye.z));
  CHECK(zUp.eye.z == doctest::Approx(yUp.eye.y));
  // The default is z, as before.
  const vk::Camera old = vk::frame(box, 20.0f, 10.0f);
  const vk::Camera z = vk::frame(box, 20.0f, 10.0f, 0.0f, vk::UpAxis::Z);
  CHECK(old.eye == z.eye);
  CHECK(old.up == z.up);
  Scene scene;
  scene.upAxis = 1;
  CHECK(vk::upAxisOf(scene) == vk::UpAxis::Y);
  scene.upAxis = 3;
  CHECK_THROWS_AS(vk::upAxisOf(scene), Error);
}

TEST_CASE("camera frame: non-finite or too large bounds and angles are refused") {
  auto refused = [](const Bounds& box, float az, float el, float distance, const std::string& words) {
    try {
      (void)vk::frame(box, az, el, distance);
      FAIL("no throw: " << words);
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::InvalidArgument);
      CHECK_MESSAGE(std::string(e.what()).find(words) != std::string::npos, e.what());
    }
  };
  const Bounds unit{glm::vec3(0), glm::vec3(1)};
  refused({glm::vec3(0), glm::vec3(NAN, 1, 1)}, 0.0f, 0.0f, 0.0f, "not a finite box");
  refused({glm::vec3(0), glm::vec3(INFINITY)}, 0.0f, 0.0f, 0.0f, "not a finite box");
  refused({glm::vec3(1), glm::vec3(0)}, 0.0f, 0.0f, 0.0f, "not a finite box");  // empty: min > max
  refused({glm::vec3(-3e38f), glm::vec3(3e38f)}, 0.0f, 0.0f, 0.0f, "too large to frame");
  refused({glm::vec3(3e38f), glm::vec3(3e38f)}, 0.0f, 0.0f, 0.0f, "too large to frame");
  refused(unit, NAN, 0.0f, 0.0f, "must be finite");
  refused(unit, 0.0f, INFINITY, 0.0f, "must be finite");
  refused(unit, 0.0f, 0.0f, NAN, "must be finite");
  // One point is a valid (tiny) frame; 1e15 is large but fits (squared lengths, as shading
  // takes them, overflow floats beyond about 1e19).
  CHECK(vk::cameraProblem(vk::frame({glm::vec3(2), glm::vec3(2)})).empty());
  CHECK(vk::cameraProblem(vk::frame({glm::vec3(-1e15f), glm::vec3(1e15f)})).empty());
  vk::Camera c;
  c.up = glm::normalize(c.target - c.eye);
  CHECK(vk::cameraProblem(c) == "up vector is along the view direction");
  c = vk::Camera{};
  c.zNear = c.zFar;
  CHECK(vk::cameraProblem(c).find("not 0 < near < far") != std::string::npos);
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
  try {
    vk::writePng(dir + "/missing/dir/x.png", image);
    FAIL("wrote into a missing folder");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Io);
    CHECK(std::string(e.what()).rfind(dir + "/missing/dir/x.png: ", 0) == 0);
    CHECK(std::string(e.what()).find(".tmp") == std::string::npos);  // the temporary is never named
  }
}

TEST_CASE("checkGolden: passes, fails with .actual and .diff beside the golden, updates on request") {
  namespace fs = std::filesystem;
  const std::string dir = std::string(GIM_BINARY_DIR) + "/test_vk_golden";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string golden = dir + "/square.png";
  const vk::Image image{2, 2, {10, 20, 30, 255, 40, 50, 60, 255, 70, 80, 90, 255, 100, 110, 120, 255}};
  // The test runs without GIM_UPDATE_GOLDEN and gives back what the caller had.
  struct RestoreUpdate {
    std::optional<std::string> saved;
    RestoreUpdate() {
      if (const char* v = std::getenv("GIM_UPDATE_GOLDEN")) saved = v;
      unsetenv("GIM_UPDATE_GOLDEN");
    }
    ~RestoreUpdate() {
      if (saved) setenv("GIM_UPDATE_GOLDEN", saved->c_str(), 1);
    }
  } restore;
  CHECK(vk::besideGolden(golden, "actual") == dir + "/square.actual.png");

  SUBCASE("no golden: fails and writes the actual image") {
    const vk::GoldenResult r = vk::checkGolden(golden, image);
    CHECK_FALSE(r.passed);
    CHECK(r.message == golden + ": no golden image; wrote " + dir +
                           "/square.actual.png (GIM_UPDATE_GOLDEN=1 makes the rendered image the golden)");
    CHECK(vk::readPng(dir + "/square.actual.png").rgba == image.rgba);
    CHECK_FALSE(fs::exists(golden));
  }
  SUBCASE("identical: passes, writes nothing") {
    vk::writePng(golden, image);
    const vk::GoldenResult r = vk::checkGolden(golden, image);
    CHECK(r.passed);
    CHECK(std::isinf(r.psnr));
    CHECK(r.maxAbsDiff == 0);
    CHECK_FALSE(fs::exists(dir + "/square.actual.png"));
  }
  SUBCASE("one channel off by 10: PSNR 10 log10(255^2 * 12 / 100) = 37.9 dB fails 40 dB, passes 35") {
    vk::Image other = image;
    other.rgba[5] += 10;
    vk::writePng(golden, other);
    CHECK(vk::checkGolden(golden, image, {35.0, 255}).passed);
    CHECK_FALSE(vk::checkGolden(golden, image, {35.0, 9}).passed);  // max difference 10 > 9
    const vk::GoldenResult r = vk::checkGolden(golden, image);
    CHECK_FALSE(r.passed);
    CHECK(r.psnr == doctest::Approx(10.0 * std::log10(255.0 * 255.0 * 12.0 / 100.0)));
    CHECK(r.maxAbsDiff == 10);
    CHECK(r.message.find("; wrote " + dir + "/square.actual.png and " + dir + "/square.diff.png") != std::string::npos);
    const vk::Image diff = vk::readPng(dir + "/square.diff.png");
    CHECK(diff.rgba[5] == 40);  // 4 x 10
    CHECK(diff.rgba[4] == 0);
    CHECK(diff.rgba[3] == 255);
  }
  SUBCASE("a golden of another size fails") {
    vk::writePng(golden, vk::Image{1, 1, {0, 0, 0, 255}});
    const vk::GoldenResult r = vk::checkGolden(golden, image);
    CHECK_FALSE(r.passed);
    CHECK(r.message.find("golden is 1x1, rendered 2x2") != std::string::npos);
  }
  SUBCASE("GIM_UPDATE_GOLDEN=1 writes the golden and still fails") {
    vk::writePng(golden, vk::Image{2, 2, std::vector<uint8_t>(16, 255)});
    setenv("GIM_UPDATE_GOLDEN", "1", 1);
    const vk::GoldenResult r = vk::checkGolden(golden, image);
    unsetenv("GIM_UPDATE_GOLDEN");
    CHECK_FALSE(r.passed);
    CHECK(r.updated);
    CHECK(r.message.find("updated (GIM_UPDATE_GOLDEN=1), PSNR to the previous golden") != std::string::npos);
    CHECK(vk::readPng(golden).rgba == image.rgba);
    CHECK(vk::checkGolden(golden, image).passed);
  }
}

// ---- Level of detail (engine/lod, shaders/lod_*.comp) ---------------------------------------

namespace {

// The octahedral sphere: pixel (x, y) of an n x n image at (u, v) in [-1, 1]^2, the lower
// half folded out to the corners; the image border is glued to itself (each side's halves
// mirror each other, the four corners are the south pole), a closed surface. Positions are
// computed so that glued samples are bit-identical (no -0.0 against +0.0).
glm::vec3 octahedral(int x, int y, int n) {
  const float u = float(2 * x - (n - 1)) / float(n - 1), v = float(2 * y - (n - 1)) / float(n - 1);
  glm::vec3 p(u, v, 1.0f - std::abs(u) - std::abs(v));
  if (p.z < 0.0f) p = glm::vec3((1.0f - std::abs(v)) * glm::sign(u) + 0.0f, (1.0f - std::abs(u)) * glm::sign(v) + 0.0f, p.z);
  return glm::normalize(p) + glm::vec3(0.0f);
}

// Level l (n0 - 1) / 2^l + 1 samples a side of the octahedral sphere, every 2^l-th sample of
// level 0, diagonals along the folds.
GeometryImage sphereLevel(int n0, int level) {
  const int n = (n0 - 1) / (1 << level) + 1, step = 1 << level, half = (n - 1) / 2;
  return facetedImage(
      n, [&](int x, int y) { return octahedral(x * step, y * step, n0); },
      [&](int x, int y) { return (x < half) == (y < half); });
}

// A synthetic chain (until bake makes real ones): levels 1.. by subsampling, tiles 8, bounds the
// box of each level's samples in the tile and an error growing with the level (0 at level 0).
Chart sphereChart(int n0, int levels) {
  Chart chart;
  chart.image = sphereLevel(n0, 0);
  chart.lod.tiles = kLodTiles;
  for (int l = 1; l < levels; ++l) chart.lod.levels.push_back(sphereLevel(n0, l));
  // The bake's spheres; errors made up to grow with the level, so that the selection's choices
  // can be predicted.
  chart.lod.bounds = lodTileBounds(chart.image, chart.lod);
  const size_t perLevel = size_t(kLodTiles) * size_t(kLodTiles);
  for (size_t t = 0; t < chart.lod.bounds.size(); ++t) {
    const int l = int(t / perLevel);
    chart.lod.bounds[t].error = 0.01f * float((1 << l) - 1);
    chart.lod.bounds[t].normalErrorDeg = 2.0f * float(l);
  }
  REQUIRE(lodProblem(chart.image, chart.lod) == "");
  return chart;
}

// Open and non-manifold edges of a triangle stream welded by bit-identical position, degenerate
// triangles (two equal welded corners) dropped; and whether every edge is used once each way.
struct EdgeCheck {
  size_t triangles = 0, open = 0, nonManifold = 0, misoriented = 0;
};
EdgeCheck weldedEdges(const RenderMesh& mesh) {
  std::map<std::array<uint32_t, 3>, uint32_t> ids;
  std::vector<uint32_t> vertex;
  for (const glm::vec3& p : mesh.positions)
    vertex.push_back(ids.emplace(std::bit_cast<std::array<uint32_t, 3>>(p), uint32_t(ids.size())).first->second);
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  EdgeCheck out;
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const uint32_t v[3] = {vertex[mesh.indices[t]], vertex[mesh.indices[t + 1]], vertex[mesh.indices[t + 2]]};
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
    ++out.triangles;
    for (int k = 0; k < 3; ++k) ++directed[{v[k], v[(k + 1) % 3]}];
  }
  std::map<std::pair<uint32_t, uint32_t>, int> undirected;
  for (const auto& [e, count] : directed) {
    undirected[{std::min(e.first, e.second), std::max(e.first, e.second)}] += count;
    if (count > 1) ++out.misoriented;
  }
  for (const auto& [e, count] : undirected) {
    if (count == 1) ++out.open;
    if (count > 2) ++out.nonManifold;
  }
  return out;
}

std::set<uint8_t> distinct(const std::vector<uint8_t>& levels) { return {levels.begin(), levels.end()}; }

vk::RenderOptions lodOptions(float pixelError) {
  vk::RenderOptions options = small(vk::Shading::Lit);
  options.lod.enabled = true;
  options.lod.pixelError = pixelError;
  return options;
}

// A camera at `eye` looking at the origin.
vk::Camera lookFrom(const glm::vec3& eye) {
  vk::Camera camera;
  camera.eye = eye;
  camera.target = glm::vec3(0.0f);
  camera.up = glm::vec3(0.0f, 0.0f, 1.0f);
  camera.zNear = 0.01f;
  return camera;
}

}  // namespace

TEST_CASE("LOD: the synthetic sphere chain is closed at every level") {
  const Chart chart = sphereChart(33, 3);
  const LodTopology topology = lodTopology(chart.image, chart.lod);
  for (uint8_t l = 0; l < 3; ++l) {
    CAPTURE(int(l));
    const std::vector<uint8_t> levels(64, l);
    const EdgeCheck e = weldedEdges(lodMesh(chart.image, chart.lod, lodStream(chart.image, chart.lod, topology, levels)));
    CHECK(e.triangles > 0);
    CHECK(e.open == 0);
    CHECK(e.nonManifold == 0);
    CHECK(e.misoriented == 0);
  }
}

TEST_CASE("LOD: GPU stream equals lodStream() for given mixed levels") {
  const Chart chart = sphereChart(33, 3);
  const LodTopology topology = lodTopology(chart.image, chart.lod);
  const vk::ChartHandle handle = gpu().uploadChart(chart.image, nullptr, &chart.lod);
  CHECK(gpu().lodLevelCount(handle) == 3);
  std::vector<std::vector<uint8_t>> patterns;
  std::vector<uint8_t> levels(64);
  for (int t = 0; t < 64; ++t) levels[size_t(t)] = uint8_t((t % 8 + 2 * (t / 8)) % 3);
  patterns.push_back(levels);
  uint32_t state = 12345u;
  for (uint8_t& l : levels) l = uint8_t((state = state * 1664525u + 1013904223u) >> 30) % 3;
  patterns.push_back(levels);
  for (int t = 0; t < 64; ++t) levels[size_t(t)] = (t % 8 == 0 || t / 8 == 7) ? 2 : 0;  // coarse border column and row
  patterns.push_back(levels);
  for (const std::vector<uint8_t>& pattern : patterns) {
    vk::Draw draw{handle, glm::mat4(1.0f), glm::vec4(1.0f), pattern};
    std::vector<uint8_t> used;
    const std::vector<LodCorner> got = gpu().lodStream(draw, lookFrom({0, -3, 1}), lodOptions(1.0f), &used);
    const std::vector<LodCorner> want = lodStream(chart.image, chart.lod, topology, pattern);
    CHECK(used == pattern);
    REQUIRE(got.size() == want.size());
    CHECK(got == want);
    const EdgeCheck e = weldedEdges(lodMesh(chart.image, chart.lod, got));
    CHECK(e.open == 0);
    CHECK(e.nonManifold == 0);
    CHECK(e.misoriented == 0);
  }
  // Refused: levels of another size or beyond the chain.
  vk::Draw bad{handle, glm::mat4(1.0f), glm::vec4(1.0f), std::vector<uint8_t>(63, 0)};
  CHECK_THROWS_AS(gpu().lodStream(bad, lookFrom({0, -3, 1}), lodOptions(1.0f)), Error);
  bad.lodLevels.assign(64, 3);
  CHECK_THROWS_AS(gpu().render({&bad, 1}, lookFrom({0, -3, 1}), lodOptions(1.0f)), Error);
  gpu().release(handle);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("LOD: the GPU's selection is selectLodLevels(), its stream lodStream(), crack-free, for mixed-level cameras") {
  const Chart chart = sphereChart(33, 3);
  const LodTopology topology = lodTopology(chart.image, chart.lod);
  const vk::ChartHandle handle = gpu().uploadChart(chart.image, nullptr, &chart.lod);
  const glm::mat4 model = glm::translate(glm::mat4(1.0f), glm::vec3(0.25f, -0.5f, 0.125f)) *
                          glm::rotate(glm::mat4(1.0f), 0.7f, glm::vec3(0.3f, 0.4f, 0.9f)) *
                          glm::scale(glm::mat4(1.0f), glm::vec3(1.5f, 1.25f, 1.0f));
  struct View {
    const char* name;
    glm::mat4 model;
    glm::vec3 eye;
    float pixelError;
  } views[] = {{"oblique", glm::mat4(1.0f), {6.0f, 0.4f, 0.15f}, 1.0f},
               {"inside near a side", glm::mat4(1.0f), {0.0f, -0.85f, 0.1f}, 4.0f},
               {"transformed", model, {2.5f, -2.0f, 1.0f}, 2.5f}};
  for (const View& v : views) {
    CAPTURE(v.name);
    const vk::Draw draw{handle, v.model, glm::vec4(1.0f), {}};
    const vk::Camera camera = lookFrom(v.eye);
    const vk::RenderOptions options = lodOptions(v.pixelError);
    std::vector<uint8_t> used;
    const std::vector<LodCorner> got = gpu().lodStream(draw, camera, options, &used);
    const std::vector<uint8_t> cpu = selectLodLevels(chart.lod, vk::lodView(camera, options, v.model));
    CHECK(used == cpu);
    CHECK(distinct(used).size() >= 2);
    const std::vector<LodCorner> want = lodStream(chart.image, chart.lod, topology, used);
    REQUIRE(got.size() == want.size());
    CHECK(got == want);
    const EdgeCheck e = weldedEdges(lodMesh(chart.image, chart.lod, got));
    CHECK(e.triangles > 0);
    CHECK(e.open == 0);
    CHECK(e.nonManifold == 0);
    CHECK(e.misoriented == 0);
  }
  gpu().release(handle);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("LOD: instances select on their own, frame statistics count what was drawn") {
  const Chart chart = sphereChart(33, 3);
  const LodTopology topology = lodTopology(chart.image, chart.lod);
  const vk::ChartHandle handle = gpu().uploadChart(chart.image, nullptr, &chart.lod);
  const vk::Camera camera = lookFrom({0.0f, -4.0f, 0.5f});
  const vk::RenderOptions options = lodOptions(0.5f);
  const std::vector<vk::Draw> draws = {
      {handle, glm::translate(glm::mat4(1.0f), glm::vec3(-1.2f, -2.0f, 0.0f)), glm::vec4(1.0f), {}},
      {handle, glm::translate(glm::mat4(1.0f), glm::vec3(1.2f, 6.0f, 0.0f)), glm::vec4(1.0f), {}}};
  uint64_t expected = 0;
  std::vector<uint32_t> perLevel(3, 0);
  std::vector<std::vector<uint8_t>> selections;
  for (const vk::Draw& d : draws) {
    selections.push_back(selectLodLevels(chart.lod, vk::lodView(camera, options, d.model)));
    expected += lodStream(chart.image, chart.lod, topology, selections.back()).size() / 3;
    for (uint8_t l : selections.back()) ++perLevel[l];
  }
  CHECK(selections[0] != selections[1]);  // the far instance is coarser
  const vk::Image image = gpu().render(draws, camera, options);
  CHECK(drawnPixels(image) > 100);
  vk::FrameStats stats = gpu().lastFrameStats();
  CHECK(stats.lodDraws == 2);
  CHECK(stats.triangles == expected);
  CHECK(stats.tilesPerLevel == perLevel);
  CHECK(stats.wallMs > 0.0);
  CHECK(stats.selectGpuMs >= 0.0);
  // The same frame again reuses the slots and draws the same.
  CHECK(gpu().render(draws, camera, options).rgba == image.rgba);
  // Without LOD the full chart: 2 x level 0.
  vk::RenderOptions full = options;
  full.lod.enabled = false;
  gpu().render(draws, camera, full);
  stats = gpu().lastFrameStats();
  CHECK(stats.lodDraws == 0);
  CHECK(stats.triangles == 2 * remesh(chart.image).mesh.indices.size() / 3);
  gpu().release(handle);
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("LOD: a LOD render looks like the full render") {
  const Chart chart = sphereChart(65, 4);
  const vk::ChartHandle handle = gpu().uploadChart(chart.image, nullptr, &chart.lod);
  const vk::Camera camera = lookFrom({0.0f, -3.5f, 1.5f});
  const vk::Draw draw{handle, glm::mat4(1.0f), vk::kDefaultBaseColor, {}};
  vk::RenderOptions options = lodOptions(1.0f);
  const vk::Image lod = gpu().render({&draw, 1}, camera, options);
  const vk::FrameStats stats = gpu().lastFrameStats();
  options.lod.enabled = false;
  const vk::Image full = gpu().render({&draw, 1}, camera, options);
  const vk::FrameStats fullStats = gpu().lastFrameStats();
  CHECK(stats.triangles < fullStats.triangles);
  CHECK(vk::compareImages(lod, full).psnr >= 25.0);
  // The full draw of a chart uploaded with a chain is the chart without one.
  CHECK(full.rgba == gpu().render({&draw, 1}, camera, options).rgba);
  const vk::ChartHandle plain = gpu().uploadChart(chart.image);
  const vk::Draw plainDraw{plain, glm::mat4(1.0f), vk::kDefaultBaseColor, {}};
  CHECK(vk::compareImages(gpu().render({&plainDraw, 1}, camera, options), full).psnr >= 60.0);
  CHECK_THROWS_AS(gpu().lodStream(plainDraw, camera, options), Error);
  gpu().release(plain);
  gpu().release(handle);
  CHECK(gpu().validationMessages() == 0);
}

namespace {

// A chart baked with every level of detail down to 9 (bake's own chain: cut, seams, tile bounds).
Chart bakedChain(const SurfaceMesh& mesh, int n) {
  BakeOptions options;
  options.resolution = n;
  options.levels = 0;
  Chart chart;
  chart.image = bake(mesh, options, nullptr, {}, nullptr, &chart.lod);
  REQUIRE(!chart.lod.empty());
  return chart;
}

}  // namespace

TEST_CASE("LOD: baked chains (the closed square torus, the open box): GPU == CPU, welded closed where the model is") {
  struct Case {
    const char* name;
    Chart chart;
    bool closed;
  } cases[] = {{"square torus", bakedChain(readMesh(std::string(GIM_SOURCE_DIR) + "/scenes/square_torus.obj"), 65), true},
               {"open box", bakedChain(scenes::openBox(4), 33), false}};
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const Chart& chart = c.chart;
    const size_t T = size_t(chart.lod.tiles), L = chart.lod.levelCount();
    const LodTopology topology = lodTopology(chart.image, chart.lod);
    const vk::ChartHandle handle = gpu().uploadChart(chart.image, nullptr, &chart.lod);
    const glm::vec3 centre = 0.5f * (chart.image.bounds[0] + chart.image.bounds[1]);
    const float size = glm::length(chart.image.bounds[1] - chart.image.bounds[0]);
    std::vector<vk::Draw> draws;
    std::vector<uint8_t> levels(T * T);
    uint32_t state = 7u;
    for (uint8_t& l : levels) l = uint8_t(((state = state * 1664525u + 1013904223u) >> 24) % L);
    draws.push_back({handle, glm::mat4(1.0f), glm::vec4(1.0f), levels});
    draws.push_back({handle, glm::mat4(1.0f), glm::vec4(1.0f), {}});
    const vk::Camera cameras[] = {lookFrom(centre + size * glm::vec3(2.5f, 0.2f, 0.05f)),   // oblique
                                  lookFrom(centre + size * glm::vec3(0.0f, -0.45f, 0.1f))};  // inside the box, near a side
    const float errors[] = {0.5f, 2.0f};
    for (size_t v = 0; v < 2; ++v)
      for (const vk::Draw& draw : draws) {
        CAPTURE(v);
        CAPTURE(draw.lodLevels.empty());
        const vk::RenderOptions options = lodOptions(errors[v]);
        std::vector<uint8_t> used;
        const std::vector<LodCorner> got = gpu().lodStream(draw, cameras[v], options, &used);
        if (draw.lodLevels.empty()) {
          CHECK(used == selectLodLevels(chart.lod, vk::lodView(cameras[v], options, draw.model)));
          CHECK(distinct(used).size() >= 2);
        }
        const std::vector<LodCorner> want = lodStream(chart.image, chart.lod, topology, used);
        REQUIRE(got.size() == want.size());
        CHECK(got == want);
        const EdgeCheck e = weldedEdges(lodMesh(chart.image, chart.lod, got));
        CHECK(e.nonManifold == 0);
        CHECK(e.misoriented == 0);
        if (c.closed) CHECK(e.open == 0);
      }
    // A LOD frame looks like the full one.
    const vk::Camera camera = vk::frame(chart.image.bounds);
    const vk::Draw draw{handle, glm::mat4(1.0f), vk::kDefaultBaseColor};
    vk::RenderOptions options = lodOptions(1.0f);
    const vk::Image lod = gpu().render({&draw, 1}, camera, options);
    const uint64_t lodTriangles = gpu().lastFrameStats().triangles;
    options.lod.enabled = false;
    const vk::Image full = gpu().render({&draw, 1}, camera, options);
    CHECK(lodTriangles <= gpu().lastFrameStats().triangles);
    CHECK(vk::compareImages(lod, full).psnr >= 25.0);
    gpu().release(handle);
  }
  CHECK(gpu().validationMessages() == 0);
}

TEST_CASE("LOD: any number of workgroups per tile writes the same stream") {
  // 257: 1024 quads per level-0 tile, more than one workgroup's 64 invocations take at once.
  const Chart chart = sphereChart(257, 4);
  const LodTopology topology = lodTopology(chart.image, chart.lod);
  std::vector<uint8_t> levels(64);
  for (size_t t = 0; t < levels.size(); ++t) levels[t] = uint8_t((t * 5 + t / 8) % 4);
  const std::vector<LodCorner> want = lodStream(chart.image, chart.lod, topology, levels);
  for (uint32_t perTile : {1u, 3u, 16u}) {
    CAPTURE(perTile);
    vk::Renderer renderer(vk::RendererOptions{.validation = true, .lodWorkgroupsPerTile = perTile});
    const vk::ChartHandle handle = renderer.uploadChart(chart.image, nullptr, &chart.lod);
    const vk::Draw draw{handle, glm::mat4(1.0f), glm::vec4(1.0f), levels};
    CHECK(renderer.lodStream(draw, lookFrom({0, -3, 1}), lodOptions(1.0f)) == want);
    const vk::Draw selected{handle};
    std::vector<uint8_t> used;
    const std::vector<LodCorner> got = renderer.lodStream(selected, lookFrom({0.0f, -1.5f, 0.2f}), lodOptions(1.0f), &used);
    CHECK(distinct(used).size() >= 2);
    CHECK(got == lodStream(chart.image, chart.lod, topology, used));
    CHECK(renderer.validationMessages() == 0);
  }
}

TEST_CASE("compact layout: same streams as the float32 layout and remesh(), renders within 50 dB, <= 1/4 of its bytes") {
  const GeometryImage torus = bakedChain(readMesh(std::string(GIM_SOURCE_DIR) + "/scenes/square_torus.obj"), 65).image;
  struct Case {
    std::string name;
    GeometryImage image;
  } cases[] = {{"tent", tentImage()}, {"figure4", bakedScene("figure4")}, {"open box", bakedScene("openbox")},
               {"square torus", torus}, {"crinkled sheet", crinkledSheet()}};
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const GeometryImage& image = c.image;
    const vk::ChartHandle compact = gpu().uploadChart(image), plain = gpuFloat().uploadChart(image);
    // The ids (and so the position and normal each corner reads) are remesh()'s in both layouts.
    const std::vector<uint32_t> stream = gpu().triangleStream(compact);
    CHECK(stream == gpuFloat().triangleStream(plain));
    checkStreamMatchesRemesh(image);
    const vk::ChartDeviceBytes a = gpu().deviceBytes(compact), b = gpuFloat().deviceBytes(plain);
    CHECK(a.compact);
    CHECK(!b.compact);
    CHECK(!b.quantized);
    CHECK(b.levelSamples == image.pixels());
    CHECK(b.positions + b.normals + b.samples == 148 * image.pixels());
    CHECK(a.quantized);  // baked charts: 16 bits per axis suffice
    CHECK(a.positions == 8 * image.pixels());
    CHECK(a.samples == 8 * image.pixels());
    CHECK(a.perSample() * 4.0 <= 148.0);
    MESSAGE(c.name << ": " << a.perSample() << " device bytes a sample (float32 layout " << b.perSample() << ")");
    const vk::Camera camera = vk::frame(image.bounds);
    for (vk::Shading shading : {vk::Shading::Lit, vk::Shading::Normals}) {
      const vk::Draw draws[] = {{compact, glm::mat4(1.0f), vk::kDefaultBaseColor}};
      const vk::Draw plainDraws[] = {{plain, glm::mat4(1.0f), vk::kDefaultBaseColor}};
      const vk::Image x = gpu().render(draws, camera, small(shading));
      const vk::Image y = gpuFloat().render(plainDraws, camera, small(shading));
      const vk::ImageDiff diff = vk::compareImages(x, y);
      size_t differ = 0;
      for (size_t i = 0; i < x.rgba.size(); i += 4) differ += std::memcmp(&x.rgba[i], &y.rgba[i], 4) != 0;
      MESSAGE(c.name << " shading " << int(shading) << ": PSNR " << diff.psnr << " dB, max " << diff.maxAbsDiff << ", "
                     << differ << " of " << x.rgba.size() / 4 << " pixels differ");
      // The crinkled sheet has about 8 triangles a pixel, every edge a crease with normals tens of
      // degrees apart: moving the vertices by 1e-5 of the diagonal (16 bits) moves some edges
      // across pixel centres, and those pixels take the neighbouring facet's colour.
      CHECK(diff.psnr >= (c.name == "crinkled sheet" ? 40.0 : 50.0));
    }
    gpu().release(compact);
    gpuFloat().release(plain);
  }
  CHECK(gpu().validationMessages() == 0);
  CHECK(gpuFloat().validationMessages() == 0);
}

TEST_CASE("compact layout: a LOD chain's stream is lodStream()'s, its atlas <= 1/4 of the float32 bytes") {
  const Chart chart = bakedChain(readMesh(std::string(GIM_SOURCE_DIR) + "/scenes/square_torus.obj"), 65);
  const LodTopology topology = lodTopology(chart.image, chart.lod);
  const vk::ChartHandle compact = gpu().uploadChart(chart.image, nullptr, &chart.lod);
  const vk::ChartHandle plain = gpuFloat().uploadChart(chart.image, nullptr, &chart.lod);
  const vk::ChartDeviceBytes a = gpu().deviceBytes(compact), b = gpuFloat().deviceBytes(plain);
  size_t samples = chart.image.pixels();
  for (const GeometryImage& level : chart.lod.levels) samples += level.pixels();
  CHECK(a.levelSamples == samples);
  CHECK(a.quantized);
  CHECK(a.total() * 4 <= b.total());
  MESSAGE("LOD chain: " << a.perSample() << " device bytes a sample (float32 layout " << b.perSample() << ")");
  const size_t T = size_t(chart.lod.tiles), L = chart.lod.levelCount();
  std::vector<uint8_t> levels(T * T);
  for (size_t t = 0; t < levels.size(); ++t) levels[t] = uint8_t((t * 3 + t / T) % L);
  const vk::Camera camera = vk::frame(chart.image.bounds);
  const std::vector<LodCorner> want = lodStream(chart.image, chart.lod, topology, levels);
  CHECK(gpu().lodStream({compact, glm::mat4(1.0f), glm::vec4(1.0f), levels}, camera, lodOptions(1.0f)) == want);
  CHECK(gpuFloat().lodStream({plain, glm::mat4(1.0f), glm::vec4(1.0f), levels}, camera, lodOptions(1.0f)) == want);
  const vk::Draw draw{compact, glm::mat4(1.0f), vk::kDefaultBaseColor, levels};
  const vk::Draw plainDraw{plain, glm::mat4(1.0f), vk::kDefaultBaseColor, levels};
  const vk::Image x = gpu().render({&draw, 1}, camera, lodOptions(1.0f));
  const vk::Image y = gpuFloat().render({&plainDraw, 1}, camera, lodOptions(1.0f));
  CHECK(vk::compareImages(x, y).psnr >= 50.0);
  gpu().release(compact);
  gpuFloat().release(plain);
  CHECK(gpu().validationMessages() == 0);
  CHECK(gpuFloat().validationMessages() == 0);
}

TEST_CASE("compact layout: distinct positions keep distinct words, else positions stay float32") {
  // Two samples 1e-6 apart (distinct floats; a quantization step is 1.5e-5 here) round to the same
  // words: one takes a free neighbouring code within 1e-5 of the diagonal, so the stream passes,
  // which compare stored words, still keep the triangles remesh() keeps (fandisk at 257 has such
  // a pair).
  GeometryImage image = tentImage();
  image.position[1] = image.position[0] + glm::vec3(1e-6f, 0.0f, 0.0f);
  REQUIRE(!sameBits(image.position[1], image.position[0]));
  vk::ChartHandle handle = gpu().uploadChart(image);
  vk::ChartDeviceBytes bytes = gpu().deviceBytes(handle);
  CHECK(bytes.quantized);
  CHECK(bytes.movedPositions == 1);
  checkStreamMatchesRemesh(image);
  gpu().release(handle);
  // 40 distinct positions within one quantization cell: its 26 neighbours cannot hold them all.
  for (int k = 0; k < 40; ++k) image.position[size_t(k)] = image.position[0] + glm::vec3(float(k) * 1e-7f, 0.0f, 0.0f);
  handle = gpu().uploadChart(image);
  bytes = gpu().deviceBytes(handle);
  CHECK(bytes.compact);
  CHECK(!bytes.quantized);
  CHECK(bytes.positions == 16 * image.pixels());
  checkStreamMatchesRemesh(image);
  gpu().release(handle);
  CHECK(gpu().validationMessages() == 0);
}
