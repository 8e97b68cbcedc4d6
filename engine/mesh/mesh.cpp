#include "mesh/mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "core/error.h"

namespace gim {

namespace {

std::string fmtVec(const Vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", p.x, p.y, p.z);
  return buf;
}

[[noreturn]] void fail(ErrorKind kind, const std::string& source, const std::string& what) {
  throw Error(kind, source + ": " + what);
}

}  // namespace

double cornerAngle(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 u = a - p, w = b - p;
  return std::atan2(glm::length(glm::cross(u, w)), glm::dot(u, w));
}

std::array<Vec3, 2> planeBasis(const Vec3& n) {
  const Vec3 t0 = glm::normalize(std::abs(n.x) < 0.9 ? glm::cross(n, Vec3(1, 0, 0)) : glm::cross(n, Vec3(0, 1, 0)));
  return {t0, glm::cross(n, t0)};
}

double SurfaceMesh::angleSum(Vertex v) const {
  const Vec3 p = position(v);
  double sum = 0;
  for (const Halfedge h : outgoing(v)) {
    if (!isBoundary(h)) sum += cornerAngle(p, position(toVertex(h)), position(fromVertex(prev(h))));
  }
  return sum;
}

SurfaceMesh SurfaceMesh::build(std::vector<Vec3> points, std::span<const Triangle> triangles,
                               const std::string& source) {
  if (triangles.empty()) fail(ErrorKind::EmptyMesh, source, "empty mesh (no faces)");
  const size_t nIn = points.size();

  // Indices, then used vertices' coordinates, then faces.
  std::vector<uint32_t> remap(nIn, kInvalid);
  for (size_t f = 0; f < triangles.size(); ++f)
    for (uint32_t i : triangles[f])
      if (i >= nIn)
        fail(ErrorKind::IndexOutOfRange, source,
             "face " + std::to_string(f) + ": vertex index " + std::to_string(i) + " out of range (" +
                 std::to_string(nIn) + " vertices)");

  SurfaceMesh m;
  for (const Triangle& t : triangles)
    for (uint32_t i : t)
      if (remap[i] == kInvalid) remap[i] = 0;  // mark used
  for (size_t i = 0; i < nIn; ++i) {
    if (remap[i] == kInvalid) continue;
    const Vec3& p = points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      fail(ErrorKind::NonFinite, source, "vertex " + std::to_string(i) + ": non-finite coordinate " + fmtVec(p));
    remap[i] = uint32_t(m.points_.size());
    m.points_.push_back(p);
    m.sourceIndex_.push_back(uint32_t(i));
  }
  points.clear();

  const size_t nf = triangles.size();
  for (size_t f = 0; f < nf; ++f) {
    const Triangle& t = triangles[f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      fail(ErrorKind::DegenerateFace, source,
           "face " + std::to_string(f) + ": degenerate face (repeated vertex " +
               std::to_string(t[0] == t[1] || t[0] == t[2] ? t[0] : t[1]) + ")");
    const Vec3& a = m.points_[remap[t[0]]];
    const Vec3& b = m.points_[remap[t[1]]];
    const Vec3& c = m.points_[remap[t[2]]];
    const double longest = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
    const double twiceArea = glm::length(glm::cross(b - a, c - a));
    if (!(twiceArea > 1e-12 * longest * longest))
      fail(ErrorKind::DegenerateFace, source,
           "face " + std::to_string(f) + ": degenerate (zero-area) face with vertices " + std::to_string(t[0]) +
               ", " + std::to_string(t[1]) + ", " + std::to_string(t[2]));
  }

  // Edges in order of first appearance; half-edge 2e runs in the direction first seen.
  std::unordered_map<uint64_t, uint32_t> edgeOf;
  edgeOf.reserve(nf * 2);
  std::vector<uint8_t> edgeUses;  // number of faces per edge
  std::vector<uint32_t> edgeFirstFace;
  m.to_.reserve(nf * 3 + 16);
  m.faceHalfedge_.resize(nf);
  m.next_.reserve(nf * 3 + 16);
  m.face_.reserve(nf * 3 + 16);
  std::vector<uint32_t> faceHe(3 * nf);
  for (size_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = remap[triangles[f][k]], b = remap[triangles[f][(k + 1) % 3]];
      const uint64_t key = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
      auto [it, inserted] = edgeOf.try_emplace(key, uint32_t(edgeUses.size()));
      const uint32_t e = it->second;
      uint32_t h;
      if (inserted) {
        edgeUses.push_back(1);
        edgeFirstFace.push_back(uint32_t(f));
        m.to_.push_back(b);
        m.to_.push_back(a);
        m.face_.push_back(kInvalid);
        m.face_.push_back(kInvalid);
        h = 2 * e;
      } else {
        const uint32_t s0 = m.sourceIndex_[a], s1 = m.sourceIndex_[b];
        if (edgeUses[e] >= 2)
          fail(ErrorKind::NonManifoldEdge, source,
               "face " + std::to_string(f) + ": non-manifold edge (" + std::to_string(s0) + ", " +
                   std::to_string(s1) + ") shared by more than two faces");
        h = m.to_[2 * e] == b ? 2 * e : 2 * e + 1;
        if (m.face_[h] != kInvalid)
          fail(ErrorKind::InconsistentOrientation, source,
               "face " + std::to_string(f) + ": inconsistent orientation with face " +
                   std::to_string(edgeFirstFace[e]) + " across edge (" + std::to_string(s0) + ", " +
                   std::to_string(s1) + ")");
        ++edgeUses[e];
      }
      m.face_[h] = uint32_t(f);
      faceHe[3 * f + k] = h;
    }
  }

  const size_t nh = m.to_.size();
  m.next_.assign(nh, kInvalid);
  m.prev_.assign(nh, kInvalid);
  for (size_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t h = faceHe[3 * f + k], hn = faceHe[3 * f + (k + 1) % 3];
      m.next_[h] = hn;
      m.prev_[hn] = h;
    }
    m.faceHalfedge_[f] = faceHe[3 * f + 2];  // c -> a, so vertices(f) starts at a
  }
  faceHe.clear();
  faceHe.shrink_to_fit();

  // Outgoing half-edges per vertex; boundary ones link boundary loops.
  const size_t nv = m.points_.size();
  m.vertexHalfedge_.assign(nv, kInvalid);
  std::vector<uint32_t> outgoing(nv, 0);
  for (uint32_t h = 0; h < nh; ++h) {
    const uint32_t v = m.to_[h ^ 1u];
    ++outgoing[v];
    if (m.face_[h] == kInvalid) {
      if (m.vertexHalfedge_[v] != kInvalid && m.face_[m.vertexHalfedge_[v]] == kInvalid)
        fail(ErrorKind::NonManifoldVertex, source,
             "vertex " + std::to_string(m.sourceIndex_[v]) + ": non-manifold vertex (several boundary fans meet)");
      m.vertexHalfedge_[v] = h;
    } else if (m.vertexHalfedge_[v] == kInvalid) {
      m.vertexHalfedge_[v] = h;
    }
  }
  for (uint32_t h = 0; h < nh; ++h) {
    if (m.face_[h] != kInvalid) continue;
    const uint32_t hn = m.vertexHalfedge_[m.to_[h]];  // the boundary half-edge leaving to(h)
    m.next_[h] = hn;
    m.prev_[hn] = h;
  }
  // Every outgoing half-edge must be reachable by rotation: one fan per vertex.
  for (uint32_t v = 0; v < nv; ++v) {
    const Halfedge start(m.vertexHalfedge_[v]);
    Halfedge h = start;
    uint32_t count = 0;
    do {
      ++count;
      h = m.nextAroundVertex(h);
    } while (h != start && count <= outgoing[v]);
    if (count != outgoing[v])
      fail(ErrorKind::NonManifoldVertex, source,
           "vertex " + std::to_string(m.sourceIndex_[v]) + ": non-manifold vertex (faces around it form " +
               "more than one fan)");
  }
  return m;
}

std::array<Vertex, 3> SurfaceMesh::vertices(Face f) const {
  const Halfedge h = halfedge(f);
  const Halfedge h1 = next(h);
  return {toVertex(h), toVertex(h1), toVertex(next(h1))};
}

Halfedge SurfaceMesh::findHalfedge(Vertex a, Vertex b) const {
  for (const Halfedge h : outgoing(a)) {
    if (toVertex(h) == b) return h;
  }
  return Halfedge();
}

size_t SurfaceMesh::valence(Vertex v) const {
  size_t n = 0;
  for ([[maybe_unused]] const Halfedge h : outgoing(v)) ++n;
  return n;
}

Vec3 SurfaceMesh::faceNormal(Face f) const {
  const auto v = vertices(f);
  const Vec3 n = glm::cross(position(v[1]) - position(v[0]), position(v[2]) - position(v[0]));
  const double len = glm::length(n);
  return len > 0 ? n / len : Vec3(0);
}

double SurfaceMesh::faceArea(Face f) const {
  const auto v = vertices(f);
  return 0.5 * glm::length(glm::cross(position(v[1]) - position(v[0]), position(v[2]) - position(v[0])));
}

Vec3 SurfaceMesh::vertexNormal(Vertex v) const {
  Vec3 sum(0);
  for (const Halfedge h : outgoing(v)) {
    if (!isBoundary(h)) {
      const Face f = face(h);
      const Vec3& p = position(v);
      sum += cornerAngle(p, position(toVertex(h)), position(fromVertex(prev(h)))) * faceNormal(f);
    }
  }
  const double len = glm::length(sum);
  return len > 0 ? sum / len : Vec3(0, 0, 1);
}

double SurfaceMesh::dihedralAngle(Edge e) const {
  if (isBoundary(e)) return 0;
  const Vec3 n0 = faceNormal(face(halfedge(e, 0)));
  const Vec3 n1 = faceNormal(face(halfedge(e, 1)));
  return std::atan2(glm::length(glm::cross(n0, n1)), glm::dot(n0, n1));
}

Vec3 SurfaceMesh::flatNormal() const {
  if (numFaces() == 0) return Vec3(0);
  Vec3 sum(0), mean(0), lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (uint32_t f = 0; f < numFaces(); ++f) {
    const auto v = vertices(Face(f));
    sum += glm::cross(position(v[1]) - position(v[0]), position(v[2]) - position(v[0]));
  }
  for (const Vec3& p : positions()) mean += p, lo = glm::min(lo, p), hi = glm::max(hi, p);
  mean /= double(numVertices());
  if (!(glm::length(sum) > 0)) return Vec3(0);
  const Vec3 n = glm::normalize(sum);
  const double tolerance = 1e-3 * glm::length(hi - lo);
  for (const Vec3& p : positions())
    if (!(std::abs(glm::dot(p - mean, n)) <= tolerance)) return Vec3(0);
  return n;
}

SurfaceMesh::EdgeBend SurfaceMesh::edgeBend(Edge e) const {
  if (isBoundary(e)) return {};
  const double length = edgeLength(e), angle = dihedralAngle(e);
  const double across = 2.0 * (faceArea(face(halfedge(e, 0))) + faceArea(face(halfedge(e, 1)))) / (3.0 * length);
  if (!(length > 0) || !(across > 0) || !std::isfinite(angle)) return {};
  const double diamond = length * across / 2.0;
  return {diamond, angle, angle * angle / (across * across) * diamond};
}

double SurfaceMesh::edgeLength(Edge e) const {
  const Halfedge h = halfedge(e, 0);
  return glm::length(position(toVertex(h)) - position(fromVertex(h)));
}

size_t SurfaceMesh::numComponents() const {
  std::vector<uint32_t> parent(numFaces());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (uint32_t e = 0; e < numEdges(); ++e) {
    const Face a = face(halfedge(Edge(e), 0)), b = face(halfedge(Edge(e), 1));
    if (a.valid() && b.valid()) {
      const uint32_t ra = find(a.idx), rb = find(b.idx);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  }
  size_t n = 0;
  for (uint32_t f = 0; f < numFaces(); ++f) n += find(f) == f;
  return n;
}

std::vector<std::vector<Halfedge>> SurfaceMesh::boundaryLoops() const {
  std::vector<std::vector<Halfedge>> loops;
  std::vector<uint8_t> seen(numHalfedges(), 0);
  for (uint32_t i = 0; i < numHalfedges(); ++i) {
    if (seen[i] || !isBoundary(Halfedge(i))) continue;
    std::vector<Halfedge> loop;
    Halfedge h(i);
    do {
      seen[h.idx] = 1;
      loop.push_back(h);
      h = next(h);
    } while (h != Halfedge(i));
    loops.push_back(std::move(loop));
  }
  return loops;
}

std::array<Vec3, 2> SurfaceMesh::bounds() const {
  Vec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (const Vec3& p : points_) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  return {lo, hi};
}

std::vector<Triangle> SurfaceMesh::triangles() const {
  std::vector<Triangle> t(numFaces());
  for (uint32_t f = 0; f < numFaces(); ++f) {
    const auto v = vertices(Face(f));
    t[f] = {v[0].idx, v[1].idx, v[2].idx};
  }
  return t;
}

}  // namespace gim
