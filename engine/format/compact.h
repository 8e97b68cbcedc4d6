#pragma once
// The compact encoding of a geometry image (docs/format.md, "Compact geometry parts"), without
// any file I/O: per sample the distinct normals only (bit-identical octant normals shared), each
// an octahedral 2 x 16-bit code, an index per octant and the flags in one sample word, and the
// positions either float32 or 16 bits per axis in the chart's box (shaders/gim_packing.h). Used
// by the format's writer and reader; the renderer may reuse it for its device images.
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gimage/scene.h"

namespace gim::format {

// Positions are quantized when the largest error over the chart stays below this fraction of
// the box diagonal.
inline constexpr double kQuantTolerance = 1e-5;

// How a chart's positions are stored, one decision for all its levels (so that coinciding
// samples of two levels stay bit-identical): 16 bits per axis in [lo, hi] = the union of the
// levels' position bounds when `error` (the largest distance from a sample to its decoded
// position, over every level, divided by the box diagonal) < kQuantTolerance, else float32.
struct Quantization {
  bool quantized = false;
  glm::vec3 lo{0.0f}, hi{0.0f};
  double error = 0.0;
};
Quantization chooseQuantization(const Chart& chart);

// One encoded image, the arrays of its compact part (width x height each) and its table.
struct CompactImage {
  int width = 0, height = 0;
  std::vector<uint32_t> posXY, posZ;       // quantized: qx | qy << 16, qz
  std::vector<glm::vec3> position;         // float32: the positions as they are
  std::vector<glm::vec2> uv;
  std::vector<uint32_t> sample;            // gim_packing.h sample word
  std::vector<uint32_t> normal;            // the octahedral code of the sample's normal 0
  std::vector<uint32_t> table;             // the normals 1.. of every sample in pixel order, then the stored features
  uint32_t normals = 0, features = 0;      // the table's two counts
  Bounds bounds{};                         // of the positions as decoded
};
CompactImage encodeCompact(const GeometryImage& image, const Quantization& q);

// The table part of `entries` entries: width and height (entries > 0).
int tableWidth(uint64_t entries);
int tableHeight(uint64_t entries);

// Fills image.position, uv, normal, flags and feature (width x height, both set) from the stored
// arrays; "" or the first problem ("pixel (3, 4): octant 5 uses normal 4 ...", "the samples use
// 12 extra normals, gim:normals says 11 (table size mismatch)").
std::string decodeCompact(const CompactImage& stored, const Quantization& q, GeometryImage& image);

}  // namespace gim::format
