#pragma once
// Headless Vulkan renderer for geometry images (paper §3.3 on the GPU) and ordinary meshes.
//
// Upload once, draw many: uploadChart() puts a geometry image (and its base colour image) on
// the device and builds its triangle stream there, once; uploadMesh() does the same for a
// conventional mesh; render() draws a list of (handle, model matrix, base colour factor) in
// one frame. renderScene() does all three for a gim::Scene. The older one-call functions
// (renderGeometryImage, renderMesh, triangleStream, drawTimes) upload, draw and release.
//
// Image-driven path (sample layouts: RendererOptions::compact, shaders/gim_bindings.glsl): a
// compute pass reads the chart's flags, positions and normals and writes the
// triangle stream, 3 vertex ids per triangle, id = (pixel << kOctantBits) | octant
// (gim_conventions.h), in quad order (row-major over quads, t0 then t1) with degenerate
// triangles (two corners at bit-identical positions) left out: the order of remesh(). The
// octant is the first of its pixel with a bit-identical normal, so each id is remesh()'s
// vertexOctantId of the corner's vertex. A prefix sum (per row, then over rows) keeps the
// order; the same pass writes the VkDrawIndexedIndirectCommand. The stream is the index buffer
// of that draw (vertex reuse as for remesh()'s mesh; on the device the ids are laid out for
// lavapipe's vertex cache, see uploads.cpp idXBits); the vertex shader fetches position and
// octant normal from the images by gl_VertexIndex; there are no vertex buffers.
// Conventional path: a RenderMesh from vertex and index buffers, same pipeline state and
// fragment shader.
//
// Per draw: world = model * p, normals by the inverse transpose of model's upper 3x3. There is
// no face culling and shading is two-sided, so mirrored instances (det < 0) look right without
// a winding flip. Colour (lit and flat shading) = baseColorFactor * base colour image * light;
// the base colour image of a chart covers its domain [0,1]^2 with texel centres at
// i / (size - 1) (gimage/scene.h Rgba8Image): pixel (x, y) of an n x n chart reads it at
// (x, y) / (n - 1); a mesh texture is read at RenderMesh::texcoords (0 and 1 at the image's
// edges). Both: row 0 at v = 0, linear filter, clamp to edge, bytes taken as UNORM.
//
// Level of detail (docs/lod.md, engine/lod/lod.h): a chart uploaded with a LodChain has all its
// levels on the device (one atlas per image kind, gim_conventions.h lodAtlasX/Y) with its tile
// bounds and lodTopology(). Drawn with RenderOptions::lod.enabled, each such draw gets, every
// frame and on the GPU, one level per tile (selectLodLevels' policy in shaders/lod_select.comp,
// or the levels the draw gives) and its crack-free triangle stream (lodStream's, bit for bit:
// same corners, same order), built by compute passes before the render pass (shaders/lod.glsl)
// into buffers of the draw's own (each instance selects for its own model matrix; the buffers
// are kept and reused while the draw list keeps its shape), then one indexed indirect draw.
// Nothing is selected on the CPU. Charts without a chain are drawn in full.
//
// Output: RGBA8 UNORM, no sRGB encoding (bytes = round(255 * shader colour)), rows top to
// bottom, cleared to an opaque background, depth D32. All failures throw gim::Error(Vulkan)
// (no driver or device, failed calls), gim::Error(InvalidArgument) (bad input sizes, unknown
// handles, non-finite camera, matrices or positions).
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include <glm/glm.hpp>

#include "gimage/gimage.h"
#include "gimage/scene.h"
#include "lod/lod.h"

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

// The world's up axis for framing: Z (OBJ/OFF/PLY, gim's own scenes) or Y (glTF), or X.
enum class UpAxis { X = 0, Y = 1, Z = 2 };
// Scene::upAxis as an UpAxis (0, 1, 2; anything else is refused with InvalidArgument).
UpAxis upAxisOf(const Scene& scene);

// Looks at the centre of `bounds` from azimuth and elevation in degrees; `distance` <= 0 fits
// the bounding sphere in the view. Elevation is above the plane normal to `up`; azimuth turns
// about `up` in the right-handed frame (e1, e2, up): Z: (+x, +y), Y: (+x, -z) (a y-up scene
// turned z-up by +90 degrees about x frames as that z-up scene does), X: (+y, +z).
// Looking along `up` (|elevation| near 90), the view's up is e2. Throws
// gim::Error(InvalidArgument) for bounds or angles that are not finite or a box too large to
// frame in floats.
Camera frame(const Bounds& bounds, float azimuthDeg = kDefaultAzimuthDeg, float elevationDeg = kDefaultElevationDeg,
             float distance = 0.0f, UpAxis up = UpAxis::Z);

// "" when the camera can be rendered (finite; eye != target; up not along the view; field of
// view in (0, 180); 0 < zNear < zFar), else the problem in a few words.
std::string cameraProblem(const Camera& camera);

enum class Shading { Lit, Normals, Flat };

// Level of detail of the charts that have a chain.
struct LodOptions {
  bool enabled = false;
  float pixelError = 1.0f;  // the selection's threshold in pixels (finite, > 0)
};

struct RenderOptions {
  int width = 512, height = 512;
  Shading shading = Shading::Lit;
  bool wireframe = false;  // edges drawn over the surface (needs fillModeNonSolid)
  glm::vec3 background{1.0f, 1.0f, 1.0f};
  LodOptions lod{};
};

// The selection inputs of a draw with `model` (lod.h LodView), as the GPU takes them: the
// camera's eye and zNear, projScale = 1 / tan(fovY / 2), viewportHeight = options.height,
// options.lod.pixelError. selectLodLevels(chain, lodView(...)) is the GPU's selection.
LodView lodView(const Camera& camera, const RenderOptions& options, const glm::mat4& model);

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4, row-major from the top
};

struct RendererOptions {
  bool validation = false;  // Khronos validation layer; messages are counted (validationMessages)
  bool preferDiscrete = true;
  // Workgroups per tile of the per-quad LOD passes; 0: one on a CPU device (lavapipe), else
  // about 4096 level-0 quads each. Any value gives the same stream (tests cover several).
  uint32_t lodWorkgroupsPerTile = 0;
  // The compact sample layout on the device (ChartDeviceBytes): per sample one sample word
  // (gim_packing.h: a 3-bit index per octant into the sample's distinct normals, the flags byte)
  // and the base of its normals in a per-chart table of octahedral 2x16 codes; positions 16 bits
  // per axis in the chart's box where that stays within 1e-5 of its diagonal and keeps distinct
  // float32 positions distinct (a position whose nearest words another took takes free
  // neighbouring ones), else float32. false: float32 positions, 8 float32 octant normals
  // and the flags per sample (148 bytes). The same streams either way; renders within a few ULPs
  // of a normal (octahedral codes, max about 0.003 deg) and 8e-6 of the diagonal.
  bool compact = true;
};

// What a chart's samples take on the device (the stream's buffers, the same for both layouts,
// and the base colour image are not counted).
struct ChartDeviceBytes {
  size_t positions = 0;  // the position image
  size_t normals = 0;    // the octant normal image (float32 layout; compact: its 1x1 placeholder)
  size_t samples = 0;    // the flags image (float32) or the sample word + normal base image (compact)
  size_t table = 0;      // the chart table buffer: layout and box, the normal codes (compact)
  size_t texels = 0;     // atlas texels (with a LOD chain, some are covered by no level)
  size_t levelSamples = 0;  // samples of all levels
  bool compact = false, quantized = false;  // the layout; positions in 16 bits
  size_t movedPositions = 0;  // quantized: positions that took neighbouring words to stay distinct
  size_t total() const { return positions + normals + samples + table; }
  double perSample() const { return levelSamples ? double(total()) / double(levelSamples) : 0.0; }
};

// Handles of uploaded charts and meshes; valid until released or the renderer is destroyed.
struct ChartHandle {
  uint32_t id = 0;
  bool operator==(const ChartHandle&) const = default;
};
struct MeshHandle {
  uint32_t id = 0;
  bool operator==(const MeshHandle&) const = default;
};

// The base colour of the one-call functions (renderGeometryImage, renderMesh without texture,
// drawTimes): a light warm grey.
inline constexpr glm::vec4 kDefaultBaseColor{0.80f, 0.78f, 0.74f, 1.0f};

// One draw of a frame: an uploaded chart (image-driven) or mesh (conventional).
struct Draw {
  Draw() = default;
  Draw(std::variant<ChartHandle, MeshHandle> what_, const glm::mat4& model_ = glm::mat4(1.0f),
       const glm::vec4& baseColorFactor_ = glm::vec4(1.0f), std::vector<uint8_t> lodLevels_ = {})
      : what(what_), model(model_), baseColorFactor(baseColorFactor_), lodLevels(std::move(lodLevels_)) {}
  std::variant<ChartHandle, MeshHandle> what;
  glm::mat4 model{1.0f};             // finite, affine (last row 0 0 0 1), invertible
  glm::vec4 baseColorFactor{1.0f};   // rgb multiplies the base colour image; alpha unused
  // With RenderOptions::lod.enabled, a chart with a chain: the level of every tile (tiles^2,
  // row-major, each < its level count) instead of the GPU's selection; empty: the GPU selects.
  std::vector<uint8_t> lodLevels;
};

// What the last render() drew. GPU times come from timestamps (0 where the device has none);
// a CPU device such as lavapipe may rasterize after the second timestamp, so compare wallMs.
struct FrameStats {
  uint64_t triangles = 0;               // drawn (the fills; LOD draws: their indirect commands read back)
  size_t lodDraws = 0;                  // draws that went through the LOD passes
  std::vector<uint32_t> tilesPerLevel;  // over the LOD draws: tiles drawn at level 0, 1, ...
  double selectGpuMs = 0.0;             // the LOD passes of the frame
  double drawGpuMs = 0.0;               // the render pass's draws
  double wallMs = 0.0;                  // render(): recording, submit, wait, read-back
};

// How a mesh texture is read between texels and outside [0, 1] (a glTF sampler's filters and
// wrap modes). Chart attribute images are always linear and clamped to their edges.
enum class TextureWrap : uint8_t { ClampToEdge, Repeat, MirroredRepeat };
struct TextureSampling {
  TextureWrap wrapU = TextureWrap::ClampToEdge, wrapV = TextureWrap::ClampToEdge;
  bool nearest = false;  // nearest texel, else bilinear
};

class Renderer {
public:
  explicit Renderer(const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Uploads `image` (and `baseColor`, nullable: none = white) and builds its triangle stream.
  // Throws gim::Error(InvalidArgument) for a malformed image (sizes, a non-finite position) or
  // base colour image, gim::Error(Resource) where the largest vertex id exceeds the device's
  // index range (not on lavapipe or any device with fullDrawIndexUint32).
  // With `lod` (non-empty, nullable), its levels, bounds and topology go along (lodProblem must be
  // "", else InvalidArgument).
  ChartHandle uploadChart(const GeometryImage& image, const Rgba8Image* baseColor = nullptr, const LodChain* lod = nullptr);
  // Uploads `mesh` (and `texture`, nullable, sampled at mesh.texcoords, which it then needs, as
  // `sampling` says).
  MeshHandle uploadMesh(const RenderMesh& mesh, const Rgba8Image* texture = nullptr, const TextureSampling& sampling = {});
  // Frees the device resources; an unknown handle throws gim::Error(InvalidArgument).
  void release(ChartHandle chart);
  void release(MeshHandle mesh);
  // Uploaded and not released.
  size_t chartCount() const;
  size_t meshCount() const;

  // One frame of `draws` in order (all fills, then all wireframe overlays when asked).
  Image render(std::span<const Draw> draws, const Camera& camera, const RenderOptions& options);
  // Of the last render().
  FrameStats lastFrameStats() const;

  // The LOD stream `draw` (a chart with a chain) would draw in a frame of `camera` and `options`
  // (lod taken as enabled), read back as lodStream()'s corners, and the tile levels it used.
  // A chart without a chain is refused with InvalidArgument.
  std::vector<LodCorner> lodStream(const Draw& draw, const Camera& camera, const RenderOptions& options,
                                   std::vector<uint8_t>* tileLevels = nullptr);
  // Levels of the chart's chain (1 without one).
  uint32_t lodLevelCount(ChartHandle chart) const;
  // The device bytes of the chart's samples.
  ChartDeviceBytes deviceBytes(ChartHandle chart) const;

  // One call each: upload, render with kDefaultBaseColor (factor 1 when `texture` is given),
  // release.
  Image renderGeometryImage(const GeometryImage& image, const Camera& camera, const RenderOptions& options);
  Image renderMesh(const RenderMesh& mesh, const Camera& camera, const RenderOptions& options);
  Image renderMesh(const RenderMesh& mesh, const Rgba8Image* texture, const Camera& camera, const RenderOptions& options);

  // The triangle stream read back: 3 ids per kept triangle, in the order documented above.
  std::vector<uint32_t> triangleStream(const GeometryImage& image);
  std::vector<uint32_t> triangleStream(ChartHandle chart);
  // Triangles the chart's stream holds (its indirect command's indexCount / 3).
  uint32_t triangleCount(ChartHandle chart);

  // For benchmarks: draws `image` image-driven and `mesh` conventionally, `frames` frames each,
  // alternating frame by frame (image-driven first) so that load from other processes hits
  // both paths alike. Per frame: the GPU time of the draw calls (timestamp queries around
  // them) and the wall time of the whole frame (recording, one submit of a render pass, waited
  // for). A CPU device such as lavapipe may rasterize after the second timestamp, so the wall
  // time is the one to compare there. The stream is computed once before the frames;
  // streamGpuMs is that compute pass. `primitives`: input-assembly primitives per frame
  // (pipeline statistics query), the triangles each path drew; empty where the device lacks
  // pipelineStatisticsQuery.
  struct PathTimes {
    std::vector<double> gpuMs, wallMs;
    std::vector<uint64_t> primitives;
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

// The charts of a scene on the device and the draw list of its instances: one Draw per
// instance x chart of its mesh, model = the instance's world matrix, factor = the chart's
// material's baseColorFactor, base colour image = Chart::baseColor (none when empty), LOD chain
// = Chart::lod (none when empty). Uploads
// each chart once, however many instances use it; releases the charts when destroyed.
// Throws gim::Error(InvalidArgument) for a scene whose Scene::structureProblem() is not "".
class SceneUpload {
public:
  SceneUpload(Renderer& renderer, const Scene& scene);
  ~SceneUpload();
  SceneUpload(const SceneUpload&) = delete;
  SceneUpload& operator=(const SceneUpload&) = delete;
  std::span<const Draw> draws() const { return draws_; }

private:
  Renderer& renderer_;
  std::vector<ChartHandle> charts_;
  std::vector<Draw> draws_;
};

// SceneUpload, one render(), release.
Image renderScene(Renderer& renderer, const Scene& scene, const Camera& camera, const RenderOptions& options);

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
