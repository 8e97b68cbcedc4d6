#pragma once
// Cutting a closed or open mesh of any genus into a topological disk (Gu et al. 2002 §3.1),
// feature-aware: cut paths avoid sharp edges and corners where they can.
//
// computeCut: a seed triangle (face 0) is removed and the removed region grows across edges,
// sharp edges first (then edges at a corner, then by distance from the seed), until every face
// is removed; the edges never crossed form a connected cut graph, whose dangling edges are pruned.
// For genus g with b boundary loops what is left has cycle rank 2g + b (the boundary loops and
// the paths joining them belong to it). A closed genus-0 mesh prunes to a point; its cut is then
// the cheapest path between two far-apart vertices (double Dijkstra sweep), of at least two edges.
// Each cut path is then straightened: replaced by the cheapest path between its ends that avoids
// the rest of the cut and still opens the mesh into a disk (checked locally: without the path the
// disk is an annulus, and the new path must join its two boundary loops). A path that is the only
// one to meet an input boundary loop may slide its end along that loop, so boundary loops are
// joined by shortest paths. Meshes with very many cut paths (tens of thousands) keep the rest of
// their paths as they are once straightening has done about 20 passes' worth of work.
// Path cost: length * (1 + sharpEdgeCost * [sharp]) per edge, plus cornerCost * (mean edge
// length) per corner vertex passed through (half of it per corner end of an edge).
#include <cstdint>
#include <vector>

#include "features/features.h"
#include "mesh/mesh.h"

namespace gim {

struct CutOptions {
  double sharpEdgeCost = 50.0;   // cost factor of walking along a sharp edge
  double cornerCost = 50.0;      // extra cost of passing through a corner, in mean edge lengths
};

// The cut graph on the input mesh: the set of edges to cut along.
struct CutGraph {
  std::vector<uint8_t> onCut;              // per input edge; input boundary edges are on the cut
  // Cut-graph vertices of valence != 2, in vertex order, then for each cycle that has none the
  // lowest-index vertex of that cycle.
  std::vector<Vertex> nodes;
  // Cut paths between nodes, each a list of input half-edges in order (a path may start and end
  // at the same node). Paths on an input boundary follow its boundary half-edges.
  std::vector<std::vector<Halfedge>> paths;
};

// The disk obtained by cutting: every input vertex on the cut is duplicated once per wedge.
struct CutMesh {
  SurfaceMesh disk;                        // one boundary loop; face f of disk is face f of the input
  std::vector<uint32_t> original;          // per disk vertex: the input vertex it copies
  // Per boundary half-edge of `disk`: its mate (the boundary half-edge that is the other side
  // of the same input edge, reversed), or kInvalid for edges on an input boundary and for
  // half-edges of disk that are not on its boundary.
  std::vector<uint32_t> mate;              // indexed by disk half-edge index
};

// What cutting `mesh` along `onCut` (plus its own boundary) gives, counted without building it.
struct CutTopology {
  size_t vertices = 0, edges = 0, faces = 0;
  size_t boundaryLoops = 0;
  bool loneEdge = false;  // a cut edge with both ends free: cannot be opened (it would be a digon)
  long euler() const { return long(vertices) - long(edges) + long(faces); }
  bool isDisk() const { return boundaryLoops == 1 && euler() == 1 && !loneEdge; }
};

// Throws gim::Error: (InvalidArgument) when onCut does not have one entry per edge.
CutTopology cutTopology(const SurfaceMesh& mesh, const std::vector<uint8_t>& onCut);

// Deterministic. Throws gim::Error: (Topology) when the mesh has several connected components;
// (InvalidArgument) for features of another mesh or negative / non-finite costs.
CutGraph computeCut(const SurfaceMesh& mesh, const Features& features, const CutOptions& options = {});

// Gu et al. 2002 cut augmentation: adds to `cut` the cheapest path (same edge costs as
// computeCut) from `from` to the nearest vertex already on the cut, then retraces its nodes and
// paths. The cut still opens the mesh into a disk (the path is a slit into it). Returns false,
// leaving `cut` unchanged, when `from` is already on the cut or cannot reach it. Deterministic.
// Throws gim::Error(InvalidArgument) for a cut or features of another mesh, an invalid vertex,
// or negative / non-finite costs.
bool augmentCut(const SurfaceMesh& mesh, const Features& features, CutGraph& cut, Vertex from,
                const CutOptions& options = {});

// Keeps face order and orientation; disk vertices are numbered in input vertex order, the wedges
// of one vertex counter-clockwise from its first cut edge. Throws gim::Error: (InvalidArgument)
// when cut.onCut does not match the mesh, (Topology) when the cut does not open it into a disk.
CutMesh cutAlong(const SurfaceMesh& mesh, const CutGraph& cut);

}  // namespace gim
