#include "cli/render.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "attrib/attrib.h"
#include "cli/args.h"
#include "cli/common.h"
#include "core/error.h"
#include "format/format.h"
#include "io/input_scene.h"
#include "io/io.h"
#include "lod/lod.h"
#include "vk/renderer.h"

using namespace gim;

namespace {

constexpr const char* kRenderUsage =
    "gim render IN -o OUT.png [--width W] [--height H] [--shading lit|normals|flat] [--wireframe] "
    "[--azimuth DEG] [--elevation DEG] [--distance D] [--up x|y|z] [--validate] [--lod] [--pixel-error E] "
    "[--triangle-budget T] [--stats] [--frames K]";

constexpr int kDefaultFrames = 9;

// The glTF sampler of a mesh texture as the renderer takes it (its magnification filter for both).
vk::TextureSampling sampling(const InputTexture& t) {
  const auto wrap = [](int mode) {
    return mode == kWrapClamp ? vk::TextureWrap::ClampToEdge
           : mode == kWrapMirror ? vk::TextureWrap::MirroredRepeat
                                 : vk::TextureWrap::Repeat;
  };
  return {wrap(t.wrapS), wrap(t.wrapT), t.magFilter == kFilterNearest};
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

vk::Shading parseShading(const std::string& name) {
  if (name == "lit") return vk::Shading::Lit;
  if (name == "normals") return vk::Shading::Normals;
  if (name == "flat") return vk::Shading::Flat;
  throw Error(ErrorKind::InvalidArgument, "option --shading: '" + name + "' is not one of lit, normals, flat");
}

vk::UpAxis parseUp(const std::string& name) {
  if (name == "x") return vk::UpAxis::X;
  if (name == "y") return vk::UpAxis::Y;
  if (name == "z") return vk::UpAxis::Z;
  throw Error(ErrorKind::InvalidArgument, "option --up: '" + name + "' is not one of x, y, z");
}

double finiteOption(cli::Args& args, const std::string& name, double fallback) {
  const double v = args.real(name, fallback);
  if (!std::isfinite(v)) throw Error(ErrorKind::InvalidArgument, "option --" + name + " must be a finite number");
  return v;
}

// Untextured white surfaces (the default material) would vanish against the white background:
// they are drawn in the renderer's default grey, as a lone geometry image always was.
void greyPlainWhites(Scene& scene) {
  std::vector<uint8_t> textured(scene.materials.size(), 0);
  for (const Chart& chart : scene.charts)
    if (chart.material < textured.size() && !chart.baseColor.empty()) textured[chart.material] = 1;
  for (size_t m = 0; m < scene.materials.size(); ++m)
    if (!textured[m] && scene.materials[m].baseColorFactor == glm::vec4(1.0f)) scene.materials[m].baseColorFactor = vk::kDefaultBaseColor;
}

// What there is to frame, refusing input that would render as an empty picture.
Bounds checkedBounds(const std::string& input, const Bounds& bounds) {
  if (!isValid(bounds)) throw Error(ErrorKind::InvalidArgument, input + ": bounds are not finite: nothing to frame");
  if (bounds[0] == bounds[1])
    throw Error(ErrorKind::InvalidArgument, input + ": every position lies at one point: nothing to render");
  return bounds;
}

Bounds meshBounds(const std::string& input, const RenderMesh& mesh) {
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::vec3& p = mesh.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw Error(ErrorKind::InvalidArgument, input + ": vertex " + std::to_string(i) + " position is not finite");
  }
  return checkedBounds(input, boundsOf(mesh.positions));
}

vk::Camera framed(const std::string& input, const Bounds& bounds, double azimuth, double elevation, double distance,
                  vk::UpAxis up) {
  try {
    return vk::frame(bounds, float(azimuth), float(elevation), float(distance), up);
  } catch (const Error& e) {
    throw Error(e.kind(), input + ": " + e.what());
  }
}

// Triangles the LOD draws of `draws` would draw with pixel error `error` (the GPU's selection and
// stream, computed on the CPU: selectLodLevels, lodStream), plus `fixed` for the rest.
struct BudgetSearch {
  const Scene& scene;
  std::vector<uint32_t> chartOf;  // per draw: the scene chart
  std::vector<LodTopology> topology;  // per chart (empty without a chain)
  const vk::Camera& camera;
  vk::RenderOptions options;
  uint64_t fixed = 0;
  std::span<const vk::Draw> draws;

  uint64_t triangles(float error) {
    options.lod.pixelError = error;
    uint64_t total = fixed;
    for (size_t d = 0; d < draws.size(); ++d) {
      const Chart& chart = scene.charts[chartOf[d]];
      if (chart.lod.empty()) continue;
      const std::vector<uint8_t> levels = selectLodLevels(chart.lod, vk::lodView(camera, options, draws[d].model));
      total += lodStream(chart.image, chart.lod, topology[chartOf[d]], levels).size() / 3;
    }
    return total;
  }
};

// The smallest pixel error (to 0.1%) whose selection draws at most `budget` triangles; the
// largest searched (1e6 pixels) when none does, with a note.
float budgetPixelError(BudgetSearch& search, uint64_t budget) {
  double lo = 1e-4, hi = 1e6;
  if (search.triangles(float(lo)) <= budget) return float(lo);
  if (search.triangles(float(hi)) > budget) {
    std::fprintf(stderr, "note: --triangle-budget %llu cannot be met: the coarsest selection draws %llu triangles\n",
                 static_cast<unsigned long long>(budget), static_cast<unsigned long long>(search.triangles(float(hi))));
    return float(hi);
  }
  while (hi / lo > 1.001) {
    const double mid = std::sqrt(lo * hi);
    (search.triangles(float(mid)) <= budget ? hi : lo) = mid;
  }
  return float(hi);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

int runRender(int argc, char** argv) {
  cli::Args args(argc, argv, {"output", "width", "height", "shading", "azimuth", "elevation", "distance", "up",
                              "pixel-error", "triangle-budget", "frames"});
  if (args.flag("help")) {
    std::printf("%s\n\n"
                "Renders a geometry image or scene (.gim.exr: each chart drawn straight from its images, a\n"
                "compute pass builds the triangle stream, the vertex shader fetches positions and octant\n"
                "normals; every instance with its transform, material colour and base-colour image) or a\n"
                "mesh (.obj .off .ply .gltf .glb, drawn from vertex buffers) into a PNG, headless, with\n"
                "Vulkan. The camera frames the bounding box. Untextured white surfaces are drawn light grey.\n"
                "  --width W, --height H  image size in pixels (default 512 x 512)\n"
                "  --shading MODE         lit (default), normals (n * 0.5 + 0.5) or flat (face normals)\n"
                "  --wireframe            draw the triangle edges over the surface\n"
                "  --azimuth DEG          camera angle about the up axis (default %g; 0 looks from +x, 90 from\n"
                "                         +y for z up, from -z for y up)\n"
                "  --elevation DEG        camera angle above the plane normal to the up axis (default %g)\n"
                "  --distance D           camera distance from the box centre (default: fit the box)\n"
                "  --up x|y|z             the world's up axis (default: the scene's; y for glTF, else z)\n"
                "  --validate             enable the Vulkan validation layer\n"
                "  --lod                  level of detail (.gim.exr baked with --levels): the GPU picks a level\n"
                "                         per tile every frame and draws the crack-free stream\n"
                "  --pixel-error E        LOD: the largest projected error in pixels (default 1)\n"
                "  --triangle-budget T    LOD: the smallest pixel error whose selection draws at most T\n"
                "                         triangles (searched on the CPU with the GPU's own policy and\n"
                "                         stream rules), then drawn by the GPU with that error\n"
                "  --stats                print, as the last line, a JSON object: triangles drawn, ms (median\n"
                "                         wall time of a frame over K frames after one warm-up), levels\n"
                "                         (tiles per level), pixel_error, GPU times of selection and draw\n"
                "  --frames K             frames for --stats (default %d)\n",
                kRenderUsage, double(vk::kDefaultAzimuthDeg), double(vk::kDefaultElevationDeg), kDefaultFrames);
    return 0;
  }
  vk::RenderOptions options;
  options.width = args.integer("width", options.width);
  options.height = args.integer("height", options.height);
  options.shading = parseShading(args.str("shading", "lit"));
  options.wireframe = args.flag("wireframe");
  const double azimuth = finiteOption(args, "azimuth", vk::kDefaultAzimuthDeg);
  const double elevation = finiteOption(args, "elevation", vk::kDefaultElevationDeg);
  const double distance = finiteOption(args, "distance", 0.0);
  const std::string upName = args.str("up", "");
  const bool validate = args.flag("validate");
  const bool lod = args.flag("lod");
  const bool stats = args.flag("stats");
  const double pixelError = finiteOption(args, "pixel-error", 1.0);
  const double budget = finiteOption(args, "triangle-budget", 0.0);
  const int frames = args.integer("frames", kDefaultFrames);
  const std::string output = args.str("output");
  args.finish(1, 1, kRenderUsage);
  const std::string input = args.positional()[0];
  if (output.empty()) throw Error(ErrorKind::InvalidArgument, "missing -o OUT.png (usage: " + std::string(kRenderUsage) + ")");
  if (!cli::endsWith(lower(output), ".png")) throw Error(ErrorKind::InvalidArgument, output + ": output must be a .png file");
  if (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384)
    throw Error(ErrorKind::InvalidArgument, "image size " + std::to_string(options.width) + "x" +
                                                std::to_string(options.height) + " out of range (1..16384)");
  if (args.has("distance") && !(distance > 0.0))
    throw Error(ErrorKind::InvalidArgument, "option --distance must be positive");
  if (!lod && (args.has("pixel-error") || args.has("triangle-budget")))
    throw Error(ErrorKind::InvalidArgument, std::string("option --") + (args.has("pixel-error") ? "pixel-error" : "triangle-budget") +
                                                " needs --lod");
  if (args.has("pixel-error") && args.has("triangle-budget"))
    throw Error(ErrorKind::InvalidArgument, "options --pixel-error and --triangle-budget exclude each other");
  if (!(pixelError > 0.0) || pixelError > 1e6) throw Error(ErrorKind::InvalidArgument, "option --pixel-error must be in (0, 1e6]");
  if (args.has("triangle-budget") && !(budget >= 1.0 && budget <= 1e15 && budget == std::floor(budget)))
    throw Error(ErrorKind::InvalidArgument, "option --triangle-budget must be a whole number of triangles >= 1");
  if (frames < 1 || frames > 10000) throw Error(ErrorKind::InvalidArgument, "option --frames must be in 1..10000");
  if (args.has("frames") && !stats) throw Error(ErrorKind::InvalidArgument, "option --frames needs --stats");
  options.lod.enabled = lod;
  options.lod.pixelError = float(pixelError);
  std::optional<vk::UpAxis> up;
  if (!upName.empty()) up = parseUp(upName);
  cli::checkOutputFolder(output);

  const bool isScene = cli::isGeometryImage(input);
  const std::string inputExt = lower(input);
  const bool isGltf = !isScene && (cli::endsWith(inputExt, ".gltf") || cli::endsWith(inputExt, ".glb"));
  if (lod && !isScene) throw Error(ErrorKind::InvalidArgument, input + ": --lod needs a .gim.exr baked with --levels");
  Scene scene;
  InputScene gltf;
  RenderMesh mesh;
  Bounds bounds{};
  if (isScene) {
    scene = readSceneFile(input);
    if (scene.instances().empty()) throw Error(ErrorKind::InvalidArgument, input + ": no node holds a mesh: nothing to render");
    if (lod && std::none_of(scene.charts.begin(), scene.charts.end(), [](const Chart& c) { return !c.lod.empty(); }))
      throw Error(ErrorKind::InvalidArgument, input + ": has no LOD chain; bake with --levels");
    greyPlainWhites(scene);
    bounds = checkedBounds(input, scene.worldBounds());
    if (!up) up = vk::upAxisOf(scene);
  } else if (isGltf) {
    // A glTF scene as it is: every instance with its transform, material factor and texture.
    gltf = readScene(input);
    bounds = boundsOf({});
    const auto world = gltf.worldTransforms();
    for (size_t n = 0; n < gltf.nodes.size(); ++n) {
      if (gltf.nodes[n].mesh < 0) continue;
      for (const InputPrimitive& p : gltf.meshes[size_t(gltf.nodes[n].mesh)].primitives)
        for (const Vec3& q : p.points) {
          const glm::vec3 w(world[n] * glm::dvec4(q, 1.0));
          bounds = merge(bounds, {w, w});
        }
    }
    if (!isValid(bounds)) throw Error(ErrorKind::EmptyMesh, input + ": no triangles to render");
    bounds = checkedBounds(input, bounds);
    if (!up) up = vk::UpAxis::Y;
  } else {
    mesh = readTriangleSoup(input);
    if (mesh.positions.empty() || mesh.indices.empty()) throw Error(ErrorKind::EmptyMesh, input + ": no triangles to render");
    bounds = meshBounds(input, mesh);
    const std::string ext = lower(input);
    if (!up) up = cli::endsWith(ext, ".gltf") || cli::endsWith(ext, ".glb") ? vk::UpAxis::Y : vk::UpAxis::Z;
  }
  const vk::Camera camera = framed(input, bounds, azimuth, elevation, distance, *up);

  vk::Renderer renderer(vk::RendererOptions{.validation = validate});
  vk::Image rendered;
  std::string what;
  // The frame, drawn once (or, with --stats, once to warm up and `frames` times measured).
  std::vector<double> wallMs;
  vk::FrameStats frameStats;
  const auto draw = [&](std::span<const vk::Draw> draws) {
    rendered = renderer.render(draws, camera, options);
    for (int f = 0; stats && f < frames; ++f) {
      rendered = renderer.render(draws, camera, options);
      wallMs.push_back(renderer.lastFrameStats().wallMs);
    }
    frameStats = renderer.lastFrameStats();
  };
  if (isScene) {
    const vk::SceneUpload upload(renderer, scene);
    size_t triangles = 0;
    for (const vk::Draw& d : upload.draws()) triangles += renderer.triangleCount(std::get<vk::ChartHandle>(d.what));
    if (triangles == 0) throw Error(ErrorKind::InvalidArgument, input + ": every triangle is degenerate: nothing to render");
    if (lod && args.has("triangle-budget")) {
      // SceneUpload's draws: instance by instance, the charts of its mesh in order.
      BudgetSearch search{scene, {}, std::vector<LodTopology>(scene.charts.size()), camera, options, 0, upload.draws()};
      for (const Instance& instance : scene.instances())
        for (uint32_t c : scene.meshes[instance.mesh].charts) search.chartOf.push_back(c);
      for (size_t c = 0; c < scene.charts.size(); ++c)
        if (!scene.charts[c].lod.empty()) search.topology[c] = lodTopology(scene.charts[c].image, scene.charts[c].lod);
      for (size_t d = 0; d < upload.draws().size(); ++d)
        if (scene.charts[search.chartOf[d]].lod.empty())
          search.fixed += renderer.triangleCount(std::get<vk::ChartHandle>(upload.draws()[d].what));
      options.lod.pixelError = budgetPixelError(search, uint64_t(budget));
    }
    draw(upload.draws());
    what = "image-driven path" + std::string(lod ? " with LOD" : "") + ", " + std::to_string(scene.charts.size()) + " chart" +
           (scene.charts.size() == 1 ? "" : "s") + ", " + std::to_string(upload.draws().size()) + " draw" +
           (upload.draws().size() == 1 ? "" : "s");
  } else if (isGltf) {
    std::vector<vk::Draw> draws;
    std::vector<std::vector<vk::MeshHandle>> handles(gltf.meshes.size());
    for (size_t m = 0; m < gltf.meshes.size(); ++m)
      for (const InputPrimitive& p : gltf.meshes[m].primitives) {
        if (p.triangles.empty()) {
          handles[m].emplace_back();
          continue;
        }
        // One vertex per corner: face normals where the file has none.
        const bool known = p.material >= 0 && size_t(p.material) < gltf.materials.size();
        const InputMaterial* mat = known ? &gltf.materials[size_t(p.material)] : nullptr;
        const InputTexture* tex = mat && mat->baseColorTexture.texture >= 0 &&
                                          size_t(mat->baseColorTexture.texture) < gltf.textures.size() &&
                                          !gltf.textures[size_t(mat->baseColorTexture.texture)].image.empty() && !p.texcoords.empty()
                                      ? &gltf.textures[size_t(mat->baseColorTexture.texture)]
                                      : nullptr;
        RenderMesh rm;
        for (const Triangle& t : p.triangles) {
          const Vec3 fn = glm::cross(p.points[t[1]] - p.points[t[0]], p.points[t[2]] - p.points[t[0]]);
          const double len = glm::length(fn);
          for (uint32_t i : t) {
            rm.indices.push_back(uint32_t(rm.positions.size()));
            rm.positions.emplace_back(p.points[i]);
            rm.normals.push_back(!p.normals.empty() && glm::length(p.normals[i]) > 0 ? glm::normalize(p.normals[i])
                                 : len > 0                                         ? glm::vec3(fn / len)
                                                                                    : glm::vec3(0, 0, 1));
            if (tex) rm.texcoords.emplace_back(transformTexcoord(mat->baseColorTexture, Vec2(p.texcoords[i])));
          }
        }
        handles[m].push_back(renderer.uploadMesh(rm, tex ? &tex->image : nullptr, tex ? sampling(*tex) : vk::TextureSampling{}));
      }
    const auto world = gltf.worldTransforms();
    for (size_t n = 0; n < gltf.nodes.size(); ++n) {
      const int m = gltf.nodes[n].mesh;
      if (m < 0) continue;
      const auto& prims = gltf.meshes[size_t(m)].primitives;
      for (size_t k = 0; k < prims.size(); ++k) {
        if (prims[k].triangles.empty()) continue;
        const bool known = prims[k].material >= 0 && size_t(prims[k].material) < gltf.materials.size();
        glm::vec4 factor = known ? gltf.materials[size_t(prims[k].material)].factors.baseColorFactor : glm::vec4(1.0f);
        const bool textured = known && gltf.materials[size_t(prims[k].material)].baseColorTexture.texture >= 0;
        if (!textured && factor == glm::vec4(1.0f)) factor = vk::kDefaultBaseColor;
        draws.push_back(vk::Draw{handles[size_t(m)][k], glm::mat4(world[n]), factor});
      }
    }
    if (draws.empty()) throw Error(ErrorKind::EmptyMesh, input + ": no node holds a mesh: nothing to render");
    draw(draws);
    what = "conventional path, " + std::to_string(draws.size()) + " draw" + (draws.size() == 1 ? "" : "s") +
           " with the file's materials and textures";
  } else {
    const vk::Draw single{renderer.uploadMesh(mesh), glm::mat4(1.0f), vk::kDefaultBaseColor};
    draw({&single, 1});
    what = "conventional path";
  }
  if (validate && renderer.validationMessages() != 0)
    throw Error(ErrorKind::Vulkan, std::to_string(renderer.validationMessages()) + " Vulkan validation messages (see above)");
  vk::writePng(output, rendered);
  std::printf("wrote %s: %dx%d, %s on %s\n", output.c_str(), rendered.width, rendered.height, what.c_str(),
              renderer.deviceName().c_str());
  if (stats) {
    std::string levels = "[";
    for (size_t l = 0; l < frameStats.tilesPerLevel.size(); ++l) levels += (l ? "," : "") + std::to_string(frameStats.tilesPerLevel[l]);
    levels += "]";
    std::printf("{\"triangles\": %llu, \"ms\": %s, \"frames\": %d, \"levels\": %s, \"lod\": %s, \"pixel_error\": %s, "
                "\"select_gpu_ms\": %s, \"draw_gpu_ms\": %s, \"width\": %d, \"height\": %d}\n",
                static_cast<unsigned long long>(frameStats.triangles), cli::fixed(median(wallMs), 3).c_str(), frames,
                levels.c_str(), lod ? "true" : "false", lod ? cli::fixed(options.lod.pixelError, 6).c_str() : "null",
                cli::fixed(frameStats.selectGpuMs, 3).c_str(), cli::fixed(frameStats.drawGpuMs, 3).c_str(), rendered.width,
                rendered.height);
  }
  return 0;
}
