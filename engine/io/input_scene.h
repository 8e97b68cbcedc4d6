#pragma once
// A scene as an input file describes it, before repair and baking: meshes of triangle
// primitives with their vertex attributes, the node hierarchy, materials and decoded textures.
// glTF 2.0 files map onto it one to one (default scene or a chosen one); an OBJ/OFF/PLY file is
// a scene of one node holding one mesh of one primitive.
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gimage/scene.h"
#include "mesh/mesh.h"

namespace gim {

// glTF sampler wrap modes and filters (the glTF / OpenGL enum values).
inline constexpr int kWrapRepeat = 10497, kWrapClamp = 33071, kWrapMirror = 33648;
inline constexpr int kFilterNearest = 9728, kFilterLinear = 9729;

struct InputTexture {
  std::string name;      // image name or uri, for messages
  Rgba8Image image;      // decoded, rows from the top of the file's image (glTF uv (0,0) = top left)
  int wrapS = kWrapRepeat, wrapT = kWrapRepeat;
  int magFilter = kFilterLinear;
};

// A texture reference with KHR_texture_transform (uv' = T * R * S * uv, glTF's order).
struct TextureRef {
  int texture = -1;      // index into InputScene::textures, -1 for none
  int texCoord = 0;      // the set it reads: InputPrimitive::texcoords holds TEXCOORD_<texCoord>
  glm::vec2 offset{0.0f}, scale{1.0f};
  float rotation = 0.0f;
  glm::vec2 transform(glm::vec2 uv) const;  // defined in engine/attrib/texture.cpp (with its conventions)
};

struct InputMaterial {
  Material factors;
  TextureRef baseColorTexture;
};

// One triangle primitive in its mesh's local space. Attributes are per point (glTF style); a
// point may be repeated at another index with other attributes (normal, uv seams): repair welds
// by position.
struct InputPrimitive {
  std::string label;                 // "mesh 2 'wheel' primitive 0", for messages
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;   // counter-clockwise
  std::vector<glm::vec3> normals;    // per point, or empty
  std::vector<glm::vec2> texcoords;  // per point, or empty: the set its base colour texture reads (TEXCOORD_0 without one)
  std::vector<glm::vec4> colors;     // COLOR_0 per point (RGBA, linear), or empty
  int material = -1;                 // index into InputScene::materials, -1 for the default
};

struct InputMesh {
  std::string name;
  std::vector<InputPrimitive> primitives;
};

struct InputScene {
  std::string source;                 // the path as given
  std::vector<InputMesh> meshes;
  std::vector<Node> nodes;            // gimage/scene.h nodes: mesh indexes InputScene::meshes
  std::vector<uint32_t> roots;
  std::vector<InputMaterial> materials;
  std::vector<InputTexture> textures;
  int upAxis = 2;                     // 1 for glTF (y up), 2 otherwise
  std::vector<std::string> notes;     // what was skipped ("mesh 3 primitive 1: 24 lines skipped")

  // World matrix per node (hierarchy as in Scene::worldTransforms()).
  std::vector<glm::dmat4> worldTransforms() const;
};

struct SceneReadOptions {
  int scene = -1;   // glTF scene index; -1: the file's default scene (else scene 0, else all roots)
};

// Reads by extension (.obj .off .ply .gltf .glb). Every failure is a gim::Error naming the file
// and the element (accessor, buffer view, image, extension).
InputScene readScene(const std::string& path, const SceneReadOptions& options = {});

}  // namespace gim
