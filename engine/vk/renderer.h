#pragma once
// Headless Vulkan renderer for geometry images (paper §3.3 on the GPU) and ordinary meshes.
//
// Image-driven path: a compute pass reads the flags, position and normal images and writes the
// triangle stream, 3 vertex ids per triangle, id = (pixel << kOctantBits) | octant
// (gim_conventions.h), in quad order (row-major over quads, t0 then t1) with degenerate
// triangles (two corners at bit-identical positions) left out: the order of remesh(). The
// octant is the first of its pixel with a bit-identical normal, so each id is remesh()'s
// vertexOctantId of the corner's vertex. A prefix sum (per row, then over rows) keeps the
// order; the same pass writes the VkDrawIndexedIndirectCommand. The stream is the index buffer
// of that draw (vertex reuse as for remesh()'s mesh; on the device the ids are laid out for
// lavapipe's vertex cache, see renderer.cpp idXBits); the vertex shader fetches position and
// octant normal from the images by gl_VertexIndex; there are no vertex buffers.
// Conventional path: a RenderMesh from vertex and index buffers, same pipeline state and
// fragment shader.
//
// Output: RGBA8 UNORM, no sRGB encoding (bytes = round(255 * shader colour)), rows top to
// bottom, cleared to an opaque background, depth D32. All failures throw gim::Error(Vulkan)
// (no driver or device, failed calls), gim::Error(InvalidArgument) (bad input sizes).
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gimage/gimage.h"

namespace gim::vk {

struct Camera {
  glm::vec3 eye{0.0f, -3.0f, 1.0f};
  glm::vec3 target{0.0f};
  glm::vec3 up{0.0f, 0.0f, 1.0f};
  float fovYDeg = 35.0f;
  float zNear = 0.01f, zFar = 100.0f;
};

inline constexpr float kDefaultAzimuthDeg = -60.0f;
inline constexpr float kDefaultElevationDeg = 35.0f;

// Looks at the centre of `bounds` from azimuth (about +z, from +x towards +y) and elevation
// (above the xy plane) in degrees; `distance` <= 0 fits the bounding sphere in the view.
Camera frame(const std::array<glm::vec3, 2>& bounds, float azimuthDeg = kDefaultAzimuthDeg,
             float elevationDeg = kDefaultElevationDeg, float distance = 0.0f);

enum class Shading { Lit, Normals, Flat };

struct RenderOptions {
  int width = 512, height = 512;
  Shading shading = Shading::Lit;
  bool wireframe = false;  // edges drawn over the surface (needs fillModeNonSolid)
  glm::vec3 background{1.0f, 1.0f, 1.0f};
};

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4, row-major from the top
};

struct RendererOptions {
  bool validation = false;  // Khronos validation layer; messages are counted (validationMessages)
  bool preferDiscrete = true;
};

class Renderer {
public:
  explicit Renderer(const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  Image renderGeometryImage(const GeometryImage& image, const Camera& camera, const RenderOptions& options);
  Image renderMesh(const RenderMesh& mesh, const Camera& camera, const RenderOptions& options);

  // Runs only the compute pass and reads the stream back: 3 ids per kept triangle, in the order
  // documented above. Throws gim::Error(Resource) where the largest id exceeds the device's
  // index range (not on lavapipe or any device with fullDrawIndexUint32).
  std::vector<uint32_t> triangleStream(const GeometryImage& image);

  // For benchmarks: draws `image` image-driven and `mesh` conventionally, `frames` frames each,
  // alternating frame by frame (image-driven first) so that load from other processes hits
  // both paths alike. Per frame: the GPU time of the draw calls (timestamp queries around
  // them) and the wall time of the whole frame (recording, one submit of a render pass, waited
  // for). A CPU device such as lavapipe may rasterize after the second timestamp, so the wall
  // time is the one to compare there. The stream is computed once before the frames;
  // streamGpuMs is that compute pass.
  struct PathTimes {
    std::vector<double> gpuMs, wallMs;
  };
  struct DrawTimes {
    PathTimes image, mesh;
    double streamGpuMs = 0.0;
  };
  DrawTimes drawTimes(const GeometryImage& image, const RenderMesh& mesh, const Camera& camera,
                      const RenderOptions& options, int frames);

  std::string deviceName() const;
  uint32_t validationMessages() const;  // warnings and errors so far (0 without validation)

  struct Impl;

private:
  std::unique_ptr<Impl> impl_;
};

struct ImageDiff {
  int maxAbsDiff = 0;  // over all RGBA channels
  double psnr = 0.0;   // dB over RGB; +infinity for identical images
};
// Throws gim::Error(InvalidArgument) when the sizes differ.
ImageDiff compareImages(const Image& a, const Image& b);

// PNG through OpenImageIO, written atomically (temporary file, then rename). Throws gim::Error(Io).
void writePng(const std::string& path, const Image& image);
Image readPng(const std::string& path);

}  // namespace gim::vk
