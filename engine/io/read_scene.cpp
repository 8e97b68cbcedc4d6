// readScene: glTF files as they are; OBJ/OFF/PLY as a scene of one node, one mesh, one primitive.
#include <filesystem>
#include <map>

#include <glm/gtc/matrix_transform.hpp>

#include "io/input_scene.h"
#include "io/soup.h"

namespace gim {

std::vector<glm::dmat4> InputScene::worldTransforms() const {
  std::vector<glm::dmat4> out(nodes.size(), glm::dmat4(1.0));
  // Nodes are stored parents first (readers number them depth-first).
  std::vector<uint8_t> done(nodes.size(), 0);
  std::vector<std::pair<uint32_t, glm::dmat4>> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, glm::dmat4(1.0));
  while (!stack.empty()) {
    const auto [i, parent] = stack.back();
    stack.pop_back();
    if (i >= nodes.size() || done[i]) continue;
    done[i] = 1;
    out[i] = parent * nodes[i].local();
    for (auto it = nodes[i].children.rbegin(); it != nodes[i].children.rend(); ++it) stack.emplace_back(*it, out[i]);
  }
  return out;
}

namespace {

// One point per distinct (file vertex, file normal) pair, so per-point normals keep the file's
// per-corner normals (OBJ "f v//vn").
InputPrimitive primitiveOf(const io::Soup& soup) {
  InputPrimitive p;
  p.label = "mesh 0 primitive 0";
  if (soup.cornerNormals.empty()) {
    p.points = soup.points;
    p.triangles = soup.triangles;
    return p;
  }
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> pointOf;
  p.triangles.resize(soup.triangles.size());
  for (size_t t = 0; t < soup.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = soup.triangles[t][k], n = soup.cornerNormals[3 * t + size_t(k)];
      const auto [it, inserted] = pointOf.try_emplace({v, n}, uint32_t(p.points.size()));
      if (inserted) {
        p.points.push_back(soup.points[v]);
        p.normals.push_back(n == kInvalid ? glm::vec3(0) : soup.normals[n]);
      }
      p.triangles[t][k] = it->second;
    }
  // Corners without a file normal got a zero normal: then the primitive has no usable normals.
  for (const glm::vec3& n : p.normals)
    if (n == glm::vec3(0)) {
      p.normals.clear();
      break;
    }
  return p;
}

}  // namespace

InputScene readScene(const std::string& path, const SceneReadOptions& options) {
  const std::string ext = io::meshExtension(path);
  const std::string bytes = io::readFileBytes(path);
  if (ext == ".gltf" || ext == ".glb")
    return io::parseGltfScene(path, bytes, ext == ".glb", std::filesystem::path(path).parent_path().string(),
                              options.scene, true);
  if (options.scene > 0) io::fail(ErrorKind::InvalidArgument, path, "has one scene only (scene 0)");
  const io::Soup soup = namingOutOfMemory(path + ": ", "reading its vertices and faces", [&] {
    return ext == ".obj" ? io::parseObj(path, bytes) : ext == ".off" ? io::parseOff(path, bytes) : io::parsePly(path, bytes);
  });
  for (size_t i = 0; i < soup.points.size(); ++i)
    if (!io::isFinite(soup.points[i]))
      io::fail(ErrorKind::NonFinite, path, soup.vertexLabel(uint32_t(i)) + ": non-finite coordinate");
  InputScene scene;
  scene.source = path;
  scene.upAxis = 2;
  InputMesh mesh;
  mesh.name = std::filesystem::path(path).stem().string();
  mesh.primitives.push_back(primitiveOf(soup));
  scene.meshes.push_back(std::move(mesh));
  Node node;
  node.name = scene.meshes[0].name;
  node.mesh = 0;
  scene.nodes.push_back(node);
  scene.roots.push_back(0);
  return scene;
}

}  // namespace gim
