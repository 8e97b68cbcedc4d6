#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <limits>
#include <numbers>
#include <random>

#include "core/error.h"
#include "param/param.h"
#include "scenes/scenes.h"

using namespace gim;

namespace {

bool inUnitSquare(const std::vector<Vec2>& uv) {
  for (const Vec2& p : uv)
    if (!(p.x >= 0 && p.x <= 1 && p.y >= 0 && p.y <= 1)) return false;
  return true;
}

ErrorKind kindOf(const SurfaceMesh& mesh, std::string& message) {
  try {
    parameterizeDisk(mesh);
  } catch (const Error& e) {
    message = e.what();
    return e.kind();
  }
  message.clear();
  return ErrorKind::Io;  // "no error": any kind the callers do not expect
}

ErrorKind boundaryKindOf(const SurfaceMesh& mesh, const std::vector<Vec2>& uv) {
  try {
    parameterizeWithBoundary(mesh, uv);
  } catch (const Error& e) {
    return e.kind();
  }
  return ErrorKind::Io;
}

// A flat 2 x 2 square whose bottom side has an "ear": A(0.5,0,0), C(1,0,-0.3), B(1.5,0,0) form a
// triangle that hangs below the side, with A-C and C-B on the boundary and A-B interior. A, C, B
// all land on the bottom side of the uv square (C's angle, 118 degrees, is far blunter than the
// 90 degree square corners), so the ear and A-B would be degenerate in uv unless A-B is split.
// `padding` unreferenced points at the front of the soup test that sourceIndex survives the split.
SurfaceMesh earMesh(int padding = 0) {
  std::vector<Vec3> points(size_t(padding), Vec3(7.0));
  for (Vec3 p : {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(2, 2, 0), Vec3(0, 2, 0), Vec3(0.5, 0, 0), Vec3(1, 0, -0.3),
                 Vec3(1.5, 0, 0), Vec3(1, 1, 0)})
    points.push_back(p);
  std::vector<Triangle> t{{4, 5, 6}, {4, 6, 7}, {0, 4, 7}, {6, 1, 7}, {1, 2, 7}, {2, 3, 7}, {3, 0, 7}};
  for (Triangle& tri : t)
    for (uint32_t& v : tri) v += uint32_t(padding);
  return SurfaceMesh::build(points, t, "<ear>");
}

// Triangle soup of an n x n grid on a torus (indices wrap), minus the cells in `holes`.
SurfaceMesh torusGrid(int n, int holeCell) {
  std::vector<Vec3> points;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n, b = 2 * M_PI * j / n;
      points.push_back(Vec3((2 + std::cos(b)) * std::cos(a), (2 + std::cos(b)) * std::sin(a), std::sin(b)));
    }
  std::vector<Triangle> t;
  auto id = [n](int i, int j) { return uint32_t(((j + n) % n) * n + (i + n) % n); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if (j * n + i == holeCell) continue;
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return SurfaceMesh::build(points, t, "<torus>");
}

// A steep height field over the unit square, n x n cells: z = a sin(9x) cos(7y) plus a bump of
// height 2a at (0.3, 0.6).
SurfaceMesh heightField(int n, double a) {
  std::vector<Vec3> points;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = double(i) / n, y = double(j) / n;
      const double bump = std::exp(-40 * ((x - 0.3) * (x - 0.3) + (y - 0.6) * (y - 0.6)));
      points.push_back(Vec3(x, y, a * std::sin(9 * x) * std::cos(7 * y) + 2 * a * bump));
    }
  std::vector<Triangle> t;
  auto id = [n](int i, int j) { return uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return SurfaceMesh::build(points, t, "<height field>");
}

}  // namespace

TEST_CASE("Floater maps a flat grid onto itself, stretch exactly 1") {
  // Mean-value coordinates have linear precision: on a planar mesh whose boundary already is
  // the square (arc length = x or y), the solution is the identity.
  const SurfaceMesh grid = scenes::flatGrid(8);
  for (int iterations : {0, 10}) {
    ParamOptions options;
    options.stretchIterations = iterations;
    const Parameterization p = parameterizeDisk(grid, options);
    CHECK(p.splitEdges == 0);
    CHECK(p.mesh.numVertices() == grid.numVertices());
    REQUIRE(p.uv.size() == grid.numVertices());
    double err = 0;
    for (uint32_t v = 0; v < grid.numVertices(); ++v)
      err = std::max(err, glm::length(p.uv[v] - Vec2(grid.position(Vertex(v)))));
    CHECK(err < 1e-12);
    // Vertex (x, y) has index 9 y + x.
    CHECK(p.squareCorners[0] == Vertex(0));
    CHECK(p.squareCorners[1] == Vertex(8));
    CHECK(p.squareCorners[2] == Vertex(80));
    CHECK(p.squareCorners[3] == Vertex(72));
    CHECK(p.stretchFloater == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(p.stretchFinal == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(countFlipped(p.mesh, p.uv) == 0);
    // Uniform stretch: the reweighting changes nothing, so the first iteration already stops.
    CHECK(p.iterations == std::min(iterations, 1));
  }
}

TEST_CASE("l2Stretch: 1 for isometries up to scale, sqrt(5)/2 for a 1:2 stretch, inf when flipped") {
  const SurfaceMesh grid = scenes::flatGrid(8);
  std::vector<Vec2> uv = scenes::projectionUv(grid);
  // Dyadic coordinates: every term is exact.
  CHECK(l2Stretch(grid, uv) == 1.0);
  std::vector<Vec2> scaled = uv, stretched = uv, mirrored = uv;
  for (size_t i = 0; i < uv.size(); ++i) {
    scaled[i] = uv[i] * 0.37 + Vec2(0.1, -3.0);
    stretched[i] = Vec2(uv[i].x, 2 * uv[i].y);
    mirrored[i] = Vec2(1 - uv[i].x, uv[i].y);
  }
  CHECK(l2Stretch(grid, scaled) == doctest::Approx(1.0).epsilon(1e-14));
  // S_s = (1,0,0), S_t = (0,1/2,0): L2^2 = (1 + 1/4) / 2, times A2/A3 = 2.
  CHECK(l2Stretch(grid, stretched) == doctest::Approx(std::sqrt(5.0) / 2).epsilon(1e-14));
  CHECK(countFlipped(grid, uv) == 0);
  CHECK(countFlipped(grid, mirrored) == grid.numFaces());
  CHECK(l2Stretch(grid, mirrored) == std::numeric_limits<double>::infinity());
  mirrored = uv;
  mirrored[10] = mirrored[11];  // two triangles collapse to zero area
  CHECK(countFlipped(grid, mirrored) == 2);
  CHECK_THROWS_AS(l2Stretch(grid, std::vector<Vec2>(3)), Error);
}

TEST_CASE("figure4Patch: square corners, arc length sides, no flips, stretch not worse") {
  const SurfaceMesh mesh = scenes::figure4Patch(4);
  const Parameterization p = parameterizeDisk(mesh);
  CHECK(countFlipped(p.mesh, p.uv) == 0);
  CHECK(inUnitSquare(p.uv));
  CHECK(p.stretchFinal <= p.stretchFloater);
  CHECK(p.stretchFinal == l2Stretch(p.mesh, p.uv));
  MESSAGE("figure4Patch(4): stretch " << p.stretchFloater << " -> " << p.stretchFinal << " in " << p.iterations
                                      << " iterations, " << p.splitEdges << " edges split");
  // The corners of the height field's square, in order, at the corners of the uv square.
  const Vec2 corner[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (int k = 0; k < 4; ++k) {
    const Vertex v = p.squareCorners[size_t(k)];
    REQUIRE(v.valid());
    CHECK(p.uv[v.idx] == corner[k]);
    CHECK(Vec2(p.mesh.position(v)) == corner[k]);
  }
  // Side 0 is the border y = 0: u grows in proportion to 3D arc length from (0,0) to (1,0).
  std::vector<std::pair<double, Vertex>> side;
  for (uint32_t v = 0; v < p.mesh.numVertices(); ++v)
    if (p.mesh.isBoundary(Vertex(v)) && p.mesh.position(Vertex(v)).y == 0) side.push_back({p.mesh.position(Vertex(v)).x, Vertex(v)});
  std::sort(side.begin(), side.end());
  REQUIRE(side.size() == 9);  // the two halves of the border, each cut into 4
  double total = 0;
  for (size_t i = 0; i + 1 < side.size(); ++i)
    total += glm::length(p.mesh.position(side[i + 1].second) - p.mesh.position(side[i].second));
  double walked = 0;
  for (size_t i = 0; i < side.size(); ++i) {
    CHECK(p.uv[side[i].second.idx].y == 0.0);
    CHECK(p.uv[side[i].second.idx].x == doctest::Approx(walked / total).epsilon(1e-14));
    if (i + 1 < side.size()) walked += glm::length(p.mesh.position(side[i + 1].second) - p.mesh.position(side[i].second));
  }
}

TEST_CASE("openBox: corners on the rim's corners, no flips, stretch minimization improves") {
  const SurfaceMesh mesh = scenes::openBox(4);
  const Parameterization p = parameterizeDisk(mesh);
  CHECK(countFlipped(p.mesh, p.uv) == 0);
  CHECK(inUnitSquare(p.uv));
  CHECK(p.stretchFinal < p.stretchFloater);
  CHECK(p.iterations >= 1);
  MESSAGE("openBox(4): stretch " << p.stretchFloater << " -> " << p.stretchFinal << " in " << p.iterations
                                 << " iterations, " << p.splitEdges << " edges split");
  // All rim vertices have angle sum pi: the polyline turning angle picks the box corners.
  const Vec3 expected[4] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (int k = 0; k < 4; ++k) {
    const Vec3 q = p.mesh.position(p.squareCorners[size_t(k)]);
    INFO(std::setprecision(17) << q.x << " " << q.y << " " << q.z);
    CHECK(q == expected[k]);
  }
}

TEST_CASE("not a disk: Topology errors that say what was found") {
  std::string message;
  // Two separate triangles: each a disk, but two components.
  const std::vector<Triangle> two{{0, 1, 2}, {3, 4, 5}};
  const SurfaceMesh pair = SurfaceMesh::build({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {3, 0, 0}, {4, 0, 0}, {3, 1, 0}}, two);
  CHECK(kindOf(pair, message) == ErrorKind::Topology);
  CHECK(message == "mesh has 2 connected components; parameterizeDisk needs a disk (one boundary loop; engine/cut cuts other meshes)");

  // A closed tetrahedron: no boundary at all.
  const std::vector<Triangle> tet{{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  CHECK(kindOf(SurfaceMesh::build({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, tet), message) == ErrorKind::Topology);
  CHECK(message == "mesh is closed (no boundary loop); parameterizeDisk needs a disk (one boundary loop; engine/cut cuts other meshes)");

  // An annulus: a 3 x 3 grid of quads without its middle cell; connected, two boundary loops.
  std::vector<Vec3> pts;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) pts.push_back(Vec3(x, y, 0));
  std::vector<Triangle> ring;
  for (uint32_t y = 0; y < 3; ++y)
    for (uint32_t x = 0; x < 3; ++x) {
      if (x == 1 && y == 1) continue;
      const uint32_t a = y * 4 + x;
      ring.push_back({a, a + 1, a + 5});
      ring.push_back({a, a + 5, a + 4});
    }
  CHECK(kindOf(SurfaceMesh::build(pts, ring), message) == ErrorKind::Topology);
  CHECK(message == "mesh has 2 boundary loops; parameterizeDisk needs a disk (one boundary loop; engine/cut cuts other meshes)");

  // A torus with one cell removed: one boundary loop, but genus 1 (Euler characteristic -1).
  CHECK(kindOf(torusGrid(4, 5), message) == ErrorKind::Topology);
  CHECK(message ==
        "mesh has one boundary loop but Euler characteristic -1 (genus 1); parameterizeDisk needs a disk (Euler characteristic "
        "1; engine/cut cuts other meshes)");

  // A single triangle is a disk, but its boundary cannot hold four distinct corners.
  const std::vector<Triangle> one{{0, 1, 2}};
  CHECK(kindOf(SurfaceMesh::build({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, one), message) == ErrorKind::Topology);
  CHECK(message == "mesh boundary has only 3 vertices; the square needs 4 distinct corner vertices");
}

TEST_CASE("an ear on a side is split at the midpoint of its interior edge") {
  const SurfaceMesh mesh = earMesh(2);
  const Parameterization p = parameterizeDisk(mesh);
  CHECK(p.splitEdges == 1);
  REQUIRE(p.mesh.numVertices() == 9);
  CHECK(p.mesh.numFaces() == 9);
  for (uint32_t v = 0; v < 8; ++v) {
    CHECK(p.mesh.position(Vertex(v)) == mesh.position(Vertex(v)));
    CHECK(p.mesh.sourceIndex(Vertex(v)) == mesh.sourceIndex(Vertex(v)));
  }
  CHECK(p.mesh.position(Vertex(8)) == Vec3(1, 0, 0));  // midpoint of A(0.5,0,0) and B(1.5,0,0)
  CHECK_FALSE(p.mesh.isBoundary(Vertex(8)));
  CHECK(p.mesh.boundaryLoops().size() == 1);
  CHECK(p.mesh.boundaryLoops()[0].size() == 7);
  CHECK(countFlipped(p.mesh, p.uv) == 0);
  CHECK(inUnitSquare(p.uv));
  CHECK(p.uv[8].y > 0);
  for (int k = 0; k < 4; ++k) CHECK(p.squareCorners[size_t(k)] == Vertex(uint32_t(k)));
  // Bottom side 0, A, C, B, 1 has length 0.5 + 2 sqrt(0.34) + 0.5.
  const double side = 1 + 2 * std::sqrt(0.34);
  CHECK(p.uv[4].x == doctest::Approx(0.5 / side).epsilon(1e-15));
  CHECK(p.uv[5].x == doctest::Approx(0.5).epsilon(1e-15));
  CHECK(p.uv[6].x == doctest::Approx(1 - 0.5 / side).epsilon(1e-15));
  CHECK(p.uv[4].y == 0.0);
  CHECK(p.uv[5].y == 0.0);
}

TEST_CASE("an interior edge joining two corners of one side is split") {
  // Square 2 x 1 with an ear E(1,0,0.3) over the bottom side: the faces are the ear (0,E,1) and
  // the fan (0,1,2), (0,2,3), so the interior edge 0-1 joins corners 0 and 1 (angle sums 107
  // degrees; 2 and 3 have 90, E has 147). Side 0 would have the zero-area triangle (0,1,2)... in
  // uv only if 0-1 stayed; it is split at (1,0,0).
  const std::vector<Triangle> t{{0, 4, 1}, {0, 1, 2}, {0, 2, 3}};
  const SurfaceMesh mesh = SurfaceMesh::build({{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}, {1, 0, 0.3}}, t);
  const Parameterization p = parameterizeDisk(mesh);
  CHECK(p.splitEdges == 1);
  REQUIRE(p.mesh.numVertices() == 6);
  CHECK(p.mesh.numFaces() == 5);
  CHECK(p.mesh.position(Vertex(5)) == Vec3(1, 0, 0));
  for (int k = 0; k < 4; ++k) CHECK(p.squareCorners[size_t(k)] == Vertex(uint32_t(k)));
  CHECK(countFlipped(p.mesh, p.uv) == 0);
  CHECK(p.uv[4] == Vec2(0.5, 0.0));  // E halfway along side 0 (two equal edges)
}

TEST_CASE("parameterizeWithBoundary: given boundary, and the rules it checks") {
  const SurfaceMesh grid = scenes::flatGrid(6);
  std::vector<Vec2> uv = scenes::projectionUv(grid);
  for (uint32_t v = 0; v < grid.numVertices(); ++v)
    if (!grid.isBoundary(Vertex(v))) uv[v] = Vec2(-5.0);  // interior entries are not read
  const Parameterization p = parameterizeWithBoundary(grid, uv);
  double err = 0;
  for (uint32_t v = 0; v < grid.numVertices(); ++v) err = std::max(err, glm::length(p.uv[v] - Vec2(grid.position(Vertex(v)))));
  CHECK(err < 1e-12);
  CHECK(p.squareCorners[0] == Vertex(0));
  CHECK(p.squareCorners[2] == Vertex(48));

  // A boundary with non-uniform spacing (a seamless boundary need not be arc length).
  std::vector<Vec2> warped = uv;
  for (uint32_t v = 0; v < grid.numVertices(); ++v)
    if (grid.isBoundary(Vertex(v))) warped[v] = glm::pow(uv[v], Vec2(2.0));
  const Parameterization q = parameterizeWithBoundary(grid, warped);
  CHECK(countFlipped(q.mesh, q.uv) == 0);
  CHECK(inUnitSquare(q.uv));

  std::vector<Vec2> mirrored = uv, inside = uv;
  for (Vec2& w : mirrored) w.x = 1 - w.x;
  inside[3] = Vec2(0.5, 0.01);  // vertex 3 is on the bottom border
  CHECK(boundaryKindOf(grid, mirrored) == ErrorKind::InvalidArgument);
  CHECK(boundaryKindOf(grid, inside) == ErrorKind::InvalidArgument);
  CHECK(boundaryKindOf(grid, std::vector<Vec2>(5)) == ErrorKind::InvalidArgument);

  // The ear mesh with A, C, B on the bottom side: interior edge A-B is refused.
  const SurfaceMesh ear = earMesh();
  std::vector<Vec2> earUv{{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.25, 0}, {0.5, 0}, {0.75, 0}, {0.5, 0.5}};
  CHECK(boundaryKindOf(ear, earUv) == ErrorKind::InvalidArgument);
}

TEST_CASE("parameterizeWithBoundary: a rectangle's extent, its corners and its rules") {
  // The flat grid's boundary on [0, 1] x [0, 0.5]: the map is the affine squeeze, exactly enough.
  const SurfaceMesh grid = scenes::flatGrid(6);
  std::vector<Vec2> uv = scenes::projectionUv(grid);
  const Vec2 extent(1.0, 0.5);
  for (Vec2& u : uv) u *= extent;
  const Parameterization p = parameterizeWithBoundary(grid, uv, {}, extent);
  double err = 0;
  for (uint32_t v = 0; v < grid.numVertices(); ++v)
    err = std::max(err, glm::length(p.uv[v] - Vec2(grid.position(Vertex(v))) * extent));
  CHECK(err < 1e-9);
  CHECK(countFlipped(p.mesh, p.uv) == 0);
  CHECK(p.squareCorners[0] == Vertex(0));
  CHECK(p.squareCorners[2] == Vertex(48));
  // The unit square's boundary is not on this rectangle's border; an extent outside (0, 1] is refused.
  CHECK_THROWS_WITH_AS(parameterizeWithBoundary(grid, scenes::projectionUv(grid), {}, extent),
                       doctest::Contains("is not on the rectangle's border"), Error);
  CHECK_THROWS_WITH_AS(parameterizeWithBoundary(grid, uv, {}, Vec2(1.0, 0.0)), doctest::Contains("is not in (0, 1]"), Error);
}

TEST_CASE("a vertex between two neighbours on one line (a sliver) gets a finite weight") {
  // The diamond A Q C P with M 1e-9 above the midpoint of its diagonal A C: triangles P A M and
  // P M C above the diagonal, Q C A below it, and C M A between, a sliver whose angle at M is pi
  // in double precision (|MA||MC| + MA.MC rounds to 0). Its mean-value weight was tan(pi / 2) =
  // 2e-9 / 0: M's row of the system held inf, the solve gave M a non-finite uv (and sparse LU,
  // on a cut chart of the plate with holes at 512^2, "structurally singular").
  const Vec3 a(0, 0, 0), m(1, 1e-9, 0), c(2, 0, 0), p(1, 1, 0), q(1, -1, 0);
  const std::vector<Triangle> tris{{3, 0, 1}, {3, 1, 2}, {4, 2, 0}, {2, 1, 0}};
  const SurfaceMesh mesh = SurfaceMesh::build({a, m, c, p, q}, tris, "<diamond>");
  REQUIRE(!mesh.isBoundary(Vertex(1)));
  std::vector<Vec2> uv{{0, 0}, {-5, -5}, {1, 1}, {0, 1}, {1, 0}};
  Parameterization result;
  REQUIRE_NOTHROW(result = parameterizeWithBoundary(mesh, uv));
  // M stays on the diagonal, a hair toward P (its weights to A and C are about 1e6, to P 2): the
  // sliver keeps a positive uv area.
  const Vec2 at = result.uv[1];
  CHECK(at.x == doctest::Approx(0.5).epsilon(1e-5));
  CHECK(at.y == doctest::Approx(0.5).epsilon(1e-5));
  CHECK(at.y - at.x > 0);
  CHECK(countFlipped(result.mesh, result.uv) == 0);
}

TEST_CASE("UvLocator agrees with brute force, lowest face on ties, nearest outside") {
  const Parameterization p = parameterizeDisk(scenes::figure4Patch(4));
  const SurfaceMesh& mesh = p.mesh;
  const UvLocator locator(mesh, p.uv);
  auto area = [](Vec2 a, Vec2 b, Vec2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); };
  // Brute force: the lowest face containing q (same exact predicate), else the nearest.
  auto brute = [&](Vec2 q) {
    for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
      const auto v = mesh.vertices(Face(f));
      const Vec2 a = p.uv[v[0].idx], b = p.uv[v[1].idx], c = p.uv[v[2].idx];
      if (area(q, b, c) >= 0 && area(q, c, a) >= 0 && area(q, a, b) >= 0) return Face(f);
    }
    return Face();
  };
  std::mt19937 rng(12345);
  auto unit = [&] { return (double(rng()) + 0.5) / 4294967296.0; };
  std::vector<Vec2> queries;
  for (int i = 0; i < 3000; ++i) queries.push_back(Vec2(unit(), unit()));
  for (const Vec2& q : p.uv) queries.push_back(q);  // vertices: shared by several faces
  for (const Vec2& q : queries) {
    const UvLocator::Hit hit = locator.locate(q);
    const Face expected = brute(q);
    REQUIRE(expected.valid());
    CHECK(hit.face == expected);
    CHECK(hit.bary.x + hit.bary.y + hit.bary.z == doctest::Approx(1.0).epsilon(1e-15));
    const auto v = mesh.vertices(hit.face);
    const Vec2 back = hit.bary.x * p.uv[v[0].idx] + hit.bary.y * p.uv[v[1].idx] + hit.bary.z * p.uv[v[2].idx];
    CHECK(glm::length(back - q) < 1e-13);
  }
  // Outside the square: the nearest triangle, the point clamped onto it.
  for (Vec2 q : {Vec2(-0.25, 0.4), Vec2(1.5, 1.75), Vec2(0.5, -1e-9)}) {
    const UvLocator::Hit hit = locator.locate(q);
    REQUIRE(hit.face.valid());
    CHECK(hit.bary.x >= 0);
    CHECK(hit.bary.y >= 0);
    CHECK(hit.bary.z >= 0);
    const auto v = mesh.vertices(hit.face);
    const Vec2 on = hit.bary.x * p.uv[v[0].idx] + hit.bary.y * p.uv[v[1].idx] + hit.bary.z * p.uv[v[2].idx];
    const Vec2 clamped = glm::clamp(q, Vec2(0.0), Vec2(1.0));  // the square is convex and covered
    CHECK(glm::length(on - clamped) < 1e-12);
  }

  std::vector<Vec2> grid;
  for (int i = 0; i < 1000000; ++i) grid.push_back(Vec2(unit(), unit()));
  const auto t0 = std::chrono::steady_clock::now();
  uint64_t sum = 0;
  for (const Vec2& q : grid) sum += locator.locate(q).face.idx;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  MESSAGE("UvLocator: " << grid.size() / s / 1e6 << " M queries/s over " << mesh.numFaces() << " faces (checksum " << sum << ")");
  CHECK_THROWS_AS(UvLocator(mesh, std::vector<Vec2>(2)), Error);
}

TEST_CASE("parameterizeDisk is deterministic, bit for bit") {
  const SurfaceMesh mesh = scenes::figure4Patch(8);
  const Parameterization a = parameterizeDisk(mesh), b = parameterizeDisk(mesh);
  REQUIRE(a.uv.size() == b.uv.size());
  CHECK(std::memcmp(a.uv.data(), b.uv.data(), a.uv.size() * sizeof(Vec2)) == 0);
  CHECK(a.stretchFinal == b.stretchFinal);
  CHECK(a.iterations == b.iterations);
  CHECK(a.squareCorners == b.squareCorners);
}

// The reference values below are those of the first solver (Floater + YBS with a preconditioner
// factored once from the Floater weights); the current one must reproduce them.
TEST_CASE("fandisk-sized open box (13k triangles): same stretch as the first solver, no flips") {
  const SurfaceMesh mesh = scenes::openBox(36);
  REQUIRE(mesh.numFaces() == 12960);
  const auto start = std::chrono::steady_clock::now();
  const Parameterization p = parameterizeDisk(mesh);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  MESSAGE("openBox(36): " << mesh.numFaces() << " faces parameterized in " << seconds << " s");
  CHECK(countFlipped(p.mesh, p.uv) == 0);
  CHECK(p.stretchFloater == doctest::Approx(1.600508831102).epsilon(1e-10));
  CHECK(p.stretchFinal == doctest::Approx(1.187635225676).epsilon(1e-10));
  // Iteration 2 is worse than iteration 1 (1.2092): rejected, the loop stops there.
  CHECK(p.iterations == 2);
}

// Tricky: stretch 16.7 under the Floater map, so the per-vertex stretches that divide the weights
// vary by orders of magnitude and the reweighted matrix is far from symmetric (the first solver's
// preconditioner needed hundreds of iterations here and stopped at a 1e-10 residual).
TEST_CASE("steep height field: stretch 16.7 -> 2.68 in 4 iterations, no flips") {
  const SurfaceMesh mesh = heightField(30, 1.5);
  const Parameterization p = parameterizeDisk(mesh);
  CHECK(countFlipped(p.mesh, p.uv) == 0);
  CHECK(inUnitSquare(p.uv));
  CHECK(p.stretchFloater == doctest::Approx(16.7207380505).epsilon(1e-9));
  CHECK(p.stretchFinal == doctest::Approx(2.6794992580).epsilon(1e-7));
  CHECK(p.iterations == 4);
  CHECK(p.stretchFinal == l2Stretch(p.mesh, p.uv));
  // Bit for bit the same again: the two threads solving u and v do not change the result.
  const Parameterization q = parameterizeDisk(mesh);
  CHECK(std::memcmp(p.uv.data(), q.uv.data(), p.uv.size() * sizeof(Vec2)) == 0);
}

TEST_CASE("curvatureDensity: the bent part of a disk gets more of the square") {
  // A 2 x 1 strip over a 24 x 12 grid: flat for x < 1, then rolled up into a half cylinder.
  std::vector<Vec3> p;
  std::vector<Triangle> t;
  const int nu = 24, nv = 12;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const double x = 2.0 * i / nu, y = double(j) / nv;
      const double th = std::max(0.0, x - 1) * std::numbers::pi;  // radius 1 / pi
      p.push_back(x <= 1 ? Vec3(x, y, 0) : Vec3(1 + std::sin(th) / std::numbers::pi, y, (1 - std::cos(th)) / std::numbers::pi));
    }
  const auto at = [&](int i, int j) { return uint32_t(j * (nu + 1) + i); };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      t.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      t.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  const SurfaceMesh strip = SurfaceMesh::build(p, t, "<rolled strip>");
  const auto bentShare = [&](bool density) {
    ParamOptions o;
    o.curvatureDensity = density;
    const Parameterization r = parameterizeDisk(strip, o);
    CHECK(countFlipped(r.mesh, r.uv) == 0);
    double bent = 0, all = 0;
    for (uint32_t f = 0; f < r.mesh.numFaces(); ++f) {
      const auto v = r.mesh.vertices(Face(f));
      const Vec2 a = r.uv[v[0].idx], b = r.uv[v[1].idx], c = r.uv[v[2].idx];
      const double area = 0.5 * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
      const Vec3 centroid = (r.mesh.position(v[0]) + r.mesh.position(v[1]) + r.mesh.position(v[2])) / 3.0;
      all += area;
      if (centroid.z > 1e-9) bent += area;
    }
    return bent / all;
  };
  const double plain = bentShare(false), weighted = bentShare(true);
  CHECK(weighted > plain + 0.05);
  // Flat everywhere: no weights, the plain map.
  for (Vec3& q : p) q.z = 0;
  const SurfaceMesh flat = SurfaceMesh::build(p, t, "<flat strip>");
  ParamOptions o;
  o.curvatureDensity = true;
  const Parameterization a = parameterizeDisk(flat), b = parameterizeDisk(flat, o);
  REQUIRE(a.uv.size() == b.uv.size());
  CHECK(std::memcmp(a.uv.data(), b.uv.data(), a.uv.size() * sizeof(Vec2)) == 0);
}
