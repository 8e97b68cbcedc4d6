// OBJ writer: shortest round-trip float formatting, so reading the file back gives the same
// floats; faces as "f v//vn" with one normal per vertex.
#include <charconv>
#include <string>

#include "io/soup.h"

namespace gim::io {

std::string encodeObj(const RenderMesh& mesh) {
  std::string out;
  out.reserve(mesh.positions.size() * 2 * 40 + mesh.indices.size() * 12 + 64);
  out += "# written by gim\n";
  char buf[32];
  auto number = [&](uint64_t x) {
    const auto r = std::to_chars(buf, buf + sizeof buf, x);
    out.append(buf, r.ptr);
  };
  auto vector = [&](const char* key, const glm::vec3& v) {
    out += key;
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      const auto r = std::to_chars(buf, buf + sizeof buf, v[k]);
      out.append(buf, r.ptr);
    }
    out += '\n';
  };
  for (const glm::vec3& p : mesh.positions) vector("v", p);
  for (const glm::vec3& n : mesh.normals) vector("vn", n);
  const bool normals = !mesh.normals.empty();
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    out += 'f';
    for (int k = 0; k < 3; ++k) {
      const uint64_t i = uint64_t(mesh.indices[t + size_t(k)]) + 1;
      out += ' ';
      number(i);
      if (normals) {
        out += "//";
        number(i);
      }
    }
    out += '\n';
  }
  return out;
}

}  // namespace gim::io
