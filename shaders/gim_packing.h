// Compact encodings of a geometry image's samples, shared by C++ (engine/format, the compact
// file layout of docs/format.md) and GLSL (the renderer's compact images). Included verbatim by
// both languages, like gim_conventions.h: the integer layouts are identical in both, and the
// decoders are the same expressions, so a code written by C++ decodes on the GPU to the same
// value up to GLSL's float rules (normalize() and a possibly fused multiply-add: a few ULPs).
//
// - Octahedral normal, one uint: the unit normal projected onto the octahedron |x|+|y|+|z| = 1,
//   the lower half folded out (Cigolle et al. 2014), x in bits 0-15 and y in bits 16-31, each a
//   16-bit two's-complement integer i in -32767..32767 meaning i / 32767 (-32768 is never
//   written and decodes as -1). Axis normals are exact; the C++ writer picks the nearest of the
//   neighbouring codes (octEncodeNearest): mean error about 0.001 deg, max about 0.003 deg.
// - Position, 16 bits per axis in a box [lo, hi] (the chart's bounding box): q in 0..65535,
//   t = q / 65535, p = lo * (1 - t) + hi * t, so q = 0 and q = 65535 decode to lo and hi exactly.
// - Sample word, one uint per sample: bits 3k..3k+2 the index (0..7) of octant k's normal among
//   the sample's distinct normals, numbered in order of first use (octant 0 uses normal 0, and
//   each octant uses at most one more than the largest index before it); bits 24-31 a flags
//   byte: gim_conventions.h kFlag* (bits 0-4) and kPackedFeature (bit 7).
#ifndef GIM_PACKING_H
#define GIM_PACKING_H

#ifdef __cplusplus
#include <cstdint>

#include <glm/glm.hpp>
namespace gim::pack {
#define GIM_PK_CONST inline constexpr
#define GIM_PK_FN inline
using uint = uint32_t;
using glm::vec2;
using glm::vec3;
using glm::abs;
using glm::clamp;
using glm::floor;
using glm::max;
using glm::normalize;
#else
#define GIM_PK_CONST const
#define GIM_PK_FN
#endif

// ---- Octahedral normals ----
GIM_PK_CONST int kOctMax = 32767;
GIM_PK_CONST float kOctScale = 1.0f / 32767.0f;  // 32767 * kOctScale == 1 exactly

// The code of integer octahedral coordinates (ix, iy), each in -32767..32767.
GIM_PK_FN uint octPack(int ix, int iy) { return (uint(ix) & 0xffffu) | (uint(iy) << 16u); }
GIM_PK_FN int octCodeX(uint code) { return int(code << 16u) >> 16; }
GIM_PK_FN int octCodeY(uint code) { return int(code) >> 16; }

// Octahedral coordinates (x, y) in [-1, 1]^2 to the unit vector (normalized).
GIM_PK_FN vec3 octUnfold(float x, float y) {
  float z = 1.0f - abs(x) - abs(y);
  if (z < 0.0f) {
    const float ox = x;
    x = (1.0f - abs(y)) * (ox >= 0.0f ? 1.0f : -1.0f);
    y = (1.0f - abs(ox)) * (y >= 0.0f ? 1.0f : -1.0f);
  }
  return normalize(vec3(x, y, z));
}

GIM_PK_FN vec3 octDecode(uint code) {
  return octUnfold(max(float(octCodeX(code)) * kOctScale, -1.0f), max(float(octCodeY(code)) * kOctScale, -1.0f));
}

// The octahedral coordinates of a non-zero vector, in [-1, 1]^2.
GIM_PK_FN vec2 octFold(vec3 n) {
  const float s = abs(n.x) + abs(n.y) + abs(n.z);
  float x = n.x / s, y = n.y / s;
  if (n.z < 0.0f) {
    const float ox = x;
    x = (1.0f - abs(y)) * (ox >= 0.0f ? 1.0f : -1.0f);
    y = (1.0f - abs(ox)) * (y >= 0.0f ? 1.0f : -1.0f);
  }
  return vec2(clamp(x, -1.0f, 1.0f), clamp(y, -1.0f, 1.0f));
}

// Rounds the octahedral coordinates (GLSL and C++ alike; the C++ writer uses octEncodeNearest).
GIM_PK_FN uint octEncode(vec3 n) {
  const vec2 f = octFold(n);
  return octPack(int(floor(f.x * 32767.0f + 0.5f)), int(floor(f.y * 32767.0f + 0.5f)));
}

// ---- 16-bit positions in a box ----
GIM_PK_CONST uint kQuantMax = 65535u;
GIM_PK_CONST float kQuantScale = 1.0f / 65535.0f;  // 65535 * kQuantScale == 1 exactly

GIM_PK_FN float dequantize16(uint q, float lo, float hi) {
  const float t = float(q) * kQuantScale;
  return lo * (1.0f - t) + hi * t;
}
GIM_PK_FN vec3 dequantizePosition(uint qx, uint qy, uint qz, vec3 lo, vec3 hi) {
  return vec3(dequantize16(qx, lo.x, hi.x), dequantize16(qy, lo.y, hi.y), dequantize16(qz, lo.z, hi.z));
}
// The file's two position words: (qx | qy << 16, qz).
GIM_PK_FN vec3 dequantizeWords(uint xy, uint z, vec3 lo, vec3 hi) {
  return dequantizePosition(xy & 0xffffu, xy >> 16u, z & 0xffffu, lo, hi);
}

// ---- The sample word ----
GIM_PK_CONST uint kIndexBits = 3u;
GIM_PK_CONST uint kFlagsByteShift = 24u;
GIM_PK_CONST uint kPackedFeature = 0x80u;  // flags byte bit 7: the sample's feature id is stored (compact table)

GIM_PK_FN uint sampleNormalIndex(uint word, uint octant) { return (word >> (kIndexBits * octant)) & 7u; }
GIM_PK_FN uint sampleFlagsByte(uint word) { return word >> kFlagsByteShift; }
// gim_conventions.h kFlag* bits of the sample.
GIM_PK_FN uint sampleFlags(uint word) { return sampleFlagsByte(word) & 0x7fu; }
// The number of distinct normals (1..8): one more than the largest index.
GIM_PK_FN uint sampleNormalCount(uint word) {
  uint m = 0u;
  for (uint k = 0u; k < 8u; ++k) m = sampleNormalIndex(word, k) > m ? sampleNormalIndex(word, k) : m;
  return m + 1u;
}
GIM_PK_FN uint packSampleWord(uint indices24, uint flagsByte) {
  return (indices24 & 0xffffffu) | ((flagsByte & 0xffu) << kFlagsByteShift);
}

#ifdef __cplusplus
// The code among the four around octFold(n) whose decoded normal is nearest to n (compared in
// double; ties go to the smaller code), so that a decoded normal encodes back to its own code.
inline uint octEncodeNearest(vec3 n) {
  const vec2 f = octFold(n);
  const int x0 = int(floor(f.x * 32767.0f)), y0 = int(floor(f.y * 32767.0f));
  uint best = 0u;
  double bestD = 1e300;
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const int ix = glm::clamp(x0 + dx, -kOctMax, kOctMax), iy = glm::clamp(y0 + dy, -kOctMax, kOctMax);
      const uint code = octPack(ix, iy);
      const vec3 d = octDecode(code);
      const double ex = double(d.x) - n.x, ey = double(d.y) - n.y, ez = double(d.z) - n.z;
      const double dist = ex * ex + ey * ey + ez * ez;
      if (dist < bestD || (dist == bestD && code < best)) bestD = dist, best = code;
    }
  return best;
}
#endif

#ifdef __cplusplus
}  // namespace gim::pack
#endif
#undef GIM_PK_CONST
#undef GIM_PK_FN
#endif
