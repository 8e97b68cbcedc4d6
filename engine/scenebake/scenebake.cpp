#include "scenebake/scenebake.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <array>
#include <map>
#include <optional>

#include "attrib/attrib.h"
#include "core/error.h"
#include "eval/eval.h"
#include "features/features.h"
#include "lod/lod.h"
#include "remesh/remesh.h"

namespace gim {

namespace {

void add(RepairStats& total, const RepairStats& s) {
  total.inputVertices += s.inputVertices, total.inputTriangles += s.inputTriangles;
  total.weldedVertices += s.weldedVertices, total.degenerateFaces += s.degenerateFaces;
  total.duplicateFaces += s.duplicateFaces, total.nonManifoldEdges += s.nonManifoldEdges;
  total.nonManifoldVertices += s.nonManifoldVertices, total.reorientedFaces += s.reorientedFaces;
  total.flippedComponents += s.flippedComponents, total.components += s.components;
  total.tinyComponents += s.tinyComponents, total.droppedFaces += s.droppedFaces;
}

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Largest scale factor of a transform's linear part (its largest column length: exact for
// TRS without shear, an estimate otherwise).
double largestScale(const glm::dmat4& m) {
  return std::max({glm::length(glm::dvec3(m[0])), glm::length(glm::dvec3(m[1])), glm::length(glm::dvec3(m[2]))});
}

// Edges of `mesh` where the input's corner normals of the two faces differ by more than
// `splitDeg` at either end: where the author split the normals.
std::vector<std::pair<uint32_t, uint32_t>> normalSeams(const SurfaceMesh& mesh, const RepairedComponent& comp,
                                                       const InputPrimitive& prim, double splitDeg) {
  std::vector<std::pair<uint32_t, uint32_t>> seams;
  if (prim.normals.empty()) return seams;
  const double cosSplit = std::cos(splitDeg * M_PI / 180.0);
  auto cornerNormal = [&](Face f, Vertex v) -> glm::dvec3 {
    const auto vs = mesh.vertices(f);
    for (int k = 0; k < 3; ++k)
      if (vs[k] == v) {
        const uint32_t corner = comp.inputCorner[f.idx][k];
        const glm::dvec3 n(prim.normals[prim.triangles[corner / 3][corner % 3]]);
        const double len = glm::length(n);
        return len > 0 ? n / len : n;
      }
    return glm::dvec3(0);
  };
  for (uint32_t e = 0; e < mesh.numEdges(); ++e) {
    const Halfedge h0 = mesh.halfedge(Edge(e), 0), h1 = mesh.halfedge(Edge(e), 1);
    if (mesh.isBoundary(h0) || mesh.isBoundary(h1)) continue;
    const Face f0 = mesh.face(h0), f1 = mesh.face(h1);
    bool seam = false;
    for (Vertex v : {mesh.fromVertex(h0), mesh.toVertex(h0)})
      if (glm::dot(cornerNormal(f0, v), cornerNormal(f1, v)) < cosSplit) seam = true;
    if (seam) {
      const uint32_t a = mesh.fromVertex(h0).idx, b = mesh.toVertex(h0).idx;
      seams.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  return seams;
}

// Surface samples of the PSNR that chooses between a component's charts and its single chart.
constexpr size_t kChoiceSamples = 20000;
constexpr double kChoiceMarginDb = 0.1, kChoiceRecallSlack = 0.005, kChoiceFlippedSlack = 1e-4;
// The single chart is not kept where it loses any count by more than these, whatever it wins.
constexpr double kVetoDb = 3.0, kVetoRecall = 0.05, kVetoFlipped = 2e-3;

// A disk needs four boundary vertices for the square's corners: split the longest boundary edge
// at its midpoint (geometry unchanged) until it has them. Other meshes are returned as they are.
SurfaceMesh withFourBoundaryVertices(const SurfaceMesh& mesh) {
  const auto loops = mesh.boundaryLoops();
  if (loops.size() != 1 || loops[0].size() >= 4) return mesh;
  std::vector<Vec3> points = mesh.positions();
  std::vector<Triangle> tris;
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
    const auto v = mesh.vertices(Face(f));
    tris.push_back({v[0].idx, v[1].idx, v[2].idx});
  }
  size_t boundary = loops[0].size();
  while (boundary < 4) {
    // The longest boundary edge (a, b) of the current soup: an edge used by one triangle.
    std::map<std::pair<uint32_t, uint32_t>, int> uses;
    for (const Triangle& t : tris)
      for (int k = 0; k < 3; ++k) ++uses[{std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])}];
    size_t best = 0;
    int bestK = -1;
    double bestLen = -1;
    for (size_t i = 0; i < tris.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = tris[i][k], b = tris[i][(k + 1) % 3];
        if (uses[{std::min(a, b), std::max(a, b)}] != 1) continue;
        const double len = glm::length(points[a] - points[b]);
        if (len > bestLen) best = i, bestK = k, bestLen = len;
      }
    if (bestK < 0) break;
    const Triangle t = tris[best];
    const uint32_t a = t[size_t(bestK)], b = t[size_t(bestK + 1) % 3], c = t[size_t(bestK + 2) % 3];
    const uint32_t m = uint32_t(points.size());
    points.push_back(0.5 * (points[a] + points[b]));
    tris[best] = {a, m, c};
    tris.push_back({m, b, c});
    ++boundary;
  }
  return SurfaceMesh::build(std::move(points), tris, "<split>");
}

// One component waiting to be baked.
struct Job {
  uint32_t mesh = 0, primitive = 0, component = 0;
  RepairedComponent comp;
  std::vector<std::pair<uint32_t, uint32_t>> userEdges;
  double sharpAngleDeg = 30.0;
  double area = 0, sharpLength = 0;  // world space (largest instance scale)
  size_t normalSeams = 0;
};

int nearestResolution(double cells, const SceneBakeOptions& o) {
  // N - 1 = 2^k with 2^(2k) nearest `cells` in log scale: k = round(log4(cells)).
  const double k = std::round(0.5 * std::log2(std::max(cells, 1.0)));
  const double n = std::ldexp(1.0, int(std::clamp(k, 0.0, 20.0))) + 1.0;
  return int(std::clamp(n, double(o.minResolution), double(o.maxResolution)));
}

}  // namespace

std::vector<int> distributeBudget(const std::vector<double>& area, const std::vector<double>& sharpLength,
                                  const SceneBakeOptions& options) {
  const size_t count = area.size();
  std::vector<int> n(count, options.resolution);
  if ((options.resolution > 0 && count == 1) || count == 0) return n;
  SceneBakeOptions capped = options;
  if (options.resolution > 0) capped.maxResolution = std::min(options.maxResolution, options.resolution);
  double sumA = 0, sumL = 0;
  for (size_t i = 0; i < count; ++i) sumA += std::max(area[i], 0.0), sumL += std::max(sharpLength[i], 0.0);
  const double S = double(options.budget);
  // sumA x^2 + sumL x - S = 0, x = 1 / h.
  double x;
  if (sumA > 0) x = (-sumL + std::sqrt(sumL * sumL + 4 * sumA * S)) / (2 * sumA);
  else if (sumL > 0) x = S / sumL;
  else x = 0;
  std::vector<double> share(count);
  for (size_t i = 0; i < count; ++i) {
    share[i] = x > 0 ? std::max(area[i], 0.0) * x * x + std::max(sharpLength[i], 0.0) * x : S / double(count);
    n[i] = nearestResolution(share[i], capped);
  }
  auto cells = [&](int r) { return double(r - 1) * double(r - 1); };
  double total = 0;
  for (int r : n) total += cells(r);
  // Step down the chart furthest above its share (ties: lowest index) until the total fits.
  while (total > S) {
    size_t worst = count;
    double worstRatio = 0;
    for (size_t i = 0; i < count; ++i) {
      if (n[i] <= capped.minResolution) continue;
      const double ratio = cells(n[i]) / std::max(share[i], 1e-300);
      if (worst == count || ratio > worstRatio) worst = i, worstRatio = ratio;
    }
    if (worst == count) break;  // every chart at the minimum: the budget is too small for the charts
    total -= cells(n[worst]);
    n[worst] = (n[worst] - 1) / 2 + 1;
    total += cells(n[worst]);
  }
  // What the rounding left over goes to the chart furthest below its share whose next size still
  // fits (ties: lowest index), until none fits: sizes step by 4x in cells, so a step down of a
  // large chart can leave room for smaller ones. Charts at or above their share keep their size.
  for (;;) {
    size_t best = count;
    double bestRatio = 0;
    for (size_t i = 0; i < count; ++i) {
      const int up = 2 * n[i] - 1;
      if (up > capped.maxResolution || total - cells(n[i]) + cells(up) > S || !(cells(n[i]) < share[i])) continue;
      const double ratio = std::max(share[i], 1e-300) / cells(n[i]);
      if (best == count || ratio > bestRatio) best = i, bestRatio = ratio;
    }
    if (best == count) break;
    total += cells(2 * n[best] - 1) - cells(n[best]);
    n[best] = 2 * n[best] - 1;
  }
  return n;
}

Scene bakeScene(const InputScene& input, const SceneBakeOptions& options, SceneBakeReport* reportOut,
                const std::function<void(const std::string&)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  SceneBakeReport report;
  report.notes = input.notes;
  auto note = [&](const std::string& line) {
    report.notes.push_back(line);
    if (progress) progress("note: " + line);
  };

  // Meshes some node references, and the largest scale of their instances.
  const std::vector<glm::dmat4> world = input.worldTransforms();
  std::vector<double> meshScale(input.meshes.size(), 0.0);
  std::vector<uint8_t> used(input.meshes.size(), 0);
  for (size_t i = 0; i < input.nodes.size(); ++i) {
    const int m = input.nodes[i].mesh;
    if (m < 0 || size_t(m) >= input.meshes.size()) continue;
    used[size_t(m)] = 1;
    meshScale[size_t(m)] = std::max(meshScale[size_t(m)], largestScale(world[i]));
    ++report.instances;
  }

  // Repair every primitive into components; find their features for the budget.
  std::vector<Job> jobs;
  for (uint32_t m = 0; m < input.meshes.size(); ++m) {
    if (!used[m]) continue;
    ++report.meshes;
    const InputMesh& mesh = input.meshes[m];
    for (uint32_t p = 0; p < mesh.primitives.size(); ++p) {
      const InputPrimitive& prim = mesh.primitives[p];
      const std::string label = input.source + ": " + prim.label;
      if (prim.triangles.empty()) {
        note(prim.label + ": no triangles");
        continue;
      }
      RepairStats stats;
      std::vector<RepairedComponent> comps;
      try {
        comps = repairSoup(prim.points, prim.triangles, label, &stats);
      } catch (const Error& e) {
        note(std::string(e.what()).substr(input.source.size() + 2));
        continue;
      }
      add(report.repair, stats);
      // Normal seams per component; normals that are continuous everywhere (a writer that
      // averages normals, as many do) say nothing about intent: Auto then uses the dihedral rule.
      std::vector<std::vector<std::pair<uint32_t, uint32_t>>> seams(comps.size());
      size_t seamCount = 0;
      if (options.sharp != SharpSource::Dihedral)
        for (size_t c = 0; c < comps.size(); ++c) {
          seams[c] = normalSeams(comps[c].mesh, comps[c], prim, options.normalSplitDeg);
          seamCount += seams[c].size();
        }
      const bool byNormals = seamCount > 0;
      const bool byAngle = options.sharp == SharpSource::Dihedral || options.sharp == SharpSource::Both ||
                           (options.sharp == SharpSource::Auto && !byNormals) ||
                           (options.sharp == SharpSource::Normals && prim.normals.empty());
      for (uint32_t c = 0; c < comps.size(); ++c) {
        Job job;
        job.mesh = m, job.primitive = p, job.component = c;
        job.sharpAngleDeg = byAngle ? options.sharpAngleDeg : 180.0;
        if (byNormals) job.userEdges = std::move(seams[c]);
        job.normalSeams = job.userEdges.size();
        FeatureOptions fo;
        fo.sharpAngleDeg = job.sharpAngleDeg;
        fo.userEdges = job.userEdges;
        const Features features = detectFeatures(comps[c].mesh, fo);
        double area = 0, length = 0;
        for (uint32_t f = 0; f < comps[c].mesh.numFaces(); ++f) area += comps[c].mesh.faceArea(Face(f));
        for (uint32_t e = 0; e < comps[c].mesh.numEdges(); ++e)
          if (features.isSharp(Edge(e))) length += comps[c].mesh.edgeLength(Edge(e));
        const double s = meshScale[m];
        job.area = area * s * s;
        job.sharpLength = length * s;
        job.comp = std::move(comps[c]);
        jobs.push_back(std::move(job));
      }
    }
  }
  if (!options.userEdges.empty()) {
    if (jobs.size() != 1)
      throw Error(ErrorKind::InvalidArgument, input.source + ": extra sharp edges need an input of one chart (it has " +
                                                  std::to_string(jobs.size()) + ")");
    const SurfaceMesh& mesh = jobs[0].comp.mesh;
    std::map<std::array<double, 3>, uint32_t> vertexAt;
    for (uint32_t v = 0; v < mesh.numVertices(); ++v) {
      const Vec3& p = mesh.position(Vertex(v));
      vertexAt.emplace(std::array<double, 3>{p.x, p.y, p.z}, v);
    }
    auto find = [&](const Vec3& p) {
      const auto it = vertexAt.find({p.x, p.y, p.z});
      return it == vertexAt.end() ? kInvalid : it->second;
    };
    for (const auto& [a, b] : options.userEdges) {
      const uint32_t va = find(a), vb = find(b);
      if (va == kInvalid || vb == kInvalid || !mesh.findHalfedge(Vertex(va), Vertex(vb)).valid())
        throw Error(ErrorKind::InvalidArgument, input.source + ": extra sharp edge from (" + std::to_string(a.x) + ", " +
                                                    std::to_string(a.y) + ", " + std::to_string(a.z) + ") is not an edge of the mesh");
      jobs[0].userEdges.emplace_back(std::min(va, vb), std::max(va, vb));
    }
  }

  std::vector<double> areas, lengths;
  for (const Job& j : jobs) areas.push_back(j.area), lengths.push_back(j.sharpLength);
  const std::vector<int> resolution = distributeBudget(areas, lengths, options);

  // Bake.
  Scene scene;
  scene.source = input.source;
  scene.upAxis = input.upAxis;
  for (const InputMaterial& m : input.materials) scene.materials.push_back(m.factors);
  const uint32_t defaultMaterial = uint32_t(scene.materials.size());
  scene.materials.push_back(Material{"default"});
  std::vector<int> meshIndex(input.meshes.size(), -1);
  for (uint32_t m = 0; m < input.meshes.size(); ++m)
    if (used[m]) {
      meshIndex[m] = int(scene.meshes.size());
      scene.meshes.push_back(SceneMesh{input.meshes[m].name, {}});
    }
  bool defaultUsed = false;
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Job& job = jobs[j];
    const InputPrimitive& prim = input.meshes[job.mesh].primitives[job.primitive];
    const auto t0 = std::chrono::steady_clock::now();
    ChartReport cr;
    cr.mesh = job.mesh, cr.primitive = job.primitive, cr.component = job.component;
    cr.faces = job.comp.mesh.numFaces();
    cr.normalSeams = job.normalSeams;
    BakeOptions bo;
    bo.sharpAngleDeg = job.sharpAngleDeg;
    bo.snap = options.snap;
    bo.userEdges = job.userEdges;
    bo.param = options.param;
    bo.cutAugmentations = options.cutAugmentations;
    bo.rectangles = options.rectangles;
    bo.refineSpacings = options.refineSpacings;
    bo.source = input.source;
    const std::string where = prim.label + (jobs.size() > 1 ? " component " + std::to_string(job.component) : "");
    const InputMaterial* material =
        prim.material >= 0 && size_t(prim.material) < input.materials.size() ? &input.materials[size_t(prim.material)] : nullptr;
    // Auto's single chart, where it won the choice (and so needs no second bake).
    std::optional<GeometryImage> keptSingle;
    BakeReport singleReport;
    std::string singleFailed;  // why the one chart did not bake at its resolution, tried above
    // The component's single chart at its budget, and the measurement both choices below use:
    // the dihedral rule even where the sharp edges come from the input's normals (their job
    // angle is then 180: neither side would have sharp edges to recall).
    const auto bakeSingle = [&] {
      BakeOptions one = bo;
      one.resolution = resolution[j];
      one.levels = 1;
      return bake(withFourBoundaryVertices(job.comp.mesh), one, &singleReport);
    };
    EvalOptions choice;
    choice.sharpAngleDeg = options.sharpAngleDeg;
    choice.samplesPerMesh = kChoiceSamples;
    if (options.charts == 0) {
      const bool attributes = (material && material->baseColorTexture.texture >= 0 && !prim.texcoords.empty()) ||
                              !prim.colors.empty();
      std::vector<ChartBake> baked;
      SpacingRefinement refinement;
      double chartsSeconds = 0;
      bool overBudget = false;  // the charts at the samples they need, more than the budget
      const size_t budget = size_t(resolution[j]) * size_t(resolution[j]);
      if (attributes) {
        note(where + ": one chart (multi-chart bakes keep no base colour yet)");
      } else {
        std::string chartsError;  // why the multi-chart bake failed
        size_t needed = 0;        // where no plan of charts fits: the cheapest one's samples
        try {
          baked = bakeCharts(job.comp.mesh, bo, budget, nullptr, &refinement);
          chartsSeconds = seconds(t0);
        } catch (const OverBudget& e) {
          chartsError = e.what();
          needed = e.needed;
        } catch (const Error& e) {
          chartsError = e.what();
        }
        // No plan of charts fits the budget. Where the one chart does not fit it either (its cut
        // needs more border samples than the grid has, so the fallback below would bake it at
        // 2N - 1) or folds over more than kVetoFlipped of its area, the cheapest plan of charts at
        // the samples it needs, where that is less than (2N - 1)^2 and the fallback could grow
        // (not an exact --resolution, not past maxResolution). At 33^2 (`gim eval --samples
        // 200000`): the perforated plate's one chart took 65 x 65, 38.2 dB, folded 0.21, its 118
        // charts 2090 samples, 47.5 dB, 0; the slab of genus 10's one chart folded 0.20 (39.3 dB),
        // its 56 charts took 1312 samples, 59.0 dB, 1.7e-3.
        const int twice = 2 * resolution[j] - 1;
        const bool mayGrow = !(options.resolution > 0 && jobs.size() == 1) &&
                             twice <= std::max(resolution[j], options.maxResolution);
        const size_t ceiling = size_t(twice) * size_t(twice) - 1;
        if (baked.empty() && needed > 0 && needed <= ceiling && mayGrow && options.levels == 1) {
          std::string singleWhy;
          const auto t1 = std::chrono::steady_clock::now();
          try {
            keptSingle = bakeSingle();
            cr.seconds = seconds(t1);
          } catch (const Error& f) {
            // Any other failure is the fallback's to try again and report.
            if (f.kind() == ErrorKind::InvalidArgument || f.kind() == ErrorKind::Topology) {
              singleWhy = "one chart does not fit (" + std::string(f.what()) + ")";
              singleFailed = f.what();
            }
          }
          if (keptSingle) {
            try {
              const double folded = evaluate(job.comp.mesh, remesh(*keptSingle).mesh, choice).flippedShare;
              if (folded > kVetoFlipped) {
                char buf[80];
                std::snprintf(buf, sizeof buf, "one chart folds over %.1e of its area", folded);
                singleWhy = buf;
              }
            } catch (const Error&) {
              // Not measurable: the one chart stays.
            }
          }
          if (!singleWhy.empty()) {
            BakeOptions over = bo;
            over.chartsCeiling = ceiling;
            try {
              baked = bakeCharts(job.comp.mesh, over, budget, nullptr, &refinement);
              chartsSeconds = seconds(t0);
              overBudget = true;
              size_t total = 0;
              for (const ChartBake& c : baked) total += c.image.pixels();
              note(where + ": " + std::to_string(baked.size()) + " charts, " + std::to_string(total) + " samples (" +
                   std::to_string(budget) + " asked for): " + singleWhy + "; no plan of charts fits " +
                   std::to_string(budget) + " samples");
              keptSingle.reset();
              singleFailed.clear();
            } catch (const Error& g) {
              chartsError += "; at the samples they need: " + std::string(g.what());
            }
          }
        }
        if (!chartsError.empty() && !overBudget) note(where + ": one chart (multi-chart bake failed: " + chartsError + ")");
      }
      if (!baked.empty() && !overBudget) {
        // The charts and the component's single chart at the same budget are measured against
        // the component (kChoiceSamples surface samples) on three counts: PSNR (by more than
        // kChoiceMarginDb; exact bakes of planar parts, above kExactPsnrDb, tie), sharp recall (by
        // more than kChoiceRecallSlack) and flipped share (by more than kChoiceFlippedSlack).
        // The single chart is kept where it is better on more counts than the charts are, loses
        // none by more than kVeto* and has no more non-manifold edges: on scans whose noise makes
        // many small sharp regions, and at budgets that only afford the charts' minimum sizes.
        // (A starved single chart can have a non-manifold edge: the rocker arm's at 33^2 measured
        // 52.1 dB against 50.3 dB for 11 watertight charts while its cut's two paths around the
        // handle were one chord; the seam layout now gives them 2 spacings each where they fit.)
        try {
          const auto t1 = std::chrono::steady_clock::now();
          GeometryImage single = bakeSingle();
          const double singleSeconds = seconds(t1);
          const EvalResult a = evaluate(job.comp.mesh, remesh(single).mesh, choice);
          const EvalResult b = evaluate(job.comp.mesh, remeshCharts(baked), choice);
          // +1 where the single chart is better by more than `slack`, -1 where the charts are.
          const auto count = [](double singleBetterBy, double slack) {
            return singleBetterBy > slack ? 1 : singleBetterBy < -slack ? -1 : 0;
          };
          // Both above kExactPsnrDb are exact (float round-off apart): a tie.
          const int singleWins = count(std::min(a.psnr, kExactPsnrDb) - std::min(b.psnr, kExactPsnrDb), kChoiceMarginDb) +
                                 count(a.sharpRecall - b.sharpRecall, kChoiceRecallSlack) +
                                 count(b.flippedShare - a.flippedShare, kChoiceFlippedSlack);
          const bool vetoed = std::min(b.psnr, kExactPsnrDb) - std::min(a.psnr, kExactPsnrDb) > kVetoDb ||
                              b.sharpRecall - a.sharpRecall > kVetoRecall || a.flippedShare - b.flippedShare > kVetoFlipped ||
                              a.nonManifoldEdges > b.nonManifoldEdges;
          if (singleWins > 0 && !vetoed) {
            char buf[200];
            std::snprintf(buf, sizeof buf,
                          ": one chart (it measures %.1f dB, recall %.3f, flipped %.1e against %.1f dB, %.3f, %.1e for "
                          "%zu charts)",
                          a.psnr, a.sharpRecall, a.flippedShare, b.psnr, b.sharpRecall, b.flippedShare, baked.size());
            note(where + buf);
            baked.clear();
            // The fallback below would bake the same chart again; without levels it is this one.
            if (options.levels == 1) {
              keptSingle = std::move(single);
              cr.seconds = singleSeconds;
            }
          }
        } catch (const Error& e) {
          note(where + ": " + std::to_string(baked.size()) + " charts kept unmeasured (" + std::string(e.what()) + ")");
        }
      }
      if (!baked.empty()) {
        const double perChart = chartsSeconds / double(baked.size());
        for (size_t c = 0; c < baked.size(); ++c) {
          ChartReport r = cr;
          r.faces = baked[c].faceOf.size();
          r.width = baked[c].image.width;
          r.height = baked[c].image.height;
          r.bake = std::move(baked[c].report);
          r.seconds = perChart;
          Chart chart;
          chart.image = std::move(baked[c].image);
          chart.mesh = uint32_t(meshIndex[job.mesh]);
          chart.material = material ? uint32_t(prim.material) : defaultMaterial;
          defaultUsed |= !material;
          scene.meshes[chart.mesh].charts.push_back(uint32_t(scene.charts.size()));
          scene.charts.push_back(std::move(chart));
          report.charts.push_back(std::move(r));
        }
        if (progress) {
          char buf[160];
          std::snprintf(buf, sizeof buf, "%zu charts: %zu faces, %.3f s (%.3f s with the choice)", baked.size(), cr.faces,
                        chartsSeconds, seconds(t0));
          std::string line = where + ": " + buf;
          if (refinement.tried && refinement.before > 0 && refinement.after > 0) {
            // A split: the folded share and the component's PSNR. Otherwise the charts' squared
            // error against their own surfaces, in dB as PSNR counts it (not kept with a lower
            // error: the candidate folded more).
            if (refinement.split > 0 && refinement.area > 0)
              std::snprintf(buf, sizeof buf, "; %zu folded charts split (folded share %.1e -> %.1e, PSNR %.2f -> %.2f dB)",
                            refinement.split, refinement.flippedUnsplit / refinement.area,
                            refinement.flippedAfter / refinement.area, refinement.psnrUnsplit, refinement.psnrSplit);
            else
              std::snprintf(buf, sizeof buf, "; measured spacings %s (charts' error %+.2f dB)",
                            refinement.kept                            ? "kept"
                            : refinement.after < refinement.before ? "not kept, they folded more"
                                                                       : "not kept",
                            10 * std::log10(refinement.after / refinement.before));
            line += buf;
          }
          progress(line);
        }
        continue;
      }
    }
    GeometryImage image;
    Parameterization param;
    LodChain lod;
    bool ok = false;
    std::string lastError = singleFailed;
    if (keptSingle) {
      image = std::move(*keptSingle);
      cr.bake = singleReport;
      cr.width = cr.height = resolution[j];
      ok = true;
    }
    // A cut mesh may need more border samples than a small grid has: retry once at double size.
    // (Where it was tried above and did not fit, at double size straight away.)
    for (int n = singleFailed.empty() ? resolution[j] : 2 * resolution[j] - 1;
         !ok && n <= std::max(resolution[j], options.maxResolution); n = 2 * n - 1) {
      bo.resolution = n;
      bo.levels = options.levels;
      if (bo.levels != 1 && !isLodSize(n)) {
        note(where + ": no LOD chain at " + std::to_string(n) + "x" + std::to_string(n) + " (needs 2^k + 1 >= " +
             std::to_string(kLodMinSize) + ")");
        bo.levels = 1;
      }
      try {
        const SurfaceMesh mesh = withFourBoundaryVertices(job.comp.mesh);
        image = bake(mesh, bo, &cr.bake, {}, &param, &lod);
        cr.width = cr.height = n;
        ok = true;
        if (n != resolution[j]) {
          const std::string r = std::to_string(resolution[j]), d = std::to_string(n);
          note(where + ": baked at " + d + "x" + d + ", " + std::to_string(size_t(n) * size_t(n)) + " samples, not the " +
               r + "x" + r + " it was given (" + lastError + ")");
        }
      } catch (const Error& e) {
        lastError = e.what();
        if (e.kind() != ErrorKind::InvalidArgument && e.kind() != ErrorKind::Topology) break;
        if ((options.resolution > 0 && jobs.size() == 1) || n != resolution[j]) break;
      }
    }
    if (!ok) {
      note(where + ": not baked (" + lastError + ")");
      continue;
    }
    const InputTexture* texture = material && material->baseColorTexture.texture >= 0 &&
                                          size_t(material->baseColorTexture.texture) < input.textures.size() &&
                                          !input.textures[size_t(material->baseColorTexture.texture)].image.empty()
                                      ? &input.textures[size_t(material->baseColorTexture.texture)]
                                      : nullptr;
    Chart chart;
    if ((texture && !prim.texcoords.empty()) || !prim.colors.empty()) {
      // The component's triangles with their input corners' attributes.
      const SurfaceMesh& cm = job.comp.mesh;
      std::vector<Triangle> tris(cm.numFaces());
      std::vector<glm::vec2> uv;
      std::vector<glm::vec4> colors;
      for (uint32_t f = 0; f < cm.numFaces(); ++f) {
        const auto v = cm.vertices(Face(f));
        for (int k = 0; k < 3; ++k) {
          tris[f][size_t(k)] = v[size_t(k)].idx;
          const uint32_t corner = job.comp.inputCorner[f][size_t(k)];
          const uint32_t point = prim.triangles[corner / 3][corner % 3];
          if (texture && !prim.texcoords.empty()) uv.push_back(prim.texcoords[point]);
          if (!prim.colors.empty()) colors.push_back(prim.colors[point]);
        }
      }
      ColorSource src;
      src.points = cm.positions();
      src.triangles = tris;
      src.cornerTexcoords = uv;
      src.cornerColors = colors;
      src.texture = uv.empty() ? nullptr : texture;
      if (material) src.ref = material->baseColorTexture;
      chart.baseColor = sampleBaseColor(image, param.mesh, param.uv, src, options.textureScale);
      cr.textured = true;
    }
    chart.image = std::move(image);
    chart.lod = std::move(lod);
    chart.mesh = uint32_t(meshIndex[job.mesh]);
    chart.material = material ? uint32_t(prim.material) : defaultMaterial;
    defaultUsed |= !material;
    scene.meshes[chart.mesh].charts.push_back(uint32_t(scene.charts.size()));
    scene.charts.push_back(std::move(chart));
    if (!keptSingle) cr.seconds = seconds(t0);
    if (progress) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "chart %zu/%zu: %zu faces, %dx%d%s, %.3f s", j + 1, jobs.size(), cr.faces,
                    cr.width, cr.height, cr.textured ? ", base colour" : "", cr.seconds);
      progress(where + ": " + buf);
    }
    report.charts.push_back(std::move(cr));
  }
  if (scene.charts.empty())
    throw Error(jobs.empty() ? ErrorKind::EmptyMesh : ErrorKind::Topology,
                input.source + ": nothing bakeable is left" +
                    (report.notes.empty() ? std::string() : " (" + report.notes.back() + ")"));
  // Drop the default material when nothing uses it (keeps the file's material list as it was).
  if (!defaultUsed) scene.materials.pop_back();
  if (scene.materials.empty()) scene.materials.push_back(Material{"default"});

  // Nodes as they are; a mesh whose charts all failed stays referenced (an empty mesh).
  scene.nodes = input.nodes;
  for (Node& node : scene.nodes)
    if (node.mesh >= 0) node.mesh = meshIndex[size_t(node.mesh)];
  scene.roots = input.roots;
  report.seconds = seconds(start);
  if (reportOut) *reportOut = std::move(report);
  return scene;
}

}  // namespace gim

namespace gim {

SurfaceMesh repairedWorldMesh(const InputScene& input, RepairStats* statsOut) {
  const std::vector<glm::dmat4> world = input.worldTransforms();
  std::vector<Vec3> points;
  std::vector<Triangle> tris;
  RepairStats total;
  for (size_t n = 0; n < input.nodes.size(); ++n) {
    const int m = input.nodes[n].mesh;
    if (m < 0 || size_t(m) >= input.meshes.size()) continue;
    const glm::dmat4& w = world[n];
    const bool flip = glm::determinant(glm::dmat3(w)) < 0;
    for (const InputPrimitive& prim : input.meshes[size_t(m)].primitives) {
      if (prim.triangles.empty()) continue;
      std::vector<Vec3> wp(prim.points.size());
      for (size_t i = 0; i < wp.size(); ++i) wp[i] = Vec3(w * glm::dvec4(prim.points[i], 1.0));
      std::vector<Triangle> wt = prim.triangles;
      if (flip)
        for (Triangle& t : wt) std::swap(t[1], t[2]);
      RepairStats stats;
      std::vector<RepairedComponent> comps;
      try {
        comps = repairSoup(wp, wt, input.source + ": " + prim.label, &stats);
      } catch (const Error&) {
        continue;  // nothing left of this primitive
      }
      add(total, stats);
      for (const RepairedComponent& c : comps) {
        const uint32_t base = uint32_t(points.size());
        points.insert(points.end(), c.mesh.positions().begin(), c.mesh.positions().end());
        for (uint32_t f = 0; f < c.mesh.numFaces(); ++f) {
          const auto v = c.mesh.vertices(Face(f));
          tris.push_back({base + v[0].idx, base + v[1].idx, base + v[2].idx});
        }
      }
    }
  }
  if (tris.empty()) throw Error(ErrorKind::EmptyMesh, input.source + ": no faces left after repair");
  if (statsOut) *statsOut = total;
  return SurfaceMesh::build(std::move(points), tris, input.source);
}

}  // namespace gim
