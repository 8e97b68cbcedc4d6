#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "features/features.h"
#include "scenes/scenes.h"
#include "param/param.h"
#include "snap/snap.h"

using namespace gim;

namespace {

double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }

bool allQuadsConvex(const SampleGrid& g) {
  for (int y = 0; y + 1 < g.width; ++y)
    for (int x = 0; x + 1 < g.width; ++x) {
      const Vec2 q[4] = {g.uv[g.index(x, y)], g.uv[g.index(x + 1, y)], g.uv[g.index(x + 1, y + 1)], g.uv[g.index(x, y + 1)]};
      for (int i = 0; i < 4; ++i)
        if (!(cross(q[(i + 1) % 4] - q[i], q[(i + 2) % 4] - q[(i + 1) % 4]) > 0.0)) return false;
    }
  return true;
}

bool boundaryOnSides(const SampleGrid& g) {
  const int m = g.width - 1;
  for (int i = 0; i <= m; ++i) {
    if (g.uv[g.index(i, 0)].y != 0.0 || g.uv[g.index(i, m)].y != 1.0) return false;
    if (g.uv[g.index(0, i)].x != 0.0 || g.uv[g.index(m, i)].x != 1.0) return false;
  }
  return g.uv[g.index(0, 0)] == Vec2(0, 0) && g.uv[g.index(m, 0)] == Vec2(1, 0) && g.uv[g.index(0, m)] == Vec2(0, 1) &&
         g.uv[g.index(m, m)] == Vec2(1, 1);
}

// Brute force, independent of the library: sharp edges that cross a grid edge (not along it) at
// a point farther than 1e-9 from both of its samples.
size_t bruteCrossings(const SurfaceMesh& mesh, const Features& f, const std::vector<Vec2>& uv, const SampleGrid& g) {
  size_t count = 0;
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    if (!f.isSharp(Edge(e))) continue;
    Vec2 a = uv[mesh.fromVertex(mesh.halfedge(Edge(e), 0)).idx], b = uv[mesh.toVertex(mesh.halfedge(Edge(e), 0)).idx];
    for (int y = 0; y < g.width; ++y)
      for (int x = 0; x < g.width; ++x)
        for (int dir = 0; dir < 2; ++dir) {
          int x2 = x + (dir == 0), y2 = y + (dir == 1);
          if (x2 >= g.width || y2 >= g.width) continue;
          Vec2 s = g.uv[g.index(x, y)], t = g.uv[g.index(x2, y2)];
          double den = cross(b - a, t - s);
          // Parallel (a grid edge along a ridge whose samples both snapped onto it): no crossing.
          if (std::abs(den) <= 1e-9 * glm::length(b - a) * glm::length(t - s)) continue;
          double ta = cross(s - a, t - s) / den, ts = cross(s - a, b - a) / den;
          if (ta < -1e-12 || ta > 1 + 1e-12 || ts < -1e-12 || ts > 1 + 1e-12) continue;
          Vec2 p = a + (b - a) * ta;
          if (glm::distance(p, s) > 1e-9 && glm::distance(p, t) > 1e-9) ++count;
        }
  }
  return count;
}

// The Figure 4 patch (scenes.h): apex c = (0.42, 0.57), ridge ends B = (0.16, 0), R = (1, 0.65),
// T = (0.89, 1), L = (0, 0.35); mesh vertices 0 = c, 1 = B, 3 = R, 5 = T, 7 = L.
const Vec2 kC(0.42, 0.57), kB(0.16, 0.0), kR(1.0, 0.65), kT(0.89, 1.0), kL(0.0, 0.35);
// Points of the ridge c -> e on the line x = const or y = const, computed from the line equation.
Vec2 ridgeAtX(Vec2 e, double x) { return Vec2(x, kC.y + (e.y - kC.y) * (x - kC.x) / (e.x - kC.x)); }
Vec2 ridgeAtY(Vec2 e, double y) { return Vec2(kC.x + (e.x - kC.x) * (y - kC.y) / (e.y - kC.y), y); }

struct Expected {
  int x, y;
  Vec2 p;
  uint32_t ridgeEnd;  // mesh vertex at the ridge's border end: the sample's edge is (0, ridgeEnd)
  uint8_t pass;
};

// Hand derivation for the 9 x 9 grid (spacing h = 1/8, sample (x, y) at (x, y) / 8, index 9y + x).
//
// Corner pass: c * 8 = (3.36, 4.56) rounds to sample (3, 5) (index 48), which moves onto c.
// Its four grid edges now end at c, so each ridge meets them only at c (a corner end: ignored);
// every other grid edge is still on the lines x = i/8, y = j/8.
//
// Edge pass 1: the 25 crossings of the ridges with those lines, with the closer end sample:
//   ridge cB, x(y) = 0.16 + 0.26 y / 0.57:
//    1 B (0.16, 0)             bottom side (1,0)-(2,0): (1,0) at 0.035  -> takes it (on its side)
//    2 y=1/8 x=0.217018        row 1 (1,1)-(2,1):       (2,1) at 0.0330
//    3 x=1/4 y=0.197308        col 2 (2,1)-(2,2):       (2,2) at 0.0527
//    4 y=1/4 x=0.274035        row 2 (2,2)-(3,2):       (2,2) at 0.0240 -> better than 3
//    5 y=3/8 x=0.331053        row 3 (2,3)-(3,3):       (3,3) at 0.0439
//    6 x=3/8 y=0.471346        col 3 (3,3)-(3,4):       (3,4) at 0.0287
//    7 y=1/2 x=0.388070        row 4 (3,4)-(4,4):       (3,4) at 0.0131 -> better than 6
//   ridge cR, y(x) = 0.57 + 0.08 (x - 0.42) / 0.58:
//    8 x=1/2 y=0.581034        col 4 (4,4)-(4,5):       (4,5) at 0.0440 (loses to 14)
//    9 x=5/8 y=0.598276        col 5 (5,4)-(5,5):       (5,5) at 0.0267
//   10 x=3/4 y=0.615517        col 6 (6,4)-(6,5):       (6,5) at 0.0095
//   11 y=5/8 x=0.818750        row 5 (6,5)-(7,5):       (7,5) at 0.0563
//   12 x=7/8 y=0.632759        col 7 (7,5)-(7,6):       (7,5) at 0.0078 -> better than 11
//   13 R (1, 0.65)             right side (8,5)-(8,6):  (8,5) at 0.025  -> takes it
//   ridge cT, y(x) = 0.57 + 0.43 (x - 0.42) / 0.47 (its crossing of y = 5/8 is on (3,5)-(4,5),
//   which now starts at c: no crossing there):
//   14 x=1/2 y=0.643191        col 4 (4,5)-(4,6):       (4,5) at 0.0182 -> better than 8
//   15 y=3/4 x=0.616744        row 6 (4,6)-(5,6):       (5,6) at 0.0083
//   16 x=5/8 y=0.757553        col 5 (5,6)-(5,7):       (5,6) at 0.0076 -> better than 15
//   17 x=3/4 y=0.871915        col 6 (6,6)-(6,7):       (6,7) at 0.0031
//   18 y=7/8 x=0.753372        row 7 (6,7)-(7,7):       (6,7) at 0.0034 (worse than 17)
//   19 x=7/8 y=0.986277        col 7 (7,7)-(7,8):       (7,8) at 0.0137, a top sample: off its side
//   20 T (0.89, 1)             top side (7,8)-(8,8):    (7,8) at 0.015  -> takes it
//   ridge cL, y(x) = 0.35 + 0.22 x / 0.42 (its crossing of x = 3/8 is on (3,4)-(3,5): none):
//   21 L (0, 0.35)             left side (0,2)-(0,3):   (0,3) at 0.025  -> takes it
//   22 y=3/8 x=0.047727        row 3 (0,3)-(1,3):       (0,3) at 0.0477 (worse than 21)
//   23 x=1/8 y=0.415476        col 1 (1,3)-(1,4):       (1,3) at 0.0405
//   24 x=1/4 y=0.480952        col 2 (2,3)-(2,4):       (2,4) at 0.0190
//   25 y=1/2 x=0.286364        row 4 (2,4)-(3,4):       (2,4) at 0.0364 (worse than 24)
// 16 samples move; no quad folds (every move is less than half a cell, and neighbours that move
// together move along the same ridge).
//
// Edge pass 2: recomputed against that grid, every crossing is at a moved sample (captured;
// grid edges between two samples on one ridge are collinear with it) except crossing 8: the grid
// edge (4,4)-(4,5) now runs from (0.5, 0.5) to (0.5, 0.643191) and still crosses cR at y =
// 0.581034, closer to (4,5) (0.0622, marked in pass 1) than to (4,4) (0.0810). So the
// second-closest (4,4) takes it: the one pass-2 move.
//
// Remaining crossings of grid-edge interiors: 27 on the regular grid (the 25 above, and cT, cL
// crossing the two regular edges at (3,5) that the corner move takes away), 25 after the corner
// pass, 1 (crossing 8) after pass 1, 0 after pass 2.
const Expected kCornerSample{3, 5, kC, 0, 1};
const Expected kPass1[16] = {
    {1, 0, kB, 1, 2},
    {2, 1, ridgeAtY(kB, 0.125), 1, 2},
    {2, 2, ridgeAtY(kB, 0.25), 1, 2},
    {0, 3, kL, 7, 2},
    {1, 3, ridgeAtX(kL, 0.125), 7, 2},
    {3, 3, ridgeAtY(kB, 0.375), 1, 2},
    {2, 4, ridgeAtX(kL, 0.25), 7, 2},
    {3, 4, ridgeAtY(kB, 0.5), 1, 2},
    {4, 5, ridgeAtX(kT, 0.5), 5, 2},
    {5, 5, ridgeAtX(kR, 0.625), 3, 2},
    {6, 5, ridgeAtX(kR, 0.75), 3, 2},
    {7, 5, ridgeAtX(kR, 0.875), 3, 2},
    {8, 5, kR, 3, 2},
    {5, 6, ridgeAtX(kT, 0.625), 5, 2},
    {6, 7, ridgeAtX(kT, 0.75), 5, 2},
    {7, 8, kT, 5, 2},
};
const Expected kPass2{4, 4, ridgeAtX(kR, 0.5), 3, 3};

struct Figure4 {
  SurfaceMesh mesh = scenes::figure4Patch(1);
  Features features = detectFeatures(mesh);
  std::vector<Vec2> uv = scenes::projectionUv(mesh);
  uint32_t edgeTo(uint32_t end) const { return SurfaceMesh::edge(mesh.findHalfedge(Vertex(0), Vertex(end))).idx; }
};

// Checks that exactly the expected samples moved, where, and to what.
void checkGrid(const Figure4& f, const SampleGrid& g, const std::vector<Expected>& moved) {
  std::vector<int> expectedAt(size_t(g.width) * size_t(g.width), -1);
  for (size_t i = 0; i < moved.size(); ++i) expectedAt[g.index(moved[i].x, moved[i].y)] = int(i);
  for (int y = 0; y < g.width; ++y)
    for (int x = 0; x < g.width; ++x) {
      CAPTURE(x);
      CAPTURE(y);
      size_t s = g.index(x, y);
      if (expectedAt[s] < 0) {
        CHECK(g.uv[s] == g.regular(x, y));
        CHECK(g.kind[s] == SnapKind::None);
        CHECK(g.feature[s] == kInvalid);
        CHECK(g.pass[s] == 0);
        continue;
      }
      const Expected& e = moved[size_t(expectedAt[s])];
      CHECK(g.uv[s].x == doctest::Approx(e.p.x).epsilon(1e-12));
      CHECK(g.uv[s].y == doctest::Approx(e.p.y).epsilon(1e-12));
      CHECK(std::abs(g.uv[s].x - e.p.x) < 1e-12);
      CHECK(std::abs(g.uv[s].y - e.p.y) < 1e-12);
      CHECK(g.pass[s] == e.pass);
      if (e.pass == 1) {
        CHECK(g.kind[s] == SnapKind::Corner);
        CHECK(g.feature[s] == 0u);
        CHECK(g.uv[s] == kC);
      } else {
        CHECK(g.kind[s] == SnapKind::Edge);
        CHECK(g.feature[s] == f.edgeTo(e.ridgeEnd));
      }
    }
}

SnapOptions stages(bool corners, bool pass1, bool pass2) {
  SnapOptions o;
  o.corners = corners;
  o.pass1 = pass1;
  o.pass2 = pass2;
  return o;
}

// Flat 4 x 4-cell grid (vertex (x, y) = 5y + x at (x, y) / 4) whose `corners` get three user
// sharp edges each (to the left, down and up neighbours), with uv overrides.
struct UserCorners {
  SurfaceMesh mesh = scenes::flatGrid(4);
  Features features;
  std::vector<Vec2> uv = scenes::projectionUv(mesh);
  UserCorners(std::vector<std::pair<uint32_t, Vec2>> corners) {
    FeatureOptions o;
    for (auto [v, p] : corners) {
      o.userEdges.push_back({v, v - 1});
      o.userEdges.push_back({v, v - 5});
      o.userEdges.push_back({v, v + 5});
      uv[v] = p;
    }
    features = detectFeatures(mesh, o);
  }
};

}  // namespace

TEST_CASE("grid shapes: border positions, pixels and perimeter coordinates go round a rectangle and back") {
  for (const GridShape shape : {GridShape{5, 3}, GridShape{2, 7}, GridShape{9, 9}}) {
    CAPTURE(shape.width);
    CAPTURE(shape.height);
    const Vec2 e = shape.extent();
    CHECK(std::max(e.x, e.y) == 1.0);
    CHECK(shape.perimeter() == 2 * uint32_t(shape.width - 1) + 2 * uint32_t(shape.height - 1));
    // Corners by hand: (0,0), (w-1, 0), (w-1, h-1), (0, h-1) at 0, w-1, w+h-2, 2w+h-3.
    const int w = shape.width - 1, h = shape.height - 1;
    const std::array<int, 2> corners[4] = {{0, 0}, {w, 0}, {w, h}, {0, h}};
    for (int k = 0; k < 4; ++k) {
      CHECK(borderPixel(shape, shape.corner(k)) == corners[k]);
      CHECK(shape.isCorner(shape.corner(k)));
    }
    const SampleGrid g = regularGrid(shape);
    CHECK(g.uv[g.index(w, h)] == e);
    size_t inner = 0;
    for (int y = 0; y <= h; ++y)
      for (int x = 0; x <= w; ++x) inner += borderPosition(shape, x, y) == kInvalid;
    CHECK(inner == size_t(std::max(0, w - 1)) * size_t(std::max(0, h - 1)));
    for (uint32_t p = 0; p < shape.perimeter(); ++p) {
      CAPTURE(p);
      const auto [x, y] = borderPixel(shape, p);
      REQUIRE(borderPosition(shape, x, y) == p);
      // The regular sample's uv is the point at its own perimeter coordinate, and back.
      const Vec2 uv = g.regular(x, y);
      CHECK(perimeterCoordinate(shape, x, y, uv) == doctest::Approx(double(p)).epsilon(1e-12));
      const Vec2 q = perimeterPoint(shape, double(p));
      CHECK(q.x == doctest::Approx(uv.x).epsilon(1e-12));
      CHECK(q.y == doctest::Approx(uv.y).epsilon(1e-12));
      // Half a spacing on: between this sample and the next one, counter-clockwise.
      const auto [nx, ny] = borderPixel(shape, (p + 1) % shape.perimeter());
      const Vec2 mid = perimeterPoint(shape, double(p) + 0.5), want = (uv + g.regular(nx, ny)) * 0.5;
      CHECK(glm::length(mid - want) < 1e-12);
      CHECK(perimeterCoordinate(shape, x, y, mid) == doctest::Approx(double(p) + 0.5).epsilon(1e-12));
    }
  }
}

TEST_CASE("alignGrid refuses seam info laid out for another grid of the same perimeter") {
  const SurfaceMesh mesh = scenes::flatGrid(4);
  const Features features = detectFeatures(mesh);
  std::vector<Vec2> uv;
  for (const Vec3& p : mesh.positions()) uv.push_back(Vec2(p));
  SeamInfo seam;
  seam.width = 5, seam.height = 3;  // 12 border positions, as a 4 x 4 grid has
  seam.mate.assign(12, kInvalid);
  seam.fixed.assign(12, 0);
  CHECK_THROWS_WITH_AS(alignGrid(mesh, features, uv, 4, {}, &seam), "alignGrid: seam info of a 5 x 3 grid for a 4 x 4 one",
                       Error);
}

TEST_CASE("figure 4 (9 x 9): corner pass only") {
  Figure4 f;
  REQUIRE(f.features.corners.size() == 1);
  SampleGrid g = alignGrid(f.mesh, f.features, f.uv, 9, stages(true, false, false));
  checkGrid(f, g, {kCornerSample});
  CHECK(g.stats.cornersSnapped == 1);
  CHECK(g.stats.cornersDropped == 0);
  CHECK(g.stats.edgePass1 == 0);
  CHECK(g.stats.edgePass2 == 0);
  CHECK(g.stats.refusedFold == 0);
  CHECK(countUncapturedCrossings(f.mesh, f.features, f.uv, g) == 25);
  CHECK(bruteCrossings(f.mesh, f.features, f.uv, g) == 25);
  CHECK(countUncapturedCrossings(f.mesh, f.features, f.uv, regularGrid(9)) == 27);
  CHECK(bruteCrossings(f.mesh, f.features, f.uv, regularGrid(9)) == 27);
}

TEST_CASE("figure 4 (9 x 9): corners and edge pass 1") {
  Figure4 f;
  SampleGrid g = alignGrid(f.mesh, f.features, f.uv, 9, stages(true, true, false));
  std::vector<Expected> moved{kCornerSample};
  moved.insert(moved.end(), std::begin(kPass1), std::end(kPass1));
  checkGrid(f, g, moved);
  CHECK(g.stats.cornersSnapped == 1);
  CHECK(g.stats.intersections == 25);
  CHECK(g.stats.edgePass1 == 16);
  CHECK(g.stats.edgePass2 == 0);
  CHECK(g.stats.refusedFold == 0);
  CHECK(countUncapturedCrossings(f.mesh, f.features, f.uv, g) == 1);
  CHECK(bruteCrossings(f.mesh, f.features, f.uv, g) == 1);
}

TEST_CASE("figure 4 (9 x 9): all three stages") {
  Figure4 f;
  SampleGrid g = alignGrid(f.mesh, f.features, f.uv, 9);
  std::vector<Expected> moved{kCornerSample};
  moved.insert(moved.end(), std::begin(kPass1), std::end(kPass1));
  moved.push_back(kPass2);
  checkGrid(f, g, moved);
  CHECK(g.stats.cornersSnapped == 1);
  CHECK(g.stats.intersections == 25);
  CHECK(g.stats.edgePass1 == 16);
  CHECK(g.stats.edgePass2 == 1);
  CHECK(g.stats.refusedFold == 0);
  CHECK(countUncapturedCrossings(f.mesh, f.features, f.uv, g) == 0);
  CHECK(bruteCrossings(f.mesh, f.features, f.uv, g) == 0);
  CHECK(allQuadsConvex(g));
  CHECK(boundaryOnSides(g));
}

TEST_CASE("figure 4: finer grids leave no crossing, subdivided ridges snap alike") {
  Figure4 f;
  SurfaceMesh fine = scenes::figure4Patch(3);  // each ridge is 3 collinear sharp edges
  Features fineFeatures = detectFeatures(fine);
  std::vector<Vec2> fineUv = scenes::projectionUv(fine);
  for (int n : {17, 33}) {
    CAPTURE(n);
    SampleGrid g = alignGrid(f.mesh, f.features, f.uv, n);
    CHECK(g.stats.cornersSnapped == 1);
    CHECK(g.stats.refusedFold == 0);
    CHECK(g.stats.edgePass1 > 0);
    CHECK(countUncapturedCrossings(f.mesh, f.features, f.uv, g) == 0);
    CHECK(bruteCrossings(f.mesh, f.features, f.uv, g) == 0);
    CHECK(allQuadsConvex(g));
    CHECK(boundaryOnSides(g));
    CHECK(countUncapturedCrossings(f.mesh, f.features, f.uv, regularGrid(n)) > 0);

    SampleGrid h = alignGrid(fine, fineFeatures, fineUv, n);
    CHECK(countUncapturedCrossings(fine, fineFeatures, fineUv, h) == 0);
    for (size_t s = 0; s < g.uv.size(); ++s) {
      CHECK(glm::distance(g.uv[s], h.uv[s]) < 1e-12);
      CHECK(g.kind[s] == h.kind[s]);
    }
  }
}

TEST_CASE("crossing search: long sharp edges are searched along their whole length") {
  // Each ridge of figure4Patch(1) is one mesh edge spanning up to 2/3 of the square: the search
  // cuts it into cell-sized pieces; the brute force over all grid edges must agree.
  Figure4 f;
  for (int n : {17, 33, 65}) {
    CAPTURE(n);
    SampleGrid r = regularGrid(n);
    size_t regular = bruteCrossings(f.mesh, f.features, f.uv, r);
    CHECK(regular > size_t(n));
    CHECK(countUncapturedCrossings(f.mesh, f.features, f.uv, r) == regular);
    SampleGrid c = alignGrid(f.mesh, f.features, f.uv, n, stages(true, false, false));
    CHECK(countUncapturedCrossings(f.mesh, f.features, f.uv, c) == bruteCrossings(f.mesh, f.features, f.uv, c));
    CHECK(alignGrid(f.mesh, f.features, f.uv, n, stages(true, true, false)).stats.intersections ==
          bruteCrossings(f.mesh, f.features, f.uv, c));
  }
}

TEST_CASE("no features: the grid stays regular") {
  SurfaceMesh mesh = scenes::flatGrid(5);
  Features features = detectFeatures(mesh);
  SampleGrid g = alignGrid(mesh, features, scenes::projectionUv(mesh), 7);
  SampleGrid r = regularGrid(7);
  CHECK(g.uv == r.uv);
  CHECK(g.kind == r.kind);
  CHECK(g.stats.intersections == 0);
  CHECK(g.stats.cornersSnapped + g.stats.edgePass1 + g.stats.edgePass2 + g.stats.refusedFold == 0);
  CHECK(r.uv[r.index(3, 2)] == Vec2(0.5, 2.0 / 6.0));
}

namespace {

// The unit square's uv as a swirl about the centre: each point turned by 4 (1 - 4r^2)^2 radians
// at distance r < 0.5 (area-preserving, one-to-one, the border fixed). Mapped back to the
// square, the regular 9 x 9 grid folds around the centre.
std::vector<Vec2> swirlUv(const SurfaceMesh& square) {
  std::vector<Vec2> uv(square.numVertices());
  for (uint32_t v = 0; v < square.numVertices(); ++v) {
    const Vec2 d = Vec2(square.position(Vertex(v))) - Vec2(0.5);
    const double r = glm::length(d), a = r < 0.5 ? 4 * (1 - 4 * r * r) * (1 - 4 * r * r) : 0.0;
    uv[v] = Vec2(0.5) + Vec2(std::cos(a) * d.x - std::sin(a) * d.y, std::sin(a) * d.x + std::cos(a) * d.y);
  }
  return uv;
}

// A sample's point on the unit square (flatGrid's xy), through the uv of the square's mesh.
Vec2 onSquare(const SurfaceMesh& square, const UvLocator& locator, Vec2 t) {
  const UvLocator::Hit hit = locator.locate(t);
  const auto fv = square.vertices(hit.face);
  return Vec2(hit.bary[0] * square.position(fv[0]) + hit.bary[1] * square.position(fv[1]) + hit.bary[2] * square.position(fv[2]));
}

// Quads whose two diagonals both give a clockwise triangle on the square: the folds of a grid on
// the square, or (mapped back by the same uv) on a surface the square was bent into.
size_t foldedOnSquare(const SurfaceMesh& square, const std::vector<Vec2>& uv, const SampleGrid& g) {
  const UvLocator locator(square, uv);
  const auto ccw = [&](size_t a, size_t b, size_t c) {
    const Vec2 p = onSquare(square, locator, g.uv[a]), q = onSquare(square, locator, g.uv[b]), r = onSquare(square, locator, g.uv[c]);
    return (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x) > 0;
  };
  size_t count = 0;
  for (int y = 0; y + 1 < g.width; ++y)
    for (int x = 0; x + 1 < g.width; ++x) {
      const size_t a = g.index(x, y), b = g.index(x + 1, y), c = g.index(x + 1, y + 1), d = g.index(x, y + 1);
      count += !(ccw(a, b, c) && ccw(a, c, d)) && !(ccw(a, b, d) && ccw(b, c, d));
    }
  return count;
}

// The unit square rolled onto a cylinder of radius 2/3, 1.5 radians across (lengths kept).
Vec3 rolled(Vec2 p) {
  const double a = 1.5 * (p.x - 0.5);
  return Vec3(std::sin(a) / 1.5, p.y, (1 - std::cos(a)) / 1.5);
}

// flatGrid(k) bent by `lift` (x, y) -> 3-D point, the same triangles.
SurfaceMesh bent(const SurfaceMesh& square, Vec3 (*lift)(Vec2)) {
  std::vector<Vec3> points;
  for (const Vec3& p : square.positions()) points.push_back(lift(Vec2(p)));
  return SurfaceMesh::build(points, square.triangles(), "<bent>");
}

void checkUntangled(const SampleGrid& before, const SampleGrid& after) {
  for (size_t s = 0; s < after.uv.size(); ++s) {
    const int x = int(s) % after.width, y = int(s) / after.width;
    if (x == 0 || y == 0 || x == after.width - 1 || y == after.width - 1) CHECK(after.uv[s] == before.uv[s]);  // the border stays
    if (before.kind[s] != SnapKind::None) CHECK(after.uv[s] == before.uv[s]);                          // so do snapped samples
    CHECK(after.uv[s].x >= 0);
    CHECK(after.uv[s].x <= 1);
    CHECK(after.uv[s].y >= 0);
    CHECK(after.uv[s].y <= 1);
  }
}

}  // namespace

TEST_CASE("pass 4: a flat chart whose regular grid folds is untangled on its plane") {
  const SurfaceMesh mesh = scenes::flatGrid(96);
  const std::vector<Vec2> uv = swirlUv(mesh);
  REQUIRE(countFlipped(mesh, uv) == 0);
  const Features features = detectFeatures(mesh);
  SnapOptions paper;
  paper.untangle = false;
  const SampleGrid before = alignGrid(mesh, features, uv, 9, paper), after = alignGrid(mesh, features, uv, 9);
  MESSAGE(foldedOnSquare(mesh, uv, before) << " folded quads before, " << after.stats.untangled << " moves");
  CHECK(foldedOnSquare(mesh, uv, before) >= 4);
  CHECK(before.stats.untangled == 0);
  CHECK(foldedOnSquare(mesh, uv, after) == 0);
  CHECK(after.stats.untangled > 0);
  checkUntangled(before, after);
  // The same again: deterministic. A grid without folds is left alone.
  CHECK(alignGrid(mesh, features, uv, 9).uv == after.uv);
  SampleGrid again = after;
  CHECK(untangleGrid(mesh, features, uv, again) == 0);
  CHECK(again.uv == after.uv);
  // Bad arguments.
  const std::vector<Vec2> fewer(uv.begin(), uv.end() - 1);
  CHECK_THROWS_AS(untangleGrid(mesh, features, fewer, again), Error);
  const SurfaceMesh patch = scenes::figure4Patch(4);
  CHECK_THROWS_AS(untangleGrid(mesh, detectFeatures(patch), uv, again), Error);
}

TEST_CASE("pass 4: a flat chart's folded grid is placed by Tutte's embedding, every quad convex") {
  // The swirled square at 17 x 17: the regular grid folds in many places. On a plane with a
  // convex border the free samples go to the barycentric (Tutte) embedding of the grid: each the
  // mean of its 4 neighbours, and then no quad folds or is even concave.
  const SurfaceMesh mesh = scenes::flatGrid(96);
  const std::vector<Vec2> uv = swirlUv(mesh);
  const Features features = detectFeatures(mesh);
  SnapOptions paper;
  paper.untangle = false;
  const int n = 17;
  const SampleGrid before = alignGrid(mesh, features, uv, n, paper), after = alignGrid(mesh, features, uv, n);
  REQUIRE(foldedOnSquare(mesh, uv, before) >= 8);
  CHECK(foldedOnSquare(mesh, uv, after) == 0);
  const UvLocator locator(mesh, uv);
  std::vector<Vec2> at(after.uv.size());
  for (size_t s = 0; s < at.size(); ++s) at[s] = onSquare(mesh, locator, after.uv[s]);
  double worst = 0;
  size_t concave = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      if (x > 0 && y > 0 && x + 1 < n && y + 1 < n) {
        const Vec2 mean = (at[after.index(x - 1, y)] + at[after.index(x + 1, y)] + at[after.index(x, y - 1)] +
                           at[after.index(x, y + 1)]) / 4.0;
        worst = std::max(worst, glm::length(at[after.index(x, y)] - mean));
      }
      if (x + 1 == n || y + 1 == n) continue;
      const Vec2 q[4] = {at[after.index(x, y)], at[after.index(x + 1, y)], at[after.index(x + 1, y + 1)], at[after.index(x, y + 1)]};
      for (int k = 0; k < 4; ++k) {
        const Vec2 a = q[(k + 1) % 4] - q[k], b = q[(k + 2) % 4] - q[(k + 1) % 4];
        concave += a.x * b.y - a.y * b.x <= 0;
      }
    }
  CHECK(worst < 1e-9);
  CHECK(concave == 0);
  // The border stays where the paper's passes put it.
  for (int k = 0; k < n; ++k)
    for (const size_t s : {after.index(k, 0), after.index(k, n - 1), after.index(0, k), after.index(n - 1, k)})
      CHECK(after.uv[s] == before.uv[s]);
}

TEST_CASE("pass 4: a curved chart whose grid folds is untangled on its surface") {
  // The swirled square rolled onto a cylinder (an isometry: radius 2/3, 1.5 radians across), so
  // folds on the surface are folds on the square.
  const SurfaceMesh square = scenes::flatGrid(96);
  const std::vector<Vec2> uv = swirlUv(square);
  const SurfaceMesh mesh = bent(square, rolled);
  REQUIRE(mesh.flatNormal() == Vec3(0));
  const Features features = detectFeatures(mesh);
  REQUIRE(features.numSharpEdges == 0);
  SnapOptions paper;
  paper.untangle = false;
  const SampleGrid before = alignGrid(mesh, features, uv, 9, paper), after = alignGrid(mesh, features, uv, 9);
  MESSAGE(foldedOnSquare(square, uv, before) << " folded quads before, " << after.stats.untangled << " moves");
  CHECK(foldedOnSquare(square, uv, before) >= 4);
  CHECK(foldedOnSquare(square, uv, after) == 0);
  checkUntangled(before, after);
  CHECK(alignGrid(mesh, features, uv, 9).uv == after.uv);
}

TEST_CASE("pass 4: a sample never moves across a crease inside the chart") {
  const SurfaceMesh square = scenes::flatGrid(96);
  const std::vector<Vec2> uv = swirlUv(square);
  const UvLocator locator(square, uv);
  SnapOptions paper;
  paper.untangle = false;
  SUBCASE("a crease across the chart: the swirled square folded into a roof along x = 0.5") {
    // Slopes +-0.5: a 53 degree crease.
    const SurfaceMesh mesh = bent(square, [](Vec2 p) { return Vec3(p.x, p.y, 0.5 * std::abs(p.x - 0.5)); });
    const Features features = detectFeatures(mesh);
    REQUIRE(features.numSharpEdges == 96);
    const SampleGrid before = alignGrid(mesh, features, uv, 9, paper), after = alignGrid(mesh, features, uv, 9);
    MESSAGE(foldedOnSquare(square, uv, before) << " folded quads before, " << foldedOnSquare(square, uv, after)
                                               << " after, " << after.stats.untangled << " moves");
    CHECK(after.stats.untangled > 0);
    CHECK(foldedOnSquare(square, uv, after) < foldedOnSquare(square, uv, before));
    checkUntangled(before, after);
    for (size_t s = 0; s < after.uv.size(); ++s) {
      const double from = onSquare(square, locator, before.uv[s]).x - 0.5, to = onSquare(square, locator, after.uv[s]).x - 0.5;
      CHECK(from * to >= 0);  // the same side of the crease
    }
  }
  SUBCASE("a crease ending inside the chart: the unfolding move back is refused") {
    // The rolled square with its own uv, user sharp edges along x = 52/96 for y in [0.25, 0.75]
    // (they leave the chart one smooth piece), and a 5 x 5 grid whose centre sample is pushed
    // from (0.5, 0.5) to (0.8, 0.5), past its right neighbour: its quads fold. Every move back
    // towards its neighbours crosses the crease, so it stays on the crease's right.
    const SurfaceMesh mesh = bent(square, rolled);
    const std::vector<Vec2> flat = scenes::projectionUv(square);
    const double crease = 52.0 / 96.0;
    FeatureOptions fo;
    std::vector<uint32_t> chain;
    for (uint32_t v = 0; v < square.numVertices(); ++v) {
      const Vec3 p = square.position(Vertex(v));
      if (std::abs(p.x - crease) < 1e-9 && p.y >= 0.25 - 1e-9 && p.y <= 0.75 + 1e-9) chain.push_back(v);
    }
    std::sort(chain.begin(), chain.end(), [&](uint32_t a, uint32_t b) { return square.position(Vertex(a)).y < square.position(Vertex(b)).y; });
    for (size_t i = 0; i + 1 < chain.size(); ++i) fo.userEdges.push_back({chain[i], chain[i + 1]});
    REQUIRE(chain.size() == 49);
    const Features withCrease = detectFeatures(mesh, fo), without = detectFeatures(mesh);
    REQUIRE(withCrease.numSharpEdges == 48);
    REQUIRE(without.numSharpEdges == 0);
    SampleGrid pushed = regularGrid(5);
    pushed.uv[pushed.index(2, 2)] = Vec2(0.8, 0.5);
    SampleGrid free = pushed, kept = pushed;
    CHECK(untangleGrid(mesh, without, flat, free) > 0);
    CHECK(free.uv[free.index(2, 2)].x < crease);  // without the crease it moves back
    untangleGrid(mesh, withCrease, flat, kept);
    CHECK(kept.uv[kept.index(2, 2)].x > crease);
    for (size_t s = 0; s < kept.uv.size(); ++s)
      if (s != kept.index(2, 2)) CHECK((kept.uv[s].x - crease) * (pushed.uv[s].x - crease) > 0);
  }
}

TEST_CASE("fold refusal: two corners that would shear one quad") {
  // Corner P = (0.43, 0.56) takes sample (3, 4) and corner Q = (0.44, 0.44) takes (4, 4): each is
  // its own closest sample, but with both moved quad (3, 4) turns concave at (3, 4) (corner
  // cross product (0.055, -0.065) x (0.01, -0.12) < 0). (3, 4) moves first (index order) and
  // keeps its corner; (4, 4) is refused and stays regular.
  UserCorners u({{11, Vec2(0.43, 0.56)}, {12, Vec2(0.44, 0.44)}});
  REQUIRE(u.features.corners.size() == 2);
  SampleGrid g = alignGrid(u.mesh, u.features, u.uv, 9, stages(true, false, false));
  CHECK(g.stats.refusedFold == 1);
  CHECK(g.stats.cornersSnapped == 1);
  CHECK(g.stats.cornersDropped == 0);
  CHECK(g.uv[g.index(3, 4)] == Vec2(0.43, 0.56));
  CHECK(g.kind[g.index(3, 4)] == SnapKind::Corner);
  CHECK(g.feature[g.index(3, 4)] == 11u);
  CHECK(g.uv[g.index(4, 4)] == g.regular(4, 4));
  CHECK(g.kind[g.index(4, 4)] == SnapKind::None);
  CHECK(allQuadsConvex(g));

  SampleGrid full = alignGrid(u.mesh, u.features, u.uv, 9);
  CHECK(full.stats.refusedFold >= 1);
  CHECK(allQuadsConvex(full));
  CHECK(boundaryOnSides(full));
}

TEST_CASE("fold refusal: a pass-2 second-closest move that would make a reflex corner") {
  // A wavy sharp chain (mesh row 6 of flatGrid(12), uv given). Pass 1 moves (6,5) down to
  // (0.75, 0.588...) and (5,4) up to (0.625, 0.541...). The grid edge (5,5)-(6,5) now slants and
  // crosses the chain edge (0.6574, 0.5431)-(0.7358, 0.5953) at (0.733, 0.593), closer to the
  // marked (6,5): pass 2 offers it to (5,5), whose move (more than half the grid edge) would
  // put (5,5) beyond the line (4,4)-(5,4) and make (5,4) a reflex corner of quad (4,4):
  // (0.125, 0.073) x (0.108, 0.053) < 0. It is refused; (5,5) stays regular.
  const Vec2 chain[13] = {{0.0, 0.5},       {0.1120, 0.4598}, {0.1551, 0.4901}, {0.2252, 0.4476}, {0.3043, 0.4821},
                          {0.4388, 0.5062}, {0.4936, 0.4625}, {0.5937, 0.5387}, {0.6574, 0.5431}, {0.7358, 0.5953},
                          {0.8186, 0.5556}, {0.8971, 0.5779}, {1.0, 0.5}};
  SurfaceMesh mesh = scenes::flatGrid(12);
  std::vector<Vec2> uv = scenes::projectionUv(mesh);
  FeatureOptions o;
  for (uint32_t x = 0; x < 12; ++x) o.userEdges.push_back({6 * 13 + x, 6 * 13 + x + 1});
  for (uint32_t x = 0; x <= 12; ++x) uv[6 * 13 + x] = chain[x];
  Features features = detectFeatures(mesh, o);
  SampleGrid g = alignGrid(mesh, features, uv, 9);
  CHECK(g.stats.refusedFold == 1);
  CHECK(g.stats.edgePass2 == 0);
  CHECK(g.uv[g.index(5, 5)] == g.regular(5, 5));
  CHECK(g.kind[g.index(5, 5)] == SnapKind::None);
  CHECK(g.pass[g.index(6, 5)] == 2);
  CHECK(g.uv[g.index(6, 5)].x == 0.75);
  CHECK(g.pass[g.index(5, 4)] == 2);
  CHECK(g.uv[g.index(5, 4)].x == 0.625);
  CHECK(allQuadsConvex(g));
  // Without pass 2 nothing is refused, and the crossing stays.
  SampleGrid p1 = alignGrid(mesh, features, uv, 9, stages(true, true, false));
  CHECK(p1.stats.refusedFold == 0);
  CHECK(countUncapturedCrossings(mesh, features, uv, p1) == countUncapturedCrossings(mesh, features, uv, g));
}

TEST_CASE("a dense zig-zag chain keeps every quad convex") {
  // A sharp chain along mesh row 10 of a 40-cell grid, its uv zig-zagging +-0.03 around v = 0.5
  // with 40 teeth: many intersections compete for the same samples. (Pass-1 moves stay within
  // half a grid edge and do not fold here; the convexity guard matters for corners and pass 2.)
  SurfaceMesh mesh = scenes::flatGrid(40);
  std::vector<Vec2> uv = scenes::projectionUv(mesh);
  FeatureOptions o;
  for (uint32_t x = 0; x < 40; ++x) o.userEdges.push_back({10 * 41 + x, 10 * 41 + x + 1});
  for (uint32_t x = 0; x <= 40; ++x) uv[10 * 41 + x] = Vec2(x / 40.0, 0.5 + (x % 2 ? 0.03 : -0.03));
  Features features = detectFeatures(mesh, o);
  REQUIRE(features.segments.size() == 1);
  for (int n : {5, 9, 17}) {
    CAPTURE(n);
    SampleGrid g = alignGrid(mesh, features, uv, n);
    CHECK(allQuadsConvex(g));
    CHECK(boundaryOnSides(g));
    CHECK(g.stats.edgePass1 > 0);
    // Both chain ends are on the left and right sides: the side samples there take them.
    CHECK(countUncapturedCrossings(mesh, features, uv, g) < countUncapturedCrossings(mesh, features, uv, regularGrid(n)));
  }
}

TEST_CASE("image corners never move, boundary samples take only what is on their side") {
  // Corner near the image corner (0, 0): the image corner may not take it, so the closest of the
  // four around it that may, (1, 1), would; but moved there its quad with (0, 0) would not be
  // convex: refused. Corner at (0.03, 0.5): its closest sample (0, 4) is on the side u = 0,
  // which the corner is not on, so (1, 4) takes it. Corner at (0.5, 0.52) (mesh vertex 12):
  // snaps normally.
  UserCorners u({{6, Vec2(0.02, 0.03)}, {11, Vec2(0.03, 0.5)}, {13, Vec2(0.5, 0.52)}});
  REQUIRE(u.features.corners.size() == 3);
  SampleGrid g = alignGrid(u.mesh, u.features, u.uv, 9);
  CHECK(g.stats.cornersDropped == 0);
  CHECK(g.stats.cornersSnapped == 2);
  CHECK(g.stats.refusedFold == 1);
  CHECK(g.uv[g.index(1, 1)] == Vec2(0.125, 0.125));
  CHECK(g.uv[g.index(1, 4)] == Vec2(0.03, 0.5));
  CHECK(g.kind[g.index(1, 4)] == SnapKind::Corner);
  CHECK(g.uv[g.index(4, 4)] == Vec2(0.5, 0.52));
  CHECK(g.kind[g.index(0, 0)] == SnapKind::None);
  CHECK(g.kind[g.index(0, 4)] != SnapKind::Corner);
  CHECK(boundaryOnSides(g));
  CHECK(allQuadsConvex(g));

  // A corner on the border: the fan around V = (0.52, 0) with three user sharp edges to (1, 1),
  // (0.5, 1) and (0, 1). Sample (4, 0) slides along the bottom onto V.
  std::vector<Vec3> p = {{0.52, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0.5, 1, 0}, {0, 1, 0}, {0, 0, 0}};
  std::vector<Triangle> t = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}};
  SurfaceMesh fan = SurfaceMesh::build(p, t, "fan");
  FeatureOptions o;
  o.userEdges = {{0, 2}, {0, 3}, {0, 4}};
  Features ff = detectFeatures(fan, o);
  REQUIRE(ff.corners.size() == 1);
  std::vector<Vec2> fanUv = scenes::projectionUv(fan);
  SampleGrid fg = alignGrid(fan, ff, fanUv, 9);
  CHECK(fg.uv[fg.index(4, 0)] == Vec2(0.52, 0.0));
  CHECK(fg.kind[fg.index(4, 0)] == SnapKind::Corner);
  CHECK(boundaryOnSides(fg));
  CHECK(allQuadsConvex(fg));
  // (0.5, 1) is exactly the sample (4, 8): the edge V-(0.5, 1) ends there, captured by it.
  CHECK(fg.uv[fg.index(4, 8)] == Vec2(0.5, 1.0));
  CHECK(countUncapturedCrossings(fan, ff, fanUv, fg) <= countUncapturedCrossings(fan, ff, fanUv, regularGrid(9)));
}

TEST_CASE("a corner that a fixed sample stands on is kept, not dropped") {
  // The fan around V = (0, 0), three user sharp edges: V is a corner exactly at the image corner,
  // which never moves. No sample takes it and none needs to: the image corner is V (a chart
  // border's node where a crease inside the chart ends is the same case). Before, it counted as
  // dropped (block at 65^2 reported 2 dropped corners, both such nodes).
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {1, 0.5, 0}, {1, 1, 0}, {0.5, 1, 0}, {0, 1, 0}};
  std::vector<Triangle> t = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}};
  const SurfaceMesh fan = SurfaceMesh::build(p, t, "fan");
  FeatureOptions o;
  o.userEdges = {{0, 2}, {0, 3}, {0, 4}};
  const Features f = detectFeatures(fan, o);
  REQUIRE(f.corners.size() == 1);
  REQUIRE(f.corners[0].idx == 0);
  const std::vector<Vec2> uv = scenes::projectionUv(fan);
  REQUIRE(uv[0] == Vec2(0.0));
  const SampleGrid g = alignGrid(fan, f, uv, 9);
  CHECK(g.stats.cornersAtSamples == 1);
  CHECK(g.stats.cornersDropped == 0);
  CHECK(g.stats.cornersSnapped == 0);
  CHECK(g.uv[g.index(0, 0)] == Vec2(0.0));
  // A corner just off it, (0.01, 0) on the bottom side, is no sample's yet: (1, 0) slides onto it.
  p[0] = Vec3(0.01, 0, 0);
  p.push_back(Vec3(0, 0, 0));
  t = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}, {0, 5, 6}};
  const SurfaceMesh off = SurfaceMesh::build(p, t, "fan off the corner");
  const Features fo = detectFeatures(off, o);
  REQUIRE(fo.corners.size() == 1);
  const SampleGrid h = alignGrid(off, fo, scenes::projectionUv(off), 9);
  CHECK(h.stats.cornersAtSamples == 0);
  CHECK(h.stats.cornersSnapped == 1);
  CHECK(h.kind[h.index(1, 0)] == SnapKind::Corner);
}

TEST_CASE("tile lattice (LOD chains): lattice corners stay, line samples move only along their line") {
  // 9 x 9 grid, 2 x 2 tiles: lines x, y in {0, 4, 8}. Corner vertex 12 at (0.5, 0.52): its
  // closest sample (4, 4) is a lattice corner, so the closest of the four around it that may
  // take it does: (4, 5) lies on the line u = 0.5, which the corner is on. Vertex 11 at
  // (0.27, 0.53): closest (2, 4) is on the line v = 0.5, which it is not on; (3, 4) likewise;
  // (2, 5) (distance 0.097) beats (3, 5) (0.142).
  UserCorners u({{12, Vec2(0.5, 0.52)}, {11, Vec2(0.27, 0.53)}});
  REQUIRE(u.features.corners.size() == 2);
  SnapOptions o = stages(true, false, false);
  o.tiles = 2;
  SampleGrid g = alignGrid(u.mesh, u.features, u.uv, 9, o);
  CHECK(g.stats.cornersSnapped == 2);
  CHECK(g.stats.cornersDropped == 0);
  CHECK(g.uv[g.index(4, 4)] == Vec2(0.5, 0.5));
  CHECK(g.uv[g.index(4, 5)] == Vec2(0.5, 0.52));
  CHECK(g.kind[g.index(4, 5)] == SnapKind::Corner);
  CHECK(g.uv[g.index(2, 4)] == Vec2(0.25, 0.5));
  CHECK(g.uv[g.index(2, 5)] == Vec2(0.27, 0.53));
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 9; ++x) {
      if (x % 4 == 0) CHECK(g.uv[g.index(x, y)].x == x / 8.0);
      if (y % 4 == 0) CHECK(g.uv[g.index(x, y)].y == y / 8.0);
    }
  CHECK(allQuadsConvex(g));
  // Without tiles the closest samples take them, as the paper says.
  SampleGrid plain = alignGrid(u.mesh, u.features, u.uv, 9, stages(true, false, false));
  CHECK(plain.uv[plain.index(4, 4)] == Vec2(0.5, 0.52));
  CHECK(plain.uv[plain.index(2, 4)] == Vec2(0.27, 0.53));
  // Tiles that do not divide the grid are refused.
  o.tiles = 3;
  CHECK_THROWS_WITH_AS(alignGrid(u.mesh, u.features, u.uv, 9, o), "alignGrid: 3 tiles do not divide 8 x 8 quads", Error);
}

TEST_CASE("determinism: two runs give identical grids") {
  SurfaceMesh mesh = scenes::openBox(6);
  Features features = detectFeatures(mesh);
  // A simple non-projective uv for the open box: its vertices' (x + 0.3 z, y + 0.2 z) squeezed
  // into the unit square keeps the test about determinism, not about a good parameterization.
  std::vector<Vec2> uv;
  for (const Vec3& q : mesh.positions()) uv.push_back(Vec2(q.x + 0.3 * q.z, q.y + 0.2 * q.z) / Vec2(1.3, 1.2));
  SampleGrid a = alignGrid(mesh, features, uv, 33), b = alignGrid(mesh, features, uv, 33);
  CHECK(a.uv == b.uv);
  CHECK(a.kind == b.kind);
  CHECK(a.feature == b.feature);
  CHECK(a.pass == b.pass);
  CHECK(a.stats.intersections == b.stats.intersections);
  CHECK(a.stats.edgePass1 == b.stats.edgePass1);
  CHECK(a.stats.untangled == b.stats.untangled);
  // The paper's passes keep every quad convex in uv (pass 4 moves samples on the surface, and
  // may not).
  SnapOptions paper;
  paper.untangle = false;
  CHECK(allQuadsConvex(alignGrid(mesh, features, uv, 33, paper)));
}

TEST_CASE("collinear and through-sample sharp edges") {
  // A user chain along mesh row y = 2 of flatGrid(4) lies on the grid line v = 1/2 of a 9 x 9
  // grid: every grid edge on it overlaps the chain, and it passes exactly through samples.
  // The overlap ends are samples, so they are captured in place: nothing moves, nothing is left.
  SurfaceMesh mesh = scenes::flatGrid(4);
  FeatureOptions o;
  for (uint32_t x = 0; x < 4; ++x) o.userEdges.push_back({10 + x, 11 + x});
  Features features = detectFeatures(mesh, o);
  std::vector<Vec2> uv = scenes::projectionUv(mesh);
  SampleGrid g = alignGrid(mesh, features, uv, 9);
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 9; ++x) CHECK(g.uv[g.index(x, y)] == g.regular(x, y));
  for (int x = 1; x < 8; ++x) CHECK(g.kind[g.index(x, 4)] == SnapKind::Edge);
  CHECK(countUncapturedCrossings(mesh, features, uv, g) == 0);
  CHECK(allQuadsConvex(g));
}

TEST_CASE("bad input is rejected") {
  Figure4 f;
  CHECK_THROWS_AS(regularGrid(1), Error);
  CHECK_THROWS_AS(alignGrid(f.mesh, f.features, f.uv, 0), Error);
  CHECK_THROWS_AS(alignGrid(f.mesh, f.features, f.uv, 9, stages(true, false, true)), Error);
  std::vector<Vec2> shortUv(f.uv.begin(), f.uv.end() - 1);
  CHECK_THROWS_AS(alignGrid(f.mesh, f.features, shortUv, 9), Error);
  std::vector<Vec2> nanUv = f.uv;
  nanUv[3].x = std::nan("");
  try {
    alignGrid(f.mesh, f.features, nanUv, 9);
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::NonFinite);
    CHECK(std::string(e.what()).find("vertex 3") != std::string::npos);
  }
  Features other = detectFeatures(scenes::flatGrid(3));
  CHECK_THROWS_AS(alignGrid(f.mesh, other, f.uv, 9), Error);
}
