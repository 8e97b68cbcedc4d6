// writeSceneGlb: the glTF JSON (nlohmann ordered_json: fixed key order, shortest round-trip
// numbers) and one binary buffer, in the .glb container of io/glb.h.
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "export/export.h"
#include "export/internal.h"
#include "io/glb.h"
#include "io/io.h"

namespace gim {

namespace {

static_assert(std::endian::native == std::endian::little, "the .glb buffer is written in host byte order");

using Json = nlohmann::ordered_json;

constexpr int kFloat = 5126, kUnsignedShort = 5123, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr int kLinear = 9729, kClampToEdge = 33071;

// Buffer 0 and the views and accessors into it.
struct Buffer {
  std::string bin;
  Json views = Json::array(), accessors = Json::array();

  size_t addView(const void* data, size_t bytes, int target) {
    while (bin.size() % 4) bin += '\0';
    Json view = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (target) view["target"] = target;
    bin.append(static_cast<const char*>(data), bytes);
    views.push_back(std::move(view));
    return views.size() - 1;
  }
  size_t addAccessor(size_t view, int componentType, size_t count, const char* type) {
    accessors.push_back({{"bufferView", view}, {"componentType", componentType}, {"count", count}, {"type", type}});
    return accessors.size() - 1;
  }
};

Json floats(const float* v, int count) {
  Json a = Json::array();
  for (int k = 0; k < count; ++k) a.push_back(double(v[k]));
  return a;
}

bool finite(std::initializer_list<double> values) {
  for (double v : values)
    if (!std::isfinite(v)) return false;
  return true;
}

std::string label(const char* kind, size_t index, const std::string& name) {
  std::string s = std::string(kind) + " " + std::to_string(index);
  if (!name.empty()) s += " '" + name + "'";
  return s;
}

Json nodeJson(const Node& node, size_t index, const std::string& path) {
  Json n = Json::object();
  if (!node.name.empty()) n["name"] = node.name;
  if (!node.children.empty()) n["children"] = node.children;
  if (node.mesh >= 0) n["mesh"] = node.mesh;
  auto bad = [&](const char* what) {
    throw Error(ErrorKind::InvalidArgument, path + ": " + label("node", index, node.name) + ": non-finite " + what);
  };
  if (node.hasMatrix) {
    Json m = Json::array();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) {
        if (!std::isfinite(node.matrix[c][r])) bad("matrix");
        m.push_back(node.matrix[c][r]);  // column-major, as glTF
      }
    if (node.matrix != glm::dmat4(1.0)) n["matrix"] = std::move(m);
    return n;
  }
  const glm::dvec3& t = node.translation;
  const glm::dquat& q = node.rotation;
  const glm::dvec3& s = node.scale;
  if (!finite({t.x, t.y, t.z})) bad("translation");
  if (!finite({q.x, q.y, q.z, q.w})) bad("rotation");
  if (!finite({s.x, s.y, s.z})) bad("scale");
  if (t != glm::dvec3(0.0)) n["translation"] = {t.x, t.y, t.z};
  if (q != glm::dquat(1.0, 0.0, 0.0, 0.0)) n["rotation"] = {q.x, q.y, q.z, q.w};
  if (s != glm::dvec3(1.0)) n["scale"] = {s.x, s.y, s.z};
  return n;
}

Json materialJson(const Material& m, size_t index, const std::string& path, int texture) {
  auto check = [&](bool ok, const char* what) {
    if (!ok) throw Error(ErrorKind::InvalidArgument, path + ": " + label("material", index, m.name) + ": " + what);
  };
  auto unit = [](float v) { return v >= 0.0f && v <= 1.0f; };  // false for NaN
  const glm::vec4& b = m.baseColorFactor;
  const glm::vec3& e = m.emissiveFactor;
  check(unit(b.r) && unit(b.g) && unit(b.b) && unit(b.a), "baseColorFactor outside [0, 1]");
  check(unit(m.metallicFactor), "metallicFactor outside [0, 1]");
  check(unit(m.roughnessFactor), "roughnessFactor outside [0, 1]");
  check(unit(e.r) && unit(e.g) && unit(e.b), "emissiveFactor outside [0, 1]");
  check(m.alphaCutoff >= 0.0f && std::isfinite(m.alphaCutoff), "alphaCutoff negative or non-finite");

  Json j = Json::object();
  if (!m.name.empty()) j["name"] = m.name;
  Json pbr = {{"baseColorFactor", floats(&b.r, 4)},
              {"metallicFactor", double(m.metallicFactor)},
              {"roughnessFactor", double(m.roughnessFactor)}};
  if (texture >= 0) pbr["baseColorTexture"] = {{"index", texture}};
  j["pbrMetallicRoughness"] = std::move(pbr);
  j["emissiveFactor"] = floats(&e.r, 3);
  j["alphaMode"] = m.alphaMode == AlphaMode::Mask ? "MASK" : m.alphaMode == AlphaMode::Blend ? "BLEND" : "OPAQUE";
  if (m.alphaMode == AlphaMode::Mask) j["alphaCutoff"] = double(m.alphaCutoff);
  j["doubleSided"] = m.doubleSided;
  return j;
}

// TEXCOORD_0 of every vertex (export.h): the attribute texel of its pixel's grid position.
std::vector<glm::vec2> chartTexcoords(const RemeshResult& r, const GeometryImage& chart, const Rgba8Image& image) {
  std::vector<glm::vec2> uv(r.vertexOctantId.size());
  const double w = image.width, h = image.height;
  for (size_t v = 0; v < uv.size(); ++v) {
    const uint32_t pixel = r.vertexOctantId[v] / 8;
    const uint32_t cw = uint32_t(chart.width);
    const double s = double(pixel % cw) / double(cw - 1), t = double(pixel / cw) / double(chart.height - 1);
    uv[v] = glm::vec2(float((s * (w - 1) + 0.5) / w), float((t * (h - 1) + 0.5) / h));
  }
  return uv;
}

// One primitive: POSITION (with min/max), NORMAL (unit), TEXCOORD_0 when given, indices.
Json primitiveJson(Buffer& buffer, RenderMesh& mesh, const std::vector<glm::vec2>& texcoords, int material) {
  const size_t count = mesh.positions.size();
  glm::vec3 lo = mesh.positions[0], hi = lo;
  for (const glm::vec3& p : mesh.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  for (glm::vec3& nrm : mesh.normals) nrm = glm::normalize(nrm);

  Json attributes = Json::object();
  const size_t position = buffer.addAccessor(buffer.addView(mesh.positions.data(), 12 * count, kArrayBuffer), kFloat, count, "VEC3");
  buffer.accessors[position]["min"] = floats(&lo.x, 3);
  buffer.accessors[position]["max"] = floats(&hi.x, 3);
  attributes["POSITION"] = position;
  attributes["NORMAL"] = buffer.addAccessor(buffer.addView(mesh.normals.data(), 12 * count, kArrayBuffer), kFloat, count, "VEC3");
  if (!texcoords.empty())
    attributes["TEXCOORD_0"] = buffer.addAccessor(buffer.addView(texcoords.data(), 8 * count, kArrayBuffer), kFloat, count, "VEC2");

  size_t indices;
  const size_t m = mesh.indices.size();
  if (count < 65535) {  // 65535 is the primitive restart value of UNSIGNED_SHORT
    std::vector<uint16_t> small(mesh.indices.begin(), mesh.indices.end());
    indices = buffer.addAccessor(buffer.addView(small.data(), 2 * m, kElementArrayBuffer), kUnsignedShort, m, "SCALAR");
  } else {
    indices = buffer.addAccessor(buffer.addView(mesh.indices.data(), 4 * m, kElementArrayBuffer), kUnsignedInt, m, "SCALAR");
  }
  return {{"attributes", std::move(attributes)}, {"indices", indices}, {"material", material}, {"mode", 4}};
}

std::string encodeScene(const std::string& path, const Scene& scene) {
  exporter::checkStructure(scene, path);
  Buffer buffer;
  Json materials = Json::array(), meshes = Json::array(), textures = Json::array(), images = Json::array();
  for (size_t i = 0; i < scene.materials.size(); ++i) materials.push_back(materialJson(scene.materials[i], i, path, -1));

  std::vector<const Rgba8Image*> textured;  // in mesh, then chart order
  for (size_t mi = 0; mi < scene.meshes.size(); ++mi) {
    const SceneMesh& sm = scene.meshes[mi];
    if (sm.charts.empty()) throw Error(ErrorKind::InvalidArgument, path + ": " + label("mesh", mi, sm.name) + ": no charts");
    Json primitives = Json::array();
    for (uint32_t c : sm.charts) {
      const Chart& chart = scene.charts[c];
      RemeshResult r = exporter::remeshChart(scene, c, path);
      std::vector<glm::vec2> texcoords;
      int material = int(chart.material);
      if (!chart.baseColor.empty()) {
        const Rgba8Image& image = chart.baseColor;
        if (image.rgba.size() != size_t(image.width) * size_t(image.height) * 4)
          throw Error(ErrorKind::InvalidArgument, path + ": chart " + std::to_string(c) + ": base colour image of " +
                                                      std::to_string(image.width) + " x " + std::to_string(image.height) +
                                                      " has " + std::to_string(image.rgba.size()) + " bytes");
        texcoords = chartTexcoords(r, chart.image, image);
        material = int(materials.size());
        materials.push_back(materialJson(scene.materials[chart.material], chart.material, path, int(textured.size())));
        textured.push_back(&image);
      }
      primitives.push_back(primitiveJson(buffer, r.mesh, texcoords, material));
    }
    Json mesh = Json::object();
    if (!sm.name.empty()) mesh["name"] = sm.name;
    mesh["primitives"] = std::move(primitives);
    meshes.push_back(std::move(mesh));
  }
  for (size_t k = 0; k < textured.size(); ++k) {
    const std::string png = exporter::encodePng(*textured[k], path + ": base colour texture " + std::to_string(k));
    images.push_back({{"bufferView", buffer.addView(png.data(), png.size(), 0)}, {"mimeType", "image/png"}});
    textures.push_back({{"sampler", 0}, {"source", k}});
  }

  Json gltf = Json::object();
  gltf["asset"] = {{"generator", "gim"}, {"version", "2.0"}};
  Json sceneJson = Json::object();
  if (!scene.roots.empty()) sceneJson["nodes"] = scene.roots;
  gltf["scene"] = 0;
  gltf["scenes"] = Json::array({std::move(sceneJson)});
  if (!scene.nodes.empty()) {
    Json nodes = Json::array();
    for (size_t i = 0; i < scene.nodes.size(); ++i) nodes.push_back(nodeJson(scene.nodes[i], i, path));
    gltf["nodes"] = std::move(nodes);
  }
  if (!meshes.empty()) gltf["meshes"] = std::move(meshes);
  gltf["materials"] = std::move(materials);
  if (!textures.empty()) {
    gltf["textures"] = std::move(textures);
    gltf["samplers"] = Json::array({{{"magFilter", kLinear}, {"minFilter", kLinear}, {"wrapS", kClampToEdge}, {"wrapT", kClampToEdge}}});
    gltf["images"] = std::move(images);
  }
  if (!buffer.accessors.empty()) gltf["accessors"] = std::move(buffer.accessors);
  if (!buffer.views.empty()) gltf["bufferViews"] = std::move(buffer.views);
  if (!buffer.bin.empty()) gltf["buffers"] = Json::array({{{"byteLength", buffer.bin.size()}}});

  std::string json = gltf.dump(-1, ' ', false, Json::error_handler_t::replace);  // bad UTF-8 in names -> U+FFFD
  if (28 + json.size() + buffer.bin.size() + 6 > std::numeric_limits<uint32_t>::max())
    throw Error(ErrorKind::Resource, path + ": scene of " + std::to_string(json.size() + buffer.bin.size()) +
                                         " bytes exceeds the 4 GiB a .glb can hold");
  return glbContainer(std::move(json), std::move(buffer.bin));
}

}  // namespace

void writeSceneGlb(const std::string& path, const Scene& scene) {
  writeFileAtomic(path, encodeScene(path, scene));
}

}  // namespace gim
