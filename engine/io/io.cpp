// Dispatch by extension, welding, validation with messages in the file's own numbering, normal
// seams, the triangle-soup reader and atomic writes.
#include "io/io.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <unordered_map>

#include "io/soup.h"

namespace gim {

namespace io {

std::string Soup::triangleLabel(uint32_t t) const {
  if (t < triangleLine.size()) return "line " + std::to_string(triangleLine[t]);
  if (!groups.empty()) {
    auto it = std::upper_bound(groups.begin(), groups.end(), t,
                               [](uint32_t x, const TriangleGroup& g) { return x < g.firstTriangle; });
    if (it != groups.begin()) {
      --it;
      return it->label + " triangle " + std::to_string(t - it->firstTriangle);
    }
  }
  if (t < trianglePolygon.size()) return "face " + std::to_string(trianglePolygon[t]);
  return "face " + std::to_string(t);
}

std::string Soup::vertexLabel(uint32_t v) const { return "vertex " + std::to_string(uint64_t(v) + (oneBasedVertices ? 1 : 0)); }

std::string readFileBytes(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail(ErrorKind::Io, path, "is a directory, not a file");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) fail(ErrorKind::Io, path, std::string("cannot open file (") + std::strerror(errno) + ")");
  std::string bytes;
  char buf[1 << 16];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) bytes.append(buf, n);
  const bool bad = std::ferror(f);
  std::fclose(f);
  if (bad) fail(ErrorKind::Io, path, "read error");
  return bytes;
}

}  // namespace io

namespace {

using io::Soup;

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  return ext;
}

Soup parseFile(const std::string& path) {
  const std::string ext = lowerExtension(path);
  if (ext != ".obj" && ext != ".off" && ext != ".ply" && ext != ".gltf" && ext != ".glb")
    io::fail(ErrorKind::InvalidArgument, path,
             (ext.empty() ? std::string("no file extension") : "unknown mesh file extension '" + ext + "'") +
                 " (expected .obj, .off, .ply, .gltf or .glb)");
  const std::string bytes = io::readFileBytes(path);
  if (ext == ".obj") return io::parseObj(path, bytes);
  if (ext == ".off") return io::parseOff(path, bytes);
  if (ext == ".ply") return io::parsePly(path, bytes);
  return io::parseGltf(path, bytes, ext == ".glb", std::filesystem::path(path).parent_path().string());
}

struct Welded {
  std::vector<Vec3> points;
  std::vector<uint32_t> remap;     // file vertex -> welded vertex
  std::vector<uint32_t> firstRaw;  // welded vertex -> first file vertex
};

uint64_t canonicalBits(double x) { return std::bit_cast<uint64_t>(x == 0.0 ? 0.0 : x); }  // -0 == +0

// Open addressing on the bit patterns; welded vertices keep the order of first occurrence.
Welded weld(const std::vector<Vec3>& points) {
  Welded w;
  w.remap.resize(points.size());
  const size_t cap = std::bit_ceil(std::max<size_t>(16, points.size() * 2));
  std::vector<uint32_t> table(cap, kInvalid);
  for (size_t i = 0; i < points.size(); ++i) {
    const uint64_t x = canonicalBits(points[i].x), y = canonicalBits(points[i].y), z = canonicalBits(points[i].z);
    uint64_t h = x * 0x9E3779B97F4A7C15ull ^ (y + 0x632BE59BD9B4E019ull) * 0xC2B2AE3D27D4EB4Full ^ z * 0x165667B19E3779F9ull;
    h ^= h >> 29;
    size_t slot = size_t(h) & (cap - 1);
    for (;;) {
      const uint32_t id = table[slot];
      if (id == kInvalid) {
        table[slot] = uint32_t(w.points.size());
        w.remap[i] = uint32_t(w.points.size());
        w.firstRaw.push_back(uint32_t(i));
        w.points.push_back(points[i]);
        break;
      }
      const Vec3& q = w.points[id];
      if (canonicalBits(q.x) == x && canonicalBits(q.y) == y && canonicalBits(q.z) == z) {
        w.remap[i] = id;
        break;
      }
      slot = (slot + 1) & (cap - 1);
    }
  }
  return w;
}

bool isDigit(char c) { return c >= '0' && c <= '9'; }

// Rewrites SurfaceMesh::build's numbering (triangle and welded vertex indices) into the file's:
// "face N" becomes the triangle's label, numbers after "vertex", "vertices" and "edge (" are
// mapped to file vertex numbers.
std::string relabel(const std::string& message, const Soup& soup, const std::vector<uint32_t>& firstRaw) {
  const std::string prefix = soup.source + ": ";
  if (message.compare(0, prefix.size(), prefix) != 0) return message;
  auto vertexNumber = [&](uint64_t w) {
    const uint64_t raw = w < firstRaw.size() ? firstRaw[size_t(w)] : w;
    return std::to_string(raw + (soup.oneBasedVertices ? 1 : 0));
  };
  std::string out = prefix;
  size_t i = prefix.size();
  auto readNumber = [&](uint64_t& value) {
    const auto [q, ec] = std::from_chars(message.data() + i, message.data() + message.size(), value);
    if (ec != std::errc()) return false;
    i = size_t(q - message.data());
    return true;
  };
  auto keyword = [&](const char* word) {
    const size_t len = std::strlen(word);
    return message.compare(i, len, word) == 0 && i + len < message.size() && isDigit(message[i + len]) &&
           (i == 0 || !std::isalnum(static_cast<unsigned char>(message[i - 1])));
  };
  while (i < message.size()) {
    uint64_t value;
    if (keyword("face ")) {
      i += 5;
      readNumber(value);
      out += value < soup.triangles.size() ? soup.triangleLabel(uint32_t(value)) : "face " + std::to_string(value);
    } else if (keyword("vertex ") || keyword("vertices ") || keyword("edge (")) {
      const size_t len = message[i] == 'e' ? 6 : message[i + 6] == ' ' ? 7 : 9;
      out.append(message, i, len);
      i += len;
      // A list "a, b, c": every number is a vertex.
      while (readNumber(value)) {
        out += vertexNumber(value);
        if (message.compare(i, 2, ", ") == 0 && i + 2 < message.size() && isDigit(message[i + 2])) {
          out += ", ";
          i += 2;
        }
      }
    } else {
      out += message[i++];
    }
  }
  return out;
}

// The file's normal index at the corner of face f that is vertex v, or kInvalid.
uint32_t cornerNormal(const Soup& soup, const std::vector<Triangle>& triangles, const SurfaceMesh& mesh, Face f, Vertex v) {
  const uint32_t w = mesh.sourceIndex(v);
  for (int k = 0; k < 3; ++k)
    if (triangles[f.idx][k] == w) return soup.cornerNormals[3 * size_t(f.idx) + size_t(k)];
  return kInvalid;
}

std::vector<std::pair<uint32_t, uint32_t>> normalSeams(const Soup& soup, const std::vector<Triangle>& triangles,
                                                       const SurfaceMesh& mesh) {
  std::vector<std::pair<uint32_t, uint32_t>> seams;
  if (soup.cornerNormals.empty()) return seams;
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    const Halfedge h0 = mesh.halfedge(Edge(e), 0), h1 = mesh.halfedge(Edge(e), 1);
    if (mesh.isBoundary(h0) || mesh.isBoundary(h1)) continue;
    const Face f0 = mesh.face(h0), f1 = mesh.face(h1);
    bool seam = false;
    for (Vertex v : {mesh.fromVertex(h0), mesh.toVertex(h0)}) {
      const uint32_t n0 = cornerNormal(soup, triangles, mesh, f0, v), n1 = cornerNormal(soup, triangles, mesh, f1, v);
      if (n0 != kInvalid && n1 != kInvalid && n0 != n1 && soup.normals[n0] != soup.normals[n1]) seam = true;
    }
    if (seam) {
      const uint32_t a = mesh.fromVertex(h0).idx, b = mesh.toVertex(h0).idx;
      seams.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(seams.begin(), seams.end());
  seams.erase(std::unique(seams.begin(), seams.end()), seams.end());
  return seams;
}

glm::vec3 faceNormal(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = glm::cross(b - a, c - a);
  const double len = glm::length(n);
  return len > 0 ? glm::vec3(n / len) : glm::vec3(0);
}

void checkRenderMesh(const std::string& path, const RenderMesh& mesh) {
  auto bad = [&](const std::string& what) { io::fail(ErrorKind::InvalidArgument, path, "cannot write mesh: " + what); };
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size())
    bad(std::to_string(mesh.normals.size()) + " normals for " + std::to_string(mesh.positions.size()) + " positions");
  if (mesh.indices.size() % 3 != 0) bad(std::to_string(mesh.indices.size()) + " indices is not a multiple of 3");
  for (size_t i = 0; i < mesh.indices.size(); ++i)
    if (mesh.indices[i] >= mesh.positions.size())
      bad("index " + std::to_string(mesh.indices[i]) + " out of range (" + std::to_string(mesh.positions.size()) + " vertices)");
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    if (!io::isFinite(Vec3(mesh.positions[i])) || (!mesh.normals.empty() && !io::isFinite(Vec3(mesh.normals[i]))))
      bad("vertex " + std::to_string(i) + " is not finite");
}

}  // namespace

SurfaceMesh readMesh(const std::string& path, const ReadOptions& options, ReadInfo* info) {
  const Soup soup = parseFile(path);
  Welded w;
  if (options.weld) {
    w = weld(soup.points);
  } else {
    w.points = soup.points;
    w.remap.resize(soup.points.size());
    for (uint32_t i = 0; i < w.remap.size(); ++i) w.remap[i] = i;
    w.firstRaw = w.remap;
  }
  std::vector<Triangle> triangles(soup.triangles.size());
  for (size_t t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) triangles[t][k] = w.remap[soup.triangles[t][k]];

  SurfaceMesh mesh;
  try {
    mesh = SurfaceMesh::build(std::move(w.points), triangles, soup.source);
  } catch (const Error& e) {
    throw Error(e.kind(), relabel(e.what(), soup, w.firstRaw));
  }
  if (info) {
    info->rawVertices = soup.points.size();
    info->rawFaces = soup.rawFaces;
    info->normalSeamEdges = normalSeams(soup, triangles, mesh);
  }
  return mesh;
}

RenderMesh readTriangleSoup(const std::string& path) {
  const Soup soup = parseFile(path);
  RenderMesh out;
  const size_t nt = soup.triangles.size();
  out.indices.reserve(3 * nt);

  // Normals given per file vertex (glTF, or an OBJ whose vn match its v one to one): keep the
  // file's vertex arrays as they are.
  bool perVertex = !soup.cornerNormals.empty() && soup.normals.size() == soup.points.size();
  for (size_t c = 0; perVertex && c < soup.cornerNormals.size(); ++c)
    perVertex = soup.cornerNormals[c] == soup.triangles[c / 3][c % 3];
  if (perVertex) {
    out.positions.reserve(soup.points.size());
    for (const Vec3& p : soup.points) out.positions.emplace_back(p);
    out.normals = soup.normals;
    for (const Triangle& t : soup.triangles) out.indices.insert(out.indices.end(), t.begin(), t.end());
    return out;
  }
  // Otherwise one vertex per distinct (position, file normal) pair in order of first use, and one
  // per corner where the file has no normal (it gets its triangle's normal).
  std::unordered_map<uint64_t, uint32_t> vertexOf;
  for (size_t t = 0; t < nt; ++t) {
    const Triangle& tri = soup.triangles[t];
    const glm::vec3 fn = faceNormal(soup.points[tri[0]], soup.points[tri[1]], soup.points[tri[2]]);
    for (int k = 0; k < 3; ++k) {
      const uint32_t n = soup.cornerNormals.empty() ? kInvalid : soup.cornerNormals[3 * t + size_t(k)];
      if (n != kInvalid) {
        const auto [it, inserted] = vertexOf.try_emplace(uint64_t(tri[k]) << 32 | n, uint32_t(out.positions.size()));
        if (!inserted) {
          out.indices.push_back(it->second);
          continue;
        }
      }
      out.indices.push_back(uint32_t(out.positions.size()));
      out.positions.emplace_back(soup.points[tri[k]]);
      out.normals.push_back(n != kInvalid ? soup.normals[n] : fn);
    }
  }
  return out;
}

RenderMesh toRenderMesh(const SurfaceMesh& mesh) {
  RenderMesh out;
  out.positions.reserve(mesh.numVertices());
  out.normals.reserve(mesh.numVertices());
  for (uint32_t v = 0; v < mesh.numVertices(); ++v) {
    out.positions.emplace_back(mesh.position(Vertex(v)));
    out.normals.emplace_back(mesh.vertexNormal(Vertex(v)));
  }
  for (const Triangle& t : mesh.triangles()) out.indices.insert(out.indices.end(), t.begin(), t.end());
  return out;
}

void writeMesh(const std::string& path, const RenderMesh& mesh) {
  const std::string ext = lowerExtension(path);
  if (ext != ".obj" && ext != ".glb")
    io::fail(ErrorKind::InvalidArgument, path, "cannot write '" + ext + "' files (expected .obj or .glb)");
  checkRenderMesh(path, mesh);
  if (ext == ".obj") {
    writeFileAtomic(path, io::encodeObj(mesh));
  } else {
    if (mesh.positions.empty() || mesh.indices.empty())
      io::fail(ErrorKind::InvalidArgument, path, "cannot write an empty mesh as glTF");
    writeFileAtomic(path, io::encodeGlb(mesh));
  }
}

void writeFileAtomic(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  auto failWith = [&](const char* what, int err) {
    ::unlink(tmp.c_str());
    io::fail(ErrorKind::Io, path, std::string(what) + " (" + std::strerror(err) + ")");
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) io::fail(ErrorKind::Io, path, std::string("cannot create file (") + std::strerror(errno) + ")");
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : EIO;
      ::close(fd);
      failWith("write failed", err);
    }
    done += size_t(n);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    failWith("write failed", err);
  }
  if (::close(fd) != 0) failWith("write failed", errno);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) failWith("cannot replace file", errno);
}

}  // namespace gim
