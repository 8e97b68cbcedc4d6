#pragma once
// The data a bake produces and every consumer reads (format, remesh, eval, renderer): a geometry
// image, and a mesh with one normal per triangle corner. Depends on GLM only. Octants and the
// diagonal bit follow shaders/gim_conventions.h.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/invalid.h"

namespace gim {

// Axis-aligned box {min, max}; an empty set gives {+inf, -inf}.
using Bounds = std::array<glm::vec3, 2>;
Bounds boundsOf(std::span<const glm::vec3> points);
// Union of two boxes.
Bounds merge(const Bounds& a, const Bounds& b);
// Both corners finite and min <= max on every axis.
bool isValid(const Bounds& b);

// A chart's image is width x height samples (a square one from the paper's single-chart method,
// a rectangle of the chart's own aspect from a multi-chart bake). Its uv domain is [0,1]^2 either
// way: sample (x, y) of the regular grid sits at (x / (width - 1), y / (height - 1)).
struct GeometryImage {
  int width = 0, height = 0;              // pixel (x, y) at index y * width + x
  std::vector<glm::vec3> position;        // width * height
  std::vector<glm::vec2> uv;              // width * height: the (deformed) sample positions
  std::vector<glm::vec3> normal;          // width * height * 8: [pixel * 8 + octant], unit length
  std::vector<uint32_t> flags;            // width * height: gim_conventions.h kFlag* bits
  std::vector<uint32_t> feature;          // width * height: snapped vertex / edge index, or kInvalid

  // Metadata.
  double sharpAngleDeg = 30.0;
  bool snapped = true;                    // false for the --no-snap baseline
  std::string source;                     // input file name
  Bounds bounds{};                        // bounding box of position (updateBounds())

  size_t pixels() const { return size_t(width) * size_t(height); }
  size_t index(int x, int y) const { return size_t(y) * size_t(width) + size_t(x); }
  bool square() const { return width == height; }
  const glm::vec3& octantNormal(size_t pixel, unsigned octant) const { return normal[pixel * 8 + octant]; }
  bool diagonalBD(int x, int y) const;    // quad (x, y)
  void updateBounds() { bounds = boundsOf(position); }
};

// The size checks every consumer shares: "" when width, height >= 2 and position, normal (8 per
// pixel) and flags match width x height (uv and feature too when `full`), else the first problem
// in a few words ("image size 1 x 5 is below 2", "arrays have 3 positions, ... for 4 x 4").
std::string sizeProblem(const GeometryImage& image, bool full = false);

// A mesh with one normal per triangle corner, for writers and the renderer (a normal per corner
// lets a sharp reconstruction keep its creases).
struct RenderMesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;       // same size as positions
  std::vector<glm::vec2> texcoords;     // empty, or same size as positions
  std::vector<uint32_t> indices;        // triangles, counter-clockwise
};

}  // namespace gim
