// Multi-chart bakes (engine/charts, bakeCharts): segmentation of CAD-like solids, border
// spacings, and watertight reconstructions with every corner kept.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "bake/bake.h"
#include "charts/charts.h"
#include "core/error.h"
#include "eval/eval.h"
#include "features/features.h"
#include "remesh/remesh.h"
#include "scenes/solids.h"

using namespace gim;

namespace {

// The triangular prism (a wedge) over (0,0) (2,0) (0,1), z in [0, 1]: 6 vertices, 8 faces.
SurfaceMesh wedge() {
  const std::vector<Vec3> p{{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {0, 0, 1}, {2, 0, 1}, {0, 1, 1}};
  const std::vector<Triangle> t{{0, 2, 1}, {3, 4, 5}, {0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}, {2, 0, 3}, {2, 3, 5}};
  return SurfaceMesh::build(p, t, "<wedge>");
}

// Every chart's reconstruction in one mesh.
RenderMesh reconstruct(const std::vector<ChartBake>& charts) {
  RenderMesh all;
  for (const ChartBake& c : charts) {
    const RenderMesh m = remesh(c.image).mesh;
    const uint32_t base = uint32_t(all.positions.size());
    all.positions.insert(all.positions.end(), m.positions.begin(), m.positions.end());
    all.normals.insert(all.normals.end(), m.normals.begin(), m.normals.end());
    for (uint32_t i : m.indices) all.indices.push_back(base + i);
  }
  return all;
}

struct Outcome {
  EvalResult eval;
  size_t samples = 0, droppedCorners = 0, flippedParam = 0;
};

Outcome bakeAndEvaluate(const SurfaceMesh& mesh, size_t samples, ChartSet* set = nullptr) {
  BakeOptions o;
  const std::vector<ChartBake> charts = bakeCharts(mesh, o, samples, set);
  Outcome r;
  for (const ChartBake& c : charts) {
    r.samples += c.image.pixels();
    r.droppedCorners += c.report.snap.cornersDropped;
    r.flippedParam += c.report.flipped;
  }
  EvalOptions eo;
  eo.samplesPerMesh = 20000;
  r.eval = evaluate(mesh, reconstruct(charts), eo);
  return r;
}


// Chart borders are sampled at the same points by both charts: welded by exact position, the
// reconstruction is closed and manifold.
void checkWatertight(const Outcome& r) {
  CHECK(r.eval.openEdges == 0);
  CHECK(r.eval.nonManifoldEdges == 0);
  CHECK(r.droppedCorners == 0);
  CHECK(r.flippedParam == 0);
  CHECK(r.eval.sharpRecall >= 0.999);
}

void checkPerimeters(const ChartSet& set) {
  const std::vector<uint32_t> perimeter = chartPerimeters(set);
  for (uint32_t c = 0; c < set.count; ++c) {
    CHECK(perimeter[c] >= 8);
    CHECK(perimeter[c] % (set.disk[c] ? 4 : 2) == 0);
  }
}

}  // namespace

TEST_CASE("the wedge: 5 face charts, 9 border paths, an exact watertight reconstruction") {
  const SurfaceMesh mesh = wedge();
  const ChartSet set = segmentCharts(mesh, detectFeatures(mesh));
  CHECK(set.count == 5);
  CHECK(set.paths.size() == 9);  // the prism's 9 edges, between its 6 corners
  size_t nodes = 0;
  for (uint8_t n : set.node) nodes += n;
  CHECK(nodes == 6);
  for (uint32_t c = 0; c < set.count; ++c) CHECK(set.disk[c]);
  for (const ChartPath& p : set.paths) {
    CHECK(p.vertices.size() == 2);
    CHECK(p.right != kInvalid);
    CHECK(p.left != p.right);
  }
  ChartSet bakedSet;
  const Outcome r = bakeAndEvaluate(mesh, 1089, &bakedSet);
  checkWatertight(r);
  checkPerimeters(bakedSet);
  CHECK(r.eval.psnr > 140);  // planar faces sampled on their own planes: float round-off only
  CHECK(r.eval.flippedShare == 0.0);
  CHECK(r.samples >= 800);
  CHECK(r.samples <= 1400);
}

TEST_CASE("the tetrahedron: 4 charts, 6 paths; spacings follow the lengths") {
  const SurfaceMesh mesh = scenes::tetrahedron();
  ChartSet set = segmentCharts(mesh, detectFeatures(mesh));
  CHECK(set.count == 4);
  CHECK(set.paths.size() == 6);
  assignChartSpacings(set, 0.1);
  // Edges of length 1 (10 spacings) and sqrt 2 (14); each face's total raised to a multiple of 4.
  checkPerimeters(set);
  for (const ChartPath& p : set.paths) CHECK(p.spacings >= uint32_t(std::round(p.length / 0.1)));
  const std::vector<int> n = chartSizes(set, 0.1);
  const std::vector<uint32_t> perimeter = chartPerimeters(set);
  for (uint32_t c = 0; c < set.count; ++c) CHECK(uint32_t(4 * (n[c] - 1)) == perimeter[c]);
  CHECK_THROWS_AS(assignChartSpacings(set, 0.0), Error);
  checkWatertight(bakeAndEvaluate(mesh, 2000));
}

TEST_CASE("the square torus and the pipe-hole: charts with holes are cut open, borders still watertight") {
  for (const SurfaceMesh& mesh : {scenes::squareTorus(16), scenes::pipeHole(16)}) {
    ChartSet set;
    const Outcome r = bakeAndEvaluate(mesh, 4225, &set);
    checkWatertight(r);
    checkPerimeters(set);
    CHECK(r.eval.psnr > 60);
    size_t disks = 0;
    for (uint32_t c = 0; c < set.count; ++c) disks += set.disk[c];
    CHECK(disks >= 4);  // the cube's side faces
  }
  // The square torus: 6 cube faces and the hole's wall; top, bottom and wall are annuli.
  const SurfaceMesh torus = scenes::squareTorus(16);
  const Features features = detectFeatures(torus);
  const ChartSet whole = segmentCharts(torus, features, {}, false);
  CHECK(whole.count == 7);
  size_t disks = 0;
  for (uint32_t c = 0; c < whole.count; ++c) disks += whole.disk[c];
  CHECK(disks == 4);
  CHECK(whole.paths.size() == 14);  // 12 cube edges, 2 rims (loops from their lowest vertex)
  // Split into disks: each annulus into pieces, every chart a disk.
  const ChartSet split = segmentCharts(torus, features);
  CHECK(split.count > 7);
  for (uint32_t c = 0; c < split.count; ++c) CHECK(split.disk[c]);
}

TEST_CASE("planar cuts: square holes and long strips become convex, squarish pieces") {
  // A slab's top face with 2 square holes: its 8 reflex corners are cut along the holes' sides.
  const SurfaceMesh slab = scenes::holedSlab(2);
  const PlanarCuts cuts = cutPlanarCharts(slab, 30.0, 256, 0.1);
  CHECK(cuts.cuts >= 4);
  CHECK(!cuts.borders.empty());
  CHECK(cuts.mesh.numFaces() > slab.numFaces());
  double before = 0, after = 0;
  for (uint32_t f = 0; f < slab.numFaces(); ++f) before += slab.faceArea(Face(f));
  for (uint32_t f = 0; f < cuts.mesh.numFaces(); ++f) after += cuts.mesh.faceArea(Face(f));
  CHECK(after == doctest::Approx(before).epsilon(1e-12));  // the same surface
  const ChartSet set = segmentCharts(cuts.mesh, detectFeatures(cuts.mesh), {}, false, cuts.borders);
  for (uint32_t c = 0; c < set.count; ++c) CHECK(set.disk[c]);  // no split needed: all disks
  // No cut at all on a convex solid; a wide minimum width stops the strip cuts.
  CHECK(cutPlanarCharts(scenes::tetrahedron(), 30.0, 256, 0.1).cuts == 0);
  CHECK(cutPlanarCharts(slab, 30.0, 0, 0.1).cuts == 0);
}

TEST_CASE("slabs of genus 10 and 23 bake watertight with every corner, deterministically") {
  for (int holes : {10, 23}) {
    const SurfaceMesh mesh = scenes::holedSlab(holes);
    ChartSet set;
    const Outcome r = bakeAndEvaluate(mesh, 8000, &set);
    checkWatertight(r);
    checkPerimeters(set);
    // 2 faces with holes, 4 outer sides and 4 walls per hole before the planar cuts.
    CHECK(segmentCharts(mesh, detectFeatures(mesh), {}, false).count == uint32_t(2 + 4 + 4 * holes));
    for (uint32_t c = 0; c < set.count; ++c) CHECK(set.disk[c]);
    CHECK(r.eval.psnr > 200);  // every chart a convex planar piece: exact up to round-off
    CHECK(r.eval.flippedShare <= 1e-3);
  }
  const SurfaceMesh mesh = scenes::holedSlab(3);
  BakeOptions o;
  const std::vector<ChartBake> a = bakeCharts(mesh, o, 3000), b = bakeCharts(mesh, o, 3000);
  REQUIRE(a.size() == b.size());
  for (size_t c = 0; c < a.size(); ++c) {
    REQUIRE(a[c].image.n == b[c].image.n);
    CHECK(std::memcmp(a[c].image.position.data(), b[c].image.position.data(),
                      a[c].image.position.size() * sizeof(glm::vec3)) == 0);
  }
}

TEST_CASE("charts meeting at a border that is not a crease shade it with the same normals") {
  const SurfaceMesh torus = scenes::squareTorus(16);
  const ChartSet set = segmentCharts(torus, detectFeatures(torus));
  std::vector<ChartMesh> charts;
  for (uint32_t c = 0; c < set.count; ++c) charts.push_back(extractChart(torus, set, c));
  auto normalAt = [&](uint32_t c, uint32_t v) {
    const ChartMesh& m = charts[c];
    const auto it = std::lower_bound(m.vertexOf.begin(), m.vertexOf.end(), v);
    REQUIRE(it != m.vertexOf.end());
    REQUIRE(*it == v);
    return m.border.vertexNormal[size_t(it - m.vertexOf.begin())];
  };
  size_t smooth = 0, sharp = 0;
  for (const ChartPath& p : set.paths) {
    if (p.right == kInvalid) continue;
    const Halfedge h = torus.findHalfedge(Vertex(p.vertices[0]), Vertex(p.vertices[1]));
    const bool crease = set.crease[SurfaceMesh::edge(h).idx] != 0;
    for (size_t i = 1; i + 1 < p.vertices.size(); ++i) {
      const Vec3 a = normalAt(p.left, p.vertices[i]), b = normalAt(p.right, p.vertices[i]);
      if (crease) {
        ++sharp;
        CHECK(glm::dot(a, b) < std::cos(30.0 * 3.14159265358979 / 180.0));  // each side its own face
      } else {
        ++smooth;
        CHECK(a == b);  // the same faces, summed in the same order
      }
    }
  }
  CHECK(smooth > 0);  // the hole's wall and the annuli are split by borders that are not creases
  CHECK(sharp > 0);
}
