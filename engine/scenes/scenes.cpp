#include "scenes/scenes.h"

#include <algorithm>
#include <array>
#include <map>
#include <string>

#include "core/error.h"

namespace gim::scenes {
namespace {

constexpr size_t kMaxTriangles = size_t(1) << 28;

void checkCount(int value, const char* what) {
  if (value < 1)
    throw Error(ErrorKind::InvalidArgument, std::string(what) + " must be >= 1 (got " + std::to_string(value) + ")");
}

// Splits every triangle into s * s triangles. Points on an input edge are computed once, from
// the edge's lower-index end, so that both faces of the edge share them exactly.
void subdivide(std::vector<Vec3>& points, std::vector<Triangle>& triangles, int s) {
  if (s == 1) return;
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> edgeStart;  // first of the s - 1 edge points
  auto edgePoint = [&](uint32_t a, uint32_t b, int k) -> uint32_t {  // point k/s from a towards b
    if (k == 0) return a;
    if (k == s) return b;
    uint32_t lo = std::min(a, b), hi = std::max(a, b);
    auto [it, fresh] = edgeStart.try_emplace({lo, hi}, uint32_t(points.size()));
    if (fresh) {
      Vec3 p = points[lo], q = points[hi];
      for (int i = 1; i < s; ++i) points.push_back(p + (q - p) * (double(i) / s));
    }
    int fromLo = a == lo ? k : s - k;
    return it->second + uint32_t(fromLo - 1);
  };
  std::vector<Triangle> out;
  out.reserve(triangles.size() * size_t(s) * size_t(s));
  std::vector<uint32_t> local;  // index of lattice point (i, j): a + i/s (b - a) + j/s (c - a)
  for (const Triangle& t : triangles) {
    uint32_t a = t[0], b = t[1], c = t[2];
    local.assign(size_t(s + 1) * size_t(s + 1), kInvalid);
    auto at = [&](int i, int j) -> uint32_t& { return local[size_t(j) * size_t(s + 1) + size_t(i)]; };
    for (int j = 0; j <= s; ++j) {
      for (int i = 0; i + j <= s; ++i) {
        if (j == 0) at(i, j) = edgePoint(a, b, i);
        else if (i == 0) at(i, j) = edgePoint(a, c, j);
        else if (i + j == s) at(i, j) = edgePoint(b, c, j);
        else {
          at(i, j) = uint32_t(points.size());
          Vec3 pa = points[a], pb = points[b], pc = points[c];
          points.push_back(pa + (pb - pa) * (double(i) / s) + (pc - pa) * (double(j) / s));
        }
      }
    }
    for (int j = 0; j < s; ++j) {
      for (int i = 0; i + j < s; ++i) {
        out.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
        if (i + j + 1 < s) out.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
      }
    }
  }
  triangles = std::move(out);
}

}  // namespace

SurfaceMesh figure4Patch(int subdivision, double apexHeight) {
  checkCount(subdivision, "figure4Patch subdivision");
  if (size_t(subdivision) * size_t(subdivision) > kMaxTriangles / 8)
    throw Error(ErrorKind::Resource, "figure4Patch subdivision " + std::to_string(subdivision) + " is too large");
  if (!(apexHeight > 0 && apexHeight <= 10))
    throw Error(ErrorKind::InvalidArgument, "figure4Patch apex height must be in (0, 10]");
  const Vec2 apex(0.42, 0.57);
  // Counter-clockwise around the apex: ridge ends (z = 0) alternate with square corners.
  const Vec2 ring[8] = {{0.16, 0.0}, {1.0, 0.0}, {1.0, 0.65}, {1.0, 1.0},
                        {0.89, 1.0}, {0.0, 1.0}, {0.0, 0.35}, {0.0, 0.0}};
  std::vector<Vec3> points{Vec3(apex, apexHeight)};
  for (int i = 0; i < 8; ++i) {
    if (i % 2 == 0) {
      points.push_back(Vec3(ring[i], 0.0));
      continue;
    }
    // The square corner lies on the plane through the apex and the two neighbouring ridge ends.
    Vec3 a(apex, apexHeight), b(ring[i - 1], 0.0), c(ring[(i + 1) % 8], 0.0);
    Vec3 n = glm::cross(b - a, c - a);
    double z = a.z - (n.x * (ring[i].x - a.x) + n.y * (ring[i].y - a.y)) / n.z;
    points.push_back(Vec3(ring[i], z));
  }
  std::vector<Triangle> triangles;
  for (uint32_t i = 0; i < 8; ++i) triangles.push_back({0, 1 + i, 1 + (i + 1) % 8});
  subdivide(points, triangles, subdivision);
  return SurfaceMesh::build(std::move(points), triangles, "<figure4Patch>");
}

std::vector<Vec2> projectionUv(const SurfaceMesh& mesh) {
  std::vector<Vec2> uv;
  uv.reserve(mesh.numVertices());
  for (const Vec3& p : mesh.positions()) uv.push_back(Vec2(p.x, p.y));
  return uv;
}

SurfaceMesh openBox(int subdivision) {
  checkCount(subdivision, "openBox subdivision");
  const int s = subdivision;
  if (size_t(s) * size_t(s) > kMaxTriangles / 10)
    throw Error(ErrorKind::Resource, "openBox subdivision " + std::to_string(s) + " is too large");
  using Lattice = glm::ivec3;
  std::map<std::array<int, 3>, uint32_t> index;
  std::vector<Vec3> points;
  auto vertex = [&](Lattice p) {
    auto [it, fresh] = index.try_emplace({p.x, p.y, p.z}, uint32_t(points.size()));
    if (fresh) points.push_back(Vec3(p) / double(s));
    return it->second;
  };
  struct Side {
    Lattice origin, u, v;  // u x v = outward normal
  };
  const Side sides[5] = {
      {{0, 0, s}, {1, 0, 0}, {0, 1, 0}},  // top, +z
      {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}},  // y = 0, -y
      {{s, 0, 0}, {0, 1, 0}, {0, 0, 1}},  // x = 1, +x
      {{0, s, 0}, {0, 0, 1}, {1, 0, 0}},  // y = 1, +y
      {{0, 0, 0}, {0, 0, 1}, {0, 1, 0}},  // x = 0, -x
  };
  std::vector<Triangle> triangles;
  for (const Side& side : sides) {
    for (int j = 0; j < s; ++j) {
      for (int i = 0; i < s; ++i) {
        uint32_t q[4] = {vertex(side.origin + side.u * i + side.v * j), vertex(side.origin + side.u * (i + 1) + side.v * j),
                         vertex(side.origin + side.u * (i + 1) + side.v * (j + 1)),
                         vertex(side.origin + side.u * i + side.v * (j + 1))};
        triangles.push_back({q[0], q[1], q[2]});
        triangles.push_back({q[0], q[2], q[3]});
      }
    }
  }
  return SurfaceMesh::build(std::move(points), triangles, "<openBox>");
}

SurfaceMesh flatGrid(int cells) {
  checkCount(cells, "flatGrid cells");
  if (size_t(cells) * size_t(cells) > kMaxTriangles / 2)
    throw Error(ErrorKind::Resource, "flatGrid cells " + std::to_string(cells) + " is too large");
  const uint32_t m = uint32_t(cells) + 1;
  std::vector<Vec3> points;
  points.reserve(size_t(m) * m);
  for (uint32_t y = 0; y < m; ++y)
    for (uint32_t x = 0; x < m; ++x) points.push_back(Vec3(double(x) / cells, double(y) / cells, 0.0));
  std::vector<Triangle> triangles;
  triangles.reserve(size_t(cells) * size_t(cells) * 2);
  for (uint32_t y = 0; y + 1 < m; ++y) {
    for (uint32_t x = 0; x + 1 < m; ++x) {
      uint32_t a = y * m + x, b = a + 1, c = a + m + 1, d = a + m;
      triangles.push_back({a, b, c});
      triangles.push_back({a, c, d});
    }
  }
  return SurfaceMesh::build(std::move(points), triangles, "<flatGrid>");
}

}  // namespace gim::scenes
