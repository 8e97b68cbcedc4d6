#include <string>

#include "core/error.h"
#include "cut/cut.h"
#include "cut/wedges.h"

namespace gim {

namespace cutdetail {

std::vector<uint8_t> cutOrBoundary(const SurfaceMesh& mesh, const std::vector<uint8_t>& onCut) {
  std::vector<uint8_t> cut(mesh.numEdges());
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) cut[e] = onCut[e] || mesh.isBoundary(Edge(e));
  return cut;
}

size_t assignWedges(const SurfaceMesh& mesh, const std::vector<uint8_t>& cut, std::vector<uint32_t>& wedgeOf,
                    std::vector<uint32_t>* wedgeVertex) {
  wedgeOf.assign(mesh.numHalfedges(), kInvalid);
  if (wedgeVertex) wedgeVertex->clear();
  uint32_t count = 0;
  for (uint32_t v = 0; v < mesh.numVertices(); ++v) {
    // Start at a cut spoke where there is one (else at halfedge(v)).
    Halfedge start = mesh.halfedge(Vertex(v));
    for (const Halfedge g : mesh.outgoing(Vertex(v)))
      if (cut[SurfaceMesh::edge(g).idx]) {
        start = g;
        break;
      }
    // The face of an outgoing half-edge lies counter-clockwise after it: a cut spoke opens a wedge.
    uint32_t current = kInvalid;
    Halfedge h = start;
    do {
      if (cut[SurfaceMesh::edge(h).idx]) current = kInvalid;
      if (!mesh.isBoundary(h)) {
        if (current == kInvalid) {
          current = count++;
          if (wedgeVertex) wedgeVertex->push_back(v);
        }
        wedgeOf[h.idx] = current;
      }
      h = mesh.nextAroundVertex(h);
    } while (h != start);
  }
  return count;
}

}  // namespace cutdetail

namespace {

void checkSize(const SurfaceMesh& mesh, const std::vector<uint8_t>& onCut) {
  if (onCut.size() != mesh.numEdges())
    throw Error(ErrorKind::InvalidArgument, "cut has " + std::to_string(onCut.size()) + " edge flags for a mesh of " +
                                                std::to_string(mesh.numEdges()) + " edges");
}

}  // namespace

CutTopology cutTopology(const SurfaceMesh& mesh, const std::vector<uint8_t>& onCut) {
  checkSize(mesh, onCut);
  const std::vector<uint8_t> cut = cutdetail::cutOrBoundary(mesh, onCut);
  CutTopology t;
  std::vector<uint32_t> wedgeOf;
  t.vertices = cutdetail::assignWedges(mesh, cut, wedgeOf, nullptr);
  t.faces = mesh.numFaces();
  t.edges = mesh.numEdges();

  std::vector<uint32_t> cutValence(mesh.numVertices(), 0);
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (!cut[e]) continue;
    ++cutValence[mesh.toVertex(mesh.halfedge(Edge(e), 0)).idx];
    ++cutValence[mesh.toVertex(mesh.halfedge(Edge(e), 1)).idx];
  }
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (!cut[e] || mesh.isBoundary(Edge(e))) continue;
    ++t.edges;  // an interior cut edge becomes two boundary edges
    if (cutValence[mesh.toVertex(mesh.halfedge(Edge(e), 0)).idx] == 1 &&
        cutValence[mesh.toVertex(mesh.halfedge(Edge(e), 1)).idx] == 1)
      t.loneEdge = true;
  }

  // Walk the future boundary through its inner half-edges (the face sides of cut edges): after
  // the inner half-edge h (u -> v) comes the opposite of the first cut spoke counter-clockwise
  // after h around u.
  std::vector<uint8_t> seen(mesh.numHalfedges(), 0);
  for (uint32_t i = 0; i < mesh.numHalfedges(); ++i) {
    const Halfedge h0(i);
    if (seen[i] || mesh.isBoundary(h0) || !cut[SurfaceMesh::edge(h0).idx]) continue;
    ++t.boundaryLoops;
    Halfedge h = h0;
    do {
      seen[h.idx] = 1;
      Halfedge g = mesh.nextAroundVertex(h);
      while (!cut[SurfaceMesh::edge(g).idx]) g = mesh.nextAroundVertex(g);
      h = SurfaceMesh::opposite(g);
    } while (h != h0);
  }
  return t;
}

CutMesh cutAlong(const SurfaceMesh& mesh, const CutGraph& graph) {
  checkSize(mesh, graph.onCut);
  const CutTopology topo = cutTopology(mesh, graph.onCut);
  if (!topo.isDisk())
    throw Error(ErrorKind::Topology,
                "cut does not open the mesh into a disk (" + std::to_string(topo.boundaryLoops) +
                    " boundary loops, Euler characteristic " + std::to_string(topo.euler()) +
                    (topo.loneEdge ? ", an isolated cut edge" : "") + ")");
  const std::vector<uint8_t> cut = cutdetail::cutOrBoundary(mesh, graph.onCut);

  CutMesh out;
  std::vector<uint32_t> wedgeOf;
  cutdetail::assignWedges(mesh, cut, wedgeOf, &out.original);

  std::vector<Vec3> points(out.original.size());
  for (size_t w = 0; w < points.size(); ++w) points[w] = mesh.position(Vertex(out.original[w]));
  // Corner k of face f is toVertex of the k-th half-edge from halfedge(f); its outgoing
  // half-edge in f is the next one.
  std::vector<Triangle> triangles(mesh.numFaces());
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
    Halfedge h = mesh.halfedge(Face(f));
    for (int k = 0; k < 3; ++k) {
      triangles[f][k] = wedgeOf[mesh.next(h).idx];
      h = mesh.next(h);
    }
  }
  out.disk = SurfaceMesh::build(std::move(points), triangles, "<cut>");

  // Disk half-edges of face f run parallel to the input's (same first corner, same order).
  std::vector<uint32_t> diskOf(mesh.numHalfedges(), kInvalid);
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
    Halfedge h = mesh.halfedge(Face(f)), d = out.disk.halfedge(Face(f));
    for (int k = 0; k < 3; ++k) {
      diskOf[h.idx] = d.idx;
      h = mesh.next(h);
      d = out.disk.next(d);
    }
  }
  out.mate.assign(out.disk.numHalfedges(), kInvalid);
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (!cut[e] || mesh.isBoundary(Edge(e))) continue;
    const Halfedge b0 = SurfaceMesh::opposite(Halfedge(diskOf[2 * e]));
    const Halfedge b1 = SurfaceMesh::opposite(Halfedge(diskOf[2 * e + 1]));
    if (!out.disk.isBoundary(b0) || !out.disk.isBoundary(b1))
      throw Error(ErrorKind::Topology, "cut edge " + std::to_string(e) + " did not open");
    out.mate[b0.idx] = b1.idx;
    out.mate[b1.idx] = b0.idx;
  }
  return out;
}

}  // namespace gim
