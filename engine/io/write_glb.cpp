// Binary glTF 2.0 writer: one buffer (positions, normals, uint32 indices), one mesh, node and
// scene. The bytes depend only on the input (no time stamps, fixed key order).
#include <bit>
#include <charconv>
#include <cstring>
#include <string>

#include "io/glb.h"
#include "io/soup.h"

namespace gim::io {

namespace {

void appendU32(std::string& out, uint32_t v) {
  for (int k = 0; k < 4; ++k) out += char((v >> (8 * k)) & 0xff);
}

void appendFloats(std::string& out, const std::vector<glm::vec3>& values) {
  for (const glm::vec3& v : values)
    for (int k = 0; k < 3; ++k) appendU32(out, std::bit_cast<uint32_t>(v[k]));
}

std::string jsonFloat(float x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string jsonVec(const glm::vec3& v) {
  std::string out(1, '[');
  for (int k = 0; k < 3; ++k) {
    if (k) out += ',';
    out += jsonFloat(v[k]);
  }
  out += ']';
  return out;
}

}  // namespace

std::string encodeGlb(const RenderMesh& mesh) {
  const size_t n = mesh.positions.size(), m = mesh.indices.size();
  const bool normals = !mesh.normals.empty();
  std::string bin;
  bin.reserve(n * 24 + m * 4);
  appendFloats(bin, mesh.positions);
  if (normals) appendFloats(bin, mesh.normals);
  for (uint32_t i : mesh.indices) appendU32(bin, i);

  glm::vec3 lo = mesh.positions[0], hi = mesh.positions[0];
  for (const glm::vec3& p : mesh.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const std::string N = std::to_string(n), M = std::to_string(m);
  const size_t normalOffset = 12 * n, indexOffset = normals ? 24 * n : 12 * n;
  std::string json = "{\"asset\":{\"generator\":\"gim\",\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
                     "\"nodes\":[{\"mesh\":0}],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0";
  if (normals) json += ",\"NORMAL\":1";
  const std::string indexAccessor = normals ? "2" : "1";
  json += "},\"indices\":" + indexAccessor + ",\"mode\":4}]}],\"accessors\":[";
  json += "{\"bufferView\":0,\"componentType\":5126,\"count\":" + N + ",\"type\":\"VEC3\",\"min\":" + jsonVec(lo) +
          ",\"max\":" + jsonVec(hi) + "},";
  if (normals) json += "{\"bufferView\":1,\"componentType\":5126,\"count\":" + N + ",\"type\":\"VEC3\"},";
  json += "{\"bufferView\":" + indexAccessor + ",\"componentType\":5125,\"count\":" + M + ",\"type\":\"SCALAR\"}],";
  json += "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":" + std::to_string(12 * n) + ",\"target\":34962},";
  if (normals)
    json += "{\"buffer\":0,\"byteOffset\":" + std::to_string(normalOffset) + ",\"byteLength\":" + std::to_string(12 * n) +
            ",\"target\":34962},";
  json += "{\"buffer\":0,\"byteOffset\":" + std::to_string(indexOffset) + ",\"byteLength\":" + std::to_string(4 * m) +
          ",\"target\":34963}],\"buffers\":[{\"byteLength\":" + std::to_string(bin.size()) + "}]}";
  return glbContainer(std::move(json), std::move(bin));
}

}  // namespace gim::io

namespace gim {

std::string glbContainer(std::string json, std::string bin) {
  while (json.size() % 4) json += ' ';
  while (bin.size() % 4) bin += '\0';
  std::string out;
  out.reserve(28 + json.size() + bin.size());
  out += "glTF";
  io::appendU32(out, 2);
  io::appendU32(out, uint32_t(12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size())));
  io::appendU32(out, uint32_t(json.size()));
  io::appendU32(out, 0x4E4F534Au);  // "JSON"
  out += json;
  if (!bin.empty()) {
    io::appendU32(out, uint32_t(bin.size()));
    io::appendU32(out, 0x004E4942u);  // "BIN\0"
    out += bin;
  }
  return out;
}

}  // namespace gim
