#pragma once
// The tile bounds of a level-of-detail chain (gimage/scene.h LodChain, engine/lod), measured at
// bake time with the exact distances of the fidelity evaluation.
#include <vector>

#include "gimage/gimage.h"
#include "gimage/scene.h"

namespace gim {

// Bounds of every level and tile, in LodChain::bounds order, for `chain.levels` and `chain.tiles`:
//  - sphere: centre of the box of the level's samples in the tile (its border samples included),
//    radius the distance to the farthest of them;
//  - error: the largest exact point-triangle distance from level 0's samples in the tile and the
//    centroids of level 0's triangles in the tile to the level's reconstruction (remesh());
//  - normalErrorDeg: the largest angle between the geometric normal of a level-0 triangle of the
//    tile and that of the level's triangle at its centroid: the one minimizing squared distance
//    + (h (1 - cos angle))^2, h the level's grid spacing (bounding-box diagonal / (n - 1)), so
//    that a face across a crease or the back of a fin does not count as the one under it.
// Level 0 has error 0. Throws gim::Error(InvalidArgument) when lodProblem() is not "" for the
// bounds this returns. Deterministic.
std::vector<LodTile> lodTileBounds(const GeometryImage& finest, const LodChain& chain);

}  // namespace gim
