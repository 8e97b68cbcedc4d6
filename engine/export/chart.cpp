#include <cmath>

#include "core/error.h"
#include "export/internal.h"

namespace gim::exporter {

void checkStructure(const Scene& scene, const std::string& what) {
  const std::string problem = scene.structureProblem();
  if (!problem.empty()) throw Error(ErrorKind::InvalidArgument, what + ": inconsistent scene: " + problem);
}

RemeshResult remeshChart(const Scene& scene, uint32_t c, const std::string& what) {
  const std::string where = what + ": chart " + std::to_string(c);
  const GeometryImage& image = scene.charts.at(c).image;
  const std::string problem = sizeProblem(image);
  if (!problem.empty()) throw Error(ErrorKind::InvalidArgument, where + ": " + problem);
  RemeshResult r = remesh(image);
  if (r.mesh.indices.empty()) throw Error(ErrorKind::InvalidArgument, where + ": no triangles (every quad is degenerate)");
  for (size_t v = 0; v < r.mesh.positions.size(); ++v) {
    const glm::vec3& p = r.mesh.positions[v];
    const float len = glm::length(r.mesh.normals[v]);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw Error(ErrorKind::InvalidArgument, where + ": pixel " + std::to_string(r.vertexOctantId[v] / 8) + ": non-finite position");
    if (!std::isfinite(len) || len == 0.0f)
      throw Error(ErrorKind::InvalidArgument, where + ": pixel " + std::to_string(r.vertexOctantId[v] / 8) + ": zero or non-finite normal");
  }
  return r;
}

}  // namespace gim::exporter
