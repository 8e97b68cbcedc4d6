#pragma once
// Internal to the cut module: pieces of computeCut that cut augmentation reuses.
#include <cstdint>
#include <vector>

#include "cut/cut.h"

namespace gim::cutdetail {

// Path cost of every edge (see cut.h): length * (1 + sharpEdgeCost * [sharp]) plus half the
// corner penalty per corner end.
std::vector<double> cutEdgeWeights(const SurfaceMesh& mesh, const Features& features, const CutOptions& options);

// The cut graph of a cut that opens the mesh into a disk: nodes and paths traced from onCut.
CutGraph traceCutGraph(const SurfaceMesh& mesh, std::vector<uint8_t> onCut);

}  // namespace gim::cutdetail
