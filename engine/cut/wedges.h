#pragma once
// Internal to the cut module: the wedges of a cut (fans of faces between consecutive cut edges
// around a vertex) and the boundary loops the cut would open, both found by rotation.
#include <cstdint>
#include <vector>

#include "mesh/mesh.h"

namespace gim::cutdetail {

// Per edge: on the cut or on the input boundary (an input boundary is always cut).
std::vector<uint8_t> cutOrBoundary(const SurfaceMesh& mesh, const std::vector<uint8_t>& onCut);

// wedgeOf[h] for every half-edge h with a face: the wedge of fromVertex(h) that contains face(h).
// Wedges are numbered in vertex order, counter-clockwise from the vertex's first cut spoke.
// Returns the number of wedges; wedgeVertex (if given) receives each wedge's vertex.
size_t assignWedges(const SurfaceMesh& mesh, const std::vector<uint8_t>& cut, std::vector<uint32_t>& wedgeOf,
                    std::vector<uint32_t>* wedgeVertex);

}  // namespace gim::cutdetail
