#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <cstdio>
#include <numbers>

#include "attrib/attrib.h"
#include "core/error.h"
#include "features/features.h"
#include "param/param.h"
#include "sample/sample.h"
#include "scenes/scenes.h"
#include "snap/snap.h"

using namespace gim;

namespace {

using Bytes = std::array<uint8_t, 4>;

}  // namespace

namespace doctest {
template <>
struct StringMaker<Bytes> {
  static String convert(const Bytes& b) {
    char text[32];
    std::snprintf(text, sizeof text, "(%d, %d, %d, %d)", b[0], b[1], b[2], b[3]);
    return text;
  }
};
}  // namespace doctest

namespace {

// The sRGB encoding written out here, independent of the module's tables.
double encodeSrgb(double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055; }

Bytes texelOf(const Rgba8Image& im, int i, int j) {
  const size_t o = (size_t(j) * size_t(im.width) + size_t(i)) * 4;
  return {im.rgba[o], im.rgba[o + 1], im.rgba[o + 2], im.rgba[o + 3]};
}

// A 2x2 texture: texel (0,0) red, (1,0) green, (0,1) blue, (1,1) white (rows from v = 0).
const Bytes kChecker[2][2] = {{Bytes{255, 0, 0, 255}, Bytes{0, 255, 0, 255}},
                              {Bytes{0, 0, 255, 255}, Bytes{255, 255, 255, 255}}};

InputTexture checkerTexture(int wrapS = kWrapRepeat, int wrapT = kWrapRepeat) {
  InputTexture t;
  t.name = "checker";
  t.image.width = t.image.height = 2;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) t.image.rgba.insert(t.image.rgba.end(), kChecker[y][x].begin(), kChecker[y][x].end());
  t.wrapS = wrapS;
  t.wrapT = wrapT;
  t.magFilter = kFilterNearest;
  return t;
}

// The unit square as two triangles: parameterizeDisk maps its four corners onto the square's,
// so uv = (x, y) exactly.
SurfaceMesh squareDisk() {
  const std::vector<Triangle> tris{{0, 1, 2}, {0, 2, 3}};
  return SurfaceMesh::build({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, tris, "<square>");
}

// A hand-made geometry image of a flat square: uv(x, y) per sample, diagonal bits bd(x, y).
GeometryImage handImage(int w, int h, const std::function<Vec2(int, int)>& uvOf, const std::function<bool(int, int)>& bd) {
  GeometryImage g;
  g.width = w;
  g.height = h;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Vec2 uv = uvOf(x, y);
      g.uv.push_back(glm::vec2(uv));
      g.position.push_back(glm::vec3(float(uv.x), float(uv.y), 0.0f));
      for (int k = 0; k < 8; ++k) g.normal.push_back(glm::vec3(0, 0, 1));
      g.flags.push_back(bd(x, y) ? 1u : 0u);
      g.feature.push_back(kInvalid);
    }
  }
  return g;
}
GeometryImage handImage(int n, const std::function<Vec2(int, int)>& uvOf, const std::function<bool(int, int)>& bd) {
  return handImage(n, n, uvOf, bd);
}

GeometryImage regularImage(int n) {
  return handImage(n, [n](int x, int y) { return Vec2(x, y) / double(n - 1); }, [](int, int) { return false; });
}

// The sampling pipeline on a parameterized disk: features, grid (snapped or regular), samples.
GeometryImage bakeDisk(const SurfaceMesh& mesh, const std::vector<Vec2>& uv, int n, bool snap) {
  const Features features = detectFeatures(mesh);
  const SampleGrid grid = snap ? alignGrid(mesh, features, uv, n) : regularGrid(n);
  return sampleGeometryImage(mesh, features, uv, grid, snap);
}

// Oracle, written from the diagram in gim_conventions.h rather than its tables: the parameter
// point at texel (i, j) of an image with `scale` texels per grid spacing. Quad corners
// A (0,0), B (1,0), C (1,1), D (0,1); bit 0: (A,B,C) and (A,C,D); bit 1: (A,B,D) and (B,C,D).
Vec2 oracleParameterPoint(const GeometryImage& g, int scale, int i, int j, bool flipDiagonals = false) {
  int x = i / scale, y = j / scale;
  double fx = double(i % scale) / scale, fy = double(j % scale) / scale;
  if (x == g.width - 1) x = g.width - 2, fx = 1;
  if (y == g.height - 1) y = g.height - 2, fy = 1;
  const auto uv = [&](int dx, int dy) { return Vec2(g.uv[size_t(y + dy) * size_t(g.width) + size_t(x + dx)]); };
  const Vec2 A = uv(0, 0), B = uv(1, 0), C = uv(1, 1), D = uv(0, 1);
  const bool bd = g.diagonalBD(x, y) != flipDiagonals;
  if (!bd) {
    if (fx >= fy) return A + fx * (B - A) + fy * (C - B);  // (A,B,C): A + fx AB + fy BC
    return A + fy * (D - A) + fx * (C - D);                // (A,C,D): A + fy AD + fx DC
  }
  if (fx + fy <= 1) return A + fx * (B - A) + fy * (D - A);  // (A,B,D)
  return C + (1 - fx) * (D - C) + (1 - fy) * (B - C);        // (B,C,D) seen from C
}

ColorSource sourceOf(const std::vector<Vec3>& points, const std::vector<Triangle>& tris,
                     const std::vector<glm::vec2>& texcoords, const std::vector<glm::vec4>& colors,
                     const InputTexture* texture = nullptr) {
  ColorSource s;
  s.points = points;
  s.triangles = tris;
  s.cornerTexcoords = texcoords;
  s.cornerColors = colors;
  s.texture = texture;
  return s;
}

// Corner texcoords = f(corner position).
std::vector<glm::vec2> cornerTexcoords(const std::vector<Vec3>& points, const std::vector<Triangle>& tris,
                                       const std::function<glm::vec2(Vec3)>& f) {
  std::vector<glm::vec2> out;
  for (const Triangle& t : tris)
    for (uint32_t v : t) out.push_back(f(points[v]));
  return out;
}

ErrorKind errorOf(const std::function<void()>& f, std::string* message = nullptr) {
  try {
    f();
  } catch (const Error& e) {
    if (message) *message = e.what();
    return e.kind();
  }
  return ErrorKind::Io;  // "no error": a kind no caller expects here
}

}  // namespace

TEST_CASE("sRGB transfer: every byte round-trips, values match the IEC formula") {
  for (int b = 0; b < 256; ++b) {
    CAPTURE(b);
    CHECK(linearToSrgb(srgbToLinear(uint8_t(b))) == b);
    CHECK(encodeSrgb(srgbToLinear(uint8_t(b))) * 255.0 == doctest::Approx(b).epsilon(1e-9));
  }
  CHECK(srgbToLinear(0) == 0.0);
  CHECK(srgbToLinear(255) == 1.0);
  CHECK(linearToSrgb(0.25) == 137);  // 255 * (1.055 * 0.25^(1/2.4) - 0.055) = 136.95
  CHECK(linearToSrgb(-1.0) == 0);
  CHECK(linearToSrgb(2.0) == 255);
  CHECK(linearToSrgb(std::nan("")) == 0);
}

TEST_CASE("TextureRef::transform: the KHR_texture_transform examples") {
  // "Utilizes only the lower left quadrant of the source image, rotated clockwise 90 degrees."
  TextureRef r;
  r.offset = {0, 1};
  r.rotation = float(std::numbers::pi / 2);
  r.scale = {0.5f, 0.5f};
  const std::pair<glm::vec2, glm::vec2> cases[] = {
      {{0, 0}, {0, 1}}, {{1, 0}, {0, 0.5f}}, {{1, 1}, {0.5f, 0.5f}}, {{0, 1}, {0.5f, 1}}};
  for (const auto& [in, want] : cases) {
    CAPTURE(in.x);
    CAPTURE(in.y);
    CHECK(r.transform(in).x == doctest::Approx(want.x).epsilon(1e-6));
    CHECK(r.transform(in).y == doctest::Approx(want.y).epsilon(1e-6));
  }
  // "Inverts the T axis, effectively defining a bottom-left origin."
  TextureRef flip;
  flip.offset = {0, 1};
  flip.scale = {1, -1};
  CHECK(flip.transform({0.25f, 0.125f}) == glm::vec2(0.25f, 0.875f));
  CHECK(TextureRef{}.transform({0.3f, -2.5f}) == glm::vec2(0.3f, -2.5f));
}

TEST_CASE("sampleTexture: wrap modes and filters on a 4 x 1 row") {
  InputTexture t;
  t.image.width = 4;
  t.image.height = 1;
  const uint8_t values[4] = {0, 60, 120, 255};
  t.image.rgba = {0, 0, 0, 255, 60, 60, 60, 255, 120, 120, 120, 255, 255, 255, 255, 255};
  t.magFilter = kFilterNearest;
  // u -> texel index for u in (-1, 3), written per mode.
  const double us[] = {-0.9, -0.3, 0.1, 0.3, 0.6, 0.9, 1.1, 1.4, 1.6, 1.9, 2.2, 2.9};
  for (double u : us) {
    CAPTURE(u);
    const int i = int(std::floor(u * 4));
    const int repeat = ((i % 4) + 4) % 4;
    const int clamp = std::clamp(i, 0, 3);
    const int k = ((i % 8) + 8) % 8, mirror = k < 4 ? k : 7 - k;
    t.wrapS = kWrapRepeat;
    CHECK(sampleTexture(t, {u, 0.5}).x == srgbToLinear(values[repeat]));
    t.wrapS = kWrapClamp;
    CHECK(sampleTexture(t, {u, 0.5}).x == srgbToLinear(values[clamp]));
    t.wrapS = kWrapMirror;
    CHECK(sampleTexture(t, {u, 0.5}).x == srgbToLinear(values[mirror]));
  }
  // Bilinear: texel centres at (i + 0.5) / 4 read the texel; in between, linear values blend.
  t.magFilter = kFilterLinear;
  t.wrapS = kWrapClamp;
  CHECK(sampleTexture(t, {0.375, 0.5}).x == srgbToLinear(60));
  CHECK(sampleTexture(t, {0.5, 0.5}).x == doctest::Approx(0.5 * (srgbToLinear(60) + srgbToLinear(120))));
  CHECK(sampleTexture(t, {0.0, 0.5}).x == 0.0);   // clamped: half a texel left of texel 0 is texel 0
  CHECK(sampleTexture(t, {1.0, 0.5}).x == 1.0);
  t.wrapS = kWrapRepeat;
  CHECK(sampleTexture(t, {0.0, 0.5}).x == doctest::Approx(0.5));  // texel 3 (1.0) and texel 0 (0.0)
  CHECK(sampleTexture(t, {0.5, 0.5}).w == 1.0);
  CHECK(sampleTexture(t, {std::nan(""), 0.5}).x == sampleTexture(t, {0.0, 0.5}).x);
}

TEST_CASE("checker texture on a flat grid: quadrants exact, rows from v = 0") {
  const SurfaceMesh grid = scenes::flatGrid(6);
  const Parameterization param = parameterizeDisk(grid);
  const int n = 9, scale = 4;
  const GeometryImage image = bakeDisk(param.mesh, param.uv, n, false);
  const std::vector<Vec3> points = grid.positions();
  const std::vector<Triangle> tris = grid.triangles();
  const auto tc = cornerTexcoords(points, tris, [](Vec3 p) { return glm::vec2(p.x, p.y); });
  const InputTexture tex = checkerTexture(kWrapClamp, kWrapClamp);  // repeat would wrap u = 1 to texel 0
  const Rgba8Image out = sampleBaseColor(image, param.mesh, param.uv, sourceOf(points, tris, tc, {}, &tex), scale);
  REQUIRE(out.width == scale * (n - 1) + 1);
  REQUIRE(out.height == out.width);
  REQUIRE(out.rgba.size() == size_t(out.width) * size_t(out.height) * 4);
  const int w = out.width;
  size_t checked = 0, wrong = 0;
  for (int j = 0; j < w; ++j) {
    for (int i = 0; i < w; ++i) {
      const double s = double(i) / (w - 1), t = double(j) / (w - 1);
      if (std::abs(s - 0.5) <= 1.0 / (w - 1) || std::abs(t - 0.5) <= 1.0 / (w - 1)) continue;
      ++checked;
      if (texelOf(out, i, j) != kChecker[t > 0.5][s > 0.5]) ++wrong;
    }
  }
  CHECK(checked == size_t((w - 3) * (w - 3)));
  CHECK(wrong == 0);
  // Orientation spelled out: texel (1, 1) near (0, 0) is red, (1, w-2) near t = 1 is blue.
  CHECK(texelOf(out, 1, 1) == kChecker[0][0]);
  CHECK(texelOf(out, w - 2, 1) == kChecker[0][1]);
  CHECK(texelOf(out, 1, w - 2) == kChecker[1][0]);
}

TEST_CASE("vertex colours: a linear ramp through a deformed grid with both diagonals, square and rectangular") {
  const SurfaceMesh disk = squareDisk();
  const Parameterization param = parameterizeDisk(disk);
  REQUIRE(param.mesh.numVertices() == 4);
  for (size_t v = 0; v < 4; ++v) CHECK(param.uv[v] == Vec2(param.mesh.positions()[v]));
  const int scale = 5;
  for (const std::pair<int, int>& size : {std::pair{6, 6}, std::pair{9, 4}}) {
    const int w = size.first, h = size.second;  // plain locals: lambdas below capture them
    CAPTURE(w);
    CAPTURE(h);
    // Interior samples moved by up to 0.3 spacings (quads stay convex); diagonal bits by a hash.
    const auto uvOf = [w, h](int x, int y) {
      Vec2 p = Vec2(x, y);
      if (x > 0 && x < w - 1) p.x += 0.3 * std::sin(1.7 * x + 2.3 * y);
      if (y > 0 && y < h - 1) p.y += 0.3 * std::cos(2.9 * x - 1.1 * y);
      return p / Vec2(w - 1, h - 1);
    };
    const GeometryImage image = handImage(w, h, uvOf, [](int x, int y) { return ((x * 7 + y * 3) % 5) < 2; });
    const std::vector<Vec3> points = param.mesh.positions();
    const std::vector<Triangle> tris = param.mesh.triangles();
    const auto ramp = [](Vec2 p) { return glm::dvec4(p.x, p.y, 1.0 - 0.5 * p.x, 0.25 + 0.5 * p.y); };
    std::vector<glm::vec4> colors;
    for (const Triangle& t : tris)
      for (uint32_t v : t) colors.push_back(glm::vec4(ramp(Vec2(points[v]))));
    // A rectangle's parameter domain is [0,1] x [0, (h - 1) / (w - 1)] (square cells), its image
    // uv that over the extent: the disk's uv scaled alike maps image uv (s, t) to the point (s, t).
    const Vec2 extent = Vec2(w - 1, h - 1) / double(std::max(w, h) - 1);
    std::vector<Vec2> diskUv = param.uv;
    for (Vec2& u : diskUv) u *= extent;
    const Rgba8Image out = sampleBaseColor(image, param.mesh, diskUv, sourceOf(points, tris, {}, colors), scale);
    REQUIRE(out.width == scale * (w - 1) + 1);
    REQUIRE(out.height == scale * (h - 1) + 1);
    double maxError = 0, maxFlipped = 0;
    for (int j = 0; j < out.height; ++j) {
      for (int i = 0; i < out.width; ++i) {
        const Bytes got = texelOf(out, i, j);
        const glm::dvec4 want = ramp(oracleParameterPoint(image, scale, i, j));
        const glm::dvec4 other = ramp(oracleParameterPoint(image, scale, i, j, true));
        for (int k = 0; k < 4; ++k) {
          const double expect = k < 3 ? 255.0 * encodeSrgb(want[k]) : 255.0 * want[k];
          const double flipped = k < 3 ? 255.0 * encodeSrgb(other[k]) : 255.0 * other[k];
          maxError = std::max(maxError, std::abs(got[size_t(k)] - expect));
          maxFlipped = std::max(maxFlipped, std::abs(got[size_t(k)] - flipped));
        }
      }
    }
    CHECK(maxError <= 0.5 + 1e-3);  // rounding only
    CHECK(maxFlipped > 5);          // the test sees a wrong diagonal
  }
}

TEST_CASE("texture times vertex colour: linear product, sRGB bytes") {
  const SurfaceMesh disk = squareDisk();
  const Parameterization param = parameterizeDisk(disk);
  const GeometryImage image = regularImage(3);
  const std::vector<Vec3> points = param.mesh.positions();
  const std::vector<Triangle> tris = param.mesh.triangles();
  InputTexture tex;
  tex.image.width = tex.image.height = 1;
  tex.image.rgba = {200, 255, 10, 128};
  tex.magFilter = kFilterNearest;
  const std::vector<glm::vec4> quarter(6, glm::vec4(0.25f, 1.0f, 1.0f, 0.5f));
  const auto tc = cornerTexcoords(points, tris, [](Vec3 p) { return glm::vec2(p.x, p.y); });
  const Rgba8Image textured = sampleBaseColor(image, param.mesh, param.uv, sourceOf(points, tris, tc, {}, &tex), 2);
  const Rgba8Image both = sampleBaseColor(image, param.mesh, param.uv, sourceOf(points, tris, tc, quarter, &tex), 2);
  const Rgba8Image noTexcoords = sampleBaseColor(image, param.mesh, param.uv, sourceOf(points, tris, {}, {}, &tex), 2);
  const Bytes product{linearToSrgb(0.25 * srgbToLinear(200)), 255, 10, 64};
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 5; ++i) {
      CHECK(texelOf(textured, i, j) == Bytes{200, 255, 10, 128});
      CHECK(texelOf(noTexcoords, i, j) == Bytes{200, 255, 10, 128});
      CHECK(texelOf(both, i, j) == product);
    }
  }
  CHECK(product[0] != 200 / 4);  // the product is taken in linear space, not on the bytes
  const Rgba8Image white = sampleBaseColor(image, param.mesh, param.uv, sourceOf(points, tris, {}, quarter), 2);
  CHECK(texelOf(white, 2, 2) == Bytes{137, 255, 255, 128});
  CHECK(sampleBaseColor(image, param.mesh, param.uv, sourceOf(points, tris, tc, {}), 2).empty());
}

TEST_CASE("texture transform moves the checker as specified") {
  const SurfaceMesh disk = squareDisk();
  const Parameterization param = parameterizeDisk(disk);
  const int n = 3, scale = 16;
  const GeometryImage image = regularImage(n);
  const std::vector<Vec3> points = param.mesh.positions();
  const std::vector<Triangle> tris = param.mesh.triangles();
  const auto tc = cornerTexcoords(points, tris, [](Vec3 p) { return glm::vec2(p.x, p.y); });
  const InputTexture tex = checkerTexture();
  struct Case {
    const char* name;
    glm::vec2 offset, scale;
    float rotation;
    std::function<Vec2(Vec2)> expected;  // the transformed texcoord, written out per case
  };
  const float quarterTurn = float(std::numbers::pi / 2);
  const Case cases[] = {
      {"offset", {0.5f, 0.0f}, {1, 1}, 0, [](Vec2 p) { return Vec2(p.x + 0.5, p.y); }},
      {"scale", {0, 0}, {2.0f, 0.5f}, 0, [](Vec2 p) { return Vec2(2 * p.x, 0.5 * p.y); }},
      {"rotation", {0, 0}, {1, 1}, quarterTurn, [](Vec2 p) { return Vec2(p.y, -p.x); }},
      {"all three", {0.25f, 0.5f}, {1.5f, 1.0f}, quarterTurn, [](Vec2 p) { return Vec2(0.25 + p.y, 0.5 - 1.5 * p.x); }},
  };
  for (const Case& c : cases) {
    CAPTURE(c.name);
    ColorSource src = sourceOf(points, tris, tc, {}, &tex);
    src.ref.offset = c.offset;
    src.ref.scale = c.scale;
    src.ref.rotation = c.rotation;
    const Rgba8Image out = sampleBaseColor(image, param.mesh, param.uv, src, scale);
    size_t checked = 0, wrong = 0;
    for (int j = 0; j < out.height; ++j) {
      for (int i = 0; i < out.width; ++i) {
        const Vec2 t = c.expected(Vec2(i, j) / double(out.width - 1)) * 2.0;  // in texels
        if (std::abs(t.x - std::round(t.x)) < 1e-3 || std::abs(t.y - std::round(t.y)) < 1e-3) continue;
        ++checked;
        const int cx = int(std::floor(t.x)) & 1, cy = int(std::floor(t.y)) & 1;
        if (texelOf(out, i, j) != kChecker[cy][cx]) ++wrong;
      }
    }
    CHECK(checked > size_t(out.width * out.height) / 2);
    CHECK(wrong == 0);
  }
}

TEST_CASE("wrap modes on texcoords over [0, 2]: repeat, clamp, mirror") {
  const SurfaceMesh disk = squareDisk();
  const Parameterization param = parameterizeDisk(disk);
  const int n = 3, scale = 16;
  const GeometryImage image = regularImage(n);
  const std::vector<Vec3> points = param.mesh.positions();
  const std::vector<Triangle> tris = param.mesh.triangles();
  const auto tc = cornerTexcoords(points, tris, [](Vec3 p) { return glm::vec2(2 * p.x, 2 * p.y); });
  // Texel index along one axis for a texcoord u in [0, 2] on a 2-texel texture.
  const auto texelIndex = [](double u, int mode) {
    const int i = int(std::floor(2 * u));
    if (mode == kWrapRepeat) return i % 2;
    if (mode == kWrapClamp) return std::min(i, 1);
    const int k = i % 4;
    return k < 2 ? k : 3 - k;  // mirror: 0 1 1 0
  };
  const std::pair<int, int> modes[] = {{kWrapRepeat, kWrapRepeat}, {kWrapClamp, kWrapMirror}, {kWrapMirror, kWrapClamp}};
  for (const auto& [ws, wt] : modes) {
    CAPTURE(ws);
    CAPTURE(wt);
    const InputTexture tex = checkerTexture(ws, wt);
    const Rgba8Image out = sampleBaseColor(image, param.mesh, param.uv, sourceOf(points, tris, tc, {}, &tex), scale);
    size_t checked = 0, wrong = 0;
    for (int j = 0; j < out.height; ++j) {
      for (int i = 0; i < out.width; ++i) {
        const Vec2 u = 2.0 * Vec2(i, j) / double(out.width - 1);
        if (std::abs(2 * u.x - std::round(2 * u.x)) < 1e-3 || std::abs(2 * u.y - std::round(2 * u.y)) < 1e-3) continue;
        ++checked;
        if (texelOf(out, i, j) != kChecker[texelIndex(u.y, wt)][texelIndex(u.x, ws)]) ++wrong;
      }
    }
    CHECK(checked > size_t(out.width * out.height) / 2);
    CHECK(wrong == 0);
  }
}

namespace {

// Figure 4 facet of a point (x, y) of the patch: the sector around the apex between two ridges,
// 0..3 counter-clockwise from ridge B; and its distance to the nearest ridge.
const Vec2 kApex(0.42, 0.57);
const Vec2 kRidgeEnd[4] = {{0.16, 0.0}, {1.0, 0.65}, {0.89, 1.0}, {0.0, 0.35}};

int facetOf(Vec2 p) {
  const double a = std::atan2(p.y - kApex.y, p.x - kApex.x);
  int best = 0;
  for (int k = 0; k < 4; ++k) {
    const Vec2 e0 = kRidgeEnd[k] - kApex, e1 = kRidgeEnd[(k + 1) % 4] - kApex;
    double a0 = std::atan2(e0.y, e0.x), a1 = std::atan2(e1.y, e1.x), x = a;
    while (a1 <= a0) a1 += 2 * std::numbers::pi;
    while (x < a0) x += 2 * std::numbers::pi;
    if (x < a1) best = k;
  }
  return best;
}

double ridgeDistance(Vec2 p) {
  double best = 1e30;
  for (const Vec2& e : kRidgeEnd) {
    const Vec2 d = e - kApex;
    const double t = std::clamp(glm::dot(p - kApex, d) / glm::dot(d, d), 0.0, 1.0);
    best = std::min(best, glm::length(p - (kApex + t * d)));
  }
  return best;
}

const Bytes kFacetColor[5] = {{255, 0, 0, 255}, {0, 255, 0, 255}, {0, 0, 255, 255}, {255, 255, 255, 255}, {0, 0, 0, 255}};

// Source triangles in reverse order of the disk's, so that a plain nearest-triangle query with a
// lowest-index tie-break takes the face on the other side for a texel exactly on a crease.
std::vector<Triangle> reversed(std::vector<Triangle> t) {
  std::reverse(t.begin(), t.end());
  return t;
}

}  // namespace

TEST_CASE("crease: Figure 4 facets keep their own colour next to the ridges (snapped grid)") {
  const SurfaceMesh patch = scenes::figure4Patch(2);
  const std::vector<Vec2> uv = scenes::projectionUv(patch);
  const int n = 17, scale = 4;
  const GeometryImage image = bakeDisk(patch, uv, n, true);
  const std::vector<Vec3> points = patch.positions();
  const std::vector<Triangle> tris = reversed(patch.triangles());
  std::vector<glm::vec4> colors;
  for (const Triangle& t : tris) {
    const Vec3 c = (points[t[0]] + points[t[1]] + points[t[2]]) / 3.0;
    const Bytes b = kFacetColor[facetOf(Vec2(c))];
    for (int k = 0; k < 3; ++k) colors.push_back(glm::vec4(b[0], b[1], b[2], b[3]) / 255.0f);
  }
  const Rgba8Image out = sampleBaseColor(image, patch, uv, sourceOf(points, tris, {}, colors), scale);
  REQUIRE(out.width == scale * (n - 1) + 1);
  const UvLocator locator(patch, uv);
  const double texel = 1.0 / (out.width - 1);
  size_t far = 0, farWrong = 0, near = 0, nearWrong = 0, onRidge = 0;
  for (int j = 0; j < out.height; ++j) {
    for (int i = 0; i < out.width; ++i) {
      const Vec2 p = oracleParameterPoint(image, scale, i, j);
      const Bytes got = texelOf(out, i, j);
      // The face the texel falls in (the disk face of its parameter point) gives the colour.
      const UvLocator::Hit hit = locator.locate(p);
      const auto v = patch.vertices(hit.face);
      const Vec3 c = (patch.position(v[0]) + patch.position(v[1]) + patch.position(v[2])) / 3.0;
      ++near;
      if (got != kFacetColor[facetOf(Vec2(c))]) ++nearWrong;
      if (ridgeDistance(p) < 1e-6) ++onRidge;  // up to the float rounding of the stored uv
      if (ridgeDistance(p) > texel) {
        ++far;
        if (got != kFacetColor[facetOf(p)]) ++farWrong;
      }
    }
  }
  CHECK(far > near / 2);
  CHECK(farWrong == 0);
  CHECK(nearWrong == 0);
  CHECK(onRidge > size_t(out.width));  // snapping put grid edges, hence texels, on the ridges
}

TEST_CASE("crease: texels exactly on a crease take the side of the disk face they are located in") {
  // A roof over the unit square with its crease on the grid line y = 0.5 (z = 0.5 there): faces
  // 0 and 1 below it, 2 and 3 above. Every texel of row t = 0.5 lies exactly on the crease, at
  // distance 0 from triangles of both sides; the locator puts it in a face below (lowest index).
  const SurfaceMesh roof = SurfaceMesh::build({{0, 0, 0}, {1, 0, 0}, {1, 0.5, 0.5}, {0, 0.5, 0.5}, {1, 1, 0}, {0, 1, 0}},
                                              std::vector<Triangle>{{0, 1, 2}, {0, 2, 3}, {3, 2, 4}, {3, 4, 5}}, "<roof>");
  const std::vector<Vec2> uv = scenes::projectionUv(roof);
  const int n = 5, scale = 4;
  const GeometryImage image = bakeDisk(roof, uv, n, true);
  const std::vector<Vec3> points = roof.positions();
  const std::vector<Triangle> tris = reversed(roof.triangles());  // source 0, 1 above; 2, 3 below
  std::vector<glm::vec4> colors;
  for (int t = 0; t < 4; ++t)
    for (int k = 0; k < 3; ++k) colors.push_back(t < 2 ? glm::vec4(0, 0, 1, 1) : glm::vec4(1, 0, 0, 1));
  const Rgba8Image out = sampleBaseColor(image, roof, uv, sourceOf(points, tris, {}, colors), scale);
  const UvLocator locator(roof, uv);
  const int crease = (out.height - 1) / 2;
  for (int i = 0; i < out.width; ++i) {
    CAPTURE(i);
    const Vec2 p = oracleParameterPoint(image, scale, i, crease);
    REQUIRE(p.y == 0.5);
    CHECK(locator.locate(p).face.idx < 2);
    CHECK(texelOf(out, i, crease) == Bytes{255, 0, 0, 255});
  }
  for (int i = 0; i < out.width; ++i) {
    CHECK(texelOf(out, i, crease - 1) == Bytes{255, 0, 0, 255});
    CHECK(texelOf(out, i, crease + 1) == Bytes{0, 0, 255, 255});
  }
}

TEST_CASE("crease: open box sides keep their own colour (parameterized disk, split edges)") {
  const SurfaceMesh box = scenes::openBox(3);
  const Parameterization param = parameterizeDisk(box);
  const int n = 33, scale = 3;
  const GeometryImage image = bakeDisk(param.mesh, param.uv, n, true);
  const std::vector<Vec3> points = box.positions();
  const std::vector<Triangle> tris = reversed(box.triangles());
  // Side of a unit normal: +z top 0, -y 1, +x 2, +y 3, -x 4.
  const auto sideOf = [](Vec3 nrm) {
    if (nrm.z > 0.5) return 0;
    if (nrm.y < -0.5) return 1;
    if (nrm.x > 0.5) return 2;
    if (nrm.y > 0.5) return 3;
    return 4;
  };
  std::vector<glm::vec4> colors;
  for (const Triangle& t : tris) {
    const Vec3 nrm = glm::normalize(glm::cross(points[t[1]] - points[t[0]], points[t[2]] - points[t[0]]));
    const Bytes b = kFacetColor[sideOf(nrm)];
    for (int k = 0; k < 3; ++k) colors.push_back(glm::vec4(b[0], b[1], b[2], b[3]) / 255.0f);
  }
  const Rgba8Image out = sampleBaseColor(image, param.mesh, param.uv, sourceOf(points, tris, {}, colors), scale);
  REQUIRE(out.width == scale * (n - 1) + 1);
  const UvLocator locator(param.mesh, param.uv);
  size_t checked = 0, wrong = 0, interior = 0, interiorWrong = 0;
  for (int j = 0; j < out.height; ++j) {
    for (int i = 0; i < out.width; ++i) {
      const UvLocator::Hit hit = locator.locate(oracleParameterPoint(image, scale, i, j));
      const Bytes got = texelOf(out, i, j);
      ++checked;
      if (got != kFacetColor[sideOf(param.mesh.faceNormal(hit.face))]) ++wrong;
      // Independent of the locator's face: the side whose plane the 3D point lies on, when only one.
      const auto v = param.mesh.vertices(hit.face);
      const Vec3 q = hit.bary[0] * param.mesh.position(v[0]) + hit.bary[1] * param.mesh.position(v[1]) +
                     hit.bary[2] * param.mesh.position(v[2]);
      const double tol = 1.0 / (out.width - 1);
      const bool on[5] = {q.z > 1 - tol, q.y < tol, q.x > 1 - tol, q.y > 1 - tol, q.x < tol};
      if (std::count(on, on + 5, true) == 1) {
        ++interior;
        if (got != kFacetColor[std::find(on, on + 5, true) - on]) ++interiorWrong;
      }
    }
  }
  CHECK(wrong == 0);
  CHECK(interior > checked / 2);
  CHECK(interiorWrong == 0);
}

TEST_CASE("deterministic: the same bytes on repeated calls and with any number of threads") {
  const SurfaceMesh patch = scenes::figure4Patch(3);
  const std::vector<Vec2> uv = scenes::projectionUv(patch);
  const GeometryImage image = bakeDisk(patch, uv, 33, true);
  const std::vector<Vec3> points = patch.positions();
  const std::vector<Triangle> tris = patch.triangles();
  const auto tc = cornerTexcoords(points, tris, [](Vec3 p) { return glm::vec2(3 * p.x + p.z, 2 * p.y - p.z); });
  std::vector<glm::vec4> colors;
  for (const Triangle& t : tris)
    for (uint32_t v : t) colors.push_back(glm::vec4(points[v].x, points[v].y, 0.5f, 1.0f));
  InputTexture tex = checkerTexture(kWrapMirror, kWrapRepeat);
  tex.magFilter = kFilterLinear;
  const ColorSource src = sourceOf(points, tris, tc, colors, &tex);
  const Rgba8Image a = sampleBaseColor(image, patch, uv, src, 3, 1);
  const Rgba8Image b = sampleBaseColor(image, patch, uv, src, 3, 3);
  const Rgba8Image c = sampleBaseColor(image, patch, uv, src, 3, 0);
  CHECK(a.width == 3 * 32 + 1);
  CHECK(a.rgba == b.rgba);
  CHECK(a.rgba == c.rgba);
}

TEST_CASE("errors: one line naming the element") {
  const SurfaceMesh disk = squareDisk();
  const Parameterization param = parameterizeDisk(disk);
  const GeometryImage image = regularImage(3);
  const std::vector<Vec3> points = param.mesh.positions();
  const std::vector<Triangle> tris = param.mesh.triangles();
  const std::vector<glm::vec4> colors(6, glm::vec4(1));
  const ColorSource good = sourceOf(points, tris, {}, colors);
  std::string msg;
  const auto call = [&](const GeometryImage& im, const std::vector<Vec2>& uv, const ColorSource& s, int scale) {
    return errorOf([&] { sampleBaseColor(im, param.mesh, uv, s, scale); }, &msg);
  };
  CHECK(call(image, param.uv, good, 0) == ErrorKind::InvalidArgument);
  CHECK(msg == "attrib: texture scale 0 is below 1");
  CHECK(call(image, param.uv, good, 20000) == ErrorKind::Resource);
  CHECK(call(image, {Vec2(0)}, good, 2) == ErrorKind::InvalidArgument);
  CHECK(msg == "attrib: 1 uv for 4 disk vertices");
  GeometryImage noUv = image;
  noUv.uv.clear();
  CHECK(call(noUv, param.uv, good, 2) == ErrorKind::InvalidArgument);
  GeometryImage nanUv = image;
  nanUv.uv[4].x = std::nanf("");
  CHECK(call(nanUv, param.uv, good, 2) == ErrorKind::NonFinite);
  CHECK(msg == "attrib: sample (1, 1) has a non-finite uv");

  const std::vector<glm::vec4> five(5, glm::vec4(1));
  CHECK(call(image, param.uv, sourceOf(points, tris, {}, five), 2) == ErrorKind::InvalidArgument);
  CHECK(msg == "attrib: 5 corner colours for 2 triangles (3 per triangle or none)");
  const std::vector<Triangle> bad{{0, 1, 2}, {0, 2, 7}};
  CHECK(call(image, param.uv, sourceOf(points, bad, {}, colors), 2) == ErrorKind::IndexOutOfRange);
  CHECK(msg == "attrib: source triangle 1 refers to point 7 of 4");
  std::vector<glm::vec4> nanColor = colors;
  nanColor[4].y = std::nanf("");
  CHECK(call(image, param.uv, sourceOf(points, tris, {}, nanColor), 2) == ErrorKind::NonFinite);
  CHECK(msg == "attrib: source triangle 1 has a non-finite colour");
  CHECK(call(image, param.uv, sourceOf(points, {}, {}, {}), 2) == ErrorKind::InvalidArgument);
  InputTexture broken = checkerTexture();
  broken.image.rgba.pop_back();
  CHECK(call(image, param.uv, sourceOf(points, tris, {}, {}, &broken), 2) == ErrorKind::InvalidArgument);
  CHECK(msg == "attrib: texture 'checker' has 15 bytes for 2 x 2 texels");
}
