#pragma once
// Colour fidelity of a scene reconstruction: both sides in world space, every instance, each as
// a surface that knows its base colour at any point (texture at interpolated TEXCOORD_0 with its
// sampler and transform, times COLOR_0, times the material's factor).
//
// Colour PSNR: `samples` area-uniform (stratified, fixed seed) points on the original, each
// point's colour against the reconstruction's colour at its closest point; both as sRGB bytes,
// RGB; PSNR = 20 log10(255 / rms). A reconstruction's crease-side error shows up here as it
// does for the geometry, so it is the measure of "base colour in the right place".
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "gimage/scene.h"
#include "io/input_scene.h"

namespace gim {

struct ColoredSurface {
  std::vector<Vec3> corners;          // 3 per triangle, world space
  std::vector<glm::vec2> texcoords;   // 3 per triangle (zeros where the triangle has no texture)
  std::vector<glm::vec4> colors;      // 3 per triangle, linear RGBA (COLOR_0; ones where none)
  std::vector<int32_t> texture;       // per triangle: index into textures, -1 for none
  std::vector<glm::vec4> factor;      // per triangle: the material's baseColorFactor
  std::vector<InputTexture> textures;
  std::vector<TextureRef> refs;       // per texture: its transform

  size_t triangles() const { return corners.size() / 3; }
  // Linear RGBA at barycentric `bary` of triangle t.
  glm::dvec4 colorAt(uint32_t t, const Vec3& bary) const;
};

// Every instance of every triangle primitive of the input (materials, textures as read).
ColoredSurface coloredSurface(const InputScene& scene);
// Every instance of every chart of a baked scene: remeshed charts, TEXCOORD_0 on the chart's
// grid into its base-colour attribute image (as the .glb export maps it), material factors.
ColoredSurface coloredSurface(const Scene& scene);

struct ColorEval {
  double psnr = 0;       // dB over RGB bytes; +inf for identical colours
  double rms = 0;        // RMS byte difference
  size_t samples = 0;
};

// Throws gim::Error(EmptyMesh) when either side has no triangle of non-zero area.
ColorEval evaluateColor(const ColoredSurface& original, const ColoredSurface& reconstruction, size_t samples = 200000);

}  // namespace gim
