// Texture reads for the attribute images: sRGB transfer, wrap modes, nearest / bilinear filtering,
// and KHR_texture_transform.
#include <algorithm>
#include <array>
#include <cmath>

#include "attrib/attrib.h"

namespace gim {

namespace {

double decode(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

constexpr int kCells = 4096;  // linear [0, 1] in cells: each cell's first byte, then a step or two up

struct SrgbTables {
  std::array<double, 256> linear;      // byte -> linear
  std::array<double, 256> threshold;   // threshold[b]: linear value where the encoding crosses b + 0.5
  std::array<uint8_t, kCells + 1> start;  // the byte of linear value k / kCells
  SrgbTables() {
    for (int b = 0; b < 256; ++b) linear[size_t(b)] = decode(b / 255.0);
    for (int b = 0; b < 255; ++b) threshold[size_t(b)] = decode((b + 0.5) / 255.0);
    threshold[255] = 2.0;  // above every clamped value
    for (int k = 0; k <= kCells; ++k)
      start[size_t(k)] = uint8_t(std::upper_bound(threshold.begin(), threshold.end(), double(k) / kCells) - threshold.begin());
  }
};

const SrgbTables& tables() {
  static const SrgbTables t;
  return t;
}

// Texel index i of a row of `size` texels under a glTF wrap mode, for i in [-2 size, 3 size]
// (what reduce() leaves), clamped to the row beyond that.
int wrapIndex(long long i, int size, int mode) {
  if (mode == kWrapClamp) return int(std::clamp<long long>(i, 0, size - 1));
  if (mode == kWrapMirror) {
    const long long period = 2LL * size;
    const long long k = i < 0 ? i + period : (i >= period ? i - period : i);
    return int(std::clamp<long long>(k < size ? k : period - 1 - k, 0, size - 1));
  }
  return int(std::clamp<long long>(i < 0 ? i + size : (i >= size ? i - size : i), 0, size - 1));
}

// A texture coordinate reduced to a range where the texel index fits comfortably in an integer
// without changing what the wrap mode reads: repeat keeps the fraction, mirror the fraction of
// a period of 2, clamp a margin of one texture width around [0, 1].
double reduce(double u, int mode) {
  if (!std::isfinite(u)) return 0;
  if (mode == kWrapClamp) return std::clamp(u, -1.0, 2.0);
  if (mode == kWrapMirror) return u - 2.0 * std::floor(u / 2.0);
  return u - std::floor(u);
}

glm::dvec4 texel(const InputTexture& t, int x, int y) {
  const uint8_t* p = &t.image.rgba[(size_t(y) * size_t(t.image.width) + size_t(x)) * 4];
  const SrgbTables& tab = tables();
  return {tab.linear[p[0]], tab.linear[p[1]], tab.linear[p[2]], p[3] / 255.0};
}

}  // namespace

double srgbToLinear(uint8_t byte) { return tables().linear[byte]; }

uint8_t linearToSrgb(double linear) {
  if (!(linear > 0)) return 0;
  if (linear >= 1) return 255;
  const SrgbTables& t = tables();
  // The byte is the number of thresholds <= linear: start from the cell's first byte.
  unsigned b = t.start[size_t(linear * kCells)];
  while (linear >= t.threshold[b]) ++b;
  return uint8_t(b);
}

glm::dvec4 sampleTexture(const InputTexture& texture, Vec2 uv) {
  const int w = texture.image.width, h = texture.image.height;
  const double u = reduce(uv.x, texture.wrapS), v = reduce(uv.y, texture.wrapT);
  if (texture.magFilter == kFilterNearest) {
    const int x = wrapIndex((long long)std::floor(u * w), w, texture.wrapS);
    const int y = wrapIndex((long long)std::floor(v * h), h, texture.wrapT);
    return texel(texture, x, y);
  }
  const double fx = u * w - 0.5, fy = v * h - 0.5;
  const double x0 = std::floor(fx), y0 = std::floor(fy);
  const double ax = fx - x0, ay = fy - y0;
  const int xa = wrapIndex((long long)x0, w, texture.wrapS), xb = wrapIndex((long long)x0 + 1, w, texture.wrapS);
  const int ya = wrapIndex((long long)y0, h, texture.wrapT), yb = wrapIndex((long long)y0 + 1, h, texture.wrapT);
  const glm::dvec4 top = (1 - ax) * texel(texture, xa, ya) + ax * texel(texture, xb, ya);
  const glm::dvec4 bottom = (1 - ax) * texel(texture, xa, yb) + ax * texel(texture, xb, yb);
  return (1 - ay) * top + ay * bottom;
}

Vec2 transformTexcoord(const TextureRef& ref, Vec2 uv) {
  const double c = std::cos(double(ref.rotation)), s = std::sin(double(ref.rotation));
  const double x = double(ref.scale.x) * uv.x, y = double(ref.scale.y) * uv.y;
  return {double(ref.offset.x) + (c * x + s * y), double(ref.offset.y) + (-s * x + c * y)};
}

glm::vec2 TextureRef::transform(glm::vec2 uv) const { return glm::vec2(transformTexcoord(*this, Vec2(uv))); }

}  // namespace gim
