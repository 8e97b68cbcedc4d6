// glTF 2.0 (.gltf with embedded or external buffers, .glb) through tinygltf. The scene graph is
// flattened: every triangle primitive of every node of the default scene is transformed to world
// space and appended. Images are never decoded (textures cannot fail a load).
#include <cstring>
#include <string>

#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <tiny_gltf.h>

#include "io/soup.h"

namespace gim::io {

namespace {

bool ignoreImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;
}

std::string firstLine(const std::string& s) {
  size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "unknown error";
  size_t e = s.find_first_of("\r\n", b);
  return s.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

uint32_t readU32(const std::string& s, size_t at) {
  const auto* b = reinterpret_cast<const unsigned char*>(s.data()) + at;
  return uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
}

// A typed, strided window onto a buffer, checked against the buffer's size.
struct AccessorView {
  const unsigned char* data = nullptr;  // null: the accessor has no buffer view (all zeros)
  size_t stride = 0;
  size_t count = 0;
  int componentType = 0;
  int components = 0;
  bool normalized = false;

  double component(size_t i, int k) const {
    if (!data) return 0;
    const unsigned char* p = data + i * stride;
    switch (componentType) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: { float v; std::memcpy(&v, p + 4 * k, 4); return v; }
      case TINYGLTF_COMPONENT_TYPE_BYTE: { const double v = int8_t(p[k]); return normalized ? std::max(v / 127.0, -1.0) : v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: { const double v = p[k]; return normalized ? v / 255.0 : v; }
      case TINYGLTF_COMPONENT_TYPE_SHORT: { int16_t v; std::memcpy(&v, p + 2 * k, 2); return normalized ? std::max(v / 32767.0, -1.0) : v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t v; std::memcpy(&v, p + 2 * k, 2); return normalized ? v / 65535.0 : v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t v; std::memcpy(&v, p + 4 * k, 4); return v; }
    }
    return 0;
  }
};

struct GltfReader {
  const std::string& source;
  const tinygltf::Model& model;
  Soup soup;

  [[noreturn]] void error(ErrorKind kind, const std::string& what) const { fail(kind, source, what); }

  AccessorView view(int index, int type, const std::string& what) const {
    if (index < 0 || size_t(index) >= model.accessors.size())
      error(ErrorKind::Parse, what + ": accessor " + std::to_string(index) + " does not exist");
    const tinygltf::Accessor& a = model.accessors[size_t(index)];
    const std::string where = what + ": accessor " + std::to_string(index);
    if (a.sparse.isSparse) error(ErrorKind::Parse, where + ": sparse accessors are not supported");
    if (a.type != type) error(ErrorKind::Parse, where + ": unexpected element type");
    AccessorView v;
    v.count = a.count;
    v.componentType = a.componentType;
    v.components = tinygltf::GetNumComponentsInType(uint32_t(a.type));
    v.normalized = a.normalized;
    const int componentSize = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
    if (componentSize <= 0 || componentType(a.componentType) == 0 || v.components <= 0)
      error(ErrorKind::Parse, where + ": unsupported component type " + std::to_string(a.componentType));
    const size_t elementSize = size_t(componentSize) * size_t(v.components);
    if (a.bufferView < 0) return v;
    if (size_t(a.bufferView) >= model.bufferViews.size())
      error(ErrorKind::Parse, where + ": buffer view " + std::to_string(a.bufferView) + " does not exist");
    const tinygltf::BufferView& bv = model.bufferViews[size_t(a.bufferView)];
    if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size())
      error(ErrorKind::Parse, where + ": buffer " + std::to_string(bv.buffer) + " does not exist");
    const std::vector<unsigned char>& buffer = model.buffers[size_t(bv.buffer)].data;
    if (bv.byteOffset > buffer.size() || bv.byteLength > buffer.size() - bv.byteOffset)
      error(ErrorKind::Parse, where + ": buffer view " + std::to_string(a.bufferView) + " runs past the end of its buffer");
    v.stride = bv.byteStride ? bv.byteStride : elementSize;
    if (v.stride < elementSize) error(ErrorKind::Parse, where + ": byte stride smaller than an element");
    if (v.count > 0) {
      const size_t available = bv.byteLength;
      if (a.byteOffset > available || elementSize > available - a.byteOffset ||
          (v.count - 1) > (available - a.byteOffset - elementSize) / v.stride)
        error(ErrorKind::Parse, where + ": " + std::to_string(v.count) + " elements run past the end of buffer view " +
                                    std::to_string(a.bufferView));
    }
    v.data = buffer.data() + bv.byteOffset + a.byteOffset;
    return v;
  }

  static int componentType(int t) {
    switch (t) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: case TINYGLTF_COMPONENT_TYPE_BYTE: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      case TINYGLTF_COMPONENT_TYPE_SHORT: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return t;
    }
    return 0;
  }

  void addPrimitive(int meshIndex, int primIndex, int nodeIndex, const glm::dmat4& m) {
    const tinygltf::Primitive& prim = model.meshes[size_t(meshIndex)].primitives[size_t(primIndex)];
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN)
      return;  // points and lines have no surface
    const std::string label = "mesh " + std::to_string(meshIndex) + " primitive " + std::to_string(primIndex) +
                              " (node " + std::to_string(nodeIndex) + ")";
    const auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) error(ErrorKind::Parse, label + ": no POSITION attribute");
    const AccessorView positions = view(pos->second, TINYGLTF_TYPE_VEC3, label + " POSITION");
    const bool identity = m == glm::dmat4(1.0);
    const uint32_t base = uint32_t(soup.points.size());
    if (positions.count > 0xffffffffull - base) error(ErrorKind::Resource, label + ": too many vertices");
    for (size_t i = 0; i < positions.count; ++i) {
      Vec3 p(positions.component(i, 0), positions.component(i, 1), positions.component(i, 2));
      if (!identity) p = Vec3(m * glm::dvec4(p, 1.0));
      if (!isFinite(p))
        error(ErrorKind::NonFinite, label + ": vertex " + std::to_string(i) + ": non-finite position");
      soup.points.push_back(p);
    }

    uint32_t normalBase = kInvalid;
    const auto nrm = prim.attributes.find("NORMAL");
    if (nrm != prim.attributes.end()) {
      const AccessorView normals = view(nrm->second, TINYGLTF_TYPE_VEC3, label + " NORMAL");
      if (normals.count != positions.count)
        error(ErrorKind::Parse, label + ": NORMAL count " + std::to_string(normals.count) + " differs from POSITION count " +
                                    std::to_string(positions.count));
      // Padding keeps normal k of the whole soup at the same index as vertex k.
      if (soup.normals.size() < base) soup.normals.resize(base, glm::vec3(0));
      normalBase = uint32_t(soup.normals.size());
      const glm::dmat3 nm = glm::inverseTranspose(glm::dmat3(m));
      for (size_t i = 0; i < normals.count; ++i) {
        glm::dvec3 n(normals.component(i, 0), normals.component(i, 1), normals.component(i, 2));
        if (!identity) {
          n = nm * n;
          const double len = glm::length(n);
          if (len > 0) n /= len;
        }
        soup.normals.emplace_back(n);
      }
    }

    std::vector<uint32_t> indices;
    if (prim.indices >= 0) {
      const AccessorView iv = view(prim.indices, TINYGLTF_TYPE_SCALAR, label + " indices");
      if (iv.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
          iv.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          iv.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        error(ErrorKind::Parse, label + ": indices must be unsigned integers");
      indices.resize(iv.count);
      for (size_t i = 0; i < iv.count; ++i) {
        const double x = iv.component(i, 0);
        if (x >= double(positions.count))
          error(ErrorKind::IndexOutOfRange, label + ": index " + std::to_string(uint64_t(x)) + " out of range (" +
                                                std::to_string(positions.count) + " vertices)");
        indices[i] = uint32_t(x);
      }
    } else {
      indices.resize(positions.count);
      for (size_t i = 0; i < positions.count; ++i) indices[i] = uint32_t(i);
    }

    std::vector<Triangle> tris;
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (indices.size() % 3 != 0)
        error(ErrorKind::Parse, label + ": " + std::to_string(indices.size()) + " indices is not a multiple of 3");
      for (size_t i = 0; i + 2 < indices.size(); i += 3) tris.push_back({indices[i], indices[i + 1], indices[i + 2]});
    } else {
      // Strips and fans use repeated indices as restarts; those degenerate triangles are dropped.
      for (size_t i = 0; i + 2 < indices.size(); ++i) {
        Triangle t = mode == TINYGLTF_MODE_TRIANGLE_FAN ? Triangle{indices[i + 1], indices[i + 2], indices[0]}
                     : i % 2 == 0 ? Triangle{indices[i], indices[i + 1], indices[i + 2]}
                                  : Triangle{indices[i + 1], indices[i], indices[i + 2]};
        if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) tris.push_back(t);
      }
    }

    const bool flip = glm::determinant(glm::dmat3(m)) < 0;
    soup.groups.push_back({uint32_t(soup.triangles.size()), label});
    soup.rawFaces += tris.size();
    for (Triangle t : tris) {
      if (flip) std::swap(t[1], t[2]);
      for (uint32_t& i : t) i += base;
      soup.triangles.push_back(t);
      for (uint32_t i : t) soup.cornerNormals.push_back(normalBase == kInvalid ? kInvalid : normalBase + (i - base));
    }
  }

  static glm::dmat4 localTransform(const tinygltf::Node& n) {
    if (n.matrix.size() == 16) return glm::make_mat4(n.matrix.data());
    glm::dmat4 m(1.0);
    if (n.translation.size() == 3) m = glm::translate(m, glm::dvec3(n.translation[0], n.translation[1], n.translation[2]));
    if (n.rotation.size() == 4) m *= glm::mat4_cast(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]));
    if (n.scale.size() == 3) m = glm::scale(m, glm::dvec3(n.scale[0], n.scale[1], n.scale[2]));
    return m;
  }

  void run() {
    std::vector<int> roots;
    const int sceneIndex = model.defaultScene >= 0 ? model.defaultScene : model.scenes.empty() ? -1 : 0;
    if (sceneIndex >= 0) {
      if (size_t(sceneIndex) >= model.scenes.size())
        error(ErrorKind::Parse, "scene " + std::to_string(sceneIndex) + " does not exist");
      roots = model.scenes[size_t(sceneIndex)].nodes;
    } else {
      std::vector<uint8_t> isChild(model.nodes.size(), 0);
      for (const tinygltf::Node& n : model.nodes)
        for (int c : n.children)
          if (c >= 0 && size_t(c) < isChild.size()) isChild[size_t(c)] = 1;
      for (size_t i = 0; i < model.nodes.size(); ++i)
        if (!isChild[i]) roots.push_back(int(i));
    }
    // Depth-first in file order, with an explicit stack (a malformed file may nest deeply or
    // contain a cycle; glTF allows a node only one parent).
    std::vector<uint8_t> visited(model.nodes.size(), 0);
    std::vector<std::pair<int, glm::dmat4>> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, glm::dmat4(1.0));
    while (!stack.empty()) {
      const auto [index, parent] = stack.back();
      stack.pop_back();
      if (index < 0 || size_t(index) >= model.nodes.size())
        error(ErrorKind::Parse, "node " + std::to_string(index) + " does not exist");
      if (visited[size_t(index)]) error(ErrorKind::Parse, "node " + std::to_string(index) + " is reached twice (cycle or shared child)");
      visited[size_t(index)] = 1;
      const tinygltf::Node& node = model.nodes[size_t(index)];
      const glm::dmat4 m = parent * localTransform(node);
      if (node.mesh >= 0) {
        if (size_t(node.mesh) >= model.meshes.size())
          error(ErrorKind::Parse, "node " + std::to_string(index) + ": mesh " + std::to_string(node.mesh) + " does not exist");
        for (size_t p = 0; p < model.meshes[size_t(node.mesh)].primitives.size(); ++p) addPrimitive(node.mesh, int(p), index, m);
      }
      for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.emplace_back(*it, m);
    }
    if (soup.normals.empty()) soup.cornerNormals.clear();
  }
};

}  // namespace

Soup parseGltf(const std::string& source, const std::string& bytes, bool binary, const std::string& baseDir) {
  if (binary) {
    if (bytes.size() < 12 || bytes.compare(0, 4, "glTF") != 0) fail(ErrorKind::Parse, source, "not a binary glTF file (bad magic)");
    if (readU32(bytes, 4) != 2) fail(ErrorKind::Parse, source, "unsupported GLB version " + std::to_string(readU32(bytes, 4)));
    if (readU32(bytes, 8) > bytes.size())
      fail(ErrorKind::Io, source, "truncated GLB: header says " + std::to_string(readU32(bytes, 8)) + " bytes, file has " +
                                      std::to_string(bytes.size()));
  }
  if (bytes.size() > 0xffffffffull) fail(ErrorKind::Resource, source, "glTF files of 4 GiB or more are not supported");
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(ignoreImage, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                                       unsigned(bytes.size()), baseDir)
                         : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), unsigned(bytes.size()), baseDir);
  if (!ok) fail(ErrorKind::Parse, source, firstLine(err));
  GltfReader reader{source, model, {}};
  reader.soup.source = source;
  reader.run();
  return std::move(reader.soup);
}

}  // namespace gim::io
