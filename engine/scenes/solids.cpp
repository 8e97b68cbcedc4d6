#include "scenes/solids.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <string>

#include "core/error.h"

namespace gim::scenes {
namespace {

// Collects triangles over points welded by exact position: every shared point is computed by
// the same expression on both sides, so equal points are bitwise equal.
class Builder {
public:
  uint32_t vertex(const Vec3& p) {
    auto [it, fresh] = index_.try_emplace({p.x, p.y, p.z}, uint32_t(points_.size()));
    if (fresh) points_.push_back(p);
    return it->second;
  }
  void triangle(uint32_t a, uint32_t b, uint32_t c) { triangles_.push_back({a, b, c}); }
  // Counter-clockwise quad, split along its shorter diagonal.
  void quad(uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
    if (glm::length(points_[a] - points_[c]) <= glm::length(points_[b] - points_[d]) * (1 + 1e-12)) {
      triangle(a, b, c);
      triangle(a, c, d);
    } else {
      triangle(a, b, d);
      triangle(b, c, d);
    }
  }
  SurfaceMesh build(const std::string& name) { return SurfaceMesh::build(std::move(points_), triangles_, name); }

private:
  std::map<std::array<double, 3>, uint32_t> index_;
  std::vector<Vec3> points_;
  std::vector<Triangle> triangles_;
};

// A planar face of the cube: axis `k` fixed at `value`, outward normal sign `s`; 2-d coordinates
// (a, b) on the axes (i1, i2) with e_i1 x e_i2 = s e_k, so counter-clockwise in (a, b) is outward.
struct Frame {
  int k, i1, i2;
  double value;
  Frame(int axis, int sign, double v)
      : k(axis), i1(sign > 0 ? (axis + 1) % 3 : (axis + 2) % 3), i2(sign > 0 ? (axis + 2) % 3 : (axis + 1) % 3),
        value(v) {}
  Vec3 at(double a, double b) const {
    Vec3 p;
    p[k] = value;
    p[i1] = a;
    p[i2] = b;
    return p;
  }
  Vec2 coords(const Vec3& p) const { return {p[i1], p[i2]}; }
};

double grid(int j, int q) { return -1.0 + 2.0 * j / q; }

// Point i of a regular n-gon of radius r around axis k (centre (c1, c2) on axes k+1, k+2) at
// height h; counter-clockwise about +e_k.
Vec3 circlePoint(int k, double c1, double c2, double r, int i, int n, double h) {
  const double theta = 2.0 * std::numbers::pi * (i + 0.5) / n;
  Vec3 p;
  p[k] = h;
  p[(k + 1) % 3] = c1 + r * std::cos(theta);
  p[(k + 2) % 3] = c2 + r * std::sin(theta);
  return p;
}

std::vector<Vec3> circle(int k, double c1, double c2, double r, int n, double h) {
  std::vector<Vec3> ring(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) ring[size_t(i)] = circlePoint(k, c1, c2, r, i, n, h);
  return ring;
}

// Quads between two rings of equal size, both counter-clockwise seen from outside the solid;
// inner[i] -> outer[i] is each quad's first edge.
void ringQuads(Builder& b, const std::vector<uint32_t>& inner, const std::vector<uint32_t>& outer) {
  const size_t n = inner.size();
  for (size_t i = 0; i < n; ++i) {
    const size_t j = (i + 1) % n;
    b.quad(inner[i], outer[i], outer[j], inner[j]);
  }
}

// The cube face [-1,1]^2 of `frame` as a q x q grid.
void plainFace(Builder& b, const Frame& frame, int q) {
  for (int j = 0; j < q; ++j)
    for (int l = 0; l < q; ++l)
      b.quad(b.vertex(frame.at(grid(j, q), grid(l, q))), b.vertex(frame.at(grid(j + 1, q), grid(l, q))),
             b.vertex(frame.at(grid(j + 1, q), grid(l + 1, q))), b.vertex(frame.at(grid(j, q), grid(l + 1, q))));
}

int ringCount(double gap, double innerRadius, int n) {
  const double spacing = 2.0 * std::numbers::pi * (innerRadius + 0.5 * gap) / n;
  return std::max(1, int(std::lround(gap / spacing)));
}

// Triangles between two closed rings around `centre` (2-d points, both counter-clockwise and
// star-shaped from centre, inner inside outer), advancing on whichever ring comes next by angle.
void zipper(Builder& b, const std::vector<uint32_t>& inner, const std::vector<Vec2>& inner2,
            std::vector<uint32_t> outer, std::vector<Vec2> outer2, const Vec2& centre) {
  const double twoPi = 2.0 * std::numbers::pi;
  const double a0 = std::atan2(inner2[0].y - centre.y, inner2[0].x - centre.x);
  auto rel = [&](const Vec2& p) {
    return std::fmod(std::atan2(p.y - centre.y, p.x - centre.x) - a0 + 2 * twoPi, twoPi);
  };
  const size_t n = inner.size(), m = outer.size();
  size_t first = 0;
  for (size_t j = 1; j < m; ++j)
    if (rel(outer2[j]) < rel(outer2[first])) first = j;
  std::rotate(outer.begin(), outer.begin() + long(first), outer.end());
  std::rotate(outer2.begin(), outer2.begin() + long(first), outer2.end());
  std::vector<double> innerAngle(n + 1), outerAngle(m + 1);
  for (size_t i = 0; i < n; ++i) innerAngle[i] = i == 0 ? 0.0 : rel(inner2[i]);
  innerAngle[n] = twoPi;
  for (size_t j = 0; j < m; ++j) outerAngle[j] = rel(outer2[j]);
  outerAngle[m] = outerAngle[0] + twoPi;
  const double inf = std::numeric_limits<double>::infinity();
  for (size_t i = 0, j = 0; i < n || j < m;) {
    const double nextInner = i < n ? innerAngle[i + 1] : inf, nextOuter = j < m ? outerAngle[j + 1] : inf;
    if (nextOuter < nextInner) {
      b.triangle(inner[i % n], outer[j], outer[(j + 1) % m]);
      ++j;
    } else {
      b.triangle(inner[i % n], outer[j % m], inner[(i + 1) % n]);
      ++i;
    }
  }
}

// The cube face of `frame` with a round hole (`hole`, points on the face plane, either
// orientation): rings around the hole, spaced geometrically along each ray from the centre so
// that their cells stay about square however far the ray's hit on the square is, then a zipper
// between the last ring and the square's border (q points per side).
void holedFace(Builder& b, const Frame& frame, std::vector<Vec3> hole, const Vec2& centre, int q) {
  double area = 0;
  for (size_t i = 0; i < hole.size(); ++i) {
    const Vec2 p = frame.coords(hole[i]), r = frame.coords(hole[(i + 1) % hole.size()]);
    area += p.x * r.y - p.y * r.x;
  }
  if (area < 0) std::reverse(hole.begin(), hole.end());
  const size_t n = hole.size();

  // Per ray: log of (distance to the square) / (hole radius); the ring count is its mean over
  // the log growth of a square cell, ln(1 + 2 pi / n). A ray whose last ring would come closer
  // to the square than half the border's spacing is compressed to keep that distance.
  std::vector<double> logRatio(n), logStep(n);
  double meanLog = 0;
  for (size_t i = 0; i < n; ++i) {
    const Vec2 d = frame.coords(hole[i]) - centre;
    double t = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 2; ++a)
      if (d[a] != 0) t = std::min(t, ((d[a] > 0 ? 1.0 : -1.0) - centre[a]) / d[a]);
    logRatio[i] = std::log(t);
    meanLog += logRatio[i] / double(n);
  }
  const int rings = std::max(1, int(std::lround(meanLog / std::log1p(2.0 * std::numbers::pi / double(n)))));
  for (size_t i = 0; i < n; ++i) {
    logStep[i] = logRatio[i] / rings;
    if (rings < 2) continue;
    const double radius = glm::length(frame.coords(hole[i]) - centre), reach = radius * std::exp(logRatio[i]);
    const double keep = std::min(1.0 / q, 0.5 * (reach - radius));
    if (reach - radius * std::exp(logStep[i] * (rings - 1)) < keep)
      logStep[i] = std::log((reach - keep) / radius) / (rings - 1);
  }
  std::vector<uint32_t> inner(n), next(n);
  std::vector<Vec2> inner2(n);
  for (size_t i = 0; i < n; ++i) {
    inner[i] = b.vertex(hole[i]);
    inner2[i] = frame.coords(hole[i]);
  }
  for (int r = 1; r < rings; ++r) {
    for (size_t i = 0; i < n; ++i) {
      const Vec2 d = frame.coords(hole[i]) - centre;
      inner2[i] = centre + d * std::exp(logStep[i] * r);
      next[i] = b.vertex(frame.at(inner2[i].x, inner2[i].y));
    }
    ringQuads(b, inner, next);
    std::swap(inner, next);
  }

  // The square's border, counter-clockwise from (-1, -1).
  std::vector<Vec2> border;
  for (int j = 0; j < q; ++j) border.push_back({grid(j, q), -1.0});
  for (int j = 0; j < q; ++j) border.push_back({1.0, grid(j, q)});
  for (int j = 0; j < q; ++j) border.push_back({grid(q - j, q), 1.0});
  for (int j = 0; j < q; ++j) border.push_back({-1.0, grid(q - j, q)});
  std::vector<uint32_t> outer(border.size());
  for (size_t j = 0; j < border.size(); ++j) outer[j] = b.vertex(frame.at(border[j].x, border[j].y));
  zipper(b, inner, inner2, outer, border, centre);
}

// A flat disk facing +z bounded by `rim` (counter-clockwise about +z around centre (cx, cy) at
// height h): concentric rings whose point counts shrink towards the centre, zipped together.
void flatDisk(Builder& b, const std::vector<Vec3>& rim, double cx, double cy, double r, double h) {
  const int n = int(rim.size());
  const int rings = std::max(1, int(std::lround(n / (2.0 * std::numbers::pi))));
  const Vec2 centre(cx, cy);
  std::vector<uint32_t> outer(rim.size());
  std::vector<Vec2> outer2(rim.size());
  for (size_t i = 0; i < rim.size(); ++i) {
    outer[i] = b.vertex(rim[i]);
    outer2[i] = {rim[i].x, rim[i].y};
  }
  for (int k = rings - 1; k >= 1; --k) {
    const int count = std::max(6, int(std::lround(double(n) * k / rings)));
    std::vector<uint32_t> inner(static_cast<size_t>(count));
    std::vector<Vec2> inner2(static_cast<size_t>(count));
    for (int i = 0; i < count; ++i) {
      const Vec3 p = circlePoint(2, cx, cy, r * k / rings, i, count, h);
      inner[size_t(i)] = b.vertex(p);
      inner2[size_t(i)] = {p.x, p.y};
    }
    zipper(b, inner, inner2, outer, outer2, centre);
    outer = std::move(inner);
    outer2 = std::move(inner2);
  }
  const uint32_t c = b.vertex({cx, cy, h});
  for (size_t i = 0; i < outer.size(); ++i) b.triangle(c, outer[i], outer[(i + 1) % outer.size()]);
}

// A round wall around axis k from height h0 to h1 (h0 < h1), facing away from the axis when
// `outward`, towards it otherwise (a hole).
void tube(Builder& b, int k, double c1, double c2, double r, int n, double h0, double h1, bool outward) {
  const int rows = std::max(1, int(std::lround((h1 - h0) / (2.0 * std::numbers::pi * r / n))));
  std::vector<uint32_t> lower(static_cast<size_t>(n)), upper(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) lower[size_t(i)] = b.vertex(circlePoint(k, c1, c2, r, i, n, h0));
  for (int t = 1; t <= rows; ++t) {
    const double h = t == rows ? h1 : h0 + (h1 - h0) * t / rows;
    for (int i = 0; i < n; ++i) upper[size_t(i)] = b.vertex(circlePoint(k, c1, c2, r, i, n, h));
    for (size_t i = 0; i < size_t(n); ++i) {
      const size_t j = (i + 1) % size_t(n);
      if (outward)
        b.quad(lower[i], lower[j], upper[j], upper[i]);
      else
        b.quad(lower[i], upper[i], upper[j], lower[j]);
    }
    std::swap(lower, upper);
  }
}

void checkSegments(int segments) {
  if (segments < 8)
    throw Error(ErrorKind::InvalidArgument, "solid: segments must be >= 8 (got " + std::to_string(segments) + ")");
  if (segments > 4096)
    throw Error(ErrorKind::Resource, "solid: " + std::to_string(segments) + " segments is too many (at most 4096)");
}

}  // namespace

SurfaceMesh squareTorus(int segments) {
  checkSegments(segments);
  const int n = segments, q = (n + 3) / 4;
  Builder b;
  holedFace(b, Frame(2, +1, 1.0), circle(2, 0, 0, 0.5, n, 1.0), {0, 0}, q);
  holedFace(b, Frame(2, -1, -1.0), circle(2, 0, 0, 0.5, n, -1.0), {0, 0}, q);
  for (int axis = 0; axis < 2; ++axis)
    for (int sign : {+1, -1}) plainFace(b, Frame(axis, sign, double(sign)), q);
  tube(b, 2, 0, 0, 0.5, n, -1.0, 1.0, false);
  return b.build("<square torus>");
}

SurfaceMesh pipeHole(int segments) {
  checkSegments(segments);
  const int n = segments, q = (n + 3) / 4;
  const double bossRadius = 0.5, bossTop = 1.8, holeRadius = 0.25, holeBottom = 0.2;
  const double xRadius = 0.3, xCentreZ = -0.4;
  Builder b;
  holedFace(b, Frame(2, +1, 1.0), circle(2, 0, 0, bossRadius, n, 1.0), {0, 0}, q);
  plainFace(b, Frame(2, -1, -1.0), q);
  plainFace(b, Frame(1, +1, 1.0), q);
  plainFace(b, Frame(1, -1, -1.0), q);
  // On x = +1 the frame is (y, z); on x = -1 it is (z, y).
  holedFace(b, Frame(0, +1, 1.0), circle(0, 0, xCentreZ, xRadius, n, 1.0), {0, xCentreZ}, q);
  holedFace(b, Frame(0, -1, -1.0), circle(0, 0, xCentreZ, xRadius, n, -1.0), {xCentreZ, 0}, q);
  tube(b, 0, 0, xCentreZ, xRadius, n, -1.0, 1.0, false);

  tube(b, 2, 0, 0, bossRadius, n, 1.0, bossTop, true);
  const std::vector<Vec3> rim = circle(2, 0, 0, holeRadius, n, bossTop);
  const std::vector<Vec3> edge = circle(2, 0, 0, bossRadius, n, bossTop);
  const int rings = ringCount(bossRadius - holeRadius, holeRadius, n);
  std::vector<uint32_t> inner(static_cast<size_t>(n)), next(static_cast<size_t>(n));
  for (size_t i = 0; i < size_t(n); ++i) inner[i] = b.vertex(rim[i]);
  for (int r = 1; r <= rings; ++r) {
    for (size_t i = 0; i < size_t(n); ++i)
      next[i] = b.vertex(r == rings ? edge[i] : rim[i] + (edge[i] - rim[i]) * (double(r) / rings));
    ringQuads(b, inner, next);
    std::swap(inner, next);
  }
  tube(b, 2, 0, 0, holeRadius, n, holeBottom, bossTop, false);
  flatDisk(b, circle(2, 0, 0, holeRadius, n, holeBottom), 0, 0, holeRadius, holeBottom);
  return b.build("<pipe hole>");
}

SurfaceMesh holedSlab(int holes) {
  if (holes < 0)
    throw Error(ErrorKind::InvalidArgument, "holed slab: holes must be >= 0 (got " + std::to_string(holes) + ")");
  if (holes > 100000)
    throw Error(ErrorKind::Resource, "holed slab: " + std::to_string(holes) + " holes is too many (at most 100000)");
  const int nx = 2 * holes + 1, ny = 3;
  auto solid = [&](int x, int y) { return x >= 0 && x < nx && y >= 0 && y < ny && !(y == 1 && x % 2 == 1); };
  Builder b;
  auto v = [&](int x, int y, int z) { return b.vertex({double(x), double(y), double(z)}); };
  for (int y = 0; y < ny; ++y) {
    for (int x = 0; x < nx; ++x) {
      if (!solid(x, y)) continue;
      b.quad(v(x, y, 1), v(x + 1, y, 1), v(x + 1, y + 1, 1), v(x, y + 1, 1));
      b.quad(v(x, y, 0), v(x, y + 1, 0), v(x + 1, y + 1, 0), v(x + 1, y, 0));
      if (!solid(x + 1, y)) b.quad(v(x + 1, y, 0), v(x + 1, y + 1, 0), v(x + 1, y + 1, 1), v(x + 1, y, 1));
      if (!solid(x - 1, y)) b.quad(v(x, y, 0), v(x, y, 1), v(x, y + 1, 1), v(x, y + 1, 0));
      if (!solid(x, y + 1)) b.quad(v(x + 1, y + 1, 0), v(x, y + 1, 0), v(x, y + 1, 1), v(x + 1, y + 1, 1));
      if (!solid(x, y - 1)) b.quad(v(x, y, 0), v(x + 1, y, 0), v(x + 1, y, 1), v(x, y, 1));
    }
  }
  return b.build("<holed slab>");
}

SurfaceMesh perforatedPlate(int columns, int rows, int segments) {
  if (columns < 1 || rows < 1 || segments < 8 || segments % 4 != 0)
    throw Error(ErrorKind::InvalidArgument, "perforated plate: needs columns, rows >= 1 and segments a multiple of 4 (>= 8), got " +
                                                std::to_string(columns) + " x " + std::to_string(rows) + ", " +
                                                std::to_string(segments) + " segments");
  if (double(columns) * rows > 1e6 || segments > 4096)
    throw Error(ErrorKind::Resource, "perforated plate: at most 10^6 cells and 4096 segments");
  constexpr double kRadius = 0.3, kThickness = 0.4;
  Builder b;
  const auto corner = [&](int x, int y, double z) { return b.vertex({double(x), double(y), z}); };
  const auto rim = [&](int i, int j, int m, double z) {  // hole point m of cell (i, j), counter-clockwise
    const double a = 2 * std::numbers::pi * (m % segments) / segments;
    return b.vertex({i + 0.5 + kRadius * std::cos(a), j + 0.5 + kRadius * std::sin(a), z});
  };
  // Counter-clockwise seen from outside: from +z on the top face, from -z on the bottom.
  const auto face = [&](uint32_t p, uint32_t q, uint32_t r, bool top) { top ? b.triangle(p, q, r) : b.triangle(p, r, q); };
  const int quarter = segments / 4;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      const bool hole = i != 0 || j != 0;
      for (const bool top : {true, false}) {
        const double z = top ? kThickness : 0.0;
        // The cell's corners counter-clockwise from (i + 1, j); side s runs from c[s] to c[s + 1].
        const std::array<uint32_t, 4> c = {corner(i + 1, j, z), corner(i + 1, j + 1, z), corner(i, j + 1, z), corner(i, j, z)};
        if (!hole) {
          face(c[3], c[0], c[1], top);
          face(c[3], c[1], c[2], top);
          continue;
        }
        for (int s = 0; s < 4; ++s) {
          face(c[size_t(s)], c[size_t((s + 1) % 4)], rim(i, j, s * quarter, z), top);  // the side's triangle
          for (int m = s * quarter; m < (s + 1) * quarter; ++m)  // the fan of corner c[s + 1]
            face(c[size_t((s + 1) % 4)], rim(i, j, m + 1, z), rim(i, j, m, z), top);
        }
      }
      if (hole)
        for (int m = 0; m < segments; ++m)  // the hole's wall, facing its axis
          b.quad(rim(i, j, m, 0), rim(i, j, m, kThickness), rim(i, j, m + 1, kThickness), rim(i, j, m + 1, 0));
    }
  const auto wall = [&](int x0, int y0, int x1, int y1) {  // counter-clockwise around the plate
    b.quad(corner(x0, y0, 0), corner(x1, y1, 0), corner(x1, y1, kThickness), corner(x0, y0, kThickness));
  };
  for (int i = 0; i < columns; ++i) wall(i, 0, i + 1, 0), wall(i + 1, rows, i, rows);
  for (int j = 0; j < rows; ++j) wall(columns, j, columns, j + 1), wall(0, j + 1, 0, j);
  return b.build("<perforated plate>");
}

SurfaceMesh tetrahedron() {
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  std::vector<Triangle> t = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return SurfaceMesh::build(p, t, "<tetrahedron>");
}

}  // namespace gim::scenes
