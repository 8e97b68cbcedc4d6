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
  // A reconstruction sharp edge only recalls an original one that it runs along: their
  // directions differ by at most this angle. Without it, the staircase of creases a regular
  // grid leaves beside a crease (edges across the crease, not along it) would count as recall.
  double recallMaxAngleDeg = 30.0;
  size_t samplesPerMesh = 200000;  // surface samples for the distance estimates
};

// A PSNR above this is exact up to float round-off (rms below 3e-8 of the diagonal): two such
// bakes tie when compared.
constexpr double kExactPsnrDb = 150.0;

struct EvalResult {
  double diagonal = 0;       // original's bounding-box diagonal
  double rms = 0;            // symmetric RMS distance / diagonal
  double hausdorff = 0;      // symmetric Hausdorff distance / diagonal
  double psnr = 0;           // 20 log10(1 / rms)
  double normalMeanDeg = 0;  // reconstruction normal vs. closest original face normal
  double normalP95Deg = 0;
  double sharpRecall = 0;    // share of original sharp-edge length within tolerance of a reconstructed sharp edge
  size_t openEdges = 0;      // boundary edges of the reconstruction after welding by position
  size_t nonManifoldEdges = 0;  // welded edges of three or more triangles
  double flippedShare = 0;   // share of the reconstruction's area facing against the original
  size_t originalSharpEdges = 0;
  size_t reconstructionSharpEdges = 0;
};

// `reconstruction` is a RenderMesh (normals per corner); it is welded by exact position for
// topology and sharp-edge detection. Deterministic (fixed sample seeds, no threads).
//  - Distances: `samplesPerMesh` area-uniform (stratified) samples on each surface plus all
//    vertices, each to the exact closest point of the other surface. Zero-area reconstruction
//    triangles get no samples (they still count as geometry: their edges).
//  - Normal error: at each reconstruction sample, the interpolated corner normal against the
//    face normal of the closest original triangle. Samples near original creases are kept, so
//    a blurred crease shows up here.
//  - Reconstruction sharp edges: welded edges of exactly two triangles whose face normals differ
//    by more than sharpAngleDeg, or whose corner normals differ by more than it at both ends
//    (a shading crease). Edges of one triangle are open; of three or more, non-manifold.
//  - Flipped share: the share of the reconstruction samples whose triangle's face normal points
//    against the face normal of the closest original triangle (dot < 0), with no original face
//    that faces the same way within twice that distance plus 1e-4 of the diagonal (near a crease
//    sharper than 90 degrees the closest face can be the one across it): the area of folds.
//  - Recall: each original sharp edge is cut into pieces of length <= tolerance / 2; a piece
//    counts when its midpoint is within tolerance of a reconstruction sharp edge. 1 when the
//    original has no sharp edges.
// Throws gim::Error: InvalidArgument (options, index count, normal count), IndexOutOfRange,
// NonFinite, EmptyMesh (no reconstruction triangle with non-zero area).
EvalResult evaluate(const SurfaceMesh& original, const RenderMesh& reconstruction, const EvalOptions& options = {});

}  // namespace gim
