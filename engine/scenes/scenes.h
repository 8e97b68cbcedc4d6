#pragma once
// Meshes generated in code, for tests, the default scene and the benchmark. All are exact,
// deterministic and consistently oriented (counter-clockwise seen from outside / from +z).
#include <vector>

#include "mesh/mesh.h"

namespace gim::scenes {

// The paper's Figure 4 case: a height field over the unit square (x, y in [0,1], z up) with one
// corner and four sharp segments running from it to the square's border; its parameterization
// is the projection (x, y). `subdivision` >= 1 refines every planar facet uniformly.
// Exact geometry (apex and ridge ends off the lines of 9, 17 and 33 sample grids, so that
// snapping moves samples, and two ridges crossing near one sample of the 9 x 9 grid, so that
// edge pass 2 has work): apex c = (0.42, 0.57, 0.5); four ridges from c to ridge ends at z = 0,
//   B = (0.16, 0), R = (1, 0.65), T = (0.89, 1), L = (0, 0.35);
// four planar facets c-B-(1,0)-R, c-R-(1,1)-T, c-T-(0,1)-L, c-L-(0,0)-B, each square corner at
// the height of its facet's plane (all negative, down to -3.75 at (0,1)). Ridge dihedral
// angles 54 to 96 degrees; every other interior edge is flat. With subdivision 1: vertex 0 = c,
// then counter-clockwise around c: 1 = B, 2 = (1,0), 3 = R, 4 = (1,1), 5 = T, 6 = (0,1),
// 7 = L, 8 = (0,0); triangles (c, ring i, ring i+1), 8 of them. Subdivision s splits each
// triangle into s * s (the ridges into s collinear edges).
// `apexHeight` scales every height (the facets stay planar, uv is unchanged); at 0.25 the ridge
// dihedral angles are still above 30 degrees and the bounding box is less dominated by the
// steep facet at (0, 1).
SurfaceMesh figure4Patch(int subdivision = 1, double apexHeight = 0.5);

// The projection parameterization of a height field patch: uv = (x, y) per vertex.
std::vector<Vec2> projectionUv(const SurfaceMesh& mesh);

// An open box: the unit cube without its bottom face (z = 0), so a topological disk whose
// boundary is the bottom square. 4 corners (the top vertices), 8 sharp segments (4 top edges,
// 4 vertical edges ending on the boundary). Each face is a `subdivision` x `subdivision` grid.
SurfaceMesh openBox(int subdivision = 4);

// A flat regular grid over the unit square with `cells` x `cells` quads, each split in two;
// vertex (x, y) has index y * (cells + 1) + x.
// All generators throw gim::Error(InvalidArgument) for a count < 1, (Resource) when too large.
SurfaceMesh flatGrid(int cells);

}  // namespace gim::scenes
