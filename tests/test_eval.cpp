#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "core/error.h"
#include "eval/eval.h"
#include "scenes/scenes.h"

using namespace gim;

namespace {

// Every triangle with its own three vertices and its face normal: a reconstruction whose
// shading is faceted, so its normals match the original's faces exactly.
RenderMesh faceted(const std::vector<Vec3>& points, const std::vector<Triangle>& tris, Vec3 offset = Vec3(0)) {
  RenderMesh m;
  for (const Triangle& t : tris) {
    const Vec3 n = glm::normalize(glm::cross(points[t[1]] - points[t[0]], points[t[2]] - points[t[0]]));
    for (uint32_t v : t) {
      m.indices.push_back(uint32_t(m.positions.size()));
      m.positions.push_back(glm::vec3(points[v] + offset));
      m.normals.push_back(glm::vec3(n));
    }
  }
  return m;
}

RenderMesh faceted(const SurfaceMesh& mesh, Vec3 offset = Vec3(0)) {
  return faceted(mesh.positions(), mesh.triangles(), offset);
}

// Quads (counter-clockwise seen from outside) split along their first diagonal.
void addQuad(std::vector<Triangle>& tris, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  tris.push_back({a, b, c});
  tris.push_back({a, c, d});
}

// The unit cube: 8 vertices, 12 triangles. Vertex index = x + 2y + 4z.
std::vector<Vec3> cubePoints() {
  std::vector<Vec3> p;
  for (int i = 0; i < 8; ++i) p.push_back(Vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  return p;
}

std::vector<Triangle> cubeTriangles(bool withTop = true) {
  std::vector<Triangle> t;
  addQuad(t, 0, 2, 3, 1);  // z = 0
  if (withTop) addQuad(t, 4, 5, 7, 6);  // z = 1
  addQuad(t, 0, 1, 5, 4);  // y = 0
  addQuad(t, 2, 6, 7, 3);  // y = 1
  addQuad(t, 0, 4, 6, 2);  // x = 0
  addQuad(t, 1, 3, 7, 5);  // x = 1
  return t;
}

// The unit cube with every edge replaced by a flat chamfer strip of depth c along both faces
// and every corner by a triangle: 6 inset squares, 12 strips, 8 corner triangles. Triangles are
// oriented outwards by their normal (the solid is convex around its centre).
RenderMesh chamferedCube(double c) {
  std::vector<Vec3> points;
  // Corner s = (sx, sy, sz) gives three points, one on each of its faces: index 3 * s + axis.
  auto inset = [&](int bit) { return bit ? 1 - c : c; };
  for (int s = 0; s < 8; ++s) {
    const int b[3] = {s & 1, (s >> 1) & 1, (s >> 2) & 1};
    for (int axis = 0; axis < 3; ++axis) {
      Vec3 p(inset(b[0]), inset(b[1]), inset(b[2]));
      p[axis] = b[axis];
      points.push_back(p);
    }
  }
  auto P = [](int s, int axis) { return uint32_t(3 * s + axis); };
  std::vector<Triangle> tris;
  // Faces: axis a, side bit; its four corners in cyclic order over the other two axes.
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      const int u = (a + 1) % 3, v = (a + 2) % 3;
      auto corner = [&](int bu, int bv) { return (side << a) | (bu << u) | (bv << v); };
      addQuad(tris, P(corner(0, 0), a), P(corner(1, 0), a), P(corner(1, 1), a), P(corner(0, 1), a));
    }
  // Strips: the edge along axis a at the corners s (bit a = 0) and s | 1 << a, between the
  // faces of the other two axes.
  for (int a = 0; a < 3; ++a)
    for (int s = 0; s < 8; ++s) {
      if (s & (1 << a)) continue;
      const int u = (a + 1) % 3, v = (a + 2) % 3, t = s | (1 << a);
      addQuad(tris, P(s, u), P(t, u), P(t, v), P(s, v));
    }
  for (int s = 0; s < 8; ++s) tris.push_back({P(s, 0), P(s, 1), P(s, 2)});
  for (Triangle& t : tris) {
    const Vec3 n = glm::cross(points[t[1]] - points[t[0]], points[t[2]] - points[t[0]]);
    const Vec3 centroid = (points[t[0]] + points[t[1]] + points[t[2]]) / 3.0;
    if (glm::dot(n, centroid - Vec3(0.5)) < 0) std::swap(t[1], t[2]);
  }
  return faceted(points, tris);
}

size_t boundaryEdges(const SurfaceMesh& mesh) {
  size_t count = 0;
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) count += mesh.isBoundary(Edge(e)) ? 1 : 0;
  return count;
}

EvalOptions fast(double recallTolerance = 0.005) {
  EvalOptions o;
  o.samplesPerMesh = 20000;
  o.recallTolerance = recallTolerance;
  return o;
}

}  // namespace

TEST_CASE("a mesh against itself has zero error and full recall") {
  // The open box has exact float coordinates (multiples of 1/2), so the float reconstruction is
  // the same surface; its bottom square is the boundary (4 sides x 2 edges).
  const SurfaceMesh box = scenes::openBox(2);
  const EvalResult r = evaluate(box, faceted(box), fast());
  CHECK(r.diagonal == doctest::Approx(std::sqrt(3.0)).epsilon(1e-15));
  CHECK(r.rms < 1e-12);
  CHECK(r.hausdorff < 1e-12);
  CHECK(r.psnr > 200);
  CHECK(r.normalMeanDeg < 1e-4);
  CHECK(r.normalP95Deg < 1e-4);
  CHECK(r.sharpRecall == 1.0);
  CHECK(r.originalSharpEdges == 8 * 2);  // 8 sharp segments of 2 edges each
  CHECK(r.reconstructionSharpEdges == 16);
  CHECK(r.openEdges == 8);
  CHECK(r.openEdges == boundaryEdges(box));
  CHECK(r.nonManifoldEdges == 0);
  CHECK(r.flippedShare == 0.0);
}

TEST_CASE("a reversed face is flipped area, a fin makes non-manifold edges") {
  const SurfaceMesh cube = SurfaceMesh::build(cubePoints(), cubeTriangles(), "<cube>");
  // The z = 0 face (2 of the 12 triangles, 1/6 of the area) turned inside out.
  std::vector<Triangle> reversed = cubeTriangles();
  for (int t = 0; t < 2; ++t) std::swap(reversed[size_t(t)][1], reversed[size_t(t)][2]);
  const EvalResult r = evaluate(cube, faceted(cubePoints(), reversed), fast());
  CHECK(r.rms < 1e-12);  // the same surface, only facing the other way
  CHECK(r.flippedShare == doctest::Approx(1.0 / 6.0).epsilon(0.01));
  CHECK(r.nonManifoldEdges == 0);
  // A fin: one more triangle on the edge 0-1, standing inside the cube.
  std::vector<Vec3> points = cubePoints();
  points.push_back(Vec3(0.5, 0.5, 0.5));
  std::vector<Triangle> fin = cubeTriangles();
  fin.push_back({0, 1, 8});
  const EvalResult f = evaluate(cube, faceted(points, fin), fast());
  CHECK(f.nonManifoldEdges == 1);
  CHECK(f.openEdges == 2);  // the fin's other two edges
}

TEST_CASE("a flat square moved by t along z is exactly t away everywhere") {
  // Every sample and vertex of either square projects inside the other one, so each distance
  // is t: RMS and Hausdorff are both t / diagonal.
  const SurfaceMesh grid = scenes::flatGrid(4);
  const double t = 0.25;
  const EvalResult r = evaluate(grid, faceted(grid, Vec3(0, 0, t)), fast());
  const double expected = t / std::sqrt(2.0);
  CHECK(std::abs(r.rms - expected) < 1e-9);
  CHECK(std::abs(r.hausdorff - expected) < 1e-9);
  CHECK(r.psnr == doctest::Approx(20 * std::log10(1 / expected)));
  CHECK(r.normalMeanDeg < 1e-4);
  CHECK(r.sharpRecall == 1.0);  // no sharp edges in the original
  CHECK(r.originalSharpEdges == 0);
  CHECK(r.openEdges == 16);
}

TEST_CASE("normal error measures the reconstruction's shading normals") {
  // Every normal tilted by 10 degrees about y: the mean and the 95th percentile are 10.
  const SurfaceMesh grid = scenes::flatGrid(3);
  RenderMesh m = faceted(grid);
  const double a = 10.0 * std::numbers::pi / 180.0;
  for (glm::vec3& n : m.normals) n = glm::vec3(float(std::sin(a)), 0.0f, float(std::cos(a)));
  const EvalResult r = evaluate(grid, m, fast());
  CHECK(r.normalMeanDeg == doctest::Approx(10.0).epsilon(1e-5));
  CHECK(r.normalP95Deg == doctest::Approx(10.0).epsilon(1e-5));
  CHECK(r.rms < 1e-12);
}

TEST_CASE("a flat reconstruction of the Figure 4 fold recalls none of its sharp edges") {
  const SurfaceMesh fold = scenes::figure4Patch(2);
  const EvalResult flat = evaluate(fold, faceted(scenes::flatGrid(8)), fast());
  CHECK(flat.originalSharpEdges > 0);
  CHECK(flat.reconstructionSharpEdges == 0);
  CHECK(flat.sharpRecall == 0.0);
  CHECK(flat.hausdorff > 0.1);
  // The fold against itself recalls all of them.
  const EvalResult self = evaluate(fold, faceted(fold), fast());
  CHECK(self.sharpRecall == 1.0);
  CHECK(self.reconstructionSharpEdges == self.originalSharpEdges);
}

TEST_CASE("a chamfered cube recalls the cube's creases only within the tolerance") {
  const SurfaceMesh cube = SurfaceMesh::build(cubePoints(), cubeTriangles(), "<cube>");
  // c = 1/64 keeps every coordinate exact in float. A cube edge point lies c from the strip's
  // borders (c * sqrt(2) near the ends) and at least c / sqrt(2) from every reconstructed sharp
  // edge (the corner triangles' edges come closest).
  const double c = 1.0 / 64.0;
  const RenderMesh chamfer = chamferedCube(c);
  const double diag = std::sqrt(3.0);
  const EvalResult wide = evaluate(cube, chamfer, fast(2 * c / diag));
  CHECK(wide.sharpRecall == 1.0);
  CHECK(wide.originalSharpEdges == 12);
  // 24 strip borders (45 degrees) and 24 strip ends against the corner triangles (35.3 degrees).
  CHECK(wide.reconstructionSharpEdges == 48);
  CHECK(wide.openEdges == 0);
  // The farthest point is a cube corner, 2c / sqrt(3) from its corner triangle's centre.
  CHECK(wide.hausdorff == doctest::Approx(2 * c / 3).epsilon(1e-9));
  const EvalResult narrow = evaluate(cube, chamfer, fast(0.5 * c / diag));
  CHECK(narrow.sharpRecall == 0.0);
  CHECK(narrow.rms == wide.rms);
}

TEST_CASE("a cube without its top face has 4 open edges") {
  const SurfaceMesh cube = SurfaceMesh::build(cubePoints(), cubeTriangles(), "<cube>");
  const EvalResult r = evaluate(cube, faceted(cubePoints(), cubeTriangles(false)), fast());
  CHECK(r.openEdges == 4);
  CHECK(r.reconstructionSharpEdges == 8);  // the 4 top edges are open, no longer sharp
  // The 8 kept edges count whole. The pieces at the ends of a top edge lie within tol of a
  // vertical edge, but that edge runs across the top edge, not along it: they do not count.
  CHECK(r.sharpRecall == doctest::Approx(8.0 / 12.0).epsilon(1e-12));
  EvalOptions anyDirection = fast();
  anyDirection.recallMaxAngleDeg = 90;
  // Without the direction test, each top edge (length 1, cut into ceil(1 / (tol / 2)) = 231
  // pieces, tol = 0.005 sqrt(3)) also gets the 2 pieces at each end whose midpoints
  // (0.5 / 231, 1.5 / 231) lie within tol of a vertical edge's end.
  CHECK(evaluate(cube, faceted(cubePoints(), cubeTriangles(false)), anyDirection).sharpRecall ==
        doctest::Approx((8.0 + 4 * 4 / 231.0) / 12.0).epsilon(1e-12));
  // Up to the missing face's centre, 0.5 from the walls; 20000 samples come within a few percent.
  CHECK(r.hausdorff == doctest::Approx(0.5 / std::sqrt(3.0)).epsilon(0.05));
  CHECK(r.hausdorff <= 0.5 / std::sqrt(3.0));
}

TEST_CASE("degenerate reconstruction triangles are ignored for sampling") {
  const SurfaceMesh grid = scenes::flatGrid(4);
  RenderMesh m = faceted(grid, Vec3(0, 0, 0.125));
  const EvalResult clean = evaluate(grid, m, fast());
  // Appended, so the area-uniform samples are the same: a triangle with a repeated corner
  // (dropped from the topology) and one through three collinear border vertices (kept: it
  // closes border edges (0,1) and (1,2) and opens (0,2)).
  const glm::vec3 n(0, 0, 1), z(0, 0, 0.125f);
  const glm::vec3 p0 = glm::vec3(0, 0, 0) + z, p1 = glm::vec3(0.25f, 0, 0) + z, p2 = glm::vec3(0.5f, 0, 0) + z;
  for (const glm::vec3& p : {p0, p0, p1, p0, p1, p2}) {
    m.indices.push_back(uint32_t(m.positions.size()));
    m.positions.push_back(p);
    m.normals.push_back(n);
  }
  const EvalResult r = evaluate(grid, m, fast());
  CHECK(r.rms == clean.rms);
  CHECK(r.hausdorff == clean.hausdorff);
  CHECK(r.normalMeanDeg == clean.normalMeanDeg);
  CHECK(clean.openEdges == 16);
  CHECK(r.openEdges == 15);
  CHECK(std::isfinite(r.rms));
}

TEST_CASE("evaluation is deterministic") {
  const SurfaceMesh fold = scenes::figure4Patch(3);
  const RenderMesh flat = faceted(scenes::flatGrid(5), Vec3(0, 0, 0.01));
  const EvalResult a = evaluate(fold, flat, fast());
  const EvalResult b = evaluate(fold, flat, fast());
  CHECK(std::memcmp(&a, &b, sizeof(EvalResult)) == 0);
  CHECK(a.rms > 0);
}

TEST_CASE("bad reconstructions and options are refused") {
  const SurfaceMesh grid = scenes::flatGrid(2);
  RenderMesh m = faceted(grid);
  auto kindOf = [&](const RenderMesh& mesh, const EvalOptions& o) {
    try {
      evaluate(grid, mesh, o);
    } catch (const Error& e) {
      return e.kind();
    }
    return ErrorKind::Vulkan;  // stands for "nothing thrown"
  };
  RenderMesh outOfRange = m;
  outOfRange.indices[4] = uint32_t(m.positions.size());
  CHECK(kindOf(outOfRange, fast()) == ErrorKind::IndexOutOfRange);
  RenderMesh nan = m;
  nan.positions[2].y = std::nanf("");
  CHECK(kindOf(nan, fast()) == ErrorKind::NonFinite);
  RenderMesh ragged = m;
  ragged.indices.pop_back();
  CHECK(kindOf(ragged, fast()) == ErrorKind::InvalidArgument);
  RenderMesh flat;  // every triangle has zero area
  flat.positions = {glm::vec3(0), glm::vec3(1, 0, 0), glm::vec3(2, 0, 0)};
  flat.normals.assign(3, glm::vec3(0, 0, 1));
  flat.indices = {0, 1, 2};
  CHECK(kindOf(flat, fast()) == ErrorKind::EmptyMesh);
  CHECK(kindOf(RenderMesh{}, fast()) == ErrorKind::EmptyMesh);
  EvalOptions zeroAngle = fast();
  zeroAngle.sharpAngleDeg = 0;
  CHECK(kindOf(m, zeroAngle) == ErrorKind::InvalidArgument);
  CHECK(kindOf(m, fast(0.0)) == ErrorKind::InvalidArgument);
  CHECK(kindOf(m, fast()) == ErrorKind::Vulkan);
}
