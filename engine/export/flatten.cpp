#include <cstdint>
#include <optional>

#include "core/error.h"

#include "export/export.h"
#include "export/internal.h"

namespace gim {

RenderMesh flattenScene(const Scene& scene) {
  exporter::checkStructure(scene, "scene '" + scene.source + "'");
  std::vector<std::optional<RenderMesh>> charts(scene.charts.size());  // remeshed once each
  RenderMesh out;
  for (const Instance& instance : scene.instances()) {
    const glm::dmat3 linear(instance.world);
    const double det = glm::determinant(linear);
    // Inverse transpose = cofactor / det: the cofactor matrix, signed by det, gives the normals'
    // direction and stays defined where det is 0.
    glm::dmat3 normalMatrix(glm::cross(linear[1], linear[2]), glm::cross(linear[2], linear[0]), glm::cross(linear[0], linear[1]));
    if (det < 0) normalMatrix = -normalMatrix;
    for (uint32_t c : scene.meshes[instance.mesh].charts) {
      if (!charts[c]) charts[c] = exporter::remeshChart(scene, c, "scene '" + scene.source + "'").mesh;
      const RenderMesh& local = *charts[c];
      if (out.positions.size() + local.positions.size() > UINT32_MAX)
        throw Error(ErrorKind::Resource, "scene '" + scene.source + "': more than 2^32 vertices when flattened");
      const uint32_t base = uint32_t(out.positions.size());
      for (size_t v = 0; v < local.positions.size(); ++v) {
        out.positions.push_back(glm::vec3(instance.world * glm::dvec4(local.positions[v], 1.0)));
        const glm::dvec3 n = normalMatrix * glm::dvec3(local.normals[v]);
        const double len = glm::length(n);
        out.normals.push_back(len > 0 ? glm::vec3(n / len) : local.normals[v]);
      }
      for (size_t t = 0; t + 2 < local.indices.size(); t += 3) {
        const uint32_t a = local.indices[t], b = local.indices[t + 1], d = local.indices[t + 2];
        out.indices.insert(out.indices.end(), {base + a, det < 0 ? base + d : base + b, det < 0 ? base + b : base + d});
      }
    }
  }
  return out;
}

}  // namespace gim
