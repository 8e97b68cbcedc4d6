#include "sample/sample.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.h"
#include "gim_conventions.h"
#include "param/param.h"

namespace gim {

namespace {

using conv::kDirDx;
using conv::kDirDy;

struct Context {
  const SurfaceMesh& mesh;
  const Features& features;
  const std::vector<Vec2>& uv;
  const SampleGrid& grid;
  std::vector<Vec3> faceNormal;
  std::vector<Vec3> vertexNormal;
  std::vector<uint8_t> faceTouchesFeature;
};

// The 1-ring of a grid sample: its (up to 8) neighbours by direction, and the octants a
// triangle of the reconstruction can use (those of existing quads).
struct Ring {
  Vec2 center{0};
  std::array<bool, 8> has{};
  std::array<size_t, 8> index{};
  std::array<Vec2, 8> pos{};
  std::array<bool, 8> used{};  // octant k is read by a reconstructed triangle
  double radius = 0;           // farthest neighbour
  bool border = false;
};

// A sharp chain followed in uv from a start point: pts[i] -> pts[i + 1] lies on hes[i].
struct Polyline {
  std::vector<Vec2> pts;
  std::vector<Halfedge> hes;
  std::vector<double> arc;  // arc length at pts[i]
};

// Which neighbour a followed chain reaches: dir -1 when none can be.
struct Reach {
  int dir = -1;
  bool viaSnapped = false;  // the neighbour is snapped onto the chain (not the angle rule)
};

using Octants = std::array<Vec3, 8>;

double cross2(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }

Vec3 normalizeOr(Vec3 n, Vec3 fallback) {
  const double len = glm::length(n);
  return len > 1e-300 ? n / len : fallback;
}

Ring makeRing(const SampleGrid& grid, int x, int y) {
  Ring r;
  const int W = grid.width, H = grid.height;
  r.center = grid.uv[grid.index(x, y)];
  for (int k = 0; k < 8; ++k) {
    const int nx = x + kDirDx[k], ny = y + kDirDy[k];
    if (nx < 0 || ny < 0 || nx >= W || ny >= H) continue;
    r.has[k] = true;
    r.index[k] = grid.index(nx, ny);
    r.pos[k] = grid.uv[r.index[k]];
    r.radius = std::max(r.radius, glm::length(r.pos[k] - r.center));
  }
  // Octants 2q, 2q+1 lie in quadrant q, i.e. in the quad at offset (qx, qy) from (x, y).
  for (int k = 0; k < 8; ++k) {
    const int q = k / 2;
    const int qx = (q == 0 || q == 3) ? x : x - 1;
    const int qy = (q == 0 || q == 1) ? y : y - 1;
    r.used[k] = qx >= 0 && qy >= 0 && qx < W - 1 && qy < H - 1;
  }
  r.border = x == 0 || y == 0 || x == W - 1 || y == H - 1;
  return r;
}

// For a border sample: the used octants form one counter-clockwise run [first, first + count).
void usedRun(const Ring& r, int& first, int& count) {
  count = 0;
  first = 0;
  for (int k = 0; k < 8; ++k) {
    count += r.used[k];
    if (r.used[k] && !r.used[(k + 7) % 8]) first = k;
  }
}

// Octants no triangle reads (outside the square) take the normal of the nearest used one
// (cyclic distance; with runs of 2 or 4 used octants there is never a tie).
void fillUnused(const Ring& r, Octants& o) {
  if (!r.border) return;
  Octants out = o;
  for (int k = 0; k < 8; ++k) {
    if (r.used[k]) continue;
    int best = -1, bestDist = 9;
    for (int j = 0; j < 8; ++j) {
      if (!r.used[j]) continue;
      const int d = std::min((k - j + 8) % 8, (j - k + 8) % 8);
      if (d < bestDist) bestDist = d, best = j;
    }
    if (best >= 0) out[k] = o[best];
  }
  o = out;
}

// The other sharp edge at a chain vertex of sharp valence 2.
Halfedge otherSharp(const Context& c, Vertex w, Edge from) {
  for (const Halfedge h : c.mesh.outgoing(w)) {
    const Edge e = SurfaceMesh::edge(h);
    if (e != from && c.features.isSharp(e)) return h;
  }
  return Halfedge();
}

// Follows the sharp segment from `start` (a point on h) through to(h) and on along the chain,
// until it ends (corner, chain end, loop closed) or leaves the disk of `radius` around `center`.
Polyline follow(const Context& c, Vec2 start, Halfedge h, Vec2 center, double radius) {
  Polyline p;
  p.pts.push_back(start);
  p.arc.push_back(0);
  const Edge first = SurfaceMesh::edge(h);
  for (size_t step = 0; step < c.mesh.numEdges(); ++step) {
    const Vertex w = c.mesh.toVertex(h);
    const Vec2 q = c.uv[w.idx];
    p.arc.push_back(p.arc.back() + glm::length(q - p.pts.back()));
    p.pts.push_back(q);
    p.hes.push_back(h);
    if (glm::length(q - center) > radius) break;
    if (c.features.isCorner[w.idx] || c.features.sharpValence[w.idx] != 2) break;
    const Halfedge g = otherSharp(c, w, SurfaceMesh::edge(h));
    if (!g.valid() || SurfaceMesh::edge(g) == first) break;
    h = g;
  }
  return p;
}

// Arc length along the chain at which neighbour sample `s` sits, if it is snapped onto the
// chain ahead of the start point; infinity otherwise.
double arcOnChain(const Context& c, const Polyline& p, size_t s) {
  const double inf = std::numeric_limits<double>::infinity();
  const SnapKind kind = c.grid.kind[s];
  const uint32_t f = c.grid.feature[s];
  const Vec2 q = c.grid.uv[s];
  double best = inf;
  for (size_t i = 0; i < p.hes.size(); ++i) {
    double at = inf;
    if (kind == SnapKind::Edge && SurfaceMesh::edge(p.hes[i]).idx == f) {
      const Vec2 d = p.pts[i + 1] - p.pts[i];
      const double len2 = glm::dot(d, d);
      const double t = len2 > 0 ? glm::dot(q - p.pts[i], d) / len2 : 1.0;
      if (i == 0 && !(t > 1e-9)) continue;  // at or behind the start point
      at = p.arc[i] + std::clamp(t, 0.0, 1.0) * std::sqrt(len2);
    } else if (kind == SnapKind::Corner && c.mesh.toVertex(p.hes[i]).idx == f) {
      at = p.arc[i + 1];
    }
    if (at > 0 && at < best) best = at;
  }
  return best;
}

// Paper §3.2: the neighbour sample the chain reaches. First choice: the neighbour snapped onto
// the chain closest along it (Fig. 7). Otherwise the neighbour whose direction is closest in
// angle to where the chain leaves the 1-ring polygon (or to its end, if it ends inside).
Reach reach(const Context& c, const Ring& r, const Polyline& p) {
  Reach out;
  double bestArc = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 8; ++k) {
    if (!r.has[k] || c.grid.kind[r.index[k]] == SnapKind::None) continue;
    const double a = arcOnChain(c, p, r.index[k]);
    if (a < bestArc) bestArc = a, out.dir = k;
  }
  if (out.dir >= 0) {
    out.viaSnapped = true;
    return out;
  }

  Vec2 exit = p.pts.back();
  bool found = false;
  for (size_t i = 0; i + 1 < p.pts.size() && !found; ++i) {
    const Vec2 a = p.pts[i], d = p.pts[i + 1] - a;
    double bestS = 2;
    for (int k = 0; k < 8; ++k) {
      const int k1 = (k + 1) % 8;
      if (!r.has[k] || !r.has[k1]) continue;
      const Vec2 b = r.pos[k], e = r.pos[k1] - b;
      const double den = cross2(d, e);
      if (den == 0) continue;
      const double s = cross2(b - a, e) / den, u = cross2(b - a, d) / den;
      const double tol = 1e-12;
      if (u < -tol || u > 1 + tol || s > 1 + tol || s < -tol) continue;
      if (i == 0 && s <= 1e-9) continue;  // the start point itself
      if (s < bestS) bestS = s;
    }
    if (bestS <= 1 + 1e-12) {
      exit = a + std::min(bestS, 1.0) * d;
      found = true;
    }
  }
  const Vec2 dv = exit - r.center;
  if (!(glm::length(dv) > 1e-12 * std::max(r.radius, 1e-300))) return out;
  double bestAngle = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 8; ++k) {
    if (!r.has[k]) continue;
    const Vec2 nk = r.pos[k] - r.center;
    const double ang = std::abs(std::atan2(cross2(dv, nk), glm::dot(dv, nk)));
    if (ang < bestAngle) bestAngle = ang, out.dir = k;
  }
  return out;
}

double traceRadius(const Ring& r) { return 1.5 * r.radius; }

double cornerAngle(const SurfaceMesh& m, Halfedge out) {
  const Vec3 p = m.position(m.fromVertex(out));
  const Vec3 a = m.position(m.toVertex(out)) - p;
  const Vec3 b = m.position(m.toVertex(m.next(out))) - p;
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

// Angle-weighted normal of the faces of `count` consecutive outgoing half-edges of the
// counter-clockwise rotation `out`, starting at out[begin] (cyclically).
Vec3 wedgeNormal(const Context& c, const std::vector<Halfedge>& out, size_t begin, size_t count, Vertex v) {
  Vec3 sum(0);
  for (size_t t = 0; t < count; ++t) {
    const Halfedge h = out[(begin + t) % out.size()];
    if (!c.mesh.isBoundary(h)) sum += cornerAngle(c.mesh, h) * c.faceNormal[c.mesh.face(h).idx];
  }
  return normalizeOr(sum, c.vertexNormal[v.idx]);
}

// Corner sample (Fig. 6 left). Returns false when it has to fall back to the vertex normal.
bool cornerNormals(const Context& c, const Ring& r, Vertex v, Octants& o, uint8_t& mask) {
  std::vector<Halfedge> out;
  for (const Halfedge h : c.mesh.outgoing(v)) out.push_back(h);
  const bool boundary = c.mesh.isBoundary(v);

  std::vector<size_t> sharp;  // positions in `out`, counter-clockwise
  std::vector<int> dirs;
  for (size_t j = 0; j < out.size(); ++j) {
    const Edge e = SurfaceMesh::edge(out[j]);
    if (!c.features.isSharp(e) || c.mesh.isBoundary(e)) continue;
    const Polyline p = follow(c, c.uv[v.idx], out[j], r.center, traceRadius(r));
    const Reach rc = reach(c, r, p);
    if (rc.viaSnapped) mask |= uint8_t(1u << rc.dir);
    sharp.push_back(j);
    dirs.push_back(rc.dir);
  }
  const size_t k = sharp.size();
  for (int d : dirs)
    if (d < 0) return false;

  if (!boundary) {
    if (k < 2) return false;
    int span = 0;
    for (size_t i = 0; i < k; ++i) {
      const int s = (dirs[(i + 1) % k] - dirs[i] + 8) % 8;
      if (s == 0) return false;
      span += s;
    }
    if (span != 8) return false;  // the reached directions are not in counter-clockwise order
    for (size_t i = 0; i < k; ++i) {
      const size_t m = out.size();
      const Vec3 nw = wedgeNormal(c, out, sharp[i], (sharp[(i + 1) % k] + m - sharp[i]) % m, v);
      for (int d = dirs[i]; d != dirs[(i + 1) % k]; d = (d + 1) % 8) o[d] = nw;
    }
    return true;
  }

  // Boundary vertex: out[0] is the boundary half-edge, the faces run from out[1] to the end,
  // which in the grid is the run of used octants of a border sample.
  if (!r.border || k < 1) return false;
  int first = 0, count = 0;
  usedRun(r, first, count);
  std::vector<int> rel{0};
  for (int d : dirs) rel.push_back((d - first + 8) % 8);
  rel.push_back(count);
  for (size_t i = 0; i + 1 < rel.size(); ++i)
    if (rel[i] >= rel[i + 1]) return false;
  std::vector<size_t> bounds{1};
  bounds.insert(bounds.end(), sharp.begin(), sharp.end());
  bounds.push_back(out.size());
  for (size_t i = 0; i + 1 < bounds.size(); ++i) {
    const Vec3 nw = wedgeNormal(c, out, bounds[i], bounds[i + 1] - bounds[i], v);
    for (int d = rel[i]; d < rel[i + 1]; ++d) o[(first + d) % 8] = nw;
  }
  return true;
}

// Edge sample (Fig. 6 right, Fig. 7). Returns false when it has to fall back.
bool edgeNormals(const Context& c, const Ring& r, Edge e, Octants& o, uint8_t& mask) {
  const Halfedge h[2] = {c.mesh.halfedge(e, 0), c.mesh.halfedge(e, 1)};
  const Face f[2] = {c.mesh.face(h[0]), c.mesh.face(h[1])};
  if (!f[0].valid() || !f[1].valid()) return false;
  Reach rc[2];
  double length[2];
  for (int i = 0; i < 2; ++i) {
    const Polyline p = follow(c, r.center, h[i], r.center, traceRadius(r));
    length[i] = p.arc.back();
    rc[i] = reach(c, r, p);
    if (rc[i].viaSnapped) mask |= uint8_t(1u << rc[i].dir);
  }
  const Vec3 n0 = c.faceNormal[f[0].idx], n1 = c.faceNormal[f[1].idx];
  if (rc[0].dir >= 0 && rc[1].dir >= 0 && rc[0].dir != rc[1].dir) {
    // In uv the face of a half-edge lies on its left: counter-clockwise from its direction.
    for (int d = rc[0].dir; d != rc[1].dir; d = (d + 1) % 8) o[d] = n0;
    for (int d = rc[1].dir; d != rc[0].dir; d = (d + 1) % 8) o[d] = n1;
    return true;
  }
  // On the square's border the chain may end right at the sample (a sharp edge ending on the
  // boundary): the inward half-edge alone splits the run of used octants.
  if (!r.border) return false;
  int in = -1;
  for (int i = 0; i < 2; ++i)
    if (rc[i].dir >= 0 && rc[1 - i].dir < 0 && length[1 - i] <= 1e-12 * r.radius) in = i;
  if (in < 0) return false;
  int first = 0, count = 0;
  usedRun(r, first, count);
  const int rel = (rc[in].dir - first + 8) % 8;
  if (rel <= 0 || rel >= count) return false;
  const Vec3 left = c.faceNormal[f[in].idx], right = c.faceNormal[f[1 - in].idx];
  for (int d = 0; d < count; ++d) o[(first + d) % 8] = d < rel ? right : left;
  return true;
}

// Union-find over runs of octants, with path halving.
uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}

// Paper §3.2, last paragraph: the octants of border samples are joined across the seam.
size_t joinAcrossSeams(const SampleGrid& grid, const SeamInfo& seam, GeometryImage& img) {
  const GridShape shape = grid.shape();
  const uint32_t border = uint32_t(seam.ahead.size());
  struct Run {
    uint32_t p;
    int first, count;  // octants (first + i) % 8, i < count
  };
  std::vector<Run> runs;
  std::vector<uint32_t> firstRun(border + 1);
  std::vector<Ring> rings(border);
  for (uint32_t p = 0; p < border; ++p) {
    firstRun[p] = uint32_t(runs.size());
    const auto [x, y] = borderPixel(shape, p);
    rings[p] = makeRing(grid, x, y);
    int first = 0, count = 0;
    usedRun(rings[p], first, count);
    const size_t pixel = grid.index(x, y);
    for (int d = 0; d < count; ++d) {
      const int k = (first + d) % 8;
      if (d > 0 && img.normal[pixel * 8 + size_t(k)] == img.normal[pixel * 8 + size_t((k + 7) % 8)]) {
        ++runs.back().count;
        continue;
      }
      runs.push_back({p, k, 1});
    }
  }
  firstRun[border] = uint32_t(runs.size());
  std::vector<uint32_t> parent(runs.size());
  for (uint32_t i = 0; i < parent.size(); ++i) parent[i] = i;
  size_t joins = 0;
  for (uint32_t p = 0; p < border; ++p) {
    const uint32_t q = seam.ahead[p];
    if (q == kInvalid || seam.aheadSharp[p] || firstRun[p] == firstRun[p + 1] || firstRun[q] == firstRun[q + 1]) continue;
    // The run beside the seam edge ahead of p is its first; at q the same edge lies behind.
    const uint32_t a = findRoot(parent, firstRun[p]), b = findRoot(parent, firstRun[q + 1] - 1);
    if (a == b) continue;
    parent[std::max(a, b)] = std::min(a, b);
    ++joins;
  }
  std::vector<Vec3> sum(runs.size(), Vec3(0));
  std::vector<uint32_t> members(runs.size(), 0);
  for (uint32_t i = 0; i < runs.size(); ++i) {
    const auto [x, y] = borderPixel(shape, runs[i].p);
    const uint32_t r = findRoot(parent, i);
    sum[r] += Vec3(img.normal[grid.index(x, y) * 8 + size_t(runs[i].first)]);
    ++members[r];
  }
  for (uint32_t i = 0; i < runs.size(); ++i) {
    const uint32_t r = findRoot(parent, i);
    if (members[r] < 2) continue;
    const auto [x, y] = borderPixel(shape, runs[i].p);
    const size_t pixel = grid.index(x, y);
    const glm::vec3 joined(normalizeOr(sum[r], Vec3(img.normal[pixel * 8 + size_t(runs[i].first)])));
    for (int d = 0; d < runs[i].count; ++d) img.normal[pixel * 8 + size_t((runs[i].first + d) % 8)] = joined;
  }
  for (uint32_t p = 0; p < border; ++p) {
    const auto [x, y] = borderPixel(shape, p);
    const size_t pixel = grid.index(x, y);
    Octants o;
    for (int k = 0; k < 8; ++k) o[k] = Vec3(img.normal[pixel * 8 + size_t(k)]);
    fillUnused(rings[p], o);
    for (int k = 0; k < 8; ++k) img.normal[pixel * 8 + size_t(k)] = glm::vec3(o[k]);
  }
  return joins;
}

void checkSeam(const SurfaceMesh& mesh, const SampleGrid& grid, const SeamInfo& seam) {
  if (!seam.laidOutFor(grid.width, grid.height))
    throw Error(ErrorKind::InvalidArgument, "sampleGeometryImage: seam info of a " + std::to_string(seam.width) + " x " +
                                                std::to_string(seam.height) + " grid for a " + std::to_string(grid.width) +
                                                " x " + std::to_string(grid.height) + " one");
  const size_t border = grid.shape().perimeter();
  if (seam.ahead.size() != border || seam.aheadSharp.size() != border || seam.position.size() != border)
    throw Error(ErrorKind::InvalidArgument, "sampleGeometryImage: seam info has " + std::to_string(seam.ahead.size()) +
                                                " ahead, " + std::to_string(seam.aheadSharp.size()) + " sharp and " +
                                                std::to_string(seam.position.size()) + " position entries for " +
                                                std::to_string(border) + " border samples");
  for (uint32_t q : seam.ahead)
    if (q != kInvalid && q >= border)
      throw Error(ErrorKind::InvalidArgument, "sampleGeometryImage: seam neighbour " + std::to_string(q) + " out of range");
  if (!seam.vertexNormal.empty() && seam.vertexNormal.size() != mesh.numVertices())
    throw Error(ErrorKind::InvalidArgument, "sampleGeometryImage: seam has " + std::to_string(seam.vertexNormal.size()) +
                                                " vertex normals for " + std::to_string(mesh.numVertices()) + " vertices");
}

void checkInputs(const SurfaceMesh& mesh, const Features& features, const std::vector<Vec2>& uv,
                 const SampleGrid& grid) {
  const auto fail = [](const std::string& what) { throw Error(ErrorKind::InvalidArgument, "sampleGeometryImage: " + what); };
  const std::string size = std::to_string(grid.width) + " x " + std::to_string(grid.height);
  if (grid.width < 2 || grid.height < 2) fail("grid size " + size + " is below 2");
  const size_t n2 = size_t(grid.width) * size_t(grid.height);
  if (grid.uv.size() != n2 || grid.kind.size() != n2 || grid.feature.size() != n2)
    fail("grid arrays have " + std::to_string(grid.uv.size()) + " uv, " + std::to_string(grid.kind.size()) +
         " kinds, " + std::to_string(grid.feature.size()) + " features for " + size + " (" +
         std::to_string(n2) + " expected)");
  if (!grid.pass.empty() && grid.pass.size() != n2)
    fail("grid has " + std::to_string(grid.pass.size()) + " pass entries (" + std::to_string(n2) + " expected)");
  if (uv.size() != mesh.numVertices())
    fail(std::to_string(uv.size()) + " uv for " + std::to_string(mesh.numVertices()) + " vertices");
  checkFeaturesMatch(mesh, features, "sampleGeometryImage");
}

}  // namespace

GeometryImage sampleGeometryImage(const SurfaceMesh& mesh, const Features& features, const std::vector<Vec2>& uv,
                                  const SampleGrid& grid, bool sharpNormals, SampleStats* stats,
                                  const SeamInfo* seam) {
  checkInputs(mesh, features, uv, grid);
  if (seam) checkSeam(mesh, grid, *seam);
  Context c{mesh, features, uv, grid, {}, {}, {}};
  c.faceNormal.resize(mesh.numFaces());
  c.faceTouchesFeature.resize(mesh.numFaces());
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
    c.faceNormal[f] = mesh.faceNormal(Face(f));
    for (Vertex v : mesh.vertices(Face(f))) c.faceTouchesFeature[f] |= uint8_t(features.onFeature(v));
  }
  c.vertexNormal.resize(mesh.numVertices());
  if (seam && !seam->vertexNormal.empty()) c.vertexNormal = seam->vertexNormal;
  else
    for (uint32_t v = 0; v < mesh.numVertices(); ++v) c.vertexNormal[v] = mesh.vertexNormal(Vertex(v));

  const int W = grid.width, H = grid.height;
  const GridShape shape = grid.shape();
  const Vec2 extent = shape.extent();  // the stored uv is the domain's, scaled to [0,1]^2
  const size_t np = grid.uv.size();
  GeometryImage img;
  img.width = W;
  img.height = H;
  // Filled in pixel order with push_back: each large array is written once.
  img.position.reserve(np);
  img.uv.reserve(np);
  img.normal.reserve(np * 8);
  img.flags.reserve(np);
  img.feature.reserve(np);

  SampleStats st;
  std::vector<uint8_t> mask(np, 0);  // directions reached through a neighbour snapped on the chain
  const UvLocator locator(mesh, uv);

  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const size_t s = grid.index(x, y);
      const Vec2 p = grid.uv[s];
      SnapKind kind = sharpNormals ? grid.kind[s] : SnapKind::None;
      const uint32_t feat = grid.feature[s];
      if (kind == SnapKind::Corner && feat >= mesh.numVertices()) kind = SnapKind::None;
      if (kind == SnapKind::Edge && feat >= mesh.numEdges()) kind = SnapKind::None;

      Octants o;
      Vec3 pos;
      uint32_t featureOut = kInvalid;
      if (kind == SnapKind::None) {
        const UvLocator::Hit hit = locator.locate(p);
        const auto fv = mesh.vertices(hit.face);
        pos = hit.bary[0] * mesh.position(fv[0]) + hit.bary[1] * mesh.position(fv[1]) +
                 hit.bary[2] * mesh.position(fv[2]);
        Vec3 nrm;
        if (sharpNormals && c.faceTouchesFeature[hit.face.idx]) {
          nrm = c.faceNormal[hit.face.idx];
        } else {
          nrm = normalizeOr(hit.bary[0] * c.vertexNormal[fv[0].idx] + hit.bary[1] * c.vertexNormal[fv[1].idx] +
                                hit.bary[2] * c.vertexNormal[fv[2].idx],
                            c.faceNormal[hit.face.idx]);
        }
        o.fill(nrm);
      } else {
        const Ring r = makeRing(grid, x, y);
        bool ok;
        if (kind == SnapKind::Corner) {
          const Vertex v(feat);
          pos = mesh.position(v);
          ok = cornerNormals(c, r, v, o, mask[s]);
          if (!ok) o.fill(c.vertexNormal[v.idx]);
          ++st.cornerSamples;
        } else {
          const Edge e(feat);
          const Halfedge h = mesh.halfedge(e, 0);
          const Vertex a = mesh.fromVertex(h), b = mesh.toVertex(h);
          const Vec2 d = uv[b.idx] - uv[a.idx];
          const double len2 = glm::dot(d, d);
          const double t = len2 > 0 ? std::clamp(glm::dot(p - uv[a.idx], d) / len2, 0.0, 1.0) : 0.0;
          pos = (1 - t) * mesh.position(a) + t * mesh.position(b);
          ok = edgeNormals(c, r, e, o, mask[s]);
          if (!ok) {
            Vec3 sum(0);
            for (int i = 0; i < 2; ++i) {
              const Face f = mesh.face(mesh.halfedge(e, i));
              if (f.valid()) sum += c.faceNormal[f.idx];
            }
            o.fill(normalizeOr(sum, c.vertexNormal[a.idx]));
          }
          ++st.edgeSamples;
        }
        if (ok) fillUnused(r, o);
        else ++st.fallbackSamples;
        featureOut = feat;
      }

      if (seam) {
        const uint32_t bp = borderPosition(shape, x, y);
        if (bp != kInvalid) pos = seam->position[bp];
      }
      img.position.push_back(glm::vec3(pos));
      img.uv.push_back(glm::vec2(p / extent));
      img.feature.push_back(featureOut);
      for (const Vec3& nk : o) img.normal.push_back(glm::vec3(nk));
      uint32_t fl = uint32_t(kind) << conv::kFlagSnapShift;
      if (kind != SnapKind::None && !grid.pass.empty() && grid.pass[s] == 3) fl |= conv::kFlagPass2;
      if (x == 0 || y == 0 || x == W - 1 || y == H - 1) fl |= conv::kFlagBoundary;
      img.flags.push_back(fl);
    }
  }

  if (seam) st.seamJoins = joinAcrossSeams(grid, *seam, img);

  // Diagonal bits: a diagonal joined by a sharp segment wins, else the shorter one in 3D (of
  // the stored positions, so that the choice can be checked from the image alone).
  const auto at = [&](size_t i) { return Vec3(img.position[i]); };
  // Square corners where the surface is not convex (interior angle at least pi - 1e-3): the
  // corner quad's triangle across the corner would lie outside the chart (over the neighbour's
  // own corner triangle, a fin after welding) or be a sliver; such a quad takes the diagonal
  // through the corner.
  std::array<uint8_t, 4> flatCorner{};
  for (uint32_t v = 0; v < mesh.numVertices(); ++v) {
    if (!mesh.isBoundary(Vertex(v))) continue;
    const Vec2 t = uv[v];
    const int k = t == Vec2(0, 0) ? 0 : t == Vec2(extent.x, 0) ? 1 : t == extent ? 2 : t == Vec2(0, extent.y) ? 3 : -1;
    if (k < 0) continue;
    // On a cut seam the corner's quad meets its mate's across the seam, not a neighbour's: only
    // a corner whose two border edges lie on the input boundary (a chart border) is concerned.
    if (seam) {
      const uint32_t M = shape.perimeter(), p = shape.corner(k);
      if (seam->ahead[p] != kInvalid || seam->ahead[(p + M - 1) % M] != kInvalid) continue;
    }
    flatCorner[size_t(k)] = mesh.angleSum(Vertex(v)) >= std::numbers::pi - 1e-3;
  }
  for (int y = 0; y + 1 < H; ++y) {
    for (int x = 0; x + 1 < W; ++x) {
      const size_t a = grid.index(x, y), b = grid.index(x + 1, y), cc = grid.index(x + 1, y + 1),
                   d = grid.index(x, y + 1);
      const bool ac = (mask[a] >> 1 & 1u) || (mask[cc] >> 5 & 1u);
      const bool bd = (mask[b] >> 3 & 1u) || (mask[d] >> 7 & 1u);
      bool useBD;
      const int corner = x == 0 && y == 0 ? 0 : x + 2 == W && y == 0 ? 1 : x + 2 == W && y + 2 == H ? 2 : x == 0 && y + 2 == H ? 3 : -1;
      if (ac != bd) {
        useBD = bd;
        ++st.featureDiagonals;
      } else if (corner >= 0 && flatCorner[size_t(corner)]) {
        useBD = corner % 2 == 1;  // corners (1,0) and (0,1) are on B-D, the others on A-C
      } else {
        // A diagonal whose two triangles face against the samples' normals (a quad folded over a
        // reflex corner of the parameterization) loses to one that does not.
        Vec3 ref(0);
        for (size_t p : {a, b, cc, d})
          for (unsigned o = 0; o < 8; ++o) ref += Vec3(img.octantNormal(p, o));
        const auto against = [&](size_t p, size_t q, size_t r) {
          return glm::dot(glm::cross(at(q) - at(p), at(r) - at(p)), ref) <= 0 ? 1 : 0;
        };
        const int flipsAC = against(a, b, cc) + against(a, cc, d), flipsBD = against(a, b, d) + against(b, cc, d);
        useBD = (flipsAC == 0) != (flipsBD == 0) ? flipsBD == 0
                                                  : glm::length(at(b) - at(d)) < glm::length(at(a) - at(cc));
      }
      if (useBD) img.flags[a] |= conv::kFlagDiagonalBD;
    }
  }

  img.updateBounds();
  if (stats) *stats = st;
  return img;
}

}  // namespace gim
