#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <string>

#include "core/error.h"
#include "cut/cut.h"
#include "cut/graph_detail.h"

namespace gim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr size_t kStraightenPasses = 20;

bool isCutEdge(const std::vector<uint8_t>& onCut, Halfedge h) { return onCut[SurfaceMesh::edge(h).idx] != 0; }

// Path cost of every edge: length, times the sharp factor, plus half the corner penalty per
// corner end (a path through a corner uses two of its edges).
std::vector<double> edgeWeights(const SurfaceMesh& mesh, const Features& features, const CutOptions& options) {
  const size_t ne = mesh.numEdges();
  std::vector<double> w(ne);
  double total = 0;
  for (uint32_t e = 0; e < ne; ++e) total += (w[e] = mesh.edgeLength(Edge(e)));
  const double meanLength = total / double(ne);
  for (uint32_t e = 0; e < ne; ++e) {
    const Halfedge h = mesh.halfedge(Edge(e), 0);
    const int corners = features.isCorner[mesh.toVertex(h).idx] + features.isCorner[mesh.fromVertex(h).idx];
    w[e] = w[e] * (1.0 + options.sharpEdgeCost * features.sharp[e]) + 0.5 * options.cornerCost * meanLength * corners;
  }
  return w;
}

// Dijkstra over mesh edges; reusable, resets only what it touched.
class PathFinder {
public:
  PathFinder(const SurfaceMesh& mesh, const std::vector<double>& weight)
      : mesh_(mesh), weight_(weight), dist_(mesh.numVertices(), kInf), via_(mesh.numVertices(), kInvalid) {}

  // From every source at once, over the half-edges h with walkable(h), until the
  // first vertex with isTarget(v) is settled, which it returns (invalid: none was reached).
  template <class Walkable, class Target>
  Vertex run(const std::vector<Vertex>& sources, Walkable walkable, Target isTarget) {
    for (uint32_t v : touched_) {
      dist_[v] = kInf;
      via_[v] = kInvalid;
    }
    touched_.clear();
    using Item = std::pair<double, uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    for (Vertex s : sources) {
      if (dist_[s.idx] == 0) continue;
      dist_[s.idx] = 0;
      touched_.push_back(s.idx);
      queue.push({0.0, s.idx});
    }
    while (!queue.empty()) {
      const auto [d, v] = queue.top();
      queue.pop();
      if (d > dist_[v]) continue;
      if (isTarget(v)) return Vertex(v);
      for (const Halfedge h : mesh_.outgoing(Vertex(v))) {
        ++work_;
        const uint32_t e = SurfaceMesh::edge(h).idx, w = mesh_.toVertex(h).idx;
        if (walkable(h)) {
          const double nd = d + weight_[e];
          if (nd < dist_[w]) {
            if (dist_[w] == kInf) touched_.push_back(w);
            dist_[w] = nd;
            via_[w] = h.idx;
            queue.push({nd, w});
          }
        }
      }
    }
    return Vertex();
  }

  void sweep(Vertex source) {
    run({source}, [](Halfedge) { return true; }, [](uint32_t) { return false; });
  }

  double dist(Vertex v) const { return dist_[v.idx]; }
  size_t work() const { return work_; }  // half-edges scanned so far, over all runs

  // Half-edges from the nearest source to v, in order (empty when v was not reached).
  std::vector<Halfedge> pathTo(Vertex v) const {
    std::vector<Halfedge> path;
    if (dist_[v.idx] == kInf) return path;
    while (via_[v.idx] != kInvalid) {
      const Halfedge h(via_[v.idx]);
      path.push_back(h);
      v = mesh_.fromVertex(h);
    }
    std::reverse(path.begin(), path.end());
    return path;
  }

private:
  const SurfaceMesh& mesh_;
  const std::vector<double>& weight_;
  std::vector<double> dist_;
  std::vector<uint32_t> via_;
  std::vector<uint32_t> touched_;
  size_t work_ = 0;
};

// Gu et al.'s retraction: remove face 0, then grow the removed region across its border edges,
// sharp edges first, then edges at a corner, then nearest to the seed (Prim over the dual graph).
// Returns the edges never crossed.
std::vector<uint8_t> initialCut(const SurfaceMesh& mesh, const Features& features) {
  const size_t nf = mesh.numFaces();
  std::vector<Vec3> centroid(nf);
  for (uint32_t f = 0; f < nf; ++f) {
    const auto v = mesh.vertices(Face(f));
    centroid[f] = (mesh.position(v[0]) + mesh.position(v[1]) + mesh.position(v[2])) / 3.0;
  }
  struct Item {
    int rank;  // 2 sharp, 1 at a corner, 0 otherwise
    double dist;
    uint32_t edge, face;
  };
  auto later = [](const Item& a, const Item& b) {
    if (a.rank != b.rank) return a.rank < b.rank;
    if (a.dist != b.dist) return a.dist > b.dist;
    return a.edge > b.edge;
  };
  std::priority_queue<Item, std::vector<Item>, decltype(later)> queue(later);
  std::vector<uint8_t> removed(nf, 0), crossed(mesh.numEdges(), 0);
  std::vector<double> dist(nf, 0.0);
  auto remove = [&](uint32_t f) {
    removed[f] = 1;
    Halfedge h = mesh.halfedge(Face(f));
    for (int k = 0; k < 3; ++k, h = mesh.next(h)) {
      const Face g = mesh.face(SurfaceMesh::opposite(h));
      if (!g.valid() || removed[g.idx]) continue;
      const Edge e = SurfaceMesh::edge(h);
      const int rank = features.isSharp(e) ? 2
                       : (features.isCorner[mesh.toVertex(h).idx] || features.isCorner[mesh.fromVertex(h).idx]) ? 1
                                                                                                                : 0;
      queue.push({rank, dist[f] + glm::length(centroid[g.idx] - centroid[f]), e.idx, g.idx});
    }
  };
  remove(0);
  while (!queue.empty()) {
    const Item item = queue.top();
    queue.pop();
    if (removed[item.face]) continue;
    dist[item.face] = item.dist;
    crossed[item.edge] = 1;
    remove(item.face);
  }
  std::vector<uint8_t> onCut(mesh.numEdges());
  for (size_t e = 0; e < onCut.size(); ++e) onCut[e] = !crossed[e];
  return onCut;
}

std::vector<uint32_t> cutValence(const SurfaceMesh& mesh, const std::vector<uint8_t>& onCut) {
  std::vector<uint32_t> valence(mesh.numVertices(), 0);
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (!onCut[e]) continue;
    ++valence[mesh.toVertex(mesh.halfedge(Edge(e), 0)).idx];
    ++valence[mesh.toVertex(mesh.halfedge(Edge(e), 1)).idx];
  }
  return valence;
}

// Removes dangling edges (at vertices of cut valence 1) until none is left.
void prune(const SurfaceMesh& mesh, std::vector<uint8_t>& onCut) {
  std::vector<uint32_t> valence = cutValence(mesh, onCut);
  std::vector<uint32_t> queue;
  for (uint32_t v = 0; v < mesh.numVertices(); ++v)
    if (valence[v] == 1) queue.push_back(v);
  for (size_t head = 0; head < queue.size(); ++head) {
    const Vertex v(queue[head]);
    if (valence[v.idx] != 1) continue;
    Halfedge h = mesh.halfedge(v);
    while (!isCutEdge(onCut, h)) h = mesh.nextAroundVertex(h);
    onCut[SurfaceMesh::edge(h).idx] = 0;
    --valence[v.idx];
    const Vertex w = mesh.toVertex(h);
    if (--valence[w.idx] == 1) queue.push_back(w.idx);
  }
}

// The reached vertex farthest from the last run's source, preferring vertices off the
// features, then non-corners; ties by index.
Vertex farthest(const SurfaceMesh& mesh, const Features& features, const PathFinder& finder, Vertex source) {
  Vertex best;
  int bestTier = 3;
  double bestDist = -1;
  for (uint32_t v = 0; v < mesh.numVertices(); ++v) {
    const double d = finder.dist(Vertex(v));
    if (Vertex(v) == source || d == kInf) continue;
    const int tier = features.sharpValence[v] == 0 ? 0 : features.isCorner[v] ? 2 : 1;
    if (tier < bestTier || (tier == bestTier && d > bestDist)) {
      best = Vertex(v);
      bestTier = tier;
      bestDist = d;
    }
  }
  return best;
}

// Closed genus 0: the cheapest path between two far-apart vertices, extended to two edges when
// it has one (a lone cut edge cannot be opened).
void genusZeroCut(const SurfaceMesh& mesh, const Features& features, const std::vector<double>& weight,
                  std::vector<uint8_t>& onCut) {
  PathFinder finder(mesh, weight);
  finder.sweep(Vertex(0));
  const Vertex a = farthest(mesh, features, finder, Vertex(0));
  finder.sweep(a);
  const Vertex b = farthest(mesh, features, finder, a);
  std::vector<Halfedge> path = finder.pathTo(b);
  if (path.size() == 1) {
    Halfedge best;
    for (const Halfedge h : mesh.outgoing(b)) {
      if (mesh.toVertex(h) != a &&
          (!best.valid() || weight[SurfaceMesh::edge(h).idx] < weight[SurfaceMesh::edge(best).idx]))
        best = h;
    }
    path.push_back(best);
  }
  for (Halfedge h : path) onCut[SurfaceMesh::edge(h).idx] = 1;
}

struct Trace {
  std::vector<Vertex> nodes;
  std::vector<std::vector<Halfedge>> paths;
};

// Splits the cut graph into paths between nodes (valence != 2, the given extra nodes, and one
// vertex per cycle without nodes). A walk along an input boundary starts on its boundary
// half-edge, so boundary paths follow the boundary's orientation.
Trace tracePaths(const SurfaceMesh& mesh, const std::vector<uint8_t>& onCut, const std::vector<uint8_t>& extraNode) {
  const std::vector<uint32_t> valence = cutValence(mesh, onCut);
  std::vector<uint8_t> isNode(mesh.numVertices(), 0), visited(mesh.numEdges(), 0);
  Trace trace;
  for (uint32_t v = 0; v < mesh.numVertices(); ++v) {
    if (valence[v] > 0 && (valence[v] != 2 || extraNode[v])) {
      isNode[v] = 1;
      trace.nodes.push_back(Vertex(v));
    }
  }
  auto startsWalk = [&](Halfedge h) {
    const Edge e = SurfaceMesh::edge(h);
    return onCut[e.idx] && !visited[e.idx] && (!mesh.isBoundary(e) || mesh.isBoundary(h));
  };
  // The first cut edge around v (counter-clockwise from halfedge(v)) not walked yet.
  auto nextUnvisited = [&](Vertex v) {
    for (const Halfedge g : mesh.outgoing(v)) {
      if (isCutEdge(onCut, g) && !visited[SurfaceMesh::edge(g).idx]) return g;
    }
    return Halfedge();
  };
  auto walk = [&](Halfedge h) {
    std::vector<Halfedge> path;
    while (true) {
      path.push_back(h);
      visited[SurfaceMesh::edge(h).idx] = 1;
      const Vertex v = mesh.toVertex(h);
      if (isNode[v.idx]) break;
      const Halfedge next = nextUnvisited(v);
      if (!next.valid()) break;
      h = next;
    }
    trace.paths.push_back(std::move(path));
  };
  auto walkFrom = [&](Vertex n) {
    for (const Halfedge h : mesh.outgoing(n)) {
      if (startsWalk(h)) walk(h);
    }
  };
  for (size_t i = 0; i < trace.nodes.size(); ++i) walkFrom(trace.nodes[i]);
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (!onCut[e] || visited[e]) continue;
    // A cycle of valence-2 vertices: its node is its lowest-index vertex.
    Halfedge h = mesh.halfedge(Edge(e), 0);
    Vertex lowest = mesh.toVertex(h);
    std::vector<uint32_t> marked;
    while (true) {
      visited[SurfaceMesh::edge(h).idx] = 1;
      marked.push_back(SurfaceMesh::edge(h).idx);
      const Vertex v = mesh.toVertex(h);
      lowest = std::min(lowest, v);
      const Halfedge next = nextUnvisited(v);
      if (!next.valid()) break;
      h = next;
    }
    for (uint32_t m : marked) visited[m] = 0;
    isNode[lowest.idx] = 1;
    trace.nodes.push_back(lowest);
    walkFrom(lowest);
  }
  return trace;
}

double pathCost(const std::vector<Halfedge>& path, const std::vector<double>& weight) {
  double c = 0;
  for (Halfedge h : path) c += weight[SurfaceMesh::edge(h).idx];
  return c;
}

// The inner half-edge (face side, arriving at v) of the boundary corner of the cut surface
// where the spoke h leaves v: rotate counter-clockwise to the next cut spoke k, take opposite(k).
// v must be on the cut.
Halfedge cornerOf(const SurfaceMesh& mesh, const std::vector<uint8_t>& onCut, Halfedge h) {
  Halfedge k = mesh.nextAroundVertex(h);
  while (!isCutEdge(onCut, k)) k = mesh.nextAroundVertex(k);
  return SurfaceMesh::opposite(k);
}

// Whether two boundary corners (inner half-edges) of the surface cut along onCut lie on the same
// boundary loop: both loops are walked in step, so the cost is bounded by the shorter walk.
// Adds the spokes visited to `work`.
bool sameBoundaryLoop(const SurfaceMesh& mesh, const std::vector<uint8_t>& onCut, Halfedge a, Halfedge b,
                      size_t& work) {
  auto step = [&](Halfedge h) {
    Halfedge g = mesh.nextAroundVertex(h);
    ++work;
    while (!isCutEdge(onCut, g)) {
      g = mesh.nextAroundVertex(g);
      ++work;
    }
    return SurfaceMesh::opposite(g);
  };
  Halfedge x = a, y = b;
  while (true) {
    x = step(x);
    y = step(y);
    if (x == b || y == a) return true;
    if (x == a || y == b) return false;
  }
}

// For each spoke of v that is not on the cut: whether the boundary corner it leaves from lies on
// the same boundary loop as `reference`. Computed once per wedge.
std::vector<std::pair<Halfedge, bool>> cornerSides(const SurfaceMesh& mesh, const std::vector<uint8_t>& onCut,
                                                   Vertex v, Halfedge reference, size_t& work) {
  std::vector<std::pair<Halfedge, bool>> sides;
  const Halfedge start = mesh.halfedge(v);
  Halfedge h = start, corner;
  bool side = false;
  do {
    if (!isCutEdge(onCut, h)) {
      const Halfedge c = cornerOf(mesh, onCut, h);
      if (c != corner) {
        corner = c;
        side = c == reference || sameBoundaryLoop(mesh, onCut, reference, c, work);
      }
      sides.push_back({h, side});
    }
    h = mesh.nextAroundVertex(h);
  } while (h != start);
  return sides;
}

// Replaces each interior cut path by a cheaper path between its ends that avoids the rest of the
// cut, as long as the mesh still opens into a disk. Cycles are first split in two at their
// middle vertex, so that every path has two distinct ends.
//
// Without a path P the disk becomes an annulus (Euler characteristic 0, orientable, with
// boundary); a path between P's ends cuts it back into a disk exactly when it joins the
// annulus' two boundary loops. The cheapest path is tried first (an end where P is the only path
// to meet an input boundary loop may then slide along that loop, so boundary loops are joined by
// shortest paths, unless both ends are on the same loop); when it fails that test, the cheapest
// path from a corner of one end on one loop to a corner of the other end on the other loop.
// Once the work done exceeds kStraightenPasses passes over the mesh's half-edges, the remaining
// paths are kept as they are (only meshes with very many cut paths get there).
void straighten(const SurfaceMesh& mesh, const std::vector<double>& weight, std::vector<uint8_t>& onCut) {
  std::vector<uint8_t> extra(mesh.numVertices(), 0);
  Trace trace = tracePaths(mesh, onCut, extra);
  bool split = false;
  for (const auto& path : trace.paths) {
    if (mesh.fromVertex(path.front()) == mesh.toVertex(path.back()) && path.size() >= 2) {
      extra[mesh.toVertex(path[path.size() / 2 - 1]).idx] = 1;
      split = true;
    }
  }
  if (split) trace = tracePaths(mesh, onCut, extra);

  const std::vector<std::vector<Halfedge>> loops = mesh.boundaryLoops();
  std::vector<uint32_t> loopOf(mesh.numVertices(), kInvalid);
  for (uint32_t l = 0; l < loops.size(); ++l)
    for (Halfedge h : loops[l]) loopOf[mesh.toVertex(h).idx] = l;

  std::vector<uint32_t> valence = cutValence(mesh, onCut);
  auto setPath = [&](const std::vector<Halfedge>& path, bool on) {
    for (Halfedge h : path) {
      onCut[SurfaceMesh::edge(h).idx] = on;
      for (Vertex v : {mesh.fromVertex(h), mesh.toVertex(h)}) valence[v.idx] += on ? 1u : uint32_t(-1);
    }
  };
  size_t walkWork = 0;
  auto opensDisk = [&](const std::vector<Halfedge>& p) {
    return !sameBoundaryLoop(mesh, onCut, cornerOf(mesh, onCut, p.front()),
                             cornerOf(mesh, onCut, SurfaceMesh::opposite(p.back())), walkWork);
  };
  auto isFree = [&](Halfedge h) { return !isCutEdge(onCut, h) && valence[mesh.toVertex(h).idx] == 0; };
  PathFinder finder(mesh, weight);
  std::vector<Vertex> sources;
  for (auto& path : trace.paths) {
    if (finder.work() + walkWork > kStraightenPasses * mesh.numHalfedges()) break;
    if (mesh.isBoundary(SurfaceMesh::edge(path.front()))) continue;
    const Vertex s = mesh.fromVertex(path.front()), t = mesh.toVertex(path.back());
    if (s == t) continue;
    const double oldCost = pathCost(path, weight) * (1.0 - 1e-12);
    setPath(path, false);
    // At a sliding end the rest of the cut is just the loop's two boundary edges.
    const bool sameLoop = loopOf[s.idx] == loopOf[t.idx];
    const uint32_t loopS = !sameLoop && valence[s.idx] == 2 ? loopOf[s.idx] : kInvalid;
    const uint32_t loopT = !sameLoop && valence[t.idx] == 2 ? loopOf[t.idx] : kInvalid;
    sources.clear();
    if (loopS != kInvalid)
      for (Halfedge h : loops[loopS]) sources.push_back(mesh.toVertex(h));
    else
      sources.push_back(s);
    auto isTarget = [&](uint32_t v) { return loopT != kInvalid ? loopOf[v] == loopT : v == t.idx; };
    const Vertex reached = finder.run(
        sources, [&](Halfedge h) { return isFree(h) || (!isCutEdge(onCut, h) && isTarget(mesh.toVertex(h).idx)); },
        isTarget);
    std::vector<Halfedge> best;
    if (reached.valid()) best = finder.pathTo(reached);
    if (best.empty() || !(pathCost(best, weight) < oldCost) || !opensDisk(best)) {
      best.clear();
      const auto sideS = cornerSides(mesh, onCut, s, cornerOf(mesh, onCut, path.front()), walkWork);
      const auto sideT = cornerSides(mesh, onCut, t, cornerOf(mesh, onCut, path.front()), walkWork);
      auto sideOf = [](const std::vector<std::pair<Halfedge, bool>>& sides, Halfedge h) {
        for (auto [spoke, side] : sides)
          if (spoke == h) return int(side);
        return -1;
      };
      for (bool startSide : {true, false}) {
        auto walkable = [&](Halfedge h) {
          if (mesh.fromVertex(h) == s) {
            if (sideOf(sideS, h) != int(startSide)) return false;
            if (mesh.toVertex(h) != t) return isFree(h);
          }
          if (mesh.toVertex(h) == t) return sideOf(sideT, SurfaceMesh::opposite(h)) == int(!startSide);
          return isFree(h);
        };
        if (!finder.run({s}, walkable, [&](uint32_t v) { return v == t.idx; }).valid()) continue;
        std::vector<Halfedge> candidate = finder.pathTo(t);
        if (pathCost(candidate, weight) < oldCost && (best.empty() || pathCost(candidate, weight) < pathCost(best, weight)))
          best = std::move(candidate);
      }
      if (!best.empty() && !opensDisk(best)) best.clear();
    }
    if (!best.empty()) path = std::move(best);
    setPath(path, true);
  }
}

}  // namespace

CutGraph computeCut(const SurfaceMesh& mesh, const Features& features, const CutOptions& options) {
  checkFeaturesMatch(mesh, features, "computeCut");
  for (double c : {options.sharpEdgeCost, options.cornerCost})
    if (!(c >= 0.0) || !std::isfinite(c))
      throw Error(ErrorKind::InvalidArgument, "cut cost " + std::to_string(c) + " must be finite and >= 0");
  if (const size_t n = mesh.numComponents(); n > 1)
    throw Error(ErrorKind::Topology,
                "mesh has " + std::to_string(n) + " connected components; multi-chart baking is not supported yet");

  const std::vector<double> weight = edgeWeights(mesh, features, options);
  std::vector<uint8_t> onCut = initialCut(mesh, features);
  prune(mesh, onCut);
  if (std::find(onCut.begin(), onCut.end(), 1) == onCut.end())
    genusZeroCut(mesh, features, weight, onCut);
  else
    straighten(mesh, weight, onCut);

  const CutTopology topo = cutTopology(mesh, onCut);
  if (!topo.isDisk())
    throw Error(ErrorKind::Topology, "cut graph does not open the mesh into a disk (" +
                                         std::to_string(topo.boundaryLoops) + " boundary loops, Euler characteristic " +
                                         std::to_string(topo.euler()) + ")");
  return cutdetail::traceCutGraph(mesh, std::move(onCut));
}

namespace cutdetail {

std::vector<double> cutEdgeWeights(const SurfaceMesh& mesh, const Features& features, const CutOptions& options) {
  return edgeWeights(mesh, features, options);
}

CutGraph traceCutGraph(const SurfaceMesh& mesh, std::vector<uint8_t> onCut) {
  Trace trace = tracePaths(mesh, onCut, std::vector<uint8_t>(mesh.numVertices(), 0));
  CutGraph graph;
  graph.onCut = std::move(onCut);
  graph.nodes = std::move(trace.nodes);
  graph.paths = std::move(trace.paths);
  return graph;
}

}  // namespace cutdetail

}  // namespace gim
