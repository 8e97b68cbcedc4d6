#include <doctest/doctest.h>


#include <algorithm>
#include <cmath>
#include <set>

#include "core/error.h"
#include "features/features.h"
#include "gim_conventions.h"
#include "remesh/remesh.h"
#include "sample/sample.h"
#include "scenes/scenes.h"
#include "snap/snap.h"

using namespace gim;

namespace {

// A regular grid whose samples are then snapped by hand, independent of the snap module.
SampleGrid handGrid(int n) {
  SampleGrid g;
  g.width = g.height = n;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) g.uv.push_back(g.regular(x, y));
  g.kind.assign(g.uv.size(), SnapKind::None);
  g.feature.assign(g.uv.size(), kInvalid);
  g.pass.assign(g.uv.size(), 0);
  return g;
}

void snap(SampleGrid& g, int x, int y, Vec2 uv, SnapKind kind, uint32_t feature, uint8_t pass) {
  const size_t s = g.index(x, y);
  g.uv[s] = uv;
  g.kind[s] = kind;
  g.feature[s] = feature;
  g.pass[s] = pass;
}

uint32_t edgeIndex(const SurfaceMesh& m, uint32_t a, uint32_t b) {
  const Halfedge h = m.findHalfedge(Vertex(a), Vertex(b));
  REQUIRE(h.valid());
  return SurfaceMesh::edge(h).idx;
}

SurfaceMesh build(std::vector<Vec3> points, const std::vector<Triangle>& tris) {
  return SurfaceMesh::build(std::move(points), tris, "<test>");
}

void checkNormal(const glm::vec3& got, Vec3 want) {
  want = glm::normalize(want);
  CHECK(got.x == doctest::Approx(want.x).epsilon(1e-6));
  CHECK(got.y == doctest::Approx(want.y).epsilon(1e-6));
  CHECK(got.z == doctest::Approx(want.z).epsilon(1e-6));
}

void checkOctants(const GeometryImage& img, int x, int y, const std::array<Vec3, 8>& want) {
  const size_t p = size_t(y) * size_t(img.width) + size_t(x);
  for (unsigned k = 0; k < 8; ++k) {
    CAPTURE(k);
    checkNormal(img.octantNormal(p, k), want[k]);
  }
}

// A roof over the unit square whose crease is the horizontal line y = 0.5 (z = 0.5 there,
// z = 0 on the bottom and top sides): upper face normal (0, 1, 1)/sqrt2, lower (0, -1, 1)/sqrt2.
SurfaceMesh horizontalRoof() {
  return build({{0, 0, 0}, {1, 0, 0}, {1, 0.5, 0.5}, {0, 0.5, 0.5}, {1, 1, 0}, {0, 1, 0}},
               {{0, 1, 2}, {0, 2, 3}, {3, 2, 4}, {3, 4, 5}});
}

// Two triangles folded along the rising diagonal (0,0,0)-(1,1,2): the crease is the longer
// diagonal of every quad it crosses. Lower-right face (0,1,2): z = 0.2x + 1.8y, normal
// (-0.2, -1.8, 1); upper-left face (0,2,3): z = 1.8x + 0.2y, normal (-1.8, -0.2, 1).
SurfaceMesh diagonalFold() {
  return build({{0, 0, 0}, {1, 0, 0.2}, {1, 1, 2}, {0, 1, 0.2}}, {{0, 1, 2}, {0, 2, 3}});
}

// Figure 6 left: corner c = (0.5, 0.5, 1) with sharp rays to r0 = (1, 0.5) (direction 0),
// r3 = (0, 1) (direction 3) and r6 = (0.5, 0) (direction 6). The wedge r6..r0 is the plane
// z = 1 - dx + dy, the wedge r3..r6 the plane z = 1 + 2dx + dy (dx = x - 0.5, dy = y - 0.5),
// and the wedge r0..r3 is bent slightly (by 4.7 degrees, not sharp) at Q = (1, 1, -0.3) so that
// its normal really is an angle-weighted average of two face normals.
const Vec3 kC(0.5, 0.5, 1), kR0(1, 0.5, 0.5), kQ(1, 1, -0.3), kR3(0, 1, 0.5), kO(0, 0, -0.5), kR6(0.5, 0, 0.5),
    kP(1, 0, 0);
SurfaceMesh threeRidgeCorner() {
  return build({kC, kR0, kQ, kR3, kO, kR6, kP}, {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}, {0, 5, 6}, {0, 6, 1}});
}

double angleBetween(Vec3 a, Vec3 b) { return std::acos(glm::dot(a, b) / (glm::length(a) * glm::length(b))); }

}  // namespace

TEST_CASE("an edge sample on a horizontal crease splits its octants at directions 0 and 4") {
  // Fig. 6 right with the crease through the sample horizontally: the upper face owns the sector
  // from direction 0 counter-clockwise to direction 4 (octants 0..3), the lower face the rest.
  const SurfaceMesh m = horizontalRoof();
  const Features f = detectFeatures(m);
  REQUIRE(f.numSharpEdges == 1);
  const uint32_t crease = edgeIndex(m, 3, 2);
  const Vec3 up(0, 1, 1), down(0, -1, 1);
  const std::array<Vec3, 8> split{up, up, up, up, down, down, down, down};

  SUBCASE("neighbours snapped on the crease") {
    SampleGrid g = handGrid(3);
    snap(g, 1, 1, {0.5, 0.5}, SnapKind::Edge, crease, 2);
    snap(g, 0, 1, {0, 0.5}, SnapKind::Edge, crease, 3);
    snap(g, 2, 1, {1, 0.5}, SnapKind::Edge, crease, 2);
    SampleStats st;
    const GeometryImage img = sampleGeometryImage(m, f, scenes::projectionUv(m), g, true, &st);
    checkOctants(img, 1, 1, split);
    // The border samples at the crease's ends: the inward half-edge splits their used octants
    // (2..5 on the right side, 0, 1, 6, 7 on the left); unused octants copy the nearest used one.
    checkOctants(img, 2, 1, split);
    checkOctants(img, 0, 1, split);
    CHECK(img.position[4] == glm::vec3(0.5f, 0.5f, 0.5f));
    CHECK(st.edgeSamples == 3);
    CHECK(st.cornerSamples == 0);
    CHECK(st.fallbackSamples == 0);
    CHECK(st.featureDiagonals == 0);
    CHECK(img.feature[4] == crease);
    CHECK((img.flags[4] & ~conv::kFlagDiagonalBD) == (conv::kSnapEdge << conv::kFlagSnapShift));
    CHECK((img.flags[3] & ~conv::kFlagDiagonalBD) == ((conv::kSnapEdge << conv::kFlagSnapShift) | conv::kFlagPass2 | conv::kFlagBoundary));
    // Plain samples: every face touches the crease, so they take their face's normal.
    checkOctants(img, 1, 2, {up, up, up, up, up, up, up, up});
    checkOctants(img, 1, 0, {down, down, down, down, down, down, down, down});
  }
  SUBCASE("neighbours not snapped: the direction closest in angle") {
    SampleGrid g = handGrid(3);
    snap(g, 1, 1, {0.5, 0.5}, SnapKind::Edge, crease, 2);
    const GeometryImage img = sampleGeometryImage(m, f, scenes::projectionUv(m), g);
    checkOctants(img, 1, 1, split);
  }
}

TEST_CASE("an edge sample on a diagonal crease splits at directions 1 and 5, and the quads take the sharp diagonal") {
  const SurfaceMesh m = diagonalFold();
  const Features f = detectFeatures(m);
  REQUIRE(f.numSharpEdges == 1);
  const uint32_t crease = edgeIndex(m, 0, 2);
  const Vec3 lr(-0.2, -1.8, 1), ul(-1.8, -0.2, 1);
  SampleGrid g = handGrid(3);
  snap(g, 1, 1, {0.5, 0.5}, SnapKind::Edge, crease, 2);
  SUBCASE("image corners not snapped") {
    SampleStats st;
    const GeometryImage img = sampleGeometryImage(m, f, scenes::projectionUv(m), g, true, &st);
    checkOctants(img, 1, 1, {lr, ul, ul, ul, ul, lr, lr, lr});
    CHECK(img.position[4] == glm::vec3(0.5f, 0.5f, 1.0f));
    // Nothing snapped on the crease reached: no feature diagonal, the shorter one everywhere.
    CHECK(st.featureDiagonals == 0);
    CHECK(img.diagonalBD(0, 0));
  }
  SUBCASE("crease ends snapped: sharp diagonal even where it is the longer one") {
    snap(g, 0, 0, {0, 0}, SnapKind::Edge, crease, 2);
    snap(g, 2, 2, {1, 1}, SnapKind::Edge, crease, 2);
    SampleStats st;
    const GeometryImage img = sampleGeometryImage(m, f, scenes::projectionUv(m), g, true, &st);
    checkOctants(img, 1, 1, {lr, ul, ul, ul, ul, lr, lr, lr});
    // Image corner (0,0): used octants 0 (below the crease) and 1 (above); 2..4 copy 1, 5..7 copy 0.
    checkOctants(img, 0, 0, {lr, ul, ul, ul, ul, lr, lr, lr});
    // Image corner (2,2): used octants 4 (above) and 5 (below).
    checkOctants(img, 2, 2, {lr, ul, ul, ul, ul, lr, lr, lr});
    // Quads (0,0) and (1,1): |AC| = sqrt(1.5) > |BD| = sqrt(0.5), but AC is the crease.
    CHECK_FALSE(img.diagonalBD(0, 0));
    CHECK_FALSE(img.diagonalBD(1, 1));
    // Quads (1,0) and (0,1): no crease, |BD| = sqrt(1.14) < |AC| = sqrt(1.5).
    CHECK(img.diagonalBD(1, 0));
    CHECK(img.diagonalBD(0, 1));
    CHECK(st.featureDiagonals == 2);
    CHECK(st.fallbackSamples == 0);
  }
}

TEST_CASE("a corner sample with three sharp edges gets three octant groups of angle-weighted normals") {
  // Fig. 6 left. Rays reach directions 0 (a neighbour snapped on the ray), 3 and 6 (angle rule).
  const SurfaceMesh m = threeRidgeCorner();
  const Features f = detectFeatures(m);
  REQUIRE(f.numSharpEdges == 3);
  REQUIRE(f.isCorner[0]);
  SampleGrid g = handGrid(3);
  snap(g, 1, 1, {0.5, 0.5}, SnapKind::Corner, 0, 1);
  snap(g, 2, 1, {1, 0.5}, SnapKind::Edge, edgeIndex(m, 0, 1), 2);
  SampleStats st;
  const GeometryImage img = sampleGeometryImage(m, f, scenes::projectionUv(m), g, true, &st);

  // Wedge r0..r3: faces (c, r0, Q) and (c, Q, r3) weighted by their angles at c.
  const Vec3 n1 = glm::normalize(glm::cross(kR0 - kC, kQ - kC));
  const Vec3 n2 = glm::normalize(glm::cross(kQ - kC, kR3 - kC));
  const Vec3 wa = angleBetween(kR0 - kC, kQ - kC) * n1 + angleBetween(kQ - kC, kR3 - kC) * n2;
  const Vec3 wb(-2, -1, 1), wc(1, -1, 1);
  checkOctants(img, 1, 1, {wa, wa, wa, wb, wb, wb, wc, wc});
  CHECK(img.position[4] == glm::vec3(kC));
  CHECK(img.feature[4] == 0);
  CHECK((img.flags[4] & ~conv::kFlagDiagonalBD) == (conv::kSnapCorner << conv::kFlagSnapShift));
  CHECK(st.cornerSamples == 1);
  CHECK(st.edgeSamples == 1);
  CHECK(st.fallbackSamples == 0);
  // The snapped ray end (2,1) on the right border: octants 2, 3 above the ray, 4, 5 below.
  checkOctants(img, 2, 1, {n1, n1, n1, n1, wc, wc, wc, wc});
}

TEST_CASE("a corner whose sharp edges reach the ring out of order falls back to its vertex normal") {
  // The neighbour in direction 4 is snapped onto the ray to r0 (direction 0 in space), so the
  // rays reach directions 4, 3, 6 in counter-clockwise order: not a valid split.
  const SurfaceMesh m = threeRidgeCorner();
  const Features f = detectFeatures(m);
  SampleGrid g = handGrid(3);
  snap(g, 1, 1, {0.5, 0.5}, SnapKind::Corner, 0, 1);
  snap(g, 0, 1, {0.75, 0.5}, SnapKind::Edge, edgeIndex(m, 0, 1), 2);
  SampleStats st;
  const GeometryImage img = sampleGeometryImage(m, f, scenes::projectionUv(m), g, true, &st);
  const Vec3 vn = m.vertexNormal(Vertex(0));
  checkOctants(img, 1, 1, {vn, vn, vn, vn, vn, vn, vn, vn});
  CHECK(st.fallbackSamples == 1);
}

TEST_CASE("on a fine grid the closest sample snapped on the sharp edge decides the direction (Fig. 7)") {
  // Crease y = 0.5 + 0.6 (x - 0.5) at 31 degrees: by angle it would reach directions 1 and 5,
  // but the samples in directions 0 and 4 are snapped on it and closer along it than the ones
  // in directions 1 and 5 (also snapped on it).
  const SurfaceMesh m = build({{0, 0, 0.8}, {1, 0, 0.2}, {1, 0.8, 1}, {0, 0.2, 1}, {1, 1, 0.8}, {0, 1, 0.2}},
                              {{0, 1, 2}, {0, 2, 3}, {3, 2, 4}, {3, 4, 5}});
  const Features f = detectFeatures(m);
  REQUIRE(f.numSharpEdges == 1);
  const uint32_t crease = edgeIndex(m, 3, 2);
  SampleGrid g = handGrid(9);
  snap(g, 4, 4, {0.5, 0.5}, SnapKind::Edge, crease, 2);
  snap(g, 5, 4, {0.625, 0.575}, SnapKind::Edge, crease, 2);
  snap(g, 5, 5, {0.65, 0.59}, SnapKind::Edge, crease, 3);
  snap(g, 3, 4, {0.375, 0.425}, SnapKind::Edge, crease, 2);
  snap(g, 3, 3, {0.35, 0.41}, SnapKind::Edge, crease, 3);
  const GeometryImage img = sampleGeometryImage(m, f, scenes::projectionUv(m), g);
  const Vec3 up(-0.6, 1, 1), down(0.6, -1, 1);
  checkOctants(img, 4, 4, {up, up, up, up, down, down, down, down});
}

TEST_CASE("the --no-snap baseline: one interpolated normal, shorter diagonals, nothing snapped") {
  const SurfaceMesh m = diagonalFold();
  const Features f = detectFeatures(m);
  SampleGrid g = handGrid(3);
  snap(g, 1, 1, {0.5, 0.5}, SnapKind::Edge, edgeIndex(m, 0, 2), 2);
  SampleStats st;
  const GeometryImage img = sampleGeometryImage(m, f, scenes::projectionUv(m), g, false, &st);
  // (0.5, 0.5) lies on the crease: the lowest-index face containing it is face 0 (lower right),
  // at barycentric (0.5, 0, 0.5) of vertices 0 and 2, whose vertex normals are averaged.
  const Vec3 vn = 0.5 * m.vertexNormal(Vertex(0)) + 0.5 * m.vertexNormal(Vertex(2));
  checkOctants(img, 1, 1, {vn, vn, vn, vn, vn, vn, vn, vn});
  CHECK(img.feature[4] == kInvalid);
  CHECK((img.flags[4] >> conv::kFlagSnapShift & conv::kFlagSnapMask) == conv::kSnapNone);
  CHECK(st.edgeSamples == 0);
  CHECK(st.featureDiagonals == 0);
  CHECK(img.diagonalBD(0, 0));
  CHECK(img.diagonalBD(1, 1));
}

TEST_CASE("a plain sample away from features interpolates the vertex normals") {
  // A smooth bump (no sharp edge at 30 degrees): the sample at (0.25, 0.25) interpolates.
  std::vector<Vec3> pts;
  std::vector<Triangle> tris;
  for (int y = 0; y <= 4; ++y)
    for (int x = 0; x <= 4; ++x) pts.push_back({x / 4.0, y / 4.0, 0.1 * std::sin(x * 0.7) * std::cos(y * 0.5)});
  for (uint32_t y = 0; y < 4; ++y)
    for (uint32_t x = 0; x < 4; ++x) {
      const uint32_t a = y * 5 + x;
      tris.push_back({a, a + 1, a + 6});
      tris.push_back({a, a + 6, a + 5});
    }
  const SurfaceMesh m = build(pts, tris);
  const Features f = detectFeatures(m);
  REQUIRE(f.numSharpEdges == 0);
  SampleGrid g = handGrid(3);
  // (0.3, 0.2) lies above the diagonal of cell (1, 0): in triangle (1, 7, 6) = (0.25, 0),
  // (0.5, 0.25), (0.25, 0.25) at barycentric (0.2, 0.2, 0.6).
  g.uv[g.index(1, 1)] = {0.3, 0.2};
  const GeometryImage img = sampleGeometryImage(m, f, scenes::projectionUv(m), g);
  const Vec3 vn = 0.2 * m.vertexNormal(Vertex(1)) + 0.2 * m.vertexNormal(Vertex(7)) + 0.6 * m.vertexNormal(Vertex(6));
  checkOctants(img, 1, 1, {vn, vn, vn, vn, vn, vn, vn, vn});
  const Vec3 pos = 0.2 * pts[1] + 0.2 * pts[7] + 0.6 * pts[6];
  CHECK(img.position[4].z == doctest::Approx(pos.z).epsilon(1e-6));
}

TEST_CASE("bad inputs are errors") {
  const SurfaceMesh m = diagonalFold();
  const Features f = detectFeatures(m);
  SampleGrid g = handGrid(3);
  g.kind.pop_back();
  CHECK_THROWS_AS(sampleGeometryImage(m, f, scenes::projectionUv(m), g), Error);
  g = handGrid(1);
  CHECK_THROWS_AS(sampleGeometryImage(m, f, scenes::projectionUv(m), g), Error);
  g = handGrid(3);
  CHECK_THROWS_AS(sampleGeometryImage(m, f, {}, g), Error);
  // A feature index out of range is not trusted: the sample is sampled as a plain one.
  g.kind[4] = SnapKind::Edge;
  g.feature[4] = 1000;
  const GeometryImage img = sampleGeometryImage(m, f, scenes::projectionUv(m), g);
  CHECK(img.feature[4] == kInvalid);
}

// The paper's Figure 4 case on its 9 x 9 grid (the snapped grid is derived by hand in
// test_snap.cpp): the corner sample (3, 5) sits on the apex c; its ring neighbours snapped on the
// four ridges are (4, 5) on cT (direction 0), (2, 4) on cL (direction 5), (3, 4) on cB (direction
// 6) and (4, 4) on cR (direction 7, taken in pass 2). Counter-clockwise around c the ridges come
// R, T, L, B, so the wedges between them cover octants 7 (R..T), 0-4 (T..L), 5 (L..B) and 6
// (B..R), each receiving its facet's normal. Facets (figure4Patch(1) faces, two per planar facet):
// B-R = faces 0, 1; R-T = 2, 3; T-L = 4, 5; L-B = 6, 7.
TEST_CASE("figure 4 (9 x 9): which normal each octant of the corner and of an edge sample gets") {
  const SurfaceMesh m = scenes::figure4Patch(1);
  const std::vector<Vec2> uv = scenes::projectionUv(m);
  const Features f = detectFeatures(m);
  const SampleGrid grid = alignGrid(m, f, uv, 9);
  SampleStats st;
  const GeometryImage img = sampleGeometryImage(m, f, uv, grid, true, &st);
  CHECK(st.fallbackSamples == 0);
  const glm::vec3 br(m.faceNormal(Face(0))), rt(m.faceNormal(Face(2))), tl(m.faceNormal(Face(4))),
      lb(m.faceNormal(Face(6)));
  REQUIRE(glm::distance(br, glm::vec3(m.faceNormal(Face(1)))) < 1e-6f);  // the facets are planar
  auto near = [](const glm::vec3& a, const glm::vec3& b) { return glm::distance(a, b) < 1e-6f; };

  const size_t corner = grid.index(3, 5);
  REQUIRE(grid.kind[corner] == SnapKind::Corner);
  const glm::vec3 expectCorner[8] = {tl, tl, tl, tl, tl, lb, br, rt};
  for (unsigned k = 0; k < 8; ++k) {
    CAPTURE(k);
    CHECK(near(img.octantNormal(corner, k), expectCorner[k]));
  }
  // Edge sample (6, 5) on ridge cR, whose neighbours along the ridge are (5, 5) (direction 4) and
  // (7, 5) (direction 0): octants 0-3 lie above cR (facet R-T), 4-7 below it (facet B-R).
  const size_t edge = grid.index(6, 5);
  REQUIRE(grid.kind[edge] == SnapKind::Edge);
  for (unsigned k = 0; k < 8; ++k) {
    CAPTURE(k);
    CHECK(near(img.octantNormal(edge, k), k < 4 ? rt : br));
  }
  // Every face of this coarse patch touches the apex (a feature), so a plain sample takes the
  // normal of the face under it rather than an interpolated one: (1, 7) lies in facet T-L.
  for (unsigned k = 0; k < 8; ++k) CHECK(near(img.octantNormal(grid.index(1, 7), k), tl));
  // Diagonal bits: quad (3, 4) has corners A (3, 4) on cB, B (4, 4) on cR, C (4, 5) on cT, D the
  // apex: B-D follows ridge cR. Quad (2, 4) has A (2, 4) on cL and C the apex: A-C follows cL.
  CHECK(img.diagonalBD(3, 4));
  CHECK(!img.diagonalBD(2, 4));
}

TEST_CASE("figure 4 patch end to end: snapped, sampled and remeshed") {
  const SurfaceMesh m = scenes::figure4Patch(2);
  const std::vector<Vec2> uv = scenes::projectionUv(m);
  const Features f = detectFeatures(m);
  REQUIRE(f.corners.size() == 1);
  const SampleGrid grid = alignGrid(m, f, uv, 17);
  SampleStats st;
  const GeometryImage img = sampleGeometryImage(m, f, uv, grid, true, &st);
  for (const glm::vec3& n : img.normal) {
    REQUIRE(std::isfinite(n.x));
    CHECK(glm::length(n) == doctest::Approx(1.0).epsilon(1e-5));
  }
  const RemeshResult r = remesh(img);
  CHECK(r.droppedTriangles == 0);
  for (const glm::vec3& p : r.mesh.positions) REQUIRE((std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)));

  // The corner sample reproduces the apex exactly, with one vertex per ridge wedge.
  const Vertex apex = f.corners[0];
  size_t apexPixel = kInvalid;
  for (size_t s = 0; s < img.pixels(); ++s)
    if (grid.kind[s] == SnapKind::Corner) apexPixel = s;
  REQUIRE(apexPixel != kInvalid);
  CHECK(img.position[apexPixel] == glm::vec3(m.position(apex)));
  std::vector<size_t> perPixel(img.pixels(), 0);
  for (uint32_t id : r.vertexOctantId) ++perPixel[id >> conv::kOctantBits];
  CHECK(perPixel[apexPixel] == 4);
  CHECK(st.cornerSamples == 1);

  // Every ridge has vertices duplicated along it: each snapped edge sample that did not fall
  // back yields two vertices, and every segment owns some.
  std::set<int32_t> duplicatedSegments;
  size_t edgeSamples = 0;
  for (size_t s = 0; s < img.pixels(); ++s) {
    if (grid.kind[s] != SnapKind::Edge) continue;
    ++edgeSamples;
    if (perPixel[s] >= 2) duplicatedSegments.insert(f.segmentOf[grid.feature[s]]);
  }
  CHECK(edgeSamples == st.edgeSamples);
  CHECK(edgeSamples - st.fallbackSamples >= 4 * 3);
  CHECK(duplicatedSegments.size() == f.segments.size());
  CHECK(st.featureDiagonals > 0);
}

#if defined(NDEBUG) && !defined(__SANITIZE_ADDRESS__)
TEST_CASE("a 1025 x 1025 image samples and reconstructs") {
  const SurfaceMesh m = scenes::figure4Patch(8);
  const std::vector<Vec2> uv = scenes::projectionUv(m);
  const Features f = detectFeatures(m);
  const GeometryImage img = sampleGeometryImage(m, f, uv, alignGrid(m, f, uv, 1025));
  CHECK(img.normal.size() == size_t(1025) * 1025 * 8);
  const RemeshResult r = remesh(img);
  CHECK(r.mesh.indices.size() == size_t(1024) * 1024 * 6);
}
#endif

TEST_CASE("a quad at a square corner where the surface is flat (or reflex) takes the diagonal through the corner") {
  // The unit square in uv on a quadrilateral whose vertex at uv (1,1) lies `bump` outside the
  // segment between its neighbours: bump 1e-4 turns its interior angle 4e-4 rad short of pi,
  // bump 0.1 makes a clearly convex corner. Vertex (0,0) is far away, so the diagonal through
  // the corner (A-C of quad (1,1)) is the longer one.
  for (double bump : {1e-4, 0.1}) {
    CAPTURE(bump);
    const SurfaceMesh m = build({{-5, -5, 0}, {1, 0, 0}, {0.5 + bump, 0.5 + bump, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 2, 3}});
    const std::vector<Vec2> uv{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    const GeometryImage img = sampleGeometryImage(m, detectFeatures(m), uv, handGrid(3));
    // bump 1e-4: the shorter diagonal B-D would make a sliver across the corner; A-C is taken.
    CHECK(img.diagonalBD(1, 1) == (bump > 0.01));
  }
}
