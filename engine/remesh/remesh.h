#pragma once
// CPU reconstruction (paper §3.3): per pixel as many vertices as it has distinct octant normals,
// each quad split by its diagonal bit into two triangles whose corners take the normal of their
// octant (gim_conventions.h kTriCorner / kTriOctant). Triangles with two bit-identical corner
// positions (float bit patterns, so 0.0 and -0.0 differ) are dropped.
// Vertices are emitted pixel by pixel (row-major), within a pixel in octant order, one per
// distinct (bit-identical) octant normal.
#include <cstdint>
#include <vector>

#include "gimage/gimage.h"

namespace gim {

struct RemeshResult {
  RenderMesh mesh;
  // For each output vertex, the (pixel * 8 + octant) id it was made for: the first octant of
  // its pixel holding that normal. Triangles are emitted quad by quad (row-major over quads,
  // t0 then t1), the order the GPU triangle stream documents as well.
  std::vector<uint32_t> vertexOctantId;
  size_t droppedTriangles = 0;
};

// Throws gim::Error(InvalidArgument) when the image's arrays do not match n x n (n >= 2).
RemeshResult remesh(const GeometryImage& image);

}  // namespace gim
