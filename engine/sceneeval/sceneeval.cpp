#include "sceneeval/sceneeval.h"

#include <cmath>
#include <limits>

#include "attrib/attrib.h"
#include "core/error.h"
#include "eval/bvh.h"
#include "remesh/remesh.h"

namespace gim {

glm::dvec4 ColoredSurface::colorAt(uint32_t t, const Vec3& b) const {
  glm::dvec4 c = b[0] * glm::dvec4(colors[3 * t]) + b[1] * glm::dvec4(colors[3 * t + 1]) + b[2] * glm::dvec4(colors[3 * t + 2]);
  if (texture[t] >= 0) {
    const Vec2 uv = b[0] * Vec2(texcoords[3 * t]) + b[1] * Vec2(texcoords[3 * t + 1]) + b[2] * Vec2(texcoords[3 * t + 2]);
    const size_t k = size_t(texture[t]);
    c *= sampleTexture(textures[k], transformTexcoord(refs[k], uv));
  }
  return c * glm::dvec4(factor[t]);
}

ColoredSurface coloredSurface(const InputScene& scene) {
  ColoredSurface s;
  s.textures = scene.textures;
  s.refs.resize(s.textures.size());
  // A texture's transform belongs to the material that references it: give every (material,
  // texture) pair its own slot when the transforms differ.
  std::vector<int> slotOfMaterial(scene.materials.size(), -1);
  for (size_t m = 0; m < scene.materials.size(); ++m) {
    const TextureRef& ref = scene.materials[m].baseColorTexture;
    if (ref.texture < 0 || size_t(ref.texture) >= scene.textures.size() || scene.textures[size_t(ref.texture)].image.empty()) continue;
    slotOfMaterial[m] = int(s.textures.size());
    s.textures.push_back(scene.textures[size_t(ref.texture)]);
    s.refs.push_back(ref);
  }
  const std::vector<glm::dmat4> world = scene.worldTransforms();
  for (size_t n = 0; n < scene.nodes.size(); ++n) {
    const int mesh = scene.nodes[n].mesh;
    if (mesh < 0 || size_t(mesh) >= scene.meshes.size()) continue;
    for (const InputPrimitive& p : scene.meshes[size_t(mesh)].primitives) {
      const bool known = p.material >= 0 && size_t(p.material) < scene.materials.size();
      const glm::vec4 factor = known ? scene.materials[size_t(p.material)].factors.baseColorFactor : glm::vec4(1.0f);
      const int slot = known && !p.texcoords.empty() ? slotOfMaterial[size_t(p.material)] : -1;
      for (const Triangle& t : p.triangles) {
        for (uint32_t i : t) {
          s.corners.push_back(Vec3(world[n] * glm::dvec4(p.points[i], 1.0)));
          s.texcoords.push_back(p.texcoords.empty() ? glm::vec2(0) : p.texcoords[i]);
          s.colors.push_back(p.colors.empty() ? glm::vec4(1) : p.colors[i]);
        }
        s.texture.push_back(slot);
        s.factor.push_back(factor);
      }
    }
  }
  return s;
}

ColoredSurface coloredSurface(const Scene& scene) {
  ColoredSurface s;
  std::vector<RemeshResult> charts;
  std::vector<int> slot(scene.charts.size(), -1);
  for (size_t c = 0; c < scene.charts.size(); ++c) {
    charts.push_back(remesh(scene.charts[c].image));
    const Rgba8Image& img = scene.charts[c].baseColor;
    if (img.empty()) continue;
    InputTexture tex;
    tex.image = img;
    tex.wrapS = tex.wrapT = kWrapClamp;
    tex.magFilter = kFilterLinear;
    slot[c] = int(s.textures.size());
    s.textures.push_back(std::move(tex));
    s.refs.emplace_back();
  }
  for (const Instance& inst : scene.instances()) {
    if (inst.mesh >= scene.meshes.size()) continue;
    const bool flip = glm::determinant(glm::dmat3(inst.world)) < 0;
    for (uint32_t c : scene.meshes[inst.mesh].charts) {
      if (c >= scene.charts.size()) continue;
      const Chart& chart = scene.charts[c];
      const RemeshResult& r = charts[c];
      const uint32_t cw = uint32_t(chart.image.width), ch = uint32_t(chart.image.height);
      const Rgba8Image& img = chart.baseColor;
      const glm::vec4 factor = chart.material < scene.materials.size() ? scene.materials[chart.material].baseColorFactor : glm::vec4(1);
      for (size_t t = 0; t + 2 < r.mesh.indices.size(); t += 3) {
        for (int k = 0; k < 3; ++k) {
          const uint32_t v = r.mesh.indices[t + size_t(flip && k ? 3 - k : k)];
          s.corners.push_back(Vec3(inst.world * glm::dvec4(glm::dvec3(r.mesh.positions[v]), 1.0)));
          const uint32_t pixel = r.vertexOctantId[v] >> 3;
          const double gs = double(pixel % cw) / double(cw - 1), gt = double(pixel / cw) / double(ch - 1);
          // The attribute image's texel centres at i / (w - 1) of the domain, glTF's at (i + 0.5) / w.
          s.texcoords.push_back(img.empty() ? glm::vec2(0)
                                            : glm::vec2((gs * (img.width - 1) + 0.5) / img.width,
                                                        (gt * (img.height - 1) + 0.5) / img.height));
          s.colors.emplace_back(1.0f);
        }
        s.texture.push_back(slot[c]);
        s.factor.push_back(factor);
      }
    }
  }
  return s;
}

namespace {

// splitmix64, as eval's sampler: the same samples with every compiler.
struct Rng {
  uint64_t state;
  double uniform() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return double((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }
};

glm::dvec3 srgbBytes(const glm::dvec4& linear) {
  return {double(linearToSrgb(linear.r)), double(linearToSrgb(linear.g)), double(linearToSrgb(linear.b))};
}

// Barycentric weights of p (on or near triangle abc).
Vec3 barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 v0 = b - a, v1 = c - a, v2 = p - a;
  const double d00 = glm::dot(v0, v0), d01 = glm::dot(v0, v1), d11 = glm::dot(v1, v1);
  const double d20 = glm::dot(v2, v0), d21 = glm::dot(v2, v1);
  const double den = d00 * d11 - d01 * d01;
  if (!(std::abs(den) > 0)) return Vec3(1, 0, 0);
  const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
  return glm::clamp(Vec3(1 - v - w, v, w), 0.0, 1.0) / std::max(1e-300, glm::clamp(1 - v - w, 0.0, 1.0) + glm::clamp(v, 0.0, 1.0) + glm::clamp(w, 0.0, 1.0));
}

}  // namespace

ColorEval evaluateColor(const ColoredSurface& original, const ColoredSurface& recon, size_t samples) {
  auto area = [](const ColoredSurface& s, size_t t) {
    return 0.5 * glm::length(glm::cross(s.corners[3 * t + 1] - s.corners[3 * t], s.corners[3 * t + 2] - s.corners[3 * t]));
  };
  std::vector<double> cumulative(original.triangles());
  double total = 0;
  for (size_t t = 0; t < original.triangles(); ++t) cumulative[t] = total += area(original, t);
  if (!(total > 0)) throw Error(ErrorKind::EmptyMesh, "colour evaluation: the original has no surface");
  std::vector<eval::Box> boxes(recon.triangles());
  bool any = false;
  for (size_t t = 0; t < recon.triangles(); ++t) {
    for (int k = 0; k < 3; ++k) boxes[t].grow(recon.corners[3 * t + size_t(k)]);
    any |= area(recon, t) > 0;
  }
  if (!any) throw Error(ErrorKind::EmptyMesh, "colour evaluation: the reconstruction has no surface");
  const eval::Bvh bvh(boxes);
  Rng rng{0x636f6c6f7572ull};
  double sum = 0;
  uint32_t hint = kInvalid;
  size_t t = 0;
  for (size_t i = 0; i < samples; ++i) {
    const double r = (double(i) + rng.uniform()) / double(samples) * total;
    while (t + 1 < cumulative.size() && cumulative[t] < r) ++t;
    const double root = std::sqrt(rng.uniform()), v = rng.uniform();
    const Vec3 bary(1 - root, root * (1 - v), root * v);
    const Vec3 p = bary[0] * original.corners[3 * t] + bary[1] * original.corners[3 * t + 1] + bary[2] * original.corners[3 * t + 2];
    const eval::Nearest near = bvh.nearest(
        p,
        [&](uint32_t q) {
          return eval::pointTriangleDistance2(p, recon.corners[3 * size_t(q)], recon.corners[3 * size_t(q) + 1],
                                              recon.corners[3 * size_t(q) + 2]);
        },
        hint);
    hint = near.primitive;
    const size_t q = near.primitive;
    Vec3 closest;
    eval::pointTriangleDistance2(p, recon.corners[3 * q], recon.corners[3 * q + 1], recon.corners[3 * q + 2], &closest);
    const Vec3 qb = barycentric(closest, recon.corners[3 * q], recon.corners[3 * q + 1], recon.corners[3 * q + 2]);
    const glm::dvec3 d = srgbBytes(original.colorAt(uint32_t(t), bary)) - srgbBytes(recon.colorAt(uint32_t(q), qb));
    sum += glm::dot(d, d) / 3.0;
  }
  ColorEval e;
  e.samples = samples;
  e.rms = std::sqrt(sum / double(std::max<size_t>(samples, 1)));
  e.psnr = e.rms > 0 ? 20.0 * std::log10(255.0 / e.rms) : std::numeric_limits<double>::infinity();
  return e;
}

}  // namespace gim
