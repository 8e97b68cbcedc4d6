// Interior solve: Floater mean-value map and Yoshizawa-Belyaev-Seidel stretch minimization.
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/SparseCore>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseLU>

#include "core/error.h"
#include "param/interior.h"

namespace gim {
namespace {

struct FaceStretch {
  double l2sq = 0;  // Sander's L2(f)^2 = (|S_s|^2 + |S_t|^2) / 2
  double area3 = 0, area2 = 0;
};

FaceStretch faceStretch(const SurfaceMesh& mesh, const std::vector<Vec2>& uv, Face f) {
  const auto v = mesh.vertices(f);
  const Vec3 q0 = mesh.position(v[0]), q1 = mesh.position(v[1]), q2 = mesh.position(v[2]);
  const Vec2 p0 = uv[v[0].idx], p1 = uv[v[1].idx], p2 = uv[v[2].idx];
  FaceStretch s;
  const double twiceA2 = (p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x);
  s.area2 = twiceA2 / 2;
  s.area3 = glm::length(glm::cross(q1 - q0, q2 - q0)) / 2;
  if (!(twiceA2 > 0)) {
    s.l2sq = std::numeric_limits<double>::infinity();
    return s;
  }
  const Vec3 ss = (q0 * (p1.y - p2.y) + q1 * (p2.y - p0.y) + q2 * (p0.y - p1.y)) / twiceA2;
  const Vec3 st = (q0 * (p2.x - p1.x) + q1 * (p0.x - p2.x) + q2 * (p1.x - p0.x)) / twiceA2;
  s.l2sq = (glm::dot(ss, ss) + glm::dot(st, st)) / 2;
  return s;
}

// tan(a/2) of the angle a between e1 and e2, without trigonometry: |e1 x e2| / (|e1||e2| + e1.e2).
double tanHalfAngle(Vec3 e1, Vec3 e2) {
  return glm::length(glm::cross(e1, e2)) / (glm::length(e1) * glm::length(e2) + glm::dot(e1, e2));
}

// Preconditioner for BiCGSTAB: a Cholesky factorization of a symmetric Laplacian with the same
// graph (weights (w_ij + w_ji) / 2, Dirichlet coupling w_ij to the boundary). It is spectrally
// close to the mean-value matrix, so the iteration count stays small at any mesh size, and the
// factorization (AMD ordering) is far cheaper than a sparse LU of the unsymmetric matrix.
using SparseMatrix = Eigen::SparseMatrix<double>;
using Cholesky = Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>>;

class CholeskyPreconditioner {
public:
  void attach(const Cholesky* factor) { factor_ = factor; }
  template <class M>
  CholeskyPreconditioner& analyzePattern(const M&) { return *this; }
  template <class M>
  CholeskyPreconditioner& factorize(const M&) { return *this; }
  template <class M>
  CholeskyPreconditioner& compute(const M&) { return *this; }
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const { return factor_->solve(b); }
  Eigen::ComputationInfo info() const { return factor_ ? factor_->info() : Eigen::InvalidInput; }

private:
  const Cholesky* factor_ = nullptr;
};

// The linear system "every interior vertex is the weighted mean of its neighbours", with the
// sparsity pattern built once and the values rewritten for each set of weights. The pattern is
// symmetric, so the matrix and its preconditioner share one layout.
class InteriorSystem {
public:
  explicit InteriorSystem(const SurfaceMesh& mesh) : mesh_(mesh), unknown_(mesh.numVertices(), kInvalid) {
    for (uint32_t v = 0; v < mesh.numVertices(); ++v) {
      if (mesh.isBoundary(Vertex(v))) continue;
      unknown_[v] = uint32_t(interior_.size());
      interior_.push_back(Vertex(v));
    }
    const Eigen::Index n = Eigen::Index(interior_.size());
    std::vector<Eigen::Triplet<double>> pattern;
    for (uint32_t r = 0; r < interior_.size(); ++r) {
      pattern.emplace_back(r, r, 1.0);
      forEachOutgoing(interior_[r], [&](Halfedge h) {
        const uint32_t c = unknown_[mesh.toVertex(h).idx];
        if (c != kInvalid) pattern.emplace_back(r, c, 1.0);
      });
    }
    matrix_.resize(n, n);
    matrix_.setFromTriplets(pattern.begin(), pattern.end());
    matrix_.makeCompressed();
    symmetric_ = matrix_;
    diagSlot_.resize(interior_.size());
    offSlot_.assign(mesh.numHalfedges(), -1);
    const double* values = matrix_.valuePtr();
    for (uint32_t r = 0; r < interior_.size(); ++r) {
      diagSlot_[r] = &matrix_.coeffRef(r, r) - values;
      forEachOutgoing(interior_[r], [&](Halfedge h) {
        const uint32_t c = unknown_[mesh.toVertex(h).idx];
        if (c != kInvalid) offSlot_[h.idx] = &matrix_.coeffRef(r, c) - values;
      });
    }
    rhs_.resize(n, 2);
    if (n > 0) cholesky_.analyzePattern(symmetric_);
  }

  size_t numUnknowns() const { return interior_.size(); }

  // weight[h] for each half-edge h leaving an interior vertex. Writes the interior uv; when
  // `warm`, the interior uv already there are the starting guess.
  void solve(const std::vector<double>& weight, std::vector<Vec2>& uv, bool warm) {
    if (interior_.empty()) return;
    double* values = matrix_.valuePtr();
    double* sym = symmetric_.valuePtr();
    for (uint32_t r = 0; r < interior_.size(); ++r) {
      double diag = 0, symDiag = 0;
      Vec2 b(0.0);
      forEachOutgoing(interior_[r], [&](Halfedge h) {
        const double w = weight[h.idx];
        const Vertex j = mesh_.toVertex(h);
        diag += w;
        if (unknown_[j.idx] != kInvalid) {
          const double mean = (w + weight[SurfaceMesh::opposite(h).idx]) / 2;
          values[offSlot_[h.idx]] = -w;
          sym[offSlot_[h.idx]] = -mean;
          symDiag += mean;
        } else {
          b += w * uv[j.idx];
          symDiag += w;
        }
      });
      values[diagSlot_[r]] = diag;
      sym[diagSlot_[r]] = symDiag;
      rhs_(r, 0) = b.x;
      rhs_(r, 1) = b.y;
    }
    // The preconditioner is factored once, from the first weights: the reweighted matrices stay
    // close enough to it. Refactored only when the iteration stalls; LU as the last resort.
    Eigen::MatrixX2d x(rhs_.rows(), 2);
    bool solved = factored_ && iterativeSolve(uv, warm, x);
    if (!solved) {
      cholesky_.factorize(symmetric_);
      factored_ = cholesky_.info() == Eigen::Success;
      solved = factored_ && iterativeSolve(uv, warm, x);
    }
    if (!solved) directSolve(x);
    for (uint32_t r = 0; r < interior_.size(); ++r) {
      if (!std::isfinite(x(r, 0)) || !std::isfinite(x(r, 1)))
        throw Error(ErrorKind::Solver, "parameterization: linear solve gave a non-finite uv at vertex " +
                                           std::to_string(interior_[r].idx));
      uv[interior_[r].idx] = Vec2(x(r, 0), x(r, 1));
    }
  }

  template <class F>
  void forEachOutgoing(Vertex v, F&& f) const {
    const Halfedge start = mesh_.halfedge(v);
    Halfedge h = start;
    do {
      f(h);
      h = mesh_.nextAroundVertex(h);
    } while (h != start);
  }

private:
  bool iterativeSolve(const std::vector<Vec2>& uv, bool warm, Eigen::MatrixX2d& x) {
    Eigen::MatrixX2d guess(rhs_.rows(), 2);
    if (warm) {
      for (uint32_t r = 0; r < interior_.size(); ++r) guess.row(r) = Eigen::RowVector2d(uv[interior_[r].idx].x, uv[interior_[r].idx].y);
    } else {
      guess = cholesky_.solve(rhs_);
    }
    Eigen::BiCGSTAB<SparseMatrix, CholeskyPreconditioner> bicgstab;
    bicgstab.preconditioner().attach(&cholesky_);
    bicgstab.setTolerance(kTolerance);
    bicgstab.setMaxIterations(kMaxIterations);
    bicgstab.compute(matrix_);
    for (int c = 0; c < 2; ++c) {
      x.col(c) = bicgstab.solveWithGuess(rhs_.col(c), guess.col(c));
      // Round-off may keep the residual just above kTolerance on huge meshes; that is still fine.
      if (bicgstab.info() != Eigen::Success && !(bicgstab.error() <= kAcceptable)) return false;
    }
    return true;
  }

  // Fallback when BiCGSTAB stalls: sparse LU of the mean-value matrix (slow at large sizes).
  void directSolve(Eigen::MatrixX2d& x) {
    Eigen::SparseLU<SparseMatrix, Eigen::COLAMDOrdering<int>> lu;
    lu.compute(matrix_);
    if (lu.info() != Eigen::Success)
      throw Error(ErrorKind::Solver, "parameterization: sparse LU factorization failed (" + lu.lastErrorMessage() +
                                         ") for " + std::to_string(interior_.size()) + " interior vertices");
    x = lu.solve(rhs_);
  }

  static constexpr double kTolerance = 1e-13, kAcceptable = 1e-10;  // relative residual
  static constexpr int kMaxIterations = 200;

  const SurfaceMesh& mesh_;
  std::vector<uint32_t> unknown_;
  std::vector<Vertex> interior_;
  SparseMatrix matrix_, symmetric_;
  std::vector<Eigen::Index> diagSlot_;
  std::vector<Eigen::Index> offSlot_;
  Eigen::MatrixX2d rhs_;
  Cholesky cholesky_;
  bool factored_ = false;
};

// Floater's mean-value weights w_ij = (tan(a/2) + tan(b/2)) / |x_i - x_j|, a and b the angles at
// i of the two faces beside edge ij; per half-edge leaving an interior vertex, 0 elsewhere.
std::vector<double> meanValueWeights(const SurfaceMesh& mesh) {
  // cornerTan[h]: tan of half the face angle at toVertex(h) in face(h).
  std::vector<double> cornerTan(mesh.numHalfedges(), 0.0);
  for (uint32_t h = 0; h < mesh.numHalfedges(); ++h) {
    if (mesh.isBoundary(Halfedge(h))) continue;
    const Vec3 p = mesh.position(mesh.toVertex(Halfedge(h)));
    cornerTan[h] = tanHalfAngle(mesh.position(mesh.fromVertex(Halfedge(h))) - p,
                                mesh.position(mesh.toVertex(mesh.next(Halfedge(h)))) - p);
  }
  std::vector<double> weight(mesh.numHalfedges(), 0.0);
  for (uint32_t h = 0; h < mesh.numHalfedges(); ++h) {
    const Halfedge he(h);
    if (mesh.isBoundary(mesh.fromVertex(he))) continue;
    weight[h] = (cornerTan[mesh.prev(he).idx] + cornerTan[SurfaceMesh::opposite(he).idx]) /
                mesh.edgeLength(SurfaceMesh::edge(he));
  }
  return weight;
}

// Per-vertex stretch sigma_j = sqrt(sum A3 L2^2 / sum A3) over the faces at j, divided by the
// mesh's L2 stretch (the scale does not change the solution but keeps the weights near 1).
std::vector<double> vertexStretch(const SurfaceMesh& mesh, const std::vector<Vec2>& uv) {
  std::vector<double> num(mesh.numVertices(), 0.0), den(mesh.numVertices(), 0.0);
  double totalNum = 0, totalDen = 0;
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
    const FaceStretch s = faceStretch(mesh, uv, Face(f));
    for (Vertex v : mesh.vertices(Face(f))) {
      num[v.idx] += s.area3 * s.l2sq;
      den[v.idx] += s.area3;
    }
    totalNum += s.area3 * s.l2sq;
    totalDen += s.area3;
  }
  const double global = std::sqrt(totalNum / totalDen);
  for (size_t v = 0; v < num.size(); ++v) num[v] = std::sqrt(num[v] / den[v]) / global;
  return num;
}

}  // namespace

void param_detail::solveInterior(Parameterization& result, const ParamOptions& options) {
  const SurfaceMesh& mesh = result.mesh;
  InteriorSystem system(mesh);
  std::vector<double> weight = meanValueWeights(mesh);
  system.solve(weight, result.uv, false);
  result.stretchFloater = l2Stretch(mesh, result.uv);
  result.stretchFinal = result.stretchFloater;
  result.iterations = 0;
  if (system.numUnknowns() == 0) return;

  // Yoshizawa, Belyaev, Seidel 2004: w_ij <- w_ij / sigma_j. The neighbour's stretch, not the
  // vertex's own: dividing a whole row by sigma_i would leave its solution unchanged. A high-
  // stretch neighbour pulls less, so the region around it grows in uv. Weights stay positive, so
  // every iterate is a convex-combination map; an iterate flipped by round-off is rejected.
  std::vector<Vec2> current = result.uv;
  for (int it = 1; it <= options.stretchIterations; ++it) {
    const std::vector<double> sigma = vertexStretch(mesh, current);
    for (uint32_t h = 0; h < mesh.numHalfedges(); ++h)
      if (weight[h] != 0) weight[h] /= sigma[mesh.toVertex(Halfedge(h)).idx];
    system.solve(weight, current, true);
    result.iterations = it;
    if (countFlipped(mesh, current) != 0) break;
    const double stretch = l2Stretch(mesh, current);
    if (!(stretch < result.stretchFinal)) break;
    const double improvement = (result.stretchFinal - stretch) / result.stretchFinal;
    result.stretchFinal = stretch;
    result.uv = current;
    if (improvement < 1e-4) break;
  }
}

double l2Stretch(const SurfaceMesh& mesh, const std::vector<Vec2>& uv) {
  if (uv.size() != mesh.numVertices())
    throw Error(ErrorKind::InvalidArgument, "l2Stretch: " + std::to_string(uv.size()) + " uv for " +
                                                std::to_string(mesh.numVertices()) + " vertices");
  double sum3 = 0, sum2 = 0, weighted = 0;
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
    const FaceStretch s = faceStretch(mesh, uv, Face(f));
    if (!(s.area2 > 0)) return std::numeric_limits<double>::infinity();
    sum3 += s.area3;
    sum2 += s.area2;
    weighted += s.area3 * s.l2sq;
  }
  if (!(sum3 > 0)) return std::numeric_limits<double>::infinity();
  return std::sqrt(weighted / sum3) * std::sqrt(sum2 / sum3);
}

size_t countFlipped(const SurfaceMesh& mesh, const std::vector<Vec2>& uv) {
  if (uv.size() != mesh.numVertices())
    throw Error(ErrorKind::InvalidArgument, "countFlipped: " + std::to_string(uv.size()) + " uv for " +
                                                std::to_string(mesh.numVertices()) + " vertices");
  size_t flipped = 0;
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
    const auto v = mesh.vertices(Face(f));
    const Vec2 p0 = uv[v[0].idx], p1 = uv[v[1].idx], p2 = uv[v[2].idx];
    const double twiceArea = (p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x);
    if (!(twiceArea > 0)) ++flipped;
  }
  return flipped;
}

}  // namespace gim
