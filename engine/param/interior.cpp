// Interior solve: Floater mean-value map and Yoshizawa-Belyaev-Seidel stretch minimization.
#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <limits>
#include <numbers>
#include <string>
#include <system_error>
#include <thread>

#include <Eigen/SparseCore>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseLU>
#ifdef GIM_HAVE_CHOLMOD
#include <cholmod.h>
#endif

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

// tan(a/2) of the angle a between e1 and e2, without trigonometry: |e1 x e2| / (|e1||e2| + e1.e2),
// at most kMaxTanHalf. At a vertex between two of its neighbours on one line (a sliver whose angle
// rounds to pi, as cuts and edge splits can leave along a thin face) the denominator is round-off:
// 0 (an infinite weight, a row no solver takes: the plate with holes at 512^2, 221 infinite
// coefficients, sparse LU "structurally singular") or just below it (a negative weight). Both are
// capped, and 0 / 0 too. (No edge has zero length: SurfaceMesh::build refuses zero-area faces.)
constexpr double kMaxTanHalf = 1e6;  // a = pi - 2e-6
double tanHalfAngle(Vec3 e1, Vec3 e2) {
  const double t = glm::length(glm::cross(e1, e2)) / (glm::length(e1) * glm::length(e2) + glm::dot(e1, e2));
  return t >= 0 && t < kMaxTanHalf ? t : kMaxTanHalf;
}

using SparseMatrix = Eigen::SparseMatrix<double>;

#ifdef GIM_HAVE_CHOLMOD
// Cholesky factorization of a symmetric positive definite matrix (its lower triangle is read):
// CHOLMOD's supernodal LL^T, ordered by AMD or METIS, whichever fills less (METIS, by far, on
// large meshes). Several times faster than a simplicial factorization at 10^5+ unknowns.
class SymmetricFactor {
public:
  // What one thread needs to solve with the (shared, read-only) factor: CHOLMOD's solve writes
  // its status and workspace into a cholmod_common, so each thread has its own.
  class Workspace {
  public:
    Workspace() {
      cholmod_start(&common_);
      common_.print = 0;
    }
    ~Workspace() {
      cholmod_free_dense(&x_, &common_);
      cholmod_free_dense(&y_, &common_);
      cholmod_free_dense(&e_, &common_);
      cholmod_finish(&common_);
    }
    Workspace(const Workspace&) = delete;
    Workspace& operator=(const Workspace&) = delete;

  private:
    friend class SymmetricFactor;
    cholmod_common common_;
    cholmod_dense *x_ = nullptr, *y_ = nullptr, *e_ = nullptr;
  };

  SymmetricFactor() {
    cholmod_start(&common_);
    common_.print = 0;  // failures are reported by the return values, not printed
    common_.nmethods = 2;
    common_.method[0].ordering = CHOLMOD_AMD;
    common_.method[1].ordering = CHOLMOD_METIS;
    common_.postorder = 1;
  }
  ~SymmetricFactor() {
    if (factor_) cholmod_free_factor(&factor_, &common_);
    cholmod_finish(&common_);
  }
  SymmetricFactor(const SymmetricFactor&) = delete;
  SymmetricFactor& operator=(const SymmetricFactor&) = delete;

  bool analyze(SparseMatrix& m) {
    cholmod_sparse a = view(m);
    factor_ = cholmod_analyze(&a, &common_);
    if (!factor_) {  // e.g. a CHOLMOD built without METIS: its default choice
      common_.nmethods = 0;
      factor_ = cholmod_analyze(&a, &common_);
    }
    return factor_ != nullptr;
  }
  bool factorize(SparseMatrix& m) {
    if (!factor_) return false;
    cholmod_sparse a = view(m);
    return cholmod_factorize(&a, factor_, &common_) && common_.status == CHOLMOD_OK && factor_->minor == factor_->n;
  }
  // x = M^-1 b; false when CHOLMOD fails (out of memory).
  bool solve(const Eigen::VectorXd& b, Eigen::VectorXd& x, Workspace& w) const {
    cholmod_dense rhs{};
    rhs.nrow = rhs.d = rhs.nzmax = size_t(b.size());
    rhs.ncol = 1;
    rhs.x = const_cast<double*>(b.data());
    rhs.xtype = CHOLMOD_REAL;
    rhs.dtype = CHOLMOD_DOUBLE;
    if (!cholmod_solve2(CHOLMOD_A, factor_, &rhs, nullptr, &w.x_, nullptr, &w.y_, &w.e_, &w.common_)) return false;
    x = Eigen::Map<const Eigen::VectorXd>(static_cast<const double*>(w.x_->x), b.size());
    return true;
  }

private:
  static cholmod_sparse view(SparseMatrix& m) {
    cholmod_sparse a{};
    a.nrow = size_t(m.rows());
    a.ncol = size_t(m.cols());
    a.nzmax = size_t(m.nonZeros());
    a.p = m.outerIndexPtr();
    a.i = m.innerIndexPtr();
    a.x = m.valuePtr();
    a.stype = -1;  // symmetric, lower triangle stored
    a.itype = CHOLMOD_INT;
    a.xtype = CHOLMOD_REAL;
    a.dtype = CHOLMOD_DOUBLE;
    a.sorted = 1;
    a.packed = 1;
    return a;
  }

  cholmod_common common_;
  cholmod_factor* factor_ = nullptr;
};
#else
// Cholesky factorization of a symmetric positive definite matrix (its lower triangle is read):
// Eigen's simplicial LDL^T with AMD ordering (CHOLMOD, when found at build time, is faster).
class SymmetricFactor {
public:
  struct Workspace {};  // Eigen's solve is const and allocates its own temporaries
  bool analyze(SparseMatrix& m) {
    factor_.analyzePattern(m);
    return factor_.info() == Eigen::Success;
  }
  bool factorize(SparseMatrix& m) {
    factor_.factorize(m);
    return factor_.info() == Eigen::Success;
  }
  bool solve(const Eigen::VectorXd& b, Eigen::VectorXd& x, Workspace&) const {
    x = factor_.solve(b);
    return true;
  }

private:
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>> factor_;
};
#endif

// BiCGSTAB's preconditioner: P^-1 r = t * Sym^-1 (r / s), see InteriorSystem.
class ScaledCholeskyPreconditioner {
public:
  void attach(const SymmetricFactor* factor, const Eigen::VectorXd* rowScale, const Eigen::VectorXd* colScale,
              SymmetricFactor::Workspace* workspace) {
    factor_ = factor;
    rowScale_ = rowScale;
    colScale_ = colScale;
    workspace_ = workspace;
  }
  template <class M>
  ScaledCholeskyPreconditioner& analyzePattern(const M&) { return *this; }
  template <class M>
  ScaledCholeskyPreconditioner& factorize(const M&) { return *this; }
  template <class M>
  ScaledCholeskyPreconditioner& compute(const M&) { return *this; }
  template <class V>
  Eigen::VectorXd solve(const V& r) const {
    const Eigen::VectorXd scaled = r.array() / rowScale_->array();
    Eigen::VectorXd x;
    if (!factor_->solve(scaled, x, *workspace_)) x.setConstant(scaled.size(), std::numeric_limits<double>::quiet_NaN());
    return x.array() * colScale_->array();
  }
  Eigen::ComputationInfo info() const { return factor_ ? Eigen::Success : Eigen::InvalidInput; }

private:
  const SymmetricFactor* factor_ = nullptr;
  const Eigen::VectorXd *rowScale_ = nullptr, *colScale_ = nullptr;
  SymmetricFactor::Workspace* workspace_ = nullptr;
};

// The linear system "every interior vertex is the weighted mean of its neighbours", with the
// sparsity pattern built once and the values rewritten for each set of weights. The pattern is
// symmetric, so the matrix and its preconditioner share one layout.
//
// Solved by BiCGSTAB, preconditioned by a Cholesky factorization of a symmetric Laplacian with
// the same graph (the ordering is computed once). The stretch reweighting w_ij = w0_ij / s_j
// (s: the product of the vertex stretches so far) leaves the matrix far from symmetric, but
// scaling row i by 1 / s_i gives off-diagonals w0_ij / (s_i s_j), as close to symmetric as the
// mean-value weights themselves. So the preconditioner Sym is the symmetric part of the
// row-scaled matrix (Dirichlet coupling to the boundary on the diagonal), P^-1 r = Sym^-1 (r / s):
// about 8 iterations at any mesh size. A factorization costs about as much as 15 iterations on
// large meshes, so it is kept for the next weights, w = w_f / t_j with t = s / s_f: that matrix
// is about A_f diag(t)^-1, so P^-1 r = t * Sym_f^-1 (r / s_f). Refactored when that takes too long.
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
      for (const Halfedge h : mesh_.outgoing(interior_[r])) {
        const uint32_t c = unknown_[mesh.toVertex(h).idx];
        if (c != kInvalid) pattern.emplace_back(r, c, 1.0);
      }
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
      for (const Halfedge h : mesh_.outgoing(interior_[r])) {
        const uint32_t c = unknown_[mesh.toVertex(h).idx];
        if (c != kInvalid) offSlot_[h.idx] = &matrix_.coeffRef(r, c) - values;
      }
    }
    rhs_.resize(n, 2);
    rowScale_.resize(n);
    colScale_.resize(n);
    analyzed_ = n > 0 && factor_.analyze(symmetric_);
  }

  size_t numUnknowns() const { return interior_.size(); }

  // weight[h] for each half-edge h leaving an interior vertex; scale[v] per vertex: the s above
  // (all 1 for the plain mean-value weights). Writes the interior uv; when `warm`, the interior
  // uv already there are the starting guess.
  // `direct`: sparse LU instead of the preconditioned iteration (the retry for a badly scaled
  // system whose iterative solution round-off flipped).
  void solve(const std::vector<double>& weight, const std::vector<double>& scale, std::vector<Vec2>& uv, bool warm,
             bool direct = false) {
    if (interior_.empty()) return;
    double* values = matrix_.valuePtr();
    double* sym = symmetric_.valuePtr();
    for (uint32_t r = 0; r < interior_.size(); ++r) {
      double diag = 0, symDiag = 0;
      const double si = scale[interior_[r].idx];
      Vec2 b(0.0);
      for (const Halfedge h : mesh_.outgoing(interior_[r])) {
        const double w = weight[h.idx];
        const Vertex j = mesh_.toVertex(h);
        diag += w;
        if (unknown_[j.idx] != kInvalid) {
          const double mean = (w / si + weight[SurfaceMesh::opposite(h).idx] / scale[j.idx]) / 2;
          values[offSlot_[h.idx]] = -w;
          sym[offSlot_[h.idx]] = -mean;
          symDiag += mean;
        } else {
          b += w * uv[j.idx];
          symDiag += w / si;
        }
      }
      values[diagSlot_[r]] = diag;
      sym[diagSlot_[r]] = symDiag;
      rowScale_[r] = si;
      rhs_(r, 0) = b.x;
      rhs_(r, 1) = b.y;
    }
    Eigen::MatrixX2d x = Eigen::MatrixX2d::Zero(rhs_.rows(), 2);
    if (warm)
      for (uint32_t r = 0; r < interior_.size(); ++r) x.row(r) = Eigen::RowVector2d(uv[interior_[r].idx].x, uv[interior_[r].idx].y);
    const Eigen::MatrixX2d guess = x;
    bool solved = false;
    int iterations = 0;
    if (direct) {
      directSolve(x);
      solved = true;
    }
    if (!solved && factored_ && !refactorNext_) {
      for (uint32_t r = 0; r < interior_.size(); ++r) colScale_[r] = rowScale_[r] / factorScale_[r];
      solved = iterativeSolve(warm, false, x, iterations);
      refactorNext_ = iterations > kReuseIterations / 2;
      if (!solved && x.allFinite()) warm = true;  // go on from there
      else if (!solved) x = guess;
    }
    if (!solved) {
      factored_ = analyzed_ && factor_.factorize(symmetric_);
      factorScale_ = rowScale_;
      colScale_.setOnes();
      refactorNext_ = false;
      solved = factored_ && iterativeSolve(warm, true, x, iterations);
    }
    if (!solved) directSolve(x);
    for (uint32_t r = 0; r < interior_.size(); ++r) {
      if (!std::isfinite(x(r, 0)) || !std::isfinite(x(r, 1)))
        throw Error(ErrorKind::Solver, "parameterization: linear solve gave a non-finite uv at vertex " +
                                           std::to_string(interior_[r].idx));
      uv[interior_[r].idx] = Vec2(x(r, 0), x(r, 1));
    }
  }

private:
  // The u and v systems are independent: one thread each (sharing the factor read-only), the
  // same arithmetic as one after the other, so the result does not depend on the threading.
  // With a reused factor only full convergence counts (else it is refactored); with a fresh one,
  // a residual that round-off keeps just above kTolerance is fine.
  bool iterativeSolve(bool warm, bool freshFactor, Eigen::MatrixX2d& x, int& iterations) {
    std::array<bool, 2> ok{false, false};
    std::array<int, 2> count{0, 0};
    std::array<std::exception_ptr, 2> failure;
    auto column = [&](int c) {
      try {
        SymmetricFactor::Workspace workspace;
        Eigen::BiCGSTAB<SparseMatrix, ScaledCholeskyPreconditioner> bicgstab;
        bicgstab.preconditioner().attach(&factor_, &factorScale_, &colScale_, &workspace);
        bicgstab.setTolerance(kTolerance);
        bicgstab.setMaxIterations(freshFactor ? kMaxIterations : kReuseIterations);
        bicgstab.compute(matrix_);
        const Eigen::VectorXd guess = warm ? Eigen::VectorXd(x.col(c)) : bicgstab.preconditioner().solve(rhs_.col(c));
        x.col(c) = bicgstab.solveWithGuess(rhs_.col(c), guess);
        ok[size_t(c)] = bicgstab.info() == Eigen::Success || (freshFactor && bicgstab.error() <= kAcceptable);
        count[size_t(c)] = int(bicgstab.iterations());
      } catch (...) {
        failure[size_t(c)] = std::current_exception();
      }
    };
    std::thread second;
    try {
      second = std::thread(column, 1);
    } catch (const std::system_error&) {
      column(1);  // no thread to be had: the same work, in turn
    }
    column(0);
    if (second.joinable()) second.join();
    for (const std::exception_ptr& e : failure)
      if (e) std::rethrow_exception(e);
    iterations = std::max(count[0], count[1]);
    return ok[0] && ok[1];
  }

  // Fallback when BiCGSTAB fails: sparse LU of the mean-value matrix (slow at large sizes).
  void directSolve(Eigen::MatrixX2d& x) {
    Eigen::SparseLU<SparseMatrix, Eigen::COLAMDOrdering<int>> lu;
    lu.compute(matrix_);
    if (lu.info() != Eigen::Success)
      throw Error(ErrorKind::Solver, "parameterization: sparse LU factorization failed (" + lu.lastErrorMessage() +
                                         ") for " + std::to_string(interior_.size()) + " interior vertices");
    x = lu.solve(rhs_);
  }

  static constexpr double kTolerance = 1e-13, kAcceptable = 1e-10;  // relative residual
  static constexpr int kMaxIterations = 200, kReuseIterations = 24;

  const SurfaceMesh& mesh_;
  std::vector<uint32_t> unknown_;
  std::vector<Vertex> interior_;
  SparseMatrix matrix_, symmetric_;
  std::vector<Eigen::Index> diagSlot_;
  std::vector<Eigen::Index> offSlot_;
  Eigen::MatrixX2d rhs_;
  Eigen::VectorXd rowScale_, factorScale_, colScale_;  // s, s_f and t of each unknown
  SymmetricFactor factor_;
  bool analyzed_ = false, factored_ = false, refactorNext_ = false;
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

// Per vertex, the factor its stretch is weighted by so that the stretch minimization gives it
// more samples where the surface bends: (k / k_mean)^(1/3) clamped to [1/2, 2], k^2 the mean of
// (dihedral angle / centroid distance)^2 over the diamonds of its edges (sharp ones left out).
// Empty for a flat mesh.
std::vector<double> curvatureWeights(const SurfaceMesh& mesh, double sharpAngleRad) {
  std::vector<double> k2(mesh.numVertices(), 0.0), area(mesh.numVertices(), 0.0);
  double totalK2 = 0, totalArea = 0;
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    const Edge edge(e);
    const SurfaceMesh::EdgeBend b = mesh.edgeBend(edge);
    if (!(b.area > 0)) continue;
    const double diamond = b.area, bend = b.angle > sharpAngleRad ? 0.0 : b.curvature2;
    for (int i = 0; i < 2; ++i) {
      const Vertex v = mesh.toVertex(mesh.halfedge(edge, i));
      k2[v.idx] += bend;
      area[v.idx] += diamond;
    }
    totalK2 += bend;
    totalArea += diamond;
  }
  if (!(totalK2 > 0) || !(totalArea > 0)) return {};  // flat: the plain stretch
  std::vector<double> w(mesh.numVertices(), 1.0);
  const double mean = std::sqrt(totalK2 / totalArea);
  for (size_t v = 0; v < w.size(); ++v)
    w[v] = area[v] > 0 ? std::clamp(std::cbrt(std::sqrt(k2[v] / area[v]) / mean), 0.5, 2.0) : 1.0;
  return w;
}

}  // namespace

void param_detail::solveInterior(Parameterization& result, const ParamOptions& options) {
  const SurfaceMesh& mesh = result.mesh;
  InteriorSystem system(mesh);
  std::vector<double> weight = meanValueWeights(mesh);
  std::vector<double> scale(mesh.numVertices(), 1.0);
  system.solve(weight, scale, result.uv, false);
  result.stretchFloater = l2Stretch(mesh, result.uv);
  result.stretchFinal = result.stretchFloater;
  result.iterations = 0;
  // A Floater map with a degenerate or flipped triangle (round-off on needle triangles) has an
  // infinite stretch: per-vertex stretch is then not defined, and dividing weights by it would
  // zero or poison whole rows (a singular system). Keep the convex-combination map as it is.
  if (system.numUnknowns() == 0 || !std::isfinite(result.stretchFloater)) return;

  // Yoshizawa, Belyaev, Seidel 2004: w_ij <- w_ij / sigma_j. The neighbour's stretch, not the
  // vertex's own: dividing a whole row by sigma_i would leave its solution unchanged. A high-
  // stretch neighbour pulls less, so the region around it grows in uv. Weights stay positive, so
  // every iterate is a convex-combination map; an iterate flipped by round-off is rejected.
  std::vector<Vec2> current = result.uv;
  const std::vector<double> signal =
      options.curvatureDensity ? curvatureWeights(mesh, options.sharpAngleDeg * std::numbers::pi / 180.0) : std::vector<double>{};
  // What the iterations lower: the L2 stretch, or with curvature density the L2 stretch with each
  // face's weighted by the mean of its vertices' weights (squared, as the stretch).
  auto measure = [&](const std::vector<Vec2>& uv) {
    if (signal.empty()) return l2Stretch(mesh, uv);
    double sum3 = 0, weighted = 0;
    for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
      const FaceStretch s = faceStretch(mesh, uv, Face(f));
      if (!(s.area2 > 0)) return std::numeric_limits<double>::infinity();
      double w = 0;
      for (Vertex v : mesh.vertices(Face(f))) w += signal[v.idx] / 3;
      sum3 += s.area3;
      weighted += s.area3 * s.l2sq * w * w;
    }
    return std::sqrt(weighted / sum3);
  };
  double best = measure(current);
  int misses = 0;
  for (int it = 1; it <= options.stretchIterations; ++it) {
    std::vector<double> sigma = vertexStretch(mesh, current);
    if (!signal.empty())
      for (size_t v = 0; v < sigma.size(); ++v) sigma[v] *= signal[v];
    if (!std::all_of(sigma.begin(), sigma.end(), [](double x) { return std::isfinite(x) && x > 0; })) break;
    for (uint32_t h = 0; h < mesh.numHalfedges(); ++h)
      if (weight[h] != 0) weight[h] /= sigma[mesh.toVertex(Halfedge(h)).idx];
    for (size_t v = 0; v < scale.size(); ++v) scale[v] *= sigma[v];
    const std::vector<Vec2> previous = current;
    system.solve(weight, scale, current, true);
    result.iterations = it;
    // On a badly scaled system (stretch in the millions, as where a cut or split leaves
    // needle triangles) the iterative solution can flip a triangle or lose the improvement by
    // round-off: retry that step with a direct solve before giving up.
    // (The retry after a lost improvement only where sparse LU is cheap.)
    const bool flipped = countFlipped(mesh, current) != 0;
    if (flipped || (system.numUnknowns() < 100000 && !(measure(current) < best))) {
      current = previous;
      system.solve(weight, scale, current, true, true);
    }
    if (countFlipped(mesh, current) != 0) break;
    const double stretch = measure(current);
    if (!(stretch < best)) {
      if (signal.empty() || ++misses > 2) break;
      continue;
    }
    const double improvement = (best - stretch) / best;
    best = stretch;
    result.stretchFinal = l2Stretch(mesh, current);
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
