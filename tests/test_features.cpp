#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <string>

#include "core/error.h"
#include "features/features.h"

using namespace gim;

namespace {

// Closed cube [0,1]^3, each face an s x s grid split along one diagonal, outward orientation.
SurfaceMesh cube(int s) {
  std::map<std::array<int, 3>, uint32_t> index;
  std::vector<Vec3> points;
  auto vertex = [&](glm::ivec3 p) {
    auto [it, fresh] = index.try_emplace({p.x, p.y, p.z}, uint32_t(points.size()));
    if (fresh) points.push_back(Vec3(p) / double(s));
    return it->second;
  };
  struct Side {
    glm::ivec3 origin, u, v;  // u x v = outward normal
  };
  const Side sides[6] = {{{0, 0, s}, {1, 0, 0}, {0, 1, 0}}, {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}},
                         {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}}, {{0, s, 0}, {0, 0, 1}, {1, 0, 0}},
                         {{0, 0, 0}, {0, 0, 1}, {0, 1, 0}}, {{s, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  std::vector<Triangle> tris;
  for (const Side& f : sides)
    for (int j = 0; j < s; ++j)
      for (int i = 0; i < s; ++i) {
        uint32_t a = vertex(f.origin + f.u * i + f.v * j), b = vertex(f.origin + f.u * (i + 1) + f.v * j);
        uint32_t c = vertex(f.origin + f.u * (i + 1) + f.v * (j + 1)), d = vertex(f.origin + f.u * i + f.v * (j + 1));
        tris.push_back({a, b, c});
        tris.push_back({a, c, d});
      }
  return SurfaceMesh::build(points, tris, "cube");
}

// Closed bicone: a 12-gon equator at z = 0 (radius 1) and apexes at z = +-0.5. Adjacent cone
// faces meet at ~14 degrees, the two cones at ~125 degrees: one crease loop without any corner.
SurfaceMesh bicone() {
  const int k = 12;
  std::vector<Vec3> points;
  for (int i = 0; i < k; ++i) {
    double a = 2.0 * std::numbers::pi * i / k;
    points.push_back(Vec3(std::cos(a), std::sin(a), 0.0));
  }
  points.push_back(Vec3(0, 0, 0.5));   // 12
  points.push_back(Vec3(0, 0, -0.5));  // 13
  std::vector<Triangle> tris;
  for (uint32_t i = 0; i < k; ++i) {
    uint32_t j = (i + 1) % k;
    tris.push_back({i, j, 12});
    tris.push_back({j, i, 13});
  }
  return SurfaceMesh::build(points, tris, "bicone");
}

// 3 x 3 vertex flat grid: vertex (x, y) = y * 3 + x, only vertex 4 is interior.
SurfaceMesh flat3() {
  std::vector<Vec3> points;
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 3; ++x) points.push_back(Vec3(x, y, 0));
  std::vector<Triangle> tris;
  for (uint32_t y = 0; y < 2; ++y)
    for (uint32_t x = 0; x < 2; ++x) {
      uint32_t a = y * 3 + x;
      tris.push_back({a, a + 1, a + 4});
      tris.push_back({a, a + 4, a + 3});
    }
  return SurfaceMesh::build(points, tris, "flat3");
}

FeatureOptions threshold(double degrees) {
  FeatureOptions o;
  o.sharpAngleDeg = degrees;
  return o;
}

void checkChains(const SurfaceMesh& mesh, const Features& f) {
  size_t total = 0;
  for (size_t id = 0; id < f.segments.size(); ++id) {
    const SharpSegment& seg = f.segments[id];
    REQUIRE_FALSE(seg.halfedges.empty());
    for (size_t i = 0; i < seg.halfedges.size(); ++i) {
      CHECK(f.segmentOf[SurfaceMesh::edge(seg.halfedges[i]).idx] == int32_t(id));
      if (i + 1 < seg.halfedges.size()) CHECK(mesh.toVertex(seg.halfedges[i]) == mesh.fromVertex(seg.halfedges[i + 1]));
    }
    if (seg.closed) CHECK(mesh.toVertex(seg.halfedges.back()) == mesh.fromVertex(seg.halfedges.front()));
    total += seg.halfedges.size();
  }
  CHECK(total == f.numSharpEdges);
}

}  // namespace

TEST_CASE("open tetrahedron: one corner whose three segments end on the boundary") {
  // Three faces of a regular-ish tetrahedron around apex 3; the edges to the apex are interior
  // (dihedral ~109 degrees), the base triangle is the boundary and must never be sharp.
  std::vector<Vec3> p = {{1, 0, 0}, {-0.5, 0.866, 0}, {-0.5, -0.866, 0}, {0, 0, 1.2}};
  std::vector<Triangle> t = {{0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  SurfaceMesh mesh = SurfaceMesh::build(p, t, "tet");
  Features f = detectFeatures(mesh);
  CHECK(f.numSharpEdges == 3);
  REQUIRE(f.corners.size() == 1);
  CHECK(f.corners[0] == Vertex(3));
  CHECK(f.sharpValence == std::vector<uint8_t>{1, 1, 1, 3});
  CHECK(f.isCorner == std::vector<uint8_t>{0, 0, 0, 1});
  REQUIRE(f.segments.size() == 3);
  // Chains start at the lowest stopping vertex: 0, 1, 2 (each a boundary end) in that order.
  for (uint32_t i = 0; i < 3; ++i) {
    REQUIRE(f.segments[i].halfedges.size() == 1);
    CHECK(mesh.fromVertex(f.segments[i].halfedges[0]) == Vertex(i));
    CHECK(mesh.toVertex(f.segments[i].halfedges[0]) == Vertex(3));
    CHECK_FALSE(f.segments[i].closed);
  }
  checkChains(mesh, f);
  // A threshold above the dihedral angle leaves nothing sharp.
  Features none = detectFeatures(mesh, threshold(120.0));
  CHECK(none.numSharpEdges == 0);
  CHECK(none.segments.empty());
}

TEST_CASE("cube: 8 corners, 12 segments through valence-2 midpoints") {
  for (int s : {1, 2}) {
    CAPTURE(s);
    SurfaceMesh mesh = cube(s);
    Features f = detectFeatures(mesh);
    CHECK(f.numSharpEdges == size_t(12 * s));
    CHECK(f.corners.size() == 8);
    REQUIRE(f.segments.size() == 12);
    for (const SharpSegment& seg : f.segments) {
      CHECK_FALSE(seg.closed);
      CHECK(seg.halfedges.size() == size_t(s));
      CHECK(f.isCorner[mesh.fromVertex(seg.halfedges.front()).idx]);
      CHECK(f.isCorner[mesh.toVertex(seg.halfedges.back()).idx]);
    }
    for (Vertex c : f.corners) CHECK(f.sharpValence[c.idx] == 3);
    // Face diagonals and face-interior edges are flat.
    for (uint32_t e = 0; e < mesh.numEdges(); ++e)
      if (!f.isSharp(Edge(e))) CHECK(mesh.dihedralAngle(Edge(e)) < 1e-9);
    checkChains(mesh, f);
  }
}

TEST_CASE("bicone: a closed crease loop without corners") {
  // No vertex stops the chain, so it must be found by the closed-loop sweep, starting at the
  // lowest sharp edge, and come back to its first vertex.
  SurfaceMesh mesh = bicone();
  Features f = detectFeatures(mesh);
  CHECK(f.numSharpEdges == 12);
  CHECK(f.corners.empty());
  REQUIRE(f.segments.size() == 1);
  const SharpSegment& seg = f.segments[0];
  CHECK(seg.closed);
  REQUIRE(seg.halfedges.size() == 12);
  uint32_t lowest = kInvalid;
  for (uint32_t e = 0; e < mesh.numEdges(); ++e)
    if (f.isSharp(Edge(e)) && lowest == kInvalid) lowest = e;
  CHECK(SurfaceMesh::edge(seg.halfedges[0]).idx == lowest);
  for (Halfedge h : seg.halfedges) {
    CHECK(mesh.position(mesh.toVertex(h)).z == 0.0);
    CHECK(mesh.position(mesh.fromVertex(h)).z == 0.0);
  }
  for (uint32_t v = 0; v < 12; ++v) CHECK(f.sharpValence[v] == 2);
  CHECK(f.sharpValence[12] == 0);
  checkChains(mesh, f);
  // Between the two dihedral angles: still the loop; above both: nothing.
  CHECK(detectFeatures(mesh, threshold(100.0)).numSharpEdges == 12);
  CHECK(detectFeatures(mesh, threshold(130.0)).numSharpEdges == 0);
  CHECK(detectFeatures(mesh, threshold(10.0)).numSharpEdges == 36);
}

TEST_CASE("user edges: interior chain end, boundary edges ignored, bad pairs rejected") {
  SurfaceMesh mesh = flat3();
  // 4-5 ends at interior vertex 4 (sharp valence 1, a chain end) and boundary vertex 5; 0-1 is a
  // boundary edge and stays non-sharp.
  FeatureOptions opt;
  opt.userEdges = {{5, 4}, {0, 1}};
  Features f = detectFeatures(mesh, opt);
  CHECK(f.numSharpEdges == 1);
  CHECK(f.sharpValence[4] == 1);
  CHECK(f.sharpValence[0] == 0);
  REQUIRE(f.segments.size() == 1);
  REQUIRE(f.segments[0].halfedges.size() == 1);
  CHECK(mesh.fromVertex(f.segments[0].halfedges[0]) == Vertex(4));  // lowest stopping vertex
  CHECK(f.onFeature(Vertex(5)));
  CHECK_FALSE(f.onFeature(Vertex(3)));

  // The middle row 3-4-5 runs boundary to boundary through interior vertex 4: one segment.
  opt.userEdges = {{3, 4}, {4, 5}};
  f = detectFeatures(mesh, opt);
  REQUIRE(f.segments.size() == 1);
  REQUIRE(f.segments[0].halfedges.size() == 2);
  CHECK(mesh.fromVertex(f.segments[0].halfedges[0]) == Vertex(3));
  CHECK(mesh.toVertex(f.segments[0].halfedges[1]) == Vertex(5));
  checkChains(mesh, f);

  // A pair that is no edge (the grid's other diagonal 1-3 is not an edge) and out-of-range
  // indices are errors naming the pair.
  for (auto [pair, kind] : {std::pair{std::pair<uint32_t, uint32_t>{1, 3}, ErrorKind::InvalidArgument},
                            std::pair{std::pair<uint32_t, uint32_t>{2, 2}, ErrorKind::InvalidArgument},
                            std::pair{std::pair<uint32_t, uint32_t>{4, 9}, ErrorKind::IndexOutOfRange}}) {
    opt.userEdges = {{3, 4}, pair};
    try {
      detectFeatures(mesh, opt);
      FAIL("expected an error");
    } catch (const Error& e) {
      CHECK(e.kind() == kind);
      CHECK(std::string(e.what()).find("user edge 2 (" + std::to_string(pair.first) + " " +
                                       std::to_string(pair.second) + ")") != std::string::npos);
    }
  }
}

TEST_CASE("readEdgeList: pairs, comments, line-numbered errors") {
  std::string path = std::string(GIM_BINARY_DIR) + "/test_features_edges.txt";
  {
    std::ofstream out(path);
    out << "# sharp edges\n3 4\n\n  4\t5   # trailing comment\r\n";
  }
  auto edges = readEdgeList(path);
  CHECK(edges == std::vector<std::pair<uint32_t, uint32_t>>{{3, 4}, {4, 5}});

  for (const char* bad : {"1 2\n# ok\n3\n", "1 2\n\n-1 4\n", "1 2\n\n1 2 3\n", "1 2\n\n1 x\n", "1 2\n\n1 99999999999\n",
                          "1 2\n\n1.5 2\n"}) {
    CAPTURE(bad);
    {
      std::ofstream out(path);
      out << bad;
    }
    try {
      readEdgeList(path);
      FAIL("expected an error");
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::Parse);
      CHECK(std::string(e.what()).find(path + ": line 3:") == 0);
    }
  }
  std::remove(path.c_str());
  CHECK_THROWS_AS(readEdgeList(path), Error);
}
