#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "mesh/mesh.h"

using namespace gim;

namespace {

// Two triangles forming the unit square in z = 0: the smallest disk with an interior edge.
SurfaceMesh square() {
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  std::vector<Triangle> t = {{0, 1, 2}, {0, 2, 3}};
  return SurfaceMesh::build(p, t, "square");
}

SurfaceMesh tetrahedron() {
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  std::vector<Triangle> t = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  return SurfaceMesh::build(p, t, "tet");
}

ErrorKind kindOf(std::vector<Vec3> p, std::vector<Triangle> t, std::string* message = nullptr) {
  try {
    SurfaceMesh::build(std::move(p), t, "bad.obj");
  } catch (const Error& e) {
    if (message) *message = e.what();
    return e.kind();
  }
  FAIL("expected gim::Error");
  return ErrorKind::Io;
}

}  // namespace

TEST_CASE("square: counts, boundary loop, rotation order") {
  const SurfaceMesh m = square();
  CHECK(m.numVertices() == 4);
  CHECK(m.numFaces() == 2);
  CHECK(m.numEdges() == 5);
  CHECK(m.eulerCharacteristic() == 1);
  CHECK(m.numComponents() == 1);
  const auto loops = m.boundaryLoops();
  REQUIRE(loops.size() == 1);
  CHECK(loops[0].size() == 4);
  for (Vertex v : {Vertex(0), Vertex(1), Vertex(2), Vertex(3)}) {
    CHECK(m.isBoundary(v));
    CHECK(m.isBoundary(m.halfedge(v)));  // a boundary vertex starts at its boundary half-edge
  }
  // Vertex 0 has neighbours 1, 2, 3 counter-clockwise. Its boundary half-edge is 0->3 (the
  // faceless sector lies between 3 and 1), so rotation from it visits 1, then 2, then 3 again.
  Halfedge h = m.halfedge(Vertex(0));
  CHECK(m.toVertex(h) == Vertex(3));
  h = m.nextAroundVertex(h);
  CHECK(m.toVertex(h) == Vertex(1));
  h = m.nextAroundVertex(h);
  CHECK(m.toVertex(h) == Vertex(2));
  h = m.nextAroundVertex(h);
  CHECK(h == m.halfedge(Vertex(0)));
  CHECK(m.valence(Vertex(0)) == 3);
  // outgoing(v) is the same rotation, each half-edge once.
  std::vector<uint32_t> ring;
  for (const Halfedge g : m.outgoing(Vertex(0))) ring.push_back(m.toVertex(g).idx);
  CHECK(ring == std::vector<uint32_t>{3, 1, 2});
  const auto v = m.vertices(Face(1));
  CHECK(v[0] == Vertex(0));
  CHECK(v[1] == Vertex(2));
  CHECK(v[2] == Vertex(3));
  CHECK(m.faceNormal(Face(0)).z == doctest::Approx(1.0));
  CHECK(m.dihedralAngle(m.edge(m.findHalfedge(Vertex(0), Vertex(2)))) == doctest::Approx(0.0));
  CHECK(m.faceArea(Face(0)) == doctest::Approx(0.5));
}

TEST_CASE("tetrahedron: closed, dihedral angles, vertex normal") {
  const SurfaceMesh m = tetrahedron();
  CHECK(m.boundaryLoops().empty());
  CHECK(m.eulerCharacteristic() == 2);
  // Edge (0,1) between the faces z = 0 (normal -z) and y = 0 (normal -y): dihedral 90 degrees.
  const Edge e = m.edge(m.findHalfedge(Vertex(0), Vertex(1)));
  CHECK(m.dihedralAngle(e) == doctest::Approx(std::numbers::pi / 2));
  const Vec3 n = m.vertexNormal(Vertex(0));
  CHECK(n.x == doctest::Approx(-1 / std::sqrt(3.0)));
  CHECK(n.y == doctest::Approx(-1 / std::sqrt(3.0)));
  for (uint32_t h = 0; h < m.numHalfedges(); ++h) {
    const Halfedge he(h);
    CHECK(m.next(m.prev(he)) == he);
    CHECK(m.fromVertex(m.next(he)) == m.toVertex(he));
  }
}

TEST_CASE("unreferenced vertices are dropped, source indices kept") {
  std::vector<Vec3> p = {{9, 9, 9}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  std::vector<Triangle> t = {{1, 2, 3}};
  const SurfaceMesh m = SurfaceMesh::build(p, t);
  CHECK(m.numVertices() == 3);
  CHECK(m.sourceIndex(Vertex(0)) == 1);
}

TEST_CASE("validation: each bad input gets its own error kind and names where") {
  std::string msg;
  CHECK(kindOf({}, {}, &msg) == ErrorKind::EmptyMesh);
  CHECK(msg == "bad.obj: empty mesh (no faces)");
  CHECK(kindOf({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 7}}, &msg) == ErrorKind::IndexOutOfRange);
  CHECK(msg == "bad.obj: face 0: vertex index 7 out of range (3 vertices)");
  CHECK(kindOf({{0, 0, 0}, {NAN, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}, &msg) == ErrorKind::NonFinite);
  CHECK(msg.find("vertex 1") != std::string::npos);
  CHECK(kindOf({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1, 2}}, &msg) == ErrorKind::DegenerateFace);
  CHECK(msg.find("face 0") != std::string::npos);
  CHECK(kindOf({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 1}}) == ErrorKind::DegenerateFace);
  // Three faces on the edge (0,1).
  CHECK(kindOf({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}}, {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}}, &msg) ==
        ErrorKind::NonManifoldEdge);
  CHECK(msg.find("face 2") != std::string::npos);
  // Second face uses edge 0->1 in the same direction.
  CHECK(kindOf({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}}, {{0, 1, 2}, {0, 1, 3}}, &msg) ==
        ErrorKind::InconsistentOrientation);
  CHECK(msg.find("face 1") != std::string::npos);
  // Bow tie: two triangles touching at vertex 0 only.
  CHECK(kindOf({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}}, {{0, 1, 2}, {0, 3, 4}}, &msg) ==
        ErrorKind::NonManifoldVertex);
  CHECK(msg.find("vertex 0") != std::string::npos);
}

TEST_CASE("non-manifold vertex between two closed fans (double cone)") {
  // Two tetrahedra sharing only vertex 0: every edge is manifold, vertex 0 has two fans.
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
  std::vector<Triangle> t = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2},
                             {0, 5, 4}, {0, 4, 6}, {4, 5, 6}, {0, 6, 5}};
  CHECK(kindOf(p, t) == ErrorKind::NonManifoldVertex);
}

TEST_CASE("flatNormal: a plane by its vertices' distance, slivers and few digits allowed") {
  // A 4 x 4 grid of unit squares on z = 0, counter-clockwise from +z.
  const auto grid = [](auto&& height) {
    std::vector<Vec3> p;
    std::vector<Triangle> t;
    for (int y = 0; y <= 4; ++y)
      for (int x = 0; x <= 4; ++x) p.push_back({double(x), double(y), height(x, y)});
    for (uint32_t y = 0; y < 4; ++y)
      for (uint32_t x = 0; x < 4; ++x) {
        const uint32_t a = y * 5 + x;
        t.push_back({a, a + 1, a + 6});
        t.push_back({a, a + 6, a + 5});
      }
    return std::pair(p, t);
  };
  auto [p, t] = grid([](int, int) { return 0.0; });
  CHECK(SurfaceMesh::build(p, t, "flat").flatNormal() == Vec3(0, 0, 1));
  // Heights off by up to 2e-4 (written with 4 digits), and a sliver on the border edge
  // (2,0)-(3,0) standing up on it: its normal is horizontal, its vertices are on the plane.
  auto [q, u] = grid([](int x, int y) { return ((x * 7 + y * 3) % 5 - 2) * 1e-4; });
  q.push_back({2.5, 0.0, 1e-4});
  u.push_back({3, 2, 25});
  const SurfaceMesh noisy = SurfaceMesh::build(q, u, "noisy");
  REQUIRE(noisy.faceNormal(Face(32)).y == doctest::Approx(1.0).epsilon(1e-3));
  const Vec3 n = noisy.flatNormal();
  CHECK(n.z == doctest::Approx(1.0).epsilon(1e-6));
  // A bend of 0.1 in 5.7 (a dihedral angle of a few degrees) is not flat.
  auto [r, w] = grid([](int x, int) { return x == 4 ? 0.1 : 0.0; });
  CHECK(SurfaceMesh::build(r, w, "bent").flatNormal() == Vec3(0));
}
