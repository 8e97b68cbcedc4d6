// glTF 2.0 (.gltf with embedded or external buffers, .glb) through tinygltf, read into an
// InputScene: meshes of triangle primitives in local space (strips and fans converted, points and
// lines skipped with a note), nodes with their transforms, materials with KHR_texture_transform,
// decoded textures. parseGltf (readMesh) flattens it: every primitive of every instance in world
// space; it never decodes images, so textures cannot fail a mesh load.
// File access is confined: external buffers and images must be regular files inside the model's
// folder (or below it), at most kMaxExternalBytes each; anything else is an error naming the uri.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <set>
#include <string>

#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <tiny_gltf.h>

#include "io/glb.h"
#include "io/gltf_meshopt.h"
#include "io/soup.h"

namespace gim::io {

namespace {

// Keeps the encoded bytes; decodeImage() decodes them on demand with its own messages.
bool keepImageBytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes,
                    int size, void*) {
  image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

constexpr uint64_t kMaxExternalBytes = uint64_t(2) << 30;  // 2 GiB per external file

// The folder external files must stay in, and the first access problem (tinygltf reports its
// own, less precise, message).
struct Confinement {
  std::filesystem::path root;
  std::string problem;
  bool problemOutside = false;
};

// Resolves `path` (already joined to the base folder by tinygltf) and checks it is a regular file
// inside the root; on failure records why.
// tinygltf may probe several candidate paths: a problem inside the folder (missing, not a regular
// file, too large) is more telling than a probe outside it, so it wins.
void record(Confinement& c, const std::string& problem, bool outside) {
  if (c.problem.empty() || (!outside && c.problemOutside)) {
    c.problem = problem;
    c.problemOutside = outside;
  }
}

// A uri tinygltf could not decode as a base64 data URI reaches the file callbacks joined to the
// base folder ("dir/data:text/plain,..."): it names no file.
bool isDataUri(const std::string& path) {
  const size_t at = path.find("data:");
  return at != std::string::npos && (at == 0 || path[at - 1] == '/');
}

std::string shortened(const std::string& text) { return text.size() <= 60 ? text : text.substr(0, 57) + "..."; }

// Checks that `path` is inside the root and that `st` (the file's status) is a regular file of at
// most kMaxExternalBytes; records why not.
bool acceptable(const std::string& path, const struct stat& st, Confinement& c) {
  if (!S_ISREG(st.st_mode)) {
    record(c, "external file '" + path + "' is not a regular file", false);
    return false;
  }
  if (uint64_t(st.st_size) > kMaxExternalBytes) {
    record(c, "external file '" + path + "' is larger than 2 GiB", false);
    return false;
  }
  return true;
}

// Resolves `path` and checks that it lies inside the root; on failure records why.
bool inside(const std::string& path, Confinement& c, std::filesystem::path& resolved) {
  if (isDataUri(path)) {
    const std::string uri = path.substr(path.find("data:"));
    record(c, "data URI '" + shortened(uri) + "' is not base64-encoded (glTF reads ';base64,' data URIs only)", false);
    return false;
  }
  std::error_code ec;
  resolved = std::filesystem::weakly_canonical(std::filesystem::path(path), ec);
  if (ec) {
    record(c, "external file '" + path + "' cannot be resolved", false);
    return false;
  }
  const auto [rootEnd, pEnd] = std::mismatch(c.root.begin(), c.root.end(), resolved.begin(), resolved.end());
  if (rootEnd != c.root.end()) {
    record(c, "external file '" + path + "' is outside the model's folder", true);
    return false;
  }
  return true;
}

bool fsFileExists(const std::string& path, void* user) {
  Confinement& c = *static_cast<Confinement*>(user);
  std::filesystem::path p;
  if (!inside(path, c, p)) return false;
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) {
    record(c, "external file '" + path + "' not found", false);
    return false;
  }
  return acceptable(path, st, c);
}

std::string fsExpand(const std::string& path, void*) { return path; }

// Opens first, then checks what was opened (fstat), so that the file read is the file checked.
bool fsRead(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  Confinement& c = *static_cast<Confinement*>(user);
  const auto failed = [&] {
    if (err) *err += c.problem + "\n";
    return false;
  };
  std::filesystem::path p;
  if (!inside(path, c, p)) return failed();
  // O_NONBLOCK: opening a FIFO must not wait for a writer (it is refused as not a regular file);
  // O_NOFOLLOW: p is resolved, so a link here appeared after the check.
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOFOLLOW);
  if (fd < 0) {
    record(c, "external file '" + path + "' " + (errno == ENOENT ? "not found" : "cannot be opened"), false);
    return failed();
  }
  struct stat st {};
  bool ok = ::fstat(fd, &st) == 0 && acceptable(path, st, c);
  if (ok) {
    out->resize(size_t(st.st_size));
    size_t got = 0;
    while (got < out->size()) {
      const ssize_t n = ::read(fd, out->data() + got, out->size() - got);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      got += size_t(n);
    }
    if (got != out->size()) {
      record(c, "external file '" + path + "' read error (" + std::to_string(got) + " of " +
                    std::to_string(out->size()) + " bytes)", false);
      ok = false;
    }
  }
  ::close(fd);
  return ok ? true : failed();
}

bool fsWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "writing is not allowed while reading\n";
  return false;
}

std::string firstLine(const std::string& s) {
  size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "unknown error";
  size_t e = s.find_first_of("\r\n", b);
  return s.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

// A typed, strided window onto a buffer, checked against the buffer's size.
struct AccessorView {
  const unsigned char* data = nullptr;  // null: the accessor has no buffer view (all zeros)
  std::shared_ptr<const std::vector<unsigned char>> owned;  // sparse accessors: the dense elements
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


// Extensions whose meaning this reader keeps (KHR_mesh_quantization only widens accessor types,
// which AccessorView reads anyway); a file that requires any other is refused.
// (EXT_meshopt_compression is decoded before tinygltf reads the file: gltf_meshopt.h.)
const std::set<std::string> kSupportedRequired = {"KHR_texture_transform", "KHR_mesh_quantization",
                                                  "KHR_materials_emissive_strength"};

struct GltfReader {
  const std::string& source;
  const tinygltf::Model& model;
  bool decodeImages = false;
  InputScene scene;

  [[noreturn]] void error(ErrorKind kind, const std::string& what) const { fail(kind, source, what); }

  AccessorView view(int index, int type, const std::string& what) const {
    if (index < 0 || size_t(index) >= model.accessors.size())
      error(ErrorKind::Parse, what + ": accessor " + std::to_string(index) + " does not exist");
    const tinygltf::Accessor& a = model.accessors[size_t(index)];
    const std::string where = what + ": accessor " + std::to_string(index);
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
    if (a.bufferView < 0) {
      // All zeros: glTF allows it, but no real file needs more elements than its bytes could hold.
      if (v.count > 16 * model.accessors.size() + (uint64_t(1) << 24))
        error(ErrorKind::Parse, where + ": " + std::to_string(v.count) + " elements without a buffer view");
    } else {
      const size_t stride = model.bufferViews.size() > size_t(a.bufferView) && model.bufferViews[size_t(a.bufferView)].byteStride
                                ? model.bufferViews[size_t(a.bufferView)].byteStride
                                : elementSize;
      if (stride < elementSize) error(ErrorKind::Parse, where + ": byte stride smaller than an element");
      v.data = bytes(a.bufferView, a.byteOffset, v.count, stride, elementSize, where);
      v.stride = stride;
    }
    if (a.sparse.isSparse) densify(a, v, elementSize, where);
    return v;
  }

  // `count` elements of `elementSize` bytes, `stride` apart, at `offset` in buffer view `index`,
  // checked against the view and its buffer.
  const unsigned char* bytes(int index, size_t offset, size_t count, size_t stride, size_t elementSize,
                             const std::string& where) const {
    if (index < 0 || size_t(index) >= model.bufferViews.size())
      error(ErrorKind::Parse, where + ": buffer view " + std::to_string(index) + " does not exist");
    const tinygltf::BufferView& bv = model.bufferViews[size_t(index)];
    if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size())
      error(ErrorKind::Parse, where + ": buffer " + std::to_string(bv.buffer) + " does not exist");
    const std::vector<unsigned char>& buffer = model.buffers[size_t(bv.buffer)].data;
    if (bv.byteOffset > buffer.size() || bv.byteLength > buffer.size() - bv.byteOffset)
      error(ErrorKind::Parse, where + ": buffer view " + std::to_string(index) + " runs past the end of its buffer");
    if (count > 0) {
      const size_t available = bv.byteLength;
      if (offset > available || elementSize > available - offset || (count - 1) > (available - offset - elementSize) / stride)
        error(ErrorKind::Parse, where + ": " + std::to_string(count) + " elements run past the end of buffer view " +
                                    std::to_string(index));
    }
    return buffer.data() + bv.byteOffset + offset;
  }

  // A sparse accessor as dense elements: the base (or zeros), then each listed element replaced.
  void densify(const tinygltf::Accessor& a, AccessorView& v, size_t elementSize, const std::string& where) const {
    const std::string at = where + ": sparse";
    if (a.sparse.count < 0 || size_t(a.sparse.count) > v.count)
      error(ErrorKind::Parse, at + " count " + std::to_string(a.sparse.count) + " is not 0.." + std::to_string(v.count));
    const int indexType = a.sparse.indices.componentType;
    const size_t indexSize = indexType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE    ? 1
                             : indexType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                             : indexType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT   ? 4
                                                                                   : 0;
    if (indexSize == 0) error(ErrorKind::Parse, at + " indices: component type " + std::to_string(indexType) + " is not unsigned");
    const size_t n = size_t(a.sparse.count);
    const unsigned char* indices = bytes(a.sparse.indices.bufferView, size_t(std::max(a.sparse.indices.byteOffset, 0)), n,
                                         indexSize, indexSize, at + " indices");
    const unsigned char* values = bytes(a.sparse.values.bufferView, size_t(std::max(a.sparse.values.byteOffset, 0)), n,
                                        elementSize, elementSize, at + " values");
    auto dense = std::make_shared<std::vector<unsigned char>>(v.count * elementSize, 0);
    if (v.data)
      for (size_t i = 0; i < v.count; ++i) std::memcpy(dense->data() + i * elementSize, v.data + i * v.stride, elementSize);
    for (size_t k = 0; k < n; ++k) {
      uint32_t index = 0;
      std::memcpy(&index, indices + k * indexSize, indexSize);  // little-endian, as glTF
      if (index >= v.count)
        error(ErrorKind::Parse, at + " index " + std::to_string(index) + " (entry " + std::to_string(k) + ") is not below " +
                                    std::to_string(v.count));
      std::memcpy(dense->data() + size_t(index) * elementSize, values + k * elementSize, elementSize);
    }
    v.data = dense->data();
    v.stride = elementSize;
    v.owned = std::move(dense);
  }

  static int componentType(int t) {
    switch (t) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: case TINYGLTF_COMPONENT_TYPE_BYTE: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      case TINYGLTF_COMPONENT_TYPE_SHORT: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return t;
    }
    return 0;
  }

  // A per-vertex attribute with the same count as POSITION; `types` lists accepted element types.
  AccessorView attribute(const tinygltf::Primitive& prim, const char* name, std::initializer_list<int> types,
                         size_t count, const std::string& label) const {
    const auto it = prim.attributes.find(name);
    if (it == prim.attributes.end()) return {};
    int type = *types.begin();
    if (it->second >= 0 && size_t(it->second) < model.accessors.size())
      for (int t : types)
        if (model.accessors[size_t(it->second)].type == t) type = t;
    AccessorView v = view(it->second, type, label + " " + name);
    if (v.count != count)
      error(ErrorKind::Parse, label + ": " + name + " count " + std::to_string(v.count) + " differs from POSITION count " +
                                  std::to_string(count));
    return v;
  }

  void readPrimitive(int meshIndex, int primIndex, InputMesh& out) {
    const tinygltf::Mesh& mesh = model.meshes[size_t(meshIndex)];
    const tinygltf::Primitive& prim = mesh.primitives[size_t(primIndex)];
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    const std::string label = "mesh " + std::to_string(meshIndex) + " primitive " + std::to_string(primIndex);
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      const char* kind = mode == TINYGLTF_MODE_POINTS ? "points" : "lines";
      scene.notes.push_back(label + ": " + kind + " skipped (no surface)");
      return;
    }
    const auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) error(ErrorKind::Parse, label + ": no POSITION attribute");
    const AccessorView positions = view(pos->second, TINYGLTF_TYPE_VEC3, label + " POSITION");
    if (positions.count > 0xfffffffeull) error(ErrorKind::Resource, label + ": too many vertices");

    InputPrimitive p;
    p.label = label + (mesh.name.empty() ? std::string() : " '" + mesh.name + "'");
    p.material = prim.material;
    if (p.material >= int(model.materials.size()))
      error(ErrorKind::Parse, label + ": material " + std::to_string(p.material) + " does not exist");
    p.points.resize(positions.count);
    for (size_t i = 0; i < positions.count; ++i) {
      const Vec3 q(positions.component(i, 0), positions.component(i, 1), positions.component(i, 2));
      if (!isFinite(q)) error(ErrorKind::NonFinite, label + ": vertex " + std::to_string(i) + ": non-finite position");
      if (constexpr double fmax = std::numeric_limits<float>::max(); std::abs(q.x) > fmax || std::abs(q.y) > fmax || std::abs(q.z) > fmax)
        error(ErrorKind::NonFinite, label + ": vertex " + std::to_string(i) + ": position beyond float range");
      p.points[i] = q;
    }
    if (const AccessorView v = attribute(prim, "NORMAL", {TINYGLTF_TYPE_VEC3}, positions.count, label); v.count) {
      p.normals.resize(v.count);
      for (size_t i = 0; i < v.count; ++i) p.normals[i] = glm::vec3(v.component(i, 0), v.component(i, 1), v.component(i, 2));
    }
    // The texcoord set the primitive's base colour texture reads (TEXCOORD_0 without one).
    const std::string uvSet = "TEXCOORD_" + std::to_string(std::max(0, baseColorSet(prim.material)));
    if (const AccessorView v = attribute(prim, uvSet.c_str(), {TINYGLTF_TYPE_VEC2}, positions.count, label); v.count) {
      p.texcoords.resize(v.count);
      for (size_t i = 0; i < v.count; ++i) p.texcoords[i] = glm::vec2(v.component(i, 0), v.component(i, 1));
    }
    if (const AccessorView v = attribute(prim, "COLOR_0", {TINYGLTF_TYPE_VEC4, TINYGLTF_TYPE_VEC3}, positions.count, label);
        v.count) {
      p.colors.resize(v.count);
      for (size_t i = 0; i < v.count; ++i)
        p.colors[i] = glm::vec4(v.component(i, 0), v.component(i, 1), v.component(i, 2), v.components == 4 ? v.component(i, 3) : 1.0);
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

    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (indices.size() % 3 != 0)
        error(ErrorKind::Parse, label + ": " + std::to_string(indices.size()) + " indices is not a multiple of 3");
      for (size_t i = 0; i + 2 < indices.size(); i += 3) p.triangles.push_back({indices[i], indices[i + 1], indices[i + 2]});
    } else {
      // Strips and fans use repeated indices as restarts; those degenerate triangles are dropped.
      for (size_t i = 0; i + 2 < indices.size(); ++i) {
        Triangle t = mode == TINYGLTF_MODE_TRIANGLE_FAN ? Triangle{indices[i + 1], indices[i + 2], indices[0]}
                     : i % 2 == 0 ? Triangle{indices[i], indices[i + 1], indices[i + 2]}
                                  : Triangle{indices[i + 1], indices[i], indices[i + 2]};
        if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) p.triangles.push_back(t);
      }
    }
    out.primitives.push_back(std::move(p));
  }

  static void readNodeTransform(const tinygltf::Node& n, Node& out) {
    if (n.matrix.size() == 16) {
      out.hasMatrix = true;
      out.matrix = glm::make_mat4(n.matrix.data());
    }
    if (n.translation.size() == 3) out.translation = glm::dvec3(n.translation[0], n.translation[1], n.translation[2]);
    if (n.rotation.size() == 4) out.rotation = glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
    if (n.scale.size() == 3) out.scale = glm::dvec3(n.scale[0], n.scale[1], n.scale[2]);
  }

  TextureRef textureRef(const tinygltf::TextureInfo& info, const std::string& where) {
    TextureRef ref;
    if (info.index < 0) return ref;
    if (size_t(info.index) >= model.textures.size())
      error(ErrorKind::Parse, where + ": texture " + std::to_string(info.index) + " does not exist");
    ref.texture = info.index;
    ref.texCoord = info.texCoord;
    const auto ext = info.extensions.find("KHR_texture_transform");
    if (ext != info.extensions.end() && ext->second.IsObject()) {
      const tinygltf::Value& t = ext->second;
      auto vec2 = [&](const char* key, glm::vec2 fallback) {
        if (!t.Has(key)) return fallback;
        const tinygltf::Value& a = t.Get(key);
        if (!a.IsArray() || a.ArrayLen() != 2 || !a.Get(0).IsNumber() || !a.Get(1).IsNumber())
          error(ErrorKind::Parse, where + ": KHR_texture_transform " + key + " is not two numbers");
        return glm::vec2(a.Get(0).GetNumberAsDouble(), a.Get(1).GetNumberAsDouble());
      };
      ref.offset = vec2("offset", ref.offset);
      ref.scale = vec2("scale", ref.scale);
      if (t.Has("rotation") && t.Get("rotation").IsNumber()) ref.rotation = float(t.Get("rotation").GetNumberAsDouble());
      if (t.Has("texCoord") && t.Get("texCoord").IsInt()) ref.texCoord = t.Get("texCoord").GetNumberAsInt();
    }
    if (ref.texCoord < 0) error(ErrorKind::Parse, where + ": texCoord " + std::to_string(ref.texCoord) + " is negative");
    return ref;
  }

  // The texcoord set (n of TEXCOORD_n) the base colour texture of `material` reads, 0 without
  // one; KHR_texture_transform's texCoord overrides the texture info's.
  int baseColorSet(int material) const {
    if (material < 0 || size_t(material) >= model.materials.size()) return 0;
    const tinygltf::TextureInfo& info = model.materials[size_t(material)].pbrMetallicRoughness.baseColorTexture;
    if (info.index < 0) return 0;
    int set = info.texCoord;
    const auto ext = info.extensions.find("KHR_texture_transform");
    if (ext != info.extensions.end() && ext->second.IsObject() && ext->second.Has("texCoord") &&
        ext->second.Get("texCoord").IsInt())
      set = ext->second.Get("texCoord").GetNumberAsInt();
    return set;
  }

  void readMaterials() {
    for (size_t i = 0; i < model.materials.size(); ++i) {
      const tinygltf::Material& m = model.materials[i];
      const std::string where = "material " + std::to_string(i);
      InputMaterial out;
      out.factors.name = m.name;
      const auto& pbr = m.pbrMetallicRoughness;
      if (pbr.baseColorFactor.size() == 4)
        out.factors.baseColorFactor = glm::vec4(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2], pbr.baseColorFactor[3]);
      out.factors.metallicFactor = float(pbr.metallicFactor);
      out.factors.roughnessFactor = float(pbr.roughnessFactor);
      if (m.emissiveFactor.size() == 3)
        out.factors.emissiveFactor = glm::vec3(m.emissiveFactor[0], m.emissiveFactor[1], m.emissiveFactor[2]);
      out.factors.alphaMode = m.alphaMode == "MASK" ? AlphaMode::Mask : m.alphaMode == "BLEND" ? AlphaMode::Blend : AlphaMode::Opaque;
      out.factors.alphaCutoff = float(m.alphaCutoff);
      out.factors.doubleSided = m.doubleSided;
      out.baseColorTexture = textureRef(pbr.baseColorTexture, where);
      scene.materials.push_back(out);
    }
  }

  void decodeTexture(size_t i) {
    const tinygltf::Texture& t = model.textures[i];
    InputTexture out;
    const std::string where = "texture " + std::to_string(i);
    if (t.sampler >= 0) {
      if (size_t(t.sampler) >= model.samplers.size())
        error(ErrorKind::Parse, where + ": sampler " + std::to_string(t.sampler) + " does not exist");
      const tinygltf::Sampler& s = model.samplers[size_t(t.sampler)];
      out.wrapS = s.wrapS;
      out.wrapT = s.wrapT;
      if (s.magFilter == kFilterNearest) out.magFilter = kFilterNearest;
    }
    if (t.source < 0) {
      scene.notes.push_back(where + ": no image source (KHR_texture_basisu / webp are not read): texture ignored");
      scene.textures.push_back(out);
      return;
    }
    if (size_t(t.source) >= model.images.size())
      error(ErrorKind::Parse, where + ": image " + std::to_string(t.source) + " does not exist");
    const tinygltf::Image& img = model.images[size_t(t.source)];
    const std::string imageName = "image " + std::to_string(t.source) +
                                  (img.uri.empty() || img.uri.rfind("data:", 0) == 0 ? std::string() : " '" + img.uri + "'");
    out.name = imageName;
    std::vector<unsigned char> bytes = img.image;
    if (bytes.empty() && img.bufferView >= 0) {
      if (size_t(img.bufferView) >= model.bufferViews.size())
        error(ErrorKind::Parse, imageName + ": buffer view " + std::to_string(img.bufferView) + " does not exist");
      const tinygltf::BufferView& bv = model.bufferViews[size_t(img.bufferView)];
      if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size())
        error(ErrorKind::Parse, imageName + ": buffer " + std::to_string(bv.buffer) + " does not exist");
      const auto& buf = model.buffers[size_t(bv.buffer)].data;
      if (bv.byteOffset > buf.size() || bv.byteLength > buf.size() - bv.byteOffset)
        error(ErrorKind::Parse, imageName + ": buffer view runs past the end of its buffer");
      bytes.assign(buf.begin() + long(bv.byteOffset), buf.begin() + long(bv.byteOffset + bv.byteLength));
    }
    if (bytes.empty()) {
      if (!img.uri.empty() && img.uri.rfind("data:", 0) != 0) error(ErrorKind::Io, imageName + ": file not found or unreadable");
      error(ErrorKind::Parse, imageName + ": no image data");
    }
    tinygltf::Image decoded;
    std::string err, warn;
    if (!tinygltf::LoadImageData(&decoded, t.source, &err, &warn, 0, 0, bytes.data(), int(bytes.size()), nullptr) ||
        decoded.width <= 0 || decoded.height <= 0)
      error(ErrorKind::Parse, imageName + ": not a decodable image (PNG, JPEG, BMP, GIF)");
    if (decoded.bits != 8 || decoded.component != 4) {
      // 16-bit images come back as 16-bit RGBA: keep the high bytes.
      if (decoded.bits != 16 || decoded.component != 4) error(ErrorKind::Parse, imageName + ": unsupported pixel layout");
      std::vector<unsigned char> eight(decoded.image.size() / 2);
      for (size_t k = 0; k < eight.size(); ++k) eight[k] = decoded.image[2 * k + 1];
      decoded.image = std::move(eight);
    }
    out.image.width = decoded.width;
    out.image.height = decoded.height;
    out.image.rgba = std::move(decoded.image);
    scene.textures.push_back(std::move(out));
  }

  void run(int sceneChoice) {
    for (const std::string& ext : model.extensionsRequired)
      if (!kSupportedRequired.count(ext))
        error(ErrorKind::Parse, "requires the unsupported extension " + ext +
                                    (ext == "KHR_draco_mesh_compression" ? " (decompress it first, e.g. gltfpack or gltf-transform)" : ""));
    scene.source = source;
    scene.upAxis = 1;
    for (size_t m = 0; m < model.meshes.size(); ++m) {
      InputMesh mesh;
      mesh.name = model.meshes[m].name;
      for (size_t p = 0; p < model.meshes[m].primitives.size(); ++p)
        namingOutOfMemory(source + ": mesh " + std::to_string(m) + " primitive " + std::to_string(p) + ": ",
                          "reading its accessors", [&] { readPrimitive(int(m), int(p), mesh); });
      scene.meshes.push_back(std::move(mesh));
    }
    readMaterials();
    if (decodeImages)
      for (size_t t = 0; t < model.textures.size(); ++t)
        namingOutOfMemory(source + ": texture " + std::to_string(t) + ": ", "decoding its image", [&] { decodeTexture(t); });

    // The scene's roots; only nodes reachable from them are kept (renumbered in depth-first order).
    std::vector<int> roots;
    const int sceneIndex = sceneChoice >= 0 ? sceneChoice : model.defaultScene >= 0 ? model.defaultScene : model.scenes.empty() ? -1 : 0;
    if (sceneIndex >= 0) {
      if (size_t(sceneIndex) >= model.scenes.size())
        error(ErrorKind::Parse, "scene " + std::to_string(sceneIndex) + " does not exist (the file has " +
                                    std::to_string(model.scenes.size()) + ")");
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
    std::vector<std::pair<int, int>> stack;  // file node, parent (our numbering)
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, -1);
    while (!stack.empty()) {
      const auto [index, parent] = stack.back();
      stack.pop_back();
      if (index < 0 || size_t(index) >= model.nodes.size())
        error(ErrorKind::Parse, "node " + std::to_string(index) + " does not exist");
      if (visited[size_t(index)]) error(ErrorKind::Parse, "node " + std::to_string(index) + " is reached twice (cycle or shared child)");
      visited[size_t(index)] = 1;
      const tinygltf::Node& node = model.nodes[size_t(index)];
      Node out;
      out.name = node.name.empty() ? "node " + std::to_string(index) : node.name;
      out.parent = parent;
      readNodeTransform(node, out);
      if (node.mesh >= 0) {
        if (size_t(node.mesh) >= model.meshes.size())
          error(ErrorKind::Parse, "node " + std::to_string(index) + ": mesh " + std::to_string(node.mesh) + " does not exist");
        out.mesh = node.mesh;
      }
      const uint32_t self = uint32_t(scene.nodes.size());
      if (parent < 0) scene.roots.push_back(self);
      else scene.nodes[size_t(parent)].children.push_back(self);
      scene.nodes.push_back(std::move(out));
      for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.emplace_back(*it, int(self));
    }
  }
};

void loadModel(const std::string& source, const std::string& bytes, bool binary, const std::string& baseDir,
               tinygltf::Model& model) {
  if (binary) {
    if (bytes.size() < 12 || bytes.compare(0, 4, "glTF") != 0) fail(ErrorKind::Parse, source, "not a binary glTF file (bad magic)");
    if (glbWord(bytes, 4) != 2) fail(ErrorKind::Parse, source, "unsupported GLB version " + std::to_string(glbWord(bytes, 4)));
    if (glbWord(bytes, 8) > bytes.size())
      fail(ErrorKind::Io, source, "truncated GLB: header says " + std::to_string(glbWord(bytes, 8)) + " bytes, file has " +
                                      std::to_string(bytes.size()));
  }
  if (bytes.size() > 0xffffffffull) fail(ErrorKind::Resource, source, "glTF files of 4 GiB or more are not supported");
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keepImageBytes, nullptr);
  std::error_code ec;
  Confinement confinement;
  confinement.root = std::filesystem::weakly_canonical(baseDir.empty() ? std::filesystem::path(".") : std::filesystem::path(baseDir), ec);
  loader.SetFsCallbacks({fsFileExists, fsExpand, fsRead, fsWrite, &confinement});
  // EXT_meshopt_compression: decoded first, into a plain GLB (external buffers read confined).
  const std::optional<std::string> decoded = decodeMeshopt(source, bytes, binary, [&](const std::string& uri) {
    std::vector<unsigned char> out;
    std::string ignored;
    if (!fsRead(&out, &ignored, baseDir.empty() ? uri : baseDir + "/" + uri, &confinement))
      fail(ErrorKind::Io, source, confinement.problem);
    return out;
  });
  const std::string& input = decoded ? *decoded : bytes;
  if (input.size() > 0xffffffffull) fail(ErrorKind::Resource, source, "glTF files of 4 GiB or more are not supported");
  std::string err, warn;
  const bool ok = binary || decoded
                      ? loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(input.data()),
                                                    unsigned(input.size()), baseDir)
                      : loader.LoadASCIIFromString(&model, &err, &warn, input.data(), unsigned(input.size()), baseDir);
  if (!ok) {
    if (!confinement.problem.empty()) fail(ErrorKind::Io, source, confinement.problem);
    fail(ErrorKind::Parse, source, firstLine(err));
  }
}

}  // namespace

InputScene parseGltfScene(const std::string& source, const std::string& bytes, bool binary, const std::string& baseDir,
                          int sceneIndex, bool decodeImages) {
  tinygltf::Model model;
  namingOutOfMemory(source + ": ", "parsing the glTF (JSON, buffers, images)",
                    [&] { loadModel(source, bytes, binary, baseDir, model); });
  GltfReader reader{source, model, decodeImages, {}};
  reader.run(sceneIndex);
  return std::move(reader.scene);
}

// readMesh's view: every primitive of every instance in world space, one soup.
Soup parseGltf(const std::string& source, const std::string& bytes, bool binary, const std::string& baseDir) {
  const InputScene scene = parseGltfScene(source, bytes, binary, baseDir, -1, false);
  Soup soup;
  soup.source = source;
  const std::vector<glm::dmat4> world = scene.worldTransforms();
  for (size_t n = 0; n < scene.nodes.size(); ++n) {
    const Node& node = scene.nodes[n];
    if (node.mesh < 0) continue;
    const glm::dmat4& m = world[n];
    const bool identity = m == glm::dmat4(1.0);
    const glm::dmat3 nm = glm::inverseTranspose(glm::dmat3(m));
    const bool flip = glm::determinant(glm::dmat3(m)) < 0;
    const InputMesh& mesh = scene.meshes[size_t(node.mesh)];
    for (const InputPrimitive& p : mesh.primitives) {
      const uint32_t base = uint32_t(soup.points.size());
      if (p.points.size() > 0xffffffffull - base) fail(ErrorKind::Resource, source, p.label + ": too many vertices");
      for (const Vec3& q : p.points) soup.points.push_back(identity ? q : Vec3(m * glm::dvec4(q, 1.0)));
      uint32_t normalBase = kInvalid;
      if (!p.normals.empty()) {
        // Padding keeps normal k of the whole soup at the same index as vertex k.
        if (soup.normals.size() < base) soup.normals.resize(base, glm::vec3(0));
        normalBase = uint32_t(soup.normals.size());
        for (const glm::vec3& q : p.normals) {
          glm::dvec3 d(q);
          if (!identity) {
            d = nm * d;
            const double len = glm::length(d);
            if (len > 0) d /= len;
          }
          soup.normals.emplace_back(d);
        }
      }
      const std::string label = p.label.substr(0, p.label.find(" '")) + " (node " + std::to_string(n) + ")";
      soup.groups.push_back({uint32_t(soup.triangles.size()), label});
      soup.rawFaces += p.triangles.size();
      for (Triangle t : p.triangles) {
        if (flip) std::swap(t[1], t[2]);
        for (uint32_t& i : t) i += base;
        soup.triangles.push_back(t);
        for (uint32_t i : t) soup.cornerNormals.push_back(normalBase == kInvalid ? kInvalid : normalBase + (i - base));
      }
    }
  }
  if (soup.normals.empty()) soup.cornerNormals.clear();
  return soup;
}

}  // namespace gim::io
