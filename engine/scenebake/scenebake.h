#pragma once
// Scene baking: an InputScene (engine/io/input_scene.h) -> a Scene of charts (engine/gimage/scene.h).
// Per mesh that some node references (a mesh referenced by several nodes is baked once), per
// triangle primitive: repair (engine/repair) into connected components; each component is one
// chart, baked with the single-mesh pipeline (engine/bake: cut if not a disk, parameterize, snap,
// sample) in the mesh's local space, and, where the material has a base-colour texture or the
// primitive has COLOR_0, its base-colour attribute image (engine/attrib). Node hierarchy, names,
// transforms and material factors are carried over unchanged.
//
// Sharp features: where a primitive has its own normals (glTF NORMAL, OBJ vn) the author's intent
// is where the normals are split, so by default (SharpSource::Auto) those edges are the sharp
// ones and the dihedral threshold is not used; a primitive without normals, or whose normals are
// continuous everywhere (averaged by a writer: no split says nothing), uses the threshold.
//
// Sample budget: charts share `budget` grid cells ((N-1)^2 each, N = 2^k + 1 in
// [minResolution, maxResolution]) in proportion to what they need at one common sample spacing h
// over the world-space surface: area / h^2 for the surface plus sharp length / h for its creases
// (area and sharp length of the mesh times the largest scale of its instances, squared and
// linear). h solves sum(A)/h^2 + sum(L)/h = budget. Each chart takes the N whose (N-1)^2 is
// nearest its share (in log scale); the largest over-share charts step down until the total fits,
// then the charts furthest below their share step up while the total still fits (the rest).
// `resolution` > 0: an input of one chart gets exactly that N (any N >= 3, today's meaning of
// `gim bake --resolution`); with several charts it is the cap instead of maxResolution.
#include <functional>
#include <string>
#include <vector>

#include "bake/bake.h"
#include "gimage/scene.h"
#include "io/input_scene.h"
#include "repair/repair.h"

namespace gim {

enum class SharpSource { Auto, Dihedral, Normals, Both };

struct SceneBakeOptions {
  size_t budget = 262144;        // grid cells of all charts together (512^2)
  int minResolution = 9;
  int maxResolution = 1025;
  int resolution = 0;            // > 0: the one chart's N, or the cap for several
  double sharpAngleDeg = 30.0;
  double normalSplitDeg = 1.0;   // corner normals further apart than this split an edge (a normal seam)
  SharpSource sharp = SharpSource::Auto;
  bool snap = true;
  ParamOptions param;
  int cutAugmentations = 3;
  int textureScale = 4;          // attribute image texels per grid spacing: (scale (N-1) + 1)^2
  // Level-of-detail chain per chart (BakeOptions::levels: 1 none, 0 all, K at most K levels);
  // a chart whose N is not 2^k + 1 >= 9 gets none, with a note.
  int levels = 1;
  // Charts per component: 1, the paper's single square chart; 0 (auto), one chart per region
  // bounded by sharp edges (bakeCharts, engine/charts) with watertight borders and about the
  // same samples as the single chart would have had. A textured or coloured primitive, a
  // component whose multi-chart bake fails, and one whose single chart measures better against
  // it on more of three counts than its charts (20000 surface samples: PSNR by 0.1 dB, both above
  // 150 dB a tie; sharp recall by 0.005; flipped share by 1e-4) and loses none by more than
  // 3 dB, 0.05 or 2e-3, keep the single chart (with a note). Where no plan of charts fits the
  // budget and the single chart does not fit it either (it would be baked at 2N - 1) or folds
  // over 2e-3 of its area, the plan that needs the fewest samples is baked at what it needs,
  // where that is under (2N - 1)^2, with a note (BakeOptions::chartsCeiling). No LOD chain.
  int charts = 1;
  bool rectangles = false;       // charts auto: BakeOptions::rectangles (experimental)
  bool refineSpacings = true;    // charts auto: BakeOptions::refineSpacings (a second bake at measured spacings)
  // Extra sharp edges given by their end points (exact positions in the mesh's space): only for
  // an input of one chart; a pair that is not an edge of it is an error.
  std::vector<std::pair<Vec3, Vec3>> userEdges;
};

struct ChartReport {
  uint32_t mesh = 0, primitive = 0, component = 0;
  size_t faces = 0;
  int width = 0, height = 0;     // the chart's image
  size_t normalSeams = 0;        // edges made sharp because the input split its normals there
  bool textured = false;         // has a base-colour attribute image
  BakeReport bake;
  // The chart's bake: a multi-chart component's bake split evenly over its charts, without the
  // choice against the single chart; a single chart that won that choice, its own bake; a single
  // chart kept because the multi-chart bake failed, the failed bake too.
  double seconds = 0;
};

struct SceneBakeReport {
  RepairStats repair;            // summed over primitives
  std::vector<ChartReport> charts;
  std::vector<std::string> notes;  // primitives skipped, charts that could not be baked, input notes
  size_t meshes = 0, instances = 0;
  double seconds = 0;
};

// Throws gim::Error when nothing bakeable is left (every chart failed or was empty), naming the
// input; a chart that fails alone is reported in notes and left out. `progress` receives one line
// per chart as it finishes.
Scene bakeScene(const InputScene& input, const SceneBakeOptions& options, SceneBakeReport* report = nullptr,
                const std::function<void(const std::string&)>& progress = {});

// The resolutions the budget rule above gives for charts needing `area` and `sharpLength`
// (world space); exposed for tests and `gim info`.
std::vector<int> distributeBudget(const std::vector<double>& area, const std::vector<double>& sharpLength,
                                  const SceneBakeOptions& options);

}  // namespace gim

namespace gim {
// Every instance of every primitive in world space (mirrored instances re-wound), repaired as
// bakeScene repairs, as one SurfaceMesh of several components: the original side of `gim eval`
// and `gim info` for inputs that SurfaceMesh::build alone refuses. Throws when nothing is left.
SurfaceMesh repairedWorldMesh(const InputScene& input, RepairStats* stats = nullptr);
}  // namespace gim
