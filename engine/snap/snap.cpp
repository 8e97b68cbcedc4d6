#include "snap/snap.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <tuple>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "core/error.h"
#include "gim_conventions.h"
#include "param/param.h"

namespace gim {

namespace {

constexpr double kOnSide = 1e-12;    // a point this close to a side lies on it
constexpr double kCaptured = 1e-12;  // an intersection this close to a snapped sample is captured
constexpr double kConvex = 1e-14;    // smallest corner cross product of a valid quad
constexpr double kParam = 1e-12;     // tolerance on segment parameters
constexpr int kMaxN = 32768;

double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }

// Where sharp segment a-b meets grid segment s-t, as parameters along a-b (0 = a, 1 = b).
// A crossing gives one parameter; a collinear overlap gives the overlap's two ends (one if it
// is a single point) and sets `collinear`. Parameters within kParam of an end are snapped to it.
int intersect(Vec2 a, Vec2 b, Vec2 s, Vec2 t, double out[2], bool& collinear) {
  collinear = false;
  Vec2 r = b - a, d = t - s, w = s - a;
  double rr = glm::dot(r, r), dd = glm::dot(d, d);
  if (!(rr > 0.0) || !(dd > 0.0)) return 0;
  auto snapEnds = [](double x) { return x <= kParam ? 0.0 : x >= 1.0 - kParam ? 1.0 : x; };
  double denom = cross(r, d);
  if (std::abs(denom) > kParam * std::sqrt(rr * dd)) {
    double tp = cross(w, d) / denom;  // along a-b
    double sp = cross(w, r) / denom;  // along s-t
    if (tp < -kParam || tp > 1.0 + kParam || sp < -kParam || sp > 1.0 + kParam) return 0;
    out[0] = snapEnds(tp);
    return 1;
  }
  if (std::abs(cross(w, r)) > kParam * std::sqrt(rr)) return 0;  // parallel, apart
  collinear = true;
  double t0 = glm::dot(w, r) / rr, t1 = glm::dot(t - a, r) / rr;
  double lo = std::max(0.0, std::min(t0, t1)), hi = std::min(1.0, std::max(t0, t1));
  if (lo > hi + kParam) return 0;
  out[0] = snapEnds(lo);
  if (hi - lo <= kParam) return 1;
  out[1] = snapEnds(hi);
  return 2;
}

// Largest displacement (per coordinate) of any sample from its regular position.
double gridReach(const SampleGrid& g) {
  double reach = 0.0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      Vec2 d = glm::abs(g.uv[g.index(x, y)] - g.regular(x, y));
      reach = std::max(reach, std::max(d.x, d.y));
    }
  return reach;
}

// Calls f(s, t) for every grid edge (s < t) that can meet the box [lo, hi] when no sample is
// farther than `reach` from its regular position.
template <class F>
void gridEdgesNear(const SampleGrid& g, Vec2 lo, Vec2 hi, double reach, F&& f) {
  const double m = g.shape().cells();
  auto first = [&](double c, int side) { return int(std::clamp(std::floor((c - reach) * m) - 1.0, 0.0, double(side - 1))); };
  auto last = [&](double c, int side) { return int(std::clamp(std::floor((c + reach) * m) + 1.0, 0.0, double(side - 1))); };
  const int x0 = first(lo.x, g.width), x1 = last(hi.x, g.width), y0 = first(lo.y, g.height), y1 = last(hi.y, g.height);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      if (x + 1 < g.width) f(g.index(x, y), g.index(x + 1, y));
      if (y + 1 < g.height) f(g.index(x, y), g.index(x, y + 1));
    }
}

// Calls f(params, count, collinear, s, t) with the intersections of segment a-b with every grid
// edge s-t (see intersect()). The segment is cut into pieces about one cell long, each searching
// the grid edges near its own box, so that a long diagonal costs its length, not its bounding
// box; each intersection is reported by the one piece whose parameter range holds it.
template <class F>
void intersectGrid(const SampleGrid& g, Vec2 a, Vec2 b, double reach, F&& f) {
  Vec2 cells = glm::abs(b - a) * double(g.shape().cells());
  const int pieces = int(std::clamp(std::ceil(std::max(cells.x, cells.y)), 1.0, double(4 * std::max(g.width, g.height))));
  for (int i = 0; i < pieces; ++i) {
    const double t0 = double(i) / pieces, t1 = double(i + 1) / pieces;
    const bool lastPiece = i + 1 == pieces;
    Vec2 p0 = a + (b - a) * t0, p1 = lastPiece ? b : a + (b - a) * t1;
    gridEdgesNear(g, glm::min(p0, p1), glm::max(p0, p1), reach, [&](size_t s, size_t t) {
      double params[2], mine[2];
      bool collinear;
      int k = intersect(a, b, g.uv[s], g.uv[t], params, collinear), count = 0;
      for (int j = 0; j < k; ++j)
        if (params[j] >= t0 && (params[j] < t1 || lastPiece)) mine[count++] = params[j];
      if (count > 0) f(mine, count, collinear, s, t);
    });
  }
}

struct Hit {
  Vec2 p;
  uint32_t s, t;  // grid edge end samples, s < t
  uint32_t edge;  // mesh edge
};

class Aligner {
public:
  Aligner(const SurfaceMesh& mesh, const Features& features, const std::vector<Vec2>& uv, SampleGrid& grid,
          const SeamInfo* seam, int tiles)
      : mesh_(mesh), features_(features), uv_(uv), g_(grid), w_(grid.width), h_(grid.height), seam_(seam),
        tiled_(tiles > 0), lineX_(tiles > 0 ? (w_ - 1) / tiles : w_ - 1), lineY_(tiles > 0 ? (h_ - 1) / tiles : h_ - 1),
        fixed_(size_t(w_) * size_t(h_), 0) {
    for (uint32_t s : {index(0, 0), index(w_ - 1, 0), index(0, h_ - 1), index(w_ - 1, h_ - 1)}) fixed_[s] = 1;
    for (int y = 0; y < h_; y += lineY_)
      for (int x = 0; x < w_; x += lineX_) fixed_[index(x, y)] = 1;
    if (!seam_) return;
    for (uint32_t p = 0; p < seam_->fixed.size(); ++p)
      if (seam_->fixed[p]) fixed_[pixelIndex(p)] = 1;
    // Mesh vertices on the square's border by perimeter coordinate, to find what a mate lands on.
    for (uint32_t v = 0; v < mesh_.numVertices(); ++v)
      if (mesh_.isBoundary(Vertex(v))) borderVertices_.push_back({borderCoordinate(uv_[v]), v});
    std::sort(borderVertices_.begin(), borderVertices_.end());
  }

  void corners();
  void edgePass(uint8_t pass);

private:
  uint32_t index(int x, int y) const { return uint32_t(g_.index(x, y)); }
  int xOf(uint32_t s) const { return int(s % uint32_t(w_)); }
  int yOf(uint32_t s) const { return int(s / uint32_t(w_)); }
  bool isImageCorner(uint32_t s) const {
    int x = xOf(s), y = yOf(s);
    return (x == 0 || x == w_ - 1) && (y == 0 || y == h_ - 1);
  }

  // Whether sample s may be moved to p: not fixed, and a sample on a line (the square's sides,
  // and with tiles the tile lattice's lines) only along its line.
  bool canTake(uint32_t s, Vec2 p) const {
    if (fixed_[s]) return false;
    int x = xOf(s), y = yOf(s);
    if (x % lineX_ == 0 && std::abs(p.x - g_.regular(x, y).x) >= kOnSide) return false;
    if (y % lineY_ == 0 && std::abs(p.y - g_.regular(x, y).y) >= kOnSide) return false;
    return true;
  }
  // Whether one of the (up to) four samples from (x0, y0) to (x0 + 1, y0 + 1) is at q already (within
  // kOnSide): a corner on a chart border's node, whose fixed sample is the corner itself.
  bool atSample(Vec2 q, int x0, int y0) const {
    for (int y = y0; y <= std::min(y0 + 1, h_ - 1); ++y)
      for (int x = x0; x <= std::min(x0 + 1, w_ - 1); ++x)
        if (glm::distance(g_.uv[index(x, y)], q) < kOnSide) return true;
    return false;
  }
  Vec2 ontoSide(uint32_t s, Vec2 p) const {
    int x = xOf(s), y = yOf(s);
    if (x % lineX_ == 0) p.x = g_.regular(x, y).x;
    if (y % lineY_ == 0) p.y = g_.regular(x, y).y;
    return p;
  }

  bool quadConvex(int x, int y) const {
    if (x < 0 || y < 0 || x >= w_ - 1 || y >= h_ - 1) return true;
    const Vec2 q[4] = {g_.uv[index(x, y)], g_.uv[index(x + 1, y)], g_.uv[index(x + 1, y + 1)], g_.uv[index(x, y + 1)]};
    for (int i = 0; i < 4; ++i)
      if (!(cross(q[(i + 1) % 4] - q[i], q[(i + 2) % 4] - q[(i + 1) % 4]) > kConvex)) return false;
    return true;
  }
  bool convexAround(uint32_t s) const {
    int x = xOf(s), y = yOf(s);
    return quadConvex(x - 1, y - 1) && quadConvex(x, y - 1) && quadConvex(x - 1, y) && quadConvex(x, y);
  }
  uint32_t pixelIndex(uint32_t p) const {
    const std::array<int, 2> xy = borderPixel(g_.shape(), p);
    return index(xy[0], xy[1]);
  }
  // The sample across the seam from s, kInvalid when there is none.
  uint32_t mateOf(uint32_t s) const {
    if (!seam_) return kInvalid;
    const uint32_t p = borderPosition(g_.shape(), xOf(s), yOf(s));
    if (p == kInvalid || seam_->mate[p] == kInvalid) return kInvalid;
    return pixelIndex(seam_->mate[p]);
  }
  double borderCoordinate(Vec2 q) const {
    const double m = g_.shape().cells(), w = w_ - 1, h = h_ - 1;
    const Vec2 e = g_.shape().extent();
    if (std::abs(q.y) <= kOnSide) return q.x * m;
    if (std::abs(q.x - e.x) <= kOnSide) return w + q.y * m;
    if (std::abs(q.y - e.y) <= kOnSide) return (w + h) + (e.x - q.x) * m;
    return (2 * w + h) + (e.y - q.y) * m;
  }
  // What a mate moved to `q` snaps to: the corner or (lowest) sharp edge of the mesh vertex there.
  void snapMateTo(uint32_t m, Vec2 q, uint8_t pass) {
    g_.pass[m] = pass;
    const double c = borderCoordinate(q), tol = 1e-7;
    auto it = std::lower_bound(borderVertices_.begin(), borderVertices_.end(), std::pair(c - tol, 0u));
    uint32_t w = kInvalid;
    double best = tol;
    for (; it != borderVertices_.end() && it->first <= c + tol; ++it)
      if (std::abs(it->first - c) <= best) best = std::abs(it->first - c), w = it->second;
    if (w == kInvalid) return;
    if (features_.isCorner[w]) {
      g_.kind[m] = SnapKind::Corner;
      g_.feature[m] = w;
      return;
    }
    uint32_t edge = kInvalid;
    for (const Halfedge h : mesh_.outgoing(Vertex(w))) {
      const uint32_t e = SurfaceMesh::edge(h).idx;
      if (features_.sharp[e] && e < edge) edge = e;
    }
    if (edge == kInvalid) return;
    g_.kind[m] = SnapKind::Edge;
    g_.feature[m] = edge;
  }

  // Moves s to p unless one of its (up to 4) quads would stop being strictly convex. Across a
  // seam the mate moves with it (same distance, opposite perimeter direction) or neither does.
  bool tryMove(uint32_t s, Vec2 p, uint8_t pass) {
    const uint32_t m = mateOf(s);
    if (m != kInvalid && fixed_[m]) return false;
    const Vec2 old = g_.uv[s];
    g_.uv[s] = p;
    Vec2 q(0), oldMate(0);
    if (m != kInvalid) {
      const GridShape shape = g_.shape();
      const uint32_t ps = borderPosition(shape, xOf(s), yOf(s)), pm = borderPosition(shape, xOf(m), yOf(m));
      const double along = perimeterCoordinate(shape, xOf(s), yOf(s), p) - double(ps);
      q = ontoSide(m, perimeterPoint(shape, double(pm) - along));
      oldMate = g_.uv[m];
      g_.uv[m] = q;
    }
    if (convexAround(s) && (m == kInvalid || convexAround(m))) {
      if (m != kInvalid) {
        snapMateTo(m, q, pass);
        fixed_[m] = 1;
        ++g_.stats.mateMoves;
      }
      return true;
    }
    g_.uv[s] = old;
    if (m != kInvalid) g_.uv[m] = oldMate;
    ++g_.stats.refusedFold;
    return false;
  }

  std::vector<Hit> intersections() const;

  const SurfaceMesh& mesh_;
  const Features& features_;
  const std::vector<Vec2>& uv_;
  SampleGrid& g_;
  int w_, h_;
  const SeamInfo* seam_;
  bool tiled_;
  int lineX_, lineY_;           // samples with x (y) a multiple of this lie on a line (sides, tile lattice)
  std::vector<uint8_t> fixed_;  // image and lattice corners, seam-fixed samples, snapped samples, moved mates
  std::vector<std::pair<double, uint32_t>> borderVertices_;  // (perimeter coordinate, vertex)
};

void Aligner::corners() {
  struct Claim {
    double dist;
    uint32_t vertex;
  };
  std::vector<std::pair<uint32_t, Claim>> claims;  // (sample, corner)
  const double m = g_.shape().cells();
  for (Vertex v : features_.corners) {
    Vec2 q = uv_[v.idx];
    // The closest regular sample: one of the four around q (ties: lowest sample index).
    int x0 = int(std::clamp(std::floor(q.x * m), 0.0, double(w_ - 1))), y0 = int(std::clamp(std::floor(q.y * m), 0.0, double(h_ - 1)));
    uint32_t best = kInvalid;
    double bestDist = 0.0;
    for (int y = y0; y <= std::min(y0 + 1, h_ - 1); ++y) {
      for (int x = x0; x <= std::min(x0 + 1, w_ - 1); ++x) {
        double d = glm::distance(q, g_.regular(x, y));
        uint32_t s = index(x, y);
        if (best == kInvalid || d < bestDist || (d == bestDist && s < best)) best = s, bestDist = d;
      }
    }
    // Where the closest sample may not take it (an image corner, a border sample off whose side
    // it lies: a corner just inside the border), the closest of the four that may.
    if (isImageCorner(best) || !canTake(best, q)) {
      if (atSample(q, x0, y0)) {  // an image corner or a fixed sample is the corner already
        ++g_.stats.cornersAtSamples;
        continue;
      }
      best = kInvalid;
      for (int y = y0; y <= std::min(y0 + 1, h_ - 1); ++y)
        for (int x = x0; x <= std::min(x0 + 1, w_ - 1); ++x) {
          const uint32_t s = index(x, y);
          if (isImageCorner(s) || !canTake(s, q)) continue;
          const double d = glm::distance(q, g_.regular(x, y));
          if (best == kInvalid || d < bestDist || (d == bestDist && s < best)) best = s, bestDist = d;
        }
      if (best == kInvalid) {
        ++g_.stats.cornersDropped;
        continue;
      }
    }
    claims.push_back({best, {bestDist, v.idx}});
  }
  std::sort(claims.begin(), claims.end(), [](const auto& a, const auto& b) {
    if (a.first != b.first) return a.first < b.first;
    if (a.second.dist != b.second.dist) return a.second.dist < b.second.dist;
    return a.second.vertex < b.second.vertex;
  });
  for (size_t i = 0; i < claims.size(); ++i) {
    const uint32_t s = claims[i].first, v = claims[i].second.vertex;
    // Lost to a closer corner, or moved as the mate of an earlier corner sample: dropped, unless
    // a fixed sample stands on it already.
    if ((i > 0 && s == claims[i - 1].first) || fixed_[s]) {
      const Vec2 q = uv_[v];
      const int x0 = int(std::clamp(std::floor(q.x * m), 0.0, double(w_ - 1)));
      const int y0 = int(std::clamp(std::floor(q.y * m), 0.0, double(h_ - 1)));
      ++(atSample(q, x0, y0) ? g_.stats.cornersAtSamples : g_.stats.cornersDropped);
      continue;
    }
    if (!tryMove(s, ontoSide(s, uv_[v]), 1)) continue;
    g_.kind[s] = SnapKind::Corner;
    g_.feature[s] = v;
    g_.pass[s] = 1;
    fixed_[s] = 1;
    ++g_.stats.cornersSnapped;
  }
}

// Every (intersection point, grid edge) pair of a sharp edge with the current grid, except
// points at a sharp edge's corner end.
std::vector<Hit> Aligner::intersections() const {
  const double reach = gridReach(g_);
  std::vector<Hit> hits;
  for (uint32_t e = 0; e < mesh_.numEdges(); ++e) {
    if (!features_.sharp[e]) continue;
    Halfedge h = mesh_.halfedge(Edge(e), 0);
    Vertex va = mesh_.fromVertex(h), vb = mesh_.toVertex(h);
    Vec2 a = uv_[va.idx], b = uv_[vb.idx];
    intersectGrid(g_, a, b, reach, [&](const double* params, int k, bool, size_t s, size_t t) {
      for (int i = 0; i < k; ++i) {
        if ((params[i] == 0.0 && features_.isCorner[va.idx]) || (params[i] == 1.0 && features_.isCorner[vb.idx])) continue;
        Vec2 p = params[i] == 0.0 ? a : params[i] == 1.0 ? b : a + (b - a) * params[i];
        hits.push_back({p, uint32_t(s), uint32_t(t), e});
      }
    });
  }
  return hits;
}

void Aligner::edgePass(uint8_t pass) {
  std::vector<Hit> hits = intersections();
  if (pass == 2) g_.stats.intersections = hits.size();

  struct Best {
    double dist;
    Vec2 p;
    uint32_t edge;
  };
  std::vector<uint32_t> slot(size_t(w_) * size_t(h_), kInvalid);
  std::vector<std::pair<uint32_t, Best>> best;  // (sample, its closest intersection)
  auto offer = [&](uint32_t s, const Hit& hit) {
    if (!canTake(s, hit.p)) return;
    Best b{glm::distance(g_.uv[s], hit.p), hit.p, hit.edge};
    if (slot[s] == kInvalid) {
      slot[s] = uint32_t(best.size());
      best.push_back({s, b});
      return;
    }
    // Closest first; ties: lowest mesh edge, then lowest point, so hit order never matters.
    auto key = [](const Best& x) { return std::tuple(x.dist, x.edge, x.p.x, x.p.y); };
    Best& cur = best[slot[s]].second;
    if (key(b) < key(cur)) cur = b;
  };
  auto snapped = [&](uint32_t s) { return g_.kind[s] != SnapKind::None; };
  for (const Hit& hit : hits) {
    double ds = glm::distance(g_.uv[hit.s], hit.p), dt = glm::distance(g_.uv[hit.t], hit.p);
    if ((snapped(hit.s) && ds < kCaptured) || (snapped(hit.t) && dt < kCaptured)) continue;
    uint32_t closer = dt < ds ? hit.t : hit.s, other = closer == hit.s ? hit.t : hit.s;
    if (tiled_ && !fixed_[closer] && !canTake(closer, hit.p)) {
      // On a tile lattice a line sample takes only points on its line: the other end may.
      if (!fixed_[other] && canTake(other, hit.p)) offer(other, hit);
    } else if (!fixed_[closer]) offer(closer, hit);
    else if (pass == 3 && (g_.pass[closer] == 2 || g_.kind[closer] == SnapKind::Corner)) offer(other, hit);
  }

  std::sort(best.begin(), best.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [s, b] : best) {
    if (fixed_[s]) continue;  // moved as the mate of an earlier sample of this pass
    if (!tryMove(s, ontoSide(s, b.p), pass)) continue;
    g_.kind[s] = SnapKind::Edge;
    g_.feature[s] = b.edge;
    g_.pass[s] = pass;
    fixed_[s] = 1;
    ++(pass == 2 ? g_.stats.edgePass1 : g_.stats.edgePass2);
  }
}

void checkGridSize(GridShape shape) {
  for (int n : {shape.width, shape.height}) {
    const std::string size = std::to_string(shape.width) + " x " + std::to_string(shape.height);
    if (n < 2) throw Error(ErrorKind::InvalidArgument, "grid size " + size + " is too small (at least 2 a side)");
    if (n > kMaxN)
      throw Error(ErrorKind::Resource, "grid size " + size + " is too large (at most " + std::to_string(kMaxN) + " a side)");
  }
}

}  // namespace

std::array<int, 2> borderPixel(GridShape shape, uint32_t p) {
  const int w = shape.width - 1, h = shape.height - 1, t = int(p);
  if (t < w) return {t, 0};
  if (t < w + h) return {w, t - w};
  if (t < 2 * w + h) return {w - (t - w - h), h};
  return {0, h - (t - 2 * w - h)};
}

uint32_t borderPosition(GridShape shape, int x, int y) {
  const int w = shape.width - 1, h = shape.height - 1;
  if (y == 0 && x < w) return uint32_t(x);
  if (x == w && y < h) return uint32_t(w + y);
  if (y == h && x > 0) return uint32_t(w + h + (w - x));
  if (x == 0 && y > 0) return uint32_t(2 * w + h + (h - y));
  return kInvalid;
}

// The expressions reduce to the square's (m = n - 1, extent 1) bit for bit.
double perimeterCoordinate(GridShape shape, int x, int y, Vec2 uv) {
  const double m = shape.cells(), w = shape.width - 1, h = shape.height - 1;
  const Vec2 e = shape.extent();
  const uint32_t p = borderPosition(shape, x, y);
  if (p < shape.corner(1)) return uv.x * m;
  if (p < shape.corner(2)) return w + uv.y * m;
  if (p < shape.corner(3)) return (w + h) + (e.x - uv.x) * m;
  return (2 * w + h) + (e.y - uv.y) * m;
}

Vec2 perimeterPoint(GridShape shape, double c) {
  const double m = shape.cells(), w = shape.width - 1, h = shape.height - 1;
  const Vec2 e = shape.extent();
  if (shape.width == shape.height) {
    // The square: the side from floor(c / m), as before rectangles (a point a rounding step
    // short of a corner lands on the next side, at the corner).
    const int side = int(std::clamp(std::floor(c / m), 0.0, 3.0));
    const double t = (c - side * m) / m;
    switch (side) {
      case 0: return {t, 0.0};
      case 1: return {1.0, t};
      case 2: return {1.0 - t, 1.0};
      default: return {0.0, 1.0 - t};
    }
  }
  if (c < w) return {std::max(c, 0.0) / m, 0.0};
  if (c < w + h) return {e.x, (c - w) / m};
  if (c < 2 * w + h) return {e.x - (c - w - h) / m, e.y};
  return {0.0, e.y - (c - 2 * w - h) / m};
}

SampleGrid regularGrid(GridShape shape) {
  checkGridSize(shape);
  SampleGrid g;
  g.width = shape.width;
  g.height = shape.height;
  const size_t count = size_t(g.width) * size_t(g.height);
  g.uv.resize(count);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) g.uv[g.index(x, y)] = g.regular(x, y);
  g.kind.assign(count, SnapKind::None);
  g.feature.assign(count, kInvalid);
  g.pass.assign(count, 0);
  return g;
}

SampleGrid alignGrid(const SurfaceMesh& mesh, const Features& features, const std::vector<Vec2>& uv, GridShape shape,
                     const SnapOptions& options, const SeamInfo* seam) {
  checkGridSize(shape);
  if (seam) {
    if (!seam->laidOutFor(shape.width, shape.height))
      throw Error(ErrorKind::InvalidArgument, "alignGrid: seam info of a " + std::to_string(seam->width) + " x " +
                                                  std::to_string(seam->height) + " grid for a " +
                                                  std::to_string(shape.width) + " x " + std::to_string(shape.height) + " one");
    const size_t border = shape.perimeter();
    if (seam->mate.size() != border || seam->fixed.size() != border)
      throw Error(ErrorKind::InvalidArgument, "alignGrid: seam info has " + std::to_string(seam->mate.size()) +
                                                  " mates and " + std::to_string(seam->fixed.size()) +
                                                  " fixed flags for " + std::to_string(border) + " border samples");
    for (uint32_t q : seam->mate)
      if (q != kInvalid && q >= border)
        throw Error(ErrorKind::InvalidArgument, "alignGrid: seam mate " + std::to_string(q) + " out of range");
  }
  if (uv.size() != mesh.numVertices())
    throw Error(ErrorKind::InvalidArgument, "alignGrid: " + std::to_string(uv.size()) + " uv for " +
                                                std::to_string(mesh.numVertices()) + " vertices");
  checkFeaturesMatch(mesh, features, "alignGrid");
  if (options.pass2 && !options.pass1) throw Error(ErrorKind::InvalidArgument, "alignGrid: edge pass 2 requires pass 1");
  for (size_t v = 0; v < uv.size(); ++v)
    if (!std::isfinite(uv[v].x) || !std::isfinite(uv[v].y))
      throw Error(ErrorKind::NonFinite, "alignGrid: vertex " + std::to_string(v) + ": non-finite uv");

  SampleGrid grid = regularGrid(shape);
  if (options.tiles < 0 || (options.tiles > 0 && ((shape.width - 1) % options.tiles != 0 || (shape.height - 1) % options.tiles != 0)))
    throw Error(ErrorKind::InvalidArgument, "alignGrid: " + std::to_string(options.tiles) + " tiles do not divide " +
                                                std::to_string(shape.width - 1) + " x " + std::to_string(shape.height - 1) + " quads");
  Aligner aligner(mesh, features, uv, grid, seam, options.tiles);
  if (options.corners) aligner.corners();
  if (options.pass1) aligner.edgePass(2);
  if (options.pass2) aligner.edgePass(3);
  if (options.untangle && options.tiles == 0) grid.stats.untangled = untangleGrid(mesh, features, uv, grid);
  return grid;
}

size_t untangleGrid(const SurfaceMesh& mesh, const Features& features, const std::vector<Vec2>& uv, SampleGrid& grid) {
  checkFeaturesMatch(mesh, features, "untangleGrid");
  if (uv.size() != mesh.numVertices())
    throw Error(ErrorKind::InvalidArgument, "untangleGrid: " + std::to_string(uv.size()) + " uv for " +
                                                std::to_string(mesh.numVertices()) + " vertices");
  const int W = grid.width, H = grid.height;
  if (W < 3 || H < 3) return 0;
  const Vec3 flat = mesh.flatNormal();
  const bool planar = flat != Vec3(0);

  // Reference normals, which say which way a grid triangle should face: the plane's, else per
  // face corner the sum of the area vectors of the faces in its wedge (the faces around the vertex
  // between two sharp edges: a CAD face's slivers weigh nothing, and a crease does not blend its
  // two sides).
  std::vector<Vec3> cornerNormal(3 * mesh.numFaces(), flat);
  if (!planar) {
    std::vector<Vec3> weight(mesh.numFaces());
    for (uint32_t f = 0; f < mesh.numFaces(); ++f) weight[f] = mesh.faceArea(Face(f)) * mesh.faceNormal(Face(f));
    std::vector<Halfedge> ring;
    std::vector<uint32_t> wedge;
    const auto close = [&](uint32_t v) {  // the faces in `wedge` share one normal
      Vec3 sum(0);
      for (uint32_t f : wedge) sum += weight[f];
      for (uint32_t f : wedge) {
        const auto fv = mesh.vertices(Face(f));
        const uint32_t k = fv[0].idx == v ? 0 : fv[1].idx == v ? 1 : 2;
        cornerNormal[3 * f + k] = glm::length(sum) > 0 ? glm::normalize(sum) : Vec3(0);
      }
      wedge.clear();
    };
    for (uint32_t v = 0; v < mesh.numVertices(); ++v) {
      // The outgoing half-edges counter-clockwise; the face of ring[i] and that of ring[i + 1]
      // share ring[i + 1]'s edge. Start at a sharp or boundary one, so no wedge wraps around.
      ring.clear();
      for (const Halfedge h : mesh.outgoing(Vertex(v))) {
        ring.push_back(h);
      }
      const auto split = [&](Halfedge g) { return features.isSharp(SurfaceMesh::edge(g)) || !mesh.face(g).valid(); };
      const size_t first = size_t(std::find_if(ring.begin(), ring.end(), split) - ring.begin()) % ring.size();
      for (size_t i = 0; i < ring.size(); ++i) {
        const Halfedge g = ring[(first + i) % ring.size()];
        if (i > 0 && features.isSharp(SurfaceMesh::edge(g))) close(v);
        if (mesh.face(g).valid()) wedge.push_back(mesh.face(g).idx);
      }
      close(v);
    }
  }
  // Sharp edges in uv, bucketed: a sample never moves across one (a crease inside the chart).
  std::vector<std::array<Vec2, 2>> creases;
  for (uint32_t e = 0; e < mesh.numEdges(); ++e)
    if (features.isSharp(Edge(e))) {
      const Halfedge h = mesh.halfedge(Edge(e), 0);
      creases.push_back({uv[mesh.fromVertex(h).idx], uv[mesh.toVertex(h).idx]});
    }
  const int cells = std::clamp(int(std::sqrt(double(creases.size()))), 1, 256);
  const auto cellOf = [&](double t) { return std::clamp(int(t * cells), 0, cells - 1); };
  std::vector<std::vector<uint32_t>> bucket(size_t(cells) * size_t(cells));
  for (uint32_t c = 0; c < creases.size(); ++c) {
    const Vec2 lo = glm::min(creases[c][0], creases[c][1]), hi = glm::max(creases[c][0], creases[c][1]);
    for (int y = cellOf(lo.y); y <= cellOf(hi.y); ++y)
      for (int x = cellOf(lo.x); x <= cellOf(hi.x); ++x) bucket[size_t(y) * size_t(cells) + size_t(x)].push_back(c);
  }
  const auto crossesCrease = [&](Vec2 a, Vec2 b) {  // touching counts
    const Vec2 lo = glm::min(a, b), hi = glm::max(a, b);
    double at[2];
    bool collinear = false;
    for (int y = cellOf(lo.y); y <= cellOf(hi.y); ++y)
      for (int x = cellOf(lo.x); x <= cellOf(hi.x); ++x)
        for (uint32_t c : bucket[size_t(y) * size_t(cells) + size_t(x)])
          if (intersect(creases[c][0], creases[c][1], a, b, at, collinear) > 0) return true;
    return false;
  };

  const UvLocator onUv(mesh, uv);
  // Points farther than `tolerance` outside `box` are off the mesh: tested before locate(), whose
  // nearest-triangle search would scan most of the mesh for them.
  const auto inBox = [](const std::array<Vec2, 2>& box, Vec2 q, double tolerance) {
    return q.x >= box[0].x - tolerance && q.x <= box[1].x + tolerance && q.y >= box[0].y - tolerance &&
           q.y <= box[1].y + tolerance;
  };
  const auto boxOf = [](const std::vector<Vec2>& points) {
    std::array<Vec2, 2> box{Vec2(std::numeric_limits<double>::max()), Vec2(-std::numeric_limits<double>::max())};
    for (const Vec2& q : points) box[0] = glm::min(box[0], q), box[1] = glm::max(box[1], q);
    return box;
  };
  const std::array<Vec2, 2> uvBox = boxOf(uv);
  const auto mix = [&](const UvLocator::Hit& hit, const auto& at) {
    const auto fv = mesh.vertices(hit.face);
    return hit.bary[0] * at[fv[0].idx] + hit.bary[1] * at[fv[1].idx] + hit.bary[2] * at[fv[2].idx];
  };
  // A planar mesh moves its samples on its plane (t0, t1): point location there gives the uv.
  const std::array<Vec3, 2> axes = planeBasis(planar ? flat : Vec3(0, 0, 1));
  std::vector<Vec2> plane;
  double inside = 0;  // a point located this far off is outside the mesh
  std::optional<UvLocator> onPlane;
  std::array<Vec2, 2> planeBox{};
  if (planar) {
    for (const Vec3& p : mesh.positions()) plane.push_back(Vec2(glm::dot(p, axes[0]), glm::dot(p, axes[1])));
    planeBox = boxOf(plane);
    inside = 1e-9 * glm::length(planeBox[1] - planeBox[0]);
    onPlane.emplace(mesh, plane);
  }

  // A sample's place on the surface: position and reference normal.
  struct Place {
    Vec3 p, normal;
  };
  const auto placeOf = [&](const UvLocator::Hit& hit) {
    const size_t c = 3 * size_t(hit.face.idx);
    Place place{mix(hit, mesh.positions()),
                hit.bary[0] * cornerNormal[c] + hit.bary[1] * cornerNormal[c + 1] + hit.bary[2] * cornerNormal[c + 2]};
    if (glm::length(place.normal) > 0) place.normal = glm::normalize(place.normal);
    return place;
  };
  std::vector<Place> at(grid.uv.size());
  for (size_t s = 0; s < at.size(); ++s) at[s] = placeOf(onUv.locate(grid.uv[s]));

  // The uv of a point near the surface, seen from sample s: on a plane by point location; on a
  // curved mesh by Gauss-Newton steps through the faces' affine maps (least squares in each
  // face's barycentric frame). False when it leaves the mesh.
  struct Moved {
    Vec2 uv;
    Place place;
  };
  const auto locateNear = [&](size_t s, const Vec3& target, Moved& out) {
    if (planar) {
      const Vec2 q(glm::dot(target, axes[0]), glm::dot(target, axes[1]));
      if (!inBox(planeBox, q, inside)) return false;
      const UvLocator::Hit hit = onPlane->locate(q);
      if (!(glm::length(mix(hit, plane) - q) <= inside)) return false;
      out = {mix(hit, uv), placeOf(hit)};
      return true;
    }
    Vec2 u = grid.uv[s];
    UvLocator::Hit hit = onUv.locate(u);
    for (int step = 0; step < 4; ++step) {
      const auto fv = mesh.vertices(hit.face);
      const Vec3 p0 = mesh.position(fv[0]), e1 = mesh.position(fv[1]) - p0, e2 = mesh.position(fv[2]) - p0;
      const Vec3 r = target - mix(hit, mesh.positions());
      const double g11 = glm::dot(e1, e1), g12 = glm::dot(e1, e2), g22 = glm::dot(e2, e2), det = g11 * g22 - g12 * g12;
      if (!(det > 1e-12 * g11 * g22)) break;  // a sliver or degenerate face: stay where the steps got
      const double b1 = (g22 * glm::dot(e1, r) - g12 * glm::dot(e2, r)) / det, b2 = (g11 * glm::dot(e2, r) - g12 * glm::dot(e1, r)) / det;
      const Vec2 du = b1 * (uv[fv[1].idx] - uv[fv[0].idx]) + b2 * (uv[fv[2].idx] - uv[fv[0].idx]);
      u += du;
      if (!inBox(uvBox, u, 1e-9)) return false;
      hit = onUv.locate(u);
      if (!(glm::length(mix(hit, uv) - u) <= 1e-9)) return false;
      if (glm::length(du) < 1e-12) break;
    }
    out = {u, placeOf(hit)};
    return true;
  };

  // A quad's folds: the fewer triangles facing against the reference normals (or flat) of its
  // two diagonals; and the smallest area (times the normals' sum) of that diagonal's triangles.
  const auto area = [&](size_t a, size_t b, size_t c) {
    return glm::dot(glm::cross(at[b].p - at[a].p, at[c].p - at[a].p), at[a].normal + at[b].normal + at[c].normal);
  };
  struct Score {
    int folds = 0;
    double smallest = std::numeric_limits<double>::max();
  };
  const auto quad = [&](int x, int y, Score& score) {
    const size_t a = grid.index(x, y), b = grid.index(x + 1, y), c = grid.index(x + 1, y + 1), d = grid.index(x, y + 1);
    const double ac0 = area(a, b, c), ac1 = area(a, c, d), bd0 = area(a, b, d), bd1 = area(b, c, d);
    const int ac = (ac0 <= 0) + (ac1 <= 0), bd = (bd0 <= 0) + (bd1 <= 0);
    const double small = ac < bd || (ac == bd && std::min(ac0, ac1) >= std::min(bd0, bd1)) ? std::min(ac0, ac1) : std::min(bd0, bd1);
    score.folds += std::min(ac, bd);
    score.smallest = std::min(score.smallest, small);
  };
  const auto around = [&](int x, int y) {  // the quads of sample (x, y)
    Score score;
    for (int qy = std::max(0, y - 1); qy <= std::min(H - 2, y); ++qy)
      for (int qx = std::max(0, x - 1); qx <= std::min(W - 2, x); ++qx) quad(qx, qy, score);
    return score;
  };
  const auto free = [&](int x, int y) {
    return x > 0 && y > 0 && x < W - 1 && y < H - 1 && grid.kind[grid.index(x, y)] == SnapKind::None;
  };
  size_t moves = 0;
  const auto totalFolds = [&] {
    Score score;
    for (int y = 0; y + 1 < H; ++y)
      for (int x = 0; x + 1 < W; ++x) quad(x, y, score);
    return score.folds;
  };
  // A planar mesh without creases inside: where the grid folds, its free samples are placed
  // first by Tutte's barycentric embedding on the plane (each the mean of its 4 neighbours, the
  // others fixed), which folds no quad when the fixed border is convex; kept when every sample
  // lands on the mesh and fewer quads fold.
  if (planar && creases.empty()) {
    const int before = totalFolds();
    if (before > 0) {
      std::vector<int> unknown(grid.uv.size(), -1);
      int count = 0;
      for (int y = 1; y + 1 < H; ++y)
        for (int x = 1; x + 1 < W; ++x)
          if (free(x, y)) unknown[grid.index(x, y)] = count++;
      Eigen::SparseMatrix<double> A(count, count);
      Eigen::MatrixXd b = Eigen::MatrixXd::Zero(count, 2);
      std::vector<Eigen::Triplet<double>> entries;
      for (int y = 1; y + 1 < H; ++y)
        for (int x = 1; x + 1 < W; ++x) {
          const int i = unknown[grid.index(x, y)];
          if (i < 0) continue;
          entries.emplace_back(i, i, 4.0);
          for (int k = 0; k < 8; k += 2) {
            const size_t t = grid.index(x + conv::kDirDx[k], y + conv::kDirDy[k]);
            if (unknown[t] >= 0) {
              entries.emplace_back(i, unknown[t], -1.0);
            } else {
              b(i, 0) += glm::dot(at[t].p, axes[0]);
              b(i, 1) += glm::dot(at[t].p, axes[1]);
            }
          }
        }
      A.setFromTriplets(entries.begin(), entries.end());
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
      if (count > 0) solver.compute(A);
      if (count > 0 && solver.info() == Eigen::Success) {
        const Eigen::MatrixXd q = solver.solve(b);
        std::vector<Place> kept = at;
        std::vector<Vec2> uvKept = grid.uv;
        bool landed = solver.info() == Eigen::Success;
        for (size_t s = 0; s < grid.uv.size() && landed; ++s) {
          const int i = unknown[s];
          if (i < 0) continue;
          Moved dest;
          landed = locateNear(s, q(i, 0) * axes[0] + q(i, 1) * axes[1], dest);
          if (landed) at[s] = dest.place, grid.uv[s] = dest.uv;
        }
        if (landed && totalFolds() < before) {
          moves += size_t(count);
        } else {
          at = std::move(kept);
          grid.uv = std::move(uvKept);
        }
      }
    }
  }
  int reach = 0;
  std::vector<uint8_t> candidate(grid.uv.size());
  for (int round = 0; round < 64; ++round) {
    std::fill(candidate.begin(), candidate.end(), uint8_t(0));
    bool any = false;
    for (int y = 0; y + 1 < H; ++y)
      for (int x = 0; x + 1 < W; ++x) {
        Score score;
        quad(x, y, score);
        if (score.folds == 0) continue;
        any = true;
        for (int cy = y - reach; cy <= y + 1 + reach; ++cy)
          for (int cx = x - reach; cx <= x + 1 + reach; ++cx)
            if (free(cx, cy)) candidate[grid.index(cx, cy)] = 1;
      }
    if (!any) break;
    bool moved = false;
    for (int y = 1; y + 1 < H; ++y)
      for (int x = 1; x + 1 < W; ++x) {
        const size_t s = grid.index(x, y);
        if (!candidate[s]) continue;
        const Place from = at[s];
        const auto tangent = [&](const Vec3& d) { return d - glm::dot(d, from.normal) * from.normal; };
        Vec3 mean(0), mean4(0);
        double spread = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if (dx != 0 || dy != 0) {
              const Vec3 q = at[grid.index(x + dx, y + dy)].p;
              mean += q / 8.0;
              if (dx == 0 || dy == 0) mean4 += q / 4.0, spread += glm::length(tangent(q - from.p)) / 4.0;
            }
        const Score before = around(x, y);
        // Candidates: towards the means of the 8 and of the 4 neighbours, then a compass search
        // in the tangent plane (8 directions, steps from the mean neighbour distance down by
        // halves).
        std::vector<Vec3> tries;
        for (double step : {1.0, 0.5, 0.25})
          tries.push_back(from.p + step * tangent(mean - from.p)), tries.push_back(from.p + step * tangent(mean4 - from.p));
        const std::array<Vec3, 2> dirs = planar || !(glm::length(from.normal) > 0) ? axes : planeBasis(from.normal);
        for (double h = spread; h > 0.01 * spread; h *= 0.5)
          for (int k = 0; k < 8; ++k) {
            const double a = k * std::numbers::pi / 4;
            tries.push_back(from.p + h * (std::cos(a) * dirs[0] + std::sin(a) * dirs[1]));
          }
        for (const Vec3& to : tries) {
          Moved dest;
          if (!locateNear(s, to, dest) || crossesCrease(grid.uv[s], dest.uv)) continue;
          at[s] = dest.place;
          const Score after = around(x, y);
          if (after.folds < before.folds || (after.folds == before.folds && after.smallest > before.smallest && before.folds > 0)) {
            grid.uv[s] = dest.uv;
            ++moves;
            moved = true;
            break;
          }
          at[s] = from;
        }
      }
    if (!moved && ++reach > 3) break;
  }
  return moves;
}

size_t countUncapturedCrossings(const SurfaceMesh& mesh, const Features& features, const std::vector<Vec2>& uv,
                                const SampleGrid& grid, double tolerance) {
  checkFeaturesMatch(mesh, features, "countUncapturedCrossings");
  if (uv.size() != mesh.numVertices() || grid.width < 2 || grid.height < 2 ||
      grid.uv.size() != size_t(grid.width) * size_t(grid.height))
    throw Error(ErrorKind::InvalidArgument, "countUncapturedCrossings: mismatched mesh, uv, features or grid");
  const double reach = gridReach(grid);
  size_t count = 0;
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (!features.sharp[e]) continue;
    Halfedge h = mesh.halfedge(Edge(e), 0);
    Vec2 a = uv[mesh.fromVertex(h).idx], b = uv[mesh.toVertex(h).idx];
    intersectGrid(grid, a, b, reach, [&](const double* params, int k, bool collinear, size_t s, size_t t) {
      if (collinear) return;  // running along a grid edge is sampled correctly
      for (int i = 0; i < k; ++i) {
        Vec2 p = a + (b - a) * params[i];
        if (glm::distance(p, grid.uv[s]) > tolerance && glm::distance(p, grid.uv[t]) > tolerance) ++count;
      }
    });
  }
  return count;
}

}  // namespace gim
