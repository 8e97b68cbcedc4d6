#pragma once
// Meshes generated in code, for tests, the default scene and the benchmark. All are exact,
// deterministic and consistently oriented (counter-clockwise seen from outside / from +z).
#include <vector>

#include "mesh/mesh.h"

namespace gim::scenes {

// The paper's Figure 4 case: a height field over the unit square (x, y in [0,1], z up) with one
// corner and four sharp segments running from it to the square's border; its parameterization
// is the projection (x, y). `subdivision` >= 1 refines every planar facet uniformly.
SurfaceMesh figure4Patch(int subdivision = 1);

// The projection parameterization of a height field patch: uv = (x, y) per vertex.
std::vector<Vec2> projectionUv(const SurfaceMesh& mesh);

// An open box: the unit cube without its bottom face (z = 0), so a topological disk whose
// boundary is the bottom square. 4 corners (the top vertices), 8 sharp segments (4 top edges,
// 4 vertical edges ending on the boundary). Each face is a `subdivision` x `subdivision` grid.
SurfaceMesh openBox(int subdivision = 4);

// A flat regular grid over the unit square with `cells` x `cells` quads, each split in two.
SurfaceMesh flatGrid(int cells);

}  // namespace gim::scenes
