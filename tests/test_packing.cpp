// shaders/gim_packing.h on the C++ side: the integer layouts exactly, the octahedral normal's
// error bound, the 16-bit position quantization's bound and end points, the sample word.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>

#include <glm/glm.hpp>

#include "gim_packing.h"
#include "splitmix.h"

using namespace gim::pack;

namespace {

double unit(uint64_t& s) { return double(splitmix(s) >> 11) * (1.0 / 9007199254740992.0); }

double angleDeg(const glm::vec3& a, const glm::dvec3& b) {
  const glm::dvec3 x(a);
  return glm::degrees(std::atan2(glm::length(glm::cross(x, b)), glm::dot(x, b)));
}

}  // namespace

TEST_CASE("octahedral codes: layout, axis normals exact") {
  CHECK(octPack(1, -1) == 0xffff0001u);
  CHECK(octPack(-32767, 32767) == 0x7fff8001u);
  CHECK(octCodeX(0xffff0001u) == 1);
  CHECK(octCodeY(0xffff0001u) == -1);
  CHECK(octCodeX(0x7fff8001u) == -32767);
  CHECK(32767.0f * kOctScale == 1.0f);
  const glm::vec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const uint codes[6] = {octPack(32767, 0), octPack(-32767, 0), octPack(0, 32767), octPack(0, -32767), octPack(0, 0),
                         octPack(32767, 32767)};
  for (int i = 0; i < 6; ++i) {
    INFO("axis " << i);
    CHECK(octEncodeNearest(axes[i]) == codes[i]);
    CHECK(octEncode(axes[i]) == codes[i]);
    CHECK(octDecode(codes[i]) == axes[i]);
  }
}

TEST_CASE("octahedral codes: mean error well under 0.01 deg over random unit normals, decoded normals re-encode to themselves") {
  uint64_t s = 42;
  double sum = 0, worst = 0, sumRound = 0;
  const int count = 200000;
  int selfCode = 0;
  for (int i = 0; i < count; ++i) {
    const double z = 2 * unit(s) - 1, phi = 2 * M_PI * unit(s), r = std::sqrt(1 - z * z);
    const glm::dvec3 n(r * std::cos(phi), r * std::sin(phi), z);
    const glm::vec3 f(n);
    const uint c = octEncodeNearest(f);
    const glm::vec3 d = octDecode(c);
    const double e = angleDeg(d, n);
    sum += e;
    worst = std::max(worst, e);
    sumRound += angleDeg(octDecode(octEncode(f)), n);
    selfCode += octDecode(octEncodeNearest(d)) == d;
    CHECK(std::abs(glm::length(d) - 1.0f) < 1e-6f);
  }
  const double mean = sum / count;
  MESSAGE("octahedral 2x16: mean " << mean << " deg, max " << worst << " deg (rounding only: mean " << sumRound / count
                                   << " deg)");
  CHECK(mean < 0.002);
  CHECK(worst < 0.005);
  CHECK(sumRound / count < 0.003);
  CHECK(selfCode == count);
}

TEST_CASE("16-bit positions: end points exact, error at most half a step, nearest code") {
  CHECK(65535.0f * kQuantScale == 1.0f);
  const float lo = -3.25f, hi = 7.5f;
  CHECK(dequantize16(0u, lo, hi) == lo);
  CHECK(dequantize16(kQuantMax, lo, hi) == hi);
  const double step = (double(hi) - lo) / 65535.0;
  double worst = 0;
  for (uint q = 0; q <= kQuantMax; ++q) {
    const double expected = lo + q * step;
    worst = std::max(worst, std::abs(double(dequantize16(q, lo, hi)) - expected));
  }
  CHECK(worst < 1e-6);  // a few float ulps at |p| < 8
  const glm::vec3 box0(-1, 0, 2), box1(1, 4, 2);
  CHECK(dequantizeWords(0xffff0000u, 0x8000u, box0, box1) == glm::vec3(-1, 4, 2));
  CHECK(dequantizePosition(65535u, 0u, 12u, box0, box1) == glm::vec3(1, 0, 2));
}

TEST_CASE("the sample word: 3 bits per octant, the flags byte, the count of normals") {
  // Octants 0, 1 use normal 0; 2..5 normal 1; 6 normal 2; 7 normal 0; flags 0x13, feature stored.
  const uint idx[8] = {0, 0, 1, 1, 1, 1, 2, 0};
  uint indices = 0;
  for (uint k = 0; k < 8; ++k) indices |= idx[k] << (3 * k);
  CHECK(indices == 0x089240u);
  const uint w = packSampleWord(indices, 0x13u | kPackedFeature);
  CHECK(w == 0x93089240u);
  for (uint k = 0; k < 8; ++k) CHECK(sampleNormalIndex(w, k) == idx[k]);
  CHECK(sampleNormalCount(w) == 3u);
  CHECK(sampleFlags(w) == 0x13u);
  CHECK(sampleFlagsByte(w) == 0x93u);
  CHECK(sampleNormalCount(packSampleWord(0u, 0u)) == 1u);
  CHECK(sampleNormalCount(packSampleWord(0xfac688u, 0u)) == 8u);  // 0, 1, ..., 7
}
