#include "gimage/scene.h"

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace gim {

glm::dmat4 Node::local() const {
  if (hasMatrix) return matrix;
  return glm::translate(glm::dmat4(1.0), translation) * glm::mat4_cast(rotation) * glm::scale(glm::dmat4(1.0), scale);
}

namespace {

// Depth-first from the roots, parents before children; `visit(node, world)`.
template <class Visit>
void walk(const Scene& scene, Visit&& visit) {
  std::vector<std::pair<uint32_t, glm::dmat4>> stack;
  for (auto it = scene.roots.rbegin(); it != scene.roots.rend(); ++it) stack.emplace_back(*it, glm::dmat4(1.0));
  std::vector<uint8_t> seen(scene.nodes.size(), 0);
  while (!stack.empty()) {
    const auto [index, parent] = stack.back();
    stack.pop_back();
    if (index >= scene.nodes.size() || seen[index]) continue;
    seen[index] = 1;
    const Node& node = scene.nodes[index];
    const glm::dmat4 world = parent * node.local();
    visit(index, world);
    for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.emplace_back(*it, world);
  }
}

}  // namespace

std::vector<glm::dmat4> Scene::worldTransforms() const {
  std::vector<glm::dmat4> out(nodes.size(), glm::dmat4(1.0));
  walk(*this, [&](uint32_t node, const glm::dmat4& world) { out[node] = world; });
  return out;
}

std::vector<Instance> Scene::instances() const {
  std::vector<Instance> out;
  walk(*this, [&](uint32_t node, const glm::dmat4& world) {
    if (nodes[node].mesh >= 0) out.push_back({node, uint32_t(nodes[node].mesh), world});
  });
  return out;
}

Bounds Scene::worldBounds() const {
  Bounds all = boundsOf({});
  for (const Instance& inst : instances()) {
    if (inst.mesh >= meshes.size()) continue;
    for (uint32_t c : meshes[inst.mesh].charts) {
      if (c >= charts.size()) continue;
      const Bounds& b = charts[c].image.bounds;
      if (!isValid(b)) continue;
      for (int k = 0; k < 8; ++k) {
        const glm::dvec3 corner(b[k & 1].x, b[k >> 1 & 1].y, b[k >> 2 & 1].z);
        const glm::vec3 p(inst.world * glm::dvec4(corner, 1.0));
        all = merge(all, {p, p});
      }
    }
  }
  return all;
}

size_t Scene::totalSamples() const {
  size_t s = 0;
  for (const Chart& c : charts) s += c.image.pixels();
  return s;
}

std::string Scene::structureProblem() const {
  if (materials.empty()) return "no material";
  for (size_t c = 0; c < charts.size(); ++c) {
    if (charts[c].mesh >= meshes.size()) return "chart " + std::to_string(c) + ": mesh " + std::to_string(charts[c].mesh) + " does not exist";
    if (charts[c].material >= materials.size())
      return "chart " + std::to_string(c) + ": material " + std::to_string(charts[c].material) + " does not exist";
  }
  for (size_t m = 0; m < meshes.size(); ++m)
    for (uint32_t c : meshes[m].charts)
      if (c >= charts.size() || charts[c].mesh != m)
        return "mesh " + std::to_string(m) + ": chart " + std::to_string(c) + " does not belong to it";
  std::vector<int> parentSeen(nodes.size(), -2);
  for (size_t i = 0; i < nodes.size(); ++i) {
    const Node& n = nodes[i];
    if (n.mesh >= int(meshes.size()) || n.mesh < -1) return "node " + std::to_string(i) + ": mesh " + std::to_string(n.mesh) + " does not exist";
    for (uint32_t ch : n.children) {
      if (ch >= nodes.size()) return "node " + std::to_string(i) + ": child " + std::to_string(ch) + " does not exist";
      if (parentSeen[ch] != -2) return "node " + std::to_string(ch) + " has two parents";
      if (nodes[ch].parent != int(i)) return "node " + std::to_string(ch) + ": parent does not list it";
      parentSeen[ch] = int(i);
    }
  }
  for (uint32_t r : roots) {
    if (r >= nodes.size()) return "root " + std::to_string(r) + " does not exist";
    if (nodes[r].parent != -1) return "root " + std::to_string(r) + " has a parent";
  }
  for (size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].parent != parentSeen[i] && !(nodes[i].parent == -1 && parentSeen[i] == -2))
      return "node " + std::to_string(i) + ": parent " + std::to_string(nodes[i].parent) + " does not list it";
  // A forest: every node reached once from the roots (walk() ignores repeats; count them here).
  size_t reached = 0;
  std::vector<uint32_t> stack(roots.begin(), roots.end());
  std::vector<uint8_t> seen(nodes.size(), 0);
  while (!stack.empty()) {
    const uint32_t i = stack.back();
    stack.pop_back();
    if (seen[i]) return "node " + std::to_string(i) + " is reached twice";
    seen[i] = 1;
    ++reached;
    stack.insert(stack.end(), nodes[i].children.begin(), nodes[i].children.end());
  }
  if (reached != nodes.size()) return std::to_string(nodes.size() - reached) + " nodes are not reached from the roots";
  return {};
}

Scene singleMeshScene(std::vector<GeometryImage> images, const std::string& source) {
  Scene s;
  s.source = source;
  s.materials.push_back(Material{"default"});
  s.meshes.push_back(SceneMesh{source, {}});
  for (GeometryImage& image : images) {
    s.meshes[0].charts.push_back(uint32_t(s.charts.size()));
    s.charts.push_back(Chart{std::move(image), 0, 0, {}, {}});
  }
  Node node;
  node.name = source;
  node.mesh = 0;
  s.nodes.push_back(node);
  s.roots.push_back(0);
  return s;
}

}  // namespace gim

namespace gim {

std::string lodProblem(const GeometryImage& image, const LodChain& lod) {
  if (lod.levels.empty())
    return lod.tiles == 0 && lod.bounds.empty() ? "" : "a chain without levels has tiles or bounds";
  // The atlas, the tiles and the stitching between levels are laid out for square charts.
  if (!image.square())
    return "a chain needs a square chart, not " + std::to_string(image.width) + " x " + std::to_string(image.height);
  int n = image.width;
  for (size_t l = 0; l < lod.levels.size(); ++l) {
    if (n < 3 || (n - 1) % 2 != 0) return "level " + std::to_string(l) + " of size " + std::to_string(n) + " has no half";
    n = (n - 1) / 2 + 1;
    const GeometryImage& level = lod.levels[l];
    if (level.width != n || level.height != n)
      return "level " + std::to_string(l + 1) + " has size " + std::to_string(level.width) + " x " +
             std::to_string(level.height) + ", not " + std::to_string(n);
    if (const std::string p = sizeProblem(level); !p.empty()) return "level " + std::to_string(l + 1) + ": " + p;
  }
  const int t = lod.tiles;
  if (t < 1 || (t & (t - 1)) != 0 || (n - 1) % t != 0)
    return "tiles " + std::to_string(t) + " do not divide the coarsest level's " + std::to_string(n - 1) + " quads";
  if (lod.bounds.size() != lod.levelCount() * size_t(t) * size_t(t))
    return "chain has " + std::to_string(lod.bounds.size()) + " tile bounds, not " +
           std::to_string(lod.levelCount() * size_t(t) * size_t(t));
  for (size_t k = 0; k < lod.bounds.size(); ++k) {
    const LodTile& b = lod.bounds[k];
    const bool ok = std::isfinite(b.center.x) && std::isfinite(b.center.y) && std::isfinite(b.center.z) &&
                    std::isfinite(b.radius) && b.radius >= 0 && std::isfinite(b.error) && b.error >= 0 &&
                    std::isfinite(b.normalErrorDeg) && b.normalErrorDeg >= 0;
    if (!ok) return "tile bound " + std::to_string(k) + " is not finite and non-negative";
  }
  return "";
}

}  // namespace gim
