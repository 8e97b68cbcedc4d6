#include "cli/render.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <string>

#include "cli/args.h"
#include "core/error.h"
#include "format/format.h"
#include "io/io.h"
#include "vk/renderer.h"

using namespace gim;

namespace {

constexpr const char* kRenderUsage =
    "gim render IN -o OUT.png [--width W] [--height H] [--shading lit|normals|flat] [--wireframe] "
    "[--azimuth DEG] [--elevation DEG] [--distance D] [--validate]";

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

vk::Shading parseShading(const std::string& name) {
  if (name == "lit") return vk::Shading::Lit;
  if (name == "normals") return vk::Shading::Normals;
  if (name == "flat") return vk::Shading::Flat;
  throw Error(ErrorKind::InvalidArgument, "option --shading: '" + name + "' is not one of lit, normals, flat");
}

}  // namespace

int runRender(int argc, char** argv) {
  cli::Args args(argc, argv, {"output", "width", "height", "shading", "azimuth", "elevation", "distance"});
  if (args.flag("help")) {
    std::printf("%s\n\n"
                "Renders a geometry image (.gim.exr, drawn straight from its images: a compute pass builds\n"
                "the triangle stream, the vertex shader fetches positions and octant normals) or a mesh\n"
                "(.obj .off .ply .gltf .glb, drawn from vertex buffers) into a PNG, headless, with Vulkan.\n"
                "The camera frames the bounding box.\n"
                "  --width W, --height H  image size in pixels (default 512 x 512)\n"
                "  --shading MODE         lit (default), normals (n * 0.5 + 0.5) or flat (face normals)\n"
                "  --wireframe            draw the triangle edges over the surface\n"
                "  --azimuth DEG          camera angle about +z, from +x towards +y (default %g)\n"
                "  --elevation DEG        camera angle above the xy plane (default %g)\n"
                "  --distance D           camera distance from the box centre (default: fit the box)\n"
                "  --validate             enable the Vulkan validation layer\n",
                kRenderUsage, double(vk::kDefaultAzimuthDeg), double(vk::kDefaultElevationDeg));
    return 0;
  }
  vk::RenderOptions options;
  options.width = args.integer("width", options.width);
  options.height = args.integer("height", options.height);
  options.shading = parseShading(args.str("shading", "lit"));
  options.wireframe = args.flag("wireframe");
  const double azimuth = args.real("azimuth", vk::kDefaultAzimuthDeg);
  const double elevation = args.real("elevation", vk::kDefaultElevationDeg);
  const double distance = args.real("distance", 0.0);
  const bool validate = args.flag("validate");
  const std::string output = args.str("output");
  args.finish(1, 1, kRenderUsage);
  const std::string input = args.positional()[0];
  if (output.empty()) throw Error(ErrorKind::InvalidArgument, "missing -o OUT.png (usage: " + std::string(kRenderUsage) + ")");
  if (!endsWith(lower(output), ".png")) throw Error(ErrorKind::InvalidArgument, output + ": output must be a .png file");
  if (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384)
    throw Error(ErrorKind::InvalidArgument, "image size " + std::to_string(options.width) + "x" +
                                                std::to_string(options.height) + " out of range (1..16384)");
  if (args.has("distance") && !(distance > 0.0))
    throw Error(ErrorKind::InvalidArgument, "option --distance must be positive");

  const bool isImage = endsWith(lower(input), ".exr");
  GeometryImage image;
  RenderMesh mesh;
  std::array<glm::vec3, 2> bounds{};
  if (isImage) {
    image = readGeometryImage(input);
    bounds = {image.position[0], image.position[0]};
    for (const glm::vec3& p : image.position) bounds = {glm::min(bounds[0], p), glm::max(bounds[1], p)};
  } else {
    mesh = readTriangleSoup(input);
    if (mesh.positions.empty() || mesh.indices.empty()) throw Error(ErrorKind::EmptyMesh, input + ": no triangles to render");
    bounds = {mesh.positions[0], mesh.positions[0]};
    for (const glm::vec3& p : mesh.positions) bounds = {glm::min(bounds[0], p), glm::max(bounds[1], p)};
  }

  vk::Renderer renderer(vk::RendererOptions{.validation = validate});
  const vk::Camera camera = vk::frame(bounds, float(azimuth), float(elevation), float(distance));
  const vk::Image rendered = isImage ? renderer.renderGeometryImage(image, camera, options)
                                     : renderer.renderMesh(mesh, camera, options);
  if (validate && renderer.validationMessages() != 0)
    throw Error(ErrorKind::Vulkan, std::to_string(renderer.validationMessages()) + " Vulkan validation messages (see above)");
  vk::writePng(output, rendered);
  std::printf("wrote %s: %dx%d, %s path on %s\n", output.c_str(), rendered.width, rendered.height,
              isImage ? "image-driven" : "conventional", renderer.deviceName().c_str());
  return 0;
}
