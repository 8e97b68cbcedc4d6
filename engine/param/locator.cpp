#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"
#include "param/param.h"

namespace gim {
namespace {

double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }

}  // namespace

UvLocator::UvLocator(const SurfaceMesh& mesh, const std::vector<Vec2>& uv) : uv_(uv) {
  if (uv.size() != mesh.numVertices())
    throw Error(ErrorKind::InvalidArgument, "UvLocator: " + std::to_string(uv.size()) + " uv for " +
                                                std::to_string(mesh.numVertices()) + " vertices");
  if (mesh.numFaces() == 0) throw Error(ErrorKind::EmptyMesh, "UvLocator: mesh has no faces");
  for (const Vec2& p : uv)
    if (!std::isfinite(p.x) || !std::isfinite(p.y))
      throw Error(ErrorKind::NonFinite, "UvLocator: non-finite uv");
  tris_.resize(mesh.numFaces());
  Vec2 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (uint32_t f = 0; f < mesh.numFaces(); ++f) {
    const auto v = mesh.vertices(Face(f));
    for (int k = 0; k < 3; ++k) {
      tris_[f][size_t(k)] = v[size_t(k)].idx;
      lo = glm::min(lo, uv[v[size_t(k)].idx]);
      hi = glm::max(hi, uv[v[size_t(k)].idx]);
    }
  }
  cells_ = int(std::clamp(std::ceil(std::sqrt(double(mesh.numFaces()))), 1.0, 4096.0));
  lo_ = lo;
  for (int a = 0; a < 2; ++a) {
    const double extent = hi[a] - lo[a];
    scale_[a] = extent > 0 ? cells_ / extent : 1.0;
  }

  auto cellRange = [&](uint32_t f, int& x0, int& x1, int& y0, int& y1) {
    Vec2 a = uv_[tris_[f][0]], b = uv_[tris_[f][1]], c = uv_[tris_[f][2]];
    const Vec2 l = (glm::min(a, glm::min(b, c)) - lo_) * scale_, h = (glm::max(a, glm::max(b, c)) - lo_) * scale_;
    x0 = std::clamp(int(l.x), 0, cells_ - 1);
    y0 = std::clamp(int(l.y), 0, cells_ - 1);
    x1 = std::clamp(int(h.x), 0, cells_ - 1);
    y1 = std::clamp(int(h.y), 0, cells_ - 1);
  };
  const size_t numCells = size_t(cells_) * size_t(cells_);
  start_.assign(numCells + 1, 0);
  int x0, x1, y0, y1;
  for (uint32_t f = 0; f < tris_.size(); ++f) {
    cellRange(f, x0, x1, y0, y1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) ++start_[size_t(y) * size_t(cells_) + size_t(x) + 1];
  }
  for (size_t c = 0; c < numCells; ++c) start_[c + 1] += start_[c];
  items_.resize(start_[numCells]);
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  for (uint32_t f = 0; f < tris_.size(); ++f) {
    cellRange(f, x0, x1, y0, y1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) items_[fill[size_t(y) * size_t(cells_) + size_t(x)]++] = f;
  }
}

// Squared distance from p to the triangle (0 inside) and the barycentric weights of the nearest
// point. Inside means all three sub-areas have the triangle's orientation, exactly as computed.
double UvLocator::distance2(uint32_t face, Vec2 p, Vec3& bary) const {
  const Vec2 a = uv_[tris_[face][0]], b = uv_[tris_[face][1]], c = uv_[tris_[face][2]];
  double w0 = cross(b - p, c - p), w1 = cross(c - p, a - p), w2 = cross(a - p, b - p);
  const double sum = w0 + w1 + w2;
  if (sum < 0) {
    w0 = -w0, w1 = -w1, w2 = -w2;
  }
  if (sum != 0 && w0 >= 0 && w1 >= 0 && w2 >= 0) {
    const double total = w0 + w1 + w2;
    bary = Vec3(w0 / total, w1 / total, 0.0);
    bary.z = 1.0 - bary.x - bary.y;
    if (bary.z < 0) bary = Vec3(bary.x, bary.y, 0.0) / (bary.x + bary.y);
    return 0;
  }
  double best = std::numeric_limits<double>::infinity();
  const Vec2 corner[3] = {a, b, c};
  for (int k = 0; k < 3; ++k) {
    const Vec2 s = corner[k], e = corner[(k + 1) % 3], d = e - s;
    const double len2 = glm::dot(d, d);
    const double t = len2 > 0 ? std::clamp(glm::dot(p - s, d) / len2, 0.0, 1.0) : 0.0;
    const Vec2 q = s + t * d;
    const double dist2 = glm::dot(p - q, p - q);
    if (dist2 < best) {
      best = dist2;
      bary = Vec3(0.0);
      bary[k] = 1.0 - t;
      bary[(k + 1) % 3] = t;
    }
  }
  return best;
}

UvLocator::Hit UvLocator::locate(Vec2 p) const {
  const Vec2 g = (p - lo_) * scale_;
  // Out-of-range and NaN coordinates fall into the border cells.
  const int cx = g.x >= 0 ? int(std::min(g.x, double(cells_ - 1))) : 0;
  const int cy = g.y >= 0 ? int(std::min(g.y, double(cells_ - 1))) : 0;
  Vec3 bary;
  const size_t cell = size_t(cy) * size_t(cells_) + size_t(cx);
  for (uint32_t i = start_[cell]; i < start_[cell + 1]; ++i)
    if (distance2(items_[i], p, bary) == 0) return {Face(items_[i]), bary};

  // Nearest triangle: rings of cells around p's cell until no closer triangle can remain.
  const double cellSize = std::min(1.0 / scale_.x, 1.0 / scale_.y);
  double best = std::numeric_limits<double>::infinity();
  Hit hit{Face(), Vec3(0.0)};
  auto visit = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= cells_ || y >= cells_) return;
    const size_t c = size_t(y) * size_t(cells_) + size_t(x);
    for (uint32_t i = start_[c]; i < start_[c + 1]; ++i) {
      const uint32_t f = items_[i];
      const double d = distance2(f, p, bary);
      if (d < best || (d == best && f < hit.face.idx)) {
        best = d;
        hit = {Face(f), bary};
      }
    }
  };
  for (int r = 0; r <= cells_; ++r) {
    if (r == 0) {
      visit(cx, cy);
    } else {
      for (int x = cx - r; x <= cx + r; ++x) {
        visit(x, cy - r);
        visit(x, cy + r);
      }
      for (int y = cy - r + 1; y <= cy + r - 1; ++y) {
        visit(cx - r, y);
        visit(cx + r, y);
      }
    }
    const double reach = r * cellSize;
    if (hit.face.valid() && best <= reach * reach) break;
  }
  if (!hit.face.valid()) {  // NaN query: every distance is NaN
    hit.face = Face(0);
    hit.bary = Vec3(1.0, 0.0, 0.0);
  }
  return hit;
}

}  // namespace gim
