#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>

#include "core/error.h"
#include "cut/cut.h"
#include "features/features.h"
#include "scenes/solids.h"
#include "shared_data.h"

using namespace gim;

namespace {

// The cube [0, s]^3 made of unit quads, each split in two.
SurfaceMesh cube(int s) {
  std::vector<Vec3> points;
  std::map<std::array<int, 3>, uint32_t> index;
  std::vector<Triangle> tris;
  auto v = [&](std::array<int, 3> c) {
    auto [it, fresh] = index.try_emplace(c, uint32_t(points.size()));
    if (fresh) points.push_back({double(c[0]), double(c[1]), double(c[2])});
    return it->second;
  };
  for (int k = 0; k < 3; ++k) {
    for (int side = 0; side < 2; ++side) {
      // Axes (k+1, k+2) are counter-clockwise seen from +e_k; swap them on the low side.
      const int a = side ? (k + 1) % 3 : (k + 2) % 3, b = side ? (k + 2) % 3 : (k + 1) % 3;
      for (int i = 0; i < s; ++i) {
        for (int j = 0; j < s; ++j) {
          std::array<int, 3> c00{}, c10{}, c11{}, c01{};
          for (auto* c : {&c00, &c10, &c11, &c01}) (*c)[k] = side * s;
          c00[a] = i, c00[b] = j;
          c10[a] = i + 1, c10[b] = j;
          c11[a] = i + 1, c11[b] = j + 1;
          c01[a] = i, c01[b] = j + 1;
          tris.push_back({v(c00), v(c10), v(c11)});
          tris.push_back({v(c00), v(c11), v(c01)});
        }
      }
    }
  }
  return SurfaceMesh::build(points, tris, "<cube>");
}

// An open cylinder (no caps): n points per ring, `rows` rows of quads; two boundary loops.
SurfaceMesh openCylinder(int n, int rows) {
  std::vector<Vec3> points;
  std::vector<Triangle> tris;
  for (int r = 0; r <= rows; ++r)
    for (int i = 0; i < n; ++i) {
      const double t = 2 * std::numbers::pi * i / n;
      points.push_back({std::cos(t), std::sin(t), double(r)});
    }
  for (int r = 0; r < rows; ++r)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = uint32_t(r * n + i), b = uint32_t(r * n + (i + 1) % n);
      tris.push_back({a, b, b + uint32_t(n)});
      tris.push_back({a, b + uint32_t(n), a + uint32_t(n)});
    }
  return SurfaceMesh::build(points, tris, "<cylinder>");
}

// A flat c x c grid over [0, c]^2: a disk.
SurfaceMesh flatDisk(int c) {
  std::vector<Vec3> points;
  std::vector<Triangle> tris;
  for (int y = 0; y <= c; ++y)
    for (int x = 0; x <= c; ++x) points.push_back({double(x), double(y), 0});
  for (int y = 0; y < c; ++y)
    for (int x = 0; x < c; ++x) {
      const uint32_t a = uint32_t(y * (c + 1) + x);
      tris.push_back({a, a + 1, a + uint32_t(c) + 2});
      tris.push_back({a, a + uint32_t(c) + 2, a + uint32_t(c) + 1});
    }
  return SurfaceMesh::build(points, tris, "<disk>");
}

// The c x 3 grid over [0, c] x [0, 3] without the cells (1, 1), (3, 1), ...: a plate with
// (c - 1) / 2 square holes, so (c + 1) / 2 boundary loops (c odd).
SurfaceMesh plateWithHoles(int c) {
  std::vector<Vec3> points;
  std::vector<Triangle> tris;
  for (int y = 0; y <= 3; ++y)
    for (int x = 0; x <= c; ++x) points.push_back({double(x), double(y), 0});
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < c; ++x) {
      if (y == 1 && x % 2 == 1) continue;
      const uint32_t a = uint32_t(y * (c + 1) + x);
      tris.push_back({a, a + 1, a + uint32_t(c) + 2});
      tris.push_back({a, a + uint32_t(c) + 2, a + uint32_t(c) + 1});
    }
  return SurfaceMesh::build(points, tris, "<plate>");
}

// The mesh without its first `n` faces.
SurfaceMesh withoutFaces(const SurfaceMesh& m, size_t n) {
  std::vector<Triangle> t = m.triangles();
  t.erase(t.begin(), t.begin() + long(n));
  return SurfaceMesh::build(m.positions(), t, "<punctured>");
}

double signedVolume(const SurfaceMesh& m) {
  double v = 0;
  for (uint32_t f = 0; f < m.numFaces(); ++f) {
    const auto t = m.vertices(Face(f));
    v += glm::dot(m.position(t[0]), glm::cross(m.position(t[1]), m.position(t[2]))) / 6.0;
  }
  return v;
}

// Area of the regular n-gon of circumradius r (the solids' round holes).
double ngonArea(double r, int n) { return 0.5 * n * r * r * std::sin(2 * std::numbers::pi / n); }

double minAngleDeg(const SurfaceMesh& m) {
  double least = 180;
  for (uint32_t f = 0; f < m.numFaces(); ++f) {
    const auto v = m.vertices(Face(f));
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = m.position(v[k]), u = glm::normalize(m.position(v[(k + 1) % 3]) - a),
                 w = glm::normalize(m.position(v[(k + 2) % 3]) - a);
      least = std::min(least, std::acos(std::clamp(glm::dot(u, w), -1.0, 1.0)) * 180 / std::numbers::pi);
    }
  }
  return least;
}

size_t countClosed(const Features& f) {
  size_t n = 0;
  for (const auto& s : f.segments) n += s.closed;
  return n;
}

struct CutStats {
  size_t cutEdges = 0, cutVertices = 0, sharpOnCut = 0, cornersOnCut = 0;
  long cycleRank() const { return long(cutEdges) - long(cutVertices) + 1; }
};

// Checks everything a cut must satisfy and returns its size.
CutStats checkCut(const SurfaceMesh& mesh, const Features& features, const CutGraph& graph, const CutMesh& cm) {
  CutStats s;
  std::vector<uint8_t> vertexOnCut(mesh.numVertices(), 0);
  size_t interiorCut = 0, inputBoundary = 0;
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    const bool boundary = mesh.isBoundary(Edge(e));
    inputBoundary += boundary;
    if (boundary) CHECK(graph.onCut[e] == 1);  // the input boundary belongs to the cut
    if (!graph.onCut[e]) continue;
    ++s.cutEdges;
    interiorCut += !boundary;
    s.sharpOnCut += features.isSharp(Edge(e));
    for (int i = 0; i < 2; ++i) vertexOnCut[mesh.toVertex(mesh.halfedge(Edge(e), i)).idx] = 1;
  }
  for (uint32_t v = 0; v < mesh.numVertices(); ++v) {
    s.cutVertices += vertexOnCut[v];
    s.cornersOnCut += vertexOnCut[v] && features.isCorner[v];
  }

  // The paths cover every cut edge once, each a chain between nodes.
  std::vector<uint8_t> isNode(mesh.numVertices(), 0), covered(mesh.numEdges(), 0);
  for (Vertex n : graph.nodes) isNode[n.idx] = 1;
  for (const auto& path : graph.paths) {
    REQUIRE(!path.empty());
    CHECK(isNode[mesh.fromVertex(path.front()).idx]);
    CHECK(isNode[mesh.toVertex(path.back()).idx]);
    for (size_t i = 0; i < path.size(); ++i) {
      CHECK(graph.onCut[SurfaceMesh::edge(path[i]).idx]);
      CHECK(covered[SurfaceMesh::edge(path[i]).idx] == 0);
      covered[SurfaceMesh::edge(path[i]).idx] = 1;
      if (i + 1 < path.size()) {
        CHECK(mesh.toVertex(path[i]) == mesh.fromVertex(path[i + 1]));
        CHECK(!isNode[mesh.toVertex(path[i]).idx]);
      }
    }
  }
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) CHECK(covered[e] == graph.onCut[e]);

  const SurfaceMesh& d = cm.disk;
  CHECK(d.numFaces() == mesh.numFaces());
  CHECK(d.boundaryLoops().size() == 1);
  CHECK(d.eulerCharacteristic() == 1);
  REQUIRE(cm.original.size() == d.numVertices());
  REQUIRE(cm.mate.size() == d.numHalfedges());
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) {  // same faces, same corners, same orientation
    const auto a = mesh.vertices(Face(f)), b = d.vertices(Face(f));
    for (int k = 0; k < 3; ++k) CHECK(cm.original[b[k].idx] == a[k].idx);
  }
  size_t boundaryHalfedges = 0;
  for (uint32_t h = 0; h < d.numHalfedges(); ++h) {
    if (!d.isBoundary(Halfedge(h))) {
      CHECK(cm.mate[h] == kInvalid);
      continue;
    }
    ++boundaryHalfedges;
    const Vertex from(cm.original[d.fromVertex(Halfedge(h)).idx]), to(cm.original[d.toVertex(Halfedge(h)).idx]);
    const Halfedge in = mesh.findHalfedge(from, to);
    REQUIRE(in.valid());
    const Edge e = SurfaceMesh::edge(in);
    CHECK(graph.onCut[e.idx]);
    if (mesh.isBoundary(e)) {
      CHECK(cm.mate[h] == kInvalid);
      continue;
    }
    REQUIRE(cm.mate[h] != kInvalid);
    const Halfedge m(cm.mate[h]);
    CHECK(d.isBoundary(m));
    CHECK(cm.mate[m.idx] == h);
    CHECK(cm.original[d.fromVertex(m).idx] == to.idx);
    CHECK(cm.original[d.toVertex(m).idx] == from.idx);
  }
  CHECK(boundaryHalfedges == 2 * interiorCut + inputBoundary);
  return s;
}

CutStats cutAndCheck(const SurfaceMesh& mesh, CutGraph* out = nullptr) {
  const Features f = detectFeatures(mesh);
  CutGraph g = computeCut(mesh, f);
  const CutMesh cm = cutAlong(mesh, g);
  const CutStats s = checkCut(mesh, f, g, cm);
  if (out) *out = std::move(g);
  return s;
}

// Minimal readers for the sample models: OFF and OBJ polygons, fan-triangulated.
SurfaceMesh readModel(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in);
  std::vector<Vec3> points;
  std::vector<Triangle> tris;
  auto addPolygon = [&](const std::vector<uint32_t>& poly) {
    for (size_t i = 2; i < poly.size(); ++i) tris.push_back({poly[0], poly[i - 1], poly[i]});
  };
  if (path.ends_with(".off")) {
    std::string header;
    size_t nv = 0, nf = 0, ne = 0;
    in >> header >> nv >> nf >> ne;
    points.resize(nv);
    for (auto& p : points) in >> p.x >> p.y >> p.z;
    for (size_t f = 0; f < nf; ++f) {
      size_t k = 0;
      in >> k;
      std::vector<uint32_t> poly(k);
      for (auto& i : poly) in >> i;
      addPolygon(poly);
    }
  } else {
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::string tag;
      ls >> tag;
      if (tag == "v") {
        Vec3 p;
        ls >> p.x >> p.y >> p.z;
        points.push_back(p);
      } else if (tag == "f") {
        std::vector<uint32_t> poly;
        for (std::string tok; ls >> tok;) poly.push_back(uint32_t(std::stoul(tok.substr(0, tok.find('/')))) - 1);
        addPolygon(poly);
      }
    }
  }
  REQUIRE(!in.bad());
  return SurfaceMesh::build(points, tris, path);
}

}  // namespace

TEST_CASE("square torus: closed genus-1 solid with 8 corners and 14 segments") {
  for (int segments : {16, 32}) {
    const SurfaceMesh m = scenes::squareTorus(segments);
    CAPTURE(segments);
    CHECK(m.boundaryLoops().empty());
    CHECK(m.numComponents() == 1);
    CHECK(m.eulerCharacteristic() == 0);  // genus 1
    // The cube minus a prism over the hole's regular polygon, height 2.
    CHECK(signedVolume(m) == doctest::Approx(8.0 - 2.0 * ngonArea(0.5, segments)).epsilon(1e-12));
    const Features f = detectFeatures(m);
    CHECK(f.corners.size() == 8);
    for (Vertex c : f.corners) {
      const Vec3& p = m.position(c);
      CHECK((std::abs(p.x) == 1 && std::abs(p.y) == 1 && std::abs(p.z) == 1));
    }
    CHECK(f.segments.size() == 14);
    CHECK(countClosed(f) == 2);  // the hole rims
    CHECK(minAngleDeg(m) > 20.0);  // rings around the hole keep cells about square
    // Every face faces away from the solid: planar faces along their axis, hole facets inwards.
    for (uint32_t fi = 0; fi < m.numFaces(); ++fi) {
      const auto t = m.vertices(Face(fi));
      const Vec3 c = (m.position(t[0]) + m.position(t[1]) + m.position(t[2])) / 3.0, n = m.faceNormal(Face(fi));
      bool planar = false;
      for (int k = 0; k < 3; ++k) {
        if (std::abs(std::abs(c[k]) - 1.0) < 1e-12) {
          planar = true;
          Vec3 expect(0);
          expect[k] = c[k] > 0 ? 1 : -1;
          CHECK(glm::length(n - expect) < 1e-9);
        }
      }
      if (!planar) {
        CHECK(glm::dot(n, Vec3(c.x, c.y, 0)) < 0);
        CHECK(std::abs(n.z) < 1e-9);
      }
    }
  }
}

TEST_CASE("pipe hole: closed genus-1 solid with 8 corners, 12 cube edges and 6 round rims") {
  for (int segments : {16, 24}) {
    const SurfaceMesh m = scenes::pipeHole(segments);
    CAPTURE(segments);
    CHECK(m.boundaryLoops().empty());
    CHECK(m.numComponents() == 1);
    CHECK(m.eulerCharacteristic() == 0);  // the x-hole goes through, the z-hole is blind
    // cube + boss (0.8 high) - blind hole (1.8 - 0.2 deep) - x-hole (2 long).
    const double volume =
        8.0 + 0.8 * ngonArea(0.5, segments) - 1.6 * ngonArea(0.25, segments) - 2.0 * ngonArea(0.3, segments);
    CHECK(signedVolume(m) == doctest::Approx(volume).epsilon(1e-12));
    const Features f = detectFeatures(m);
    CHECK(f.corners.size() == 8);
    CHECK(f.segments.size() == 18);
    CHECK(countClosed(f) == 6);
    // The x-hole is off-centre on its faces: rings are squeezed below it (min angle ~17 degrees).
    CHECK(minAngleDeg(m) > 15.0);
  }
}

TEST_CASE("holed slab: genus = number of holes") {
  for (int holes : {0, 1, 3}) {
    const SurfaceMesh m = scenes::holedSlab(holes);
    CAPTURE(holes);
    CHECK(m.boundaryLoops().empty());
    CHECK(m.eulerCharacteristic() == 2 - 2 * holes);
    CHECK(signedVolume(m) == doctest::Approx(3.0 * (2 * holes + 1) - holes));
  }
}

TEST_CASE("perforated plate: genus = holes, the volume of the plate less its polygonal holes") {
  for (auto [columns, rows, segments] : {std::array{1, 1, 8}, std::array{2, 3, 16}, std::array{6, 4, 48}}) {
    const SurfaceMesh m = scenes::perforatedPlate(columns, rows, segments);
    CAPTURE(columns * rows);
    CHECK(m.boundaryLoops().empty());
    const int holes = columns * rows - 1;
    CHECK(m.eulerCharacteristic() == 2 - 2 * holes);
    const double polygon = 0.5 * segments * 0.3 * 0.3 * std::sin(2 * std::numbers::pi / segments);
    CHECK(signedVolume(m) == doctest::Approx(0.4 * (columns * rows - holes * polygon)).epsilon(1e-12));
  }
}

TEST_CASE("solids: invalid tessellation parameters") {
  CHECK_THROWS_AS(scenes::squareTorus(7), Error);
  try {
    scenes::pipeHole(5000);
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Resource);
  }
  try {
    scenes::holedSlab(-1);
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidArgument);
  }
  CHECK_THROWS_AS(scenes::perforatedPlate(2, 2, 10), Error);  // not a multiple of 4
  CHECK_THROWS_AS(scenes::perforatedPlate(0, 2, 16), Error);
}

TEST_CASE("cut: tetrahedron gets a two-edge cut") {
  // Every pair of vertices is an edge, so the far-apart path is one edge; a lone cut edge cannot
  // be opened, so it is extended by one edge: the disk has 4 + 1 vertices, 6 + 2 edges.
  const SurfaceMesh m = scenes::tetrahedron();
  CutGraph g;
  const CutStats s = cutAndCheck(m, &g);
  CHECK(s.cutEdges == 2);
  CHECK(s.cycleRank() == 0);
  REQUIRE(g.paths.size() == 1);
  CHECK(g.paths[0].size() == 2);
  CHECK(g.nodes.size() == 2);
  const CutMesh cm = cutAlong(m, g);
  CHECK(cm.disk.numVertices() == 5);
  CHECK(cm.disk.numEdges() == 8);
  CHECK(cm.disk.boundaryLoops()[0].size() == 4);
}

TEST_CASE("cut: genus 0 cube cut avoids its sharp edges and corners") {
  for (int s : {1, 3}) {
    CAPTURE(s);
    const SurfaceMesh m = cube(s);
    const CutStats st = cutAndCheck(m);
    CHECK(st.cycleRank() == 0);  // a tree: here a single path
    CHECK(st.cutEdges >= 2);
    if (s == 3) {  // face centres exist: the path runs between them, crossing edges at non-corners
      CHECK(st.sharpOnCut == 0);
      CHECK(st.cornersOnCut == 0);
    }
  }
}

TEST_CASE("cut: square torus leaves 2 loops and no sharp edge on the cut") {
  const SurfaceMesh m = scenes::squareTorus(16);
  const Features f = detectFeatures(m);
  const CutGraph g = computeCut(m, f);
  const CutStats s = checkCut(m, f, g, cutAlong(m, g));
  CHECK(s.cycleRank() == 2);
  double length = 0;
  for (uint32_t e = 0; e < m.numEdges(); ++e)
    if (g.onCut[e]) length += m.edgeLength(Edge(e));
  MESSAGE("square torus: " << s.cutEdges << " cut edges, length " << length << ", " << s.sharpOnCut << " sharp, "
                           << s.cornersOnCut << " corners on the cut");
  CHECK(s.sharpOnCut == 0);
  CHECK(s.cornersOnCut == 0);
  // The shortest pair of loops: a ring of the hole's wall (3.1) and a loop through the hole and
  // back over the outside (2 + 0.5 + 2 + 0.5 = 5): about 8. The tree's raw loops are about 17 long;
  // straightening (paths kept in a class that still opens a disk) must get well below that.
  CHECK(length < 12.0);
}

TEST_CASE("cut: genus 3 slab and pipe hole") {
  // Every vertex of the slab touches a sharp edge (its faces are unit quads): the cut cannot
  // avoid feature vertices, only sharp edges where it can.
  const CutStats slab = cutAndCheck(scenes::holedSlab(3));
  CHECK(slab.cycleRank() == 6);
  MESSAGE("holed slab: " << slab.cutEdges << " cut edges, " << slab.sharpOnCut << " sharp, " << slab.cornersOnCut
                         << " corners on the cut");
  const CutStats s = cutAndCheck(scenes::pipeHole(16));
  CHECK(s.cycleRank() == 2);
  CHECK(s.sharpOnCut == 0);
  MESSAGE("pipe hole: " << s.cutEdges << " cut edges, " << s.sharpOnCut << " sharp, " << s.cornersOnCut
                        << " corners on the cut");
}

TEST_CASE("cut: open cylinder joins its two boundary loops") {
  // Two boundary loops of 8 edges, joined by one path: cycle rank 2 (2g + b with g = 0, b = 2).
  const SurfaceMesh m = openCylinder(8, 3);
  CutGraph g;
  const CutStats s = cutAndCheck(m, &g);
  CHECK(s.cycleRank() == 2);
  CHECK(g.nodes.size() == 2);  // where the joining path meets each loop
  CHECK(g.paths.size() == 3);
  CHECK(s.cutEdges == 16 + 3);  // the joining path is straightened to 3 edges (one per row)
}

TEST_CASE("cut: assorted closed and open meshes open into disks") {
  // The cut graph's cycle rank is 2g + b = 2 - chi in every case: open genus 0 with several
  // loops, open genus 1 (a punctured torus), and solids at several tessellations.
  std::vector<std::pair<std::string, SurfaceMesh>> meshes;
  meshes.emplace_back("plate with 3 holes", plateWithHoles(7));
  meshes.emplace_back("punctured square torus", withoutFaces(scenes::squareTorus(16), 1));
  meshes.emplace_back("square torus with a hole of 3 faces", withoutFaces(scenes::squareTorus(8), 3));
  meshes.emplace_back("punctured holed slab", withoutFaces(scenes::holedSlab(2), 2));
  for (int n : {8, 12, 20}) meshes.emplace_back("square torus " + std::to_string(n), scenes::squareTorus(n));
  for (int n : {8, 20}) meshes.emplace_back("pipe hole " + std::to_string(n), scenes::pipeHole(n));
  for (int h = 1; h <= 5; ++h) meshes.emplace_back("holed slab " + std::to_string(h), scenes::holedSlab(h));
  meshes.emplace_back("cylinder", openCylinder(5, 1));
  meshes.emplace_back("cube 2", cube(2));
  for (const auto& [name, m] : meshes) {
    CAPTURE(name);
    CHECK(cutAndCheck(m).cycleRank() == 2 - m.eulerCharacteristic());
  }
  CHECK(plateWithHoles(7).boundaryLoops().size() == 4);
}

TEST_CASE("cut: a disk is left as it is") {
  const SurfaceMesh m = flatDisk(4);
  CutGraph g;
  cutAndCheck(m, &g);
  for (uint32_t e = 0; e < m.numEdges(); ++e) CHECK(g.onCut[e] == m.isBoundary(Edge(e)));
  REQUIRE(g.paths.size() == 1);  // the boundary, from its lowest vertex, along boundary half-edges
  CHECK(g.paths[0].size() == 16);
  CHECK(g.nodes == std::vector<Vertex>{Vertex(0)});
  for (Halfedge h : g.paths[0]) CHECK(m.isBoundary(h));
  const CutMesh cm = cutAlong(m, g);
  CHECK(cm.disk.numVertices() == m.numVertices());
  for (uint32_t v = 0; v < cm.original.size(); ++v) CHECK(cm.original[v] == v);
  for (uint32_t h : cm.mate) CHECK(h == kInvalid);
}

TEST_CASE("cut: deterministic") {
  const SurfaceMesh m = scenes::pipeHole(16);
  const Features f = detectFeatures(m);
  const CutGraph a = computeCut(m, f), b = computeCut(m, f);
  CHECK(a.onCut == b.onCut);
  CHECK(a.nodes == b.nodes);
  CHECK(a.paths == b.paths);
}

TEST_CASE("cut: errors") {
  // Two disjoint tetrahedra.
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {5, 0, 0}, {6, 0, 0}, {5, 1, 0}, {5, 0, 1}};
  std::vector<Triangle> t = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}, {4, 6, 5}, {4, 5, 7}, {4, 7, 6}, {5, 6, 7}};
  const SurfaceMesh two = SurfaceMesh::build(p, t);
  try {
    computeCut(two, detectFeatures(two));
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Topology);
    CHECK(std::string(e.what()) == "mesh has 2 connected components; multi-chart baking is not supported yet");
  }

  const SurfaceMesh tet = scenes::tetrahedron();
  CHECK_THROWS_AS(computeCut(tet, detectFeatures(cube(1))), Error);  // features of another mesh
  CutOptions bad;
  bad.sharpEdgeCost = -1;
  CHECK_THROWS_AS(computeCut(tet, detectFeatures(tet), bad), Error);

  CutGraph g;
  g.onCut.assign(tet.numEdges(), 0);
  try {  // no cut: the closed surface does not open
    cutAlong(tet, g);
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Topology);
  }
  g.onCut[0] = 1;  // one lone edge would be a two-edge boundary, which is not a triangle mesh
  const CutTopology lone = cutTopology(tet, g.onCut);
  CHECK(lone.loneEdge);
  CHECK(lone.boundaryLoops == 1);
  CHECK(!lone.isDisk());
  CHECK_THROWS_AS(cutAlong(tet, g), Error);
  g.onCut.pop_back();
  try {
    cutAlong(tet, g);
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidArgument);
  }
}

TEST_CASE("cut: sample models (skipped without ../shared/data)" *
          doctest::skip(!std::filesystem::exists(sharedModels() / "fandisk.off"))) {
  const std::filesystem::path dir = sharedModels();
  const std::pair<const char*, int> models[] = {{"fandisk.off", 0}, {"block.off", 3}, {"trimesh_round.obj", 1}};
  for (auto [name, genus] : models) {
    const std::filesystem::path path = dir / name;
    CAPTURE(std::string(name));
    REQUIRE(std::filesystem::exists(path));
    const SurfaceMesh m = readModel(path.string());
    CHECK(m.boundaryLoops().empty());
    CHECK(m.eulerCharacteristic() == 2 - 2 * genus);
    const CutStats s = cutAndCheck(m);
    CHECK(s.cycleRank() == 2 * genus);
    MESSAGE(std::string(name) << ": " << m.numFaces() << " faces, genus " << genus << ": " << s.cutEdges << " cut edges, "
                 << s.sharpOnCut << " sharp edges and " << s.cornersOnCut << " corners on the cut");
  }
}

TEST_CASE("cut augmentation: a slit from an off-cut vertex to the cut keeps a disk") {
  // Square torus: the cut is two loops meeting at one node. The augmenting path is a tree branch
  // hanging off the cut, so the cut mesh stays one disk (Euler characteristic 1), the cycle rank
  // stays 2, the start becomes a valence-1 node and the junction a node of valence >= 3.
  const SurfaceMesh m = scenes::squareTorus(16);
  const Features f = detectFeatures(m);
  const CutGraph before = computeCut(m, f);
  std::vector<uint32_t> valence(m.numVertices(), 0);
  for (uint32_t e = 0; e < m.numEdges(); ++e)
    if (before.onCut[e])
      for (int i = 0; i < 2; ++i) ++valence[m.toVertex(m.halfedge(Edge(e), i)).idx];
  // The off-cut vertex farthest (in 3D) from every cut vertex: a path of several edges.
  Vertex from;
  double best = -1;
  for (uint32_t v = 0; v < m.numVertices(); ++v) {
    if (valence[v]) continue;
    double nearest = 1e300;
    for (uint32_t w = 0; w < m.numVertices(); ++w)
      if (valence[w]) nearest = std::min(nearest, glm::distance(m.position(Vertex(v)), m.position(Vertex(w))));
    if (nearest > best) best = nearest, from = Vertex(v);
  }
  REQUIRE(from.valid());

  CutGraph g = before;
  REQUIRE(augmentCut(m, f, g, from));
  std::vector<uint32_t> after(m.numVertices(), 0);
  size_t added = 0;
  for (uint32_t e = 0; e < m.numEdges(); ++e) {
    CHECK(g.onCut[e] >= before.onCut[e]);  // nothing removed
    if (!g.onCut[e]) continue;
    added += !before.onCut[e];
    for (int i = 0; i < 2; ++i) ++after[m.toVertex(m.halfedge(Edge(e), i)).idx];
  }
  CHECK(added >= 2);
  CHECK(after[from.idx] == 1);
  // The added edges form one simple path: every new vertex but `from` has valence 2, and exactly
  // one old cut vertex gained one edge (the junction).
  size_t junctions = 0;
  for (uint32_t v = 0; v < m.numVertices(); ++v) {
    if (valence[v] == 0 && after[v] > 0 && v != from.idx) CHECK(after[v] == 2);
    if (valence[v] > 0 && after[v] != valence[v]) {
      ++junctions;
      CHECK(after[v] == valence[v] + 1);
    }
  }
  CHECK(junctions == 1);
  CHECK(std::find(g.nodes.begin(), g.nodes.end(), from) != g.nodes.end());
  CHECK(g.paths.size() == before.paths.size() + 2);  // the branch, and the old path split at the junction
  const CutStats s = checkCut(m, f, g, cutAlong(m, g));
  CHECK(s.cycleRank() == 2);
  CHECK(cutTopology(m, g.onCut).isDisk());

  // Deterministic; a vertex already on the cut is refused and leaves the cut as it was.
  CutGraph again = before;
  REQUIRE(augmentCut(m, f, again, from));
  CHECK(again.onCut == g.onCut);
  CutGraph same = g;
  CHECK_FALSE(augmentCut(m, f, same, from));
  CHECK(same.onCut == g.onCut);
  CHECK_THROWS_AS(augmentCut(m, f, same, Vertex(uint32_t(m.numVertices()))), Error);
}
