#pragma once
// Reconstruction quality: original mesh vs. reconstruction.
#include <string>

#include "features/features.h"
#include "io/io.h"
#include "mesh/mesh.h"

namespace gim {

struct EvalOptions {
  double sharpAngleDeg = 30.0;   // for sharp edges of both meshes
  double recallTolerance = 0.005;  // fraction of the original's bounding-box diagonal
  size_t samplesPerMesh = 200000;  // surface samples for the distance estimates
};

struct EvalResult {
  double diagonal = 0;       // original's bounding-box diagonal
  double rms = 0;            // symmetric RMS distance / diagonal
  double hausdorff = 0;      // symmetric Hausdorff distance / diagonal
  double psnr = 0;           // 20 log10(1 / rms)
  double normalMeanDeg = 0;  // reconstruction normal vs. closest original face normal
  double normalP95Deg = 0;
  double sharpRecall = 0;    // share of original sharp-edge length within tolerance of a reconstructed sharp edge
  size_t openEdges = 0;      // boundary edges of the reconstruction after welding by position
  size_t originalSharpEdges = 0;
  size_t reconstructionSharpEdges = 0;
};

// `reconstruction` is a RenderMesh (normals per corner); it is welded by position for topology
// and sharp-edge detection. Deterministic (fixed sample seeds).
EvalResult evaluate(const SurfaceMesh& original, const RenderMesh& reconstruction, const EvalOptions& options = {});

}  // namespace gim
