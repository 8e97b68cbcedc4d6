#pragma once
// Parameterization of a topological disk into the unit square (paper §3, §4).
// Boundary: mapped to the square's perimeter by arc length, the four square corners on the four
// boundary vertices with the sharpest turning angle. Interior: Floater mean-value coordinates
// (a convex-combination map, never flips), then stretch minimization that keeps every triangle
// positively oriented. The result is a uv per vertex in [0,1]^2, counter-clockwise triangles
// have positive signed area.
#include <array>
#include <vector>

#include "mesh/mesh.h"

namespace gim {

struct ParamOptions {
  int stretchIterations = 10;  // 0 = Floater only
  // Signal-specialized for geometry (Sander et al. 2002, with curvature as the signal): each
  // vertex's stretch is weighted by (k / k_mean)^(1/3), clamped to [1/2, 2], before it reweights
  // its neighbours, so the minimization gives bent parts of the surface more of the square (a
  // grid of spacing h is off by about k h^2 / 8 on a surface of curvature k). k^2 at a vertex: the
  // mean of (dihedral angle / centroid distance)^2 over its edges' diamonds, edges sharper than
  // sharpAngleDeg left out. Iterations are then kept while this weighted stretch falls, and up to
  // two that raise it are run past (the first reweighting often overshoots). Multi-chart bakes
  // turn it on; single-chart bakes keep the paper's plain stretch.
  bool curvatureDensity = false;
  double sharpAngleDeg = 30.0;
};

struct Parameterization {
  // The mesh the uv belong to: the input, except that interior edges whose two ends would land
  // on the same side of the square (they would lie on the side, with zero-area triangles) are
  // split at their midpoint first. Geometry is unchanged; vertex i < input.numVertices() is the
  // input's vertex i. Every later stage works on this mesh.
  SurfaceMesh mesh;
  size_t splitEdges = 0;             // edges split for the above
  std::vector<Vec2> uv;              // per vertex of `mesh`
  std::array<Vertex, 4> squareCorners;  // mesh vertices at (0,0), (1,0), (1,1), (0,1)
  double stretchFloater = 0;         // L2 stretch after the Floater map
  double stretchFinal = 0;           // L2 stretch after minimization
  int iterations = 0;                // stretch iterations actually run
};

// Square corners: boundary vertices ranked by the sum of their face angles (smallest = sharpest;
// sums within 1e-8 rad tie), then by the 3D turning angle of the boundary polyline (largest
// first), then by vertex index; taken greedily in that order, skipping a candidate closer than
// 1/8 of the perimeter (boundary arc length) to a corner already taken (the gap is halved, then
// dropped, when that leaves fewer than four), so the corners are four distinct vertices. The corner
// at (0,0) is the one with the lexicographically smallest position (x, y, z); the others follow
// counter-clockwise. Interior solve: BiCGSTAB, u and v in two threads, preconditioned by a
// Cholesky factorization (CHOLMOD when built with it) of the symmetrized, row-rescaled weights,
// kept across stretch iterations while it stays effective; sparse LU as the fallback.
// Throws gim::Error(Topology) unless the mesh is one connected disk (one boundary loop,
// Euler characteristic 1) with at least 4 boundary vertices, gim::Error(Solver) when a solve fails.
Parameterization parameterizeDisk(const SurfaceMesh& mesh, const ParamOptions& options = {});

// Interior only: boundary uv given (one entry per vertex; only boundary vertices are read, they
// must be on the square's perimeter, counter-clockwise, with no interior edge having both ends on
// one side). The entry point the cutting stage uses for seamless boundaries. result.mesh = mesh;
// result.squareCorners[k] is the boundary vertex whose uv is exactly that square corner, invalid
// where none is. Throws gim::Error(InvalidArgument) for a boundary that breaks these rules.
// `extent`: the rectangle [0, extent.x] x [0, extent.y] instead of the unit square (a chart on a
// rectangular grid of square cells, snap/snap.h GridShape), each side in (0, 1].
Parameterization parameterizeWithBoundary(const SurfaceMesh& mesh, const std::vector<Vec2>& boundaryUv,
                                          const ParamOptions& options = {}, Vec2 extent = Vec2(1.0));

// Sander et al. 2001 L2 stretch, normalized so that 1 is an isometry up to global scale:
// sqrt( sum_f A3(f) * L2(f)^2 / sum_f A3(f) ) * sqrt( sum A2 / sum A3 ). Infinity when a
// triangle has non-positive uv area.
double l2Stretch(const SurfaceMesh& mesh, const std::vector<Vec2>& uv);

// Number of triangles with non-positive signed area in uv.
size_t countFlipped(const SurfaceMesh& mesh, const std::vector<Vec2>& uv);

// Point location in the parameter domain: which triangle contains a uv point, with barycentric
// coordinates. Uniform bucket grid over the triangles' uv bounding boxes.
class UvLocator {
public:
  // Copies what it needs. Throws gim::Error unless uv has one finite entry per vertex.
  UvLocator(const SurfaceMesh& mesh, const std::vector<Vec2>& uv);
  struct Hit {
    Face face;
    Vec3 bary;  // weights of mesh.vertices(face)[0..2]
  };
  // The triangle containing p (ties broken deterministically: lowest face index); when p lies
  // outside every triangle (round-off at the boundary), the nearest triangle with p clamped in
  // (the nearest point of that triangle's border; ties again by lowest face index). The weights
  // are non-negative and sum to 1.
  Hit locate(Vec2 p) const;

private:
  double distance2(uint32_t face, Vec2 p, Vec3& bary) const;

  std::vector<std::array<uint32_t, 3>> tris_;  // copies: the locator does not refer to its inputs
  std::vector<Vec2> uv_;
  int cells_ = 1;                        // cells_ x cells_ buckets over [lo_, hi_]
  Vec2 lo_{0}, scale_{1};                // cell of p: (p - lo_) * scale_
  std::vector<uint32_t> start_, items_;  // faces of cell c: items_[start_[c] .. start_[c + 1]), ascending
};

}  // namespace gim
