#pragma once
// CPU reconstruction (paper §3.3): per pixel as many vertices as it has distinct octant normals,
// each quad split by its diagonal bit into two triangles whose corners take the normal of their
// octant (gim_conventions.h kTriCorner / kTriOctant). Triangles with two bit-identical corner
// positions are dropped.
#include <cstdint>
#include <vector>

#include "io/io.h"
#include "sample/sample.h"

namespace gim {

struct RemeshResult {
  RenderMesh mesh;
  // For each output vertex, the (pixel * 8 + octant) id it was made for: the first octant of
  // its pixel holding that normal. Triangles are emitted quad by quad (row-major over quads,
  // t0 then t1), the order the GPU triangle stream documents as well.
  std::vector<uint32_t> vertexOctantId;
  size_t droppedTriangles = 0;
};

RemeshResult remesh(const GeometryImage& image);

}  // namespace gim
