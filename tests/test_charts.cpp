// Multi-chart bakes (engine/charts, bakeCharts): segmentation of CAD-like solids, border
// spacings, and watertight reconstructions with every corner kept.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "bake/bake.h"
#include "charts/charts.h"
#include "core/error.h"
#include "eval/eval.h"
#include "features/features.h"
#include "io/io.h"
#include "remesh/remesh.h"
#include "scenes/solids.h"
#include "io/input_scene.h"
#include "repair/repair.h"
#include "shared_data.h"

using namespace gim;

namespace {

SurfaceMesh fromGrid(int nu, int nv, const auto& point, const char* name) {
  std::vector<Vec3> p;
  std::vector<Triangle> t;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) p.push_back(point(double(i) / nu, double(j) / nv));
  const auto at = [&](int i, int j) { return uint32_t(j * (nu + 1) + i); };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      t.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      t.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return SurfaceMesh::build(p, t, name);
}

double minAngle(const SurfaceMesh& m) {
  double least = 10;
  for (uint32_t f = 0; f < m.numFaces(); ++f) {
    const auto v = m.vertices(Face(f));
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = m.position(v[size_t(k)]), a = m.position(v[size_t((k + 1) % 3)]) - p, b = m.position(v[size_t((k + 2) % 3)]) - p;
      least = std::min(least, std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)));
    }
  }
  return least;
}

double totalArea(const SurfaceMesh& m) {
  double a = 0;
  for (uint32_t f = 0; f < m.numFaces(); ++f) a += m.faceArea(Face(f));
  return a;
}

bool planar(const SurfaceMesh& m, const ChartSet& set, uint32_t c) {
  Vec3 n0(0);
  for (uint32_t f = 0; f < m.numFaces(); ++f) {
    if (set.chartOf[f] != c) continue;
    const Vec3 n = m.faceNormal(Face(f));
    if (n0 == Vec3(0)) n0 = n;
    else if (glm::dot(n, n0) < std::cos(0.1 * std::numbers::pi / 180)) return false;
  }
  return true;
}

// The triangular prism (a wedge) over (0,0) (2,0) (0,1), z in [0, 1]: 6 vertices, 8 faces.
SurfaceMesh wedge() {
  const std::vector<Vec3> p{{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {0, 0, 1}, {2, 0, 1}, {0, 1, 1}};
  const std::vector<Triangle> t{{0, 2, 1}, {3, 4, 5}, {0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}, {2, 0, 3}, {2, 3, 5}};
  return SurfaceMesh::build(p, t, "<wedge>");
}

struct Outcome {
  EvalResult eval;
  size_t samples = 0, droppedCorners = 0, flippedParam = 0;
};

Outcome bakeAndEvaluate(const SurfaceMesh& mesh, size_t samples, ChartSet* set = nullptr, bool rectangles = false,
                        std::vector<ChartBake>* out = nullptr) {
  BakeOptions o;
  o.rectangles = rectangles;
  std::vector<ChartBake> charts = bakeCharts(mesh, o, samples, set);
  Outcome r;
  for (const ChartBake& c : charts) {
    r.samples += c.image.pixels();
    r.droppedCorners += c.report.snap.cornersDropped;
    r.flippedParam += c.report.flipped;
  }
  EvalOptions eo;
  eo.samplesPerMesh = 20000;
  r.eval = evaluate(mesh, remeshCharts(charts), eo);
  if (out) *out = std::move(charts);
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
  CHECK(r.samples <= 1089);  // every chart a disk: never over the budget
}

TEST_CASE("rectangles (experimental): the wedge's faces bake on W x H images of their border's samples, exactly") {
  // The wedge's faces (cut into convex pieces) keep their square's 4(n - 1) border spacings; a
  // chart whose corners land on more convex border points of a w x h rectangle (within a tenth
  // fewer samples than n x n) takes it. Planar faces on their planes: exact, watertight.
  const SurfaceMesh mesh = wedge();
  ChartSet squareSet, rectSet;
  std::vector<ChartBake> squares, rects;
  const Outcome a = bakeAndEvaluate(mesh, 1089, &squareSet, false, &squares);
  const Outcome r = bakeAndEvaluate(mesh, 1089, &rectSet, true, &rects);
  checkWatertight(r);
  CHECK(r.eval.psnr > 140);
  CHECK(r.eval.flippedShare == 0.0);
  REQUIRE(rects.size() == squares.size());
  size_t rectangles = 0;
  for (size_t c = 0; c < rects.size(); ++c) {
    CAPTURE(c);
    const GeometryImage &g = rects[c].image, &q = squares[c].image;
    CHECK(q.square());
    // The same border: 2 (w - 1) + 2 (h - 1) = 4 (n - 1), at most a tenth fewer samples.
    CHECK((g.width - 1) + (g.height - 1) == 2 * (q.width - 1));
    CHECK(double(g.pixels()) >= 0.9 * double(q.pixels()));
    rectangles += !g.square();
  }
  CHECK(rectangles >= 1);
  CHECK(r.samples < a.samples);
  MESSAGE(rectangles << " of " << rects.size() << " charts rectangular, " << r.samples << " samples (squares " << a.samples << ")");
}

TEST_CASE("mergeCharts: a sliver merges into its neighbour, its crease inside with nodes at both ends") {
  // A strip of 4 cells along x (at 0, 0.05, 0.5, 0.75, 1), the first one tilted by 45 degrees:
  // charts {cell 0}, {cell 1}, {cells 2, 3}. Only the sliver (area 0.05 sqrt 2) is a candidate;
  // it shares one path (the crease) with chart 1 only.
  const double xs[] = {0.0, 0.05, 0.5, 0.75, 1.0};
  const SurfaceMesh mesh = fromGrid(4, 1, [&](double u, double v) {
    const int i = int(std::lround(u * 4));
    return Vec3(xs[i], v, i == 0 ? 0.05 : 0.0);
  }, "<strip>");
  const Features features = detectFeatures(mesh);
  REQUIRE(features.numSharpEdges == 1);
  ChartSet set = chartSetOf(mesh, features, {0, 0, 1, 1, 2, 2, 2, 2}, 3);
  REQUIRE(set.count == 3);
  CHECK(set.crease == features.sharp);
  const auto spaced = [&](ChartSet& s) {
    assignChartSpacings(s, 0.25);
    return false;
  };
  const size_t merges = mergeCharts(mesh, features, set, spaced, [](const ChartSet& s, uint32_t c) { return s.area[c] < 0.1; });
  CHECK(merges == 1);
  CHECK(set.count == 2);
  CHECK(set.chartOf == std::vector<uint32_t>{0, 0, 0, 0, 1, 1, 1, 1});
  for (uint32_t c = 0; c < set.count; ++c) CHECK(set.disk[c]);
  // The crease is inside chart 0 now: no border, and its two ends (on the boundary) are nodes.
  const Halfedge crease = mesh.findHalfedge(Vertex(1), Vertex(6));
  REQUIRE(crease.valid());
  CHECK(features.sharp[SurfaceMesh::edge(crease).idx] == 1);
  CHECK(set.crease[SurfaceMesh::edge(crease).idx] == 0);
  CHECK(set.node[1] == 1);
  CHECK(set.node[6] == 1);
  CHECK(innerCreaseNodes(mesh, features.sharp, set.chartOf) == [&] {
    std::vector<uint8_t> nodes(mesh.numVertices(), 0);
    nodes[1] = nodes[6] = 1;
    return nodes;
  }());
  // Bad arguments.
  CHECK_THROWS_AS(chartSetOf(mesh, features, {0, 0, 1}, 2), Error);
  CHECK_THROWS_AS(chartSetOf(mesh, features, {0, 0, 1, 1, 2, 2, 2, 2}, 2), Error);
  CHECK_THROWS_AS(innerCreaseNodes(mesh, {1, 0}, set.chartOf), Error);
}

TEST_CASE("mergeCharts: merging stops where the last two charts would close up into an annulus") {
  // A square ring of 12 cells around a 2 x 2 hole, in four L-shaped quarters of 3 cells.
  std::vector<Vec3> points;
  for (int j = 0; j <= 4; ++j)
    for (int i = 0; i <= 4; ++i) points.push_back(Vec3(i, j, 0));
  std::vector<Triangle> tris;
  std::vector<uint32_t> labels;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      if (i >= 1 && i <= 2 && j >= 1 && j <= 2) continue;
      const auto at = [](int x, int y) { return uint32_t(y * 5 + x); };
      tris.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      tris.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
      const uint32_t quarter = i < 2 ? (j < 2 ? 0u : 3u) : (j < 2 ? 1u : 2u);
      labels.insert(labels.end(), {quarter, quarter});
    }
  const SurfaceMesh mesh = SurfaceMesh::build(points, tris, "<ring>");
  const Features features = detectFeatures(mesh);
  ChartSet set = chartSetOf(mesh, features, labels, 4);
  REQUIRE(set.count == 4);
  const size_t merges = mergeCharts(mesh, features, set, [](ChartSet& s) {
    assignChartSpacings(s, 1.0);
    return false;
  });
  CHECK(merges == 2);
  CHECK(set.count == 2);
  for (uint32_t c = 0; c < set.count; ++c) CHECK(set.disk[c]);
  // Merged until it fits: one merge, when 3 charts fit.
  ChartSet again = chartSetOf(mesh, features, labels, 4);
  CHECK(mergeCharts(mesh, features, again, [](ChartSet& s) {
    assignChartSpacings(s, 1.0);
    return s.count <= 3;
  }) == 1);
  CHECK(again.count == 3);
}

TEST_CASE("the tetrahedron: 4 charts, 6 paths, spacings follow the lengths") {
  const SurfaceMesh mesh = scenes::tetrahedron();
  ChartSet set = segmentCharts(mesh, detectFeatures(mesh));
  CHECK(set.count == 4);
  CHECK(set.paths.size() == 6);
  assignChartSpacings(set, 0.1);
  // Edges of length 1 (10 spacings) and sqrt 2 (14); each face's total raised to a multiple of 4.
  checkPerimeters(set);
  for (const ChartPath& p : set.paths) CHECK(p.spacings >= uint32_t(std::round(p.length / 0.1)));
  const std::vector<int> n = chartSizes(set);
  const std::vector<uint32_t> perimeter = chartPerimeters(set);
  for (uint32_t c = 0; c < set.count; ++c) CHECK(uint32_t(4 * (n[c] - 1)) == perimeter[c]);
  CHECK_THROWS_AS(assignChartSpacings(set, 0.0), Error);
  checkWatertight(bakeAndEvaluate(mesh, 2000));
  // Chart 0 at half the spacing: its paths take the finer spacing, the others keep theirs.
  const std::vector<double> scales{0.5, 1, 1, 1};
  assignChartSpacings(set, 0.1, scales);
  checkPerimeters(set);
  for (const ChartPath& p : set.paths) {
    const double h = p.left == 0 || p.right == 0 ? 0.05 : 0.1;
    CHECK(p.spacings >= uint32_t(std::round(p.length / h)));
    CHECK(p.spacings <= uint32_t(std::round(p.length / h)) + 4);
  }
  CHECK_THROWS_AS(assignChartSpacings(set, 0.1, {1.0, 1.0}), Error);
  // Every face flat: all scales 1.
  for (double scale : chartSpacingScales(mesh, set)) CHECK(scale == 1.0);
}

TEST_CASE("border paths: with a chord tolerance, a path gets a chord per 40 degrees it turns and chords within it") {
  const SurfaceMesh mesh = scenes::perforatedPlate(3, 2, 48);  // 5 round holes, rims of 48 edges
  ChartSet set = segmentCharts(mesh, detectFeatures(mesh));
  // The rims are split among the face's charts: arcs of k edges turn (k - 1) 7.5 degrees.
  std::vector<size_t> arcs;
  for (size_t i = 0; i < set.paths.size(); ++i) {
    const ChartPath& p = set.paths[i];
    double turning = 0;
    for (size_t v = 1; v + 1 < p.vertices.size(); ++v) {
      const Vec3 a = mesh.position(Vertex(p.vertices[v - 1])), b = mesh.position(Vertex(p.vertices[v])),
                 c = mesh.position(Vertex(p.vertices[v + 1]));
      turning += std::acos(std::clamp(glm::dot(glm::normalize(b - a), glm::normalize(c - b)), -1.0, 1.0));
    }
    CHECK(p.turning == doctest::Approx(turning).epsilon(1e-9));
    if (p.turning > 1) {
      arcs.push_back(i);
      CHECK(p.turning == doctest::Approx(double(p.vertices.size() - 2) * std::numbers::pi / 24).epsilon(1e-9));
    }
  }
  REQUIRE(arcs.size() >= 10);
  const auto turns = [&](size_t i) { return uint32_t(std::ceil(set.paths[i].turning / (40 * std::numbers::pi / 180) - 1e-9)); };
  const auto edges = [&](size_t i) { return uint32_t(set.paths[i].vertices.size() - 1); };
  // A spacing far beyond the plate: without a tolerance an arc gets 1 spacing (or what its chart's
  // minimum of 8 adds); with a loose one a chord per 40 degrees; with a tight one every edge.
  assignChartSpacings(set, 1e3, {}, 0);
  size_t short_ = 0;
  for (size_t i : arcs) short_ += set.paths[i].spacings < turns(i);
  CHECK(short_ > 0);
  assignChartSpacings(set, 1e3, {}, 1e9);
  checkPerimeters(set);
  for (size_t i : arcs) CHECK(set.paths[i].spacings >= turns(i));
  assignChartSpacings(set, 1e3, {}, 1e-9);
  checkPerimeters(set);
  for (size_t i : arcs) CHECK(set.paths[i].spacings >= edges(i));
  // In between, the arc estimate: m chords of an arc of length L turning T are off it by L T / (8 m^2).
  const ChartPath& arc = set.paths[arcs[0]];
  assignChartSpacings(set, 1e3, {}, arc.length * arc.turning / (8 * 12.0 * 12.0));
  CHECK(arc.spacings >= 12);
  CHECK(arc.spacings < arc.vertices.size() - 1);
  // Baked: the square torus of 32 segments at 289 samples. Its crease loops (32-gons) were
  // sampled with 3 chords each (recall 0.987, 55.3 dB); now with one per 40 degrees they turn.
  const SurfaceMesh torus = scenes::squareTorus(32);
  ChartSet baked;
  const Outcome r = bakeAndEvaluate(torus, 289, &baked);
  checkWatertight(r);  // recall >= 0.999 among the rest
  checkPerimeters(baked);
  CHECK(r.samples <= 289);
  CHECK(r.eval.psnr > 57);
  for (const ChartPath& p : baked.paths)
    CHECK(p.spacings >= std::min(uint32_t(p.vertices.size() - 1), uint32_t(std::ceil(p.turning / (40 * std::numbers::pi / 180) - 1e-9))));
}

TEST_CASE("the square torus and the pipe-hole: charts with holes are split into disks, borders still watertight") {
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
  CHECK_THROWS_AS(chartSizes(whole), Error);  // an annulus has no square image of its own
  // Split into disks: each annulus into pieces, every chart a disk.
  const ChartSet split = segmentCharts(torus, features);
  CHECK(split.count > 7);
  for (uint32_t c = 0; c < split.count; ++c) CHECK(split.disk[c]);
}

TEST_CASE("measured spacings: the pipe-hole's second bake errs less in the same budget, planar faces need none") {
  // Refinement moves samples to the charts that err most: the hole's curved wall gains, the
  // cube's planar faces (exact either way) give samples up. Checked against the mesh by an
  // independent evaluation, not only the bake's own per-chart measure.
  const SurfaceMesh mesh = scenes::pipeHole(16);
  BakeOptions once, refined;
  once.refineSpacings = false;
  SpacingRefinement info;
  const std::vector<ChartBake> a = bakeCharts(mesh, once, 1089);
  const std::vector<ChartBake> b = bakeCharts(mesh, refined, 1089, nullptr, &info);
  CHECK(info.tried);
  REQUIRE(info.kept);
  CHECK(info.after < info.before);
  CHECK(info.flippedAfter <= info.flippedBefore);
  REQUIRE(a.size() == b.size());  // the same charts, other sizes
  size_t samplesA = 0, samplesB = 0, changed = 0;
  for (size_t c = 0; c < a.size(); ++c) {
    samplesA += a[c].image.pixels(), samplesB += b[c].image.pixels();
    changed += a[c].image.width != b[c].image.width;
  }
  CHECK(samplesB <= 1089);
  CHECK(changed > 0);
  EvalOptions eo;
  eo.samplesPerMesh = 20000;
  const EvalResult ea = evaluate(mesh, remeshCharts(a), eo), eb = evaluate(mesh, remeshCharts(b), eo);
  CHECK(eb.psnr > ea.psnr + 1);  // 59.3 -> 61.9 dB when written
  CHECK(eb.openEdges == 0);
  CHECK(eb.nonManifoldEdges == 0);
  MESSAGE("pipe-hole at 1089: " << ea.psnr << " dB (" << samplesA << " samples) -> " << eb.psnr << " dB (" << samplesB << ")");
  // The wedge's planar faces come out exact: nothing to refine, no second bake.
  SpacingRefinement flat;
  bakeCharts(wedge(), refined, 1089, nullptr, &flat);
  CHECK_FALSE(flat.tried);
  CHECK_FALSE(flat.kept);
}

TEST_CASE("splitCharts: a chart becomes disks of its own faces, the others keep theirs, the new borders are no creases") {
  const SurfaceMesh torus = scenes::squareTorus(16);
  const Features features = detectFeatures(torus);
  const ChartSet set = segmentCharts(torus, features);
  uint32_t big = 0;  // the largest chart
  for (uint32_t c = 1; c < set.count; ++c)
    if (set.area[c] > set.area[big]) big = c;
  const ChartSet split = splitCharts(torus, features, set, {big});
  CHECK(split.count >= set.count + 1);
  for (uint32_t c = 0; c < split.count; ++c) CHECK(split.disk[c]);
  // Every other chart keeps its faces under one label of its own; the split one's faces take the rest.
  // One piece keeps the chart's number, the others are numbered after the last chart, and every
  // such number is used; the pieces' areas add up to the chart's.
  std::vector<uint8_t> used(split.count, 0);
  for (uint32_t f = 0; f < torus.numFaces(); ++f) {
    const uint32_t before = set.chartOf[f], after = split.chartOf[f];
    used[after] = 1;
    if (before == big)
      CHECK((after == big || after >= set.count));
    else
      CHECK(after == before);  // the others keep their numbers
  }
  CHECK(used[big]);
  double pieces = split.area[big];
  for (uint32_t c = set.count; c < split.count; ++c) {
    CHECK(used[c]);
    pieces += split.area[c];
  }
  CHECK(pieces == doctest::Approx(set.area[big]).epsilon(1e-12));
  // The borders between the pieces are not creases; every other edge keeps its flag.
  size_t newBorders = 0;
  for (uint32_t e = 0; e < torus.numEdges(); ++e) {
    const Edge edge(e);
    const Face f0 = torus.face(torus.halfedge(edge, 0)), f1 = torus.face(torus.halfedge(edge, 1));
    if (set.chartOf[f0.idx] == big && set.chartOf[f1.idx] == big && split.chartOf[f0.idx] != split.chartOf[f1.idx]) {
      ++newBorders;
      CHECK(split.crease[e] == 0);
    } else {
      CHECK(split.crease[e] == set.crease[e]);
    }
  }
  CHECK(newBorders > 0);
  ChartSet spaced = split;  // the pieces take spacings like any chart set
  assignChartSpacings(spaced, 0.25);
  checkPerimeters(spaced);
  // Deterministic; bad input named.
  CHECK(splitCharts(torus, features, set, {big}).chartOf == split.chartOf);
  CHECK(splitCharts(torus, features, set, {}).chartOf == set.chartOf);
  CHECK_THROWS_AS(splitCharts(torus, features, set, {set.count}), Error);
  CHECK_THROWS_AS(splitCharts(wedge(), detectFeatures(wedge()), set, {0}), Error);
}

TEST_CASE("folded charts: the rocker arm's charts that fold at 65^2 are split, and fold a sixth as much (skipped without ../shared/data)" *
          doctest::skip(!std::filesystem::exists(sharedModels() / "rocker_arm_2500.off"))) {
  // At 65^2, 8 of the rocker arm's charts folded (the worst, 16 x 16 with 5 corners, over 2.5% of
  // its area: its border shears against an inner crease beside it): 1.44e-3 of the part's area
  // with 200000 samples, 62.0 dB. Each is split in two and the charts baked again (with their
  // own measured spacings): 1.6e-4, 62.0 dB, when written (read without repair; gim bake repairs
  // it first and splits 8: 2.5e-4).
  const SurfaceMesh mesh = readMesh((sharedModels() / "rocker_arm_2500.off").string());
  BakeOptions o;
  SpacingRefinement info;
  const std::vector<ChartBake> charts = bakeCharts(mesh, o, 4225, nullptr, &info);
  REQUIRE(info.split > 0);
  CHECK(info.flippedAfter < info.flippedUnsplit / 4);
  CHECK(info.psnrSplit >= info.psnrUnsplit - 0.5);  // at most 0.5 dB lower PSNR than without the split
  size_t samples = 0;
  for (const ChartBake& c : charts) samples += c.image.pixels();
  CHECK(samples <= 4225);
  EvalOptions eo;
  eo.samplesPerMesh = 200000;
  const EvalResult r = evaluate(mesh, remeshCharts(charts), eo);
  MESSAGE(info.split << " charts split, " << charts.size() << " charts: PSNR " << r.psnr << " dB, flipped " << r.flippedShare);
  CHECK(r.flippedShare <= 4e-4);
  CHECK(r.psnr > 61.5);
  CHECK(r.openEdges == 0);
  CHECK(r.nonManifoldEdges == 0);
  // A part whose charts do not fold splits none: the pipe-hole.
  SpacingRefinement none;
  bakeCharts(scenes::pipeHole(16), o, 1089, nullptr, &none);
  CHECK(none.measured);
  CHECK(none.split == 0);
}

TEST_CASE("planar cuts: square holes and long strips become convex, squarish pieces") {
  // A slab's top face with 2 square holes: its 8 reflex corners are cut along the holes' sides.
  const SurfaceMesh slab = scenes::holedSlab(2);
  const PlanarCuts cuts = cutCharts(slab, 30.0, 256, 0.1);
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
  CHECK(cutCharts(scenes::tetrahedron(), 30.0, 256, 0.1).cuts == 0);
  CHECK(cutCharts(slab, 30.0, 0, 0.1).cuts == 0);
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
    REQUIRE(a[c].image.width == b[c].image.width);
    REQUIRE(a[c].image.height == b[c].image.height);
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

TEST_CASE("flipPlanarChart: a CAD fan of needles on a planar face becomes its Delaunay triangulation") {
  // A 16 x 1 rectangle with 17 vertices on its bottom side, fanned from its top-left corner: the
  // triangles near the right end have angles of a quarter degree.
  std::vector<Vec3> p;
  for (int i = 0; i <= 16; ++i) p.push_back({double(i), 0, 0});
  p.push_back({16, 1, 0});
  p.push_back({0, 1, 0});
  std::vector<Triangle> t;
  for (uint32_t i = 0; i < 16; ++i) t.push_back({18, i, i + 1});
  t.push_back({18, 16, 17});
  const SurfaceMesh fan = SurfaceMesh::build(p, t, "<fan>");
  const ChartSet set = segmentCharts(fan, detectFeatures(fan));
  REQUIRE(set.count == 1);
  ChartMesh chart = extractChart(fan, set, 0);
  const double before = minAngle(chart.mesh);
  CHECK(before < 1.0 * std::numbers::pi / 180);
  std::vector<std::pair<uint32_t, uint32_t>> boundary;
  for (uint32_t e = 0; e < chart.mesh.numEdges(); ++e)
    if (chart.mesh.isBoundary(Edge(e))) {
      const uint32_t a = chart.mesh.toVertex(chart.mesh.halfedge(Edge(e), 0)).idx, b = chart.mesh.toVertex(chart.mesh.halfedge(Edge(e), 1)).idx;
      boundary.push_back({std::min(a, b), std::max(a, b)});
    }
  std::sort(boundary.begin(), boundary.end());
  const size_t flips = flipPlanarChart(chart);
  CHECK(flips > 0);
  CHECK(chart.mesh.numFaces() == fan.numFaces());
  CHECK(chart.mesh.numVertices() == fan.numVertices());
  CHECK(totalArea(chart.mesh) == doctest::Approx(totalArea(fan)).epsilon(1e-12));
  CHECK(minAngle(chart.mesh) > 3 * before);
  std::vector<std::pair<uint32_t, uint32_t>> after;
  for (uint32_t e = 0; e < chart.mesh.numEdges(); ++e) {
    const Edge edge(e);
    const uint32_t a = chart.mesh.toVertex(chart.mesh.halfedge(edge, 0)).idx, b = chart.mesh.toVertex(chart.mesh.halfedge(edge, 1)).idx;
    if (chart.mesh.isBoundary(edge)) {
      after.push_back({std::min(a, b), std::max(a, b)});
      continue;
    }
    // Delaunay: the two angles opposite every inner edge add up to at most pi.
    double sum = 0;
    for (int i = 0; i < 2; ++i) {
      const Halfedge h = chart.mesh.halfedge(edge, i);
      const Vec3 c = chart.mesh.position(chart.mesh.toVertex(chart.mesh.next(h)));
      const Vec3 u = chart.mesh.position(chart.mesh.fromVertex(h)) - c, v = chart.mesh.position(chart.mesh.toVertex(h)) - c;
      sum += std::atan2(glm::length(glm::cross(u, v)), glm::dot(u, v));
    }
    CHECK(sum <= std::numbers::pi + 1e-9);
  }
  std::sort(after.begin(), after.end());
  CHECK(after == boundary);  // the border paths are untouched
  for (uint32_t f = 0; f < chart.mesh.numFaces(); ++f) CHECK(chart.mesh.faceNormal(Face(f)).z > 0.99);
  // Kept edges are not flipped; a face off the plane stops it all.
  ChartMesh kept = extractChart(fan, set, 0);
  std::vector<std::pair<uint32_t, uint32_t>> inner;
  for (uint32_t i = 1; i < 17; ++i) inner.push_back({i, 18});
  CHECK(flipPlanarChart(kept, inner) == 0);
  p[18].z = 0.5;
  const SurfaceMesh tent = SurfaceMesh::build(p, t, "<tent>");
  ChartMesh bent = extractChart(tent, segmentCharts(tent, detectFeatures(tent), {}, false), 0);
  CHECK(flipPlanarChart(bent) == 0);
}

TEST_CASE("chartSpacingScales: finer on the curved wall of a hole, coarser on the planar faces") {
  const SurfaceMesh mesh = scenes::pipeHole(16);
  const ChartSet set = segmentCharts(mesh, detectFeatures(mesh));
  const std::vector<double> scales = chartSpacingScales(mesh, set);
  REQUIRE(scales.size() == set.count);
  size_t curved = 0;
  for (uint32_t c = 0; c < set.count; ++c) {
    CAPTURE(c);
    if (planar(mesh, set, c)) {
      CHECK(scales[c] == 2.0);
    } else {
      ++curved;
      CHECK(scales[c] >= 0.5);
      CHECK(scales[c] <= 1.0);
    }
  }
  CHECK(curved >= 1);
  CHECK_THROWS_AS(chartSpacingScales(scenes::tetrahedron(), set), Error);
}

TEST_CASE("planar cuts: a planar face blended by a shallow bend is a chart of its own") {
  // Two 2 x 2 planar squares meeting at a 20 degree bend (not sharp): one smooth region, two
  // planar patches, bordered off from each other.
  const double a = 20 * std::numbers::pi / 180;
  const SurfaceMesh bent = fromGrid(16, 8, [&](double u, double v) {
    const double x = 4 * u, y = 2 * v;
    return x <= 2 ? Vec3(x, y, 0) : Vec3(2 + (x - 2) * std::cos(a), y, (x - 2) * std::sin(a));
  }, "<bent plate>");
  CHECK(segmentCharts(bent, detectFeatures(bent), {}, false).count == 1);
  const PlanarCuts cuts = cutCharts(bent, 30.0, 256, 0.05);
  CHECK(cuts.borders.size() == 8);  // the bend line's 8 edges
  const ChartSet set = segmentCharts(cuts.mesh, detectFeatures(cuts.mesh), {}, false, cuts.borders);
  CHECK(set.count == 2);
  for (uint32_t c = 0; c < set.count; ++c) CHECK(planar(cuts.mesh, set, c));
  // Patches narrower than 5 x minWidth stay in the region.
  CHECK(cutCharts(bent, 30.0, 256, 0.5).borders.empty());
}

TEST_CASE("planar cuts: a planar face with a round hole is cut through the hole into disks") {
  // A 4 x 4 square around a 16-gon hole of radius 1, the ring between them in quads.
  std::vector<Vec3> p;
  std::vector<Triangle> t;
  for (int k = 0; k < 16; ++k) {
    const double th = 2 * std::numbers::pi * k / 16, c = std::cos(th), s = std::sin(th);
    p.push_back({c, s, 0});
    const double r = 2 / std::max(std::abs(c), std::abs(s));
    p.push_back({r * c, r * s, 0});
  }
  for (uint32_t k = 0; k < 16; ++k) {
    const uint32_t i0 = 2 * k, o0 = 2 * k + 1, i1 = (2 * k + 2) % 32, o1 = (2 * k + 3) % 32;
    t.push_back({i0, o0, o1});
    t.push_back({i0, o1, i1});
  }
  const SurfaceMesh ring = SurfaceMesh::build(p, t, "<holed square>");
  const PlanarCuts cuts = cutCharts(ring, 30.0, 256, 0.05);
  CHECK(cuts.cuts >= 1);
  CHECK(totalArea(cuts.mesh) == doctest::Approx(totalArea(ring)).epsilon(1e-12));
  const ChartSet set = segmentCharts(cuts.mesh, detectFeatures(cuts.mesh), {}, false, cuts.borders);
  CHECK(set.count >= 2);
  for (uint32_t c = 0; c < set.count; ++c) {
    CHECK(set.disk[c]);
    CHECK(planar(cuts.mesh, set, c));
  }
}

TEST_CASE("planar cuts: a face with a round notch is cut through the notch's middle, a ring sector is not") {
  // Rays from the notch's centre (0, 1.2), angle pi + pi u, from the arc (radius 0.6) out to the
  // rectangle [-1, 1] x [0, 1.2]: 6 corners, and a concave run of 15 x 11.25 degrees between two.
  const auto rayToBox = [](double th) {
    const Vec2 d(std::cos(th), std::sin(th));
    double t = std::numeric_limits<double>::max();
    if (d.x < -1e-12) t = std::min(t, -1 / d.x);
    if (d.x > 1e-12) t = std::min(t, 1 / d.x);
    if (d.y < -1e-12) t = std::min(t, -1.2 / d.y);
    return t;
  };
  const SurfaceMesh notched = fromGrid(16, 4, [&](double u, double v) {
    const double th = std::numbers::pi * (1 + u), r = 0.6 + v * (rayToBox(th) - 0.6);
    return Vec3(r * std::cos(th), 1.2 + r * std::sin(th), 0);
  }, "<notched face>");
  const PlanarCuts cuts = cutCharts(notched, 30.0, 256, 0.05);
  CHECK(cuts.cuts >= 1);
  CHECK(totalArea(cuts.mesh) == doctest::Approx(totalArea(notched)).epsilon(1e-12));
  // The first cut: the plane x = 0 through the notch's deepest point (0, 0.6), down to (0, 0).
  double onAxis = 0;
  for (auto [a, b] : cuts.borders) {
    const Vec3 pa = cuts.mesh.position(Vertex(a)), pb = cuts.mesh.position(Vertex(b));
    if (std::abs(pa.x) < 1e-9 && std::abs(pb.x) < 1e-9) onAxis += std::abs(pa.y - pb.y);
  }
  CHECK(onAxis == doctest::Approx(0.6).epsilon(1e-9));
  const ChartSet set = segmentCharts(cuts.mesh, detectFeatures(cuts.mesh), {}, false, cuts.borders);
  CHECK(set.count >= 2);
  for (uint32_t c = 0; c < set.count; ++c) CHECK(set.disk[c]);

  // A ring sector of 200 degrees has such a run facing a convex side that bends with it, and
  // only 4 corners: no cut. (Not half a ring: its 2R x R extent sits on the threshold of the
  // cut across long regions.)
  const SurfaceMesh sector = fromGrid(16, 4, [&](double u, double v) {
    const double th = std::numbers::pi * (1 + u) + (u - 0.5) * std::numbers::pi / 9, r = 0.6 + 0.4 * v;
    return Vec3(r * std::cos(th), r * std::sin(th), 0);
  }, "<ring sector>");
  CHECK(cutCharts(sector, 30.0, 256, 0.05).cuts == 0);
  // Nor is a face smaller than 64 square spacings (1.83 < 64 x 0.2^2; 64 x 0.16^2 = 1.64 is cut).
  CHECK(cutCharts(notched, 30.0, 256, 0.2).cuts == 0);
  CHECK(cutCharts(notched, 30.0, 256, 0.16).cuts >= 1);
}

TEST_CASE("planar cuts: a plate with a grid of round holes is cut along its rows, and bakes watertight") {
  // 6 x 4 cells, 23 holes of 48 segments fanned as a CAD export fans them: genus 23.
  const SurfaceMesh plate = scenes::perforatedPlate();
  REQUIRE(plate.eulerCharacteristic() == -44);
  // The hole cuts of the two faces run along the rows and columns, through the centres: the
  // border principal axis of a piece was a few degrees off them (the holes' polygons weigh in)
  // and a cut across it met the next holes off their centres, leaving notches with acute corners
  // that folded (0 of 1046 border edges on such lines). The cuts through the middles of the half
  // holes they leave run through the centres too, along the diagonals of the quarters; the strip
  // cuts that follow may be oblique.
  const PlanarCuts cuts = cutCharts(plate, 30.0, 256, 0.05);
  size_t onFaces = 0, alongRows = 0, throughCentres = 0;
  for (auto [a, b] : cuts.borders) {
    const Vec3 pa = cuts.mesh.position(Vertex(a)), pb = cuts.mesh.position(Vertex(b));
    if (pa.z != pb.z || (pa.z != 0 && pa.z != 0.4)) continue;  // on a wall
    ++onFaces;
    const bool alongX = std::abs(pa.y - pb.y) < 1e-9, alongY = std::abs(pa.x - pb.x) < 1e-9;
    const double at = alongX ? pa.y : pa.x;
    alongRows += (alongX || alongY) && std::abs(at - std::floor(at) - 0.5) < 1e-9;
    // The edge's line passes through the centre of the cell of its midpoint.
    const Vec2 a2(pa), d = Vec2(pb) - a2, mid = a2 + 0.5 * d;
    const Vec2 centre(std::floor(mid.x) + 0.5, std::floor(mid.y) + 0.5), r = centre - a2;
    throughCentres += std::abs(d.x * r.y - d.y * r.x) <= 1e-9 * glm::length(d);
  }
  MESSAGE(onFaces << " border edges on the faces, " << alongRows << " along rows and columns through hole centres, "
                  << throughCentres << " on any line through one");
  CHECK(onFaces > 0);
  CHECK(alongRows > 0);
  CHECK(throughCentres >= onFaces / 2);
  CHECK(throughCentres > alongRows);  // the half holes' cuts (equal without them)
  ChartSet set;
  const Outcome r = bakeAndEvaluate(plate, 4225, &set);
  checkWatertight(r);
  checkPerimeters(set);
  MESSAGE(set.count << " charts, PSNR " << r.eval.psnr << ", flipped share " << r.eval.flippedShare);
  CHECK(r.eval.flippedShare <= 1e-4);  // 7e-3 with the principal-axis cuts, 6e-4 without pass 4
  CHECK(r.eval.psnr > 58);            // 56.9 with them
}

TEST_CASE("a plate with 8- and 12-sided holes: charts bordered by sharper edges where the facets' charts do not fit") {
  // Every edge of a hole's wall is sharp (45 and 30 degrees): 591 and 520 charts, needing 11941
  // and 9627 samples at 4225. Bordered at 50 degrees instead, each wall is one tube (cut open
  // into two disks) whose facet edges are snapped inside it; its rims get nodes where they meet.
  // The single chart of either plate folds over a fifth of its area (flipped share 0.21).
  for (int segments : {8, 12}) {
    CAPTURE(segments);
    const SurfaceMesh plate = scenes::perforatedPlate(6, 4, segments);
    ChartSet set;
    BakeOptions o;
    const std::vector<ChartBake> charts = bakeCharts(plate, o, 4225, &set);
    size_t samples = 0, dropped = 0;
    for (const ChartBake& c : charts) samples += c.image.pixels(), dropped += c.report.snap.cornersDropped;
    CHECK(samples <= 4225);
    CHECK(dropped == 0);
    checkPerimeters(set);
    size_t inner = 0;
    for (uint32_t c = 0; c < set.count; ++c) CHECK(set.disk[c]);
    for (const ChartPath& p : set.paths) inner += p.right == kInvalid;
    CHECK(inner == 0);  // closed: every border has two charts
    EvalOptions eo;
    eo.samplesPerMesh = 20000;
    const EvalResult e = evaluate(plate, remeshCharts(charts), eo);
    MESSAGE(set.count << " charts, PSNR " << e.psnr << ", recall " << e.sharpRecall << ", flipped " << e.flippedShare);
    CHECK(e.openEdges == 0);
    CHECK(e.nonManifoldEdges == 0);
    CHECK(e.flippedShare <= 1e-4);
    CHECK(e.psnr > 60);  // 63.4 and 64.6; 43.6 and 41.4 dB for the single chart
    // 0.942 and 0.815: the walls' facet edges, snapped inside their tubes, are not all recalled
    // (the 12-gon's lie at the threshold itself, 30 degrees: round-off decides which are sharp).
    CHECK(e.sharpRecall > (segments == 8 ? 0.9 : 0.7));
  }
}

TEST_CASE("segmentCharts: a long curved strip is split along its length, a short one is not") {
  // A quarter cylinder of radius 1: 20 long (aspect about 12.7) and 3 long (aspect 1.9).
  for (double length : {20.0, 3.0}) {
    CAPTURE(length);
    const SurfaceMesh strip = fromGrid(8, int(4 * length), [&](double u, double v) {
      const double th = u * std::numbers::pi / 2;
      return Vec3(std::cos(th), std::sin(th), length * v);
    }, "<strip>");
    const ChartSet set = segmentCharts(strip, detectFeatures(strip));
    for (uint32_t c = 0; c < set.count; ++c) CHECK(set.disk[c]);
    if (length > 10) {
      CHECK(set.count >= 7);  // ceil(12.7 / 2)
    } else {
      CHECK(set.count == 1);
    }
  }
}

namespace {

// A cylinder of radius 1 along z, `segments` around and `rings` + 1 rings from z = 0 to
// `length`; `capped`: closed by a fan at each end (a round bar, as CAD parts have them).
SurfaceMesh cylinder(int segments, int rings, double length, bool capped) {
  std::vector<Vec3> p;
  std::vector<Triangle> t;
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const double th = 2 * std::numbers::pi * i / segments;
      p.push_back({std::cos(th), std::sin(th), length * j / rings});
    }
  const auto at = [&](int i, int j) { return uint32_t(j * segments + (i % segments)); };
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      t.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      t.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  if (capped) {
    const uint32_t bottom = uint32_t(p.size()), top = bottom + 1;
    p.push_back({0, 0, 0});
    p.push_back({0, 0, length});
    for (int i = 0; i < segments; ++i) {
      t.push_back({bottom, at(i + 1, 0), at(i, 0)});
      t.push_back({top, at(i, rings), at(i + 1, rings)});
    }
  }
  return SurfaceMesh::build(p, t, "<cylinder>");
}

}  // namespace

TEST_CASE("cutCharts: a tube is opened lengthwise into two disks, a long one then cut across") {
  // Radius 1, 16 segments: each half is pi wide. 4 long, the halves are squarish (aspect 1.3);
  // 30 long (9.5), each is cut in the middle, and again (4.8 > 4), into pieces 7.5 long (2.4).
  for (auto [length, pieces] : {std::pair(4.0, 2u), std::pair(30.0, 8u)}) {
    CAPTURE(length);
    const SurfaceMesh tube = cylinder(16, int(2 * length), length, false);
    const PlanarCuts cuts = cutCharts(tube, 30.0, 256, 0.1);
    CHECK(cuts.cuts == pieces - 1);
    CHECK(totalArea(cuts.mesh) == doctest::Approx(totalArea(tube)).epsilon(1e-12));
    const ChartSet set = segmentCharts(cuts.mesh, detectFeatures(cuts.mesh), {}, false, cuts.borders);
    REQUIRE(set.count == pieces);
    for (uint32_t c = 0; c < set.count; ++c) {
      CHECK(set.disk[c]);
      // The 16-gon is symmetric about every plane through its axis and its middle: equal pieces.
      CHECK(set.area[c] == doctest::Approx(totalArea(tube) / pieces).epsilon(1e-9));
    }
  }
  // Too narrow to cut across (minWidth over the half's width): the two halves only.
  CHECK(cutCharts(cylinder(16, 60, 30.0, false), 30.0, 256, 4.0).cuts == 1);
}

TEST_CASE("a round bar bakes into 4 charts, watertight, every crease kept, nothing folded") {
  // Two planar caps and the wall, opened into two half cylinders (8 / pi = 2.5 long: not cut).
  const SurfaceMesh bar = cylinder(32, 16, 8.0, true);
  ChartSet set;
  const Outcome r = bakeAndEvaluate(bar, 4225, &set);
  CHECK(set.count == 4);
  CHECK(r.samples <= 4225);
  checkWatertight(r);
  checkPerimeters(set);
  CHECK(r.eval.flippedShare <= 1e-4);
}

TEST_CASE("cutCharts: a crease that fades out inside a face is continued to the boundary") {
  // The unit square, 20 x 20 quads, folded along y = 1/2 by z = |y - 1/2| (a - b x): the fold's
  // dihedral angle 2 atan(a - b x) falls below 30 degrees where a - b x < tan 15 degrees (and
  // stays below it up to x = 1). With a = 1, b = 1.1 the crease runs from the boundary at x = 0
  // to x = 0.65 and ends inside; its continuation to x = 1 (0.35) is shorter than it.
  const auto fold = [](double a, double b) {
    return fromGrid(20, 20, [a, b](double u, double v) { return Vec3(u, v, std::abs(v - 0.5) * (a - b * u)); },
                    "<fading fold>");
  };
  const SurfaceMesh mesh = fold(1.0, 1.1);
  const Features features = detectFeatures(mesh);
  CHECK(features.numSharpEdges == 13);  // x in [0, 0.65]
  CHECK(segmentCharts(mesh, features, {}, false).count == 1);
  const PlanarCuts cuts = cutCharts(mesh, 30.0, 256, 0.05);
  CHECK(cuts.cuts == 0);
  // The continuation: the 7 edges on y = 1/2 from x = 0.65 to 1 (grid vertex (i, 10) is 10 * 21 + i).
  std::vector<std::pair<uint32_t, uint32_t>> expected;
  for (uint32_t i = 13; i < 20; ++i) expected.push_back({210 + i, 210 + i + 1});
  CHECK(cuts.borders == expected);
  const ChartSet set = segmentCharts(cuts.mesh, detectFeatures(cuts.mesh), {}, false, cuts.borders);
  CHECK(set.count == 2);
  // A crease shorter than 4 x minWidth, or than its continuation, is left as it is.
  CHECK(cutCharts(mesh, 30.0, 256, 0.2).borders.empty());
  const SurfaceMesh shorter = fold(0.5, 0.5);  // sharp for x in [0, 0.45]: 0.55 to go
  CHECK(detectFeatures(shorter).numSharpEdges == 9);
  CHECK(cutCharts(shorter, 30.0, 256, 0.05).borders.empty());
}

TEST_CASE("segmentCharts: regions that pinch at a vertex end as disks, the parts bake watertight (skipped without ../shared/data)" *
          doctest::skip(!std::filesystem::exists(sharedModels() / "rocker_arm_2500.off") ||
                        !std::filesystem::exists(sharedModels() / "sharp_sphere.off"))) {
  // On these scans and CAD parts the farthest-point pieces of some regions stay pinched at a
  // vertex for every k up to 256 (before: the chart stayed one, and its extraction failed on the
  // non-manifold vertex). The bisection then splits each pinch apart.
  for (const char* name : {"rocker_arm_2500.off", "sharp_sphere.off"}) {
    CAPTURE(std::string(name));
    const SurfaceMesh mesh = readMesh((sharedModels() / name).string());
    ChartSet set;
    const Outcome r = bakeAndEvaluate(mesh, 4225, &set);
    CHECK(r.samples <= 4225);
    for (uint32_t c = 0; c < set.count; ++c) CHECK(set.disk[c]);
    CHECK(r.eval.openEdges == 0);
    CHECK(r.eval.nonManifoldEdges == 0);
    CHECK(r.eval.sharpRecall >= 0.8);
    MESSAGE(std::string(name) << ": " << set.count << " charts, " << r.samples << " samples, PSNR " << r.eval.psnr << " dB");
  }
}

TEST_CASE("CAD parts: a face with a half hole is cut through it, and its grid no longer folds (skipped without ../shared/data)" *
          doctest::skip(!std::filesystem::exists(sharedModels() / "trimesh_angle_block.obj"))) {
  // The angle block's sloped face, cut through its hole, keeps half the hole as a notch between
  // two corners of its border: mapped onto one side of the square with them, its grid folded over
  // 9% of that half at 129^2 (the part's flipped share 2.7e-3 at 65^2, 6.2e-3 at 129^2; PSNR at
  // 65^2 67.1 dB). The part is open (4 boundary loops): its open edges are its boundary's.
  const InputScene scene = readScene((sharedModels() / "trimesh_angle_block.obj").string());
  REQUIRE(scene.meshes.size() == 1);
  REQUIRE(scene.meshes[0].primitives.size() == 1);
  const InputPrimitive& prim = scene.meshes[0].primitives[0];
  std::vector<RepairedComponent> parts = repairSoup(prim.points, prim.triangles, "trimesh_angle_block.obj");
  REQUIRE(parts.size() == 1);
  ChartSet set;
  const Outcome r = bakeAndEvaluate(parts[0].mesh, 4225, &set);
  MESSAGE(set.count << " charts, " << r.samples << " samples, PSNR " << r.eval.psnr << " dB, flipped " << r.eval.flippedShare);
  CHECK(r.samples <= 4225);
  CHECK(r.eval.nonManifoldEdges == 0);
  CHECK(r.eval.flippedShare <= 2e-4);
  CHECK(r.eval.psnr > 70);
}

TEST_CASE("a starved tube: two charts' corner quads never share a diagonal (skipped without ../shared/data)" *
          doctest::skip(!std::filesystem::exists(sharedModels() / "trimesh_round.obj"))) {
  // The round bar at 17^2: the halves of its tube, cut across 0.006 apart, get one spacing for
  // each half rim, and both halves' corner quads spanned the same chord: four triangles on one
  // edge after welding. The later quad now takes its other diagonal.
  const SurfaceMesh mesh = readMesh((sharedModels() / "trimesh_round.obj").string());
  ChartSet set;
  const Outcome r = bakeAndEvaluate(mesh, 289, &set);
  MESSAGE(set.count << " charts, " << r.samples << " samples");
  CHECK(r.samples <= 289);
  CHECK(r.eval.openEdges == 0);
  CHECK(r.eval.nonManifoldEdges == 0);
}

TEST_CASE("bakeCharts over the budget: the plan that needs the fewest samples, at what it needs, within chartsCeiling") {
  // The slab of genus 10 at 33^2: no plan fits 1089 samples. With a ceiling the cheapest plan is
  // fitted to what it needs; a ceiling one below the total baked cannot afford it (the plan
  // needs at least what it bakes with), and no ceiling keeps the error.
  const SurfaceMesh slab = scenes::holedSlab(10);
  BakeOptions o;
  CHECK_THROWS_AS(bakeCharts(slab, o, 1089), Error);
  o.chartsCeiling = 65 * 65 - 1;
  const std::vector<ChartBake> charts = bakeCharts(slab, o, 1089);
  size_t total = 0;
  for (const ChartBake& c : charts) total += c.image.pixels();
  CHECK(total > 1089);
  CHECK(total <= o.chartsCeiling);
  EvalOptions eo;
  eo.samplesPerMesh = 20000;
  const EvalResult r = evaluate(slab, remeshCharts(charts), eo);
  CHECK(r.openEdges == 0);
  CHECK(r.nonManifoldEdges == 0);
  // Deterministic: the same charts again.
  const std::vector<ChartBake> again = bakeCharts(slab, o, 1089);
  REQUIRE(again.size() == charts.size());
  for (size_t c = 0; c < charts.size(); ++c) CHECK(again[c].image.position == charts[c].image.position);
  o.chartsCeiling = total - 1;
  CHECK_THROWS_AS(bakeCharts(slab, o, 1089), Error);
  // Within the budget the ceiling changes nothing.
  BakeOptions plain;
  o.chartsCeiling = 65 * 65 - 1;
  const std::vector<ChartBake> a = bakeCharts(slab, plain, 4225), b = bakeCharts(slab, o, 4225);
  REQUIRE(a.size() == b.size());
  for (size_t c = 0; c < a.size(); ++c) CHECK(a[c].image.position == b[c].image.position);
  MESSAGE(charts.size() << " charts, " << total << " samples, " << r.psnr << " dB");
}

TEST_CASE("CAD parts: slivers merge into their neighbours, and where no plan fits the charts merge (skipped without ../shared/data)" *
          doctest::skip(!std::filesystem::exists(sharedModels() / "block.off"))) {
  // block.off at 33^2: its 114 face charts need at least 2605 samples, bordered by sharper edges
  // 4245; merged two at a time they fit, watertight (before: the single chart, 47.6 dB, flipped
  // share 1.3e-2). At 129^2 the slivers between its creases (under a quarter of a grid cell) are
  // merged into their neighbours: 73.2 -> 77.9 dB, flipped 2.5e-4 -> 5e-5.
  const SurfaceMesh mesh = readMesh((sharedModels() / "block.off").string());
  for (const size_t samples : {size_t(1089), size_t(16641)}) {
    CAPTURE(samples);
    ChartSet set;
    std::vector<ChartBake> charts;
    const Outcome r = bakeAndEvaluate(mesh, samples, &set, false, &charts);
    CHECK(r.samples <= samples);
    for (uint32_t c = 0; c < set.count; ++c) CHECK(set.disk[c]);
    CHECK(r.eval.openEdges == 0);
    CHECK(r.eval.nonManifoldEdges == 0);
    CHECK(r.flippedParam == 0);
    if (samples == 1089) {
      // Merged charts hold corners inside, snapped there: at this budget one lands in a cell with
      // another corner and is dropped.
      CHECK(r.droppedCorners <= 1);
      CHECK(set.count < 114);
      CHECK(r.eval.psnr > 48);
      CHECK(r.eval.flippedShare < 5e-3);
    } else {
      // No sliver is left: every chart holds at least a quarter of a grid cell.
      const double cell = totalArea(mesh) / double(samples);
      for (uint32_t c = 0; c < set.count; ++c) CHECK(set.area[c] >= 0.25 * cell);
      CHECK(r.droppedCorners == 0);
      CHECK(r.eval.psnr > 76);
      CHECK(r.eval.sharpRecall > 0.999);
      // Folds, with 200000 samples (20000 resolve 5e-5, and came out 5e-5 or 2e-4 by chance):
      // 1.15e-4 with one bake, 1.25e-4 with measured spacings.
      EvalOptions fine;
      fine.samplesPerMesh = 200000;
      CHECK(evaluate(mesh, remeshCharts(charts), fine).flippedShare <= 1.5e-4);
    }
    MESSAGE(samples << ": " << set.count << " charts, " << r.samples << " samples, PSNR " << r.eval.psnr << " dB, flipped "
                    << r.eval.flippedShare << ", recall " << r.eval.sharpRecall);
  }
}
