#include "param/param.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <tuple>

#include "core/error.h"
#include "param/interior.h"

namespace gim {
namespace {

const std::string kNeedDisk = "parameterizeDisk needs a disk (one boundary loop; engine/cut cuts other meshes)";

double angleBetween(Vec3 a, Vec3 b) { return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)); }

// The boundary vertices counter-clockwise (interior on the left, as the faces are oriented).
std::vector<Vertex> ccwBoundary(const SurfaceMesh& mesh, const std::vector<Halfedge>& loop) {
  std::vector<Vertex> ring;
  ring.reserve(loop.size());
  for (auto it = loop.rbegin(); it != loop.rend(); ++it) ring.push_back(mesh.toVertex(*it));
  return ring;
}

// Positions (in `ring`) of the four square corners, in boundary order, the first being the corner
// at uv (0,0). Candidates are ranked by angle sum (smallest = sharpest; sums within 1e-8 rad
// count as equal), then by the turning angle of the boundary polyline in 3D (largest first: it
// separates the corners of a box's rim, whose angle sums are all pi), then by vertex index.
// Spreading rule: greedily in rank order, a candidate is taken only if its boundary arc distance
// to every corner taken so far is at least L/8 (half an ideal side); if that leaves fewer than
// four, the gap is halved (L/16, L/32) and finally dropped, so the corners are always four
// distinct vertices and every side has at least one boundary edge.
std::array<size_t, 4> chooseCorners(const SurfaceMesh& mesh, const std::vector<Vertex>& ring) {
  const size_t n = ring.size();
  std::vector<double> arc(n + 1, 0.0);
  for (size_t i = 0; i < n; ++i)
    arc[i + 1] = arc[i] + glm::length(mesh.position(ring[(i + 1) % n]) - mesh.position(ring[i]));
  const double perimeter = arc[n];

  struct Candidate {
    long long sumKey, turnKey;
    uint32_t vertex;
    size_t pos;
  };
  std::vector<Candidate> candidates;
  candidates.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const Vec3 p = mesh.position(ring[i]);
    const Vec3 before = mesh.position(ring[(i + n - 1) % n]), after = mesh.position(ring[(i + 1) % n]);
    const double turn = angleBetween(p - before, after - p);
    candidates.push_back({std::llround(mesh.angleSum(ring[i]) * 1e8), std::llround(turn * 1e8), ring[i].idx, i});
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    if (a.sumKey != b.sumKey) return a.sumKey < b.sumKey;
    if (a.turnKey != b.turnKey) return a.turnKey > b.turnKey;
    return a.vertex < b.vertex;
  });

  std::vector<size_t> taken;
  std::vector<char> isTaken(n, 0);
  for (double gap : {perimeter / 8, perimeter / 16, perimeter / 32, 0.0}) {
    for (const Candidate& c : candidates) {
      if (taken.size() == 4) break;
      if (isTaken[c.pos]) continue;
      bool farEnough = true;
      for (size_t t : taken) {
        double d = std::abs(arc[c.pos] - arc[t]);
        if (std::min(d, perimeter - d) < gap) farEnough = false;
      }
      if (!farEnough) continue;
      taken.push_back(c.pos);
      isTaken[c.pos] = 1;
    }
  }
  std::sort(taken.begin(), taken.end());
  // The corner at uv (0,0): the lexicographically smallest position (x, then y, then z), so that
  // axis-aligned scenes map without rotation; ties by vertex index.
  size_t first = 0;
  for (size_t k = 1; k < 4; ++k) {
    const Vec3 a = mesh.position(ring[taken[k]]), b = mesh.position(ring[taken[first]]);
    if (std::tie(a.x, a.y, a.z) < std::tie(b.x, b.y, b.z) ||
        (a == b && ring[taken[k]].idx < ring[taken[first]].idx))
      first = k;
  }
  std::array<size_t, 4> corners;
  for (size_t k = 0; k < 4; ++k) corners[k] = taken[(first + k) % 4];
  return corners;
}

Vec2 squarePoint(int side, double t) {
  switch (side) {
    case 0: return {t, 0.0};
    case 1: return {1.0, t};
    case 2: return {1.0 - t, 1.0};
    default: return {0.0, 1.0 - t};
  }
}

// Interior edges whose ends are boundary vertices of one side of the square split at their
// midpoints. One pass suffices: every new edge has the new (interior) vertex as an end.
// The soup keeps the input's source indices (new points after them), so that build() leaves
// vertex i at index i and sourceIndex() still refers to the original file.
SurfaceMesh splitSideEdges(const SurfaceMesh& mesh, const std::vector<uint8_t>& sideMask, size_t& splits) {
  std::vector<Edge> toSplit;
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (mesh.isBoundary(Edge(e))) continue;
    const Halfedge h = mesh.halfedge(Edge(e), 0);
    if (sideMask[mesh.fromVertex(h).idx] & sideMask[mesh.toVertex(h).idx]) toSplit.push_back(Edge(e));
  }
  splits = toSplit.size();
  if (toSplit.empty()) return mesh;

  std::vector<Triangle> tris = mesh.triangles();
  // Directed edge -> face, for the faces that take part in splits (they are all found from the
  // faces of the edges to split and the faces the splits create).
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> faceOf;
  auto addFace = [&](uint32_t f) {
    for (int k = 0; k < 3; ++k) faceOf[{tris[f][k], tris[f][(k + 1) % 3]}] = f;
  };
  for (Edge e : toSplit) {
    addFace(mesh.face(mesh.halfedge(e, 0)).idx);
    addFace(mesh.face(mesh.halfedge(e, 1)).idx);
  }

  uint32_t maxSource = 0;
  for (uint32_t v = 0; v < mesh.numVertices(); ++v) maxSource = std::max(maxSource, mesh.sourceIndex(Vertex(v)));
  std::vector<Vec3> points(size_t(maxSource) + 1, Vec3(0.0));
  for (uint32_t v = 0; v < mesh.numVertices(); ++v) points[mesh.sourceIndex(Vertex(v))] = mesh.position(Vertex(v));
  // Triangle soup in mesh indices now; mapped to soup indices at the end.
  std::vector<Vec3> added;
  const uint32_t base = uint32_t(mesh.numVertices());

  auto third = [&](uint32_t f, uint32_t a, uint32_t b) {
    for (int k = 0; k < 3; ++k)
      if (tris[f][k] == a && tris[f][(k + 1) % 3] == b) return tris[f][(k + 2) % 3];
    return kInvalid;
  };
  auto position = [&](uint32_t v) { return v < base ? mesh.position(Vertex(v)) : added[v - base]; };

  for (Edge e : toSplit) {
    const Halfedge h = mesh.halfedge(e, 0);
    const uint32_t a = mesh.fromVertex(h).idx, b = mesh.toVertex(h).idx;
    const uint32_t f1 = faceOf.at({a, b}), f2 = faceOf.at({b, a});
    const uint32_t c = third(f1, a, b), d = third(f2, b, a);
    const uint32_t m = base + uint32_t(added.size());
    added.push_back((position(a) + position(b)) * 0.5);
    faceOf.erase({a, b});
    faceOf.erase({b, a});
    // (a, b, c) -> (a, m, c) + (m, b, c);  (b, a, d) -> (b, m, d) + (m, a, d)
    const uint32_t g1 = uint32_t(tris.size()), g2 = g1 + 1;
    tris[f1] = {a, m, c};
    tris[f2] = {b, m, d};
    tris.push_back({m, b, c});
    tris.push_back({m, a, d});
    addFace(f1);
    addFace(f2);
    addFace(g1);
    addFace(g2);
  }

  for (const Vec3& p : added) points.push_back(p);
  std::vector<uint32_t> soupIndex(base + added.size());
  for (uint32_t v = 0; v < base; ++v) soupIndex[v] = mesh.sourceIndex(Vertex(v));
  for (uint32_t k = 0; k < added.size(); ++k) soupIndex[base + k] = maxSource + 1 + k;
  for (Triangle& t : tris)
    for (uint32_t& v : t) v = soupIndex[v];
  return SurfaceMesh::build(std::move(points), tris, "<parameterization>");
}

std::string vertexName(Vertex v) { return "vertex " + std::to_string(v.idx); }

}  // namespace

namespace param_detail {

std::vector<Halfedge> diskBoundary(const SurfaceMesh& mesh) {
  if (mesh.numFaces() == 0) throw Error(ErrorKind::EmptyMesh, "mesh is empty; " + kNeedDisk);
  const size_t components = mesh.numComponents();
  if (components != 1)
    throw Error(ErrorKind::Topology, "mesh has " + std::to_string(components) + " connected components; " + kNeedDisk);
  auto loops = mesh.boundaryLoops();
  if (loops.empty()) throw Error(ErrorKind::Topology, "mesh is closed (no boundary loop); " + kNeedDisk);
  if (loops.size() != 1)
    throw Error(ErrorKind::Topology, "mesh has " + std::to_string(loops.size()) + " boundary loops; " + kNeedDisk);
  const long chi = mesh.eulerCharacteristic();
  if (chi != 1)
    throw Error(ErrorKind::Topology, "mesh has one boundary loop but Euler characteristic " + std::to_string(chi) +
                                         " (genus " + std::to_string((1 - chi) / 2) +
                                         "); parameterizeDisk needs a disk (Euler characteristic 1; engine/cut cuts other meshes)");
  if (loops[0].size() < 4)
    throw Error(ErrorKind::Topology, "mesh boundary has only " + std::to_string(loops[0].size()) +
                                         " vertices; the square needs 4 distinct corner vertices");
  return std::move(loops[0]);
}

}  // namespace param_detail

Parameterization parameterizeDisk(const SurfaceMesh& mesh, const ParamOptions& options) {
  const std::vector<Vertex> ring = ccwBoundary(mesh, param_detail::diskBoundary(mesh));
  const size_t n = ring.size();
  const std::array<size_t, 4> corners = chooseCorners(mesh, ring);

  std::vector<Vec2> boundaryUv(mesh.numVertices(), Vec2(0.0));
  std::vector<uint8_t> sideMask(mesh.numVertices(), 0);
  for (int side = 0; side < 4; ++side) {
    const size_t from = corners[size_t(side)], count = (corners[size_t(side + 1) % 4] + n - from) % n;
    double length = 0;
    for (size_t k = 0; k < count; ++k)
      length += glm::length(mesh.position(ring[(from + k + 1) % n]) - mesh.position(ring[(from + k) % n]));
    double walked = 0;
    for (size_t k = 0; k <= count; ++k) {
      const Vertex v = ring[(from + k) % n];
      sideMask[v.idx] |= uint8_t(1u << side);
      if (k > 0 && k < count) boundaryUv[v.idx] = squarePoint(side, walked / length);
      if (k < count) walked += glm::length(mesh.position(ring[(from + k + 1) % n]) - mesh.position(v));
    }
  }
  const Vec2 squareCorner[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (size_t k = 0; k < 4; ++k) boundaryUv[ring[corners[k]].idx] = squareCorner[k];

  Parameterization result;
  result.mesh = splitSideEdges(mesh, sideMask, result.splitEdges);
  boundaryUv.resize(result.mesh.numVertices(), Vec2(0.0));
  result.uv = std::move(boundaryUv);
  for (size_t k = 0; k < 4; ++k) result.squareCorners[k] = ring[corners[k]];
  param_detail::solveInterior(result, options);
  return result;
}

Parameterization parameterizeWithBoundary(const SurfaceMesh& mesh, const std::vector<Vec2>& boundaryUv,
                                          const ParamOptions& options, Vec2 extent) {
  const std::vector<Vertex> ring = ccwBoundary(mesh, param_detail::diskBoundary(mesh));
  if (boundaryUv.size() != mesh.numVertices())
    throw Error(ErrorKind::InvalidArgument, "boundary uv has " + std::to_string(boundaryUv.size()) + " entries for " +
                                                std::to_string(mesh.numVertices()) + " vertices");
  constexpr double tol = 1e-9;
  auto sideMaskOf = [&](Vec2 p) {
    return uint8_t((std::abs(p.y) <= tol ? 1 : 0) | (std::abs(p.x - extent.x) <= tol ? 2 : 0) |
                   (std::abs(p.y - extent.y) <= tol ? 4 : 0) | (std::abs(p.x) <= tol ? 8 : 0));
  };
  if (!(extent.x > 0 && extent.y > 0 && extent.x <= 1 && extent.y <= 1))
    throw Error(ErrorKind::InvalidArgument, "rectangle extent (" + std::to_string(extent.x) + ", " +
                                                std::to_string(extent.y) + ") is not in (0, 1]");
  const std::string domain = extent == Vec2(1.0) ? "the unit square's border" : "the rectangle's border";
  Parameterization result;
  double area2 = 0;
  for (size_t i = 0; i < ring.size(); ++i) {
    const Vec2 p = boundaryUv[ring[i].idx], q = boundaryUv[ring[(i + 1) % ring.size()].idx];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || p.x < -tol || p.x > extent.x + tol || p.y < -tol ||
        p.y > extent.y + tol || sideMaskOf(p) == 0)
      throw Error(ErrorKind::InvalidArgument, "boundary uv of " + vertexName(ring[i]) + " (" + std::to_string(p.x) +
                                                  ", " + std::to_string(p.y) + ") is not on " + domain);
    area2 += p.x * q.y - p.y * q.x;
    const Vec2 corner[4] = {{0, 0}, {extent.x, 0}, extent, {0, extent.y}};
    for (size_t k = 0; k < 4; ++k)
      if (p == corner[k]) result.squareCorners[k] = ring[i];
  }
  if (!(area2 > 0))
    throw Error(ErrorKind::InvalidArgument, "boundary uv runs clockwise; it must run counter-clockwise like the faces");
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    const Halfedge h = mesh.halfedge(Edge(e), 0);
    const Vertex a = mesh.fromVertex(h), b = mesh.toVertex(h);
    if (mesh.isBoundary(Edge(e)) || !mesh.isBoundary(a) || !mesh.isBoundary(b)) continue;
    if (sideMaskOf(boundaryUv[a.idx]) & sideMaskOf(boundaryUv[b.idx]))
      throw Error(ErrorKind::InvalidArgument, "interior edge " + std::to_string(e) + " (" + vertexName(a) + ", " +
                                                  vertexName(b) + ") has both ends on one side of the " +
                                                  (extent == Vec2(1.0) ? "square" : "rectangle"));
  }
  result.mesh = mesh;
  result.uv.assign(mesh.numVertices(), Vec2(0.0));
  for (Vertex v : ring) result.uv[v.idx] = boundaryUv[v.idx];
  param_detail::solveInterior(result, options);
  return result;
}

}  // namespace gim
