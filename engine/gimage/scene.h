#pragma once
// A baked scene: charts (one geometry image each, plus what it belongs to), meshes (a mesh is its
// charts), nodes (hierarchy, names, local transforms), instances (node -> mesh) and materials.
// One home per fact: a chart knows its mesh and material, a node its mesh; world transforms and
// the instance list are derived (worldTransforms(), instances()). A single OBJ/OFF/PLY file is a
// scene of one node and one mesh whose charts are its connected components. Depends on GLM only.
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "gimage/gimage.h"

namespace gim {

// An RGBA8 image, rows from v = 0 (texel (x, y) at index y * width + x, 4 bytes each). The base
// colour attribute image of a chart covers the chart's grid domain [0,1]^2: texel centres at
// (x / (width - 1), y / (height - 1)), like the geometry image's samples.
struct Rgba8Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;
  bool empty() const { return width == 0 || height == 0; }
};

enum class AlphaMode : uint8_t { Opaque, Mask, Blend };

// glTF 2.0 metallic-roughness material factors (textures are baked into the charts' attribute
// images, so only factors stay here).
struct Material {
  std::string name;
  glm::vec4 baseColorFactor{1.0f};
  float metallicFactor = 1.0f, roughnessFactor = 1.0f;
  glm::vec3 emissiveFactor{0.0f};
  AlphaMode alphaMode = AlphaMode::Opaque;
  float alphaCutoff = 0.5f;
  bool doubleSided = false;
};

// A chart's level-of-detail chain (docs/lod.md, engine/lod): coarser geometry images of the
// same cut and parameterization, each snapped and sampled on its own, and per level and tile
// the bounds the GPU selection reads. Level 0 is Chart::image (n0 = 2^k + 1); level l (1..L-1)
// is levels[l - 1], of n_l = (n0 - 1) / 2^l + 1 samples per side (chains are square: lodProblem
// refuses a rectangular chart). The chart is split into
// tiles x tiles tiles, the same at every level: tile (i, j) covers the level's quads
// [i q, (i + 1) q) x [j q, (j + 1) q), q = (n_l - 1) / tiles; tile corners lie on samples of
// every level, and so do the end points of every cut path on the border.
struct LodTile {
  glm::vec3 center{0.0f};       // bounding sphere of the level's samples in the tile
  float radius = 0.0f;
  float error = 0.0f;           // object space: the largest distance from the level-0 surface in the tile to this level's surface
  float normalErrorDeg = 0.0f;  // the largest angle between a level-0 face normal in the tile and the nearest face of this level
};
struct LodChain {
  std::vector<GeometryImage> levels;  // levels 1..L-1 (level 0 is the chart's image)
  int tiles = 0;                      // tiles per side (0 without a chain)
  std::vector<LodTile> bounds;        // L * tiles * tiles: level-major, tiles row-major (index j * tiles + i)
  bool empty() const { return levels.empty(); }
  size_t levelCount() const { return levels.size() + 1; }
  const LodTile& tile(size_t level, int i, int j) const {
    return bounds[(level * size_t(tiles) + size_t(j)) * size_t(tiles) + size_t(i)];
  }
};

// "" when `lod` fits `image`: empty (no levels, tiles 0, no bounds), or levels of n_l =
// (n0 - 1) / 2^l + 1 (each passing sizeProblem), tiles a power of two dividing n_{L-1} - 1,
// L * tiles^2 bounds with finite, non-negative radius and errors; else the first problem.
std::string lodProblem(const GeometryImage& image, const LodChain& lod);

struct Chart {
  GeometryImage image;
  uint32_t mesh = 0;       // index into Scene::meshes
  uint32_t material = 0;   // index into Scene::materials
  // Base colour (texture x COLOR_0, without the material's factor) over the chart's domain;
  // empty when the input has neither texture nor vertex colours (the factor alone applies).
  Rgba8Image baseColor;
  LodChain lod;            // empty unless baked with levels (bake --levels)
};

struct SceneMesh {
  std::string name;
  std::vector<uint32_t> charts;  // indices into Scene::charts, ascending
};

// Local transform: `matrix` when hasMatrix, else T * R * S (glTF order).
struct Node {
  std::string name;
  int parent = -1;                // index into Scene::nodes, -1 for a root
  std::vector<uint32_t> children;
  int mesh = -1;                  // index into Scene::meshes, -1 for none
  bool hasMatrix = false;
  glm::dmat4 matrix{1.0};
  glm::dvec3 translation{0.0};
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};  // w, x, y, z
  glm::dvec3 scale{1.0};

  glm::dmat4 local() const;
};

struct Instance {
  uint32_t node = 0, mesh = 0;
  glm::dmat4 world{1.0};
};

struct Scene {
  std::string source;                 // input file name
  std::vector<Chart> charts;
  std::vector<SceneMesh> meshes;
  std::vector<Node> nodes;
  std::vector<uint32_t> roots;        // root nodes in order
  std::vector<Material> materials;    // at least one (the default material)
  // Up axis of the input's world: 1 (y, glTF) or 2 (z, OBJ/OFF/PLY by convention), for viewers.
  int upAxis = 2;

  // World matrix of every node (parent * local down the hierarchy).
  std::vector<glm::dmat4> worldTransforms() const;
  // Every node with a mesh, in depth-first order from the roots.
  std::vector<Instance> instances() const;
  // World-space bounding box of every chart of every instance.
  Bounds worldBounds() const;
  size_t totalSamples() const;
  // "" when indices (chart -> mesh / material, mesh -> charts, node -> parent / children /
  // mesh, roots) are consistent and the hierarchy is a forest, else the first problem.
  std::string structureProblem() const;
};

// A scene of one root node (named after `source`) holding one mesh made of `images`, with the
// default material: what a single-file bake of an OBJ/OFF/PLY produces.
Scene singleMeshScene(std::vector<GeometryImage> images, const std::string& source);

}  // namespace gim
