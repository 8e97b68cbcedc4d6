#include "gimage/gimage.h"

#include <cmath>
#include <limits>

#include "gim_conventions.h"

namespace gim {

Bounds boundsOf(std::span<const glm::vec3> points) {
  glm::vec3 lo(std::numeric_limits<float>::infinity()), hi(-std::numeric_limits<float>::infinity());
  for (const glm::vec3& q : points) {
    lo = glm::min(lo, q);
    hi = glm::max(hi, q);
  }
  return {lo, hi};
}

Bounds merge(const Bounds& a, const Bounds& b) { return {glm::min(a[0], b[0]), glm::max(a[1], b[1])}; }

bool isValid(const Bounds& b) {
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(b[0][i]) || !std::isfinite(b[1][i]) || b[0][i] > b[1][i]) return false;
  return true;
}

bool GeometryImage::diagonalBD(int x, int y) const {
  if (x < 0 || y < 0 || x >= width || y >= height) return false;
  return (flags[index(x, y)] & conv::kFlagDiagonalBD) != 0;
}

std::string sizeProblem(const GeometryImage& image, bool full) {
  const std::string size = std::to_string(image.width) + " x " + std::to_string(image.height);
  if (image.width < 2 || image.height < 2) return "image size " + size + " is below 2";
  const size_t np = image.pixels();
  if (image.position.size() != np || image.normal.size() != np * conv::kOctants || image.flags.size() != np ||
      (full && (image.uv.size() != np || image.feature.size() != np)))
    return "arrays have " + std::to_string(image.position.size()) + " positions, " + std::to_string(image.normal.size()) +
           " normals, " + std::to_string(image.flags.size()) + " flags" +
           (full ? ", " + std::to_string(image.uv.size()) + " uv, " + std::to_string(image.feature.size()) + " features"
                 : std::string()) +
           " for " + size;
  return {};
}

}  // namespace gim
