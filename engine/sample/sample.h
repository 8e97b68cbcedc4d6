#pragma once
// Sampling (paper §3.2): position image, uv image (the deformed grid), 8 octant normals per
// sample, one diagonal bit per quad. Octants and the diagonal bit follow shaders/gim_conventions.h.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "features/features.h"
#include "mesh/mesh.h"
#include "snap/snap.h"

namespace gim {

struct GeometryImage {
  int n = 0;                              // n x n pixels, pixel (x, y) at index y * n + x
  std::vector<glm::vec3> position;        // n * n
  std::vector<glm::vec2> uv;              // n * n: the (deformed) sample positions
  std::vector<glm::vec3> normal;          // n * n * 8: [pixel * 8 + octant], unit length
  std::vector<uint32_t> flags;            // n * n: gim_conventions.h kFlag* bits
  std::vector<uint32_t> feature;          // n * n: snapped vertex / edge index, or kInvalid

  // Metadata.
  double sharpAngleDeg = 30.0;
  bool snapped = true;                    // false for the --no-snap baseline
  std::string source;                     // input file name
  std::array<glm::vec3, 2> bounds{};      // bounding box of position

  size_t pixels() const { return size_t(n) * size_t(n); }
  const glm::vec3& octantNormal(size_t pixel, unsigned octant) const { return normal[pixel * 8 + octant]; }
  bool diagonalBD(int x, int y) const;    // quad (x, y)
};

struct SampleStats {
  size_t cornerSamples = 0;
  size_t edgeSamples = 0;
  size_t fallbackSamples = 0;   // snapped samples that fell back to the vertex normal
  size_t featureDiagonals = 0;  // quads whose diagonal follows a sharp feature
};

// Samples the mesh at the grid. With `sharpNormals` false (the --no-snap baseline) every sample
// gets one interpolated normal in all 8 octants and every quad the shorter 3D diagonal.
GeometryImage sampleGeometryImage(const SurfaceMesh& mesh, const Features& features,
                                  const std::vector<Vec2>& uv, const SampleGrid& grid,
                                  bool sharpNormals = true, SampleStats* stats = nullptr);

}  // namespace gim
