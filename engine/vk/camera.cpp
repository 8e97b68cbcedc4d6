#include <algorithm>
#include <cmath>

#include "vk/renderer.h"

namespace gim::vk {

Camera frame(const std::array<glm::vec3, 2>& bounds, float azimuthDeg, float elevationDeg, float distance) {
  Camera camera;
  glm::vec3 centre = 0.5f * (bounds[0] + bounds[1]);
  float radius = std::max(0.5f * glm::length(bounds[1] - bounds[0]), 1e-6f);
  if (distance <= 0.0f) distance = 1.05f * radius / std::sin(0.5f * glm::radians(camera.fovYDeg));
  float az = glm::radians(azimuthDeg), el = glm::radians(elevationDeg);
  glm::vec3 dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  camera.target = centre;
  camera.eye = centre + distance * dir;
  // Looking straight down or up: +z is parallel to the view direction, use +y instead.
  camera.up = std::abs(dir.z) > 0.999f ? glm::vec3(0.0f, 1.0f, 0.0f) : glm::vec3(0.0f, 0.0f, 1.0f);
  camera.zNear = std::max(distance - 1.5f * radius, 0.01f * distance);
  camera.zFar = distance + 1.5f * radius;
  return camera;
}

}  // namespace gim::vk
