#pragma once
// Sharp features (paper §3.1): sharp edges, corners (vertices with more than two sharp edges)
// and sharp segments (chains of sharp edges between corners or chain ends, or closed loops),
// each segment with a unique id.
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "mesh/mesh.h"

namespace gim {

struct FeatureOptions {
  double sharpAngleDeg = 30.0;  // an interior edge is sharp when its dihedral angle exceeds this
  // Extra sharp edges given as vertex index pairs (indices of the SurfaceMesh). A pair that is
  // not an edge of the mesh is an error (gim::Error naming the pair).
  std::vector<std::pair<uint32_t, uint32_t>> userEdges;
  // Boundary edges are never sharp (a user pair on the boundary is ignored): the boundary is
  // handled by the square's perimeter.
};

struct SharpSegment {
  // Half-edges in chain order: toVertex(halfedges[i]) == fromVertex(halfedges[i + 1]).
  std::vector<Halfedge> halfedges;
  bool closed = false;  // a loop with no corner
};

struct Features {
  std::vector<uint8_t> sharp;         // per edge: 1 if sharp
  std::vector<int32_t> segmentOf;     // per edge: segment id, or -1
  std::vector<uint8_t> isCorner;      // per vertex
  std::vector<uint8_t> sharpValence;  // per vertex: number of incident sharp edges (saturated at 255)
  std::vector<Vertex> corners;        // in vertex order
  std::vector<SharpSegment> segments; // id = index; deterministic order
  size_t numSharpEdges = 0;

  bool isSharp(Edge e) const { return sharp[e.idx] != 0; }
  // A vertex that touches a sharp feature (sharp valence > 0).
  bool onFeature(Vertex v) const { return sharpValence[v.idx] > 0; }
};

// The one check every stage makes before using features with a mesh: throws
// gim::Error(InvalidArgument) "<stage>: features were computed for another mesh (E edges, V
// vertices; mesh has E' edges, V' vertices)" unless the per-edge and per-vertex arrays match.
inline void checkFeaturesMatch(const SurfaceMesh& mesh, const Features& f, const std::string& stage) {
  if (f.sharp.size() == mesh.numEdges() && f.segmentOf.size() == mesh.numEdges() && f.isCorner.size() == mesh.numVertices() &&
      f.sharpValence.size() == mesh.numVertices())
    return;
  throw Error(ErrorKind::InvalidArgument, stage + ": features were computed for another mesh (" + std::to_string(f.sharp.size()) +
                                              " edges, " + std::to_string(f.isCorner.size()) + " vertices; mesh has " +
                                              std::to_string(mesh.numEdges()) + " edges, " +
                                              std::to_string(mesh.numVertices()) + " vertices)");
}

// Segments are chains of sharp edges that stop at corners, at chain ends (sharp valence 1) and
// at boundary vertices; chains with none of these are `closed` loops. Open chains are listed
// first, from the lowest-index stopping vertex (its sharp edges by edge index), then loops from
// their lowest edge, each starting along halfedge(e, 0).
// Throws gim::Error on a userEdges pair that is not a mesh edge (InvalidArgument) or names a
// vertex out of range (IndexOutOfRange), and on sharpAngleDeg outside [0, 180].
Features detectFeatures(const SurfaceMesh& mesh, const FeatureOptions& options = {});

// Reads a text file of vertex-index pairs ("a b" per line, '#' comments). Throws gim::Error with
// the file name and line number on a malformed line.
std::vector<std::pair<uint32_t, uint32_t>> readEdgeList(const std::string& path);

}  // namespace gim
