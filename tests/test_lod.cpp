// Level-of-detail chains: the bake of every level, the tile bounds, the seam topology, the
// selection policy and the crack-free stream (engine/lod, eval/lod_bounds.h).
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <random>

#include "bake/bake.h"
#include "core/error.h"
#include "eval/eval.h"
#include "eval/lod_bounds.h"
#include "lod/lod.h"
#include "remesh/remesh.h"
#include "scenes/scenes.h"
#include "scenes/solids.h"

using namespace gim;

namespace {

struct Baked {
  GeometryImage image;
  LodChain lod;
  BakeReport report;
};

Baked bakeChain(const SurfaceMesh& mesh, int n, int levels = 0) {
  BakeOptions o;
  o.resolution = n;
  o.levels = levels;
  Baked b;
  b.image = bake(mesh, o, &b.report, {}, nullptr, &b.lod);
  return b;
}

using Key = std::array<uint32_t, 3>;
Key keyOf(const glm::vec3& p) {
  Key k;
  std::memcpy(k.data(), &p, sizeof p);
  return k;
}

struct Welded {
  size_t triangles = 0, fins = 0, open = 0, nonManifold = 0;
};

// Welds by bit-identical position, drops triangles with two equal corners and pairs of the same
// triangle facing both ways (a fin: the two sides of a cut path's end folded onto each other, as
// plain reconstructions have them too), then counts edges used by one triangle (open) and by
// more than two or twice the same way (non-manifold).
Welded weld(const RenderMesh& mesh) {
  std::map<Key, uint32_t> id;
  std::vector<uint32_t> v(mesh.indices.size());
  for (size_t i = 0; i < mesh.indices.size(); ++i)
    v[i] = id.emplace(keyOf(mesh.positions[mesh.indices[i]]), uint32_t(id.size())).first->second;
  std::map<std::array<uint32_t, 3>, std::vector<std::array<uint32_t, 3>>> bySet;  // sorted corners -> triangles
  Welded w;
  for (size_t t = 0; t + 2 < v.size(); t += 3) {
    const uint32_t a = v[t], b = v[t + 1], c = v[t + 2];
    if (a == b || b == c || a == c) continue;
    std::array<uint32_t, 3> key{a, b, c};
    std::sort(key.begin(), key.end());
    bySet[key].push_back({a, b, c});
  }
  const auto orientation = [](const std::array<uint32_t, 3>& t) {  // even or odd permutation of sorted
    return (t[0] < t[1]) + (t[1] < t[2]) + (t[2] < t[0]) == 2;
  };
  std::map<std::pair<uint32_t, uint32_t>, std::pair<int, int>> uses;  // (min, max) -> (forward, backward)
  for (auto& [key, tris] : bySet) {
    std::vector<std::array<uint32_t, 3>> up, down;
    for (const auto& t : tris) (orientation(t) ? up : down).push_back(t);
    const size_t cancel = std::min(up.size(), down.size());
    w.fins += cancel;
    up.resize(up.size() - cancel);
    down.resize(down.size() - cancel);
    for (const auto* side : {&up, &down})
      for (const auto& t : *side) {
        ++w.triangles;
        for (int k = 0; k < 3; ++k) {
          const uint32_t p = t[size_t(k)], q = t[size_t((k + 1) % 3)];
          auto& u = uses[{std::min(p, q), std::max(p, q)}];
          (p < q ? u.first : u.second)++;
        }
      }
  }
  for (const auto& [e, u] : uses) {
    if (u.first + u.second == 1) ++w.open;
    else if (u.first != 1 || u.second != 1) ++w.nonManifold;
  }
  return w;
}

}  // namespace

TEST_CASE("lod: level sizes") {
  CHECK(lodLevelSizes(257) == std::vector<int>{257, 129, 65, 33, 17, 9});
  CHECK(lodLevelSizes(257, 3) == std::vector<int>{257, 129, 65});
  CHECK(lodLevelSizes(17, 0, 9) == std::vector<int>{17, 9});
  CHECK(lodLevelSizes(9) == std::vector<int>{9});
  CHECK(lodLevelSizes(100) == std::vector<int>{100});
  CHECK(lodLevelSizes(65, 0, 33) == std::vector<int>{65, 33});
}

TEST_CASE("lod: bake refuses a chain the resolution cannot hold") {
  BakeOptions o;
  o.levels = 0;
  o.resolution = 100;
  LodChain lod;
  CHECK_THROWS_WITH_AS(bake(scenes::tetrahedron(), o, nullptr, {}, nullptr, &lod),
                       "a LOD chain needs resolution 2^k + 1 >= 9 (got 100)", Error);
  o.resolution = 33;
  o.levels = -2;
  CHECK_THROWS_WITH_AS(bake(scenes::tetrahedron(), o, nullptr, {}, nullptr, &lod), "levels -2 is negative", Error);
}

TEST_CASE("lod: a plain bake is unchanged by the chain option when no chain is asked for") {
  BakeOptions o;
  o.resolution = 33;
  const GeometryImage plain = bake(scenes::squareTorus(16), o);
  o.levels = 0;
  const GeometryImage noOut = bake(scenes::squareTorus(16), o);  // no chain pointer: no chain
  CHECK(plain.position == noOut.position);
  CHECK(plain.flags == noOut.flags);
}

TEST_CASE("lod: chain of a flat disk has zero error and the sizes of its levels") {
  const Baked b = bakeChain(scenes::flatGrid(8), 65);
  REQUIRE(b.lod.levels.size() == 3);  // 33, 17, 9
  CHECK(b.lod.levels[0].width == 33);
  CHECK(b.lod.levels[2].width == 9);
  CHECK(b.lod.tiles == 8);
  CHECK(lodProblem(b.image, b.lod) == "");
  REQUIRE(b.lod.bounds.size() == 4 * 64);
  for (const LodTile& t : b.lod.bounds) {
    CHECK(t.error < 1e-12f);  // exactly planar; the distances round in double
    CHECK(t.normalErrorDeg == 0.0f);
    CHECK(t.radius > 0.0f);
  }
}

TEST_CASE("lod: square torus, every level snapped on its own: closed, seams bit-identical, corners kept") {
  const SurfaceMesh torus = scenes::squareTorus(16);
  const Baked b = bakeChain(torus, 129);
  REQUIRE(b.lod.levelCount() == 5);  // 129 .. 9
  CHECK(b.report.lodTiles == 8);
  REQUIRE(b.report.lodSnap.size() == 4);
  EvalOptions eo;
  eo.samplesPerMesh = 20000;
  for (size_t l = 0; l < b.lod.levelCount(); ++l) {
    const GeometryImage& img = lodLevel(b.image, b.lod, l);
    CAPTURE(l);
    CAPTURE(img.width);
    const SnapStats& s = l == 0 ? b.report.snap : b.report.lodSnap[l - 1];
    const RenderMesh rec = remesh(img).mesh;
    const Welded w = weld(rec);
    CHECK(w.open == 0);
    CHECK(w.nonManifold == 0);
    const EvalResult e = evaluate(torus, rec, eo);
    MESSAGE("level " << l << " n=" << img.width << " corners " << s.cornersSnapped << " recall " << e.sharpRecall
                     << " psnr " << e.psnr);
    // Tile borders are lines every level keeps (snap.h SnapOptions::tiles): the coarse levels
    // have fewer free samples and lose features first (measured: recall 0.997, 0.974, 0.890,
    // 0.583, 0.02 from 129 down to 9).
    if (img.width >= 65) {
      CHECK(s.cornersSnapped == 8);
      CHECK(e.sharpRecall >= 0.97);
    }
    if (img.width == 33) CHECK(e.sharpRecall >= 0.85);
  }
  // Errors: 0 at level 0, growing (not strictly) towards coarser levels on average.
  double previous = -1;
  for (size_t l = 0; l < b.lod.levelCount(); ++l) {
    double sum = 0;
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) sum += b.lod.tile(l, i, j).error;
    if (l == 0) CHECK(sum == 0.0);
    CHECK(sum >= previous);
    previous = sum;
  }
}

TEST_CASE("lod: figure 4 patch keeps its corners and creases at every level the grid can hold them") {
  const SurfaceMesh patch = scenes::figure4Patch(4);
  const Baked b = bakeChain(patch, 65);
  REQUIRE(b.lod.levelCount() == 4);
  EvalOptions eo;
  eo.samplesPerMesh = 20000;
  for (size_t l = 0; l < b.lod.levelCount(); ++l) {
    const GeometryImage& img = lodLevel(b.image, b.lod, l);
    const SnapStats& s = l == 0 ? b.report.snap : b.report.lodSnap[l - 1];
    const EvalResult e = evaluate(patch, remesh(img).mesh, eo);
    MESSAGE("level " << l << " n=" << img.width << " corners " << s.cornersSnapped << "/" << s.cornersDropped
                     << " recall " << e.sharpRecall);
    if (img.width >= 17) CHECK(s.cornersDropped == 0);
    if (img.width >= 65) CHECK(e.sharpRecall >= 0.99);
    if (img.width == 33) CHECK(e.sharpRecall >= 0.98);
  }
}

TEST_CASE("lod: topology pairs every border edge of a closed mesh with its seam mate") {
  for (const SurfaceMesh& mesh : {scenes::squareTorus(16), scenes::holedSlab(0), scenes::holedSlab(2)}) {
    const Baked b = bakeChain(mesh, 65);
    const LodTopology topo = lodTopology(b.image, b.lod);
    const int T = topo.tiles;
    REQUIRE(T == 8);
    size_t paired = 0;
    for (uint32_t e = 0; e < topo.edgeGroup.size(); ++e) {
      const uint32_t g = topo.edgeGroup[e];
      if (g != e) {
        ++paired;
        CHECK(topo.edgeGroup[g] == g);
      }
    }
    CHECK(paired == size_t(2 * T));  // 4T border edges, two to a seam
    // Interior corners stay alone.
    for (int cy = 1; cy < T; ++cy)
      for (int cx = 1; cx < T; ++cx) CHECK(topo.cornerGroup[size_t(cy * (T + 1) + cx)] == uint32_t(cy * (T + 1) + cx));
  }
}

TEST_CASE("lod: one level everywhere is that level's reconstruction") {
  const Baked b = bakeChain(scenes::squareTorus(16), 65);
  const LodTopology topo = lodTopology(b.image, b.lod);
  for (uint8_t level = 0; level < b.lod.levelCount(); ++level) {
    const std::vector<uint8_t> tiles(64, level);
    const RenderMesh lod = lodMesh(b.image, b.lod, lodStream(b.image, b.lod, topo, tiles));
    const RenderMesh ref = remesh(lodLevel(b.image, b.lod, level)).mesh;
    std::multiset<std::array<Key, 3>> a, r;
    for (size_t t = 0; t < lod.indices.size(); t += 3)
      a.insert({keyOf(lod.positions[lod.indices[t]]), keyOf(lod.positions[lod.indices[t + 1]]),
                keyOf(lod.positions[lod.indices[t + 2]])});
    for (size_t t = 0; t < ref.indices.size(); t += 3)
      r.insert({keyOf(ref.positions[ref.indices[t]]), keyOf(ref.positions[ref.indices[t + 1]]),
                keyOf(ref.positions[ref.indices[t + 2]])});
    CAPTURE(int(level));
    CHECK(a == r);
  }
}

TEST_CASE("lod: mixed levels are crack-free on closed meshes, across cut seams too") {
  std::mt19937 rng(7);
  for (const SurfaceMesh& mesh : {scenes::squareTorus(16), scenes::holedSlab(2), scenes::pipeHole(16)}) {
    const Baked b = bakeChain(mesh, 65);
    const LodTopology topo = lodTopology(b.image, b.lod);
    const int L = int(b.lod.levelCount());
    for (int trial = 0; trial < 40; ++trial) {
      std::vector<uint8_t> tiles(64);
      if (trial == 0) {
        for (int t = 0; t < 64; ++t) tiles[size_t(t)] = uint8_t(t % 2 ? L - 1 : 0);  // checkerboard finest / coarsest
      } else {
        for (uint8_t& t : tiles) t = uint8_t(rng() % uint32_t(L));
      }
      const Welded w = weld(lodMesh(b.image, b.lod, lodStream(b.image, b.lod, topo, tiles)));
      CAPTURE(trial);
      CHECK(w.open == 0);
      CHECK(w.nonManifold == 0);
    }
    // Levels the policy picks for an eye inside the box near one side, and a grazing view.
    const Bounds box = b.image.bounds;
    const glm::vec3 centre = 0.5f * (box[0] + box[1]), size = box[1] - box[0];
    for (const glm::vec3 eye : {glm::vec3(centre.x, box[0].y + 0.05f * size.y, centre.z),
                                glm::vec3(box[1].x + 0.1f * size.x, centre.y, box[1].z + 0.02f * size.z)}) {
      LodView view;
      view.eye = eye;
      view.projScale = 1.0f / std::tan(glm::radians(17.5f));
      view.viewportHeight = 1024.0f;
      view.pixelError = 0.5f;
      const std::vector<uint8_t> tiles = selectLodLevels(b.lod, view);
      const std::set<uint8_t> distinct(tiles.begin(), tiles.end());
      CHECK(distinct.size() >= 2);  // mixed levels
      const Welded w = weld(lodMesh(b.image, b.lod, lodStream(b.image, b.lod, topo, tiles)));
      CHECK(w.open == 0);
      CHECK(w.nonManifold == 0);
    }
  }
}

TEST_CASE("lod: one fine tile among coarse ones: the coarse side keeps its triangles, the fine side takes its border") {
  // A flat grid: level 1 (17 x 17, 2 x 2 quads a tile) everywhere but tile (3, 3) at level 0
  // (4 x 4 quads). The coarse tiles emit exactly their level-1 triangles; every border corner
  // of the fine tile is a level-1 sample; welded, only the image's outer border (4 x 16 level-1
  // edges) is open.
  const Baked b = bakeChain(scenes::flatGrid(8), 33, 2);
  REQUIRE(b.lod.levelCount() == 2);
  const LodTopology topo = lodTopology(b.image, b.lod);
  std::vector<uint8_t> tiles(64, 1);
  tiles[3 * 8 + 3] = 0;
  const std::vector<LodCorner> stream = lodStream(b.image, b.lod, topo, tiles);
  size_t coarse = 0, fine = 0;
  for (size_t t = 0; t < stream.size(); t += 3) {
    const bool inFine = stream[t].level == 0 || stream[t + 1].level == 0 || stream[t + 2].level == 0;
    (inFine ? fine : coarse)++;
    for (size_t k = 0; k < 3; ++k) {
      const LodCorner& c = stream[t + k];
      if (c.level == 0) {  // the fine tile's own samples are its inner ones only
        CHECK(c.x > 12);
        CHECK(c.x < 16);
        CHECK(c.y > 12);
        CHECK(c.y < 16);
      }
    }
  }
  CHECK(coarse == 63 * 8);
  CHECK(fine > 0);
  CHECK(fine <= 32 - 8);  // each side loses at least the 2 triangles over its collapsed border edges
  const Welded w = weld(lodMesh(b.image, b.lod, stream));
  CHECK(w.nonManifold == 0);
  CHECK(w.open == 4 * 16);
}

TEST_CASE("lod: selection takes the coarsest level within the pixel error") {
  LodChain chain;
  GeometryImage level;  // only bounds are read
  chain.levels.resize(2);
  chain.tiles = 1;
  chain.bounds.resize(3);
  chain.bounds[1].error = 0.01f;
  chain.bounds[2].error = 0.1f;
  LodView v;
  v.projScale = 1.0f;
  v.viewportHeight = 200.0f;  // 100 pixels per unit of error / distance
  v.eye = glm::vec3(0, 0, 10);
  CHECK(selectLodLevels(chain, v) == std::vector<uint8_t>{2});  // 0.1 / 10 * 100 = 1 pixel
  v.eye = glm::vec3(0, 0, 5);
  CHECK(selectLodLevels(chain, v) == std::vector<uint8_t>{1});  // 2 pixels; 0.2
  v.eye = glm::vec3(0, 0, 0.5f);
  CHECK(selectLodLevels(chain, v) == std::vector<uint8_t>{0});  // 2 pixels at level 1
  v.model = glm::mat4(2.0f);
  v.model[3][3] = 1.0f;
  v.eye = glm::vec3(0, 0, 10);
  CHECK(selectLodLevels(chain, v) == std::vector<uint8_t>{1});  // scaled twice: 2 pixels at level 2
  chain.bounds[2].radius = 3.0f;                                 // 10 - 6 = 4 away: 0.2 / 4 * 100 = 5 pixels
  v.model = glm::mat4(1.0f);
  CHECK(selectLodLevels(chain, v) == std::vector<uint8_t>{1});  // level 2: 0.1 / 7 * 100 > 1
}
