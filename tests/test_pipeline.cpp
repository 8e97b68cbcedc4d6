// End to end: bake -> file -> remesh -> eval on generated disk scenes (paper §3 as a whole).
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "bake/bake.h"
#include "core/error.h"
#include "eval/eval.h"
#include "format/format.h"
#include "remesh/remesh.h"
#include "scenes/scenes.h"

using namespace gim;

namespace {

EvalResult bakeAndEvaluate(const SurfaceMesh& mesh, int n, bool snap, BakeReport* report = nullptr) {
  BakeOptions o;
  o.resolution = n;
  o.snap = snap;
  const GeometryImage image = bake(mesh, o, report);
  EvalOptions eo;
  eo.samplesPerMesh = 20000;
  return evaluate(mesh, remesh(image).mesh, eo);
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("figure 4 patch: snapping recovers the sharp edges, the regular grid does not") {
  // Apex at half the default height: with the default, the steep facet at (0, 1) makes the
  // bounding-box diagonal (and so the recall tolerance) nearly a grid cell wide at 33 x 33.
  const SurfaceMesh mesh = scenes::figure4Patch(2, 0.25);
  for (int n : {17, 33}) {
    CAPTURE(n);
    BakeReport report;
    const EvalResult snapped = bakeAndEvaluate(mesh, n, true, &report);
    const EvalResult plain = bakeAndEvaluate(mesh, n, false);
    MESSAGE("n=" << n << " recall snap " << snapped.sharpRecall << " vs no-snap " << plain.sharpRecall
                 << ", rms " << snapped.rms << " vs " << plain.rms);
    CHECK(report.flipped == 0);
    CHECK(report.corners == 1);
    CHECK(report.segments == 4);
    CHECK(snapped.sharpRecall >= 0.95);
    CHECK(plain.sharpRecall < 0.5 * snapped.sharpRecall);
    CHECK(snapped.rms < plain.rms);
    CHECK(snapped.openEdges == plain.openEdges);  // both are disks with the same border
  }
}

TEST_CASE("open box: corners and creases survive at 33x33") {
  const SurfaceMesh mesh = scenes::openBox(4);
  BakeReport report;
  const EvalResult snapped = bakeAndEvaluate(mesh, 33, true, &report);
  const EvalResult plain = bakeAndEvaluate(mesh, 33, false);
  MESSAGE("open box recall snap " << snapped.sharpRecall << " vs no-snap " << plain.sharpRecall);
  CHECK(report.flipped == 0);
  CHECK(report.corners == 4);
  CHECK(snapped.sharpRecall > plain.sharpRecall);
}

TEST_CASE("the same input and options give a byte-identical file") {
  const SurfaceMesh mesh = scenes::figure4Patch(2);
  BakeOptions o;
  o.resolution = 33;
  o.source = "figure4";
  const auto dir = std::filesystem::temp_directory_path() / ("gim_pipeline_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  writeGeometryImage((dir / "a.gim.exr").string(), bake(mesh, o));
  writeGeometryImage((dir / "b.gim.exr").string(), bake(mesh, o));
  const std::string a = slurp(dir / "a.gim.exr"), b = slurp(dir / "b.gim.exr");
  CHECK(!a.empty());
  CHECK(a == b);
  // The file holds what was baked.
  const GeometryImage back = readGeometryImage((dir / "a.gim.exr").string());
  CHECK(back.width == 33);
  CHECK(back.source == "figure4");
  std::filesystem::remove_all(dir);
}

TEST_CASE("bake refuses bad resolutions up front") {
  const SurfaceMesh mesh = scenes::flatGrid(4);
  BakeOptions o;
  o.resolution = 2;
  CHECK_THROWS_AS(bake(mesh, o), Error);
  o.resolution = 1 << 20;
  try {
    bake(mesh, o);
    FAIL("expected a refusal");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Resource);
    CHECK(std::string(e.what()).find("GiB") != std::string::npos);
  }
}
