#include <cmath>
#include <limits>
#include <queue>
#include <string>

#include "core/error.h"
#include "cut/cut.h"
#include "cut/graph_detail.h"

namespace gim {

bool augmentCut(const SurfaceMesh& mesh, const Features& features, CutGraph& cut, Vertex from,
                const CutOptions& options) {
  const size_t nv = mesh.numVertices(), ne = mesh.numEdges();
  if (cut.onCut.size() != ne)
    throw Error(ErrorKind::InvalidArgument, "cut has " + std::to_string(cut.onCut.size()) + " edge flags, mesh has " +
                                                std::to_string(ne) + " edges");
  checkFeaturesMatch(mesh, features, "augmentCut");
  if (!from.valid() || from.idx >= nv)
    throw Error(ErrorKind::InvalidArgument, "augmentation vertex " + std::to_string(from.idx) + " out of range (" +
                                                std::to_string(nv) + " vertices)");
  for (double c : {options.sharpEdgeCost, options.cornerCost})
    if (!(c >= 0.0) || !std::isfinite(c))
      throw Error(ErrorKind::InvalidArgument, "cut cost " + std::to_string(c) + " must be finite and >= 0");

  std::vector<uint8_t> vertexOnCut(nv, 0);
  for (uint32_t e = 0; e < ne; ++e) {
    if (!cut.onCut[e] && !mesh.isBoundary(Edge(e))) continue;
    for (int i = 0; i < 2; ++i) vertexOnCut[mesh.toVertex(mesh.halfedge(Edge(e), i)).idx] = 1;
  }
  if (vertexOnCut[from.idx] || !mesh.halfedge(from).valid()) return false;

  // Dijkstra from `from`; a vertex on the cut ends the search and is never walked through.
  const std::vector<double> weight = cutdetail::cutEdgeWeights(mesh, features, options);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(nv, kInf);
  std::vector<uint32_t> via(nv, kInvalid);
  using Item = std::pair<double, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  dist[from.idx] = 0;
  queue.push({0.0, from.idx});
  uint32_t target = kInvalid;
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v]) continue;
    if (vertexOnCut[v]) {
      target = v;
      break;
    }
    for (const Halfedge h : mesh.outgoing(Vertex(v))) {
      const uint32_t w = mesh.toVertex(h).idx;
      const double nd = d + weight[SurfaceMesh::edge(h).idx];
      if (nd < dist[w]) {
        dist[w] = nd;
        via[w] = h.idx;
        queue.push({nd, w});
      }
    }
  }
  if (target == kInvalid) return false;

  std::vector<uint8_t> onCut = cut.onCut;
  for (uint32_t v = target; via[v] != kInvalid; v = mesh.fromVertex(Halfedge(via[v])).idx)
    onCut[SurfaceMesh::edge(Halfedge(via[v])).idx] = 1;
  if (!cutTopology(mesh, onCut).isDisk()) return false;
  cut = cutdetail::traceCutGraph(mesh, std::move(onCut));
  return true;
}

}  // namespace gim
