#include "format/scene_json.h"

#include <cmath>
#include <initializer_list>
#include <limits>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "format/parts.h"

namespace gim::format {

namespace {

// ordered_json keeps keys in insertion order: the writer's fixed order is the file's order.
using Json = nlohmann::ordered_json;

// Our schema nests 4 deep; anything far deeper is not ours, and is refused before parsing.
constexpr int kMaxDepth = 16;

const char* alphaModeName(AlphaMode mode) {
  switch (mode) {
    case AlphaMode::Mask: return "MASK";
    case AlphaMode::Blend: return "BLEND";
    default: return "OPAQUE";
  }
}

// ---- Writing ----

struct Writer {
  const std::string& where;

  [[noreturn]] void fail(const std::string& problem) const { throw Error(ErrorKind::InvalidArgument, where + problem); }
  double number(double v, const std::string& what) const {
    if (!std::isfinite(v)) fail(what + " is not finite");
    return v;
  }
  Json numbers(const double* v, int count, const std::string& what) const {
    Json a = Json::array();
    for (int i = 0; i < count; ++i) a.push_back(number(v[i], what));
    return a;
  }
  Json name(const std::string& s, const std::string& what) const {
    try {
      (void)Json(s).dump();
    } catch (const Json::exception&) {
      fail(what + ": name is not valid UTF-8");
    }
    return s;
  }
};

Json materialJson(const Writer& w, const Material& m, const std::string& what) {
  const double base[4] = {m.baseColorFactor.r, m.baseColorFactor.g, m.baseColorFactor.b, m.baseColorFactor.a};
  const double emissive[3] = {m.emissiveFactor.r, m.emissiveFactor.g, m.emissiveFactor.b};
  Json j = Json::object();
  j["name"] = w.name(m.name, what);
  j["baseColorFactor"] = w.numbers(base, 4, what + ": baseColorFactor");
  j["metallicFactor"] = w.number(m.metallicFactor, what + ": metallicFactor");
  j["roughnessFactor"] = w.number(m.roughnessFactor, what + ": roughnessFactor");
  j["emissiveFactor"] = w.numbers(emissive, 3, what + ": emissiveFactor");
  j["alphaMode"] = alphaModeName(m.alphaMode);
  j["alphaCutoff"] = w.number(m.alphaCutoff, what + ": alphaCutoff");
  j["doubleSided"] = m.doubleSided;
  return j;
}

Json nodeJson(const Writer& w, const Node& n, const std::string& what) {
  Json j = Json::object();
  j["name"] = w.name(n.name, what);
  j["parent"] = n.parent;
  j["children"] = n.children;
  j["mesh"] = n.mesh;
  if (n.hasMatrix) {
    j["matrix"] = w.numbers(&n.matrix[0][0], 16, what + ": matrix");  // column-major, as glTF
  } else {
    const double rotation[4] = {n.rotation.x, n.rotation.y, n.rotation.z, n.rotation.w};  // glTF order
    j["translation"] = w.numbers(&n.translation[0], 3, what + ": translation");
    j["rotation"] = w.numbers(rotation, 4, what + ": rotation");
    j["scale"] = w.numbers(&n.scale[0], 3, what + ": scale");
  }
  return j;
}

// ---- Reading ----

struct Reader {
  const std::string& where;  // "<path>: part 0 (chart 0): gim:scene: "

  [[noreturn]] void fail(const std::string& at, const std::string& problem) const {
    formatError(where, at + ": " + problem);
  }
  [[noreturn]] void wrongType(const Json& j, const std::string& at, const char* expected) const {
    fail(at, std::string("expected ") + expected + ", found " + j.type_name());
  }
  const Json& object(const Json& j, const std::string& at, std::initializer_list<const char*> keys) const {
    if (!j.is_object()) wrongType(j, at, "an object");
    for (const auto& [key, value] : j.items()) {
      bool known = false;
      for (const char* k : keys) known = known || key == k;
      if (!known) fail(at, "unknown key \"" + key + "\"");
    }
    return j;
  }
  const Json& member(const Json& obj, const std::string& at, const char* key) const {
    const auto it = obj.find(key);
    if (it == obj.end()) fail(at, std::string("missing key \"") + key + "\"");
    return *it;
  }
  const Json& array(const Json& j, const std::string& at, size_t size = std::numeric_limits<size_t>::max()) const {
    if (!j.is_array()) wrongType(j, at, "an array");
    if (size != std::numeric_limits<size_t>::max() && j.size() != size)
      fail(at, "expected " + std::to_string(size) + " numbers, found " + std::to_string(j.size()));
    return j;
  }
  double number(const Json& j, const std::string& at) const {
    if (!j.is_number()) wrongType(j, at, "a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(at, "is not finite");
    return v;
  }
  float floatNumber(const Json& j, const std::string& at) const {
    const float v = float(number(j, at));
    if (!std::isfinite(v)) fail(at, "is out of the float range");
    return v;
  }
  int64_t integer(const Json& j, const std::string& at, int64_t lo, int64_t hi, const char* what) const {
    if (!j.is_number_integer()) wrongType(j, at, "an integer");
    if (j.is_number_unsigned() && j.get<uint64_t>() > uint64_t(std::numeric_limits<int64_t>::max()))
      fail(at, std::string(what) + " " + std::to_string(j.get<uint64_t>()) + " does not exist");
    const int64_t v = j.get<int64_t>();
    if (v < lo || v > hi) {
      if (hi < lo) fail(at, std::string(what) + " " + std::to_string(v) + " does not exist (there are none)");
      fail(at, std::string(what) + " " + std::to_string(v) + " does not exist (expected " + std::to_string(lo) +
                   " to " + std::to_string(hi) + ")");
    }
    return v;
  }
  std::string string(const Json& j, const std::string& at) const {
    if (!j.is_string()) wrongType(j, at, "a string");
    return j.get<std::string>();
  }
  bool boolean(const Json& j, const std::string& at) const {
    if (!j.is_boolean()) wrongType(j, at, "true or false");
    return j.get<bool>();
  }
  void numbers(const Json& j, const std::string& at, double* out, size_t count) const {
    array(j, at, count);
    for (size_t i = 0; i < count; ++i) out[i] = number(j[i], at + "[" + std::to_string(i) + "]");
  }
  template <class Index>
  std::vector<Index> indices(const Json& j, const std::string& at, size_t count, const char* what) const {
    array(j, at);
    std::vector<Index> out;
    for (size_t i = 0; i < j.size(); ++i)
      out.push_back(Index(integer(j[i], at + "[" + std::to_string(i) + "]", 0, int64_t(count) - 1, what)));
    return out;
  }
};

Material readMaterial(const Reader& r, const Json& j, const std::string& at) {
  r.object(j, at,
           {"name", "baseColorFactor", "metallicFactor", "roughnessFactor", "emissiveFactor", "alphaMode", "alphaCutoff",
            "doubleSided"});
  Material m;
  m.name = r.string(r.member(j, at, "name"), at + ".name");
  double base[4], emissive[3];
  r.numbers(r.member(j, at, "baseColorFactor"), at + ".baseColorFactor", base, 4);
  for (int i = 0; i < 4; ++i) m.baseColorFactor[i] = float(base[i]);
  m.metallicFactor = r.floatNumber(r.member(j, at, "metallicFactor"), at + ".metallicFactor");
  m.roughnessFactor = r.floatNumber(r.member(j, at, "roughnessFactor"), at + ".roughnessFactor");
  r.numbers(r.member(j, at, "emissiveFactor"), at + ".emissiveFactor", emissive, 3);
  for (int i = 0; i < 3; ++i) m.emissiveFactor[i] = float(emissive[i]);
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(m.baseColorFactor[i])) r.fail(at + ".baseColorFactor", "is out of the float range");
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(m.emissiveFactor[i])) r.fail(at + ".emissiveFactor", "is out of the float range");
  const std::string mode = r.string(r.member(j, at, "alphaMode"), at + ".alphaMode");
  if (mode == "OPAQUE")
    m.alphaMode = AlphaMode::Opaque;
  else if (mode == "MASK")
    m.alphaMode = AlphaMode::Mask;
  else if (mode == "BLEND")
    m.alphaMode = AlphaMode::Blend;
  else
    r.fail(at + ".alphaMode", "\"" + mode + "\" is not OPAQUE, MASK or BLEND");
  m.alphaCutoff = r.floatNumber(r.member(j, at, "alphaCutoff"), at + ".alphaCutoff");
  m.doubleSided = r.boolean(r.member(j, at, "doubleSided"), at + ".doubleSided");
  return m;
}

Node readNode(const Reader& r, const Json& j, const std::string& at, size_t nodes, size_t meshes) {
  r.object(j, at, {"name", "parent", "children", "mesh", "matrix", "translation", "rotation", "scale"});
  Node n;
  n.name = r.string(r.member(j, at, "name"), at + ".name");
  n.parent = int(r.integer(r.member(j, at, "parent"), at + ".parent", -1, int64_t(nodes) - 1, "node"));
  n.children = r.indices<uint32_t>(r.member(j, at, "children"), at + ".children", nodes, "node");
  n.mesh = int(r.integer(r.member(j, at, "mesh"), at + ".mesh", -1, int64_t(meshes) - 1, "mesh"));
  const bool trs = j.contains("translation") || j.contains("rotation") || j.contains("scale");
  if (j.contains("matrix")) {
    if (trs) r.fail(at, "has both a matrix and translation / rotation / scale");
    n.hasMatrix = true;
    r.numbers(r.member(j, at, "matrix"), at + ".matrix", &n.matrix[0][0], 16);
  } else {
    double rotation[4];
    r.numbers(r.member(j, at, "translation"), at + ".translation", &n.translation[0], 3);
    r.numbers(r.member(j, at, "rotation"), at + ".rotation", rotation, 4);
    r.numbers(r.member(j, at, "scale"), at + ".scale", &n.scale[0], 3);
    n.rotation = glm::dquat(rotation[3], rotation[0], rotation[1], rotation[2]);
  }
  return n;
}

// Deepest nesting of arrays and objects in `text`, outside strings (stops counting past kMaxDepth).
int nestingDepth(const std::string& text) {
  int depth = 0, deepest = 0;
  bool inString = false, escaped = false;
  for (char c : text) {
    if (inString) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        inString = false;
    } else if (c == '"') {
      inString = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > kMaxDepth) break;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

}  // namespace

std::string sceneToJson(const Scene& scene, const std::string& where) {
  const Writer w{where};
  if (scene.upAxis != 1 && scene.upAxis != 2) w.fail("up axis " + std::to_string(scene.upAxis) + " is not 1 (y) or 2 (z)");
  Json j = Json::object();
  j["source"] = w.name(scene.source, "scene source");
  j["upAxis"] = scene.upAxis;
  j["materials"] = Json::array();
  for (size_t i = 0; i < scene.materials.size(); ++i)
    j["materials"].push_back(materialJson(w, scene.materials[i], "material " + std::to_string(i)));
  j["meshes"] = Json::array();
  for (size_t i = 0; i < scene.meshes.size(); ++i) {
    Json m = Json::object();
    m["name"] = w.name(scene.meshes[i].name, "mesh " + std::to_string(i));
    m["charts"] = scene.meshes[i].charts;
    j["meshes"].push_back(std::move(m));
  }
  j["nodes"] = Json::array();
  for (size_t i = 0; i < scene.nodes.size(); ++i)
    j["nodes"].push_back(nodeJson(w, scene.nodes[i], "node " + std::to_string(i)));
  j["roots"] = scene.roots;
  return j.dump();
}

void sceneFromJson(const std::string& text, size_t charts, Scene& scene, const std::string& where) {
  const std::string at = where + "gim:scene: ";
  const Reader r{at};
  if (nestingDepth(text) > kMaxDepth) formatError(at, "nested more than " + std::to_string(kMaxDepth) + " deep");
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::exception& e) {
    formatError(at, "not JSON: " + oneLine(e.what()));
  }
  r.object(j, "scene", {"source", "upAxis", "materials", "meshes", "nodes", "roots"});
  scene.source = r.string(r.member(j, "scene", "source"), "source");
  scene.upAxis = int(r.integer(r.member(j, "scene", "upAxis"), "upAxis", 1, 2, "up axis"));
  const Json& materials = r.array(r.member(j, "scene", "materials"), "materials");
  if (materials.empty()) r.fail("materials", "empty (a scene has at least one material)");
  for (size_t i = 0; i < materials.size(); ++i)
    scene.materials.push_back(readMaterial(r, materials[i], "materials[" + std::to_string(i) + "]"));
  const Json& meshes = r.array(r.member(j, "scene", "meshes"), "meshes");
  for (size_t i = 0; i < meshes.size(); ++i) {
    const std::string m = "meshes[" + std::to_string(i) + "]";
    r.object(meshes[i], m, {"name", "charts"});
    scene.meshes.push_back(SceneMesh{r.string(r.member(meshes[i], m, "name"), m + ".name"),
                                     r.indices<uint32_t>(r.member(meshes[i], m, "charts"), m + ".charts", charts, "chart")});
  }
  const Json& nodes = r.array(r.member(j, "scene", "nodes"), "nodes");
  for (size_t i = 0; i < nodes.size(); ++i)
    scene.nodes.push_back(readNode(r, nodes[i], "nodes[" + std::to_string(i) + "]", nodes.size(), meshes.size()));
  scene.roots = r.indices<uint32_t>(r.member(j, "scene", "roots"), "roots", nodes.size(), "node");
}

}  // namespace gim::format
