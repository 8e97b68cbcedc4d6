// Seamless square boundary of cut meshes, and bakes of closed meshes of genus 0, 1 and 3.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "bake/bake.h"
#include "core/error.h"
#include "cut/cut.h"
#include "eval/eval.h"
#include "features/features.h"
#include "gim_conventions.h"
#include "io/io.h"
#include "remesh/remesh.h"
#include "scenes/solids.h"
#include "seam/seam.h"
#include "shared_data.h"

using namespace gim;

namespace {

// The layout bake() makes for `mesh` at resolution n (same features and cut).
SeamLayout layoutOf(const SurfaceMesh& mesh, int n) {
  const Features f = detectFeatures(mesh);
  return layoutSeams(mesh, f, cutAlong(mesh, computeCut(mesh, f)), n);
}

bool sameBits(const glm::vec3& a, const glm::vec3& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Checked {
  size_t mateMismatches = 0, normalMismatches = 0, openEdges = 0, flipped = 0;
  size_t openSpacings = 0;  // border spacings on an input boundary (no seam ahead)
  size_t augmentations = 0;
  double recall = 0;
};

// Bakes, checks mates for bit-identical positions, and welds the reconstruction.
Checked bakeAndCheck(const SurfaceMesh& mesh, int n, bool snap, size_t evalSamples = 2000) {
  BakeOptions o;
  o.resolution = n;
  o.snap = snap;
  BakeReport report;
  const GeometryImage image = bake(mesh, o, &report);
  Checked c;
  c.flipped = report.flipped;
  c.augmentations = report.augmentations;
  // The mates of the cut bake used (cut augmentation may have extended computeCut's).
  for (uint32_t p = 0; p < report.seams.mate.size(); ++p) {
    const uint32_t q = report.seams.mate[p];
    if (q == kInvalid) continue;
    const auto [x, y] = borderPixel(GridShape::square(n), p);
    const auto [qx, qy] = borderPixel(GridShape::square(n), q);
    const size_t a = size_t(y) * n + x, b = size_t(qy) * n + qx;
    if (!sameBits(image.position[a], image.position[b])) ++c.mateMismatches;
    // Both plain (not snapped): one normal each, joined across the seam into the same one.
    const uint32_t kindA = image.flags[a] >> conv::kFlagSnapShift & conv::kFlagSnapMask;
    const uint32_t kindB = image.flags[b] >> conv::kFlagSnapShift & conv::kFlagSnapMask;
    if (kindA == conv::kSnapNone && kindB == conv::kSnapNone && !sameBits(image.normal[a * 8], image.normal[b * 8]))
      ++c.normalMismatches;
  }
  for (uint32_t a : report.seams.ahead) c.openSpacings += a == kInvalid;
  EvalOptions eo;
  eo.samplesPerMesh = evalSamples;
  const EvalResult r = evaluate(mesh, remesh(image).mesh, eo);
  c.openEdges = r.openEdges;
  c.recall = r.sharpRecall;
  return c;
}

}  // namespace

TEST_CASE("seam layout: tetrahedron cut along the two-edge path 0-1-2, by hand") {
  // Tricky: both square corners (1,0) and (0,1) fall inside a cut path, on its two sides, at the
  // same 3D point, so both sides are split there and the two new vertices must be bit-identical.
  // Path 0-1-2 has lengths 1 and sqrt 2; n = 3 gives 8 spacings, 4 per side of the path.
  const SurfaceMesh mesh = scenes::tetrahedron();
  CutGraph graph;
  graph.onCut.assign(mesh.numEdges(), 0);
  graph.onCut[SurfaceMesh::edge(mesh.findHalfedge(Vertex(0), Vertex(1))).idx] = 1;
  graph.onCut[SurfaceMesh::edge(mesh.findHalfedge(Vertex(1), Vertex(2))).idx] = 1;
  const CutMesh cut = cutAlong(mesh, graph);
  const SeamLayout layout = layoutSeams(mesh, detectFeatures(mesh), cut, 3);

  REQUIRE(layout.segments.size() == 2);
  CHECK(layout.segments[0].start == 0);  // at node 0, the lowest node
  CHECK(layout.segments[0].spacings == 4);
  CHECK(layout.segments[1].start == 4);
  CHECK(layout.segments[1].spacings == 4);
  CHECK(layout.segments[0].mate == 1);
  CHECK(layout.segments[0].path == std::vector<uint32_t>{0, 1, 2});
  CHECK(layout.cutEdges == 2);
  CHECK(layout.seamLength == doctest::Approx(1 + std::sqrt(2.0)));
  CHECK(layout.cornerSplits == 2);

  // Corner (1,0) is half way along the path: arc 1.207 from vertex 0, i.e. on edge 1-2 at
  // t = 1/2 - 1/(2 sqrt 2) from vertex 1.
  const double t = 0.5 - 1 / (2 * std::sqrt(2.0));
  std::vector<uint32_t> atCorner;
  for (uint32_t v = 0; v < layout.disk.numVertices(); ++v) {
    const Vec2 uv = layout.boundaryUv[v];
    if (layout.disk.isBoundary(Vertex(v)) && ((uv == Vec2(1, 0)) || (uv == Vec2(0, 1)))) atCorner.push_back(v);
  }
  REQUIRE(atCorner.size() == 2);
  const Vec3 a = layout.disk.position(Vertex(atCorner[0])), b = layout.disk.position(Vertex(atCorner[1]));
  CHECK(std::memcmp(&a, &b, sizeof a) == 0);
  CHECK(a.x == doctest::Approx(1 - t));
  CHECK(a.y == doctest::Approx(t));
  CHECK(a.z == 0);
  // Vertex 1 at arc fraction 1 / (1 + sqrt 2) of 4 spacings along the bottom side (2 spacings).
  for (uint32_t v = 0; v < layout.disk.numVertices(); ++v)
    if (layout.original[v] == 1 && layout.boundaryUv[v].y == 0)
      CHECK(layout.boundaryUv[v].x == doctest::Approx(2 / (1 + std::sqrt(2.0))));

  // Border positions 0..7: nodes 0 and 4, corners 0, 2, 4, 6; the two sides mirror p <-> 8 - p.
  const SeamInfo& s = layout.seams;
  CHECK(s.mate == std::vector<uint32_t>{kInvalid, 7, 6, 5, kInvalid, 3, 2, 1});
  CHECK(s.fixed == std::vector<uint8_t>{1, 0, 1, 0, 1, 0, 1, 0});
  // A path end is a single copy: across the seam ahead of node 0 is node 0 itself.
  CHECK(s.ahead == std::vector<uint32_t>{0, 7, 6, 5, 4, 3, 2, 1});
  CHECK(countFlipped(layout.disk, parameterizeWithBoundary(layout.disk, layout.boundaryUv).uv) == 0);
}

TEST_CASE("seam layout: spacings follow the 3D lengths and mates get the same number") {
  // Square torus: every cut path and its mate get the same count, counts sum to the perimeter,
  // and each count is within one pair step of the proportional share.
  const SurfaceMesh mesh = scenes::squareTorus(16);
  for (int n : {17, 65}) {
    const SeamLayout layout = layoutOf(mesh, n);
    uint32_t total = 0;
    double length = 0;
    for (const SeamSegment& s : layout.segments) {
      total += s.spacings;
      CHECK(s.spacings >= 1);
      if (s.mate != kInvalid) CHECK(layout.segments[s.mate].spacings == s.spacings);
    }
    CHECK(total == 4 * uint32_t(n - 1));
    std::vector<double> segmentLength(layout.segments.size(), 0.0);
    for (size_t i = 0; i < layout.segments.size(); ++i) {
      const SeamSegment& s = layout.segments[i];
      if (!s.canonical) continue;
      for (size_t j = 0; j + 1 < s.path.size(); ++j)
        segmentLength[i] += glm::length(mesh.position(Vertex(s.path[j + 1])) - mesh.position(Vertex(s.path[j])));
      length += (s.mate != kInvalid ? 2 : 1) * segmentLength[i];
    }
    CHECK(length == doctest::Approx(2 * layout.seamLength));
    for (size_t i = 0; i < layout.segments.size(); ++i) {
      const SeamSegment& s = layout.segments[i];
      if (!s.canonical) continue;
      const double ideal = total * segmentLength[i] / length;
      CHECK(std::abs(double(s.spacings) - std::max(1.0, ideal)) < 1.0);
    }
    // No interior edge with both ends on one side survives: parameterizeWithBoundary accepts it.
    CHECK_NOTHROW(parameterizeWithBoundary(layout.disk, layout.boundaryUv));
  }
}

TEST_CASE("seam layout: two cut paths between the same nodes keep 2 spacings each, a cut loop 3") {
  // A slab of genus 10 starved at 33 x 33: 128 border spacings for its cut. With one spacing each,
  // the two paths of a cycle around a handle were the same chord (and a loop's two halves were),
  // four triangles on one welded edge: 3 non-manifold edges.
  const SurfaceMesh mesh = scenes::holedSlab(10);
  const SeamLayout layout = layoutOf(mesh, 33);
  std::map<std::pair<uint32_t, uint32_t>, int> between;
  for (const SeamSegment& s : layout.segments)
    if (s.canonical) ++between[std::minmax(s.path.front(), s.path.back())];
  size_t parallel = 0, loops = 0;
  for (const SeamSegment& s : layout.segments) {
    if (!s.canonical) continue;
    if (s.path.front() == s.path.back()) {
      ++loops;
      CHECK(s.spacings >= 3);
    } else if (between[std::minmax(s.path.front(), s.path.back())] > 1) {
      ++parallel;
      CHECK(s.spacings >= 2);
    }
  }
  CHECK(parallel + loops > 0);  // the case arises here
  MESSAGE(parallel << " parallel segments, " << loops << " loops");
  BakeOptions o;
  o.resolution = 33;
  const GeometryImage g = bake(mesh, o);
  EvalOptions eo;
  eo.samplesPerMesh = 5000;
  const EvalResult e = evaluate(mesh, remesh(g).mesh, eo);
  CHECK(e.nonManifoldEdges == 0);
  CHECK(e.openEdges == 0);
}

TEST_CASE("seam layout: errors") {
  const SurfaceMesh torus = scenes::squareTorus(16);
  const Features f = detectFeatures(torus);
  const CutMesh cut = cutAlong(torus, computeCut(torus, f));
  CHECK_THROWS_AS(layoutSeams(torus, f, cut, 2), Error);
  CHECK_THROWS_AS(layoutSeams(scenes::tetrahedron(), detectFeatures(scenes::tetrahedron()), cut, 17), Error);
  // Genus 3 at n = 3: 8 border spacings for at least 12 path sides.
  const SurfaceMesh slab = scenes::holedSlab(3);
  try {
    layoutOf(slab, 3);
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidArgument);
    CHECK(std::string(e.what()).find("too small") != std::string::npos);
  }
}

TEST_CASE("closed meshes bake watertight, unflipped, with bit-identical mates") {
  struct Case {
    std::string name;
    SurfaceMesh mesh;
  };
  const Case cases[] = {{"box (genus 0)", scenes::holedSlab(0)},
                        {"square torus (genus 1)", scenes::squareTorus(16)},
                        {"holed slab (genus 3)", scenes::holedSlab(3)}};
  for (const Case& c : cases) {
    for (int n : {17, 33, 65, 129}) {
      for (bool snap : {true, false}) {
        CAPTURE(c.name);
        CAPTURE(n);
        CAPTURE(snap);
        const Checked r = bakeAndCheck(c.mesh, n, snap);
        CHECK(r.flipped == 0);
        CHECK(r.mateMismatches == 0);
        CHECK(r.openEdges == 0);
        // The torus's cut has no sharp edge (test_cut), so no seam edge keeps two normals.
        if (c.name.find("torus") != std::string::npos) CHECK(r.normalMismatches == 0);
        if (snap && n >= 65) MESSAGE(c.name << " n=" << n << " recall " << r.recall);
      }
    }
  }
}

TEST_CASE("open meshes of genus 1: only the input boundary stays open") {
  // A square torus with one or three faces removed: a hole (input boundary loop) that the cut
  // must join to its two loops. The hole's border spacings are the only open edges left.
  for (int removed : {1, 3}) {
    CAPTURE(removed);
    const SurfaceMesh torus = scenes::squareTorus(12);
    std::vector<Triangle> tris = torus.triangles();
    tris.erase(tris.begin(), tris.begin() + removed);
    const SurfaceMesh mesh = SurfaceMesh::build(torus.positions(), tris, "<punctured torus>");
    REQUIRE(mesh.boundaryLoops().size() == 1);
    for (int n : {17, 65}) {
      CAPTURE(n);
      const SeamLayout layout = layoutOf(mesh, n);
      size_t holeSpacings = 0;
      for (const SeamSegment& s : layout.segments)
        if (s.mate == kInvalid) holeSpacings += s.spacings;
      CHECK(holeSpacings > 0);
      const Checked r = bakeAndCheck(mesh, n, true);
      CHECK(r.flipped == 0);
      CHECK(r.mateMismatches == 0);
      // The layout bake used (cut augmentation may have moved spacings between segments).
      CHECK(r.openSpacings > 0);
      CHECK(r.openEdges == r.openSpacings);
      if (r.augmentations == 0) CHECK(r.openSpacings == holeSpacings);
    }
  }
}

TEST_CASE("cut augmentation: square torus 32 at 33 stays watertight with bit-identical mates") {
  // Augmentation adds dangling cut paths (valence-1 nodes): each is two segments on the border
  // that meet at the tip, which must still weld shut. The finer torus leaves room for them.
  const SurfaceMesh mesh = scenes::squareTorus(32);
  BakeOptions o;
  o.resolution = 33;
  BakeReport report, none;
  bake(mesh, o, &report);
  o.cutAugmentations = 0;
  bake(mesh, o, &none);
  MESSAGE("square torus 32 at 33: " << report.augmentations << " augmentations, L2 stretch "
                                    << report.stretchBeforeAugment << " -> " << report.stretchFinal);
  CHECK(none.augmentations == 0);
  CHECK(none.stretchFinal == report.stretchBeforeAugment);
  CHECK(report.augmentations <= 3);
  CHECK(report.stretchFinal <= report.stretchBeforeAugment);
  if (report.augmentations > 0) {
    CHECK(report.stretchFinal < report.stretchBeforeAugment);
    CHECK(report.cutPaths == none.cutPaths + 2 * report.augmentations);
  }
  const Checked r = bakeAndCheck(mesh, 33, true);
  CHECK(r.flipped == 0);
  CHECK(r.mateMismatches == 0);
  CHECK(r.openEdges == 0);
  CHECK(r.openSpacings == 0);

  // The pipe hole's first cut stretches its rims; augmentation is taken there (1.67 -> 1.24).
  const SurfaceMesh pipe = scenes::pipeHole(16);
  BakeReport pipeReport;
  bake(pipe, BakeOptions{}, &pipeReport);
  CHECK(pipeReport.augmentations > 0);
  CHECK(pipeReport.stretchFinal < pipeReport.stretchBeforeAugment);
  for (int n : {33, 65}) {
    CAPTURE(n);
    const Checked p = bakeAndCheck(pipe, n, true);
    CHECK(p.flipped == 0);
    CHECK(p.mateMismatches == 0);
    CHECK(p.openEdges == 0);
  }
}

TEST_CASE("bake of a closed mesh is deterministic") {
  const SurfaceMesh mesh = scenes::squareTorus(16);
  BakeOptions o;
  o.resolution = 33;
  const GeometryImage a = bake(mesh, o), b = bake(mesh, o);
  CHECK(a.position.size() == b.position.size());
  CHECK(std::memcmp(a.position.data(), b.position.data(), a.position.size() * sizeof(glm::vec3)) == 0);
  CHECK(std::memcmp(a.normal.data(), b.normal.data(), a.normal.size() * sizeof(glm::vec3)) == 0);
  CHECK(a.flags == b.flags);
  CHECK(a.feature == b.feature);
}

TEST_CASE("bake: several components are refused with a clear error") {
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  std::vector<Triangle> t = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  for (int k = 0; k < 4; ++k) p.push_back(p[size_t(k)] + Vec3(5, 0, 0));
  for (int k = 0; k < 4; ++k) t.push_back({t[size_t(k)][0] + 4, t[size_t(k)][1] + 4, t[size_t(k)][2] + 4});
  const SurfaceMesh two = SurfaceMesh::build(p, t, "<two>");
  BakeOptions o;
  o.resolution = 17;
  try {
    bake(two, o);
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Topology);
    CHECK(std::string(e.what()).find("2 connected components") != std::string::npos);
  }
}

std::filesystem::path fandiskPath() { return sharedModels() / "fandisk.off"; }

TEST_CASE("fandisk: watertight, snapping beats the regular grid (skipped without the model)" *
          doctest::skip(!std::filesystem::exists(fandiskPath()))) {
  const std::filesystem::path path = fandiskPath();
  const SurfaceMesh mesh = readMesh(path.string());
  for (int n : {65}) {
    const Checked snapped = bakeAndCheck(mesh, n, true, 20000), plain = bakeAndCheck(mesh, n, false, 20000);
    MESSAGE("fandisk n=" << n << " recall " << snapped.recall << " vs no-snap " << plain.recall << ", open edges "
                         << snapped.openEdges << " / " << plain.openEdges);
    CHECK(snapped.flipped == 0);
    CHECK(snapped.mateMismatches == 0);
    CHECK(snapped.openEdges == 0);
    CHECK(plain.openEdges == 0);
    // Cut augmentation lowers the stretch for both, which helps the regular grid most (its recall
    // rose from 0.49 to 0.53 at 65): snapping still nearly doubles it.
    CHECK(snapped.recall >= 1.8 * plain.recall);
  }
}
