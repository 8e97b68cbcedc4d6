#include "charts/charts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <functional>
#include <map>
#include <numbers>
#include <optional>
#include <queue>
#include <set>
#include <span>
#include <tuple>
#include <unordered_map>
#include <string>

#include <Eigen/Eigenvalues>

#include "core/error.h"

namespace gim {

namespace {

// A planar patch inside a smooth region becomes a chart of its own when it is at least this many
// grid spacings wide (planarPatchBorders).
constexpr double kPatchWidth = 5.0;
// A curved chart longer than this many times its width is split along its length.
constexpr double kMaxCurvedAspect = 8.0;
// A curved disk region longer than this many times its width is cut across its principal axis
// (cutCharts).
constexpr double kCurvedCutAspect = 4.0;
// A curved region's cut plane is rejected when the faces it crosses face it this much on average
// (the area-weighted mean of |face normal . plane normal|): it would run along the surface.
constexpr double kMaxAlong = 0.7;
// Concave runs of a planar region's outer border (cutCharts): a run turning by more than
// kConcaveRunDeg degrees, whose ends are at least kConcaveMinChord spacings apart, on a region of
// at least kConcaveMinArea square spacings whose border has more than 4 corners (turns over 45
// degrees), is cut in its middle.
constexpr double kConcaveRunDeg = 60.0;
constexpr double kConcaveMinChord = 4.0;
constexpr double kConcaveMinArea = 64.0;
// A crease that ends inside a region is continued to the next border when it is at least this
// many grid spacings long (creaseExtensions).
constexpr double kExtendMinLength = 4.0;
// Faces whose normals are within 0.1 degree of each other lie on one plane.
const double kCosPlanar = std::cos(0.1 * std::numbers::pi / 180.0);

bool isBorder(const SurfaceMesh& mesh, const std::vector<uint32_t>& chartOf, Edge e) {
  if (mesh.isBoundary(e)) return true;
  return chartOf[mesh.face(mesh.halfedge(e, 0)).idx] != chartOf[mesh.face(mesh.halfedge(e, 1)).idx];
}

// Per edge: sharp, or one of `borders`.
std::vector<uint8_t> barrierEdges(const SurfaceMesh& mesh, const Features& features,
                                  const std::vector<std::pair<uint32_t, uint32_t>>& borders) {
  std::vector<uint8_t> barrier(features.sharp.begin(), features.sharp.end());
  for (auto [a, b] : borders) {
    const Halfedge h = a < mesh.numVertices() && b < mesh.numVertices() ? mesh.findHalfedge(Vertex(a), Vertex(b)) : Halfedge();
    if (!h.valid())
      throw Error(ErrorKind::InvalidArgument, "segmentCharts: border " + std::to_string(a) + "-" + std::to_string(b) +
                                                  " is not an edge");
    barrier[SurfaceMesh::edge(h).idx] = 1;
  }
  return barrier;
}

// Connected regions of faces across edges that are not barriers, numbered by their first face.
std::vector<uint32_t> floodRegions(const SurfaceMesh& mesh, const std::vector<uint8_t>& barrier, uint32_t& count) {
  std::vector<uint32_t> chartOf(mesh.numFaces(), kInvalid), stack;
  count = 0;
  for (uint32_t seed = 0; seed < mesh.numFaces(); ++seed) {
    if (chartOf[seed] != kInvalid) continue;
    const uint32_t c = count++;
    chartOf[seed] = c;
    stack.push_back(seed);
    while (!stack.empty()) {
      const Face f(stack.back());
      stack.pop_back();
      Halfedge h = mesh.halfedge(f);
      for (int k = 0; k < 3; ++k, h = mesh.next(h)) {
        const Halfedge o = SurfaceMesh::opposite(h);
        if (mesh.isBoundary(o) || barrier[SurfaceMesh::edge(h).idx]) continue;
        const uint32_t g = mesh.face(o).idx;
        if (chartOf[g] == kInvalid) chartOf[g] = c, stack.push_back(g);
      }
    }
  }
  return chartOf;
}

// Inside the regions bounded by `barrier`, patches of faces on one plane (normals within 0.1
// degree of the first face's, vertices on its plane) that are wide enough for a chart of their
// own (area >= 16 w^2 and 2 area / perimeter >= w, w = minWidth): their edges with the rest of
// the region, as vertex pairs. A CAD face blended into its neighbours by fillets so becomes a
// chart of its own, sampled on its plane, and the fillet a chart beside it.
std::vector<std::pair<uint32_t, uint32_t>> planarPatchBorders(const SurfaceMesh& mesh, const std::vector<uint8_t>& barrier,
                                                              double minWidth) {
  const auto [lo, hi] = mesh.bounds();
  const double eps = 1e-6 * glm::length(hi - lo);
  std::vector<uint32_t> patch(mesh.numFaces(), kInvalid), stack;
  std::vector<double> area, perimeter;
  for (uint32_t seed = 0; seed < mesh.numFaces(); ++seed) {
    if (patch[seed] != kInvalid) continue;
    const uint32_t id = uint32_t(area.size());
    area.push_back(0.0);
    patch[seed] = id;
    const Vec3 n0 = mesh.faceNormal(Face(seed));
    const Vec3 p0 = mesh.position(mesh.vertices(Face(seed))[0]);
    const auto onPlane = [&](uint32_t f) {
      if (glm::dot(mesh.faceNormal(Face(f)), n0) < kCosPlanar) return false;
      for (Vertex v : mesh.vertices(Face(f)))
        if (std::abs(glm::dot(mesh.position(v) - p0, n0)) > eps) return false;
      return true;
    };
    stack.push_back(seed);
    while (!stack.empty()) {
      const Face f(stack.back());
      stack.pop_back();
      area[id] += mesh.faceArea(f);
      if (n0 == Vec3(0)) continue;  // a degenerate face: a patch of its own
      Halfedge h = mesh.halfedge(f);
      for (int k = 0; k < 3; ++k, h = mesh.next(h)) {
        const Halfedge o = SurfaceMesh::opposite(h);
        if (mesh.isBoundary(o) || barrier[SurfaceMesh::edge(h).idx]) continue;
        const uint32_t g = mesh.face(o).idx;
        if (patch[g] == kInvalid && onPlane(g)) patch[g] = id, stack.push_back(g);
      }
    }
  }
  perimeter.assign(area.size(), 0.0);
  for (uint32_t e = 0; e < mesh.numEdges(); ++e)
    for (int i = 0; i < 2; ++i) {
      const Halfedge h = mesh.halfedge(Edge(e), i), o = SurfaceMesh::opposite(h);
      if (!mesh.isBoundary(h) && (mesh.isBoundary(o) || patch[mesh.face(o).idx] != patch[mesh.face(h).idx]))
        perimeter[patch[mesh.face(h).idx]] += mesh.edgeLength(Edge(e));
    }
  std::vector<uint8_t> wide(area.size(), 0);
  for (size_t i = 0; i < area.size(); ++i)
    wide[i] = area[i] >= 16 * minWidth * minWidth && perimeter[i] > 0 && 2 * area[i] / perimeter[i] >= minWidth;
  std::vector<std::pair<uint32_t, uint32_t>> borders;
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    const Edge edge(e);
    if (mesh.isBoundary(edge) || barrier[e]) continue;
    const uint32_t a = patch[mesh.face(mesh.halfedge(edge, 0)).idx], b = patch[mesh.face(mesh.halfedge(edge, 1)).idx];
    if (a == b || !(wide[a] || wide[b])) continue;
    const uint32_t u = mesh.toVertex(mesh.halfedge(edge, 0)).idx, v = mesh.toVertex(mesh.halfedge(edge, 1)).idx;
    borders.push_back({std::min(u, v), std::max(u, v)});
  }
  return borders;
}

// Per region of chartOf: whether it is planar (every face normal within 0.1 degree of its first
// non-degenerate face's), and that normal.
struct RegionPlanes {
  std::vector<uint8_t> planar;
  std::vector<Vec3> normal;
};
RegionPlanes regionPlanes(const SurfaceMesh& mesh, const std::vector<uint32_t>& chartOf, uint32_t count) {
  RegionPlanes out{std::vector<uint8_t>(count, 1), std::vector<Vec3>(count, Vec3(0))};
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
    const Vec3 n = mesh.faceNormal(Face(f));
    Vec3& r = out.normal[chartOf[f]];
    if (r == Vec3(0)) r = n;
    else if (glm::dot(r, n) < kCosPlanar) out.planar[chartOf[f]] = 0;
  }
  return out;
}

// The principal axis of `points` about their mean (the direction of their largest spread) in the
// plane of normal n.
Vec3 principalAxis(const std::vector<Vec3>& points, const Vec3& mean, const Vec3& n) {
  const auto [t0, t1] = planeBasis(n);
  double sxx = 0, sxy = 0, syy = 0;
  for (const Vec3& p : points) {
    const Vec3 d = p - mean;
    const double x = glm::dot(d, t0), y = glm::dot(d, t1);
    sxx += x * x, sxy += x * y, syy += y * y;
  }
  const double theta = 0.5 * std::atan2(2 * sxy, sxx - syy);
  return std::cos(theta) * t0 + std::sin(theta) * t1;
}

// The long side's direction of the smallest-area rectangle around `points` in the plane of
// normal n. One of its sides lies along an edge of the points' convex hull (Freeman & Shapira
// 1975), so a CAD face's straight sides set it: the principal axis of a near-square face with
// holes points anywhere, and a cut across it meets the next holes off their centres.
Vec3 rectangleAxis(const std::vector<Vec3>& points, const Vec3& n) {
  const auto [t0, t1] = planeBasis(n);
  std::vector<Vec2> p;
  for (const Vec3& q : points) p.push_back(Vec2(glm::dot(q, t0), glm::dot(q, t1)));
  std::sort(p.begin(), p.end(), [](const Vec2& a, const Vec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 2) return t0;
  // Convex hull, counter-clockwise (Andrew's monotone chain).
  const auto turn = [](const Vec2& o, const Vec2& a, const Vec2& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
  };
  std::vector<Vec2> hull(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && turn(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  for (size_t i = p.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && turn(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  hull.resize(k > 1 ? k - 1 : k);
  Vec2 axis(1, 0);
  double smallest = std::numeric_limits<double>::max();
  for (size_t i = 0; hull.size() >= 2 && i < hull.size(); ++i) {
    const Vec2 d = hull[(i + 1) % hull.size()] - hull[i];
    if (!(glm::length(d) > 0)) continue;
    const Vec2 e = d / glm::length(d), f(-e.y, e.x);
    double lo0 = std::numeric_limits<double>::max(), hi0 = -lo0, lo1 = lo0, hi1 = -lo0;
    for (const Vec2& q : hull) {
      lo0 = std::min(lo0, glm::dot(q, e)), hi0 = std::max(hi0, glm::dot(q, e));
      lo1 = std::min(lo1, glm::dot(q, f)), hi1 = std::max(hi1, glm::dot(q, f));
    }
    const double area = (hi0 - lo0) * (hi1 - lo1);
    if (area < smallest * (1 - 1e-9)) smallest = area, axis = hi0 - lo0 >= hi1 - lo1 ? e : f;
  }
  return axis.x * t0 + axis.y * t1;
}

// The principal axes of `points` about their mean, by decreasing spread.
std::array<Vec3, 3> principalAxes(const std::vector<Vec3>& points, const Vec3& mean) {
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Vec3& p : points) {
    const Eigen::Vector3d d(p.x - mean.x, p.y - mean.y, p.z - mean.z);
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);  // ascending eigenvalues
  std::array<Vec3, 3> axes;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d v = solver.eigenvectors().col(2 - i);
    axes[size_t(i)] = Vec3(v.x(), v.y(), v.z());
  }
  return axes;
}

// Where a chain of barrier edges at least `minLength` long ends inside a region (a crease fading
// out where a fillet meets a face tangentially), the chain is continued along the edges that turn
// least (at most 60 degrees from the way it goes, that way smoothed over the steps) until it meets
// another barrier or the boundary. A continuation longer than its chain, or one that finds no way
// on, is dropped: short creases of a scan (spot) would cut it into hundreds of charts. So the
// crease becomes a chart border, sampled exactly by the charts on both sides, where inside one
// small chart a coarse grid blurred it. Returns the continuations' edges as vertex pairs.
std::vector<std::pair<uint32_t, uint32_t>> creaseExtensions(const SurfaceMesh& mesh, const std::vector<uint8_t>& barrier,
                                                             double minLength) {
  const uint32_t V = mesh.numVertices();
  std::vector<uint32_t> valence(V, 0);
  for (uint32_t e = 0; e < mesh.numEdges(); ++e)
    if (barrier[e])
      for (int i = 0; i < 2; ++i) ++valence[mesh.toVertex(mesh.halfedge(Edge(e), i)).idx];
  const std::vector<uint32_t> valence0 = valence;
  // The length of the chain that ends at v along `in` (back to its first vertex of another valence).
  const auto chainLength = [&](Halfedge in) {
    double length = 0;
    for (size_t steps = 0; steps < mesh.numEdges(); ++steps) {
      length += mesh.edgeLength(SurfaceMesh::edge(in));
      const Vertex u = mesh.fromVertex(in);
      if (valence0[u.idx] != 2) break;
      Halfedge next;
      for (const Halfedge g : mesh.outgoing(u)) {
        if (barrier[SurfaceMesh::edge(g).idx] && SurfaceMesh::edge(g) != SurfaceMesh::edge(in)) next = SurfaceMesh::opposite(g);
      }
      if (!next.valid()) break;
      in = next;
    }
    return length;
  };
  std::vector<uint8_t> added(mesh.numEdges(), 0);
  std::vector<std::pair<uint32_t, uint32_t>> out;
  for (uint32_t v = 0; v < V; ++v) {
    if (valence[v] != 1 || mesh.isBoundary(Vertex(v))) continue;
    // The chain's last edge, into v.
    Halfedge in;
    for (const Halfedge g : mesh.outgoing(Vertex(v))) {
      if (barrier[SurfaceMesh::edge(g).idx]) in = SurfaceMesh::opposite(g);
    }
    if (!in.valid()) continue;
    const double chain = chainLength(in);
    if (chain < minLength) continue;
    Vec3 dir = mesh.position(Vertex(v)) - mesh.position(mesh.fromVertex(in));
    if (!(glm::length(dir) > 0)) continue;
    dir = glm::normalize(dir);
    std::vector<uint32_t> walk{v};
    std::vector<Edge> edges;
    bool reached = false;
    for (uint32_t cur = v; edges.size() < mesh.numEdges();) {
      Halfedge best;
      double bestCos = 0.5;
      for (const Halfedge h : mesh.outgoing(Vertex(cur))) {
        const Edge e = SurfaceMesh::edge(h);
        const uint32_t w = mesh.toVertex(h).idx;
        const Vec3 d = mesh.position(Vertex(w)) - mesh.position(Vertex(cur));
        if (!barrier[e.idx] && !added[e.idx] && glm::length(d) > 0 && std::find(walk.begin(), walk.end(), w) == walk.end()) {
          const double c = glm::dot(d, dir) / glm::length(d);
          if (c > bestCos) bestCos = c, best = h;
        }
      }
      if (!best.valid()) break;
      const uint32_t w = mesh.toVertex(best).idx;
      edges.push_back(SurfaceMesh::edge(best));
      walk.push_back(w);
      dir = glm::normalize(dir + glm::normalize(mesh.position(Vertex(w)) - mesh.position(Vertex(cur))));
      cur = w;
      if (valence[w] > 0 || mesh.isBoundary(Vertex(w))) {
        reached = true;
        break;
      }
    }
    double length = 0;
    for (Edge e : edges) length += mesh.edgeLength(e);
    if (!reached || length > chain) continue;
    for (size_t i = 0; i < edges.size(); ++i) {
      added[edges[i].idx] = 1;
      out.push_back({std::min(walk[i], walk[i + 1]), std::max(walk[i], walk[i + 1])});
    }
    // The continuation's far end now ends on a barrier; its inner vertices join the network.
    for (size_t i = 1; i + 1 < walk.size(); ++i) valence[walk[i]] += 2;
    ++valence[v], ++valence[walk.back()];
  }
  return out;
}

// The vertices of `faces`, ascending.
std::vector<uint32_t> verticesOf(const SurfaceMesh& mesh, std::span<const uint32_t> faces) {
  std::vector<uint32_t> vertices;
  vertices.reserve(3 * faces.size());
  for (uint32_t f : faces)
    for (Vertex v : mesh.vertices(Face(f))) vertices.push_back(v.idx);
  std::sort(vertices.begin(), vertices.end());
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  return vertices;
}

// The fans around v: runs of one chart's faces, counter-clockwise. `starts` receives the
// outgoing half-edge of each run's first face; it stays empty when every face around v is one
// chart's and v is inner (one fan that closes on itself). `ring` is scratch.
void fanStarts(const SurfaceMesh& mesh, const std::vector<uint32_t>& chartOf, Vertex v, std::vector<uint32_t>& ring,
               std::vector<Halfedge>& starts) {
  ring.clear();  // the chart of the face of each outgoing half-edge (kInvalid: none)
  for (const Halfedge g : mesh.outgoing(v)) ring.push_back(mesh.isBoundary(g) ? kInvalid : chartOf[mesh.face(g).idx]);
  starts.clear();
  Halfedge g = mesh.halfedge(v);
  for (size_t j = 0, r = ring.size(); j < r; ++j, g = mesh.nextAroundVertex(g))
    if (ring[j] != kInvalid && ring[j] != ring[(j + r - 1) % r]) starts.push_back(g);
}

// Per chart: 1 when its faces form a manifold disk: around every vertex they make at most one
// fan, and V - E + F = 1 (a connected region). With `faces` only those (and their vertices) are
// looked at: charts with faces outside them get no meaningful entry, so the list holds whole
// charts.
std::vector<uint8_t> diskCharts(const SurfaceMesh& mesh, const std::vector<uint32_t>& chartOf, uint32_t count,
                                std::span<const uint32_t> faces = {}) {
  std::vector<long> chi(count, 0);
  std::vector<uint8_t> manifold(count, 1);
  const bool all = faces.empty();
  const std::vector<uint32_t> vertices = all ? std::vector<uint32_t>{} : verticesOf(mesh, faces);
  // F - E: each edge once per chart on either side.
  for (size_t i = 0, n = all ? mesh.numFaces() : faces.size(); i < n; ++i) {
    const uint32_t f = all ? uint32_t(i) : faces[i], c = chartOf[f];
    ++chi[c];
    Halfedge h = mesh.halfedge(Face(f));
    for (int k = 0; k < 3; ++k, h = mesh.next(h)) {
      const Halfedge o = SurfaceMesh::opposite(h);
      if (mesh.isBoundary(o) || chartOf[mesh.face(o).idx] != c || h.idx < o.idx) --chi[c];
    }
  }
  std::vector<uint32_t> fans, ring;
  std::vector<Halfedge> starts;
  for (size_t i = 0, n = all ? mesh.numVertices() : vertices.size(); i < n; ++i) {
    const Vertex v(all ? uint32_t(i) : vertices[i]);
    fanStarts(mesh, chartOf, v, ring, starts);
    if (starts.empty()) {  // one chart's faces all around an inner vertex
      if (ring[0] != kInvalid) ++chi[ring[0]];
      continue;
    }
    fans.clear();
    for (const Halfedge g : starts) fans.push_back(chartOf[mesh.face(g).idx]);
    std::sort(fans.begin(), fans.end());
    for (size_t j = 0; j < fans.size(); ++j) {
      if (j > 0 && fans[j] == fans[j - 1]) manifold[fans[j]] = 0;
      else ++chi[fans[j]];
    }
  }
  std::vector<uint8_t> disk(count);
  for (uint32_t c = 0; c < count; ++c) disk[c] = manifold[c] && chi[c] == 1;
  return disk;
}

// Faces (of one chart) grown from farthest-point seeds, across their own edges by centroid
// distance: each new seed takes the faces it comes strictly nearer to (ties keep the lower seed).
class SeedRegions {
 public:
  // Seed 0 is faces[first].
  SeedRegions(const SurfaceMesh& mesh, std::vector<uint32_t> faces, uint32_t first = 0) : faces_(std::move(faces)) {
    std::unordered_map<uint32_t, uint32_t> localOf;
    localOf.reserve(faces_.size());
    for (uint32_t i = 0; i < faces_.size(); ++i) localOf.emplace(faces_[i], i);
    centroid_.resize(faces_.size());
    adjacent_.resize(faces_.size());
    for (uint32_t i = 0; i < faces_.size(); ++i) {
      const auto v = mesh.vertices(Face(faces_[i]));
      centroid_[i] = (mesh.position(v[0]) + mesh.position(v[1]) + mesh.position(v[2])) / 3.0;
      Halfedge h = mesh.halfedge(Face(faces_[i]));
      for (int k = 0; k < 3; ++k, h = mesh.next(h)) {
        const Halfedge o = SurfaceMesh::opposite(h);
        const auto it = mesh.isBoundary(o) ? localOf.end() : localOf.find(mesh.face(o).idx);
        adjacent_[i][k] = it == localOf.end() ? kInvalid : it->second;
      }
    }
    dist_.assign(faces_.size(), std::numeric_limits<double>::infinity());
    owner_.assign(faces_.size(), kInvalid);
    if (first < faces_.size()) grow(first);
  }
  const std::vector<uint32_t>& faces() const { return faces_; }
  uint32_t seeds() const { return seeds_; }
  // The seed whose region faces()[i] is in; faces no seed reaches (another component of the
  // faces) count as seed 0's until a seed of their own reaches them.
  uint32_t regionOf(uint32_t i) const { return owner_[i] == kInvalid ? 0 : owner_[i]; }
  // The seeds whose regions changed in the last addFarthest() / addSeed(): the new one and those
  // it took faces from, ascending.
  const std::vector<uint32_t>& changed() const { return changed_; }
  // Adds the face farthest from the seeds so far (unreachable ones first) as a seed; false when
  // every face is a seed.
  bool addFarthest() {
    uint32_t far = 0;
    for (uint32_t i = 1; i < faces_.size(); ++i)
      if (dist_[i] > dist_[far]) far = i;
    if (faces_.empty() || !(dist_[far] > 0)) return false;
    grow(far);
    return true;
  }
  // Adds faces()[i] as a seed; false when it is one already.
  bool addSeed(uint32_t i) {
    if (!(dist_[i] > 0)) return false;
    grow(i);
    return true;
  }
  // Seed 0's faces get chart c, seed s > 0's chart first + s - 1.
  void assign(std::vector<uint32_t>& chartOf, uint32_t c, uint32_t first) const {
    for (uint32_t i = 0; i < faces_.size(); ++i) chartOf[faces_[i]] = regionOf(i) == 0 ? c : first + regionOf(i) - 1;
  }
  std::vector<uint32_t> facesOf(uint32_t s) const {
    std::vector<uint32_t> out;
    for (uint32_t i = 0; i < faces_.size(); ++i)
      if (regionOf(i) == s) out.push_back(faces_[i]);
    return out;
  }

 private:
  void grow(uint32_t seed) {
    const uint32_t s = seeds_++;
    changed_.assign(1, s);
    auto take = [&](uint32_t i) {
      if (regionOf(i) != s) changed_.push_back(regionOf(i));
      owner_[i] = s;
    };
    dist_[seed] = 0;
    take(seed);
    std::priority_queue<std::pair<double, uint32_t>, std::vector<std::pair<double, uint32_t>>, std::greater<>> queue;
    queue.push({0.0, seed});
    while (!queue.empty()) {
      const auto [d, i] = queue.top();
      queue.pop();
      if (d > dist_[i]) continue;
      for (uint32_t j : adjacent_[i]) {
        if (j == kInvalid) continue;
        const double dj = d + glm::length(centroid_[j] - centroid_[i]);
        if (dj < dist_[j]) dist_[j] = dj, take(j), queue.push({dj, j});
      }
    }
    std::sort(changed_.begin(), changed_.end());
    changed_.erase(std::unique(changed_.begin(), changed_.end()), changed_.end());
  }
  std::vector<uint32_t> faces_;
  std::vector<Vec3> centroid_;
  std::vector<std::array<uint32_t, 3>> adjacent_;  // within faces_ (kInvalid: none)
  std::vector<double> dist_;
  std::vector<uint32_t> owner_;
  uint32_t seeds_ = 0;
  std::vector<uint32_t> changed_;
};

std::vector<uint32_t> facesOfChart(const std::vector<uint32_t>& chartOf, uint32_t c) {
  std::vector<uint32_t> faces;
  for (uint32_t f = 0; f < chartOf.size(); ++f)
    if (chartOf[f] == c) faces.push_back(f);
  return faces;
}

// Splits chart c (its faces `faces`) into the k SeedRegions of k seeds, for k = minPieces,
// minPieces + 1, ... until every region is a disk or kMaxPieces; the regions get c and new chart
// numbers. Returns false (chartOf unchanged) when no k works. A region is a disk or not by its
// own faces alone, so each k checks only the regions its new seed changed.
bool splitIntoDisks(const SurfaceMesh& mesh, std::vector<uint32_t>& chartOf, uint32_t& count, uint32_t c,
                    std::vector<uint32_t> faces, uint32_t minPieces = 2) {
  if (faces.size() < 2) return false;
  SeedRegions regions(mesh, std::move(faces));
  constexpr uint32_t kMaxPieces = 256;
  const uint32_t limit = std::min<uint32_t>(kMaxPieces, uint32_t(regions.faces().size()));
  const auto chartOfSeed = [&](uint32_t s) { return s == 0 ? c : count + s - 1; };
  std::vector<uint8_t> isDisk(limit, 0), isChanged(limit, 0);
  uint32_t notDisks = 1;  // seed 0 alone (chart c) counts as unchecked until the first trial checks it
  std::vector<uint32_t> changedFaces;
  while (regions.seeds() < limit && regions.addFarthest()) {
    const uint32_t k = regions.seeds();
    regions.assign(chartOf, c, count);
    for (uint32_t s : regions.changed()) isChanged[s] = 1;
    changedFaces.clear();
    for (uint32_t i = 0; i < regions.faces().size(); ++i)
      if (isChanged[regions.regionOf(i)]) changedFaces.push_back(regions.faces()[i]);
    const std::vector<uint8_t> disk =
        diskCharts(mesh, chartOf, count + k - 1, changedFaces);
    for (uint32_t s : regions.changed()) {
      isChanged[s] = 0;
      const uint8_t now = disk[chartOfSeed(s)];
      if (s + 1 < k) notDisks -= !isDisk[s];  // the new seed was not counted yet
      notDisks += !now;
      isDisk[s] = now;
    }
    if (k >= minPieces && notDisks == 0) {
      count += k - 1;
      return true;
    }
  }
  for (uint32_t f : regions.faces()) chartOf[f] = c;
  return false;
}

// A vertex where the faces `faces` (of one chart) meet in several fans around it: two faces of
// different fans, as indices into `faces`; nullopt when there is none.
std::optional<std::pair<uint32_t, uint32_t>> pinchedFans(const SurfaceMesh& mesh, const std::vector<uint32_t>& chartOf,
                                                         const std::vector<uint32_t>& faces) {
  if (faces.empty()) return std::nullopt;
  const uint32_t c = chartOf[faces[0]];
  std::unordered_map<uint32_t, uint32_t> localOf;
  localOf.reserve(faces.size());
  for (uint32_t i = 0; i < faces.size(); ++i) localOf.emplace(faces[i], i);
  std::vector<uint32_t> ring, firsts;
  std::vector<Halfedge> starts;
  for (uint32_t v : verticesOf(mesh, faces)) {
    fanStarts(mesh, chartOf, Vertex(v), ring, starts);
    firsts.clear();  // the first face of each of c's fans
    for (const Halfedge g : starts)
      if (chartOf[mesh.face(g).idx] == c) firsts.push_back(localOf.at(mesh.face(g).idx));
    if (firsts.size() >= 2) return std::pair{firsts[0], firsts[1]};
  }
  return std::nullopt;
}

// Makes chart c disks. A chart pinched at a vertex is halved, grown from two faces of different
// fans there (the farthest-point pieces of such a region tend to stay pinched for every k up to
// kMaxPieces); any other goes to splitIntoDisks, and where no k works there, is halved, grown from
// its first face and the face farthest from it (by index where every distance is 0). Each half
// that is not a disk gets the same again. Always ends: every half is smaller, and a triangle is a
// disk.
void makeDisks(const SurfaceMesh& mesh, std::vector<uint32_t>& chartOf, uint32_t& count, uint32_t c) {
  std::vector<std::pair<uint32_t, std::vector<uint32_t>>> todo;
  todo.emplace_back(c, facesOfChart(chartOf, c));
  while (!todo.empty()) {
    auto [q, faces] = std::move(todo.back());
    todo.pop_back();
    if (faces.size() < 2) continue;  // a triangle is a disk
    const auto pinch = pinchedFans(mesh, chartOf, faces);
    if (!pinch && splitIntoDisks(mesh, chartOf, count, q, faces)) continue;
    SeedRegions halves(mesh, faces, pinch ? pinch->first : 0);
    const uint32_t other = count++;
    std::array<std::vector<uint32_t>, 2> half;
    if ((pinch && halves.addSeed(pinch->second)) || halves.addFarthest()) {
      halves.assign(chartOf, q, other);
      half = {halves.facesOf(0), halves.facesOf(1)};
    } else {  // every centroid distance 0 (degenerate faces): halved by index
      half[0].assign(faces.begin(), faces.begin() + std::ptrdiff_t(faces.size() / 2));
      half[1].assign(faces.begin() + std::ptrdiff_t(faces.size() / 2), faces.end());
      for (uint32_t f : half[1]) chartOf[f] = other;
    }
    const std::vector<uint8_t> disk = diskCharts(mesh, chartOf, count, faces);
    if (!disk[other]) todo.emplace_back(other, std::move(half[1]));
    if (!disk[q]) todo.emplace_back(q, std::move(half[0]));
  }
}

// Per region: its area, and the aspect a of the rectangle with its isoperimetric ratio
// Q = perimeter^2 / (16 area) = (a + 1)^2 / (4 a) (1 where Q <= 1 or the area is 0). The
// perimeter counts region borders and the mesh boundary.
struct RegionShapes {
  std::vector<double> area, aspect;
};
RegionShapes regionShapes(const SurfaceMesh& mesh, const std::vector<uint32_t>& chartOf, uint32_t count) {
  RegionShapes out{std::vector<double>(count, 0.0), std::vector<double>(count, 1.0)};
  std::vector<double> perimeter(count, 0.0);
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) out.area[chartOf[f]] += mesh.faceArea(Face(f));
  for (uint32_t e = 0; e < mesh.numEdges(); ++e)
    if (isBorder(mesh, chartOf, Edge(e)))
      for (int i = 0; i < 2; ++i) {
        const Halfedge h = mesh.halfedge(Edge(e), i);
        if (!mesh.isBoundary(h)) perimeter[chartOf[mesh.face(h).idx]] += mesh.edgeLength(Edge(e));
      }
  for (uint32_t c = 0; c < count; ++c) {
    if (!(out.area[c] > 0)) continue;
    const double q = perimeter[c] * perimeter[c] / (16 * out.area[c]);
    if (q > 1) out.aspect[c] = 2 * q - 1 + 2 * std::sqrt(q * q - q);
  }
  return out;
}

// Splits each curved disk chart longer than kMaxCurvedAspect times its width into at least
// ceil(aspect / 2) farthest-point pieces (segmentCharts says why).
void splitLongCurvedCharts(const SurfaceMesh& mesh, std::vector<uint32_t>& chartOf, uint32_t& count) {
  const RegionShapes shapes = regionShapes(mesh, chartOf, count);
  const std::vector<uint8_t> planar = regionPlanes(mesh, chartOf, count).planar;
  const std::vector<uint8_t> disk = diskCharts(mesh, chartOf, count);
  const uint32_t charts = count;
  for (uint32_t c = 0; c < charts; ++c) {
    if (planar[c] || !disk[c] || !(shapes.area[c] > 0) || shapes.aspect[c] <= kMaxCurvedAspect) continue;
    splitIntoDisks(mesh, chartOf, count, c, facesOfChart(chartOf, c), uint32_t(std::min(64.0, std::ceil(shapes.aspect[c] / 2))));
  }
}


// The cut cutCharts makes in a concave run of planar region c's outer border (see there): the
// vertex in the middle of the first run that qualifies, on the first loop (by `faces`) that has
// one, and the unit border tangent there (the plane's normal); vertex kInvalid where none does.
// `seen` (per half-edge, empty or sized by the first border found) marks the border half-edges
// walked; a round's regions share it.
struct RunCut {
  uint32_t vertex = kInvalid;
  Vec3 tangent{0};
};
RunCut concaveRunMiddle(const SurfaceMesh& mesh, const std::vector<uint32_t>& chartOf, const std::vector<uint8_t>& barrier,
                        uint32_t c, const std::vector<uint32_t>& faces, const Vec3& normal, double minWidth,
                        const std::vector<uint8_t>& tried, std::vector<uint8_t>& seen) {
  const auto border = [&](Halfedge h) {  // h is in region c: is it on the region's border?
    const Halfedge o = SurfaceMesh::opposite(h);
    return barrier[SurfaceMesh::edge(h).idx] || mesh.isBoundary(o) || chartOf[mesh.face(o).idx] != c;
  };
  for (uint32_t f : faces) {
    Halfedge h0 = mesh.halfedge(Face(f));
    for (int side = 0; side < 3; ++side, h0 = mesh.next(h0)) {
      if (!border(h0)) continue;
      if (seen.empty()) seen.assign(2 * size_t(mesh.numEdges()), 0);
      if (seen[h0.idx]) continue;
      // The loop through h0, the region on its left.
      std::vector<Halfedge> loop;
      for (Halfedge h = h0; !seen[h.idx];) {
        seen[h.idx] = 1;
        loop.push_back(h);
        Halfedge g = mesh.next(h);
        for (size_t guard = 0; !border(g) && guard < 4 * size_t(mesh.numEdges()); ++guard) g = mesh.next(SurfaceMesh::opposite(g));
        h = g;
      }
      // Turn at the vertex where loop[i] ends (left positive, in the region's plane).
      const size_t m = loop.size();
      std::vector<double> turn(m);
      double total = 0;
      for (size_t i = 0; i < m; ++i) {
        const Halfedge a = loop[i], b = loop[(i + 1) % m];
        const Vec3 d0 = mesh.position(mesh.toVertex(a)) - mesh.position(mesh.fromVertex(a));
        const Vec3 d1 = mesh.position(mesh.toVertex(b)) - mesh.position(mesh.fromVertex(b));
        turn[i] = std::atan2(glm::dot(glm::cross(d0, d1), normal), glm::dot(d0, d1));
        total += turn[i];
      }
      if (!(total > std::numbers::pi)) continue;  // a hole's loop (-2 pi)
      int corners = 0;
      for (double t : turn) corners += t > std::numbers::pi / 4;
      if (corners <= 4) continue;
      const double eps = 1e-3;  // a vertex turning less is straight
      size_t start = m;  // a convex vertex: runs start after one
      for (size_t i = 0; i < m && start == m; ++i)
        if (turn[i] > eps) start = i;
      if (start == m) continue;
      for (size_t k = 1; k <= m; ++k) {
        // A run: the vertices after a convex one, up to the next convex one.
        size_t end = k;
        double concave = 0;
        while (end <= m && !(turn[(start + end) % m] > eps)) concave -= turn[(start + end) % m], ++end;
        const Vec3 first = mesh.position(mesh.toVertex(loop[(start + k - 1) % m]));
        const Vec3 last = mesh.position(mesh.toVertex(loop[(start + end) % m]));
        if (concave > kConcaveRunDeg * std::numbers::pi / 180 && glm::length(last - first) >= kConcaveMinChord * minWidth) {
          double behind = 0;
          size_t i = k;
          while (behind - turn[(start + i) % m] < 0.5 * concave) behind -= turn[(start + i) % m], ++i;
          const size_t at = (start + i) % m;
          const uint32_t v = mesh.toVertex(loop[at]).idx;
          Vec3 tangent = mesh.position(mesh.toVertex(loop[(at + 1) % m])) - mesh.position(mesh.fromVertex(loop[at]));
          tangent -= glm::dot(tangent, normal) * normal;
          if (!tried[v] && glm::length(tangent) > 0) return {v, glm::normalize(tangent)};
        }
        k = end;
      }
    }
  }
  return {};
}

}  // namespace

SurfaceMesh refineLongEdges(const SurfaceMesh& mesh, double maxLength, size_t maxFaces,
                            const std::vector<std::vector<std::pair<uint32_t, uint32_t>>*>& lists) {
  if (!(maxLength > 0)) throw Error(ErrorKind::InvalidArgument, "refineLongEdges: length " + std::to_string(maxLength) + " is not positive");
  std::vector<Vec3> points = mesh.positions();
  std::vector<Triangle> tris = mesh.triangles();
  const auto key = [](uint32_t a, uint32_t b) { return uint64_t(std::min(a, b)) << 32 | std::max(a, b); };
  std::unordered_map<uint64_t, uint32_t> faceOf;  // directed edge -> face
  std::unordered_map<uint64_t, uint32_t> midpoint;  // undirected edge -> its midpoint
  const auto directed = [](uint32_t a, uint32_t b) { return uint64_t(a) << 32 | b; };
  const auto addFace = [&](uint32_t f) {
    for (int k = 0; k < 3; ++k) faceOf[directed(tris[f][size_t(k)], tris[f][size_t((k + 1) % 3)])] = f;
  };
  for (uint32_t f = 0; f < tris.size(); ++f) addFace(f);
  const double max2 = maxLength * maxLength;
  for (bool changed = true; changed && tris.size() < maxFaces;) {
    changed = false;
    for (uint32_t f = 0; f < tris.size() && tris.size() < maxFaces; ++f) {
      int longest = -1;
      double best = max2;
      for (int k = 0; k < 3; ++k) {
        const Vec3 d = points[tris[f][size_t((k + 1) % 3)]] - points[tris[f][size_t(k)]];
        const double l2 = glm::dot(d, d);
        if (l2 > best) best = l2, longest = k;
      }
      if (longest < 0) continue;
      const uint32_t a = tris[f][size_t(longest)], b = tris[f][size_t((longest + 1) % 3)];
      const uint32_t m = uint32_t(points.size());
      points.push_back((points[a] + points[b]) * 0.5);
      midpoint[key(a, b)] = m;
      for (auto [u, v] : {std::pair(a, b), std::pair(b, a)}) {
        const auto it = faceOf.find(directed(u, v));
        if (it == faceOf.end()) continue;
        const uint32_t g = it->second;
        faceOf.erase(it);
        uint32_t c = kInvalid;
        for (int k = 0; k < 3; ++k)
          if (tris[g][size_t(k)] == u && tris[g][size_t((k + 1) % 3)] == v) c = tris[g][size_t((k + 2) % 3)];
        faceOf.erase(directed(v, c));
        faceOf.erase(directed(c, u));
        tris[g] = {u, m, c};
        tris.push_back({m, v, c});
        addFace(g);
        addFace(uint32_t(tris.size() - 1));
      }
      changed = true;
    }
  }
  for (std::vector<std::pair<uint32_t, uint32_t>>* edges : lists) {
    std::vector<std::pair<uint32_t, uint32_t>> out, todo(edges->rbegin(), edges->rend());
    while (!todo.empty()) {
      const auto [a, b] = todo.back();
      todo.pop_back();
      const auto it = midpoint.find(key(a, b));
      if (it == midpoint.end()) {
        out.push_back({a, b});
      } else {
        todo.push_back({it->second, b});
        todo.push_back({a, it->second});
      }
    }
    *edges = std::move(out);
  }
  return SurfaceMesh::build(std::move(points), tris, "<refined>");
}

PlanarCuts cutCharts(const SurfaceMesh& input, double sharpAngleDeg, size_t maxCuts, double minWidth,
                     std::vector<std::pair<uint32_t, uint32_t>>* edges, bool curved) {
  PlanarCuts out;
  std::vector<Vec3> points = input.positions();
  std::vector<Triangle> tris = input.triangles();
  std::vector<std::pair<uint32_t, uint32_t>> userEdges = edges ? *edges : std::vector<std::pair<uint32_t, uint32_t>>{};
  std::unordered_map<uint64_t, uint32_t> midpoint;  // undirected edge -> the vertex that split it
  const auto key = [](uint32_t a, uint32_t b) { return uint64_t(std::min(a, b)) << 32 | std::max(a, b); };
  const auto directed = [](uint32_t a, uint32_t b) { return uint64_t(a) << 32 | b; };
  SurfaceMesh mesh = input;
  std::vector<uint8_t> tried(points.size(), 0);  // vertices whose cut added no border
  std::set<uint32_t> triedRegion;                 // curved regions (by first face) whose cut added none
  const auto featuresOf = [&](const SurfaceMesh& m) {
    FeatureOptions fo;
    fo.sharpAngleDeg = sharpAngleDeg;
    fo.userEdges = userEdges;
    return detectFeatures(m, fo);
  };
  Features initial = featuresOf(mesh);  // also the first round's: its mesh is the input
  {
    const std::vector<std::pair<uint32_t, uint32_t>> extensions =
        curved ? creaseExtensions(mesh, barrierEdges(mesh, initial, {}), kExtendMinLength * minWidth)
               : std::vector<std::pair<uint32_t, uint32_t>>{};
    out.borders = planarPatchBorders(mesh, barrierEdges(mesh, initial, extensions), kPatchWidth * minWidth);
    out.borders.insert(out.borders.end(), extensions.begin(), extensions.end());
  }
  for (bool cut = true, first = true; cut && out.cuts < maxCuts; first = false) {
    cut = false;
    const Features features = first ? std::move(initial) : featuresOf(mesh);
    const std::vector<uint8_t> barrier = barrierEdges(mesh, features, out.borders);
    uint32_t count = 0;
    const std::vector<uint32_t> chartOf = floodRegions(mesh, barrier, count);
    const std::vector<uint8_t> disk = diskCharts(mesh, chartOf, count);
    // Per region: planar?, its normal, and its most reflex border vertex.
    const auto [planar, normal] = regionPlanes(mesh, chartOf, count);
    std::vector<std::pair<double, uint32_t>> best(count, {0.0, kInvalid});  // (angle, vertex)
    std::vector<Halfedge> bestEdge(count);
    for (uint32_t v = 0; v < mesh.numVertices(); ++v) {
      // Sum of the face angles at v per region; v must be on that region's border.
      std::vector<std::pair<uint32_t, double>> sums;
      std::vector<uint32_t> onBorder;
      for (const Halfedge g : mesh.outgoing(Vertex(v))) {
        if (!mesh.isBoundary(g)) {
          const uint32_t c = chartOf[mesh.face(g).idx];
          const double a = cornerAngle(mesh.position(Vertex(v)), mesh.position(mesh.toVertex(g)),
                                       mesh.position(mesh.fromVertex(mesh.prev(g))));
          auto it = std::find_if(sums.begin(), sums.end(), [&](auto& x) { return x.first == c; });
          if (it == sums.end()) sums.push_back({c, a});
          else it->second += a;
          const Halfedge o = SurfaceMesh::opposite(g);
          if (barrier[SurfaceMesh::edge(g).idx] || mesh.isBoundary(o) || chartOf[mesh.face(o).idx] != c)
            onBorder.push_back(c);
        }
      }
      for (auto [c, a] : sums) {
        if (!planar[c] || std::find(onBorder.begin(), onBorder.end(), c) == onBorder.end()) continue;
        const double over = a - std::numbers::pi;
        const double need = std::max(30.0, sharpAngleDeg) * std::numbers::pi / 180.0;
        if (over > need && over > best[c].first + 1e-12 && !tried[v]) best[c] = {over, v};
      }
    }
    // The cut: the first region's plane, through its vertex along its longer border edge.
    struct Plane {
      uint32_t region, vertex;
      Vec3 point, normal;
      uint32_t firstFace = kInvalid;  // a curved region's cut: its first face, not tried again
    };
    std::vector<Plane> planes;
    for (uint32_t c = 0; c < count && planes.empty(); ++c) {
      const uint32_t v = best[c].second;
      if (v == kInvalid) continue;
      Vec3 dir(0);
      double longest = 0;
      for (const Halfedge g : mesh.outgoing(Vertex(v))) {
        // A border edge of region c at v: one of its sides is c, the other is not (or is a barrier).
        const Halfedge o = SurfaceMesh::opposite(g);
        const bool left = !mesh.isBoundary(g) && chartOf[mesh.face(g).idx] == c;
        const bool right = !mesh.isBoundary(o) && chartOf[mesh.face(o).idx] == c;
        if ((left || right) && (left != right || barrier[SurfaceMesh::edge(g).idx])) {
          const Vec3 d = mesh.position(Vertex(v)) - mesh.position(mesh.toVertex(g));
          if (glm::length(d) > longest) longest = glm::length(d), dir = d / glm::length(d);
        }
      }
      const Vec3 n = glm::cross(dir, normal[c]);
      if (!(glm::length(n) > 0.5)) {
        tried[v] = 1;
        continue;
      }
      planes.push_back({c, v, mesh.position(Vertex(v)), glm::normalize(n)});
    }
    // No reflex corner left: a region with holes is cut through its largest hole. A planar one
    // across its principal axis (the grid of a region with a hole, split into farthest-point
    // pieces with jagged borders, folds around the hole); a curved one with two border loops (a
    // tube: a cylinder's wall, a ring) by the plane through the hole's centre whose normal is the
    // region's middle principal axis, which holds the tube's axis and so opens it lengthwise.
    std::vector<std::vector<uint32_t>> regionFaces;
    const auto facesOf = [&](uint32_t c) -> const std::vector<uint32_t>& {
      if (regionFaces.empty()) {  // once a round: each region's faces, in order
        regionFaces.resize(count);
        for (uint32_t f = 0; f < mesh.numFaces(); ++f) regionFaces[chartOf[f]].push_back(f);
      }
      return regionFaces[c];
    };
    std::vector<std::vector<std::pair<uint32_t, uint32_t>>> regionBorders;
    const auto borderEdgesOf = [&](uint32_t c) -> const std::vector<std::pair<uint32_t, uint32_t>>& {
      if (regionBorders.empty()) {  // once a round: each region's border edges (region on one side), in order
        regionBorders.resize(count);
        for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
          const Halfedge h0 = mesh.halfedge(Edge(e), 0), h1 = mesh.halfedge(Edge(e), 1);
          const uint32_t c0 = mesh.isBoundary(h0) ? kInvalid : chartOf[mesh.face(h0).idx];
          const uint32_t c1 = mesh.isBoundary(h1) ? kInvalid : chartOf[mesh.face(h1).idx];
          if (c0 == c1) continue;
          for (uint32_t r : {c0, c1})
            if (r != kInvalid) regionBorders[r].push_back({mesh.toVertex(h0).idx, mesh.toVertex(h1).idx});
        }
      }
      return regionBorders[c];
    };
    const auto verticesOf = [&](uint32_t c, Vec3& mean) {
      std::vector<uint32_t> verts;
      for (uint32_t f : facesOf(c))
        for (Vertex v : mesh.vertices(Face(f))) verts.push_back(v.idx);
      std::sort(verts.begin(), verts.end());
      verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
      std::vector<Vec3> at;
      mean = Vec3(0);
      for (uint32_t v : verts) at.push_back(mesh.position(Vertex(v))), mean += at.back();
      mean /= double(verts.size());
      return at;
    };
    // No reflex corner left: a planar region whose outer border has more than 4 corners (turns
    // over 45 degrees) and turns concavely by more than kConcaveRunDeg along a run of vertices
    // that never turns convexly (a round notch, a filleted inner corner, a slot's end, a half
    // hole left by a hole cut: no one vertex is reflex enough) is cut at the run's middle (where
    // half its turning is behind), across the border there. The square image puts such a run and
    // the corners beside it on one straight side, and its grid folds beside the run (the angle
    // block's face with a half hole: flipped share 6e-3 at 129^2). With 4 corners (half a ring:
    // the run faces a convex side that bends with it) the square maps it well. Only runs at least
    // kConcaveMinChord spacings wide (between the convex vertices around it; straight vertices
    // inside count as the run's) on regions of kConcaveMinArea square spacings: small notches
    // cost more border samples than their folds cost. Like the other planes, this one splits
    // every face of the region it crosses.
    const std::vector<double> regionArea = regionShapes(mesh, chartOf, count).area;
    std::vector<uint8_t> seen;  // border half-edges walked (each is one region's)
    for (uint32_t c = 0; c < count && planes.empty(); ++c) {
      if (!planar[c] || regionArea[c] < kConcaveMinArea * minWidth * minWidth) continue;
      const RunCut run = concaveRunMiddle(mesh, chartOf, barrier, c, facesOf(c), normal[c], minWidth, tried, seen);
      if (run.vertex != kInvalid) planes.push_back({c, run.vertex, mesh.position(Vertex(run.vertex)), run.tangent});
    }
    for (uint32_t c = 0; c < count && planes.empty(); ++c) {
      if (disk[c] || (!planar[c] && (!curved || triedRegion.count(facesOf(c).front())))) continue;
      // The region's border edges, grouped into loops by shared vertices (union-find).
      const std::vector<std::pair<uint32_t, uint32_t>>& edges = borderEdgesOf(c);
      std::unordered_map<uint32_t, uint32_t> parent;
      const auto find = [&](uint32_t v) {
        while (parent[v] != v) v = parent[v] = parent[parent[v]];
        return v;
      };
      for (auto [a, b] : edges) {
        parent.try_emplace(a, a), parent.try_emplace(b, b);
        const uint32_t ra = find(a), rb = find(b);
        if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
      }
      std::map<uint32_t, std::pair<double, Vec3>> loops;  // root -> (length, sum of edge midpoints x length)
      std::map<uint32_t, std::pair<Vec3, Vec3>> extent;
      for (auto [a, b] : edges) {
        const Vec3 pa = mesh.position(Vertex(a)), pb = mesh.position(Vertex(b));
        const double l = glm::length(pb - pa);
        auto& loop = loops[find(a)];
        loop.first += l, loop.second += 0.5 * l * (pa + pb);
        auto [it, fresh] = extent.try_emplace(find(a), glm::min(pa, pb), glm::max(pa, pb));
        if (!fresh) it->second = {glm::min(it->second.first, glm::min(pa, pb)), glm::max(it->second.second, glm::max(pa, pb))};
      }
      if (loops.size() < 2) continue;
      uint32_t outer = loops.begin()->first;
      for (const auto& [root, box] : extent)
        if (glm::length(box.second - box.first) > glm::length(extent[outer].second - extent[outer].first)) outer = root;
      // The largest hole; of holes as large (within 1e-3), the one nearest the outer border's
      // centroid (equal holes in a row or grid: the cut then halves the region).
      const auto centerOf = [&](uint32_t root) { return loops[root].second / loops[root].first; };
      const Vec3 middle = centerOf(outer);
      uint32_t hole = kInvalid;
      for (const auto& [root, loop] : loops) {
        if (root == outer) continue;
        if (hole == kInvalid || loop.first > (1 + 1e-3) * loops[hole].first ||
            (loop.first >= (1 - 1e-3) * loops[hole].first &&
             glm::length(centerOf(root) - middle) < glm::length(centerOf(hole) - middle)))
          hole = root;
      }
      const Vec3 center = centerOf(hole);
      if (!planar[c]) {
        if (loops.size() > 2) continue;  // a tube has two
        Vec3 mean;
        const std::vector<Vec3> at = verticesOf(c, mean);
        planes.push_back({c, kInvalid, center, principalAxes(at, mean)[1]});
        planes.back().firstFace = facesOf(c).front();
        continue;
      }
      // Across the principal axis of the region's border in its plane.
      std::vector<Vec3> ends;
      Vec3 mean(0);
      for (auto [a, b] : edges) {
        const Vec3 pa = mesh.position(Vertex(a)), pb = mesh.position(Vertex(b));
        ends.push_back(pa), ends.push_back(pb), mean += pa + pb;
      }
      const Vec3 major = rectangleAxis(ends, normal[c]);
      // Or through more hole centres: of the lines through the hole's centre and another's within
      // 40 degrees of that cut, the one through the most centres (within 1% of the hole's radius),
      // then the nearest to it. A row or grid of holes (a perforated plate, a tray) is then cut
      // through every centre on the line, not across the next holes off-centre.
      const Vec3 across = glm::cross(normal[c], major);
      const double tolerance = 0.01 * loops[hole].first / (2 * std::numbers::pi);
      Vec3 cutNormal = major;
      std::pair<int, double> bestLine{1, std::cos(40 * std::numbers::pi / 180)};
      for (const auto& [root, loop] : loops) {
        if (root == outer || root == hole) continue;
        Vec3 d = centerOf(root) - center;
        d -= glm::dot(d, normal[c]) * normal[c];
        if (!(glm::length(d) > tolerance)) continue;
        d = glm::normalize(d);
        const Vec3 side = glm::normalize(glm::cross(d, normal[c]));
        int through = 0;
        for (const auto& [other, l] : loops)
          through += other != outer && std::abs(glm::dot(centerOf(other) - center, side)) <= tolerance;
        const std::pair<int, double> line{through, std::abs(glm::dot(d, across))};
        if (line.second > std::cos(40 * std::numbers::pi / 180) && line > bestLine) bestLine = line, cutNormal = side;
      }
      planes.push_back({c, kInvalid, center, cutNormal});
    }
    // No reflex corner left: a planar region longer than twice its width is cut in the middle,
    // across its longest extent (a square image would sample it anisotropically and fold).
    for (uint32_t c = 0; c < count && planes.empty(); ++c) {
      if (!planar[c]) continue;
      // Extents in the region's plane along the principal axes of its vertices.
      Vec3 mean;
      const std::vector<Vec3> at = verticesOf(c, mean);
      const Vec3 major = principalAxis(at, mean, normal[c]);
      const Vec3 minor = glm::cross(normal[c], major);
      double lo0 = std::numeric_limits<double>::max(), hi0 = -lo0, lo1 = lo0, hi1 = -lo0;
      for (const Vec3& p : at) {
        const Vec3 d = p - mean;
        lo0 = std::min(lo0, glm::dot(d, major)), hi0 = std::max(hi0, glm::dot(d, major));
        lo1 = std::min(lo1, glm::dot(d, minor)), hi1 = std::max(hi1, glm::dot(d, minor));
      }
      if (!(hi0 - lo0 > 2 * (hi1 - lo1)) || !(hi1 - lo1 >= minWidth)) continue;
      planes.push_back({c, kInvalid, mean + 0.5 * (lo0 + hi0) * major, major});
    }
    // Last, a curved disk region longer than kCurvedCutAspect times its width (from the
    // isoperimetric ratio, as splitLongCurvedCharts reads it) and at least minWidth wide is cut
    // in the middle across its principal axis: a half cylinder, a fillet strip. Straight cuts
    // give short chart borders where farthest-point pieces had long jagged ones, which cost
    // samples (a chart's n follows its perimeter) and folded.
    if (curved && planes.empty()) {
      const RegionShapes shapes = regionShapes(mesh, chartOf, count);
      for (uint32_t c = 0; c < count && planes.empty(); ++c) {
        if (planar[c] || !disk[c] || !(shapes.area[c] > 0) || triedRegion.count(facesOf(c).front())) continue;
        const double aspect = shapes.aspect[c];
        if (aspect <= kCurvedCutAspect || std::sqrt(shapes.area[c] / aspect) < minWidth) continue;
        Vec3 mean;
        const std::vector<Vec3> at = verticesOf(c, mean);
        const Vec3 major = principalAxes(at, mean)[0];
        double lo = std::numeric_limits<double>::max(), hi = -lo;
        for (const Vec3& p : at) lo = std::min(lo, glm::dot(p - mean, major)), hi = std::max(hi, glm::dot(p - mean, major));
        planes.push_back({c, kInvalid, mean + 0.5 * (lo + hi) * major, major});
        planes.back().firstFace = facesOf(c).front();
      }
    }
    if (planes.empty()) break;
    // Split: every edge of a region's face that the plane crosses, at the crossing (conforming:
    // both faces of the edge). Vertices within 1e-6 of the region's size count as on the plane.
    for (const Plane& pl : planes) {
      Vec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
      std::vector<uint32_t> faces;
      for (uint32_t f = 0; f < tris.size() && f < chartOf.size(); ++f)
        if (chartOf[f] == pl.region) {
          faces.push_back(f);
          for (uint32_t v : tris[f]) lo = glm::min(lo, points[v]), hi = glm::max(hi, points[v]);
        }
      const double eps = 1e-6 * glm::length(hi - lo);
      const auto side = [&](uint32_t v) {
        const double d = glm::dot(points[v] - pl.point, pl.normal);
        return std::abs(d) <= eps ? 0.0 : d;
      };
      if (pl.firstFace != kInvalid) {
        // A curved region's plane must cross its faces, not run along them (the plane of a flat
        // face beside the fillet would cut the face's noise).
        double along = 0, crossed = 0;
        for (uint32_t f : faces) {
          double lo2 = 0, hi2 = 0;
          int on = 0;
          for (uint32_t v : tris[f]) lo2 = std::min(lo2, side(v)), hi2 = std::max(hi2, side(v)), on += side(v) == 0;
          if (!(lo2 < 0 && hi2 > 0) && on != 2) continue;  // crossed, or an edge on the plane
          const double a = mesh.faceArea(Face(f));
          crossed += a, along += a * std::abs(glm::dot(mesh.faceNormal(Face(f)), pl.normal));
        }
        if (!(crossed > 0) || along > kMaxAlong * crossed) {
          triedRegion.insert(pl.firstFace);
          cut = true;
          break;
        }
      }
      std::unordered_map<uint64_t, uint32_t> faceOf;
      for (uint32_t f = 0; f < tris.size(); ++f)
        for (int k = 0; k < 3; ++k) faceOf[directed(tris[f][size_t(k)], tris[f][size_t((k + 1) % 3)])] = f;
      std::vector<uint8_t> inRegion(tris.size(), 0);
      for (uint32_t f : faces) inRegion[f] = 1;
      std::vector<std::pair<uint32_t, uint32_t>> crossing;
      for (uint32_t f : faces)
        for (int k = 0; k < 3; ++k) {
          const uint32_t a = tris[f][size_t(k)], b = tris[f][size_t((k + 1) % 3)];
          if (a < b || !faceOf.count(directed(b, a)) || !inRegion[faceOf[directed(b, a)]])
            if (side(a) * side(b) < 0) crossing.push_back({a, b});
        }
      std::vector<uint8_t> onPlane(points.size(), 0);
      for (uint32_t f : faces)
        for (uint32_t v : tris[f]) onPlane[v] = side(v) == 0;
      for (auto [a, b] : crossing) {
        const double da = side(a), db = side(b);
        const uint32_t m = uint32_t(points.size());
        points.push_back(points[a] + (da / (da - db)) * (points[b] - points[a]));
        onPlane.push_back(1);
        midpoint[key(a, b)] = m;
        for (auto [u, v] : {std::pair(a, b), std::pair(b, a)}) {
          const auto it = faceOf.find(directed(u, v));
          if (it == faceOf.end()) continue;
          const uint32_t g = it->second;
          uint32_t c = kInvalid;
          for (int k = 0; k < 3; ++k)
            if (tris[g][size_t(k)] == u && tris[g][size_t((k + 1) % 3)] == v) c = tris[g][size_t((k + 2) % 3)];
          faceOf.erase(it);
          tris[g] = {u, m, c};
          tris.push_back({m, v, c});
          inRegion.push_back(inRegion[g]);
          const uint32_t h = uint32_t(tris.size() - 1);
          faceOf[directed(u, m)] = g, faceOf[directed(m, c)] = g, faceOf[directed(c, u)] = g;
          faceOf[directed(m, v)] = h, faceOf[directed(v, c)] = h, faceOf[directed(c, m)] = h;
        }
      }
      // The new borders: region edges with both ends on the plane.
      const size_t before = out.borders.size();
      for (uint32_t f = 0; f < tris.size(); ++f) {
        if (!inRegion[f]) continue;
        for (int k = 0; k < 3; ++k) {
          const uint32_t a = tris[f][size_t(k)], b = tris[f][size_t((k + 1) % 3)];
          if (a < b && onPlane[a] && onPlane[b]) out.borders.push_back({a, b});
        }
      }
      // An edge on the plane that was a border already adds nothing: do not try this vertex again.
      bool added = false;
      for (size_t i = before; i < out.borders.size() && !added; ++i) {
        const auto [a, b] = out.borders[i];
        const bool known = a < mesh.numVertices() && b < mesh.numVertices() && [&] {
          const Halfedge h = mesh.findHalfedge(Vertex(a), Vertex(b));
          return h.valid() && barrier[SurfaceMesh::edge(h).idx];
        }();
        added = !known;
      }
      if (!added && pl.vertex != kInvalid) tried[pl.vertex] = 1;
      if (!added && pl.firstFace != kInvalid) {
        triedRegion.insert(pl.firstFace);
        cut = true;
        break;
      }
      if (!added && pl.vertex == kInvalid) {  // nothing to split: stop here rather than loop
        cut = false;
        break;
      }
      tried.resize(points.size(), 0);
      ++out.cuts;
      cut = true;
      break;  // one plane a round: the regions are found again on the split mesh
    }
    std::sort(out.borders.begin(), out.borders.end());
    out.borders.erase(std::unique(out.borders.begin(), out.borders.end()), out.borders.end());
    // Borders that were split by this round's plane: replaced by their halves.
    std::vector<std::pair<uint32_t, uint32_t>> mapped;
    for (auto [a, b] : out.borders) {
      const auto it = midpoint.find(key(a, b));
      if (it == midpoint.end()) mapped.push_back({a, b});
      else mapped.push_back({std::min(a, it->second), std::max(a, it->second)}), mapped.push_back({std::min(it->second, b), std::max(it->second, b)});
    }
    out.borders = std::move(mapped);
    std::vector<std::pair<uint32_t, uint32_t>> mappedUser;
    for (auto [a, b] : userEdges) {
      const auto it = midpoint.find(key(a, b));
      if (it == midpoint.end()) mappedUser.push_back({a, b});
      else mappedUser.push_back({a, it->second}), mappedUser.push_back({it->second, b});
    }
    userEdges = std::move(mappedUser);
    midpoint.clear();
    mesh = SurfaceMesh::build(points, tris, "<planar cuts>");
  }
  if (edges) *edges = std::move(userEdges);
  out.mesh = std::move(mesh);
  return out;
}

ChartSet segmentCharts(const SurfaceMesh& mesh, const Features& features, const std::vector<uint8_t>& extraNodes,
                       bool splitToDisks, const std::vector<std::pair<uint32_t, uint32_t>>& borders) {
  checkFeaturesMatch(mesh, features, "segmentCharts");
  if (!extraNodes.empty() && extraNodes.size() != mesh.numVertices())
    throw Error(ErrorKind::InvalidArgument, "segmentCharts: " + std::to_string(extraNodes.size()) + " node flags for " +
                                                std::to_string(mesh.numVertices()) + " vertices");
  ChartSet out;
  const std::vector<uint8_t> barrier = barrierEdges(mesh, features, borders);
  out.chartOf = floodRegions(mesh, barrier, out.count);
  if (splitToDisks) {
    const std::vector<uint8_t> disk = diskCharts(mesh, out.chartOf, out.count);
    const uint32_t regions = out.count;
    for (uint32_t c = 0; c < regions; ++c)
      if (!disk[c]) makeDisks(mesh, out.chartOf, out.count, c);
    splitLongCurvedCharts(mesh, out.chartOf, out.count);
  }
  return chartSetOf(mesh, features, std::move(out.chartOf), out.count, extraNodes);
}

ChartSet chartSetOf(const SurfaceMesh& mesh, const Features& features, std::vector<uint32_t> chartOf, uint32_t count,
                    const std::vector<uint8_t>& extraNodes) {
  checkFeaturesMatch(mesh, features, "chartSetOf");
  if (chartOf.size() != mesh.numFaces())
    throw Error(ErrorKind::InvalidArgument, "chartSetOf: " + std::to_string(chartOf.size()) + " chart labels for " +
                                                std::to_string(mesh.numFaces()) + " faces");
  if (!extraNodes.empty() && extraNodes.size() != mesh.numVertices())
    throw Error(ErrorKind::InvalidArgument, "chartSetOf: " + std::to_string(extraNodes.size()) + " node flags for " +
                                                std::to_string(mesh.numVertices()) + " vertices");
  for (uint32_t c : chartOf)
    if (c >= count) throw Error(ErrorKind::InvalidArgument, "chartSetOf: chart label " + std::to_string(c) + " is not below " + std::to_string(count));
  ChartSet out;
  out.chartOf = std::move(chartOf);
  out.count = count;
  const size_t F = mesh.numFaces(), V = mesh.numVertices();
  out.area.assign(out.count, 0.0);
  for (uint32_t f = 0; f < F; ++f) out.area[out.chartOf[f]] += mesh.faceArea(Face(f));

  // Nodes: border valence != 2, or a corner on the border.
  std::vector<uint32_t> valence(V, 0);
  std::vector<uint8_t> border(mesh.numEdges(), 0);
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (!isBorder(mesh, out.chartOf, Edge(e))) continue;
    border[e] = 1;
    for (int i = 0; i < 2; ++i) ++valence[mesh.toVertex(mesh.halfedge(Edge(e), i)).idx];
  }
  out.node.assign(V, 0);
  for (uint32_t v = 0; v < V; ++v)
    if (valence[v] > 0 && (valence[v] != 2 || features.isCorner[v] || (!extraNodes.empty() && extraNodes[v])))
      out.node[v] = 1;

  // Walks a path from node v along the border half-edge h (whose face is the path's left).
  std::vector<uint8_t> visited(mesh.numEdges(), 0);
  auto walk = [&](Halfedge h) {
    ChartPath p;
    p.left = out.chartOf[mesh.face(h).idx];
    p.vertices.push_back(mesh.fromVertex(h).idx);
    for (;;) {
      visited[SurfaceMesh::edge(h).idx] = 1;
      const Vertex w = mesh.toVertex(h);
      p.vertices.push_back(w.idx);
      p.length += mesh.edgeLength(SurfaceMesh::edge(h));
      const Halfedge o = SurfaceMesh::opposite(h);
      if (!mesh.isBoundary(o)) p.right = out.chartOf[mesh.face(o).idx];
      if (out.node[w.idx]) break;
      // The other border edge at w, taken with the left chart's face on its left.
      Halfedge nextH;
      for (const Halfedge g : mesh.outgoing(w)) {
        const Edge e = SurfaceMesh::edge(g);
        if (border[e.idx] && e != SurfaceMesh::edge(h) && !mesh.isBoundary(g) && out.chartOf[mesh.face(g).idx] == p.left)
          nextH = g;
      }
      if (!nextH.valid() || visited[SurfaceMesh::edge(nextH).idx])
        throw Error(ErrorKind::Topology, "segmentCharts: the border of chart " + std::to_string(p.left) +
                                             " does not continue at vertex " + std::to_string(w.idx));
      h = nextH;
    }
    std::vector<double> cum{0.0};
    for (size_t i = 0; i + 1 < p.vertices.size(); ++i)
      cum.push_back(cum.back() + glm::length(mesh.position(Vertex(p.vertices[i + 1])) - mesh.position(Vertex(p.vertices[i]))));
    for (size_t i = 0; i < p.vertices.size(); ++i)
      p.fraction.push_back(i + 1 == p.vertices.size() ? 1.0
                           : cum.back() > 0            ? cum[i] / cum.back()
                                                       : double(i) / double(p.vertices.size() - 1));
    // The turns at inner vertices (the ends, a loop's node too, are samples: no chord spans them).
    for (size_t i = 1; i + 1 < p.vertices.size(); ++i) {
      const Vec3 a = mesh.position(Vertex(p.vertices[i - 1])), b = mesh.position(Vertex(p.vertices[i])),
                 c = mesh.position(Vertex(p.vertices[i + 1]));
      p.turning += std::atan2(glm::length(glm::cross(b - a, c - b)), glm::dot(b - a, c - b));
    }
    out.paths.push_back(std::move(p));
  };
  // From every node, each unvisited border edge, in the direction with a face on the left.
  auto walkFrom = [&](uint32_t v) {
    std::vector<Halfedge> outgoing;
    for (const Halfedge g : mesh.outgoing(Vertex(v))) {
      outgoing.push_back(g);
    }
    for (Halfedge h : outgoing) {
      const Edge e = SurfaceMesh::edge(h);
      if (!border[e.idx] || visited[e.idx]) continue;
      if (mesh.isBoundary(h)) continue;  // walked from its other end, or the loop's other way
      walk(h);
    }
  };
  for (uint32_t v = 0; v < V; ++v)
    if (out.node[v]) walkFrom(v);
  // Closed loops without a node: their lowest vertex becomes one.
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (!border[e] || visited[e]) continue;
    uint32_t lowest = kInvalid;
    std::vector<uint32_t> todo{mesh.toVertex(mesh.halfedge(Edge(e), 0)).idx};
    std::vector<uint8_t> seen(V, 0);
    while (!todo.empty()) {  // the loop's vertices (border valence 2 everywhere on it)
      const uint32_t v = todo.back();
      todo.pop_back();
      if (seen[v]) continue;
      seen[v] = 1;
      lowest = std::min(lowest, v);
      for (const Halfedge g : mesh.outgoing(Vertex(v))) {
        if (border[SurfaceMesh::edge(g).idx] && !visited[SurfaceMesh::edge(g).idx]) todo.push_back(mesh.toVertex(g).idx);
      }
    }
    out.node[lowest] = 1;
    walkFrom(lowest);
    if (!visited[e])
      throw Error(ErrorKind::Topology, "segmentCharts: the border loop through vertex " + std::to_string(lowest) +
                                           " could not be walked");
  }
  std::sort(out.paths.begin(), out.paths.end(), [](const ChartPath& a, const ChartPath& b) {
    return a.vertices[0] != b.vertices[0] ? a.vertices[0] < b.vertices[0] : a.vertices[1] < b.vertices[1];
  });

  out.disk = diskCharts(mesh, out.chartOf, out.count);
  out.crease = features.sharp;
  return out;
}

std::vector<uint8_t> innerCreaseNodes(const SurfaceMesh& mesh, const std::vector<uint8_t>& sharp,
                                      const std::vector<uint32_t>& chartOf) {
  if (sharp.size() != mesh.numEdges() || chartOf.size() != mesh.numFaces())
    throw Error(ErrorKind::InvalidArgument, "innerCreaseNodes: the sharp edges or charts are not of this mesh");
  std::vector<uint8_t> onBorder(mesh.numVertices(), 0), nodes(mesh.numVertices(), 0);
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (!isBorder(mesh, chartOf, Edge(e))) continue;
    const Halfedge h = mesh.halfedge(Edge(e), 0);
    onBorder[mesh.fromVertex(h).idx] = onBorder[mesh.toVertex(h).idx] = 1;
  }
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (!sharp[e] || isBorder(mesh, chartOf, Edge(e))) continue;
    const Halfedge h = mesh.halfedge(Edge(e), 0);
    for (const Vertex v : {mesh.fromVertex(h), mesh.toVertex(h)})
      if (onBorder[v.idx]) nodes[v.idx] = 1;
  }
  return nodes;
}

namespace {

// The chart set of new labels (mergeCharts' rounds, splitCharts): a border vertex where an edge of
// `inner` (features.sharp when empty) inside a chart ends is a node, and creases inside a chart
// are not borders.
ChartSet relabelledSet(const SurfaceMesh& mesh, const Features& features, std::vector<uint32_t> chartOf, uint32_t count,
                       const std::vector<uint8_t>& inner) {
  const std::vector<uint8_t> nodes = innerCreaseNodes(mesh, inner.empty() ? features.sharp : inner, chartOf);
  ChartSet next = chartSetOf(mesh, features, std::move(chartOf), count, nodes);
  for (uint32_t e = 0; e < mesh.numEdges(); ++e)
    if (next.crease[e] && !isBorder(mesh, next.chartOf, Edge(e))) next.crease[e] = 0;
  return next;
}

}  // namespace

size_t mergeCharts(const SurfaceMesh& mesh, const Features& features, ChartSet& charts,
                   const std::function<bool(ChartSet&)>& fits, const std::function<bool(const ChartSet&, uint32_t)>& candidate,
                   const std::vector<uint8_t>& inner) {
  checkFeaturesMatch(mesh, features, "mergeCharts");
  if (charts.chartOf.size() != mesh.numFaces() || charts.area.size() != charts.count ||
      (!inner.empty() && inner.size() != mesh.numEdges()))
    throw Error(ErrorKind::InvalidArgument, "mergeCharts: the charts or sharp edges are not of this mesh");
  for (uint32_t c : charts.chartOf)
    if (c >= charts.count) throw Error(ErrorKind::InvalidArgument, "mergeCharts: chart label " + std::to_string(c) + " is not below " + std::to_string(charts.count));
  for (const ChartPath& p : charts.paths)
    if (p.left >= charts.count || (p.right != kInvalid && p.right >= charts.count))
      throw Error(ErrorKind::InvalidArgument, "mergeCharts: a border path names a chart that is not there");
  size_t merges = 0;
  while (!fits(charts)) {
    const uint32_t K = charts.count;
    const std::vector<uint32_t> perimeter = chartPerimeters(charts);
    // Shared border between two charts: spacings, then 3-D length.
    std::map<std::pair<uint32_t, uint32_t>, std::pair<uint32_t, double>> shared;
    for (const ChartPath& p : charts.paths) {
      if (p.right == kInvalid || p.right == p.left) continue;
      auto& s = shared[{std::min(p.left, p.right), std::max(p.left, p.right)}];
      s.first += p.spacings;
      s.second += p.length;
    }
    std::vector<std::vector<std::pair<uint32_t, std::pair<uint32_t, double>>>> neighbours(K);
    for (const auto& [key, s] : shared) {
      neighbours[key.first].push_back({key.second, s});
      neighbours[key.second].push_back({key.first, s});
    }
    // Samples per unit area, most first: the charts whose smallest image costs the most for
    // what they hold.
    std::vector<uint32_t> order(K);
    std::vector<double> density(K);
    for (uint32_t c = 0; c < K; ++c) {
      const double n = double(perimeter[c]) / 4.0 + 1.0;
      density[c] = n * n / std::max(charts.area[c], 1e-300);
      order[c] = c;
    }
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return density[a] > density[b]; });
    std::vector<std::vector<uint32_t>> facesOf(K);
    for (uint32_t f = 0; f < charts.chartOf.size(); ++f) facesOf[charts.chartOf[f]].push_back(f);
    // A round merges disjoint pairs (each independent of the others), at most 1/16 of the charts
    // so that it stops close to where `fits` starts to hold.
    const size_t most = std::max<size_t>(1, K / 16);
    std::vector<uint32_t> chartOf = charts.chartOf;  // `charts` stays as it was until the round is done
    std::vector<uint8_t> touched(K, 0);
    std::vector<uint32_t> faces;
    size_t round = 0;
    for (uint32_t c : order) {
      if (round == most) break;
      if (touched[c] || (candidate && !candidate(charts, c))) continue;
      auto& near = neighbours[c];
      std::stable_sort(near.begin(), near.end(), [](const auto& a, const auto& b) {
        return a.second.first != b.second.first ? a.second.first > b.second.first : a.second.second > b.second.second;
      });
      for (const auto& [d, s] : near) {
        if (touched[d]) continue;
        // The union of c and d, labelled c, must be a disk.
        faces = facesOf[c];
        faces.insert(faces.end(), facesOf[d].begin(), facesOf[d].end());
        for (uint32_t f : facesOf[d]) chartOf[f] = c;
        if (diskCharts(mesh, chartOf, K, faces)[c]) {
          touched[c] = touched[d] = 1;
          ++round;
          break;
        }
        for (uint32_t f : facesOf[d]) chartOf[f] = d;
      }
    }
    if (round == 0) break;
    merges += round;
    // Renumbered by first face, as floodRegions numbers regions.
    std::vector<uint32_t> label(K, kInvalid), relabelled = std::move(chartOf);
    uint32_t count = 0;
    for (uint32_t& l : relabelled) {
      if (label[l] == kInvalid) label[l] = count++;
      l = label[l];
    }
    charts = relabelledSet(mesh, features, std::move(relabelled), count, inner);
  }
  return merges;
}

ChartSet splitCharts(const SurfaceMesh& mesh, const Features& features, const ChartSet& charts,
                     const std::vector<uint32_t>& which, const std::vector<uint8_t>& inner) {
  checkFeaturesMatch(mesh, features, "splitCharts");
  if (charts.chartOf.size() != mesh.numFaces())
    throw Error(ErrorKind::InvalidArgument, "splitCharts: the charts are of another mesh (" +
                                                std::to_string(charts.chartOf.size()) + " faces; mesh has " +
                                                std::to_string(mesh.numFaces()) + ")");
  if (!inner.empty() && inner.size() != mesh.numEdges())
    throw Error(ErrorKind::InvalidArgument, "splitCharts: " + std::to_string(inner.size()) + " inner crease flags for " +
                                                std::to_string(mesh.numEdges()) + " edges");
  std::vector<uint32_t> chartOf = charts.chartOf;
  uint32_t count = charts.count;
  std::vector<uint32_t> sorted = which;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  for (uint32_t c : sorted) {
    if (c >= charts.count)
      throw Error(ErrorKind::InvalidArgument, "splitCharts: chart " + std::to_string(c) + " of " + std::to_string(charts.count));
    splitIntoDisks(mesh, chartOf, count, c, facesOfChart(chartOf, c));
  }
  return relabelledSet(mesh, features, std::move(chartOf), count, inner);
}

std::vector<uint32_t> chartPerimeters(const ChartSet& charts) {
  std::vector<uint32_t> perimeter(charts.count, 0);
  for (const ChartPath& p : charts.paths) {
    perimeter[p.left] += p.spacings;
    if (p.right != kInvalid) perimeter[p.right] += p.spacings;
  }
  return perimeter;
}

std::vector<double> chartSpacingScales(const SurfaceMesh& mesh, const ChartSet& charts) {
  if (charts.chartOf.size() != mesh.numFaces() || charts.area.size() != charts.count)
    throw Error(ErrorKind::InvalidArgument, "chart spacing scales: the charts are not of this mesh");
  std::vector<double> curvature2(charts.count, 0.0);  // integral of k^2 over the chart
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    const Edge edge(e);
    if (mesh.isBoundary(edge) || (!charts.crease.empty() && charts.crease[e])) continue;
    const Face f0 = mesh.face(mesh.halfedge(edge, 0)), f1 = mesh.face(mesh.halfedge(edge, 1));
    const uint32_t c = charts.chartOf[f0.idx];
    if (c != charts.chartOf[f1.idx]) continue;
    curvature2[c] += mesh.edgeBend(edge).curvature2;
  }
  double total2 = 0, area = 0;
  for (uint32_t c = 0; c < charts.count; ++c) total2 += curvature2[c], area += charts.area[c];
  std::vector<double> scales(charts.count, 1.0);
  if (!(total2 > 0) || !(area > 0)) return scales;
  const double mean = std::sqrt(total2 / area);
  for (uint32_t c = 0; c < charts.count; ++c) {
    const double k = charts.area[c] > 0 ? std::sqrt(curvature2[c] / charts.area[c]) : 0.0;
    scales[c] = k > 0.01 * mean ? std::clamp(std::cbrt(mean / k), 0.5, 1.0) : 2.0;
  }
  return scales;
}

// The most a path turns per spacing: each chord then lies within half of it of the path's
// direction, 20 degrees (gim eval counts a sharp edge recalled within 30).
constexpr double kMaxTurn = 40.0 * std::numbers::pi / 180.0;

void assignChartSpacings(ChartSet& charts, double spacing, const std::vector<double>& scales, double chordTolerance) {
  if (!(spacing > 0) || !std::isfinite(spacing))
    throw Error(ErrorKind::InvalidArgument, "chart spacings: spacing " + std::to_string(spacing) + " is not positive");
  if (!scales.empty() && scales.size() != charts.count)
    throw Error(ErrorKind::InvalidArgument, "chart spacings: " + std::to_string(scales.size()) + " scales for " +
                                                std::to_string(charts.count) + " charts");
  const uint32_t C = charts.count;
  auto scale = [&](uint32_t c) { return scales.empty() || c == kInvalid ? 1e300 : scales[c]; };
  for (ChartPath& p : charts.paths) {
    const double finer = scales.empty() ? 1.0 : std::min(scale(p.left), scale(p.right));
    // With a chord tolerance: enough spacings that no chord turns more than kMaxTurn from the
    // path it stands for (a hole sampled as a square misses its rim) and that the chords stay
    // within the tolerance (an arc of length L turning T cut into m chords is off them by about
    // L T / (8 m^2)), but never more than the path has edges.
    double turned = 0;
    if (chordTolerance > 0)
      turned = std::min(std::max(std::ceil(p.turning / kMaxTurn - 1e-9), std::ceil(std::sqrt(p.length * p.turning / (8 * chordTolerance)) - 1e-9)),
                        double(p.vertices.size() - 1));
    const double k = std::max(std::round(p.length / (spacing * finer)), turned);
    p.spacings = uint32_t(std::clamp(k, 1.0, 1e6));
    if (p.vertices.front() == p.vertices.back()) p.spacings = std::max(p.spacings, 3u);  // a loop: no sliver
  }
  // Every chart at least 8 (a 3 x 3 image): its longest path takes what is missing.
  std::vector<uint32_t> perimeter = chartPerimeters(charts);
  for (uint32_t c = 0; c < C; ++c) {
    if (perimeter[c] >= 8) continue;
    uint32_t longest = kInvalid;
    for (uint32_t i = 0; i < charts.paths.size(); ++i) {
      const ChartPath& p = charts.paths[i];
      if ((p.left == c || p.right == c) && (longest == kInvalid || p.length > charts.paths[longest].length)) longest = i;
    }
    if (longest == kInvalid) continue;
    ChartPath& p = charts.paths[longest];
    const uint32_t add = 8 - perimeter[c];
    p.spacings += add;
    perimeter[p.left] += add;
    if (p.right != kInvalid) perimeter[p.right] += add;
  }
  auto modulus = [&](uint32_t c) { return charts.disk[c] ? 4u : 2u; };
  auto residual = [&](uint32_t c) { return (modulus(c) - perimeter[c] % modulus(c)) % modulus(c); };
  auto add = [&](uint32_t path, uint32_t k) {
    ChartPath& p = charts.paths[path];
    p.spacings += k;
    perimeter[p.left] += k;
    if (p.right != kInvalid) perimeter[p.right] += k;
  };
  // A chart with a path on the boundary settles itself there.
  std::vector<uint32_t> own(C, kInvalid);
  for (uint32_t i = 0; i < charts.paths.size(); ++i)
    if (charts.paths[i].right == kInvalid && own[charts.paths[i].left] == kInvalid) own[charts.paths[i].left] = i;
  // Spanning forest over shared paths (breadth first from each chart in order), then the
  // residuals pushed from the leaves to the roots.
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> adjacent(C);  // (neighbour, path)
  for (uint32_t i = 0; i < charts.paths.size(); ++i) {
    const ChartPath& p = charts.paths[i];
    if (p.right == kInvalid || p.right == p.left) continue;
    adjacent[p.left].push_back({p.right, i});
    adjacent[p.right].push_back({p.left, i});
  }
  std::vector<uint32_t> parentPath(C, kInvalid), depth(C, kInvalid), order, root(C, kInvalid);
  for (uint32_t r = 0; r < C; ++r) {
    if (depth[r] != kInvalid) continue;
    const size_t begin = order.size();
    depth[r] = 0;
    root[r] = r;
    order.push_back(r);
    for (size_t q = begin; q < order.size(); ++q)
      for (auto [d, path] : adjacent[order[q]])
        if (depth[d] == kInvalid) depth[d] = depth[order[q]] + 1, parentPath[d] = path, root[d] = r, order.push_back(d);
  }
  auto settle = [&]() {
    for (size_t q = order.size(); q-- > 0;) {
      const uint32_t c = order[q];
      const uint32_t r = residual(c);
      if (r == 0) continue;
      if (own[c] != kInvalid) add(own[c], r);
      else if (parentPath[c] != kInvalid) add(parentPath[c], r);
    }
  };
  settle();
  for (uint32_t r = 0; r < C; ++r) {
    if (root[r] != r || residual(r) == 0) continue;
    // An odd cycle in this tree: one more spacing on a shared path between charts of the same
    // depth parity changes the root's total by 2 once the residuals are pushed again.
    for (uint32_t i = 0; i < charts.paths.size() && residual(r) != 0; ++i) {
      const ChartPath& p = charts.paths[i];
      if (p.right == kInvalid || root[p.left] != r || parentPath[p.left] == i || parentPath[p.right] == i) continue;
      if ((depth[p.left] + depth[p.right]) % 2 != 0) continue;
      add(i, 1);
      settle();
    }
  }
  for (uint32_t c = 0; c < C; ++c)
    if (residual(c) != 0)
      throw Error(ErrorKind::Topology, "chart spacings: chart " + std::to_string(c) + "'s border of " +
                                           std::to_string(perimeter[c]) + " spacings is not a multiple of " +
                                           std::to_string(modulus(c)));
}

ChartMesh extractChart(const SurfaceMesh& mesh, const ChartSet& charts, uint32_t chart) {
  if (chart >= charts.count || charts.chartOf.size() != mesh.numFaces())
    throw Error(ErrorKind::InvalidArgument, "extractChart: no chart " + std::to_string(chart));
  ChartMesh out;
  std::vector<uint32_t> local(mesh.numVertices(), kInvalid);
  for (uint32_t f = 0; f < mesh.numFaces(); ++f)
    if (charts.chartOf[f] == chart) {
      out.faceOf.push_back(f);
      for (Vertex v : mesh.vertices(Face(f))) local[v.idx] = 0;
    }
  std::vector<Vec3> points;
  for (uint32_t v = 0; v < mesh.numVertices(); ++v)
    if (local[v] != kInvalid) {
      local[v] = uint32_t(out.vertexOf.size());
      out.vertexOf.push_back(v);
      points.push_back(mesh.position(Vertex(v)));
    }
  std::vector<Triangle> tris;
  for (uint32_t f : out.faceOf) {
    const auto v = mesh.vertices(Face(f));
    tris.push_back({local[v[0].idx], local[v[1].idx], local[v[2].idx]});
  }
  out.mesh = SurfaceMesh::build(std::move(points), tris, "<chart " + std::to_string(chart) + ">");
  if (out.mesh.numVertices() != out.vertexOf.size())
    throw Error(ErrorKind::Topology, "chart " + std::to_string(chart) + " is not manifold where its faces meet");
  out.border.vertexNormal.resize(out.vertexOf.size());
  for (uint32_t lv = 0; lv < out.vertexOf.size(); ++lv) {
    const Vertex v(out.vertexOf[lv]);
    std::vector<Halfedge> ring;  // outgoing half-edges around v
    for (const Halfedge g : mesh.outgoing(v)) {
      ring.push_back(g);
    }
    const size_t r = ring.size();
    std::vector<uint8_t> in(r, 0);
    for (size_t i = 0; i < r; ++i) in[i] = !mesh.isBoundary(ring[i]) && charts.chartOf[mesh.face(ring[i]).idx] == chart;
    // Faces of ring i and i + 1 share the edge of ring i + 1.
    for (bool grew = true; grew;) {
      grew = false;
      for (size_t i = 0; i < r; ++i) {
        const size_t j = (i + 1) % r;
        if (mesh.isBoundary(ring[i]) || mesh.isBoundary(ring[j])) continue;
        if (charts.crease.size() == mesh.numEdges() && charts.crease[SurfaceMesh::edge(ring[j]).idx]) continue;
        if (in[i] != in[j]) in[i] = in[j] = 1, grew = true;
      }
    }
    Vec3 sum(0);
    for (size_t i = 0; i < r; ++i)
      if (in[i]) {
        const Halfedge h = ring[i];
        sum += cornerAngle(mesh.position(v), mesh.position(mesh.toVertex(h)), mesh.position(mesh.fromVertex(mesh.prev(h)))) *
               mesh.faceNormal(mesh.face(h));
      }
    const double len = glm::length(sum);
    out.border.vertexNormal[lv] = len > 0 ? sum / len : out.mesh.vertexNormal(Vertex(lv));
  }
  out.border.node.assign(out.vertexOf.size(), 0);
  for (uint32_t v = 0; v < out.vertexOf.size(); ++v) out.border.node[v] = charts.node[out.vertexOf[v]];
  for (const ChartPath& p : charts.paths) {
    if (p.left != chart && p.right != chart) continue;
    ChartBorderPath b;
    for (uint32_t v : p.vertices) b.vertices.push_back(local[v]);
    b.fraction = p.fraction;
    b.spacings = p.spacings;
    out.border.paths.push_back(std::move(b));
  }
  return out;
}

size_t flipPlanarChart(ChartMesh& chart, const std::vector<std::pair<uint32_t, uint32_t>>& keep) {
  const SurfaceMesh& mesh = chart.mesh;
  if (mesh.numFaces() < 2) return 0;
  const Vec3 normal = mesh.faceNormal(Face(0));
  if (normal == Vec3(0) || !regionPlanes(mesh, std::vector<uint32_t>(mesh.numFaces(), 0), 1).planar[0]) return 0;
  const std::vector<Vec3>& p = mesh.positions();
  std::vector<Triangle> tris = mesh.triangles();
  const auto directed = [](uint32_t a, uint32_t b) { return uint64_t(a) << 32 | b; };
  std::unordered_map<uint64_t, uint32_t> faceOf;  // directed edge -> face
  for (uint32_t f = 0; f < tris.size(); ++f)
    for (int k = 0; k < 3; ++k) faceOf[directed(tris[f][size_t(k)], tris[f][size_t((k + 1) % 3)])] = f;
  std::unordered_map<uint64_t, uint8_t> fixed;
  for (auto [a, b] : keep) fixed[directed(std::min(a, b), std::max(a, b))] = 1;
  const auto flippable = [&](uint32_t a, uint32_t b) {
    return faceOf.count(directed(a, b)) && faceOf.count(directed(b, a)) && !fixed.count(directed(std::min(a, b), std::max(a, b)));
  };
  const auto third = [&](uint32_t f, uint32_t a, uint32_t b) {
    for (uint32_t v : tris[f])
      if (v != a && v != b) return v;
    return kInvalid;
  };
  const auto angle = [&](uint32_t at, uint32_t a, uint32_t b) { return cornerAngle(p[at], p[a], p[b]); };
  const auto positive = [&](uint32_t a, uint32_t b, uint32_t c) {
    const Vec3 n = glm::cross(p[b] - p[a], p[c] - p[a]);
    return glm::dot(n, normal) > 1e-12 * glm::dot(p[b] - p[a], p[b] - p[a]) + 1e-300;
  };
  std::vector<std::pair<uint32_t, uint32_t>> queue;
  for (const auto& [key, f] : faceOf) {
    const uint32_t a = uint32_t(key >> 32), b = uint32_t(key);
    if (a < b && flippable(a, b)) queue.push_back({a, b});
  }
  std::sort(queue.begin(), queue.end());  // deterministic order (the map's is not)
  size_t flips = 0;
  const size_t limit = 64 * tris.size();
  while (!queue.empty() && flips < limit) {
    const auto [a, b] = queue.back();
    queue.pop_back();
    if (!flippable(a, b)) continue;
    // f = (a, b, c) and g = (b, a, d); flipped: (a, d, c) and (d, b, c).
    const uint32_t f = faceOf[directed(a, b)], g = faceOf[directed(b, a)];
    const uint32_t c = third(f, a, b), d = third(g, a, b);
    if (c == kInvalid || d == kInvalid || c == d || faceOf.count(directed(c, d)) || faceOf.count(directed(d, c))) continue;
    if (!(angle(c, a, b) + angle(d, a, b) > std::numbers::pi + 1e-9)) continue;
    if (!positive(a, d, c) || !positive(d, b, c)) continue;
    faceOf.erase(directed(a, b));
    faceOf.erase(directed(b, a));
    tris[f] = {a, d, c};
    tris[g] = {d, b, c};
    faceOf[directed(a, d)] = f, faceOf[directed(d, c)] = f, faceOf[directed(c, a)] = f;
    faceOf[directed(d, b)] = g, faceOf[directed(b, c)] = g, faceOf[directed(c, d)] = g;
    ++flips;
    for (auto [u, v] : {std::pair(a, d), std::pair(d, b), std::pair(b, c), std::pair(c, a)})
      if (flippable(u, v)) queue.push_back({std::min(u, v), std::max(u, v)});
  }
  if (flips > 0) chart.mesh = SurfaceMesh::build(p, tris, "<planar chart>");
  return flips;
}

}  // namespace gim
