#include "scene_glb.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <map>

#include <glm/gtc/matrix_transform.hpp>

#include "core/error.h"
#include "io/glb.h"
#include "scenes/scenes.h"
#include "scenes/solids.h"

namespace gim::bench {

void appendSolid(InputPrimitive& prim, const SurfaceMesh& mesh, const glm::dmat4& xf, double creaseDeg,
                 const std::function<glm::vec4(const Vec3&)>& color) {
  if (!prim.points.empty() && prim.colors.empty() != !color)
    throw Error(ErrorKind::InvalidArgument, prim.label + ": colours on some solids only");
  std::vector<Vec3> p(mesh.numVertices());
  for (size_t v = 0; v < p.size(); ++v) p[v] = Vec3(xf * glm::dvec4(mesh.positions()[v], 1.0));
  const std::vector<Triangle> tris = mesh.triangles();
  std::vector<Vec3> areaNormal(tris.size());  // length = 2 * area
  std::vector<std::vector<uint32_t>> around(p.size());
  for (size_t t = 0; t < tris.size(); ++t) {
    const Triangle& f = tris[t];
    areaNormal[t] = glm::cross(p[f[1]] - p[f[0]], p[f[2]] - p[f[0]]);
    for (uint32_t v : f) around[v].push_back(uint32_t(t));
  }
  const double cosCrease = std::cos(creaseDeg * M_PI / 180.0);
  auto unit = [](const Vec3& n) {
    const double len = glm::length(n);
    return len > 0 ? n / len : Vec3(0, 0, 1);
  };
  std::map<std::pair<uint32_t, std::array<uint32_t, 3>>, uint32_t> index;  // (vertex, normal bits) -> point
  for (size_t t = 0; t < tris.size(); ++t) {
    const Vec3 own = unit(areaNormal[t]);
    Triangle out{};
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = tris[t][size_t(k)];
      Vec3 sum(0);
      for (uint32_t g : around[v])
        if (glm::dot(unit(areaNormal[g]), own) >= cosCrease) sum += areaNormal[g];
      const glm::vec3 n(unit(sum));
      const std::pair<uint32_t, std::array<uint32_t, 3>> key{
          v, {std::bit_cast<uint32_t>(n.x), std::bit_cast<uint32_t>(n.y), std::bit_cast<uint32_t>(n.z)}};
      auto [it, fresh] = index.emplace(key, uint32_t(prim.points.size()));
      if (fresh) {
        prim.points.push_back(p[v]);
        prim.normals.push_back(n);
        if (color) prim.colors.push_back(color(p[v]));
      }
      out[size_t(k)] = it->second;
    }
    prim.triangles.push_back(out);
  }
}

namespace {

void appendU32(std::string& out, uint32_t v) {
  for (int k = 0; k < 4; ++k) out += char((v >> (8 * k)) & 0xff);
}
void appendFloat(std::string& out, float x) { appendU32(out, std::bit_cast<uint32_t>(x)); }

std::string num(double x) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}
std::string numF(float x) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}
template <class V>
std::string arr(const V& v, int n) {
  std::string out = "[";
  for (int k = 0; k < n; ++k) {
    if (k) out += ',';
    out += num(double(v[k]));
  }
  return out + "]";
}
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) out += c;
  }
  return out + "\"";
}

}  // namespace

std::string encodeSceneGlb(const InputScene& scene) {
  if (!scene.textures.empty())
    throw Error(ErrorKind::InvalidArgument, scene.source + ": encodeSceneGlb writes no textures");
  std::string bin, accessors, views, meshes;
  size_t accessorCount = 0;
  auto addView = [&](size_t offset, size_t length, int target) {
    if (!views.empty()) views += ',';
    views += "{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) + ",\"byteLength\":" + std::to_string(length) +
             ",\"target\":" + std::to_string(target) + "}";
  };
  auto addAccessor = [&](int componentType, size_t count, const char* type, const std::string& extra) {
    if (!accessors.empty()) accessors += ',';
    accessors += "{\"bufferView\":" + std::to_string(accessorCount) + ",\"componentType\":" +
                 std::to_string(componentType) + ",\"count\":" + std::to_string(count) + ",\"type\":\"" + type + "\"" +
                 extra + "}";
    return accessorCount++;
  };
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const InputMesh& mesh = scene.meshes[m];
    if (m) meshes += ',';
    meshes += "{\"name\":" + quoted(mesh.name) + ",\"primitives\":[";
    for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
      const InputPrimitive& p = mesh.primitives[pi];
      const size_t n = p.points.size();
      if (n == 0 || (!p.normals.empty() && p.normals.size() != n) || (!p.texcoords.empty() && p.texcoords.size() != n) ||
          (!p.colors.empty() && p.colors.size() != n))
        throw Error(ErrorKind::InvalidArgument, scene.source + ": " + p.label + ": attribute sizes do not match");
      glm::vec3 lo(p.points[0]), hi(p.points[0]);
      size_t offset = bin.size();
      for (const Vec3& q : p.points) {
        const glm::vec3 f(q);
        lo = glm::min(lo, f), hi = glm::max(hi, f);
        for (int k = 0; k < 3; ++k) appendFloat(bin, f[k]);
      }
      addView(offset, bin.size() - offset, 34962);
      std::string attributes =
          "\"POSITION\":" + std::to_string(addAccessor(5126, n, "VEC3", ",\"min\":" + arr(lo, 3) + ",\"max\":" + arr(hi, 3)));
      auto addAttribute = [&](const char* name, const float* data, int width, const char* type) {
        const size_t off = bin.size();
        for (size_t i = 0; i < n * size_t(width); ++i) appendFloat(bin, data[i]);
        addView(off, bin.size() - off, 34962);
        attributes += std::string(",\"") + name + "\":" + std::to_string(addAccessor(5126, n, type, ""));
      };
      if (!p.normals.empty()) addAttribute("NORMAL", &p.normals[0].x, 3, "VEC3");
      if (!p.texcoords.empty()) addAttribute("TEXCOORD_0", &p.texcoords[0].x, 2, "VEC2");
      if (!p.colors.empty()) addAttribute("COLOR_0", &p.colors[0].x, 4, "VEC4");
      offset = bin.size();
      for (const Triangle& t : p.triangles)
        for (uint32_t i : t) {
          if (i >= n) throw Error(ErrorKind::IndexOutOfRange, scene.source + ": " + p.label + ": index beyond its points");
          appendU32(bin, i);
        }
      addView(offset, bin.size() - offset, 34963);
      const size_t indices = addAccessor(5125, p.triangles.size() * 3, "SCALAR", "");
      if (pi) meshes += ',';
      meshes += "{\"attributes\":{" + attributes + "},\"indices\":" + std::to_string(indices) +
                (p.material >= 0 ? ",\"material\":" + std::to_string(p.material) : std::string()) + ",\"mode\":4}";
    }
    meshes += "]}";
  }
  std::string materials;
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    const Material& f = scene.materials[i].factors;
    if (i) materials += ',';
    materials += "{\"name\":" + quoted(f.name) + ",\"pbrMetallicRoughness\":{\"baseColorFactor\":" +
                 arr(f.baseColorFactor, 4) + ",\"metallicFactor\":" + numF(f.metallicFactor) +
                 ",\"roughnessFactor\":" + numF(f.roughnessFactor) + "}" +
                 (f.doubleSided ? ",\"doubleSided\":true" : "") + "}";
  }
  std::string nodes;
  for (size_t i = 0; i < scene.nodes.size(); ++i) {
    const Node& node = scene.nodes[i];
    if (i) nodes += ',';
    nodes += "{\"name\":" + quoted(node.name);
    if (node.mesh >= 0) nodes += ",\"mesh\":" + std::to_string(node.mesh);
    if (!node.children.empty()) {
      nodes += ",\"children\":[";
      for (size_t c = 0; c < node.children.size(); ++c) {
        if (c) nodes += ',';
        nodes += std::to_string(node.children[c]);
      }
      nodes += "]";
    }
    if (node.hasMatrix) {
      nodes += ",\"matrix\":[";
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) {
          if (c || r) nodes += ',';
          nodes += num(node.matrix[c][r]);
        }
      nodes += "]";
    } else {
      if (node.translation != glm::dvec3(0.0)) nodes += ",\"translation\":" + arr(node.translation, 3);
      if (node.rotation != glm::dquat(1.0, 0.0, 0.0, 0.0))
        nodes += ",\"rotation\":[" + num(node.rotation.x) + "," + num(node.rotation.y) + "," + num(node.rotation.z) +
                 "," + num(node.rotation.w) + "]";
      if (node.scale != glm::dvec3(1.0)) nodes += ",\"scale\":" + arr(node.scale, 3);
    }
    nodes += "}";
  }
  std::string roots;
  for (size_t r = 0; r < scene.roots.size(); ++r) {
    if (r) roots += ',';
    roots += std::to_string(scene.roots[r]);
  }
  std::string json = "{\"asset\":{\"generator\":\"gim_bench\",\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[" +
                     roots + "]}],\"nodes\":[" + nodes + "],\"meshes\":[" + meshes + "]";
  if (!materials.empty()) json += ",\"materials\":[" + materials + "]";
  json += ",\"accessors\":[" + accessors + "],\"bufferViews\":[" + views + "],\"buffers\":[{\"byteLength\":" +
          std::to_string(bin.size()) + "}]}";
  return glbContainer(std::move(json), std::move(bin));
}

namespace {

Material colored(const char* name, glm::vec4 factor) {
  Material m;
  m.name = name;
  m.baseColorFactor = factor;
  m.metallicFactor = 0.0f;
  m.roughnessFactor = 0.6f;
  return m;
}

glm::dmat4 translate(double x, double y, double z) { return glm::translate(glm::dmat4(1.0), glm::dvec3(x, y, z)); }

}  // namespace

InputScene componentsScene() {
  InputScene s;
  s.source = "components.glb";
  s.upAxis = 1;
  InputPrimitive prim;
  prim.label = "mesh 0 'solids' primitive 0";
  prim.material = 0;
  const auto paint = [](const Vec3& q) {
    return glm::vec4(float(0.5 + 0.5 * std::sin(1.3 * q.x)), float(0.5 + 0.5 * std::cos(1.7 * q.y + 0.5)),
                     float(0.5 + 0.5 * std::sin(2.1 * q.z + q.x)), 1.0f);
  };
  appendSolid(prim, scenes::squareTorus(48), glm::dmat4(1.0), 30.0, paint);
  appendSolid(prim, scenes::pipeHole(48), translate(3.5, 0, 0), 30.0, paint);
  appendSolid(prim, scenes::openBox(24), glm::scale(translate(5.5, -1, -1), glm::dvec3(2.0)), 30.0, paint);
  s.meshes.push_back(InputMesh{"solids", {std::move(prim)}});
  s.materials.push_back(InputMaterial{colored("painted", glm::vec4(1.0f)), {}});
  Node node;
  node.name = "solids";
  node.mesh = 0;
  s.nodes.push_back(node);
  s.roots = {0};
  return s;
}

InputScene instancedScene() {
  InputScene s;
  s.source = "instanced.glb";
  s.upAxis = 1;
  InputPrimitive pipe;
  pipe.label = "mesh 0 'pipe' primitive 0";
  pipe.material = 0;
  appendSolid(pipe, scenes::pipeHole(48), glm::dmat4(1.0), 30.0);
  InputPrimitive slab;
  slab.label = "mesh 1 'slab' primitive 0";
  slab.material = 1;
  appendSolid(slab, scenes::holedSlab(3), glm::dmat4(1.0), 30.0);
  s.meshes.push_back(InputMesh{"pipe", {std::move(pipe)}});
  s.meshes.push_back(InputMesh{"slab", {std::move(slab)}});
  s.materials.push_back(InputMaterial{colored("red", glm::vec4(0.8f, 0.2f, 0.1f, 1.0f)), {}});
  s.materials.push_back(InputMaterial{colored("blue", glm::vec4(0.1f, 0.3f, 0.9f, 1.0f)), {}});
  auto add = [&](const char* name, int parent, int mesh) -> Node& {
    Node n;
    n.name = name;
    n.parent = parent;
    n.mesh = mesh;
    s.nodes.push_back(n);
    if (parent >= 0) s.nodes[size_t(parent)].children.push_back(uint32_t(s.nodes.size() - 1));
    return s.nodes.back();
  };
  add("assembly", -1, -1).translation = glm::dvec3(0.0, 0.0, 1.0);
  add("pipe a", 0, 0);
  {
    Node& n = add("pipe rotated", 0, 0);
    n.translation = glm::dvec3(3.0, 0.0, 0.0);
    n.rotation = glm::angleAxis(M_PI / 2, glm::dvec3(0, 0, 1));
  }
  {
    Node& n = add("pipe mirrored", 0, 0);
    n.translation = glm::dvec3(6.0, 0.0, 0.0);
    n.scale = glm::dvec3(-1.0, 1.0, 1.0);
  }
  {
    Node& n = add("pipe small", 0, 0);
    n.translation = glm::dvec3(9.0, 0.0, 0.0);
    n.scale = glm::dvec3(0.5);
  }
  {
    Node& n = add("slab", 0, 1);
    n.translation = glm::dvec3(0.0, -4.0, -3.0);
    n.scale = glm::dvec3(1.5);
  }
  s.roots = {0};
  return s;
}

}  // namespace gim::bench
