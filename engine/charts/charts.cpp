#include "charts/charts.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"

namespace gim {

namespace {

bool isBorder(const SurfaceMesh& mesh, const std::vector<uint32_t>& chartOf, Edge e) {
  if (mesh.isBoundary(e)) return true;
  return chartOf[mesh.face(mesh.halfedge(e, 0)).idx] != chartOf[mesh.face(mesh.halfedge(e, 1)).idx];
}

}  // namespace

ChartSet segmentCharts(const SurfaceMesh& mesh, const Features& features, const std::vector<uint8_t>& extraNodes) {
  checkFeaturesMatch(mesh, features, "segmentCharts");
  if (!extraNodes.empty() && extraNodes.size() != mesh.numVertices())
    throw Error(ErrorKind::InvalidArgument, "segmentCharts: " + std::to_string(extraNodes.size()) + " node flags for " +
                                                std::to_string(mesh.numVertices()) + " vertices");
  ChartSet out;
  const size_t F = mesh.numFaces(), V = mesh.numVertices();
  out.chartOf.assign(F, kInvalid);
  std::vector<uint32_t> stack;
  for (uint32_t seed = 0; seed < F; ++seed) {
    if (out.chartOf[seed] != kInvalid) continue;
    const uint32_t c = out.count++;
    out.chartOf[seed] = c;
    stack.push_back(seed);
    while (!stack.empty()) {
      const Face f(stack.back());
      stack.pop_back();
      Halfedge h = mesh.halfedge(f);
      for (int k = 0; k < 3; ++k, h = mesh.next(h)) {
        const Halfedge o = SurfaceMesh::opposite(h);
        if (mesh.isBoundary(o) || features.isSharp(SurfaceMesh::edge(h))) continue;
        const uint32_t g = mesh.face(o).idx;
        if (out.chartOf[g] == kInvalid) out.chartOf[g] = c, stack.push_back(g);
      }
    }
  }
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
      const Halfedge start = mesh.halfedge(w);
      Halfedge g = start;
      do {
        const Edge e = SurfaceMesh::edge(g);
        if (border[e.idx] && e != SurfaceMesh::edge(h) && !mesh.isBoundary(g) && out.chartOf[mesh.face(g).idx] == p.left)
          nextH = g;
        g = mesh.nextAroundVertex(g);
      } while (g != start);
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
    out.paths.push_back(std::move(p));
  };
  // From every node, each unvisited border edge, in the direction with a face on the left.
  auto walkFrom = [&](uint32_t v) {
    const Halfedge start = mesh.halfedge(Vertex(v));
    std::vector<Halfedge> outgoing;
    Halfedge g = start;
    do {
      outgoing.push_back(g);
      g = mesh.nextAroundVertex(g);
    } while (g != start);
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
      const Halfedge start = mesh.halfedge(Vertex(v));
      Halfedge g = start;
      do {
        if (border[SurfaceMesh::edge(g).idx] && !visited[SurfaceMesh::edge(g).idx]) todo.push_back(mesh.toVertex(g).idx);
        g = mesh.nextAroundVertex(g);
      } while (g != start);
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

  out.disk.assign(out.count, 0);
  std::vector<long> vertices(out.count, 0), edges(out.count, 0), faces(out.count, 0);
  for (uint32_t f = 0; f < F; ++f) ++faces[out.chartOf[f]];
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    for (int i = 0; i < 2; ++i) {
      const Halfedge h = mesh.halfedge(Edge(e), i);
      if (mesh.isBoundary(h)) continue;
      const uint32_t c = out.chartOf[mesh.face(h).idx];
      const Halfedge o = SurfaceMesh::opposite(h);
      const bool shared = !mesh.isBoundary(o) && out.chartOf[mesh.face(o).idx] == c;
      if (!shared || i == 0) ++edges[c];
    }
  }
  for (uint32_t v = 0; v < V; ++v) {  // a vertex counts once per chart fan around it
    const Halfedge start = mesh.halfedge(Vertex(v));
    std::vector<uint32_t> seen;
    Halfedge g = start;
    do {
      if (!mesh.isBoundary(g)) {
        const uint32_t c = out.chartOf[mesh.face(g).idx];
        if (std::find(seen.begin(), seen.end(), c) == seen.end()) seen.push_back(c), ++vertices[c];
      }
      g = mesh.nextAroundVertex(g);
    } while (g != start);
  }
  // A disk: Euler characteristic 1 and one boundary loop. With chi = 1 the region is a disk
  // exactly when it has one boundary loop; chi = 2 - 2g - b, so chi = 1 <=> 2g + b = 1 <=> g = 0, b = 1.
  for (uint32_t c = 0; c < out.count; ++c) out.disk[c] = vertices[c] - edges[c] + faces[c] == 1;
  return out;
}

std::vector<uint32_t> chartPerimeters(const ChartSet& charts) {
  std::vector<uint32_t> perimeter(charts.count, 0);
  for (const ChartPath& p : charts.paths) {
    perimeter[p.left] += p.spacings;
    if (p.right != kInvalid) perimeter[p.right] += p.spacings;
  }
  return perimeter;
}

void assignChartSpacings(ChartSet& charts, double spacing) {
  if (!(spacing > 0) || !std::isfinite(spacing))
    throw Error(ErrorKind::InvalidArgument, "chart spacings: spacing " + std::to_string(spacing) + " is not positive");
  const uint32_t C = charts.count;
  for (ChartPath& p : charts.paths) {
    const double k = std::round(p.length / spacing);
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

}  // namespace gim
