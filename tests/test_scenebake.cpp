// Scene baking: repair, a chart per component, instancing, materials, normals as sharp-edge
// intent, the sample budget, base colour. Scenes are generated in code; the Khronos sample
// models in ../shared/data are used when present (skipped, and reported so, otherwise).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "eval/eval.h"
#include "export/export.h"
#include "io/input_scene.h"
#include "scenebake/scenebake.h"
#include "sceneeval/sceneeval.h"
#include "scenes/scenes.h"
#include "scenes/solids.h"
#include "shared_data.h"

using namespace gim;

namespace {

InputPrimitive primitiveOf(const SurfaceMesh& mesh, const glm::dvec3& offset = glm::dvec3(0)) {
  InputPrimitive p;
  p.label = "generated";
  for (const Vec3& q : mesh.positions()) p.points.push_back(q + offset);
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
    const auto v = mesh.vertices(Face(f));
    p.triangles.push_back({v[0].idx, v[1].idx, v[2].idx});
  }
  return p;
}

// Appends `b` to `a` (a soup of several components in one primitive).
void append(InputPrimitive& a, const InputPrimitive& b) {
  const uint32_t base = uint32_t(a.points.size());
  a.points.insert(a.points.end(), b.points.begin(), b.points.end());
  for (Triangle t : b.triangles) a.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

InputScene oneNodeScene(std::vector<InputPrimitive> prims) {
  InputScene s;
  s.source = "generated";
  s.meshes.push_back(InputMesh{"mesh", std::move(prims)});
  Node n;
  n.name = "root";
  n.mesh = 0;
  s.nodes.push_back(n);
  s.roots.push_back(0);
  return s;
}

// An axis-aligned unit cube with every face its own 4 points and face normals (glTF style).
InputPrimitive splitNormalCube() {
  InputPrimitive p;
  p.label = "cube";
  const glm::dvec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int a = 0; a < 3; ++a)
    for (int sign = 0; sign < 2; ++sign) {
      const glm::dvec3 n = sign ? axes[a] : -axes[a];
      const glm::dvec3 u = axes[(a + 1) % 3], v = axes[(a + 2) % 3];
      const glm::dvec3 c = 0.5 + 0.5 * n;
      const uint32_t base = uint32_t(p.points.size());
      for (int k = 0; k < 4; ++k) {
        const double du = (k == 1 || k == 2) ? 0.5 : -0.5, dv = k >= 2 ? 0.5 : -0.5;
        p.points.push_back(c + du * u + dv * v);
        p.normals.emplace_back(n);
      }
      // Counter-clockwise seen from outside: u x v = axes[a] (cyclic), flip for the negative side.
      if (sign) p.triangles.insert(p.triangles.end(), {{base, base + 1, base + 2}, {base, base + 2, base + 3}});
      else p.triangles.insert(p.triangles.end(), {{base, base + 2, base + 1}, {base, base + 3, base + 2}});
    }
  return p;
}

bool haveShared() { return std::filesystem::exists(sharedData() / "gltf" / "Duck" / "Duck.glb"); }

}  // namespace

TEST_CASE("budget: one chart takes the whole budget, equal charts share it, the cap holds") {
  SceneBakeOptions o;
  // 512^2 cells for one chart: N = 513 exactly.
  CHECK(distributeBudget({1.0}, {0.0}, o) == std::vector<int>{513});
  // Two equal charts: shares of 131072 round (log scale) to 513 each; 2 x 512^2 is over the
  // budget, so the first steps down to 257, then the second (now furthest over its share).
  CHECK(distributeBudget({2.0, 2.0}, {0.0, 0.0}, o) == std::vector<int>{257, 257});
  // A chart 64x smaller in area gets 8x fewer grid spacings per side (64 and 8).
  o.budget = 65 * 65;
  const auto n = distributeBudget({64.0, 1.0}, {0.0, 0.0}, o);
  CHECK(n == std::vector<int>{65, 9});
  // The minimum holds however small the share; the cap holds however large.
  o.budget = 1u << 30;
  o.resolution = 65;  // several charts: the cap
  CHECK(distributeBudget({1.0, 1e-9}, {0.0, 0.0}, o) == std::vector<int>{65, 9});
  o.resolution = 0;
  o.budget = 100;
  CHECK(distributeBudget({1.0, 1.0, 1.0}, {0.0, 0.0, 0.0}, o) == std::vector<int>{9, 9, 9});
  // What rounding leaves over goes to the chart furthest below its share while it fits: shares
  // 238313 and 23831 cells of 512^2 round to 513 and 129, over the budget; the first steps down
  // to 257 (65536 + 16384 cells), and then the second fits at 257 (131072 cells; 513 would not).
  o.budget = 512 * 512;
  CHECK(distributeBudget({10.0, 1.0}, {0.0, 0.0}, o) == std::vector<int>{257, 257});
  o.resolution = 129;  // the cap holds for the fill too
  CHECK(distributeBudget({10.0, 1.0}, {0.0, 0.0}, o) == std::vector<int>{129, 129});
  o.resolution = 0;
  o.budget = 100;
  // One chart with --resolution: exactly that N, even when not 2^k + 1.
  o.resolution = 100;
  CHECK(distributeBudget({1.0}, {0.0}, o) == std::vector<int>{100});
}

TEST_CASE("budget: sharp length counts, one row of samples per sharp line") {
  SceneBakeOptions o;
  o.budget = 2 * 64 * 64;
  // Same area, one chart with a long crease: it gets the larger share.
  const auto n = distributeBudget({1.0, 1.0}, {0.0, 200.0}, o);
  CHECK(n[1] > n[0]);
}

TEST_CASE("components of one primitive become charts of one mesh, materials per primitive") {
  InputPrimitive a = primitiveOf(scenes::tetrahedron());
  append(a, primitiveOf(scenes::tetrahedron(), glm::dvec3(3, 0, 0)));
  a.material = 1;
  InputPrimitive b = primitiveOf(scenes::openBox(2), glm::dvec3(0, 3, 0));
  b.material = 0;
  InputScene in = oneNodeScene({a, b});
  in.materials.resize(2);
  in.materials[0].factors.name = "red";
  in.materials[0].factors.baseColorFactor = glm::vec4(1, 0, 0, 1);
  in.materials[1].factors.name = "blue";
  SceneBakeOptions o;
  o.budget = 3 * 32 * 32;
  SceneBakeReport report;
  const Scene s = bakeScene(in, o, &report);
  REQUIRE(s.charts.size() == 3);
  REQUIRE(s.meshes.size() == 1);
  CHECK(s.meshes[0].charts == std::vector<uint32_t>{0, 1, 2});
  CHECK(s.charts[0].material == 1);
  CHECK(s.charts[1].material == 1);
  CHECK(s.charts[2].material == 0);
  CHECK(s.materials.size() == 2);  // no chart uses the default material: none added
  CHECK(s.materials[0].baseColorFactor == glm::vec4(1, 0, 0, 1));
  CHECK(report.repair.components == 3);
  CHECK(s.structureProblem() == "");
  for (const Chart& c : s.charts) {
    CHECK(c.image.width >= 9);
    CHECK(((c.image.width - 1) & (c.image.width - 2)) == 0);  // 2^k + 1
  }
  size_t cells = 0;
  for (const Chart& c : s.charts) cells += size_t(c.image.width - 1) * size_t(c.image.width - 1);
  CHECK(cells <= o.budget);
}

TEST_CASE("a mesh used by three nodes is baked once, a mirrored node is kept as it is") {
  InputScene in = oneNodeScene({primitiveOf(scenes::squareTorus(16))});
  in.nodes[0].name = "parent";
  in.nodes[0].mesh = -1;
  for (int k = 0; k < 3; ++k) {
    Node child;
    child.name = "copy " + std::to_string(k);
    child.parent = 0;
    child.mesh = 0;
    child.translation = glm::dvec3(2.0 * k, 0, 0);
    if (k == 2) child.scale = glm::dvec3(-1, 1, 1);
    in.nodes[0].children.push_back(uint32_t(in.nodes.size()));
    in.nodes.push_back(child);
  }
  SceneBakeOptions o;
  o.resolution = 33;
  SceneBakeReport report;
  const Scene s = bakeScene(in, o, &report);
  CHECK(s.charts.size() == 1);
  CHECK(report.instances == 3);
  CHECK(s.instances().size() == 3);
  REQUIRE(s.nodes.size() == 4);
  CHECK(s.nodes[3].scale == glm::dvec3(-1, 1, 1));
  CHECK(s.nodes[3].name == "copy 2");
  CHECK(s.charts[0].image.width == 33);
  CHECK(report.charts[0].bake.corners == 8);
}

TEST_CASE("repair: a non-manifold vertex and degenerate faces are repaired, not refused") {
  // Two tetrahedra touching at one vertex (a bowtie of solids) and two degenerate triangles.
  InputPrimitive p = primitiveOf(scenes::tetrahedron());
  InputPrimitive q = primitiveOf(scenes::tetrahedron());
  for (Vec3& v : q.points) v = -v;  // point reflection: shares vertex 0 at the origin ...
  for (Triangle& t : q.triangles) std::swap(t[1], t[2]);  // ... and stays outward
  append(p, q);
  p.points.push_back(Vec3(5, 5, 5));
  const uint32_t last = uint32_t(p.points.size() - 1);
  p.triangles.push_back({0, 1, 1});        // repeated index
  p.triangles.push_back({last, last, last});
  const InputScene in = oneNodeScene({p});
  SceneBakeOptions o;
  o.budget = 2 * 16 * 16;
  SceneBakeReport report;
  const Scene s = bakeScene(in, o, &report);
  CHECK(report.repair.degenerateFaces == 2);
  CHECK(report.repair.components == 2);
  CHECK(s.charts.size() == 2);
}

TEST_CASE("nothing bakeable: a clear error naming the input") {
  InputPrimitive p;
  p.label = "mesh 0 primitive 0";
  p.points = {Vec3(0), Vec3(1, 0, 0), Vec3(2, 0, 0)};
  p.triangles = {{0, 1, 2}};  // collinear: zero area
  InputScene in = oneNodeScene({p});
  in.source = "flat.gltf";
  try {
    bakeScene(in, {});
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("flat.gltf") != std::string::npos);
    CHECK(std::string(e.what()).find("nothing bakeable") != std::string::npos);
  }
}

TEST_CASE("sharp edges follow the author's normals where the input has them") {
  SceneBakeOptions o;
  o.resolution = 33;
  // A cube whose faces have their own normals: all 12 edges are normal seams, 8 corners.
  SceneBakeReport report;
  bakeScene(oneNodeScene({splitNormalCube()}), o, &report);
  REQUIRE(report.charts.size() == 1);
  CHECK(report.charts[0].normalSeams == 12);
  CHECK(report.charts[0].bake.corners == 8);

  // One cube face split off smooth normals elsewhere: only that face's 4 border edges are seams,
  // and the 90 degree dihedral elsewhere does not count (the author said smooth there) ...
  InputPrimitive smooth = splitNormalCube();
  for (size_t i = 4; i < smooth.points.size(); ++i) smooth.normals[i] = glm::normalize(glm::vec3(smooth.points[i] - 0.5));
  bakeScene(oneNodeScene({smooth}), o, &report);
  CHECK(report.charts[0].normalSeams == 4);
  CHECK(report.charts[0].bake.sharpEdges == 4);
  // ... which --sharp both brings back.
  o.sharp = SharpSource::Both;
  bakeScene(oneNodeScene({smooth}), o, &report);
  CHECK(report.charts[0].bake.sharpEdges == 12);
  // Normals continuous everywhere (averaged by the writer) say nothing: the dihedral rule.
  o.sharp = SharpSource::Auto;
  for (size_t i = 0; i < smooth.points.size(); ++i) smooth.normals[i] = glm::normalize(glm::vec3(smooth.points[i] - 0.5));
  bakeScene(oneNodeScene({smooth}), o, &report);
  CHECK(report.charts[0].normalSeams == 0);
  CHECK(report.charts[0].bake.corners == 8);
}

TEST_CASE("a one-triangle component bakes (its boundary is split for the square's corners)") {
  InputPrimitive p;
  p.label = "triangle";
  p.points = {Vec3(0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  p.triangles = {{0, 1, 2}};
  SceneBakeOptions o;
  o.resolution = 9;
  SceneBakeReport report;
  const Scene s = bakeScene(oneNodeScene({p}), o, &report);
  CHECK(s.charts.size() == 1);
  CHECK(report.repair.tinyComponents == 1);
}

TEST_CASE("base colour: a checkerboard texture lands in the chart's attribute image") {
  // A flat square, texcoords = xy, a 2x2 checkerboard (nearest): the attribute image's four
  // quadrants carry the four texels.
  InputPrimitive p = primitiveOf(scenes::flatGrid(4));
  for (const Vec3& q : p.points) p.texcoords.emplace_back(q.x, q.y);
  p.material = 0;
  InputScene in = oneNodeScene({p});
  InputTexture tex;
  tex.image.width = tex.image.height = 2;
  tex.image.rgba = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255};
  tex.magFilter = kFilterNearest;
  tex.wrapS = tex.wrapT = kWrapClamp;
  in.textures.push_back(tex);
  InputMaterial m;
  m.baseColorTexture.texture = 0;
  in.materials.push_back(m);
  SceneBakeOptions o;
  o.resolution = 17;
  o.textureScale = 2;
  const Scene s = bakeScene(in, o);
  REQUIRE(s.charts.size() == 1);
  const Rgba8Image& c = s.charts[0].baseColor;
  REQUIRE(c.width == 33);
  REQUIRE(c.height == 33);
  // The chart's square maps to the flat grid up to a rotation/reflection the parameterization
  // chooses: the four quadrant colours are the four texels, each once.
  std::set<std::array<uint8_t, 4>> quadrants;
  for (int qy = 0; qy < 2; ++qy)
    for (int qx = 0; qx < 2; ++qx) {
      const int x = qx ? 24 : 8, y = qy ? 24 : 8;
      const uint8_t* t = &c.rgba[(size_t(y) * 33 + size_t(x)) * 4];
      quadrants.insert({t[0], t[1], t[2], t[3]});
    }
  CHECK(quadrants.size() == 4);
  CHECK(quadrants.count({255, 0, 0, 255}) == 1);
  CHECK(quadrants.count({255, 255, 255, 255}) == 1);
}

TEST_CASE("Khronos samples bake with default options (skipped without ../shared/data)" * doctest::skip(!haveShared())) {
  SceneBakeOptions o;
  o.budget = 64 * 64 * 4;
  for (const char* file : {"gltf/BoxTextured/BoxTextured.gltf", "gltf/BoxInterleaved/BoxInterleaved.glb", "gltf/Duck/Duck.glb"}) {
    CAPTURE(file);
    const InputScene in = readScene((sharedData() / file).string());
    SceneBakeReport report;
    const Scene s = bakeScene(in, o, &report);
    CHECK(s.charts.size() >= 1);
    CHECK(s.structureProblem() == "");
    if (std::string(file).find("Duck") != std::string::npos) {
      // The Duck's author split its normals at 182 edges (60 of them by more than 45 degrees:
      // bill and eyes); the 30 degree dihedral rule on its coarse facets finds 345.
      REQUIRE(report.charts.size() == 1);
      CHECK(report.charts[0].normalSeams == 182);
      CHECK(report.charts[0].bake.sharpEdges == 182);
      SceneBakeOptions angle = o;
      angle.sharp = SharpSource::Dihedral;
      SceneBakeReport byAngle;
      bakeScene(in, angle, &byAngle);
      CHECK(byAngle.charts[0].bake.sharpEdges == 345);
      CHECK(!s.charts[0].baseColor.empty());
    }
    if (std::string(file).find("BoxTextured") != std::string::npos) CHECK(!s.charts[0].baseColor.empty());
  }
}

TEST_CASE("colour PSNR: identical surfaces are exact, a baked texture keeps its colours, white is far off") {
  // A 4x4 texture, bilinear: smooth colour the attribute image (33 x 4 texels a side) carries
  // well. (With NEAREST, each hard texel edge is blurred over one attribute texel: about 20 dB.)
  InputPrimitive p = primitiveOf(scenes::flatGrid(8));
  for (const Vec3& q : p.points) p.texcoords.emplace_back(q.x, q.y);
  p.material = 0;
  InputScene in = oneNodeScene({p});
  InputTexture tex;
  tex.image.width = tex.image.height = 4;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      const uint8_t v = (x + y) % 2 ? 230 : 20;
      tex.image.rgba.insert(tex.image.rgba.end(), {v, uint8_t(255 - v), 60, 255});
    }
  tex.magFilter = kFilterLinear;
  in.textures.push_back(tex);
  in.materials.emplace_back();
  in.materials[0].baseColorTexture.texture = 0;
  const ColoredSurface original = coloredSurface(in);
  CHECK(std::isinf(evaluateColor(original, original, 20000).psnr));
  SceneBakeOptions o;
  o.resolution = 33;
  const Scene baked = bakeScene(in, o);
  const ColorEval e = evaluateColor(original, coloredSurface(baked), 20000);
  CHECK(e.psnr >= 30.0);
  Scene white = baked;
  white.charts[0].baseColor = {};
  CHECK(evaluateColor(original, coloredSurface(white), 20000).psnr < 12.0);
}

TEST_CASE("a cut that needs more border samples than the budget's image has is baked larger, with a note") {
  // A slab with 6 holes (genus 6) at --budget 81: its cut's 62 boundary segments do not fit the
  // 32 border spacings of 9 x 9, and its one chart is baked at 17 x 17. That breaks the budget, so
  // it says so.
  const InputScene in = oneNodeScene({primitiveOf(scenes::holedSlab(6))});
  SceneBakeOptions o;
  o.budget = 81;
  SceneBakeReport report;
  const Scene s = bakeScene(in, o, &report);
  REQUIRE(s.charts.size() == 1);
  CHECK(s.charts[0].image.width == 17);
  bool noted = false;
  for (const std::string& n : report.notes)
    noted |= n.find("baked at 17x17, 289 samples, not the 9x9 it was given (resolution 9 is too small") !=
             std::string::npos;
  CHECK(noted);
}

TEST_CASE("charts auto: a CAD part keeps its charts, with no note") {
  // The square torus at 65^2: its charts (one per face, cut straight) measure far better than its
  // single chart. The open box's 5 planar faces are exact either way (their PSNRs differ by
  // round-off): the charts stay too.
  struct Case {
    SurfaceMesh mesh;
    size_t minCharts;
  };
  for (const Case& c : {Case{scenes::squareTorus(16), 8}, Case{scenes::openBox(8), 5}}) {
    const InputScene in = oneNodeScene({primitiveOf(c.mesh)});
    SceneBakeOptions o;
    o.charts = 0;
    o.budget = 4096;
    SceneBakeReport report;
    const Scene s = bakeScene(in, o, &report);
    CHECK(s.charts.size() >= c.minCharts);
    CHECK(s.totalSamples() <= 4225);
    for (const std::string& n : report.notes) CHECK(n.find("one chart") == std::string::npos);
  }
}

TEST_CASE("charts auto: the figure 4 patch goes back to its exact single chart, the same as a one-chart bake") {
  // Its single chart is exact at 33^2 (the apex and the creases land on samples); its charts are
  // not. The chart kept is the comparison's own bake: the same image and report as charts = 1.
  // (An equivalence check: baking it again would pass too, only slower.)
  const InputScene in = oneNodeScene({primitiveOf(scenes::figure4Patch(4))});
  SceneBakeOptions o;
  o.charts = 0;
  o.budget = 1024;
  SceneBakeReport autoReport, oneReport;
  const Scene a = bakeScene(in, o, &autoReport);
  o.charts = 1;
  const Scene one = bakeScene(in, o, &oneReport);
  REQUIRE(a.charts.size() == 1);
  REQUIRE(one.charts.size() == 1);
  const GeometryImage &x = a.charts[0].image, &y = one.charts[0].image;
  CHECK(x.width == 33);
  CHECK(x.width == y.width);
  CHECK(x.position == y.position);
  CHECK(x.normal == y.normal);
  CHECK(x.flags == y.flags);
  REQUIRE(autoReport.charts.size() == 1);
  CHECK(autoReport.charts[0].width == 33);
  CHECK(autoReport.charts[0].height == 33);
  CHECK(autoReport.charts[0].bake.corners == oneReport.charts[0].bake.corners);
  CHECK(autoReport.charts[0].bake.sharpEdges == oneReport.charts[0].bake.sharpEdges);
  CHECK(autoReport.charts[0].seconds > 0);
  bool noted = false;
  for (const std::string& n : autoReport.notes) noted |= n.find("one chart (it measures") != std::string::npos;
  CHECK(noted);
}

TEST_CASE("charts auto: where no plan of charts fits a starved budget and the one chart does not either, the charts take what they need") {
  // At 33^2 no plan of charts fits these parts. The one chart of the slab of genus 10 fits but
  // folds over a fifth of its area (39.3 dB); the perforated plate's one chart needs more border
  // samples than 33 x 33 has, and was baked at 65 x 65 (4225 samples, folded 0.21, 38.2 dB). Both
  // now get their cheapest plan of charts at the samples it needs, with a note: the slab 56
  // charts, 1312 samples, 59.0 dB, flipped 1.7e-3; the plate 118 charts, 2090 samples, 47.5 dB,
  // flipped 0 (200000 samples).
  struct Part {
    const char* name;
    SurfaceMesh mesh;
    const char* why;  // in the note: why the one chart is not kept
    double psnr, flipped;
  };
  const Part parts[] = {{"slab", scenes::holedSlab(10), "one chart folds over", 55, 5e-3},
                        {"plate", scenes::perforatedPlate(), "one chart does not fit (", 45, 1e-4}};
  for (const Part& part : parts) {
    const std::string name = part.name;
    CAPTURE(name);
    const InputScene in = oneNodeScene({primitiveOf(part.mesh)});
    SceneBakeOptions o;
    o.charts = 0;
    o.budget = 1089;
    SceneBakeReport report;
    const Scene s = bakeScene(in, o, &report);
    REQUIRE(s.charts.size() > 1);
    size_t total = 0;
    for (const Chart& c : s.charts) total += c.image.pixels();
    CHECK(total > 1089);
    CHECK(total < 65 * 65);  // fewer than the one chart's retry at twice the size
    std::string note;
    for (const std::string& n : report.notes)
      if (n.find(" samples (1089 asked for): ") != std::string::npos) note = n;
    CHECK(note.find(std::to_string(s.charts.size()) + " charts, " + std::to_string(total) + " samples (1089 asked for): " +
                    part.why) != std::string::npos);
    CHECK(note.find("; no plan of charts fits 1089 samples") != std::string::npos);
    for (const std::string& n : report.notes) CHECK(n.find("multi-chart bake failed") == std::string::npos);
    EvalOptions eo;
    eo.samplesPerMesh = 200000;
    const EvalResult charts = evaluate(part.mesh, flattenScene(s), eo);
    CHECK(charts.openEdges == 0);
    CHECK(charts.nonManifoldEdges == 0);
    CHECK(charts.psnr > part.psnr);
    CHECK(charts.flippedShare <= part.flipped);
    // The one chart at the same budget, as --charts 1 bakes it: folded over a tenth of its area.
    o.charts = 1;
    eo.samplesPerMesh = 20000;
    CHECK(evaluate(part.mesh, flattenScene(bakeScene(in, o)), eo).flippedShare > 0.1);
    MESSAGE(name << ": " << s.charts.size() << " charts, " << total << " samples, " << charts.psnr << " dB, flipped "
                      << charts.flippedShare);
  }
}

TEST_CASE("charts auto: the single chart wins on two counts of three, the PSNR lost (skipped without ../shared/data)" *
          doctest::skip(!std::filesystem::exists(sharedModels() / "sharp_sphere.off"))) {
  // The sharp sphere at 33^2: one chart 45.6 dB, recall 0.855, flipped 3.3e-3 against 46.6 dB,
  // 0.722 and 9.0e-3 for 45 charts (merged down from 415 that need 7602 samples). The charts win
  // the PSNR by 1 dB, the single chart the recall and the flipped share: it is kept (until the
  // majority rule, it had to win all three).
  const InputScene in = readScene((sharedModels() / "sharp_sphere.off").string());
  SceneBakeOptions o;
  o.charts = 0;
  o.budget = 1024;
  SceneBakeReport report;
  const Scene s = bakeScene(in, o, &report);
  CHECK(s.charts.size() == 1);
  // "one chart (it measures P dB, recall R, flipped F against P' dB, R', F' for K charts)": the
  // charts' PSNR is the higher, their recall and flipped share the worse.
  std::string note;
  for (const std::string& n : report.notes)
    if (n.find("one chart (it measures") != std::string::npos) note = n;
  REQUIRE(!note.empty());
  double psnr1 = 0, recall1 = 0, flipped1 = 0, psnrK = 0, recallK = 0, flippedK = 0;
  const char* at = std::strstr(note.c_str(), "it measures");
  REQUIRE(at != nullptr);
  REQUIRE(std::sscanf(at, "it measures %lf dB, recall %lf, flipped %lf against %lf dB, %lf, %lf", &psnr1, &recall1, &flipped1,
                      &psnrK, &recallK, &flippedK) == 6);
  CHECK(psnrK > psnr1 + 0.1);
  CHECK(recall1 > recallK + 0.005);
  CHECK(flipped1 + 1e-4 < flippedK);
}

TEST_CASE("charts auto: the rocker arm at 33^2 keeps its watertight charts, its single chart is manifold too (skipped without ../shared/data)" *
          doctest::skip(!std::filesystem::exists(sharedModels() / "rocker_arm_2500.off"))) {
  // The rocker arm at 33^2: its single chart (genus 1) measured 52.1 dB, recall 0.679, flipped
  // 6.5e-4, against 50.3 dB, 0.578, 3.5e-4 for 11 charts, and won two counts of three; but its
  // cut's two paths around the handle got one spacing each, the same chord, a non-manifold edge
  // after welding, and the charts were kept for that. The seam layout now gives such paths 2
  // spacings each: the single chart is manifold (47.9 dB, recall 0.583), and the charts, which
  // measure better, are kept.
  const InputScene in = readScene((sharedModels() / "rocker_arm_2500.off").string());
  SceneBakeOptions o;
  o.budget = 1089;
  EvalOptions eo;
  eo.samplesPerMesh = 2000;
  o.charts = 1;
  const SurfaceMesh original = repairedWorldMesh(in);
  const EvalResult single = evaluate(original, flattenScene(bakeScene(in, o)), eo);
  CHECK(single.nonManifoldEdges == 0);
  CHECK(single.openEdges == 0);
  o.charts = 0;
  SceneBakeReport report;
  const Scene s = bakeScene(in, o, &report);
  CHECK(s.charts.size() > 1);
  const EvalResult charts = evaluate(original, flattenScene(s), eo);
  CHECK(charts.nonManifoldEdges == 0);
  CHECK(charts.openEdges == 0);
  for (const std::string& n : report.notes) CHECK(n.find("one chart") == std::string::npos);
}

TEST_CASE("charts auto: a scan whose noise makes hundreds of small sharp regions keeps its single chart (skipped without ../shared/data)" *
          doctest::skip(!std::filesystem::exists(sharedModels() / "bunny.off"))) {
  // The bunny at 129^2: 540 charts measure 69.1 dB and recall 0.845, its single chart 70.2 dB and
  // 0.941. The charts are baked, measured against the single chart, and dropped, with a note.
  const InputScene in = readScene((sharedModels() / "bunny.off").string());
  SceneBakeOptions o;
  o.charts = 0;
  o.budget = 16384;
  SceneBakeReport report;
  const Scene s = bakeScene(in, o, &report);
  CHECK(s.charts.size() == 1);
  REQUIRE(!s.charts.empty());
  CHECK(s.charts[0].image.width == 129);
  bool noted = false;
  for (const std::string& n : report.notes) noted |= n.find("one chart (it measures") != std::string::npos;
  CHECK(noted);
}
