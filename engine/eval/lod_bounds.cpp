#include "eval/lod_bounds.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "eval/bvh.h"
#include "gim_conventions.h"
#include "lod/lod.h"
#include "remesh/remesh.h"

namespace gim {

namespace {

Vec3 toVec3(const glm::vec3& p) { return Vec3(p.x, p.y, p.z); }

// The level-0 triangles of quad (x, y), degenerate ones (two bit-identical corners) left out.
template <class Fn>
void quadTriangles(const GeometryImage& img, int x, int y, Fn&& fn) {
  const uint32_t d = (img.flags[size_t(y) * size_t(img.width) + size_t(x)] & conv::kFlagDiagonalBD) ? 1u : 0u;
  for (uint32_t t = 0; t < 2; ++t) {
    glm::vec3 p[3];
    for (uint32_t k = 0; k < 3; ++k) {
      const uint32_t c = conv::kTriCorner[d * 6 + t * 3 + k];
      p[k] = img.position[size_t(y + conv::kCornerDy[c]) * size_t(img.width) + size_t(x + conv::kCornerDx[c])];
    }
    if (p[0] == p[1] || p[1] == p[2] || p[0] == p[2]) continue;
    fn(toVec3(p[0]), toVec3(p[1]), toVec3(p[2]));
  }
}

// The float nearest to e that is not below it: a bound stays a bound.
float roundedUp(double e) {
  const float f = float(e);
  return double(f) < e ? std::nextafter(f, INFINITY) : f;
}

Vec3 unitNormal(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = glm::cross(b - a, c - a);
  const double len = glm::length(n);
  return len > 0 ? n / len : Vec3(0);
}

}  // namespace

std::vector<LodTile> lodTileBounds(const GeometryImage& finest, const LodChain& chain) {
  const int T = chain.tiles;
  const size_t L = chain.levelCount();
  if (T < 1 || chain.empty())
    throw Error(ErrorKind::InvalidArgument, "LOD bounds: the chain has no levels or tiles");
  std::vector<LodTile> bounds(L * size_t(T) * size_t(T));
  const int q0 = (finest.width - 1) / T;

  for (size_t l = 0; l < L; ++l) {
    const GeometryImage& img = lodLevel(finest, chain, l);
    const int q = (img.width - 1) / T;
    // Spheres.
    for (int j = 0; j < T; ++j)
      for (int i = 0; i < T; ++i) {
        glm::vec3 lo(INFINITY), hi(-INFINITY);
        for (int y = j * q; y <= (j + 1) * q; ++y)
          for (int x = i * q; x <= (i + 1) * q; ++x) {
            const glm::vec3& p = img.position[size_t(y) * size_t(img.width) + size_t(x)];
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
          }
        LodTile& b = bounds[(l * size_t(T) + size_t(j)) * size_t(T) + size_t(i)];
        b.center = 0.5f * (lo + hi);
        float r2 = 0;
        for (int y = j * q; y <= (j + 1) * q; ++y)
          for (int x = i * q; x <= (i + 1) * q; ++x) {
            const glm::vec3 d = img.position[size_t(y) * size_t(img.width) + size_t(x)] - b.center;
            r2 = std::max(r2, glm::dot(d, d));
          }
        b.radius = std::sqrt(r2);
      }
    if (l == 0) continue;

    // Errors against the level's whole reconstruction.
    const RenderMesh rec = remesh(img).mesh;
    const size_t triangles = rec.indices.size() / 3;
    std::vector<eval::Box> boxes(triangles);
    std::vector<Vec3> corner(rec.indices.size());
    std::vector<Vec3> normal(triangles);
    for (size_t t = 0; t < triangles; ++t) {
      for (int k = 0; k < 3; ++k) {
        corner[3 * t + k] = toVec3(rec.positions[rec.indices[3 * t + k]]);
        boxes[t].grow(corner[3 * t + k]);
      }
      normal[t] = unitNormal(corner[3 * t], corner[3 * t + 1], corner[3 * t + 2]);
    }
    const eval::Bvh bvh(boxes);
    const double spacing = glm::length(toVec3(img.bounds[1]) - toVec3(img.bounds[0])) / double(img.width - 1);
    const auto distance2 = [&](const Vec3& p) {
      return [&corner, p](uint32_t t) {
        return eval::pointTriangleDistance2(p, corner[3 * t], corner[3 * t + 1], corner[3 * t + 2]);
      };
    };
    uint32_t hint = kInvalid;
    for (int j = 0; j < T; ++j)
      for (int i = 0; i < T; ++i) {
        double error2 = 0, cosMin = 1;
        for (int y = j * q0; y <= (j + 1) * q0; ++y)
          for (int x = i * q0; x <= (i + 1) * q0; ++x) {
            const Vec3 p = toVec3(finest.position[size_t(y) * size_t(finest.width) + size_t(x)]);
            const eval::Nearest near = bvh.nearest(p, distance2(p), hint);
            hint = near.primitive;
            error2 = std::max(error2, near.distance2);
          }
        for (int y = j * q0; y < (j + 1) * q0; ++y)
          for (int x = i * q0; x < (i + 1) * q0; ++x)
            quadTriangles(finest, x, y, [&](const Vec3& a, const Vec3& b, const Vec3& c) {
              const Vec3 p = (a + b + c) / 3.0;
              const eval::Nearest near = bvh.nearest(p, distance2(p), hint);
              hint = near.primitive;
              error2 = std::max(error2, near.distance2);
              // The level's triangle that is near and faces the same way: distance plus the normal
              // difference at the scale of the level's grid spacing (the nearest one alone may lie
              // across a crease or be the back of a fin at the end of a cut path).
              const Vec3 n = unitNormal(a, b, c);
              if (n == Vec3(0)) return;
              const eval::Nearest aligned = bvh.nearest(p, [&](uint32_t t) {
                const double d2 = eval::pointTriangleDistance2(p, corner[3 * t], corner[3 * t + 1], corner[3 * t + 2]);
                const double turn = spacing * (1.0 - glm::dot(n, normal[t]));
                return d2 + turn * turn;
              }, near.primitive);
              if (aligned.primitive != kInvalid && normal[aligned.primitive] != Vec3(0))
                cosMin = std::min(cosMin, glm::dot(n, normal[aligned.primitive]));
            });
        LodTile& b = bounds[(l * size_t(T) + size_t(j)) * size_t(T) + size_t(i)];
        b.error = roundedUp(std::sqrt(error2));
        b.normalErrorDeg = float(std::acos(std::clamp(cosMin, -1.0, 1.0)) * 180.0 / M_PI);
      }
  }
  return bounds;
}

}  // namespace gim
