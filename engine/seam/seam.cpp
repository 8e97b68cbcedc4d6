#include "seam/seam.h"

#include <algorithm>
#include <map>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <unordered_map>

#include "core/error.h"

namespace gim {
namespace {

uint64_t directed(uint32_t a, uint32_t b) { return uint64_t(a) << 32 | b; }
uint64_t undirected(uint32_t a, uint32_t b) { return directed(std::min(a, b), std::max(a, b)); }

// Same tolerance as parameterizeWithBoundary, so that both agree on which side a vertex is on.
uint8_t sideMask(Vec2 p, Vec2 extent) {
  constexpr double tol = 1e-9;
  return uint8_t((std::abs(p.y) <= tol ? 1 : 0) | (std::abs(p.x - extent.x) <= tol ? 2 : 0) |
                 (std::abs(p.y - extent.y) <= tol ? 4 : 0) | (std::abs(p.x) <= tol ? 8 : 0));
}

// Whole numbers of spacings per segment, proportional to length, summing to `total`: a pair's
// segments count twice. Floors (at least the minimum) first, then largest remainders take one more, or
// while over, smallest remainders give one back.
std::vector<uint32_t> distributeSpacings(const std::vector<double>& length, const std::vector<int>& weight,
                                         const std::vector<uint32_t>& minimum, uint32_t total) {
  const size_t m = length.size();
  double weighted = 0, weights = 0;
  for (size_t i = 0; i < m; ++i) weighted += weight[i] * length[i], weights += weight[i];
  std::vector<double> ideal(m);
  std::vector<uint32_t> count(m);
  long long sum = 0;
  for (size_t i = 0; i < m; ++i) {
    ideal[i] = weighted > 0 ? double(total) * length[i] / weighted : double(total) / weights;
    count[i] = std::max(minimum[i], uint32_t(std::floor(ideal[i])));
    sum += weight[i] * count[i];
  }
  long long left = (long long)total - sum;
  std::vector<size_t> order(m);
  for (size_t i = 0; i < m; ++i) order[i] = i;
  for (int round = 0; left != 0 && round < 8; ++round) {
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      const double ra = ideal[a] - count[a], rb = ideal[b] - count[b];
      if (ra != rb) return left > 0 ? ra > rb : ra < rb;
      return a < b;
    });
    bool changed = false;
    for (size_t i : order) {
      if (left > 0 && weight[i] <= left) {
        ++count[i];
        left -= weight[i];
        changed = true;
      } else if (left < 0 && count[i] > minimum[i] && weight[i] <= -left) {
        --count[i];
        left += weight[i];
        changed = true;
      }
    }
    if (!changed && left < 0) {  // one spacing too many and only pairs can give: give two
      for (size_t i : order)
        if (count[i] > minimum[i]) {
          --count[i];
          left += weight[i];
          changed = true;
          break;
        }
    }
    if (!changed) break;
  }
  if (left != 0)
    throw Error(ErrorKind::InvalidArgument, "cannot lay the cut's " + std::to_string(m) + " boundary segments on " +
                                                std::to_string(total) + " border spacings");
  return count;
}

uint32_t thirdVertex(const Triangle& t, uint32_t a, uint32_t b) {
  for (int k = 0; k < 3; ++k)
    if (t[k] == a && t[(k + 1) % 3] == b) return t[(k + 2) % 3];
  return kInvalid;
}

// A triangle soup being split: directed edge -> face, and undirected edge -> input edge.
struct Soup {
  std::vector<Vec3> points;
  std::vector<Triangle> tris;
  std::unordered_map<uint64_t, uint32_t> faceOf;
  std::unordered_map<uint64_t, uint32_t> inputEdge;

  void addFace(uint32_t f) {
    for (int k = 0; k < 3; ++k) faceOf[directed(tris[f][k], tris[f][(k + 1) % 3])] = f;
  }
  uint32_t inputEdgeOf(uint32_t a, uint32_t b) const {
    auto it = inputEdge.find(undirected(a, b));
    return it == inputEdge.end() ? kInvalid : it->second;
  }
  // Splits the edge a -> b of face f (and b -> a of its other face, if any) at new vertex m.
  void split(uint32_t a, uint32_t b, uint32_t m) {
    const uint32_t parent = inputEdgeOf(a, b);
    for (auto [u, v] : {std::pair(a, b), std::pair(b, a)}) {
      auto it = faceOf.find(directed(u, v));
      if (it == faceOf.end()) continue;
      const uint32_t f = it->second, c = thirdVertex(tris[f], u, v);
      faceOf.erase(it);
      tris[f] = {u, m, c};
      tris.push_back({m, v, c});
      addFace(f);
      addFace(uint32_t(tris.size() - 1));
    }
    if (parent != kInvalid) inputEdge[undirected(a, m)] = inputEdge[undirected(m, b)] = parent;
  }
};

Vec3 pointOnPath(const SurfaceMesh& input, const SeamSegment& c, double f) {
  if (!(f > 0)) return input.position(Vertex(c.path.front()));
  if (f >= 1) return input.position(Vertex(c.path.back()));
  const size_t j = size_t(std::upper_bound(c.fraction.begin(), c.fraction.end(), f) - c.fraction.begin()) - 1;
  if (c.fraction[j] == f || j + 1 >= c.path.size()) return input.position(Vertex(c.path[j]));
  const double t = (f - c.fraction[j]) / (c.fraction[j + 1] - c.fraction[j]);
  const uint32_t a = c.path[j], b = c.path[j + 1];
  const Vec3 pa = input.position(Vertex(a)), pb = input.position(Vertex(b));
  return a < b ? pa + t * (pb - pa) : pb + (1.0 - t) * (pa - pb);
}

// Border positions of `out` (size, segments set): their segment, mate, the sample across the seam
// ahead, what may not move.
void fillBorder(SeamLayout& out) {
  const GridShape shape = out.shape();
  const uint32_t M = shape.perimeter();
  const uint32_t S = uint32_t(out.segments.size());
  SeamInfo& info = out.seams;
  info.width = shape.width;
  info.height = shape.height;
  out.segmentOf.resize(M);
  info.mate.assign(M, kInvalid);
  info.ahead.assign(M, kInvalid);
  info.fixed.assign(M, 0);
  for (uint32_t i = 0; i < S; ++i) {
    const SeamSegment& s = out.segments[i];
    for (uint32_t p = s.start; p < s.start + s.spacings; ++p) {
      out.segmentOf[p] = i;
      if (s.mate != kInvalid) {
        const uint32_t across = (out.segments[s.mate].start + s.spacings - (p - s.start)) % M;
        info.ahead[p] = across;
        if (p != s.start) info.mate[p] = across;
      }
      if (p == s.start || shape.isCorner(p) || s.prescribed) info.fixed[p] = 1;
    }
  }
  for (int k = 0; k < 4; ++k)
    if (const uint32_t corner = shape.corner(k); info.mate[corner] != kInvalid) info.fixed[info.mate[corner]] = 1;
}

// The ring position to start from (uv (0,0)) for a chart whose whole boundary is chart border
// paths (no cut), and the rectangle's width: of the nodes, the one that puts the four corners on
// the most convex border points. A corner on a reflex point of the border (a chart's L turn, or
// the inner side of a neighbour's corner) folds its corner quad over the neighbour's; with the
// lowest node as the start that happened wherever a chart had fewer than four convex nodes.
// The score of a start: the sum of the chart's interior angles at the four corner samples (pi
// inside an edge), reflex ones counted 10 more. A square has its sides n - 1; with `rectangle`
// the sides may be n - 1 +- d spacings, d as large as keeps (n^2 - d^2) >= 0.9 n^2 samples (at
// most a tenth fewer than the square's; about 1.9 : 1): the corners then find the chart's own
// where its opposite sides have equal spacings. Ties: the side closest to a square's,
// `fallback`, the lowest vertex.
struct StartChoice {
  size_t start;
  GridShape shape;
};
template <class Orig>
StartChoice convexStart(const SurfaceMesh& disk, const std::vector<uint32_t>& ring, const std::vector<uint32_t>& mate,
                        const std::vector<uint8_t>& nodeVertex, const Orig& orig, const ChartBorder& border, int n,
                        bool rectangle, size_t fallbackStart) {
  const size_t L = ring.size();
  const StartChoice fallback{fallbackStart, GridShape::square(n)};
  for (uint32_t m : mate)
    if (m != kInvalid) return fallback;
  std::unordered_map<uint64_t, uint32_t> pathOf;
  const auto directed = [](uint32_t a, uint32_t b) { return uint64_t(a) << 32 | b; };
  for (uint32_t q = 0; q < border.paths.size(); ++q) {
    const ChartBorderPath& bp = border.paths[q];
    if (bp.vertices.size() < 2) return fallback;
    pathOf[directed(bp.vertices[0], bp.vertices[1])] = q;
    pathOf[directed(bp.vertices.back(), bp.vertices[bp.vertices.size() - 2])] = q;
  }
  // Segments from each node: ring start, spacings, and the interior angle at each of its
  // sample points but the last (the next segment's first).
  struct Segment {
    size_t start;
    std::vector<double> angle;
  };
  std::vector<Segment> segments;
  uint32_t total = 0;
  for (size_t j = 0; j < L; ++j) {
    if (!nodeVertex[orig(ring[j])]) continue;
    const auto it = pathOf.find(directed(orig(ring[j]), orig(ring[(j + 1) % L])));
    if (it == pathOf.end()) return fallback;
    const ChartBorderPath& bp = border.paths[it->second];
    const bool reversed = bp.vertices[0] != orig(ring[j]);
    Segment seg{j, {}};
    const size_t len = bp.vertices.size();
    for (uint32_t k = 0; k < bp.spacings; ++k) {
      const double t = double(k) / bp.spacings;
      double angle = std::numbers::pi;
      for (size_t i = 0; i < len; ++i) {
        const double f = reversed ? 1.0 - bp.fraction[len - 1 - i] : bp.fraction[i];
        if (std::abs(f - t) <= 1e-9) angle = disk.angleSum(Vertex(ring[(j + i) % L]));
      }
      seg.angle.push_back(angle);
    }
    total += bp.spacings;
    segments.push_back(std::move(seg));
  }
  const uint32_t side = uint32_t(n - 1), half = 2 * side;
  if (segments.empty() || total != 4 * side) return fallback;
  std::vector<double> angles;  // per border sample, from the first segment's start
  for (const Segment& seg : segments) angles.insert(angles.end(), seg.angle.begin(), seg.angle.end());
  // A rectangle of the same perimeter holds fewer samples than the square, (n^2 - d^2) for sides
  // n - 1 +- d: at most a tenth fewer.
  uint32_t d = 0;
  while (rectangle && d + 1 < side && double((side + 1) * (side + 1) - (d + 1) * (d + 1)) >= 0.9 * double((side + 1) * (side + 1))) ++d;
  const uint32_t lo = side - d, hi = side + d;
  StartChoice best = fallback;
  double bestScore = std::numeric_limits<double>::infinity();
  uint32_t bestOff = 0;
  for (uint32_t w = lo; w <= hi; ++w) {
    const uint32_t off = w > side ? w - side : side - w;  // distance from the square
    for (size_t i = 0, at = 0; i < segments.size(); at += segments[i].angle.size(), ++i) {
      double score = 0;
      for (uint32_t c : {0u, w, half, half + w}) {
        const double a = angles[(at + c) % angles.size()];
        score += a + (a > std::numbers::pi + 1e-3 ? 10.0 : 0.0);
      }
      const size_t j = segments[i].start;
      const bool tie = std::abs(score - bestScore) <= 1e-9;
      const bool better =
          score < bestScore - 1e-9 ||
          (tie && (off < bestOff ||
                   (off == bestOff && (j == fallbackStart ||
                                       (best.start != fallbackStart && orig(ring[j]) < orig(ring[best.start]))))));
      if (better) best = {j, {int(w) + 1, int(half - w) + 1}}, bestScore = std::min(score, bestScore), bestOff = off;
    }
  }
  return best;
}

}  // namespace

Vec3 seamPoint(const SurfaceMesh& input, const SeamLayout& layout, uint32_t segment, double along) {
  const SeamSegment& s = layout.segments.at(segment);
  const double k = s.spacings;
  along = std::clamp(along, 0.0, k);
  const SeamSegment& c = s.canonical ? s : layout.segments.at(s.mate);
  double a = s.canonical ? along : k - along;
  if (c.reversed) a = k - a;
  return pointOnPath(input, c, a / k);
}

SeamLayout layoutSeams(const SurfaceMesh& input, const Features& features, const CutMesh& cut, int n,
                       const ChartBorder* border, bool rectangle) {
  if (n < 3) throw Error(ErrorKind::InvalidArgument, "seam layout: resolution " + std::to_string(n) + " is below 3");
  const SurfaceMesh& disk = cut.disk;
  if (cut.original.size() != disk.numVertices() || cut.mate.size() != disk.numHalfedges() ||
      disk.numFaces() != input.numFaces())
    throw Error(ErrorKind::InvalidArgument, "seam layout: the cut mesh was not cut from this mesh");
  for (uint32_t o : cut.original)
    if (o >= input.numVertices())
      throw Error(ErrorKind::InvalidArgument, "seam layout: cut vertex copies input vertex " + std::to_string(o) +
                                                  " of " + std::to_string(input.numVertices()));
  checkFeaturesMatch(input, features, "seam layout");
  const auto loops = disk.boundaryLoops();
  if (loops.size() != 1 || disk.eulerCharacteristic() != 1 || disk.numComponents() != 1)
    throw Error(ErrorKind::Topology, "seam layout: the cut mesh is not a disk (" + std::to_string(loops.size()) +
                                         " boundary loops)");

  // The boundary counter-clockwise: ring edge j runs ring[j] -> ring[j + 1], the opposite of the
  // (clockwise) boundary half-edge loop[L - 1 - j].
  const std::vector<Halfedge>& loop = loops[0];
  const size_t L = loop.size();
  std::vector<uint32_t> ringOf(disk.numHalfedges(), kInvalid);
  for (size_t j = 0; j < L; ++j) ringOf[loop[L - 1 - j].idx] = uint32_t(j);
  std::vector<uint32_t> ring0(L), mate0(L);
  for (size_t j = 0; j < L; ++j) {
    const Halfedge b = loop[L - 1 - j];
    ring0[j] = disk.toVertex(b).idx;
    const uint32_t m = cut.mate[b.idx];
    mate0[j] = m == kInvalid ? kInvalid : ringOf[m];
    if (m != kInvalid && mate0[j] == kInvalid)
      throw Error(ErrorKind::Topology, "seam layout: the mate of boundary half-edge " + std::to_string(b.idx) +
                                           " is not on the boundary");
  }
  const auto orig = [&](uint32_t v) { return cut.original[v]; };

  // Cut nodes: input vertices whose cut valence (mated ring edges count half) is not 2.
  std::vector<uint32_t> valence2(input.numVertices(), 0);
  for (size_t j = 0; j < L; ++j) {
    const uint32_t w = mate0[j] == kInvalid ? 2 : 1;
    valence2[orig(ring0[j])] += w;
    valence2[orig(ring0[(j + 1) % L])] += w;
  }
  std::vector<uint8_t> nodeVertex(input.numVertices(), 0);
  if (border && border->node.size() != input.numVertices())
    throw Error(ErrorKind::InvalidArgument, "seam layout: the chart border has " + std::to_string(border->node.size()) +
                                                " node flags for " + std::to_string(input.numVertices()) + " vertices");
  bool anyNode = false;
  for (size_t j = 0; j < L; ++j)
    if (valence2[orig(ring0[j])] != 4 || (border && border->node[orig(ring0[j])]))
      nodeVertex[orig(ring0[j])] = 1, anyNode = true;
  size_t r0 = L;
  for (size_t j = 0; j < L; ++j)
    if ((!anyNode || nodeVertex[orig(ring0[j])]) && (r0 == L || orig(ring0[j]) < orig(ring0[r0]))) r0 = j;
  if (!anyNode) nodeVertex[orig(ring0[r0])] = 1;
  GridShape shape = GridShape::square(n);
  if (border && anyNode) {
    const StartChoice choice = convexStart(disk, ring0, mate0, nodeVertex, orig, *border, n, rectangle, r0);
    r0 = choice.start;
    shape = choice.shape;
  }

  std::vector<uint32_t> ring(L), ringMate(L);
  for (size_t j = 0; j < L; ++j) {
    ring[j] = ring0[(j + r0) % L];
    const uint32_t m = mate0[(j + r0) % L];
    ringMate[j] = m == kInvalid ? kInvalid : uint32_t((m + L - r0) % L);
  }

  SeamLayout out;
  out.width = shape.width;
  out.height = shape.height;
  // Segments: ring edges between consecutive node copies.
  std::vector<size_t> first;  // ring index of each segment's first vertex; first.back() == L
  for (size_t j = 0; j < L; ++j)
    if (nodeVertex[orig(ring[j])]) first.push_back(j);
  first.push_back(L);
  const size_t S = first.size() - 1;
  std::vector<uint32_t> segOfEdge(L);
  for (size_t i = 0; i < S; ++i)
    for (size_t j = first[i]; j < first[i + 1]; ++j) segOfEdge[j] = uint32_t(i);
  const uint32_t M = shape.perimeter();  // 4 (n - 1) either way
  out.segments.resize(S);
  const auto edgeLength = [&](size_t j) {
    return glm::length(disk.position(Vertex(ring[(j + 1) % L])) - disk.position(Vertex(ring[j])));
  };
  std::vector<double> length(S, 0.0);
  std::vector<int> weight(S, 1);
  std::vector<size_t> items;  // canonical segments
  for (size_t i = 0; i < S; ++i) {
    SeamSegment& s = out.segments[i];
    const size_t a = first[i], e = first[i + 1];
    if (ringMate[a] == kInvalid) {
      for (size_t j = a; j < e; ++j)
        if (ringMate[j] != kInvalid)
          throw Error(ErrorKind::Topology, "seam layout: boundary segment " + std::to_string(i) + " is partly cut");
      items.push_back(i);
      continue;
    }
    const uint32_t mi = segOfEdge[ringMate[a]];
    const size_t ma = first[mi], me = first[mi + 1];
    bool paired = mi != i && me - ma == e - a;
    for (size_t t = 0; paired && t < e - a; ++t) paired = ringMate[a + t] == me - 1 - t;
    if (!paired)
      throw Error(ErrorKind::Topology, "seam layout: the two sides of cut path " + std::to_string(i) + " do not pair up");
    s.mate = mi;
    s.canonical = i < mi;
    if (s.canonical) {
      items.push_back(i);
      weight[i] = 2;
      out.cutEdges += e - a;
    }
  }
  // Chart border paths by their first directed edge, either way round.
  std::unordered_map<uint64_t, std::pair<uint32_t, bool>> borderPath;
  if (border)
    for (uint32_t q = 0; q < border->paths.size(); ++q) {
      const ChartBorderPath& bp = border->paths[q];
      const size_t len = bp.vertices.size();
      if (len < 2 || bp.fraction.size() != len || bp.spacings == 0)
        throw Error(ErrorKind::InvalidArgument, "seam layout: chart border path " + std::to_string(q) + " is malformed");
      borderPath[directed(bp.vertices[0], bp.vertices[1])] = {q, false};
      borderPath[directed(bp.vertices[len - 1], bp.vertices[len - 2])] = {q, true};
    }
  uint32_t prescribedSpacings = 0;
  for (size_t i : items) {
    SeamSegment& s = out.segments[i];
    const size_t a = first[i], e = first[i + 1];
    if (border && s.mate == kInvalid) {
      const auto it = borderPath.find(directed(orig(ring[a]), orig(ring[(a + 1) % L])));
      if (it == borderPath.end())
        throw Error(ErrorKind::InvalidArgument, "seam layout: boundary segment from vertex " +
                                                    std::to_string(orig(ring[a])) + " is not a chart border path");
      const ChartBorderPath& bp = border->paths[it->second.first];
      const bool rev = it->second.second;
      const size_t len = bp.vertices.size();
      bool same = len == e - a + 1;
      for (size_t t = 0; same && t < len; ++t) same = orig(ring[(a + t) % L]) == bp.vertices[rev ? len - 1 - t : t];
      if (!same)
        throw Error(ErrorKind::InvalidArgument, "seam layout: boundary segment from vertex " +
                                                    std::to_string(orig(ring[a])) + " does not follow its border path");
      s.path = bp.vertices;
      s.fraction = bp.fraction;
      s.prescribed = true;
      s.reversed = rev;
      s.spacings = bp.spacings;
      prescribedSpacings += bp.spacings;
      for (size_t j = a; j < e; ++j) length[i] += edgeLength(j);
      continue;
    }
    std::vector<double> cum{0.0};
    for (size_t j = a; j < e; ++j) cum.push_back(cum.back() + edgeLength(j));
    length[i] = cum.back();
    if (s.mate != kInvalid) out.seamLength += length[i];
    for (size_t j = a; j <= e; ++j) {
      s.path.push_back(orig(ring[j % L]));
      s.fraction.push_back(j == e ? 1.0 : cum.back() > 0 ? cum[j - a] / cum.back() : double(j - a) / double(e - a));
    }
  }
  // An input boundary loop (from a node back to it) keeps at least 3 spacings: with 2 its
  // reconstruction would close up into a sliver. So does a cut loop (below).
  std::vector<double> itemLength;
  std::vector<int> itemWeight;
  std::vector<uint32_t> itemMinimum;
  uint32_t needed = 0;
  std::vector<size_t> free;
  for (size_t i : items)
    if (!out.segments[i].prescribed) free.push_back(i);
  if (prescribedSpacings + (free.empty() ? 0 : 1) > M || (free.empty() && prescribedSpacings != M))
    throw Error(ErrorKind::InvalidArgument, "resolution " + std::to_string(n) + " does not fit the chart's border: " +
                                                std::to_string(prescribedSpacings) + " spacings given of the " +
                                                std::to_string(M) + " border spacings");
  // Two segments between the same two nodes (a cut cycle of two paths around a handle) keep at
  // least 2 spacings each, and a cut loop (from a node back to it) 3 like a boundary loop: with 1
  // both are the same chord, with 2 the loop's halves are, four triangles on one edge after
  // welding (the slab of genus 10 at 33^2).
  // Where those do not fit the border, only input boundary loops keep 3 (the cut's chords may
  // then coincide: a grid too small for the cut, which the caller may bake larger).
  std::map<std::pair<uint32_t, uint32_t>, int> between;
  const auto ends = [&](const SeamSegment& s) { return std::minmax(s.path.front(), s.path.back()); };
  for (size_t i : free) ++between[ends(out.segments[i])];
  // Each free segment's minimum, with the parallel-path and cut-loop rule (`strict`) or without.
  const auto minimums = [&](bool strict) {
    itemMinimum.clear();
    needed = 0;
    for (size_t i : free) {
      const SeamSegment& s = out.segments[i];
      const bool loop = s.path.front() == s.path.back();
      const uint32_t least = strict ? (loop ? 3 : between[ends(s)] > 1 ? 2 : 1) : (loop && s.mate == kInvalid ? 3 : 1);
      itemMinimum.push_back(least);
      needed += uint32_t(weight[i]) * least;
    }
  };
  for (size_t i : free) {
    itemLength.push_back(length[i]);
    itemWeight.push_back(weight[i]);
  }
  minimums(true);
  if (needed + prescribedSpacings > M) minimums(false);
  if (needed + prescribedSpacings > M)
    throw Error(ErrorKind::InvalidArgument, "resolution " + std::to_string(n) + " is too small for this cut: its " +
                                                std::to_string(S) + " boundary segments need at least " +
                                                std::to_string(needed + prescribedSpacings) + " of the " +
                                                std::to_string(M) + " border spacings");
  const std::vector<uint32_t> counts =
      free.empty() ? std::vector<uint32_t>{}
                   : distributeSpacings(itemLength, itemWeight, itemMinimum, M - prescribedSpacings);
  for (size_t k = 0; k < free.size(); ++k) {
    SeamSegment& s = out.segments[free[k]];
    s.spacings = counts[k];
    if (s.mate != kInvalid) out.segments[s.mate].spacings = counts[k];
  }
  for (size_t i = 0, start = 0; i < S; ++i) {
    out.segments[i].start = uint32_t(start);
    start += out.segments[i].spacings;
  }

  // Perimeter coordinates of the ring's vertices, measured along the canonical segment for both.
  std::vector<double> coord(L, 0.0);
  for (size_t i = 0; i < S; ++i) {
    const SeamSegment& s = out.segments[i];
    coord[first[i]] = s.start;
    if (!s.canonical) continue;
    const size_t a = first[i], e = first[i + 1];
    const double k = s.spacings;
    for (size_t t = 1; t < e - a; ++t) {
      coord[a + t] = s.reversed ? s.start + (k - k * s.fraction[e - a - t]) : s.start + k * s.fraction[t];
      if (s.mate != kInvalid) {
        const SeamSegment& m = out.segments[s.mate];
        coord[first[s.mate] + (e - a - t)] = m.start + (k - k * s.fraction[t]);
      }
    }
  }

  // The soup, with each disk edge's input edge (disk face f is input face f, half-edges parallel).
  Soup soup;
  soup.points = disk.positions();
  soup.tris = disk.triangles();
  soup.faceOf.reserve(soup.tris.size() * 4);
  for (uint32_t f = 0; f < soup.tris.size(); ++f) soup.addFace(f);
  soup.inputEdge.reserve(disk.numEdges() * 2);
  for (uint32_t f = 0; f < disk.numFaces(); ++f) {
    Halfedge h = disk.halfedge(Face(f)), H = input.halfedge(Face(f));
    for (int k = 0; k < 3; ++k, h = disk.next(h), H = input.next(H))
      soup.inputEdge[undirected(disk.fromVertex(h).idx, disk.toVertex(h).idx)] = SurfaceMesh::edge(H).idx;
  }
  out.original = cut.original;
  std::vector<Vec3> inputNormal(input.numVertices());
  for (uint32_t v = 0; v < input.numVertices(); ++v) inputNormal[v] = input.vertexNormal(Vertex(v));
  out.vertexNormal.resize(disk.numVertices());
  if (border && !border->vertexNormal.empty()) {
    if (border->vertexNormal.size() != input.numVertices())
      throw Error(ErrorKind::InvalidArgument, "seam layout: the chart border has " +
                                                  std::to_string(border->vertexNormal.size()) + " normals for " +
                                                  std::to_string(input.numVertices()) + " vertices");
    inputNormal = border->vertexNormal;
  }
  for (uint32_t v = 0; v < disk.numVertices(); ++v) out.vertexNormal[v] = inputNormal[cut.original[v]];

  // Square corners onto vertices: snap a vertex within 1e-7 spacings, else split the edge.
  std::vector<uint32_t> ringSeg(L);
  for (size_t j = 0; j < L; ++j) ringSeg[j] = segOfEdge[j];
  for (int k = 0; k < 4; ++k) {
    const uint32_t corner = shape.corner(k);
    const size_t R = ring.size();
    size_t j = 0;
    while (j + 1 < R && coord[j + 1] <= corner) ++j;
    const double next = j + 1 < R ? coord[j + 1] : double(M);
    constexpr double tol = 1e-7;
    if (std::abs(coord[j] - corner) <= tol) {
      coord[j] = corner;
      continue;
    }
    if (j + 1 < R && std::abs(next - corner) <= tol) {
      coord[j + 1] = corner;
      continue;
    }
    const uint32_t a = ring[j], b = ring[(j + 1) % R], m = uint32_t(soup.points.size());
    const SeamSegment& s = out.segments[ringSeg[j]];
    soup.points.push_back(seamPoint(input, out, ringSeg[j], double(corner - s.start)));
    const double t = (corner - coord[j]) / (next - coord[j]);
    out.original.push_back(kInvalid);
    out.vertexNormal.push_back(glm::normalize((1 - t) * out.vertexNormal[a] + t * out.vertexNormal[b]));
    soup.split(a, b, m);
    ring.insert(ring.begin() + std::ptrdiff_t(j + 1), m);
    coord.insert(coord.begin() + std::ptrdiff_t(j + 1), double(corner));
    ringSeg.insert(ringSeg.begin() + std::ptrdiff_t(j + 1), ringSeg[j]);
    ++out.cornerSplits;
  }

  // Interior edges with both ends on one side of the square: split at their midpoints.
  const size_t R = ring.size();
  std::vector<uint8_t> mask(soup.points.size(), 0);
  out.boundaryUv.assign(soup.points.size(), Vec2(0.0));
  for (size_t j = 0; j < R; ++j) {
    out.boundaryUv[ring[j]] = perimeterPoint(shape, coord[j]);
    mask[ring[j]] = sideMask(out.boundaryUv[ring[j]], shape.extent());
  }
  std::vector<std::pair<uint32_t, uint32_t>> toSplit;
  for (const Triangle& t : soup.tris)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a < b && (mask[a] & mask[b]) && soup.faceOf.count(directed(b, a))) toSplit.push_back({a, b});
    }
  for (auto [a, b] : toSplit) {
    const uint32_t m = uint32_t(soup.points.size());
    soup.points.push_back((soup.points[a] + soup.points[b]) * 0.5);
    out.original.push_back(kInvalid);
    out.vertexNormal.push_back(Vec3(0));  // an interior vertex: its own normal, below
    soup.split(a, b, m);
  }
  out.sideSplits = toSplit.size();
  out.boundaryUv.resize(soup.points.size(), Vec2(0.0));

  const size_t numPoints = soup.points.size();
  out.disk = SurfaceMesh::build(std::move(soup.points), soup.tris, "<seam>");
  if (out.disk.numVertices() != numPoints)
    throw Error(ErrorKind::Topology, "seam layout: splitting lost vertices");
  for (uint32_t v = uint32_t(numPoints - out.sideSplits); v < numPoints; ++v)
    out.vertexNormal[v] = out.disk.vertexNormal(Vertex(v));
  for (uint32_t e = 0; e < out.disk.numEdges(); ++e) {
    if (out.disk.isBoundary(Edge(e))) continue;
    const Halfedge h = out.disk.halfedge(Edge(e), 0);
    const uint32_t a = out.disk.fromVertex(h).idx, b = out.disk.toVertex(h).idx;
    const uint32_t ie = soup.inputEdgeOf(a, b);
    if (ie != kInvalid && features.sharp[ie]) out.sharpEdges.push_back({a, b});
  }
  out.ringCoordinate = coord;
  out.ringSharp.resize(R);
  for (size_t j = 0; j < R; ++j) {
    const uint32_t ie = soup.inputEdgeOf(ring[j], ring[(j + 1) % R]);
    out.ringSharp[j] = ie != kInvalid && features.sharp[ie];
  }

  fillBorder(out);
  out.seams.vertexNormal = out.vertexNormal;
  return out;
}

SeamLayout refineLayout(const SeamLayout& coarse, int n) {
  const int c = coarse.width;
  if (coarse.width != coarse.height || c < 3 || n < c || (n - 1) % (c - 1) != 0)
    throw Error(ErrorKind::InvalidArgument, "seam layout: cannot refine a layout of size " + std::to_string(coarse.width) +
                                                " x " + std::to_string(coarse.height) + " to size " + std::to_string(n));
  const uint32_t f = uint32_t((n - 1) / (c - 1));
  SeamLayout out = coarse;
  out.width = out.height = n;
  for (SeamSegment& s : out.segments) {
    s.start *= f;
    s.spacings *= f;
  }
  for (double& c : out.ringCoordinate) c *= double(f);
  out.seams = SeamInfo{};
  fillBorder(out);
  out.seams.vertexNormal = out.vertexNormal;
  return out;
}

void finishSeams(const SurfaceMesh& input, const SeamLayout& layout, const SampleGrid& grid, SeamInfo& seams) {
  const GridShape shape = layout.shape();
  const uint32_t M = shape.perimeter();
  if (!(grid.shape() == shape) || grid.uv.size() != size_t(shape.width) * size_t(shape.height))
    throw Error(ErrorKind::InvalidArgument, "finishSeams: grid of size " + std::to_string(grid.width) + " x " +
                                                std::to_string(grid.height) + " for a seam layout of size " +
                                                std::to_string(shape.width) + " x " + std::to_string(shape.height));
  if (seams.mate.size() != M || layout.segmentOf.size() != M)
    throw Error(ErrorKind::InvalidArgument, "finishSeams: seam info is not of this layout");
  seams.position.assign(M, Vec3(0));
  seams.aheadSharp.assign(M, 0);
  const size_t R = layout.ringCoordinate.size();
  for (uint32_t p = 0; p < M; ++p) {
    const auto [x, y] = borderPixel(shape, p);
    const uint32_t i = layout.segmentOf[p];
    const SeamSegment& s = layout.segments[i];
    // Unmoved samples sit at whole spacings: mates then compute bit-identical points themselves.
    const Vec2 uv = grid.uv[grid.index(x, y)];
    const double c = p == s.start || uv == grid.regular(x, y) ? double(p) : perimeterCoordinate(shape, x, y, uv);
    const uint32_t m = seams.mate[p];
    seams.position[p] = m != kInvalid && m < p ? seams.position[m] : seamPoint(input, layout, i, c - s.start);
    const size_t j = size_t(std::upper_bound(layout.ringCoordinate.begin(), layout.ringCoordinate.end(), c) -
                            layout.ringCoordinate.begin());
    seams.aheadSharp[p] = layout.ringSharp[std::min(j == 0 ? 0 : j - 1, R - 1)];
  }
}

}  // namespace gim
