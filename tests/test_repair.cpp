#include <doctest/doctest.h>

#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "core/error.h"
#include "repair/repair.h"
#include "scenes/solids.h"

using namespace gim;

namespace {

struct Soup {
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
};

// The unit cube, 8 points, 12 outward counter-clockwise triangles (two per side).
const std::vector<Vec3> kCubePoints = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                       {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
const std::vector<Triangle> kCubeTriangles = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                                              {3, 7, 6}, {3, 6, 2}, {0, 4, 7}, {0, 7, 3}, {1, 2, 6}, {1, 6, 5}};

Soup cube(Vec3 offset = Vec3(0)) {
  Soup s{kCubePoints, kCubeTriangles};
  for (Vec3& p : s.points) p += offset;
  return s;
}

// Appends b to a (b's indices shifted); returns the index of b's first triangle.
size_t append(Soup& a, const Soup& b) {
  const uint32_t base = uint32_t(a.points.size());
  const size_t first = a.triangles.size();
  a.points.insert(a.points.end(), b.points.begin(), b.points.end());
  for (Triangle t : b.triangles) a.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  return first;
}

double volume(const SurfaceMesh& m) {
  double v = 0;
  for (uint32_t f = 0; f < m.numFaces(); ++f) {
    const auto c = m.vertices(Face(f));
    v += glm::dot(m.position(c[0]), glm::cross(m.position(c[1]), m.position(c[2]))) / 6;
  }
  return v;
}

bool closed(const SurfaceMesh& m) { return m.boundaryLoops().empty(); }

// Whether mesh face f runs its input triangle the other way round (corners 1 and 2 swapped).
bool flippedFace(const RepairedComponent& rc, size_t f) { return rc.inputCorner[f][1] % 3 == 2; }

// The contract of inputPoint / inputCorner, checked for every corner of every component: corner k
// of mesh face f sits where input corner inputCorner[f][k] does, the three corners come from one
// input triangle with the first corner kept, and each component is one connected mesh.
void checkMapping(const std::vector<RepairedComponent>& comps, const Soup& s) {
  for (const RepairedComponent& rc : comps) {
    REQUIRE(rc.inputPoint.size() == rc.mesh.numVertices());
    REQUIRE(rc.inputCorner.size() == rc.mesh.numFaces());
    CHECK(rc.mesh.numComponents() == 1);
    for (uint32_t v = 0; v < rc.mesh.numVertices(); ++v)
      CHECK(rc.mesh.position(Vertex(v)) == s.points[rc.inputPoint[v]]);
    for (uint32_t f = 0; f < rc.mesh.numFaces(); ++f) {
      const auto vs = rc.mesh.vertices(Face(f));
      const auto& c = rc.inputCorner[f];
      CHECK(c[0] / 3 == c[1] / 3);
      CHECK(c[0] / 3 == c[2] / 3);
      CHECK(c[0] % 3 == 0);
      CHECK(c[1] % 3 + c[2] % 3 == 3);
      for (int k = 0; k < 3; ++k)
        CHECK(rc.mesh.position(vs[k]) == s.points[s.triangles[c[k] / 3][c[k] % 3]]);
    }
  }
}

std::vector<RepairedComponent> repair(const Soup& s, RepairStats& st) {
  auto comps = repairSoup(s.points, s.triangles, "test", &st);
  checkMapping(comps, s);
  return comps;
}

std::vector<std::array<uint32_t, 3>> identityCorners(size_t n) {
  std::vector<std::array<uint32_t, 3>> c(n);
  for (uint32_t t = 0; t < n; ++t) c[t] = {3 * t, 3 * t + 1, 3 * t + 2};
  return c;
}

}  // namespace

// The baseline: a clean soup must come back as it went in (same vertices, faces, order).
TEST_CASE("a clean quad comes back unchanged, mapping the identity") {
  const Soup s{{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 2, 3}}};
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 1);
  CHECK(comps[0].mesh.triangles() == s.triangles);
  CHECK(comps[0].mesh.positions() == s.points);
  CHECK(comps[0].inputPoint == std::vector<uint32_t>{0, 1, 2, 3});
  CHECK(comps[0].inputCorner == identityCorners(2));
  CHECK(st.inputVertices == 4);
  CHECK(st.inputTriangles == 2);
  CHECK(st.weldedVertices + st.degenerateFaces + st.duplicateFaces + st.nonManifoldEdges +
            st.nonManifoldVertices + st.reorientedFaces + st.flippedComponents + st.droppedFaces ==
        0);
  CHECK(st.components == 1);
  CHECK(st.tinyComponents == 1);  // 2 faces < 4
}

// Components are ordered by their lowest input triangle, not by point order: cube B (points
// 8..15) owns triangle 0, cube A (points 0..7) starts at triangle 1.
TEST_CASE("two cubes in one soup: two closed components, ordered by lowest triangle") {
  Soup s = cube();
  const Soup b = cube(Vec3(3, 0, 0));
  Soup mixed{s.points, {}};
  mixed.points.insert(mixed.points.end(), b.points.begin(), b.points.end());
  auto shifted = [](Triangle t) { return Triangle{t[0] + 8, t[1] + 8, t[2] + 8}; };
  mixed.triangles.push_back(shifted(b.triangles[0]));
  for (Triangle t : s.triangles) mixed.triangles.push_back(t);
  for (size_t i = 1; i < b.triangles.size(); ++i) mixed.triangles.push_back(shifted(b.triangles[i]));
  RepairStats st;
  const auto comps = repair(mixed, st);
  REQUIRE(comps.size() == 2);
  CHECK(st.components == 2);
  CHECK(st.tinyComponents == 0);
  CHECK(comps[0].inputCorner[0] == std::array<uint32_t, 3>{0, 1, 2});
  CHECK(comps[0].inputCorner[1] == std::array<uint32_t, 3>{39, 40, 41});  // triangle 13: B's second
  CHECK(comps[0].mesh.position(Vertex(0)) == Vec3(3, 0, 0));
  CHECK(comps[1].inputCorner[0] == std::array<uint32_t, 3>{3, 4, 5});
  for (const auto& c : comps) {
    CHECK(c.mesh.numVertices() == 8);
    CHECK(c.mesh.numFaces() == 12);
    CHECK(closed(c.mesh));
    CHECK(volume(c.mesh) == doctest::Approx(1.0));
  }
  CHECK(st.nonManifoldEdges + st.nonManifoldVertices + st.reorientedFaces + st.flippedComponents == 0);
}

// A bowtie: two triangles that share one point and no edge. A SurfaceMesh cannot pinch, and the
// two are not edge-connected, so they are two components, the shared point split in two.
TEST_CASE("a bowtie is two components and one non-manifold vertex") {
  const Soup s{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}}, {{0, 1, 2}, {0, 3, 4}}};
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 2);
  CHECK(st.nonManifoldVertices == 1);
  CHECK(st.nonManifoldEdges == 0);
  CHECK(st.tinyComponents == 2);
  CHECK(comps[0].inputPoint == std::vector<uint32_t>{0, 1, 2});
  CHECK(comps[1].inputPoint == std::vector<uint32_t>{0, 3, 4});
}

// A pinch inside one component: a 4 x 4 grid of unit cells without cells (1, 2) and (2, 1), so
// grid point (2, 2) joins cells (1, 1) and (2, 2) corner to corner while the rest of the grid
// still connects them. One component; the pinch point becomes two vertices, the figure-eight
// hole one boundary loop (an annulus: Euler characteristic 0).
TEST_CASE("a pinch vertex inside one component is split, the component stays whole") {
  Soup s;
  for (int y = 0; y <= 4; ++y)
    for (int x = 0; x <= 4; ++x) s.points.push_back({double(x), double(y), 0});
  for (uint32_t y = 0; y < 4; ++y)
    for (uint32_t x = 0; x < 4; ++x) {
      if ((x == 1 && y == 2) || (x == 2 && y == 1)) continue;
      const uint32_t a = y * 5 + x, b = a + 1, c = a + 6, d = a + 5;
      s.triangles.push_back({a, b, c});
      s.triangles.push_back({a, c, d});
    }
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 1);
  CHECK(st.nonManifoldVertices == 1);
  CHECK(comps[0].mesh.numVertices() == 26);
  CHECK(comps[0].mesh.numFaces() == 28);
  CHECK(comps[0].mesh.boundaryLoops().size() == 2);
  CHECK(comps[0].mesh.eulerCharacteristic() == 0);
  CHECK(std::count(comps[0].inputPoint.begin(), comps[0].inputPoint.end(), 12u) == 2);
}

// A fin: three triangles on one edge. The edge is cut, so each triangle is alone, and both of its
// end points lie in three fans.
TEST_CASE("three triangles on one edge: the edge is cut, each triangle its own component") {
  const Soup s{{{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0}, {0.5, 0, 1}}, {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}}};
  RepairStats st;
  const auto comps = repair(s, st);
  CHECK(comps.size() == 3);
  CHECK(st.nonManifoldEdges == 1);
  CHECK(st.nonManifoldVertices == 2);
  CHECK(st.tinyComponents == 3);
  CHECK(st.reorientedFaces == 0);  // no two-face edge: nothing to orient against
}

// A fin on a closed cube: the cube edge has three faces, so it is cut, yet the cube's own two
// faces there stay in one fan at both end points and close the edge again. The cube comes back
// closed; the fin is a component of its own.
TEST_CASE("a fin on a cube edge: the cube stays closed, the fin is split off") {
  Soup s = cube();
  s.points.push_back({0.5, -1, -1});
  s.triangles.push_back({0, 1, 8});  // on cube edge (0, 1)
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 2);
  CHECK(st.nonManifoldEdges == 1);
  CHECK(st.nonManifoldVertices == 2);
  CHECK(comps[0].mesh.numVertices() == 8);
  CHECK(closed(comps[0].mesh));
  CHECK(comps[1].inputCorner == std::vector<std::array<uint32_t, 3>>{{36, 37, 38}});
  CHECK(comps[1].inputPoint == std::vector<uint32_t>{0, 1, 8});
}

// Two cubes sharing an edge (four faces on it): cut, and each cube closes it again by itself.
TEST_CASE("two cubes sharing an edge: two closed cubes") {
  Soup s = cube();
  const size_t first = append(s, cube(Vec3(1, 1, 0)));
  // Weld cube B's (0,0,z) edge, at (1,1,z), onto cube A's points 2 and 6 by position.
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 2);
  CHECK(first == 12);
  CHECK(st.weldedVertices == 2);
  CHECK(st.nonManifoldEdges == 1);
  CHECK(st.nonManifoldVertices == 2);
  for (const auto& c : comps) {
    CHECK(c.mesh.numVertices() == 8);
    CHECK(closed(c.mesh));
    CHECK(volume(c.mesh) == doctest::Approx(1.0));
  }
}

// Both kinds of degenerate face: zero area with three distinct points (collinear) and a repeated
// index. The quad they hang on is untouched.
TEST_CASE("a zero-area triangle and a repeated-index triangle are removed") {
  const Soup s{{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}},
               {{0, 1, 2}, {0, 1, 4}, {0, 2, 3}, {2, 2, 3}}};
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 1);
  CHECK(st.degenerateFaces == 2);
  CHECK(comps[0].inputCorner == std::vector<std::array<uint32_t, 3>>{{0, 1, 2}, {6, 7, 8}});
  CHECK(comps[0].inputPoint == std::vector<uint32_t>{0, 1, 2, 3});  // point 4 is not used
}

// SurfaceMesh::build's own threshold: twice the area must exceed 1e-12 * longest edge^2. A
// sliver of height 1e-11 passes (and must then be accepted by build), one of 1e-13 does not; a
// repeat only after welding and a NaN corner are degenerate too.
TEST_CASE("degenerate is judged as SurfaceMesh::build judges it") {
  const double nan = std::nan("");
  const Soup s{{{0, 0, 0}, {1, 0, 0}, {0.5, 1e-11, 0}, {0.5, 1e-13, 0}, {1, 0, 0}, {nan, 0, 0}},
               {{0, 1, 2}, {0, 1, 3}, {0, 1, 4}, {0, 1, 5}}};
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 1);
  CHECK(st.degenerateFaces == 3);
  CHECK(st.weldedVertices == 1);  // point 4 onto point 1
  CHECK(comps[0].inputCorner == identityCorners(1));
}

// Duplicates by vertex set after welding: the same face again, rotated, the other way round, and
// once more through repeated points (4, 5, 6 sit on 0, 1, 2). The first one is kept.
TEST_CASE("duplicated faces, either orientation, are removed") {
  const Soup s{{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 0}, {1, 0, 0}, {1, 1, 0}},
               {{0, 1, 2}, {1, 2, 0}, {0, 2, 3}, {2, 1, 0}, {4, 5, 6}}};
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 1);
  CHECK(st.duplicateFaces == 3);
  CHECK(st.weldedVertices == 3);
  CHECK(st.reorientedFaces == 0);
  CHECK(comps[0].mesh.triangles() == std::vector<Triangle>{{0, 1, 2}, {0, 2, 3}});
  CHECK(comps[0].inputCorner == std::vector<std::array<uint32_t, 3>>{{0, 1, 2}, {6, 7, 8}});
}

// One triangle of a cube reversed. When it is triangle 5 the walk from triangle 0 flips it; when
// it is triangle 0 (the walk's seed) the walk flips the other eleven and the area majority must
// turn them back. Either way exactly one face is reoriented, corners 1 and 2 swapped.
TEST_CASE("a cube with one triangle flipped: one face reoriented, its corners swapped") {
  for (uint32_t odd : {5u, 0u}) {
    CAPTURE(odd);
    Soup s = cube();
    std::swap(s.triangles[odd][1], s.triangles[odd][2]);
    RepairStats st;
    const auto comps = repair(s, st);
    REQUIRE(comps.size() == 1);
    CHECK(st.reorientedFaces == 1);
    CHECK(st.flippedComponents == 0);
    CHECK(closed(comps[0].mesh));
    CHECK(volume(comps[0].mesh) == doctest::Approx(1.0));
    CHECK(comps[0].mesh.triangles() == [] {
      // Vertices in order of first use: cube points 0, 2, 1, 3, 4, 5, 6, 7.
      std::vector<Triangle> t = kCubeTriangles;
      for (Triangle& x : t)
        for (uint32_t& i : x) i = i == 1 ? 2 : i == 2 ? 1 : i;
      return t;
    }());
    auto corners = identityCorners(12);
    corners[odd] = {3 * odd, 3 * odd + 2, 3 * odd + 1};
    CHECK(comps[0].inputCorner == corners);
    CHECK(comps[0].inputPoint == std::vector<uint32_t>{0, 2, 1, 3, 4, 5, 6, 7});
  }
}

// An open component keeps the orientation of the larger area, not of more faces nor of its
// first face: two small triangles (area 5 each, written clockwise, the first one the walk's
// seed) on two edges of a big one (area 50, counter-clockwise). The two small ones are flipped.
TEST_CASE("an open component keeps the orientation of the larger area") {
  const Soup s{{{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {5, -1, 0}, {-1, 5, 0}}, {{0, 1, 3}, {0, 4, 2}, {0, 1, 2}}};
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 1);
  CHECK(st.reorientedFaces == 2);
  CHECK(st.flippedComponents == 0);
  CHECK(comps[0].inputCorner == std::vector<std::array<uint32_t, 3>>{{0, 2, 1}, {3, 5, 4}, {6, 7, 8}});
  for (uint32_t f = 0; f < 3; ++f) CHECK(comps[0].mesh.faceNormal(Face(f)) == Vec3(0, 0, 1));
}

// Inside out: consistent, so nothing is reoriented, but the volume is -1; the whole component is
// flipped, every face's corners 1 and 2 swapped.
TEST_CASE("an inside-out cube is turned outside in") {
  Soup s = cube();
  for (Triangle& t : s.triangles) std::swap(t[1], t[2]);
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 1);
  CHECK(st.flippedComponents == 1);
  CHECK(st.reorientedFaces == 0);
  CHECK(volume(comps[0].mesh) == doctest::Approx(1.0));
  std::vector<std::array<uint32_t, 3>> corners(12);
  for (uint32_t t = 0; t < 12; ++t) corners[t] = {3 * t, 3 * t + 2, 3 * t + 1};
  CHECK(comps[0].inputCorner == corners);
}

// glTF style: every triangle has its own three points (36 for a cube), some zeros written as -0.
// Welding by exact position (-0 == +0) gives back the 8 corners of one closed cube; each vertex
// remembers the point of its first corner.
TEST_CASE("an unwelded cube is welded into one closed component") {
  Soup s;
  for (uint32_t t = 0; t < 12; ++t) {
    for (int j = 0; j < 3; ++j) {
      Vec3 p = kCubePoints[kCubeTriangles[t][j]];
      if (t % 3 == 1)
        for (int i = 0; i < 3; ++i)
          if (p[i] == 0) p[i] = -0.0;
      s.points.push_back(p);
    }
    s.triangles.push_back({3 * t, 3 * t + 1, 3 * t + 2});
  }
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 1);
  CHECK(st.weldedVertices == 28);
  CHECK(comps[0].mesh.numVertices() == 8);
  CHECK(comps[0].mesh.numFaces() == 12);
  CHECK(closed(comps[0].mesh));
  CHECK(comps[0].inputCorner == identityCorners(12));
  // First uses: triangle 0 (points 0, 1, 2 = cube 0, 2, 1), triangle 1's second corner (point 4
  // = cube 3), triangle 2 (6, 7, 8 = cube 4, 5, 6), triangle 3's third corner (11 = cube 7).
  CHECK(comps[0].inputPoint == std::vector<uint32_t>{0, 1, 2, 4, 6, 7, 8, 11});
  CHECK(std::signbit(comps[0].mesh.position(Vertex(0)).x) == false);  // point 0's +0, not a copy's -0
}

// The corner mapping through a flip, corner by corner, on an unwelded soup where every input
// corner has its own point (as per-corner attributes would). Quad (0,1,2) + (3,4,5), the second
// written the wrong way round: it is flipped, so mesh corner 1 is input corner 5 and mesh
// corner 2 input corner 4.
TEST_CASE("input corners follow a flipped face corner by corner") {
  const Soup s{{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {0, 1, 0}, {1, 1, 0}}, {{0, 1, 2}, {3, 4, 5}}};
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 1);
  CHECK(st.reorientedFaces == 1);
  CHECK(st.weldedVertices == 2);
  const RepairedComponent& c = comps[0];
  CHECK(c.inputCorner == std::vector<std::array<uint32_t, 3>>{{0, 1, 2}, {3, 5, 4}});
  const auto vs = c.mesh.vertices(Face(1));
  CHECK(c.mesh.position(vs[0]) == Vec3(0, 0, 0));
  CHECK(c.mesh.position(vs[1]) == Vec3(1, 1, 0));  // input corner 5 = point 5
  CHECK(c.mesh.position(vs[2]) == Vec3(0, 1, 0));  // input corner 4 = point 4
  CHECK(c.inputPoint == std::vector<uint32_t>{0, 1, 2, 4});
  CHECK(c.mesh.triangles() == std::vector<Triangle>{{0, 1, 2}, {0, 2, 3}});
}

// A Moebius strip cannot be oriented: the walk meets itself across one rung with the faces
// disagreeing. That rung is cut (counted as a non-manifold edge), both its ends are split, and
// the strip comes back as one disk.
TEST_CASE("a Moebius strip is cut along one edge into a disk") {
  const int n = 8;
  Soup s;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    const Vec3 c(std::cos(a), std::sin(a), 0), w = 0.3 * (std::cos(a / 2) * c + std::sin(a / 2) * Vec3(0, 0, 1));
    s.points.push_back(c - w);  // 2i: bottom
    s.points.push_back(c + w);  // 2i + 1: top
  }
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t b0 = 2 * i, t0 = b0 + 1;
    uint32_t b1 = 2 * (i + 1), t1 = b1 + 1;
    if (i == n - 1) b1 = 1, t1 = 0;  // half a turn: bottom meets top
    s.triangles.push_back({b0, b1, t1});
    s.triangles.push_back({b0, t1, t0});
  }
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 1);
  CHECK(st.nonManifoldEdges == 1);
  CHECK(st.nonManifoldVertices == 2);
  const SurfaceMesh& m = comps[0].mesh;
  CHECK(m.numVertices() == 2 * n + 2);
  CHECK(m.eulerCharacteristic() == 1);
  CHECK(m.boundaryLoops().size() == 1);
  size_t flipped = 0;
  for (size_t f = 0; f < m.numFaces(); ++f) flipped += flippedFace(comps[0], f);
  CHECK(st.reorientedFaces == flipped);
  CHECK(flipped > 0);
  CHECK(flipped < m.numFaces());
}

// A generated solid of genus 1 as a glTF exporter would write it: unwelded and inside out.
// Repair gives back the same mesh, face for face.
TEST_CASE("the square torus, unwelded and inside out, comes back whole") {
  const SurfaceMesh torus = scenes::squareTorus(16);
  Soup s;
  const auto tris = torus.triangles();
  for (uint32_t t = 0; t < tris.size(); ++t) {
    for (int j : {0, 2, 1}) s.points.push_back(torus.positions()[tris[t][j]]);
    s.triangles.push_back({3 * t, 3 * t + 1, 3 * t + 2});
  }
  RepairStats st;
  const auto comps = repair(s, st);
  REQUIRE(comps.size() == 1);
  const SurfaceMesh& m = comps[0].mesh;
  CHECK(st.weldedVertices == 3 * tris.size() - torus.numVertices());
  CHECK(st.flippedComponents == 1);
  CHECK(st.reorientedFaces == 0);
  CHECK(m.numVertices() == torus.numVertices());
  CHECK(m.numFaces() == torus.numFaces());
  CHECK(m.eulerCharacteristic() == 0);
  CHECK(closed(m));
  bool same = true;
  for (uint32_t f = 0; f < m.numFaces(); ++f) {
    const auto a = m.vertices(Face(f)), b = torus.vertices(Face(f));
    for (int k = 0; k < 3; ++k) same = same && m.position(a[k]) == torus.position(b[k]);
  }
  CHECK(same);
}

// Nothing bakeable: the error names the source and what was removed. An index out of range is
// a caller's bug and says so.
TEST_CASE("nothing left: EmptyMesh naming the source") {
  const Soup s{{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1, 2}, {1, 1, 2}}};
  RepairStats st;
  try {
    repairSoup(s.points, s.triangles, "engine.glb mesh 3 primitive 0", &st);
    FAIL("expected gim::Error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::EmptyMesh);
    CHECK(std::string(e.what()) == "engine.glb mesh 3 primitive 0: no faces left after repair (2 degenerate, 0 duplicate)");
  }
  CHECK(st.degenerateFaces == 2);
  CHECK_THROWS_WITH_AS(repairSoup(s.points, {}, "empty.obj"), "empty.obj: no faces left after repair (0 degenerate, 0 duplicate)", Error);
  const std::vector<Triangle> bad = {{0, 1, 3}};
  try {
    repairSoup(s.points, bad, "bad.glb");
    FAIL("expected gim::Error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::IndexOutOfRange);
    CHECK(std::string(e.what()) == "bad.glb: triangle 0: point index 3 out of range (3 points)");
  }
}

namespace {

// A messy but orientable soup: a grid with a quarter of its triangles reversed, fins of one to
// three extra triangles on some grid edges, and loose triangles touching the grid at one point.
Soup messySoup(int cells, uint32_t seed) {
  std::mt19937 rng(seed);
  Soup s;
  for (int y = 0; y <= cells; ++y)
    for (int x = 0; x <= cells; ++x) s.points.push_back({double(x), double(y), 0.01 * double(rng() % 7)});
  for (uint32_t y = 0; y < uint32_t(cells); ++y)
    for (uint32_t x = 0; x < uint32_t(cells); ++x) {
      const uint32_t a = y * (cells + 1) + x, b = a + 1, c = a + cells + 2, d = a + cells + 1;
      for (Triangle t : {Triangle{a, b, c}, Triangle{a, c, d}}) {
        if (rng() % 4 == 0) std::swap(t[1], t[2]);
        s.triangles.push_back(t);
      }
      const uint32_t r = rng() % 16;
      if (r < 3) {  // fins on edge (a, c)
        for (uint32_t k = 0; k <= r; ++k) {
          s.points.push_back({x + 0.5, y + 0.5, 1.0 + k});
          s.triangles.push_back({a, c, uint32_t(s.points.size() - 1)});
        }
      } else if (r == 3) {  // a loose triangle hanging from point a
        s.points.push_back({x + 0.2, y + 0.1, -1.0});
        s.points.push_back({x + 0.1, y + 0.2, -1.0});
        s.triangles.push_back({a, uint32_t(s.points.size() - 2), uint32_t(s.points.size() - 1)});
      }
    }
  return s;
}

struct ReversedPolygons : CGAL::Polygon_mesh_processing::Default_orientation_visitor {
  std::vector<uint8_t>* reversed = nullptr;
  void polygon_orientation_reversed(std::size_t p) { (*reversed)[p] ^= 1u; }
};

}  // namespace

// Oracle: CGAL's orient_polygon_soup (the same Gueziec cutting) on the same soup. It must add
// exactly the vertices repair adds, and within each component its orientation must be repair's
// or its exact opposite (CGAL keeps the first face's, repair the majority's).
TEST_CASE("CGAL's orient_polygon_soup agrees: vertex count and orientation per component") {
  const Soup s = messySoup(40, 7);
  RepairStats st;
  const auto comps = repair(s, st);
  CHECK(st.weldedVertices + st.degenerateFaces + st.duplicateFaces == 0);
  CHECK(st.nonManifoldEdges > 10);
  CHECK(st.nonManifoldVertices > 10);
  CHECK(st.reorientedFaces > 100);

  std::vector<std::array<double, 3>> cgalPoints;
  for (const Vec3& p : s.points) cgalPoints.push_back({p.x, p.y, p.z});
  std::vector<std::vector<std::size_t>> polygons;
  for (const Triangle& t : s.triangles) polygons.push_back({t[0], t[1], t[2]});
  std::vector<uint8_t> reversed(polygons.size(), 0);
  ReversedPolygons visitor;
  visitor.reversed = &reversed;
  CGAL::Polygon_mesh_processing::orient_polygon_soup(cgalPoints, polygons, CGAL::parameters::visitor(visitor));

  size_t vertices = 0, faces = 0;
  for (const auto& c : comps) {
    vertices += c.mesh.numVertices();
    faces += c.mesh.numFaces();
    const uint32_t t0 = c.inputCorner[0][0] / 3;
    bool agrees = true;
    for (size_t f = 0; f < c.mesh.numFaces(); ++f) {
      const uint32_t t = c.inputCorner[f][0] / 3;
      agrees = agrees && ((reversed[t] ^ flippedFace(c, f)) == (reversed[t0] ^ flippedFace(c, 0)));
    }
    CHECK(agrees);
  }
  CHECK(faces == s.triangles.size());
  CHECK(vertices == cgalPoints.size());
}

// Same input, same output, to the bit.
TEST_CASE("repair is deterministic") {
  const Soup s = messySoup(24, 3);
  const auto a = repairSoup(s.points, s.triangles, "a");
  const auto b = repairSoup(s.points, s.triangles, "b");
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].mesh.triangles() == b[i].mesh.triangles());
    CHECK(a[i].mesh.positions() == b[i].mesh.positions());
    CHECK(a[i].inputPoint == b[i].inputPoint);
    CHECK(a[i].inputCorner == b[i].inputCorner);
  }
}
