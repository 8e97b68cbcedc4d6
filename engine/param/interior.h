#pragma once
// Internal to the param module: the pieces param.cpp and interior.cpp share.
#include <vector>

#include "param/param.h"

namespace gim::param_detail {

// The mesh's single boundary loop as boundary half-edges (they run clockwise around the disk).
// Throws gim::Error(Topology) unless the mesh is one connected disk with at least 4 boundary
// vertices.
std::vector<Halfedge> diskBoundary(const SurfaceMesh& mesh);

// Fills result.uv of the interior vertices of result.mesh (boundary entries are given and kept):
// Floater mean-value map, then stretch minimization. Sets the stretch fields and iterations.
void solveInterior(Parameterization& result, const ParamOptions& options);

}  // namespace gim::param_detail
