#include "eval/eval.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>

#include "core/error.h"
#include "eval/bvh.h"

namespace gim {

namespace {

using eval::Box;
using eval::Bvh;

constexpr uint64_t kSeedOriginal = 0x6f726967696e616cull;
constexpr uint64_t kSeedReconstruction = 0x7265636f6e737472ull;

// splitmix64: fully specified, so samples are the same with every compiler and library.
struct Rng {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

double degrees(double radians) { return radians * (180.0 / std::numbers::pi); }

double angleDeg(const Vec3& a, const Vec3& b) {
  return degrees(std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)));
}

// A triangle soup in double precision with a BVH over it.
struct Surface {
  std::vector<Vec3> points;
  std::vector<Triangle> tris;
  Bvh bvh;

  void buildBvh() {
    std::vector<Box> boxes(tris.size());
    for (size_t t = 0; t < tris.size(); ++t)
      for (uint32_t v : tris[t]) boxes[t].grow(points[v]);
    bvh = Bvh(boxes);
  }
  Vec3 corner(size_t t, int k) const { return points[tris[t][size_t(k)]]; }
  // Twice the area times the unit normal.
  Vec3 areaNormal(size_t t) const { return glm::cross(corner(t, 1) - corner(t, 0), corner(t, 2) - corner(t, 0)); }
  eval::Nearest nearest(const Vec3& p, uint32_t hint = kInvalid) const {
    return bvh.nearest(
        p, [&](uint32_t t) { return eval::pointTriangleDistance2(p, corner(t, 0), corner(t, 1), corner(t, 2)); },
        hint);
  }
};

struct SurfaceSample {
  Vec3 p;
  uint32_t tri;
  Vec3 bary;
};

// Area-uniform samples, stratified: sample i falls at a random spot of the i-th of `count`
// equal slices of the total area, so the samples come out in triangle order (coherent queries)
// and the estimates vary less than with independent draws. Zero-area triangles get none.
std::vector<SurfaceSample> sampleSurface(const Surface& s, size_t count, uint64_t seed) {
  std::vector<double> cumulative(s.tris.size());
  double total = 0;
  size_t lastPositive = 0;
  for (size_t t = 0; t < s.tris.size(); ++t) {
    const double area = 0.5 * glm::length(s.areaNormal(t));
    if (area > 0) lastPositive = t;
    total += area;
    cumulative[t] = total;
  }
  std::vector<SurfaceSample> samples(count);
  Rng rng{seed};
  size_t t = 0;
  for (size_t i = 0; i < count; ++i) {
    const double r = (double(i) + rng.uniform()) / double(count) * total;
    while (t < lastPositive && cumulative[t] <= r) ++t;
    const double root = std::sqrt(rng.uniform());
    const double v = rng.uniform();
    SurfaceSample& sample = samples[i];
    sample.bary = Vec3(1 - root, root * (1 - v), root * v);
    sample.tri = uint32_t(t);
    sample.p = sample.bary[0] * s.corner(t, 0) + sample.bary[1] * s.corner(t, 1) + sample.bary[2] * s.corner(t, 2);
  }
  return samples;
}

void checkOptions(const EvalOptions& o) {
  if (!(o.sharpAngleDeg > 0 && o.sharpAngleDeg < 180))
    throw Error(ErrorKind::InvalidArgument, "evaluate: sharp angle " + std::to_string(o.sharpAngleDeg) +
                                                " is not in (0, 180) degrees");
  if (!(o.recallTolerance >= 1e-6 && o.recallTolerance <= 1))
    throw Error(ErrorKind::InvalidArgument, "evaluate: recall tolerance " + std::to_string(o.recallTolerance) +
                                                " is not in [1e-6, 1] (a fraction of the diagonal)");
  if (o.samplesPerMesh == 0) throw Error(ErrorKind::InvalidArgument, "evaluate: samplesPerMesh must be at least 1");
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

void checkReconstruction(const RenderMesh& m) {
  if (m.normals.size() != m.positions.size())
    throw Error(ErrorKind::InvalidArgument, "reconstruction: " + std::to_string(m.normals.size()) + " normals for " +
                                                std::to_string(m.positions.size()) + " positions");
  if (m.indices.size() % 3 != 0)
    throw Error(ErrorKind::InvalidArgument,
                "reconstruction: " + std::to_string(m.indices.size()) + " indices is not a multiple of 3");
  for (size_t i = 0; i < m.indices.size(); ++i) {
    const uint32_t v = m.indices[i];
    if (v >= m.positions.size())
      throw Error(ErrorKind::IndexOutOfRange, "reconstruction: triangle " + std::to_string(i / 3) + ": index " +
                                                  std::to_string(v) + " out of range (" +
                                                  std::to_string(m.positions.size()) + " vertices)");
    if (!finite(m.positions[v]) || !finite(m.normals[v]))
      throw Error(ErrorKind::NonFinite, "reconstruction: vertex " + std::to_string(v) + ": NaN or Inf");
  }
}

// The reconstruction welded by exact position (-0 and +0 are one position).
struct Welded {
  Surface surface;
  std::vector<uint32_t> vertexOf;  // RenderMesh vertex -> welded vertex (kInvalid if unreferenced)
};

Welded weld(const RenderMesh& m) {
  Welded w;
  std::vector<uint8_t> used(m.positions.size(), 0);
  for (uint32_t v : m.indices) used[v] = 1;
  auto key = [&](uint32_t v) {
    const glm::vec3 p = m.positions[v] + glm::vec3(0.0f);  // -0 + 0 = +0
    return std::array<float, 3>{p.x, p.y, p.z};
  };
  std::vector<uint32_t> order;
  for (uint32_t v = 0; v < m.positions.size(); ++v)
    if (used[v]) order.push_back(v);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const auto ka = key(a), kb = key(b);
    return ka < kb || (ka == kb && a < b);
  });
  w.vertexOf.assign(m.positions.size(), kInvalid);
  for (size_t i = 0; i < order.size(); ++i) {
    const auto k = key(order[i]);
    if (i == 0 || k != key(order[i - 1])) w.surface.points.push_back(Vec3(k[0], k[1], k[2]));
    w.vertexOf[order[i]] = uint32_t(w.surface.points.size() - 1);
  }
  w.surface.tris.resize(m.indices.size() / 3);
  for (size_t t = 0; t < w.surface.tris.size(); ++t)
    for (size_t k = 0; k < 3; ++k) w.surface.tris[t][k] = w.vertexOf[m.indices[3 * t + k]];
  return w;
}

struct Segment {
  Vec3 a, b;
};

// Open edges and sharp edges of the welded reconstruction. An edge is sharp when its two
// triangles' face normals differ by more than the angle, or when their corner normals differ
// by more than the angle at both ends (a shading crease, as between coplanar triangles whose
// normals were split). Edges of more than two triangles are non-manifold, never sharp.
std::vector<Segment> reconstructionEdges(const RenderMesh& m, const Welded& w, double sharpAngleDeg,
                                         size_t* openEdges, size_t* nonManifoldEdges) {
  struct HalfEdge {
    uint32_t lo, hi, tri;
    bool operator<(const HalfEdge& o) const {
      return std::tie(lo, hi, tri) < std::tie(o.lo, o.hi, o.tri);
    }
  };
  const auto& tris = w.surface.tris;
  std::vector<HalfEdge> edges;
  edges.reserve(tris.size() * 3);
  for (uint32_t t = 0; t < tris.size(); ++t) {
    const Triangle& tri = tris[t];
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0]) continue;
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t a = tri[k], b = tri[(k + 1) % 3];
      edges.push_back({std::min(a, b), std::max(a, b), t});
    }
  }
  std::sort(edges.begin(), edges.end());

  auto faceNormal = [&](uint32_t t) {
    const Vec3 n = w.surface.areaNormal(t);
    const double len = glm::length(n);
    return len > 0 ? n / len : Vec3(0);
  };
  auto cornerNormal = [&](uint32_t t, uint32_t weldedVertex) {
    for (size_t k = 0; k < 3; ++k)
      if (w.surface.tris[t][k] == weldedVertex) {
        const Vec3 n(m.normals[m.indices[3 * t + k]]);
        const double len = glm::length(n);
        return len > 0 ? n / len : Vec3(0);
      }
    return Vec3(0);
  };
  auto differ = [&](const Vec3& a, const Vec3& b) {
    return a != Vec3(0) && b != Vec3(0) && angleDeg(a, b) > sharpAngleDeg;
  };

  std::vector<Segment> sharp;
  *openEdges = 0;
  *nonManifoldEdges = 0;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
    if (j - i == 1) ++*openEdges;
    if (j - i > 2) ++*nonManifoldEdges;
    if (j - i == 2) {
      const uint32_t t0 = edges[i].tri, t1 = edges[i + 1].tri, a = edges[i].lo, b = edges[i].hi;
      const bool crease = differ(faceNormal(t0), faceNormal(t1)) ||
                          (differ(cornerNormal(t0, a), cornerNormal(t1, a)) &&
                           differ(cornerNormal(t0, b), cornerNormal(t1, b)));
      if (crease) sharp.push_back({w.surface.points[a], w.surface.points[b]});
    }
    i = j;
  }
  return sharp;
}

}  // namespace

EvalResult evaluate(const SurfaceMesh& original, const RenderMesh& reconstruction, const EvalOptions& options) {
  checkOptions(options);
  checkReconstruction(reconstruction);
  EvalResult result;
  const auto bounds = original.bounds();
  result.diagonal = glm::length(bounds[1] - bounds[0]);
  const double diag = result.diagonal;

  Surface orig;
  orig.points = original.positions();
  orig.tris.resize(original.numFaces());
  for (uint32_t f = 0; f < original.numFaces(); ++f) {
    const auto vs = original.vertices(Face(f));
    orig.tris[f] = {vs[0].idx, vs[1].idx, vs[2].idx};
  }
  orig.buildBvh();

  Welded welded = weld(reconstruction);
  Surface& rec = welded.surface;
  {
    bool anyArea = false;
    for (size_t t = 0; t < rec.tris.size() && !anyArea; ++t)
      anyArea = glm::length(rec.areaNormal(t)) > 0;
    if (!anyArea) throw Error(ErrorKind::EmptyMesh, "reconstruction: no triangle with non-zero area");
  }
  rec.buildBvh();

  // Distances, both ways: surface samples plus every vertex.
  double sum2 = 0, max2 = 0;
  size_t count = 0;
  auto add = [&](double d2) {
    sum2 += d2;
    max2 = std::max(max2, d2);
    ++count;
  };
  // Samples and vertices come in mesh order, so the previous answer is a good first bound.
  uint32_t hint = kInvalid;
  auto query = [&](const Surface& target, const Vec3& p) {
    const eval::Nearest near = target.nearest(p, hint);
    hint = near.primitive;
    add(near.distance2);
    return near;
  };
  for (const SurfaceSample& s : sampleSurface(orig, options.samplesPerMesh, kSeedOriginal)) query(rec, s.p);
  hint = kInvalid;
  for (const Vec3& p : orig.points) query(rec, p);

  std::vector<double> normalError;
  normalError.reserve(options.samplesPerMesh);
  hint = kInvalid;
  size_t flippedSamples = 0;
  const std::vector<SurfaceSample> recSamples = sampleSurface(rec, options.samplesPerMesh, kSeedReconstruction);
  for (const SurfaceSample& s : recSamples) {
    const eval::Nearest near = query(orig, s.p);
    const size_t t = s.tri;
    const Vec3 recNormal = rec.areaNormal(t);
    if (glm::dot(recNormal, original.faceNormal(Face(near.primitive))) < 0) {
      // Not a fold when an original face facing the same way is about as near (beside a crease
      // sharper than 90 degrees the nearest face may be the one across it).
      const double reach = 2 * std::sqrt(near.distance2) + 1e-4 * diag;
      const eval::Nearest agree = orig.bvh.nearest(
          s.p,
          [&](uint32_t f) {
            return glm::dot(recNormal, original.faceNormal(Face(f))) > 0
                       ? eval::pointTriangleDistance2(s.p, orig.corner(f, 0), orig.corner(f, 1), orig.corner(f, 2))
                       : std::numeric_limits<double>::infinity();
          },
          kInvalid, reach * reach);
      if (agree.primitive == kInvalid) ++flippedSamples;
    }
    Vec3 n(0);
    for (int k = 0; k < 3; ++k)
      n += s.bary[k] * Vec3(reconstruction.normals[reconstruction.indices[3 * t + size_t(k)]]);
    if (!(glm::length(n) > 1e-12)) n = rec.areaNormal(t);  // opposite corner normals cancel
    normalError.push_back(angleDeg(glm::normalize(n), original.faceNormal(Face(near.primitive))));
  }
  hint = kInvalid;
  for (const Vec3& p : rec.points) query(orig, p);

  result.flippedShare = double(flippedSamples) / double(recSamples.size());
  result.rms = std::sqrt(sum2 / double(count)) / diag;
  result.hausdorff = std::sqrt(max2) / diag;
  result.psnr = result.rms > 0 ? 20.0 * std::log10(1.0 / result.rms) : std::numeric_limits<double>::infinity();

  double normalSum = 0;
  for (double e : normalError) normalSum += e;
  result.normalMeanDeg = normalSum / double(normalError.size());
  std::sort(normalError.begin(), normalError.end());  // nearest-rank percentile
  const size_t rank = size_t(std::ceil(0.95 * double(normalError.size())));
  result.normalP95Deg = normalError[std::max<size_t>(rank, 1) - 1];

  // Sharp-edge recall: original sharp edges sampled at spacing <= tolerance / 2, each sample
  // standing for its share of the edge length.
  const std::vector<Segment> recSharp =
      reconstructionEdges(reconstruction, welded, options.sharpAngleDeg, &result.openEdges,
                          &result.nonManifoldEdges);
  result.reconstructionSharpEdges = recSharp.size();
  std::vector<Box> segBoxes(recSharp.size());
  for (size_t i = 0; i < recSharp.size(); ++i) {
    segBoxes[i].grow(recSharp[i].a);
    segBoxes[i].grow(recSharp[i].b);
  }
  const Bvh segBvh(segBoxes);

  FeatureOptions featureOptions;
  featureOptions.sharpAngleDeg = options.sharpAngleDeg;
  const Features features = detectFeatures(original, featureOptions);
  result.originalSharpEdges = features.numSharpEdges;
  const double tol = options.recallTolerance * diag;
  // Edges are undirected: at 90 degrees or more, any direction recalls.
  const double cosMax =
      options.recallMaxAngleDeg >= 90 ? -1.0 : std::cos(options.recallMaxAngleDeg * std::numbers::pi / 180.0);
  double total = 0, covered = 0;
  for (uint32_t e = 0; e < original.numEdges(); ++e) {
    if (!features.isSharp(Edge(e))) continue;
    const Halfedge h = original.halfedge(Edge(e), 0);
    const Vec3 a = original.position(original.fromVertex(h)), b = original.position(original.toVertex(h));
    const double len = glm::length(b - a);
    const size_t pieces = std::max<size_t>(1, size_t(std::ceil(len / (0.5 * tol))));
    total += len;
    size_t hits = 0;
    for (size_t i = 0; i < pieces; ++i) {
      const Vec3 p = a + ((double(i) + 0.5) / double(pieces)) * (b - a);
      auto distance2 = [&](uint32_t s) {
        const Vec3 d = recSharp[s].b - recSharp[s].a;
        const double dl = glm::length(d);
        if (!(std::abs(glm::dot(d, b - a)) >= cosMax * dl * len)) return std::numeric_limits<double>::infinity();
        return eval::pointSegmentDistance2(p, recSharp[s].a, recSharp[s].b);
      };
      if (segBvh.nearest(p, distance2, kInvalid, tol * tol * (1 + 1e-12)).primitive != kInvalid) ++hits;
    }
    covered += hits == pieces ? len : len * double(hits) / double(pieces);
  }
  result.sharpRecall = total > 0 ? covered / total : 1.0;
  return result;
}

}  // namespace gim
