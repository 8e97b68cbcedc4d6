// Dispatch by extension, welding, validation with messages in the file's own numbering, normal
// seams, the triangle-soup reader and atomic writes.
#include "io/io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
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
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) fail(ErrorKind::Io, path, std::string("cannot open file (") + std::strerror(errno) + ")");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) fail(ErrorKind::Io, path, std::string("read error (") + std::strerror(errno) + ")");
  if (S_ISDIR(st.st_mode)) fail(ErrorKind::Io, path, "is a directory, not a file");
  if (!S_ISREG(st.st_mode)) fail(ErrorKind::Io, path, "is not a regular file (a FIFO, device or socket)");
  auto tooLarge = [&] { fail(ErrorKind::Io, path, "is larger than the 4 GiB limit of the mesh readers"); };
  if (uint64_t(st.st_size) > kMaxFileBytes) tooLarge();
  // The size is a hint: a file that grows while it is read is read up to the limit.
  std::string bytes = namingOutOfMemory(path + ": ", "holding the file's " + std::to_string(st.st_size) + " bytes",
                                       [&] { return std::string(size_t(st.st_size), '\0'); });
  size_t done = 0;
  for (;;) {
    if (done == bytes.size()) {
      if (bytes.size() > kMaxFileBytes) tooLarge();
      bytes.resize(std::min<size_t>(size_t(kMaxFileBytes) + 1, std::max<size_t>(bytes.size() * 2, 1 << 16)));
    }
    const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail(ErrorKind::Io, path, std::string("read error (") + std::strerror(errno) + ")");
    if (n == 0) break;
    done += size_t(n);
  }
  bytes.resize(done);
  if (bytes.size() > kMaxFileBytes) tooLarge();
  return bytes;
}

namespace {

// Ear clipping of one polygon (corner positions `p`) in its best-fit plane; false when the
// polygon has no area or no ear is left before the end (not simple in that plane).
bool earClip(const std::vector<Vec3>& p, std::vector<std::array<uint32_t, 3>>& out) {
  const uint32_t n = uint32_t(p.size());
  out.clear();
  Vec3 centre(0.0);
  for (const Vec3& q : p) centre += q;
  centre /= double(n);
  Vec3 normal(0.0);  // Newell: sum of (p_i - c) x (p_i+1 - c), twice the area vector
  for (uint32_t i = 0; i < n; ++i) normal += glm::cross(p[i] - centre, p[(i + 1) % n] - centre);
  const double length = glm::length(normal);
  if (!(length > 0) || !std::isfinite(length)) return false;
  normal /= length;
  const Vec3 axis = std::abs(normal.x) < 0.6 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  const Vec3 u = glm::normalize(glm::cross(normal, axis)), v = glm::cross(normal, u);
  // Counter-clockwise in (u, v), since the Newell normal is the polygon's own orientation.
  std::vector<glm::dvec2> q(n);
  for (uint32_t i = 0; i < n; ++i) q[i] = {glm::dot(p[i] - centre, u), glm::dot(p[i] - centre, v)};

  std::vector<uint32_t> prev(n), next(n), version(n, 0);
  std::vector<uint8_t> reflex(n), alive(n, 1);
  for (uint32_t i = 0; i < n; ++i) {
    prev[i] = (i + n - 1) % n;
    next[i] = (i + 1) % n;
  }
  auto orient = [&](uint32_t a, uint32_t b, uint32_t c) {
    const glm::dvec2 e = q[b] - q[a], f = q[c] - q[a];
    return e.x * f.y - e.y * f.x;
  };
  // Collinear corners count as reflex: they are never ears, and they block an ear whose
  // triangle they touch. Reflex corners are kept in a uniform grid over the polygon's box
  // (about one per cell), so an ear test looks at the corners near the ear only.
  uint32_t reflexCount = 0;
  for (uint32_t i = 0; i < n; ++i) {
    reflex[i] = orient(prev[i], i, next[i]) <= 0;
    reflexCount += reflex[i];
  }
  glm::dvec2 lo = q[0], hi = q[0];
  for (const glm::dvec2& x : q) {
    lo = glm::min(lo, x);
    hi = glm::max(hi, x);
  }
  const int side = std::clamp(int(std::sqrt(double(reflexCount))), 1, 1024);
  const glm::dvec2 cellScale = double(side) / glm::max(hi - lo, glm::dvec2(1e-300));
  auto cellOf = [&](glm::dvec2 x) {
    const glm::dvec2 c = glm::clamp((x - lo) * cellScale, glm::dvec2(0), glm::dvec2(side - 1));
    return glm::ivec2(c);
  };
  std::vector<std::vector<uint32_t>> grid(size_t(side) * size_t(side));
  auto addReflex = [&](uint32_t i) {
    const glm::ivec2 c = cellOf(q[i]);
    grid[size_t(c.y) * size_t(side) + size_t(c.x)].push_back(i);
  };
  for (uint32_t i = 0; i < n; ++i)
    if (reflex[i]) addReflex(i);
  // Only a reflex corner can lie inside an ear of a simple polygon. A corner at the same place
  // as one of the ear's (a polygon that touches itself) does not block it.
  auto isEar = [&](uint32_t i) {
    if (reflex[i]) return false;
    const uint32_t a = prev[i], c = next[i];
    const glm::ivec2 c0 = cellOf(glm::min(q[a], glm::min(q[i], q[c]))), c1 = cellOf(glm::max(q[a], glm::max(q[i], q[c])));
    for (int y = c0.y; y <= c1.y; ++y)
      for (int x = c0.x; x <= c1.x; ++x)
        for (uint32_t r : grid[size_t(y) * size_t(side) + size_t(x)]) {
          if (!alive[r] || !reflex[r] || r == a || r == i || r == c) continue;
          if (q[r] == q[a] || q[r] == q[i] || q[r] == q[c]) continue;
          if (orient(a, i, r) >= 0 && orient(i, c, r) >= 0 && orient(c, a, r) >= 0) return false;
        }
    return true;
  };
  // cos of the ear's largest angle (in 3D), which is opposite its longest side: larger is better.
  auto quality = [&](uint32_t i) {
    const Vec3 a = p[prev[i]], b = p[i], c = p[next[i]];
    double s[3] = {glm::dot(c - b, c - b), glm::dot(a - c, a - c), glm::dot(b - a, b - a)};
    std::sort(s, s + 3);
    const double d = std::sqrt(s[0] * s[1]);
    return d > 0 ? (s[0] + s[1] - s[2]) / (2 * d) : -1.0;
  };
  struct Candidate {
    double quality;
    uint32_t corner, version;
    bool operator<(const Candidate& o) const { return quality != o.quality ? quality < o.quality : corner > o.corner; }
  };
  std::vector<Candidate> heap;
  for (uint32_t i = 0; i < n; ++i)
    if (isEar(i)) heap.push_back({quality(i), i, 0});
  std::make_heap(heap.begin(), heap.end());
  for (uint32_t left = n; left > 3;) {
    if (heap.empty()) return false;
    std::pop_heap(heap.begin(), heap.end());
    const Candidate best = heap.back();
    heap.pop_back();
    if (!alive[best.corner] || best.version != version[best.corner]) continue;  // stale
    const uint32_t i = best.corner, a = prev[i], c = next[i];
    out.push_back({a, i, c});
    alive[i] = 0;
    --left;
    next[a] = c;
    prev[c] = a;
    for (const uint32_t j : {a, c}) {
      ++version[j];
      // Interior angles only shrink as ears go, so a convex corner turns reflex only where the
      // polygon is not simple; it must then block ears again.
      const bool wasReflex = reflex[j];
      reflex[j] = orient(prev[j], j, next[j]) <= 0;
      if (reflex[j] && !wasReflex) addReflex(j);
      if (isEar(j)) {
        heap.push_back({quality(j), j, version[j]});
        std::push_heap(heap.begin(), heap.end());
      }
    }
  }
  for (uint32_t i = 0; i < n; ++i)
    if (alive[i]) {
      // The last triangle must not be flat or inverted either.
      if (orient(prev[i], i, next[i]) <= 0) return false;
      out.push_back({prev[i], i, next[i]});
      break;
    }
  return true;
}

}  // namespace

void triangulatePolygons(Soup& soup, const std::vector<FanPolygon>& polygons) {
  const bool normals = soup.cornerNormals.size() == 3 * soup.triangles.size();
  std::vector<uint32_t> corner, cornerNormal;
  std::vector<Vec3> position;
  std::vector<std::array<uint32_t, 3>> ears;
  for (const FanPolygon& poly : polygons) {
    if (poly.corners > kMaxEarClipCorners || poly.corners < 4) continue;
    // The fan (c0, c_k, c_k+1) lists every corner: c0 and c1 in its first triangle, then c_k+1.
    const size_t first = poly.firstTriangle, count = poly.corners - 2;
    corner.clear();
    cornerNormal.clear();
    position.clear();
    for (size_t t = 0; t < count; ++t) {
      if (t == 0)
        for (int k = 0; k < 2; ++k) {
          corner.push_back(soup.triangles[first][k]);
          if (normals) cornerNormal.push_back(soup.cornerNormals[3 * first + size_t(k)]);
        }
      corner.push_back(soup.triangles[first + t][2]);
      if (normals) cornerNormal.push_back(soup.cornerNormals[3 * (first + t) + 2]);
    }
    for (uint32_t c : corner) position.push_back(soup.points[c]);
    if (!earClip(position, ears)) continue;
    for (size_t t = 0; t < count; ++t)
      for (int k = 0; k < 3; ++k) {
        soup.triangles[first + t][k] = corner[ears[t][k]];
        if (normals) soup.cornerNormals[3 * (first + t) + size_t(k)] = cornerNormal[ears[t][k]];
      }
  }
}

}  // namespace io

namespace {

using io::Soup;

}  // namespace

namespace io {

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  return ext;
}

std::string meshExtension(const std::string& path) {
  const std::string ext = lowerExtension(path);
  if (ext != ".obj" && ext != ".off" && ext != ".ply" && ext != ".gltf" && ext != ".glb")
    io::fail(ErrorKind::InvalidArgument, path,
             (ext.empty() ? std::string("no file extension") : "unknown mesh file extension '" + ext + "'") +
                 " (expected .obj, .off, .ply, .gltf or .glb)");
  return ext;
}

}  // namespace io

namespace {

using io::lowerExtension;

Soup parseFile(const std::string& path) {
  const std::string ext = io::meshExtension(path);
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
