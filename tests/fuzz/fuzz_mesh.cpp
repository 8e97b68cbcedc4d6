// libFuzzer harness for one mesh reader (GIM_FUZZ_EXT: ".obj", ".off", ".ply", ".gltf" or ".glb").
// The input goes through the internal parser on bytes (fast, no file), then, as a file in a
// private folder, through every public path-based reader: readMesh (welding, validation, the
// relabelled messages), readTriangleSoup and readScene (glTF: the scene graph, materials and
// decoded images). For .gltf, external buffers and images resolve inside that folder, which
// holds a few files the seeds refer to (buffer.bin, image.png).
#include <filesystem>
#include <string>

#include "fuzz_common.h"
#include "io/input_scene.h"
#include "io/io.h"
#include "io/soup.h"

#ifndef GIM_FUZZ_EXT
#error "GIM_FUZZ_EXT must name the extension"
#endif

namespace {

void setUp() {
  static bool done = false;
  if (done) return;
  done = true;
  // A triangle's positions and indices (what the .gltf seeds reference) and a 1x1 PNG.
  const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint16_t indices[4] = {0, 1, 2, 0};
  std::string buffer(reinterpret_cast<const char*>(positions), sizeof positions);
  buffer.append(reinterpret_cast<const char*>(indices), sizeof indices);
  gim::fuzz::writeInput("buffer.bin", reinterpret_cast<const uint8_t*>(buffer.data()), buffer.size());
  static const uint8_t png[] = {0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48,
                                0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x06, 0x00, 0x00,
                                0x00, 0x1f, 0x15, 0xc4, 0x89, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x44, 0x41, 0x54, 0x78,
                                0x9c, 0x63, 0xf8, 0xdf, 0xc0, 0xf0, 0x1f, 0x00, 0x06, 0x80, 0x02, 0x7f, 0x10, 0x4c,
                                0x1b, 0xe1, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
  gim::fuzz::writeInput("image.png", png, sizeof png);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  setUp();
  using gim::fuzz::expectOnlyGimErrors;
  const std::string ext = GIM_FUZZ_EXT;
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const std::string folder = gim::fuzz::tempFolder().string();
  const std::string source = "input" + ext;
  if (ext == ".obj") expectOnlyGimErrors([&] { gim::io::parseObj(source, bytes); });
  if (ext == ".off") expectOnlyGimErrors([&] { gim::io::parseOff(source, bytes); });
  if (ext == ".ply") expectOnlyGimErrors([&] { gim::io::parsePly(source, bytes); });
  if (ext == ".gltf" || ext == ".glb") {
    expectOnlyGimErrors([&] { gim::io::parseGltf(source, bytes, ext == ".glb", folder); });
    expectOnlyGimErrors([&] { gim::io::parseGltfScene(source, bytes, ext == ".glb", folder, -1, true); });
  }
  const std::string path = gim::fuzz::writeInput(source, data, size);
  expectOnlyGimErrors([&] { gim::readMesh(path); });
  expectOnlyGimErrors([&] { gim::readMesh(path, gim::ReadOptions{false}); });
  expectOnlyGimErrors([&] { gim::readTriangleSoup(path); });
  expectOnlyGimErrors([&] { gim::readScene(path); });
  return 0;
}
