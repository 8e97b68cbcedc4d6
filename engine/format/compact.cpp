#include "format/compact.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/invalid.h"
#include "gim_packing.h"

namespace gim::format {

namespace {

using pack::uint;

bool sameBits(const glm::vec3& a, const glm::vec3& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The code in 0..65535 whose decoded value is nearest to p (ties: the smaller code).
uint quantize16(float p, float lo, float hi) {
  if (!(hi > lo)) return 0u;
  const double t = (double(p) - lo) / (double(hi) - lo) * 65535.0;
  const int q0 = int(std::clamp(std::floor(t + 0.5), 0.0, 65535.0));
  uint best = 0u;
  double bestD = INFINITY;
  for (int q = std::max(0, q0 - 1); q <= std::min(65535, q0 + 1); ++q) {
    const double d = std::abs(double(pack::dequantize16(uint(q), lo, hi)) - p);
    if (d < bestD) bestD = d, best = uint(q);
  }
  return best;
}

glm::vec3 roundTrip(const glm::vec3& p, const Quantization& q, uint& xy, uint& z) {
  const uint qx = quantize16(p.x, q.lo.x, q.hi.x), qy = quantize16(p.y, q.lo.y, q.hi.y),
             qz = quantize16(p.z, q.lo.z, q.hi.z);
  xy = qx | (qy << 16u);
  z = qz;
  return pack::dequantizePosition(qx, qy, qz, q.lo, q.hi);
}

double distance(const glm::vec3& a, const glm::vec3& b) {
  const double x = double(a.x) - b.x, y = double(a.y) - b.y, z = double(a.z) - b.z;
  return std::sqrt(x * x + y * y + z * z);
}

// The code of n whose decoded normal differs (bitwise) from the decoded normals of `taken`: the
// nearest one (octEncodeNearest), or where two distinct normals of a sample would decode alike,
// the nearest free code around it, so the octants that share a normal stay exactly the same.
uint distinctCode(const glm::vec3& n, const glm::vec3* taken, size_t count) {
  const auto free = [&](uint code) {
    const glm::vec3 d = pack::octDecode(code);
    for (size_t i = 0; i < count; ++i)
      if (sameBits(d, taken[i])) return false;
    return true;
  };
  const uint c = pack::octEncodeNearest(n);
  if (free(c)) return c;
  const int cx = pack::octCodeX(c), cy = pack::octCodeY(c);
  for (int r = 1;; ++r) {
    uint best = 0u;
    double bestD = INFINITY;
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        if (std::max(std::abs(dx), std::abs(dy)) != r) continue;
        const int ix = cx + dx, iy = cy + dy;
        if (ix < -pack::kOctMax || ix > pack::kOctMax || iy < -pack::kOctMax || iy > pack::kOctMax) continue;
        const uint code = pack::octPack(ix, iy);
        if (!free(code)) continue;
        const double d = distance(pack::octDecode(code), n);
        if (d < bestD || (d == bestD && code < best)) bestD = d, best = code;
      }
    if (bestD < INFINITY) return best;
  }
}

std::string pixelName(size_t p, int n) {
  return "pixel (" + std::to_string(p % size_t(n)) + ", " + std::to_string(p / size_t(n)) + ")";
}

bool validCode(uint code) { return pack::octCodeX(code) >= -pack::kOctMax && pack::octCodeY(code) >= -pack::kOctMax; }

}  // namespace

Quantization chooseQuantization(const Chart& chart) {
  Bounds box = boundsOf(chart.image.position);
  for (const GeometryImage& level : chart.lod.levels) box = merge(box, boundsOf(level.position));
  Quantization q;
  q.lo = box[0];
  q.hi = box[1];
  q.quantized = true;
  double worst = 0.0;
  const auto measure = [&](const GeometryImage& image) {
    uint xy, z;
    for (const glm::vec3& p : image.position) worst = std::max(worst, distance(roundTrip(p, q, xy, z), p));
  };
  measure(chart.image);
  for (const GeometryImage& level : chart.lod.levels) measure(level);
  const double diagonal = distance(q.hi, q.lo);
  q.error = worst == 0.0 ? 0.0 : worst / diagonal;
  q.quantized = worst == 0.0 || worst < kQuantTolerance * diagonal;
  if (!q.quantized) q.lo = q.hi = glm::vec3(0.0f);
  return q;
}

int tableWidth(uint64_t entries) {
  constexpr uint64_t kWide = 4096;
  if (entries <= kWide) return int(entries);
  return entries <= kWide * 16384 ? int(kWide) : 16384;
}
int tableHeight(uint64_t entries) {
  const uint64_t w = uint64_t(tableWidth(entries));
  return int((entries + w - 1) / w);
}

CompactImage encodeCompact(const GeometryImage& image, const Quantization& q) {
  const size_t pixels = image.pixels();
  CompactImage c;
  c.width = image.width;
  c.height = image.height;
  c.uv = image.uv;
  c.sample.resize(pixels);
  c.normal.resize(pixels);
  std::vector<uint32_t> extra, features;
  std::vector<glm::vec3> decoded;
  if (q.quantized) {
    c.posXY.resize(pixels);
    c.posZ.resize(pixels);
    decoded.resize(pixels);
    for (size_t p = 0; p < pixels; ++p) decoded[p] = roundTrip(image.position[p], q, c.posXY[p], c.posZ[p]);
    c.bounds = boundsOf(decoded);
  } else {
    c.position = image.position;
    c.bounds = image.bounds;
  }
  for (size_t p = 0; p < pixels; ++p) {
    glm::vec3 distinct[8], taken[8];
    uint codes[8];
    size_t count = 0;
    uint indices = 0u;
    for (unsigned k = 0; k < 8; ++k) {
      const glm::vec3& nk = image.octantNormal(p, k);
      size_t i = 0;
      while (i < count && !sameBits(distinct[i], nk)) ++i;
      if (i == count) {
        distinct[count] = nk;
        codes[count] = distinctCode(nk, taken, count);
        taken[count] = pack::octDecode(codes[count]);
        ++count;
      }
      indices |= uint(i) << (pack::kIndexBits * k);
    }
    const bool hasFeature = image.feature[p] != kInvalid;
    c.sample[p] = pack::packSampleWord(indices, (image.flags[p] & 0x7fu) | (hasFeature ? pack::kPackedFeature : 0u));
    c.normal[p] = codes[0];
    for (size_t i = 1; i < count; ++i) extra.push_back(codes[i]);
    if (hasFeature) features.push_back(image.feature[p]);
  }
  c.normals = uint32_t(extra.size());
  c.features = uint32_t(features.size());
  c.table = std::move(extra);
  c.table.insert(c.table.end(), features.begin(), features.end());
  return c;
}

std::string decodeCompact(const CompactImage& s, const Quantization& q, GeometryImage& image) {
  const int n = image.width;  // for pixel names
  const size_t pixels = image.pixels();
  const uint64_t entries = uint64_t(s.normals) + s.features;
  if (s.table.size() < entries)
    return "a table of " + std::to_string(s.table.size()) + " entries, gim:normals + gim:features say " +
           std::to_string(entries) + " (table size mismatch)";
  image.position.resize(pixels);
  image.uv = s.uv;
  image.normal.resize(pixels * 8);
  image.flags.resize(pixels);
  image.feature.resize(pixels);
  uint64_t nextNormal = 0, nextFeature = 0;
  for (size_t p = 0; p < pixels; ++p) {
    if (q.quantized) {
      if (s.posZ[p] >> 16u)
        return pixelName(p, n) + ": Pq.Z " + std::to_string(s.posZ[p]) + " has bits above the 16 of a code";
      image.position[p] = pack::dequantizeWords(s.posXY[p], s.posZ[p], q.lo, q.hi);
    } else {
      image.position[p] = s.position[p];
    }
    const uint word = s.sample[p];
    uint used = 0u;  // normals used by octants 0..k-1
    for (uint k = 0; k < 8u; ++k) {
      const uint i = pack::sampleNormalIndex(word, k);
      if (i > used)
        return pixelName(p, n) + ": octant " + std::to_string(k) + " uses normal " + std::to_string(i) +
               " where at most " + std::to_string(used) + " may follow (normal indices out of order: damaged sample word)";
      if (i == used) ++used;
    }
    uint codes[8];
    codes[0] = s.normal[p];
    if (nextNormal + (used - 1) > s.normals)
      return pixelName(p, n) + ": the samples up to here use more than the " + std::to_string(s.normals) +
             " extra normals of gim:normals (table size mismatch)";
    for (uint i = 1; i < used; ++i) codes[i] = s.table[size_t(nextNormal++)];
    glm::vec3 normals[8];
    for (uint i = 0; i < used; ++i) {
      if (!validCode(codes[i]))
        return pixelName(p, n) + ": normal " + std::to_string(i) + " has the invalid octahedral code " +
               std::to_string(codes[i]) + " (a coordinate of -32768)";
      normals[i] = pack::octDecode(codes[i]);
      for (uint j = 0; j < i; ++j)
        if (sameBits(normals[j], normals[i]))
          return pixelName(p, n) + ": normals " + std::to_string(j) + " and " + std::to_string(i) +
                 " are the same (a duplicate normal: damaged)";
    }
    for (uint k = 0; k < 8u; ++k) image.normal[p * 8 + k] = normals[pack::sampleNormalIndex(word, k)];
    image.flags[p] = pack::sampleFlags(word);
    if (pack::sampleFlagsByte(word) & pack::kPackedFeature) {
      if (nextFeature >= s.features)
        return pixelName(p, n) + ": the samples up to here store more than the " + std::to_string(s.features) +
               " features of gim:features (table size mismatch)";
      image.feature[p] = s.table[size_t(s.normals + nextFeature++)];
    } else {
      image.feature[p] = kInvalid;
    }
  }
  if (nextNormal != s.normals || nextFeature != s.features)
    return "the samples use " + std::to_string(nextNormal) + " extra normals and " + std::to_string(nextFeature) +
           " features, gim:normals and gim:features say " + std::to_string(s.normals) + " and " +
           std::to_string(s.features) + " (table size mismatch)";
  for (size_t e = size_t(entries); e < s.table.size(); ++e)
    if (s.table[e] != 0)
      return "table entry " + std::to_string(e) + " past the " + std::to_string(entries) + " used is " +
             std::to_string(s.table[e]) + ", expected 0 (damaged table)";
  return {};
}

}  // namespace gim::format
