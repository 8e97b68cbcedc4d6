#include <doctest/doctest.h>

#include "core/error.h"
#include "gim_conventions.h"
#include "remesh/remesh.h"
#include "sample/sample.h"
#include "scenes/scenes.h"
#include "snap/snap.h"

using namespace gim;

namespace {

// A flat w x h image on the unit square, all normals +z, every quad split A-C.
GeometryImage flatImage(int w, int h) {
  GeometryImage img;
  img.width = w;
  img.height = h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      img.position.push_back(glm::vec3(float(x) / float(w - 1), float(y) / float(h - 1), 0.0f));
      img.uv.push_back(glm::vec2(img.position.back()));
    }
  img.normal.assign(img.pixels() * 8, glm::vec3(0, 0, 1));
  img.flags.assign(img.pixels(), 0);
  img.feature.assign(img.pixels(), kInvalid);
  return img;
}
GeometryImage flatImage(int n) { return flatImage(n, n); }

int direction(int dx, int dy) {
  for (int k = 0; k < 8; ++k)
    if (conv::kDirDx[k] == dx && conv::kDirDy[k] == dy) return k;
  return -1;
}

}  // namespace

TEST_CASE("Figure 8 table: counter-clockwise triangles, each corner reading the octant toward the next corner") {
  for (unsigned d = 0; d < 2; ++d) {
    std::array<int, 4> uses{};
    for (unsigned t = 0; t < 2; ++t) {
      int cx[3], cy[3];
      for (unsigned i = 0; i < 3; ++i) {
        const unsigned c = conv::kTriCorner[d * 6 + t * 3 + i];
        REQUIRE(c < 4);
        ++uses[c];
        cx[i] = conv::kCornerDx[c];
        cy[i] = conv::kCornerDy[c];
      }
      CHECK((cx[1] - cx[0]) * (cy[2] - cy[0]) - (cy[1] - cy[0]) * (cx[2] - cx[0]) > 0);
      for (unsigned i = 0; i < 3; ++i) {
        const unsigned j = (i + 1) % 3, l = (i + 2) % 3;
        const int toNext = direction(cx[j] - cx[i], cy[j] - cy[i]);
        const int toPrev = direction(cx[l] - cx[i], cy[l] - cy[i]);
        REQUIRE(toNext >= 0);
        REQUIRE(toPrev >= 0);
        const unsigned octant = conv::kTriOctant[d * 6 + t * 3 + i];
        CAPTURE(d);
        CAPTURE(t);
        CAPTURE(i);
        // Octant k spans direction k to k + 1: it must start at the edge to the next corner and
        // lie inside the triangle's angle (which runs counter-clockwise to the previous corner).
        CHECK(octant == unsigned(toNext));
        const int span = (toPrev - toNext + 8) % 8;
        CHECK(span >= 1);
        CHECK(span <= 2);
      }
    }
    // The two triangles share the diagonal: its corners twice, the others once.
    const unsigned diagA = d == 0 ? 0 : 1, diagB = d == 0 ? 2 : 3;
    for (unsigned c = 0; c < 4; ++c) CHECK(uses[c] == ((c == diagA || c == diagB) ? 2 : 1));
  }
}

TEST_CASE("a flat image reconstructs to n^2 vertices and 2 (n-1)^2 triangles in quad order") {
  const GeometryImage img = flatImage(5);
  const RemeshResult r = remesh(img);
  CHECK(r.mesh.positions.size() == 25);
  CHECK(r.mesh.normals.size() == 25);
  CHECK(r.mesh.indices.size() == 16 * 2 * 3);
  CHECK(r.droppedTriangles == 0);
  for (uint32_t v = 0; v < 25; ++v) CHECK(r.vertexOctantId[v] == v * 8);
  // Quad (0,0) then quad (1,0): A-C split gives (A, B, C), (A, C, D).
  const std::vector<uint32_t> first{0, 1, 6, 0, 6, 5, 1, 2, 7, 1, 7, 6};
  CHECK(std::vector<uint32_t>(r.mesh.indices.begin(), r.mesh.indices.begin() + 12) == first);
}

TEST_CASE("a rectangular image reconstructs row by row: w h vertices, 2 (w-1)(h-1) triangles") {
  GeometryImage img = flatImage(4, 2);
  img.flags[2] |= conv::kFlagDiagonalBD;  // quad (2, 0): B-D
  const RemeshResult r = remesh(img);
  CHECK(r.mesh.positions.size() == 8);
  CHECK(r.droppedTriangles == 0);
  // Pixels: row 0 = 0..3, row 1 = 4..7. Quads (0,0), (1,0) A-C; (2,0) B-D: (A, B, D), (B, C, D).
  CHECK(r.mesh.indices == std::vector<uint32_t>{0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 6, 3, 7, 6});
  const RemeshResult tall = remesh(flatImage(2, 5));
  CHECK(tall.mesh.positions.size() == 10);
  CHECK(tall.mesh.indices.size() == 4 * 2 * 3);
  CHECK(std::vector<uint32_t>(tall.mesh.indices.end() - 6, tall.mesh.indices.end()) ==
        std::vector<uint32_t>{6, 7, 9, 6, 9, 8});  // quad (0, 3): pixels 6, 7, 9, 8
}

TEST_CASE("the diagonal bit picks the B-D split") {
  GeometryImage img = flatImage(2);
  img.flags[0] |= conv::kFlagDiagonalBD;
  const RemeshResult r = remesh(img);
  // Pixels A = 0, B = 1, C = 3, D = 2: (A, B, D), (B, C, D).
  CHECK(r.mesh.indices == std::vector<uint32_t>{0, 1, 2, 1, 3, 2});
}

TEST_CASE("a line of edge samples duplicates exactly its vertices") {
  // Row y = 1 of a 4 x 4 image is a crease: octants 0..3 (above) hold U, 4..7 (below) hold L.
  // 12 plain pixels give one vertex each, the 4 crease pixels two: 20 vertices.
  GeometryImage img = flatImage(4);
  const glm::vec3 up = glm::normalize(glm::vec3(0, 1, 1)), low = glm::normalize(glm::vec3(0, -1, 1));
  for (int x = 0; x < 4; ++x)
    for (unsigned k = 0; k < 8; ++k) img.normal[size_t(4 + x) * 8 + k] = k < 4 ? up : low;
  const RemeshResult r = remesh(img);
  CHECK(r.mesh.positions.size() == 20);
  CHECK(r.mesh.indices.size() == 9 * 2 * 3);
  CHECK(r.droppedTriangles == 0);
  // Crease pixel p has vertex (p, octant 0) = U and (p, octant 4) = L.
  for (int x = 0; x < 4; ++x) {
    size_t found = 0;
    for (size_t v = 0; v < r.vertexOctantId.size(); ++v) {
      const uint32_t id = r.vertexOctantId[v];
      if ((id >> conv::kOctantBits) != uint32_t(4 + x)) continue;
      ++found;
      CHECK(r.mesh.normals[v] == ((id & 7u) == 0 ? up : low));
      CHECK(((id & 7u) == 0 || (id & 7u) == 4));
    }
    CHECK(found == 2);
  }
  // Triangles of the quads above the crease (rows 1-2) use U at crease pixels, below use L.
  for (size_t t = 0; t < r.mesh.indices.size(); ++t) {
    const uint32_t v = r.mesh.indices[t];
    const uint32_t pixel = r.vertexOctantId[v] >> conv::kOctantBits;
    if (pixel < 4 || pixel >= 8) continue;
    const size_t quadRow = (t / 6) / 3;
    CHECK(r.mesh.normals[v] == (quadRow == 1 ? up : low));
  }
}

TEST_CASE("triangles with two bit-identical corner positions are dropped") {
  // Pixel (1,0) collapsed onto pixel (0,0): in quad (0,0) split A-C, t0 = (A, B, C) has A == B;
  // t1 = (A, C, D) survives, as do both triangles of quad (1,0) (whose A is the collapsed pixel).
  GeometryImage img = flatImage(3);
  img.position[1] = img.position[0];
  const RemeshResult r = remesh(img);
  CHECK(r.droppedTriangles == 1);
  CHECK(r.mesh.indices.size() == 7 * 3);
  CHECK(std::vector<uint32_t>(r.mesh.indices.begin(), r.mesh.indices.begin() + 3) == std::vector<uint32_t>{0, 4, 3});
  // With the B-D split the collapsed edge A-B is in t0 = (A, B, D) again.
  img.flags[0] |= conv::kFlagDiagonalBD;
  CHECK(remesh(img).droppedTriangles == 1);
}

TEST_CASE("remesh rejects inconsistent images") {
  GeometryImage img = flatImage(3);
  img.normal.pop_back();
  CHECK_THROWS_AS(remesh(img), Error);
  img = flatImage(3);
  img.width = img.height = 1;
  CHECK_THROWS_AS(remesh(img), Error);
  img = flatImage(3);
  img.width = 9, img.height = 1;  // as many pixels, but a side below 2
  CHECK_THROWS_AS(remesh(img), Error);
  img = GeometryImage{};
  CHECK_THROWS_AS(remesh(img), Error);
}

TEST_CASE("a sampled flat grid reconstructs to one vertex per pixel") {
  // The flat grid has no sharp edge: every pixel has 8 identical normals, so the reconstruction
  // is the plain regular grid: 9 x 9 vertices, 2 * 8 * 8 triangles.
  const SurfaceMesh m = scenes::flatGrid(5);
  const Features f = detectFeatures(m);
  const GeometryImage img = sampleGeometryImage(m, f, scenes::projectionUv(m), regularGrid(9));
  const RemeshResult r = remesh(img);
  CHECK(r.mesh.positions.size() == 81);
  CHECK(r.mesh.indices.size() == 128 * 3);
  CHECK(r.droppedTriangles == 0);
  for (const glm::vec3& n : r.mesh.normals) CHECK(n == glm::vec3(0, 0, 1));
}
