#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/error.h"
#include "vk/renderer.h"

namespace gim::vk {

namespace {

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

std::string str(const glm::vec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", double(v.x), double(v.y), double(v.z));
  return buf;
}

// (e1, e2, up) coordinates -> world: a permutation with one sign, exact in floats.
glm::vec3 toWorld(const glm::vec3& local, UpAxis up) {
  switch (up) {
    case UpAxis::X: return {local.z, local.x, local.y};
    case UpAxis::Y: return {local.x, local.z, -local.y};
    case UpAxis::Z: break;
  }
  return local;
}

}  // namespace

UpAxis upAxisOf(const Scene& scene) {
  if (scene.upAxis < 0 || scene.upAxis > 2)
    throw Error(ErrorKind::InvalidArgument, "scene up axis " + std::to_string(scene.upAxis) + " is not 0, 1 or 2 (x, y, z)");
  return UpAxis(scene.upAxis);
}

Camera frame(const Bounds& bounds, float azimuthDeg, float elevationDeg, float distance, UpAxis up) {
  if (!isValid(bounds))
    throw Error(ErrorKind::InvalidArgument, "camera framing: bounds " + str(bounds[0]) + " - " + str(bounds[1]) +
                                                " are not a finite box");
  if (!std::isfinite(azimuthDeg) || !std::isfinite(elevationDeg) || !std::isfinite(distance))
    throw Error(ErrorKind::InvalidArgument, "camera framing: azimuth, elevation and distance must be finite");
  Camera camera;
  glm::vec3 centre = 0.5f * (bounds[0] + bounds[1]);
  float radius = std::max(0.5f * glm::length(bounds[1] - bounds[0]), 1e-6f);
  if (distance <= 0.0f) distance = 1.05f * radius / std::sin(0.5f * glm::radians(camera.fovYDeg));
  float az = glm::radians(azimuthDeg), el = glm::radians(elevationDeg);
  const glm::vec3 local(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  const glm::vec3 dir = toWorld(local, up);
  camera.target = centre;
  camera.eye = centre + distance * dir;
  // Looking straight along the up axis: use e2 as the view's up instead.
  camera.up = toWorld(std::abs(local.z) > 0.999f ? glm::vec3(0.0f, 1.0f, 0.0f) : glm::vec3(0.0f, 0.0f, 1.0f), up);
  camera.zNear = std::max(distance - 1.5f * radius, 0.01f * distance);
  camera.zFar = distance + 1.5f * radius;
  if (!std::isfinite(radius) || !finite(camera.target) || !finite(camera.eye) || !std::isfinite(camera.zFar))
    throw Error(ErrorKind::InvalidArgument, "camera framing: bounds " + str(bounds[0]) + " - " + str(bounds[1]) +
                                                " are too large to frame in floats");
  if (const std::string problem = cameraProblem(camera); !problem.empty())
    throw Error(ErrorKind::InvalidArgument, "camera framing: " + problem + " (bounds " + str(bounds[0]) + " - " +
                                                str(bounds[1]) + ")");
  return camera;
}

std::string cameraProblem(const Camera& camera) {
  if (!finite(camera.eye) || !finite(camera.target) || !finite(camera.up)) return "eye, target or up is not finite";
  if (!std::isfinite(camera.fovYDeg) || !(camera.fovYDeg > 0.0f && camera.fovYDeg < 180.0f))
    return "field of view " + std::to_string(camera.fovYDeg) + " is not in (0, 180) degrees";
  if (!std::isfinite(camera.zNear) || !std::isfinite(camera.zFar) || !(camera.zNear > 0.0f && camera.zNear < camera.zFar))
    return "near and far planes " + std::to_string(camera.zNear) + ", " + std::to_string(camera.zFar) +
           " are not 0 < near < far";
  const glm::vec3 forward = camera.target - camera.eye;
  const float length = glm::length(forward);
  if (!(length > 0.0f) || !std::isfinite(length)) return "eye and target coincide or are too far apart";
  const float upLength = glm::length(camera.up);
  if (!(upLength > 0.0f) || !std::isfinite(upLength)) return "up vector is zero";
  if (!(glm::length(glm::cross(forward / length, camera.up / upLength)) > 1e-6f)) return "up vector is along the view direction";
  return {};
}

}  // namespace gim::vk
