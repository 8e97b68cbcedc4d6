// SceneUpload and renderScene: a gim::Scene as uploaded charts and a draw list.
#include <limits>
#include <string>

#include "core/error.h"
#include "vk/renderer.h"

namespace gim::vk {

SceneUpload::SceneUpload(Renderer& renderer, const Scene& scene) : renderer_(renderer) {
  if (const std::string problem = scene.structureProblem(); !problem.empty())
    throw Error(ErrorKind::InvalidArgument, "scene " + scene.source + ": " + problem);
  constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> handleOf(scene.charts.size(), kNone);  // chart -> index into charts_
  try {
    for (const Instance& instance : scene.instances()) {
      const glm::mat4 model(instance.world);
      for (uint32_t c : scene.meshes[instance.mesh].charts) {
        const Chart& chart = scene.charts[c];
        if (handleOf[c] == kNone) {
          try {
            charts_.push_back(renderer_.uploadChart(chart.image, chart.baseColor.empty() ? nullptr : &chart.baseColor,
                                                    chart.lod.empty() ? nullptr : &chart.lod));
          } catch (const Error& e) {
            throw Error(e.kind(), "scene " + scene.source + ": chart " + std::to_string(c) + ": " + e.what());
          }
          handleOf[c] = uint32_t(charts_.size() - 1);
        }
        draws_.push_back(Draw{charts_[handleOf[c]], model, scene.materials[chart.material].baseColorFactor});
      }
    }
  } catch (...) {
    for (ChartHandle h : charts_) renderer_.release(h);
    throw;
  }
}

SceneUpload::~SceneUpload() {
  try {
    for (ChartHandle h : charts_) renderer_.release(h);
  } catch (...) {  // only unknown handles throw, and these are ours
  }
}

Image renderScene(Renderer& renderer, const Scene& scene, const Camera& camera, const RenderOptions& options) {
  const SceneUpload upload(renderer, scene);
  return renderer.render(upload.draws(), camera, options);
}

}  // namespace gim::vk
