#include "repair/repair.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numeric>

#include "core/error.h"

namespace gim {

namespace {

// A face that survived welding and cleaning.
struct CleanFace {
  uint32_t triangle;            // input triangle index
  std::array<uint32_t, 3> v;    // welded vertices (input point indices), input corner order
  double twiceArea;
};

bool finite(const Vec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

uint64_t bitsOf(double d) {
  d += 0.0;  // -0 becomes +0
  uint64_t u;
  std::memcpy(&u, &d, sizeof u);
  return u;
}

uint64_t mix(uint64_t x) {  // splitmix64's finalizer
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// weld[i]: the lowest referenced point at the position of point i, for referenced finite points;
// i for the others. Open addressing on the coordinates' bits; ids depend only on input order.
std::vector<uint32_t> weldPoints(std::span<const Vec3> points, std::span<const Triangle> triangles,
                                 size_t& welded) {
  const size_t n = points.size();
  std::vector<uint8_t> used(n, 0);
  for (const Triangle& t : triangles)
    for (uint32_t i : t) used[i] = 1;
  std::vector<uint32_t> weld(n);
  std::iota(weld.begin(), weld.end(), 0u);
  size_t slots = 16;
  while (slots < 2 * n) slots *= 2;
  const size_t mask = slots - 1;
  std::vector<uint32_t> table(slots, kInvalid);
  for (uint32_t i = 0; i < n; ++i) {
    if (!used[i] || !finite(points[i])) continue;
    const uint64_t x = bitsOf(points[i].x), y = bitsOf(points[i].y), z = bitsOf(points[i].z);
    size_t h = mix(x ^ mix(y ^ mix(z))) & mask;
    for (;; h = (h + 1) & mask) {
      const uint32_t j = table[h];
      if (j == kInvalid) {
        table[h] = i;
        break;
      }
      if (bitsOf(points[j].x) == x && bitsOf(points[j].y) == y && bitsOf(points[j].z) == z) {
        weld[i] = j;
        ++welded;
        break;
      }
    }
  }
  return weld;
}

// SurfaceMesh::build's degenerate-face test (engine/mesh/mesh.cpp), term for term: twice the
// area, or -1 when build would refuse the face. Swapping corners 1 and 2 (a flip) negates the
// cross product exactly, so a flipped face gets the same verdict.
double twiceAreaOrDegenerate(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double longest = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
  const double twiceArea = glm::length(glm::cross(b - a, c - a));
  return twiceArea > 1e-12 * longest * longest ? twiceArea : -1.0;
}

// Steps 2 and 3: degenerate faces, then duplicates of an earlier face (by sorted vertex triple).
std::vector<CleanFace> cleanFaces(std::span<const Vec3> points, std::span<const Triangle> triangles,
                                  const std::vector<uint32_t>& weld, RepairStats& st) {
  std::vector<CleanFace> faces;
  faces.reserve(triangles.size());
  for (uint32_t t = 0; t < triangles.size(); ++t) {
    const std::array<uint32_t, 3> v = {weld[triangles[t][0]], weld[triangles[t][1]], weld[triangles[t][2]]};
    double area = -1.0;
    if (v[0] != v[1] && v[1] != v[2] && v[0] != v[2] && finite(points[v[0]]) && finite(points[v[1]]) &&
        finite(points[v[2]]))
      area = twiceAreaOrDegenerate(points[v[0]], points[v[1]], points[v[2]]);
    if (area < 0) {
      ++st.degenerateFaces;
      continue;
    }
    faces.push_back({t, v, area});
  }

  struct Key {  // sorted vertex triple, then face index
    uint64_t ab, ci;
    bool operator<(const Key& o) const { return ab != o.ab ? ab < o.ab : ci < o.ci; }
  };
  std::vector<Key> keys(faces.size());
  for (uint32_t i = 0; i < faces.size(); ++i) {
    std::array<uint32_t, 3> s = faces[i].v;
    std::sort(s.begin(), s.end());
    keys[i] = {uint64_t(s[0]) << 32 | s[1], uint64_t(s[2]) << 32 | i};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<uint8_t> duplicate(faces.size(), 0);
  for (size_t i = 1; i < keys.size(); ++i)
    if (keys[i].ab == keys[i - 1].ab && keys[i].ci >> 32 == keys[i - 1].ci >> 32) duplicate[uint32_t(keys[i].ci)] = 1;
  size_t kept = 0;
  for (size_t i = 0; i < faces.size(); ++i)
    if (!duplicate[i]) faces[kept++] = faces[i];
  st.duplicateFaces += faces.size() - kept;
  faces.resize(kept);
  return faces;
}

// Side s = 3 * f + k of a face runs from corner k to corner k + 1.
uint32_t sideFrom(const std::vector<CleanFace>& faces, uint32_t s) { return faces[s / 3].v[s % 3]; }
uint32_t sideTo(const std::vector<CleanFace>& faces, uint32_t s) { return faces[s / 3].v[(s % 3 + 1) % 3]; }

// Step 4: partner[s] is the other side of the edge of side s when exactly two faces share it,
// kInvalid for a boundary edge and for an edge of more than two faces (counted, cut).
std::vector<uint32_t> pairSides(const std::vector<CleanFace>& faces, size_t numPoints, size_t& nonManifoldEdges) {
  const uint32_t ns = uint32_t(3 * faces.size());
  // Sides bucketed by their lower end point (counting sort), each bucket sorted by (upper end
  // point, side): equal upper ends are one edge.
  std::vector<uint32_t> start(numPoints + 1, 0);
  for (uint32_t s = 0; s < ns; ++s) ++start[std::min(sideFrom(faces, s), sideTo(faces, s)) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<uint64_t> bucket(ns);  // upper end point << 32 | side
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (uint32_t s = 0; s < ns; ++s) {
      const uint32_t a = sideFrom(faces, s), b = sideTo(faces, s);
      bucket[fill[std::min(a, b)]++] = uint64_t(std::max(a, b)) << 32 | s;
    }
  }

  std::vector<uint32_t> partner(ns, kInvalid);
  for (size_t v = 0; v < numPoints; ++v) {
    const auto b = bucket.begin() + start[v], e = bucket.begin() + start[v + 1];
    std::sort(b, e);
    for (auto g = b; g != e;) {
      auto ge = g;
      while (ge != e && *ge >> 32 == *g >> 32) ++ge;
      if (ge - g == 2) {
        partner[uint32_t(g[0])] = uint32_t(g[1]);
        partner[uint32_t(g[1])] = uint32_t(g[0]);
      } else if (ge - g > 2) {
        ++nonManifoldEdges;
      }
      g = ge;
    }
  }
  return partner;
}

struct Orientation {
  std::vector<uint32_t> component;  // per face, numbered by lowest face
  std::vector<uint8_t> flipped;     // per face
  uint32_t numComponents = 0;
};

// Step 5: breadth-first from each component's lowest face; an edge whose faces disagree once
// both are oriented is cut (partner cleared on both sides) and counted.
Orientation orient(const std::vector<CleanFace>& faces, std::vector<uint32_t>& partner, size_t& nonManifoldEdges) {
  const uint32_t nf = uint32_t(faces.size());
  auto forward = [&](uint32_t s) { return uint8_t(sideFrom(faces, s) < sideTo(faces, s)); };
  Orientation o;
  o.component.assign(nf, kInvalid);
  o.flipped.assign(nf, 0);
  std::vector<uint32_t> queue;
  queue.reserve(nf);
  for (uint32_t seed = 0; seed < nf; ++seed) {
    if (o.component[seed] != kInvalid) continue;
    const uint32_t c = o.numComponents++;
    o.component[seed] = c;
    queue.assign(1, seed);
    for (size_t head = 0; head < queue.size(); ++head) {
      const uint32_t f = queue[head];
      for (uint32_t s = 3 * f; s < 3 * f + 3; ++s) {
        const uint32_t p = partner[s];
        if (p == kInvalid) continue;
        const uint32_t g = p / 3;
        const uint8_t dirF = forward(s) ^ o.flipped[f];  // direction of the edge as f runs it
        if (o.component[g] == kInvalid) {
          o.component[g] = c;
          o.flipped[g] = forward(p) ^ dirF ^ 1u;        // g must run it the other way
          queue.push_back(g);
        } else if ((forward(p) ^ o.flipped[g]) == dirF) {
          partner[s] = partner[p] = kInvalid;
          ++nonManifoldEdges;
        }
      }
    }
  }
  return o;
}

// Step 6, first half: each component keeps the orientation of the larger area (ties: its
// lowest face's).
void keepMajority(const std::vector<CleanFace>& faces, Orientation& o, size_t& reoriented) {
  std::vector<double> flippedArea(o.numComponents, 0.0), keptArea(o.numComponents, 0.0);
  for (size_t f = 0; f < faces.size(); ++f)
    (o.flipped[f] ? flippedArea : keptArea)[o.component[f]] += faces[f].twiceArea;
  for (size_t f = 0; f < faces.size(); ++f) {
    const uint32_t c = o.component[f];
    if (flippedArea[c] > keptArea[c]) o.flipped[f] ^= 1u;
    reoriented += o.flipped[f];
  }
}

struct DisjointSets {
  std::vector<uint32_t> parent;
  explicit DisjointSets(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// Step 7: corners 3 * f + j at the same welded vertex, linked across uncut edges, form a fan.
DisjointSets linkFans(const std::vector<CleanFace>& faces, const std::vector<uint32_t>& partner) {
  DisjointSets fans(partner.size());
  for (uint32_t s = 0; s < partner.size(); ++s) {
    const uint32_t p = partner[s];
    if (p == kInvalid || p < s) continue;
    const uint32_t a = s, b = 3 * (s / 3) + (s % 3 + 1) % 3;  // corners of side s: from, to
    const uint32_t pa = p, pb = 3 * (p / 3) + (p % 3 + 1) % 3;
    if (sideFrom(faces, s) == sideFrom(faces, p)) {
      fans.unite(a, pa);
      fans.unite(b, pb);
    } else {
      fans.unite(a, pb);
      fans.unite(b, pa);
    }
  }
  return fans;
}

// The faces SurfaceMesh::build names in its message (it was given source "", so the message
// starts ": face N" or ": vertex N"); all faces when it names neither.
std::vector<uint32_t> refusedFaces(const char* what, const std::vector<Triangle>& tris) {
  unsigned n = 0;
  std::vector<uint32_t> out;
  if (std::sscanf(what, ": face %u", &n) == 1 && n < tris.size()) return {n};
  const bool vertex = std::sscanf(what, ": vertex %u", &n) == 1;
  for (uint32_t f = 0; f < tris.size(); ++f)
    if (!vertex || std::find(tris[f].begin(), tris[f].end(), n) != tris[f].end()) out.push_back(f);
  if (out.empty())
    for (uint32_t f = 0; f < tris.size(); ++f) out.push_back(f);
  return out;
}

double signedVolume6(const std::vector<Vec3>& p, const std::vector<Triangle>& tris) {
  double sum = 0.0;
  const Vec3 o = p[0];
  for (const Triangle& t : tris) sum += glm::dot(p[t[0]] - o, glm::cross(p[t[1]] - o, p[t[2]] - o));
  return sum;
}

// Builds one SurfaceMesh per component (faces in input order, vertices one per fan in order of
// first use); turns closed ones of negative volume inside out. Faces build refuses go to
// `refused` (indices into `faces`) and their component is left out.
std::vector<RepairedComponent> assemble(std::span<const Vec3> points, std::span<const Triangle> triangles,
                                        const std::vector<CleanFace>& faces, const Orientation& o,
                                        DisjointSets& fans, RepairStats& st, std::vector<uint32_t>& refused) {
  const uint32_t nf = uint32_t(faces.size());
  std::vector<uint32_t> start(o.numComponents + 1, 0), order(nf);
  for (uint32_t f = 0; f < nf; ++f) ++start[o.component[f] + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (uint32_t f = 0; f < nf; ++f) order[fill[o.component[f]]++] = f;
  }

  std::vector<uint32_t> vertexOf(3 * size_t(nf), kInvalid);  // per fan root corner
  std::vector<uint32_t> fansAt(points.size(), 0);            // per welded vertex
  std::vector<RepairedComponent> out;
  out.reserve(o.numComponents);
  for (uint32_t c = 0; c < o.numComponents; ++c) {
    RepairedComponent rc;
    std::vector<Vec3> pts;
    std::vector<Triangle> tris;
    const std::span<const uint32_t> members(order.data() + start[c], start[c + 1] - start[c]);
    tris.reserve(members.size());
    rc.inputCorner.reserve(members.size());
    for (uint32_t f : members) {
      const std::array<uint32_t, 3> j = o.flipped[f] ? std::array<uint32_t, 3>{0, 2, 1} : std::array<uint32_t, 3>{0, 1, 2};
      const CleanFace& face = faces[f];
      Triangle t;
      std::array<uint32_t, 3> corner;
      for (int k = 0; k < 3; ++k) {
        const uint32_t root = fans.find(3 * f + j[k]);
        if (vertexOf[root] == kInvalid) {
          vertexOf[root] = uint32_t(pts.size());
          pts.push_back(points[face.v[j[k]]]);
          rc.inputPoint.push_back(triangles[face.triangle][j[k]]);
          if (++fansAt[face.v[j[k]]] == 2) ++st.nonManifoldVertices;
        }
        t[k] = vertexOf[root];
        corner[k] = 3 * face.triangle + j[k];
      }
      tris.push_back(t);
      rc.inputCorner.push_back(corner);
    }
    try {
      rc.mesh = SurfaceMesh::build(pts, tris, std::string());
      if (rc.mesh.numHalfedges() == 3 * rc.mesh.numFaces() && signedVolume6(pts, tris) < 0) {
        for (size_t f = 0; f < tris.size(); ++f) {
          std::swap(tris[f][1], tris[f][2]);
          std::swap(rc.inputCorner[f][1], rc.inputCorner[f][2]);
        }
        rc.mesh = SurfaceMesh::build(std::move(pts), tris, std::string());
        ++st.flippedComponents;
      }
    } catch (const Error& e) {
      for (uint32_t f : refusedFaces(e.what(), tris)) refused.push_back(members[f]);
      continue;
    }
    st.tinyComponents += tris.size() < 4;
    out.push_back(std::move(rc));
  }
  st.components = out.size();
  return out;
}

}  // namespace

std::vector<RepairedComponent> repairSoup(std::span<const Vec3> points, std::span<const Triangle> triangles,
                                          const std::string& source, RepairStats* stats) {
  RepairStats st;
  st.inputVertices = points.size();
  st.inputTriangles = triangles.size();
  if (triangles.size() > std::numeric_limits<uint32_t>::max() / 3 || points.size() >= kInvalid)
    throw Error(ErrorKind::Resource, source + ": " + std::to_string(triangles.size()) + " triangles, " +
                                         std::to_string(points.size()) + " points: too many to repair");
  for (size_t t = 0; t < triangles.size(); ++t)
    for (uint32_t i : triangles[t])
      if (i >= points.size())
        throw Error(ErrorKind::IndexOutOfRange, source + ": triangle " + std::to_string(t) + ": point index " +
                                                    std::to_string(i) + " out of range (" +
                                                    std::to_string(points.size()) + " points)");

  const std::vector<uint32_t> weld = weldPoints(points, triangles, st.weldedVertices);
  std::vector<CleanFace> faces = cleanFaces(points, triangles, weld, st);
  for (;;) {
    RepairStats pass = st;
    if (faces.empty()) {
      if (stats) *stats = pass;
      std::string what = source + ": no faces left after repair (" + std::to_string(st.degenerateFaces) +
                         " degenerate, " + std::to_string(st.duplicateFaces) + " duplicate";
      if (st.droppedFaces) what += ", " + std::to_string(st.droppedFaces) + " refused";
      throw Error(ErrorKind::EmptyMesh, what + ")");
    }
    std::vector<uint32_t> partner = pairSides(faces, points.size(), pass.nonManifoldEdges);
    Orientation o = orient(faces, partner, pass.nonManifoldEdges);
    keepMajority(faces, o, pass.reorientedFaces);
    DisjointSets fans = linkFans(faces, partner);
    std::vector<uint32_t> refused;
    std::vector<RepairedComponent> out = assemble(points, triangles, faces, o, fans, pass, refused);
    if (refused.empty()) {
      if (stats) *stats = pass;
      return out;
    }
    // Never expected (see repair.h): drop what build named and run the steps again.
    std::sort(refused.begin(), refused.end());
    refused.erase(std::unique(refused.begin(), refused.end()), refused.end());
    std::vector<uint8_t> drop(faces.size(), 0);
    for (uint32_t f : refused) drop[f] = 1;
    size_t kept = 0;
    for (size_t f = 0; f < faces.size(); ++f)
      if (!drop[f]) faces[kept++] = faces[f];
    faces.resize(kept);
    st.droppedFaces += refused.size();
  }
}

}  // namespace gim
