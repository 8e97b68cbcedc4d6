#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "features/features.h"
#include "scenes/scenes.h"

using namespace gim;

namespace {

bool onSquareBorder(Vec2 p) { return p.x == 0.0 || p.x == 1.0 || p.y == 0.0 || p.y == 1.0; }

}  // namespace

TEST_CASE("figure4Patch: one disk, one corner at the apex, four ridges to the border") {
  for (int s : {1, 2, 3}) {
    CAPTURE(s);
    SurfaceMesh mesh = scenes::figure4Patch(s);
    CHECK(mesh.numFaces() == size_t(8 * s * s));
    CHECK(mesh.eulerCharacteristic() == 1);
    CHECK(mesh.boundaryLoops().size() == 1);
    CHECK(mesh.numComponents() == 1);
    for (uint32_t f = 0; f < mesh.numFaces(); ++f) CHECK(mesh.faceNormal(Face(f)).z > 0.0);

    Features features = detectFeatures(mesh);
    REQUIRE(features.corners.size() == 1);
    CHECK(features.corners[0] == Vertex(0));
    CHECK(mesh.position(Vertex(0)) == Vec3(0.42, 0.57, 0.5));
    REQUIRE(features.segments.size() == 4);
    CHECK(features.numSharpEdges == size_t(4 * s));
    for (const SharpSegment& seg : features.segments) {
      CHECK_FALSE(seg.closed);
      REQUIRE(seg.halfedges.size() == size_t(s));
      CHECK(mesh.fromVertex(seg.halfedges.front()) == Vertex(0));
      Vertex end = mesh.toVertex(seg.halfedges.back());
      CHECK(mesh.isBoundary(end));
      CHECK(mesh.position(end).z == 0.0);
    }
    // Ridges are clearly sharp, every other interior edge lies inside a planar facet.
    for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
      if (mesh.isBoundary(Edge(e))) continue;
      if (features.isSharp(Edge(e))) CHECK(mesh.dihedralAngle(Edge(e)) > 50.0 * std::numbers::pi / 180.0);
      else CHECK(mesh.dihedralAngle(Edge(e)) < 1e-6);
    }
  }
}

TEST_CASE("figure4Patch(1): the documented vertex layout") {
  SurfaceMesh mesh = scenes::figure4Patch(1);
  REQUIRE(mesh.numVertices() == 9);
  const Vec2 expected[9] = {{0.42, 0.57}, {0.16, 0.0}, {1, 0},    {1, 0.65}, {1, 1},
                            {0.89, 1},    {0, 1},      {0, 0.35}, {0, 0}};
  std::vector<Vec2> uv = scenes::projectionUv(mesh);
  for (uint32_t v = 0; v < 9; ++v) {
    CAPTURE(v);
    CHECK(uv[v] == expected[v]);
    CHECK(mesh.isBoundary(Vertex(v)) == (v != 0));
    if (v > 0) CHECK(onSquareBorder(uv[v]));
  }
  // Ridge ends at z = 0, square corners below.
  for (uint32_t v : {1u, 3u, 5u, 7u}) CHECK(mesh.position(Vertex(v)).z == 0.0);
  for (uint32_t v : {2u, 4u, 6u, 8u}) CHECK(mesh.position(Vertex(v)).z < 0.0);
}

TEST_CASE("openBox: a disk with 4 corners and 8 segments") {
  for (int s : {1, 4}) {
    CAPTURE(s);
    SurfaceMesh mesh = scenes::openBox(s);
    CHECK(mesh.numVertices() == size_t(6 * s * s + 2 - (s - 1) * (s - 1)));
    CHECK(mesh.numFaces() == size_t(10 * s * s));
    CHECK(mesh.eulerCharacteristic() == 1);
    auto loops = mesh.boundaryLoops();
    REQUIRE(loops.size() == 1);
    CHECK(loops[0].size() == size_t(4 * s));
    for (uint32_t f = 0; f < mesh.numFaces(); ++f) {  // outward: away from the cube's centre
      auto v = mesh.vertices(Face(f));
      Vec3 centroid = (mesh.position(v[0]) + mesh.position(v[1]) + mesh.position(v[2])) / 3.0;
      CHECK(glm::dot(mesh.faceNormal(Face(f)), centroid - Vec3(0.5)) > 0.0);
    }
    Features features = detectFeatures(mesh);
    REQUIRE(features.corners.size() == 4);
    for (Vertex c : features.corners) CHECK(mesh.position(c).z == 1.0);
    CHECK(features.segments.size() == 8);
    CHECK(features.numSharpEdges == size_t(8 * s));
    size_t toBoundary = 0;
    for (const SharpSegment& seg : features.segments) {
      CHECK_FALSE(seg.closed);
      CHECK(seg.halfedges.size() == size_t(s));
      if (mesh.isBoundary(mesh.toVertex(seg.halfedges.back())) || mesh.isBoundary(mesh.fromVertex(seg.halfedges.front())))
        ++toBoundary;
    }
    CHECK(toBoundary == 4);
  }
}

TEST_CASE("flatGrid: regular layout, nothing sharp") {
  SurfaceMesh mesh = scenes::flatGrid(3);
  CHECK(mesh.numVertices() == 16);
  CHECK(mesh.numFaces() == 18);
  CHECK(mesh.eulerCharacteristic() == 1);
  CHECK(mesh.boundaryLoops().size() == 1);
  CHECK(mesh.position(Vertex(1 * 4 + 2)) == Vec3(2.0 / 3.0, 1.0 / 3.0, 0.0));
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) CHECK(mesh.faceNormal(Face(f)).z > 0.0);
  Features features = detectFeatures(mesh);
  CHECK(features.numSharpEdges == 0);
  CHECK(features.segments.empty());
  CHECK(features.corners.empty());
}

TEST_CASE("generators reject bad counts") {
  CHECK_THROWS_AS(scenes::figure4Patch(0), Error);
  CHECK_THROWS_AS(scenes::openBox(-1), Error);
  CHECK_THROWS_AS(scenes::flatGrid(0), Error);
  try {
    scenes::flatGrid(1 << 20);
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Resource);
  }
}
