// Scene -> glTF 2.0 (.glb) and flattenScene, read back with tinygltf (an independent reader and
// PNG decoder). The scene: a tetrahedron (closed, cut into one chart) instanced three times, one
// of them mirrored, and a mesh of two disk charts, one with a base colour image; a hierarchy
// with translation, rotation, scale and matrix nodes and a second root.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <glm/gtc/matrix_transform.hpp>
#include <tiny_gltf.h>

#include "bake/bake.h"
#include "core/error.h"
#include "core/invalid.h"
#include "export/export.h"
#include "remesh/remesh.h"
#include "scenes/scenes.h"
#include "scenes/solids.h"

using namespace gim;
namespace fs = std::filesystem;

namespace {

constexpr int kN = 9;

GeometryImage bakeAt(const SurfaceMesh& mesh, const char* source) {
  BakeOptions o;
  o.resolution = kN;
  o.source = source;
  return bake(mesh, o);
}

// 9 x 9: a checkerboard in red, x and y ramps in green and blue, alpha below 255 (a writer that
// premultiplies or flips rows changes the bytes).
Rgba8Image checkerboard() {
  Rgba8Image image;
  image.width = image.height = 9;
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 9; ++x)
      image.rgba.insert(image.rgba.end(), {uint8_t((x + y) % 2 ? 255 : 0), uint8_t(20 * x), uint8_t(5 + 20 * y), uint8_t(100 + 10 * x + y)});
  return image;
}

Node node(const char* name, int parent, std::vector<uint32_t> children, int mesh) {
  Node n;
  n.name = name;
  n.parent = parent;
  n.children = std::move(children);
  n.mesh = mesh;
  return n;
}

// Charts: 0 tetrahedron (mesh 0 "tetrahedron", material 0), 1 figure-4 patch (mesh 1, material 1),
// 2 flat grid with the checkerboard (mesh 1, material 0).
// Nodes: 0 root (T) -> 1 group (R, S) -> 2 tet a (T), 3 tet mirror (S -1,1,1 and T), 4 tet
// matrix (matrix); 0 -> 5 patch (T); 6 a second root without mesh (a name JSON must escape).
const Scene& testScene() {
  static const Scene scene = [] {
    Scene s;
    s.source = "test scene";
    s.charts.push_back(Chart{bakeAt(scenes::tetrahedron(), "tetrahedron"), 0, 0, {}, {}});
    s.charts.push_back(Chart{bakeAt(scenes::figure4Patch(1, 0.25), "figure4"), 1, 1, {}, {}});
    s.charts.push_back(Chart{bakeAt(scenes::flatGrid(2), "grid"), 1, 0, checkerboard(), {}});
    s.meshes = {SceneMesh{"tetrahedron", {0}}, SceneMesh{"patch and grid", {1, 2}}};
    Material red;
    red.name = "red";
    red.baseColorFactor = {1.0f, 0.1f, 0.2f, 0.9f};
    red.metallicFactor = 0.25f;
    red.roughnessFactor = 0.75f;
    red.emissiveFactor = {0.5f, 0.0f, 0.125f};
    red.alphaMode = AlphaMode::Mask;
    red.alphaCutoff = 0.3f;
    red.doubleSided = true;
    Material plain;
    plain.name = "plain";
    plain.alphaMode = AlphaMode::Blend;
    s.materials = {red, plain};

    s.nodes.push_back(node("root", -1, {1, 5}, -1));
    s.nodes[0].translation = {1.0, 2.0, 3.0};
    s.nodes.push_back(node("group", 0, {2, 3, 4}, -1));
    s.nodes[1].rotation = glm::angleAxis(0.5, glm::normalize(glm::dvec3(1.0, 1.0, 0.0)));
    s.nodes[1].scale = glm::dvec3(2.0);
    s.nodes.push_back(node("tet a", 1, {}, 0));
    s.nodes[2].translation = {0.5, 0.0, 0.0};
    s.nodes.push_back(node("tet mirror", 1, {}, 0));
    s.nodes[3].translation = {-2.0, 0.0, 0.0};
    s.nodes[3].scale = {-1.0, 1.0, 1.0};
    s.nodes.push_back(node("tet matrix", 1, {}, 0));
    s.nodes[4].hasMatrix = true;
    s.nodes[4].matrix = glm::rotate(glm::translate(glm::dmat4(1.0), glm::dvec3(0.0, 3.0, 0.0)), 1.0, glm::dvec3(0.0, 0.0, 1.0));
    s.nodes.push_back(node("patch", 0, {}, 1));
    s.nodes[5].translation = {0.0, 0.0, -1.0};
    s.nodes.push_back(node("say \"hi\" \\ \xc3\xa9", -1, {}, -1));
    s.roots = {0, 6};
    s.upAxis = 1;
    REQUIRE(s.structureProblem() == "");
    return s;
  }();
  return scene;
}

// A flat n x n chart over the unit square (z = 0, normal +z): one vertex per pixel, so n = 256
// and more need UNSIGNED_INT indices.
Scene flatScene(int n) {
  GeometryImage image;
  image.width = image.height = n;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      image.position.emplace_back(float(x) / float(n - 1), float(y) / float(n - 1), 0.0f);
      image.uv.emplace_back(image.position.back());
    }
  image.normal.assign(image.pixels() * 8, glm::vec3(0, 0, 1));
  image.flags.assign(image.pixels(), 0);
  image.feature.assign(image.pixels(), kInvalid);
  image.updateBounds();
  return singleMeshScene({image}, "flat");
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("gim_export_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

tinygltf::Model load(const fs::path& path) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = loader.LoadBinaryFromFile(&model, &err, &warn, path.string());
  INFO(err << warn);
  REQUIRE(ok);
  CHECK(err.empty());
  CHECK(warn.empty());
  return model;
}

// The accessor's elements as T (tightly packed, as the writer emits them).
template <class T>
std::vector<T> elements(const tinygltf::Model& model, int accessor) {
  const tinygltf::Accessor& a = model.accessors.at(size_t(accessor));
  const tinygltf::BufferView& view = model.bufferViews.at(size_t(a.bufferView));
  REQUIRE(view.byteStride == 0);
  REQUIRE(view.byteLength == a.count * sizeof(T));
  std::vector<T> out(a.count);
  std::memcpy(out.data(), model.buffers.at(size_t(view.buffer)).data.data() + view.byteOffset + a.byteOffset, view.byteLength);
  return out;
}

std::vector<uint32_t> indices(const tinygltf::Model& model, int accessor) {
  const int type = model.accessors.at(size_t(accessor)).componentType;
  if (type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) return elements<uint32_t>(model, accessor);
  REQUIRE(type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
  const std::vector<uint16_t> small = elements<uint16_t>(model, accessor);
  return {small.begin(), small.end()};
}

std::vector<double> vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

double signedVolume(const RenderMesh& m, size_t firstTriangle, size_t triangles) {
  double v = 0;
  for (size_t t = firstTriangle; t < firstTriangle + triangles; ++t) {
    const glm::dvec3 a(m.positions[m.indices[3 * t]]), b(m.positions[m.indices[3 * t + 1]]), c(m.positions[m.indices[3 * t + 2]]);
    v += glm::dot(a, glm::cross(b, c)) / 6.0;
  }
  return v;
}

// Triangles whose corner normals all point to the side their counter-clockwise winding faces.
// Slivers (sine of the angle at the first corner below 1e-3) are left out: float rounding of
// their positions decides their winding.
size_t facingOut(const RenderMesh& m, size_t firstTriangle, size_t triangles) {
  size_t out = 0;
  for (size_t t = firstTriangle; t < firstTriangle + triangles; ++t) {
    const uint32_t* i = &m.indices[3 * t];
    const glm::dvec3 a(m.positions[i[0]]), b(m.positions[i[1]]), c(m.positions[i[2]]);
    const glm::dvec3 face = glm::cross(b - a, c - a);
    if (glm::length(face) <= 1e-3 * glm::length(b - a) * glm::length(c - a)) continue;
    bool all = true;
    for (int k = 0; k < 3; ++k) all = all && glm::dot(face, glm::dvec3(m.normals[i[k]])) > 0;
    out += all;
  }
  return out;
}

}  // namespace

TEST_CASE("the .glb keeps nodes, names, transforms, instancing, meshes and materials") {
  const Scene& scene = testScene();
  TempDir dir;
  const fs::path path = dir.path / "scene.glb";
  writeSceneGlb(path.string(), scene);
  const tinygltf::Model model = load(path);

  CHECK(model.asset.version == "2.0");
  REQUIRE(model.scenes.size() == 1);
  CHECK(model.defaultScene == 0);
  CHECK(model.scenes[0].nodes == std::vector<int>{0, 6});
  REQUIRE(model.nodes.size() == scene.nodes.size());
  size_t withMesh = 0;
  for (size_t i = 0; i < scene.nodes.size(); ++i) {
    CAPTURE(i);
    const Node& want = scene.nodes[i];
    const tinygltf::Node& got = model.nodes[i];
    CHECK(got.name == want.name);
    CHECK(got.mesh == want.mesh);
    withMesh += got.mesh >= 0;
    CHECK(std::vector<uint32_t>(got.children.begin(), got.children.end()) == want.children);
    if (want.hasMatrix) {
      REQUIRE(got.matrix.size() == 16);
      for (int k = 0; k < 16; ++k) CHECK(got.matrix[size_t(k)] == want.matrix[k / 4][k % 4]);
      CHECK(got.translation.empty());
    } else {
      CHECK(got.matrix.empty());
      // Defaults are left out; the rest is exact.
      CHECK((got.translation.empty() ? std::vector<double>{0, 0, 0} : got.translation) == vec(want.translation));
      CHECK((got.scale.empty() ? std::vector<double>{1, 1, 1} : got.scale) == vec(want.scale));
      const glm::dquat q = want.rotation;
      CHECK((got.rotation.empty() ? std::vector<double>{0, 0, 0, 1} : got.rotation) == std::vector<double>{q.x, q.y, q.z, q.w});
    }
  }
  std::vector<int> parent(model.nodes.size(), -1);
  for (size_t i = 0; i < model.nodes.size(); ++i)
    for (int ch : model.nodes[i].children) parent.at(size_t(ch)) = int(i);
  for (size_t i = 0; i < scene.nodes.size(); ++i) CHECK(parent[i] == scene.nodes[i].parent);
  CHECK(model.nodes[1].rotation.size() == 4);
  CHECK(model.nodes[3].scale == std::vector<double>{-1, 1, 1});
  CHECK(withMesh == 4);
  CHECK(withMesh == scene.instances().size());

  REQUIRE(model.meshes.size() == 2);
  CHECK(model.meshes[0].name == "tetrahedron");
  CHECK(model.meshes[1].name == "patch and grid");
  REQUIRE(model.meshes[0].primitives.size() == 1);
  REQUIRE(model.meshes[1].primitives.size() == 2);

  // Materials 0 and 1 as in the scene; material 2 is the textured copy of material 0 (chart 2).
  REQUIRE(model.materials.size() == 3);
  CHECK(model.meshes[0].primitives[0].material == 0);
  CHECK(model.meshes[1].primitives[0].material == 1);
  CHECK(model.meshes[1].primitives[1].material == 2);
  for (int g = 0; g < 3; ++g) {
    CAPTURE(g);
    const Material& want = scene.materials[g == 2 ? 0 : size_t(g)];
    const tinygltf::Material& got = model.materials[size_t(g)];
    CHECK(got.name == want.name);
    const auto& pbr = got.pbrMetallicRoughness;
    REQUIRE(pbr.baseColorFactor.size() == 4);
    for (int k = 0; k < 4; ++k) CHECK(float(pbr.baseColorFactor[size_t(k)]) == want.baseColorFactor[k]);
    CHECK(float(pbr.metallicFactor) == want.metallicFactor);
    CHECK(float(pbr.roughnessFactor) == want.roughnessFactor);
    REQUIRE(got.emissiveFactor.size() == 3);
    for (int k = 0; k < 3; ++k) CHECK(float(got.emissiveFactor[size_t(k)]) == want.emissiveFactor[k]);
    CHECK(got.doubleSided == want.doubleSided);
    CHECK(pbr.baseColorTexture.index == (g == 2 ? 0 : -1));
  }
  CHECK(model.materials[0].alphaMode == "MASK");
  CHECK(float(model.materials[0].alphaCutoff) == 0.3f);
  CHECK(model.materials[1].alphaMode == "BLEND");
  CHECK(model.materials[2].alphaMode == "MASK");
}

TEST_CASE("primitives are the charts' remeshes: positions, normals, indices, bounds") {
  const Scene& scene = testScene();
  TempDir dir;
  const fs::path path = dir.path / "scene.glb";
  writeSceneGlb(path.string(), scene);
  const tinygltf::Model model = load(path);
  REQUIRE(model.meshes.size() == 2);
  for (size_t m = 0; m < 2; ++m)
    for (size_t p = 0; p < scene.meshes[m].charts.size(); ++p) {
      const uint32_t c = scene.meshes[m].charts[p];
      CAPTURE(c);
      const RemeshResult want = remesh(scene.charts[c].image);
      const tinygltf::Primitive& prim = model.meshes[m].primitives.at(p);
      CHECK(prim.mode == TINYGLTF_MODE_TRIANGLES);
      const int position = prim.attributes.at("POSITION"), normal = prim.attributes.at("NORMAL");
      CHECK(prim.attributes.count("TEXCOORD_0") == (c == 2 ? 1u : 0u));

      const std::vector<glm::vec3> positions = elements<glm::vec3>(model, position);
      CHECK(positions == want.mesh.positions);
      CHECK(indices(model, prim.indices) == want.mesh.indices);
      // 81 pixels with at most 8 vertices each: UNSIGNED_SHORT suffices.
      CHECK(model.accessors[size_t(prim.indices)].componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
      const std::vector<glm::vec3> normals = elements<glm::vec3>(model, normal);
      REQUIRE(normals.size() == want.mesh.normals.size());
      for (size_t v = 0; v < normals.size(); ++v) {
        CHECK(glm::length(normals[v]) == doctest::Approx(1.0).epsilon(1e-6));
        CHECK(glm::dot(normals[v], want.mesh.normals[v]) == doctest::Approx(1.0).epsilon(1e-6));
      }
      // min/max: the exact float bounds, which are the chart's (every pixel has a vertex).
      const tinygltf::Accessor& a = model.accessors[size_t(position)];
      const Bounds b = boundsOf(want.mesh.positions);
      REQUIRE(a.minValues.size() == 3);
      REQUIRE(a.maxValues.size() == 3);
      for (int k = 0; k < 3; ++k) {
        CHECK(a.minValues[size_t(k)] == double(b[0][k]));
        CHECK(a.maxValues[size_t(k)] == double(b[1][k]));
        CHECK(a.minValues[size_t(k)] == double(scene.charts[c].image.bounds[0][k]));
        CHECK(a.maxValues[size_t(k)] == double(scene.charts[c].image.bounds[1][k]));
      }
    }
}

TEST_CASE("the base colour texture is the attribute image as PNG, TEXCOORD_0 hits each sample's texel") {
  const Scene& scene = testScene();
  const Rgba8Image& want = scene.charts[2].baseColor;
  TempDir dir;
  const fs::path path = dir.path / "scene.glb";
  writeSceneGlb(path.string(), scene);
  const tinygltf::Model model = load(path);

  REQUIRE(model.textures.size() == 1);
  REQUIRE(model.images.size() == 1);
  REQUIRE(model.samplers.size() == 1);
  CHECK(model.textures[0].source == 0);
  CHECK(model.textures[0].sampler == 0);
  CHECK(model.samplers[0].wrapS == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE);
  CHECK(model.samplers[0].wrapT == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE);
  const tinygltf::Image& image = model.images[0];
  CHECK(image.mimeType == "image/png");
  REQUIRE(image.bufferView >= 0);
  const tinygltf::BufferView& view = model.bufferViews[size_t(image.bufferView)];
  const unsigned char* png = model.buffers[0].data.data() + view.byteOffset;
  CHECK(std::memcmp(png, "\x89PNG\r\n\x1a\n", 8) == 0);
  // Decoded by tinygltf's own PNG decoder (stb_image): the same bytes, row 0 first.
  CHECK(image.width == 9);
  CHECK(image.height == 9);
  CHECK(image.component == 4);
  CHECK(image.bits == 8);
  CHECK(image.image == want.rgba);

  const tinygltf::Primitive& prim = model.meshes[1].primitives[1];
  const std::vector<glm::vec2> uv = elements<glm::vec2>(model, prim.attributes.at("TEXCOORD_0"));
  const RemeshResult r = remesh(scene.charts[2].image);
  REQUIRE(uv.size() == r.vertexOctantId.size());
  for (size_t v = 0; v < uv.size(); ++v) {
    const int pixel = int(r.vertexOctantId[v] / 8), x = pixel % kN, y = pixel / kN;
    CAPTURE(x);
    CAPTURE(y);
    // Geometry image and attribute image are both 9 x 9: sample (x, y) is texel (x, y), whose
    // centre is glTF uv ((x + 0.5) / 9, (y + 0.5) / 9).
    CHECK(uv[v].x == doctest::Approx((x + 0.5) / 9).epsilon(1e-6));
    CHECK(uv[v].y == doctest::Approx((y + 0.5) / 9).epsilon(1e-6));
    const int tx = int(std::floor(uv[v].x * 9)), ty = int(std::floor(uv[v].y * 9));
    REQUIRE(tx == x);
    REQUIRE(ty == y);
    CHECK(std::memcmp(&image.image[size_t(ty * 9 + tx) * 4], &want.rgba[size_t(y * 9 + x) * 4], 4) == 0);
  }
}

TEST_CASE("TEXCOORD_0 for an attribute image of another size: texel centres at i / (w - 1) of the domain") {
  // A 5 x 3 image over a 9 x 9 chart: pixel x = 2 is s = 1/4, where texel 1 of 5 has its centre
  // (1 / 4 of the domain), i.e. glTF u = 1.5 / 5; pixel y = 4 is t = 1/2, texel 1 of 3: v = 1.5 / 3.
  Scene s = testScene();
  Rgba8Image small;
  small.width = 5;
  small.height = 3;
  small.rgba.assign(5 * 3 * 4, 77);
  s.charts[2].baseColor = small;
  TempDir dir;
  const fs::path path = dir.path / "other.glb";
  writeSceneGlb(path.string(), s);
  const tinygltf::Model model = load(path);
  const std::vector<glm::vec2> uv = elements<glm::vec2>(model, model.meshes[1].primitives[1].attributes.at("TEXCOORD_0"));
  const RemeshResult r = remesh(s.charts[2].image);
  bool found = false;
  for (size_t v = 0; v < uv.size(); ++v) {
    const int pixel = int(r.vertexOctantId[v] / 8), x = pixel % kN, y = pixel / kN;
    CHECK(uv[v].x == doctest::Approx((x / 8.0 * 4 + 0.5) / 5).epsilon(1e-6));
    CHECK(uv[v].y == doctest::Approx((y / 8.0 * 2 + 0.5) / 3).epsilon(1e-6));
    if (x == 2 && y == 4) {
      found = true;
      CHECK(uv[v].x == doctest::Approx(1.5 / 5).epsilon(1e-7));
      CHECK(uv[v].y == doctest::Approx(1.5 / 3).epsilon(1e-7));
    }
    if (x == 0 && y == 0) CHECK(uv[v] == glm::vec2(0.1f, float(0.5 / 3)));
  }
  CHECK(found);
  CHECK(model.images.at(0).width == 5);
  CHECK(model.images.at(0).height == 3);
}

TEST_CASE("a chart of 65535 vertices or more has UNSIGNED_INT indices, smaller ones UNSIGNED_SHORT") {
  TempDir dir;
  for (int n : {255, 256}) {
    CAPTURE(n);
    const Scene s = flatScene(n);
    const fs::path path = dir.path / "flat.glb";
    writeSceneGlb(path.string(), s);
    const tinygltf::Model model = load(path);
    const tinygltf::Primitive& prim = model.meshes.at(0).primitives.at(0);
    const RemeshResult r = remesh(s.charts[0].image);
    REQUIRE(r.mesh.positions.size() == size_t(n) * size_t(n));  // 65025, 65536
    CHECK(model.accessors[size_t(prim.indices)].componentType ==
          (n == 256 ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT : TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT));
    CHECK(indices(model, prim.indices) == r.mesh.indices);
    CHECK(r.mesh.indices.size() == 6 * size_t(n - 1) * size_t(n - 1));
    CHECK(model.accessors[size_t(prim.attributes.at("POSITION"))].maxValues == std::vector<double>{1, 1, 0});
  }
}

TEST_CASE("the same scene gives the same bytes") {
  TempDir dir;
  const Scene copy = testScene();
  writeSceneGlb((dir.path / "a.glb").string(), testScene());
  writeSceneGlb((dir.path / "b.glb").string(), copy);
  const std::string a = slurp(dir.path / "a.glb"), b = slurp(dir.path / "b.glb");
  CHECK(a.size() > 1000);
  CHECK(a == b);
  // The container: header, JSON chunk, BIN chunk, 4-byte aligned.
  REQUIRE(a.size() >= 28);
  uint32_t length = 0, jsonLength = 0;
  std::memcpy(&length, a.data() + 8, 4);
  std::memcpy(&jsonLength, a.data() + 12, 4);
  CHECK(a.compare(0, 4, "glTF") == 0);
  CHECK(length == a.size());
  CHECK(jsonLength % 4 == 0);
  CHECK(a.compare(16, 4, "JSON") == 0);
  CHECK(a.compare(20 + jsonLength + 4, 4, std::string("BIN\0", 4)) == 0);
  // alphaCutoff only where alphaMode is MASK (materials 0 and 2).
  const std::string json = a.substr(20, jsonLength);
  size_t cutoffs = 0;
  for (size_t p = json.find("alphaCutoff"); p != std::string::npos; p = json.find("alphaCutoff", p + 1)) ++cutoffs;
  CHECK(cutoffs == 2);
}

TEST_CASE("write errors: a missing folder is Error(Io) and leaves no file, bad scenes are refused") {
  const Scene& scene = testScene();
  TempDir dir;
  const fs::path missing = dir.path / "no such folder" / "scene.glb";
  try {
    writeSceneGlb(missing.string(), scene);
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Io);
    CHECK(std::string(e.what()).find(missing.string()) == 0);
  }
  CHECK(fs::is_empty(dir.path));

  // The target is a folder: the temporary file is written, the rename fails, nothing is left.
  fs::create_directory(dir.path / "taken.glb");
  CHECK_THROWS_AS(writeSceneGlb((dir.path / "taken.glb").string(), scene), Error);
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 1);
  CHECK(fs::is_empty(dir.path / "taken.glb"));

  auto refused = [&](const Scene& bad, const std::string& part) {
    const fs::path p = dir.path / "bad.glb";
    try {
      writeSceneGlb(p.string(), bad);
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::InvalidArgument);
      CHECK_MESSAGE(std::string(e.what()).find(part) != std::string::npos, e.what());
    }
    CHECK(!fs::exists(p));
  };
  Scene s = testScene();
  s.materials[1].roughnessFactor = 1.5f;
  refused(s, "material 1 'plain': roughnessFactor outside [0, 1]");
  s = testScene();
  s.nodes[2].translation.y = std::nan("");
  refused(s, "node 2 'tet a': non-finite translation");
  s = testScene();
  s.charts[2].baseColor.rgba.pop_back();
  refused(s, "chart 2: base colour image of 9 x 9 has 323 bytes");
  s = testScene();
  s.nodes[5].mesh = 7;
  refused(s, "inconsistent scene: node 5: mesh 7 does not exist");
  s = testScene();
  s.charts[1].image.normal.pop_back();
  refused(s, "chart 1: ");
}

TEST_CASE("flattenScene: every instance in world space, mirrored ones still facing out") {
  const Scene& scene = testScene();
  const RenderMesh flat = flattenScene(scene);
  std::vector<RenderMesh> local;
  for (const Chart& c : scene.charts) local.push_back(remesh(c.image).mesh);
  const size_t tet = local[0].indices.size() / 3;
  const std::vector<Instance> instances = scene.instances();
  REQUIRE(instances.size() == 4);
  size_t triangles = 0, vertices = 0;
  for (const Instance& inst : instances)
    for (uint32_t c : scene.meshes[inst.mesh].charts) {
      triangles += local[c].indices.size() / 3;
      vertices += local[c].positions.size();
    }
  CHECK(flat.indices.size() == 3 * triangles);
  CHECK(flat.indices.size() == 3 * (3 * tet + local[1].indices.size() / 3 + local[2].indices.size() / 3));
  CHECK(flat.positions.size() == vertices);
  CHECK(flat.normals.size() == vertices);
  CHECK(flat.texcoords.empty());

  // Instances in order: tet a, tet mirror, tet matrix, patch. Each tetrahedron is closed: its
  // signed volume is its local one times |det| (8 for the group's scale 2, mirror or not).
  const double v0 = signedVolume(local[0], 0, tet);
  REQUIRE(v0 > 0.1);
  CHECK(glm::determinant(glm::dmat3(instances[1].world)) == doctest::Approx(-8.0));
  const size_t facing0 = facingOut(local[0], 0, tet);
  CHECK(facing0 > tet * 9 / 10);
  for (size_t i = 0; i < 3; ++i) {
    CAPTURE(i);
    CHECK(signedVolume(flat, i * tet, tet) == doctest::Approx(8 * v0).epsilon(1e-5));
    // Slivers near facingOut's 1e-3 threshold may change sides by round-off in world space.
    const size_t slack = 2 + tet / 100;
    CHECK(facingOut(flat, i * tet, tet) + slack >= facing0);
    CHECK(facingOut(flat, i * tet, tet) <= facing0 + slack);
  }
  // A vertex of the mirrored instance: the world transform applied to the local position.
  const glm::vec3 p = local[0].positions[5];
  const glm::vec3 q = flat.positions[local[0].positions.size() + 5];
  const glm::dvec3 expect(instances[1].world * glm::dvec4(glm::dvec3(p), 1.0));
  CHECK(q.x == doctest::Approx(expect.x));
  CHECK(q.y == doctest::Approx(expect.y));
  CHECK(q.z == doctest::Approx(expect.z));
  for (const glm::vec3& n : flat.normals) CHECK(glm::length(n) == doctest::Approx(1.0).epsilon(1e-6));
  for (uint32_t i : flat.indices) REQUIRE(i < flat.positions.size());
}

TEST_CASE("writes the scene for the glTF validator into the build folder") {
  // tests/CMakeLists.txt runs the Khronos validator on this file (test "export: glTF validator").
  const fs::path dir = fs::path(GIM_BINARY_DIR) / "export";
  fs::create_directories(dir);
  const fs::path path = dir / "validator_scene.glb";
  writeSceneGlb(path.string(), testScene());
  const tinygltf::Model model = load(path);
  CHECK(model.nodes.size() == 7);
  writeSceneGlb((dir / "validator_large.glb").string(), flatScene(256));  // UNSIGNED_INT indices
}
