// Writes the generated part of the seed corpora: `fuzz_seeds OUT` fills OUT/<harness>/ with
// small valid files of every kind the harnesses read, written by gim's own writers where it has
// one (GLB, OBJ, .gim.exr) and by hand otherwise (OFF, PLY in its three encodings, .gltf with a
// data: URI and with external files, edge lists). tests/fuzz/run.sh adds scenes/*.obj and the
// regression inputs.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "core/error.h"
#include "format/format.h"
#include "gimage/scene.h"
#include "io/glb.h"
#include "io/io.h"

namespace fs = std::filesystem;
using namespace gim;

namespace {

fs::path out;

void put(const std::string& harness, const std::string& name, const std::string& bytes) {
  fs::create_directories(out / harness);
  std::ofstream(out / harness / name, std::ios::binary) << bytes;
}

template <class T>
void append(std::string& s, T v, bool big) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

// A square pyramid: a quad base and four triangles (a pentagon variant exercises ear clipping).
const float kPyramid[5][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, 1}};
const std::vector<std::vector<uint32_t>> kPyramidFaces = {{0, 3, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};

std::string ply(const std::string& format) {
  const bool binary = format != "ascii", big = format == "binary_big_endian";
  std::string s = "ply\nformat " + format + " 1.0\ncomment seed\nelement vertex 5\nproperty float x\nproperty float y\n"
                  "property double z\nproperty uchar red\nelement face 5\nproperty list uchar int vertex_indices\n"
                  "property ushort tag\nelement extra 1\nproperty list uchar float values\nend_header\n";
  for (const auto& p : kPyramid) {
    if (binary) {
      append(s, p[0], big);
      append(s, p[1], big);
      append(s, double(p[2]), big);
      append(s, uint8_t(7), big);
    } else {
      s += std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + " 7\n";
    }
  }
  for (const auto& f : kPyramidFaces) {
    if (binary) {
      append(s, uint8_t(f.size()), big);
      for (uint32_t i : f) append(s, int32_t(i), big);
      append(s, uint16_t(9), big);
    } else {
      s += std::to_string(f.size());
      for (uint32_t i : f) s += " " + std::to_string(i);
      s += " 9\n";
    }
  }
  if (binary) {
    append(s, uint8_t(2), big);
    append(s, 0.5f, big);
    append(s, 0.25f, big);
  } else {
    s += "2 0.5 0.25\n";
  }
  return s;
}

RenderMesh tetrahedron() {
  RenderMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.normals = {{-1, -1, -1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (glm::vec3& n : m.normals) n = glm::normalize(n);
  m.texcoords = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  m.indices = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  return m;
}

std::string fileBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

GeometryImage image(int n, float z) {
  GeometryImage g;
  g.width = g.height = n;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float u = float(x) / float(n - 1), v = float(y) / float(n - 1);
      g.position.push_back({u, v, z});
      g.uv.push_back({u, v});
      g.flags.push_back(0);
      g.feature.push_back(kInvalid);
      for (int o = 0; o < 8; ++o) g.normal.push_back({0, 0, 1});
    }
  g.source = "seed.obj";
  g.updateBounds();
  return g;
}

// A glTF triangle whose buffer is `uri` (the harness's folder holds buffer.bin and image.png),
// with a textured material, a node hierarchy and a second scene.
std::string gltf(const std::string& uri) {
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]},{"nodes":[1]}],)"
         R"("nodes":[{"children":[1],"translation":[1,0,0]},{"mesh":0,"scale":[1,2,1]}],)"
         R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"material":0}]}],)"
         R"("materials":[{"pbrMetallicRoughness":{"baseColorTexture":{"index":0},"baseColorFactor":[1,0.5,0.5,1]}}],)"
         R"("textures":[{"source":0,"sampler":0}],"samplers":[{"wrapS":33071}],"images":[{"uri":"image.png"}],)"
         R"("buffers":[{"byteLength":44,"uri":")" + uri + R"("}],)"
         R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],)"
         R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},)"
         R"({"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}]})";
}

std::string base64(const std::string& bytes) {
  static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string s;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    if (i + 2 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 2]));
    s += abc[(v >> 18) & 63];
    s += abc[(v >> 12) & 63];
    s += i + 1 < bytes.size() ? abc[(v >> 6) & 63] : '=';
    s += i + 2 < bytes.size() ? abc[v & 63] : '=';
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds OUT_FOLDER\n";
    return 2;
  }
  out = argv[1];
  try {
    const fs::path scratch = out / "scratch";
    fs::create_directories(scratch);

    // OBJ: every index style, negative indices, a pentagon, normals, skipped records.
    put("obj", "styles.obj",
        "mtllib a.mtl\no x\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\nv 0.5 -0.5 0 1\nvt 0 0\nvn 0 0 1\n"
        "g g\nusemtl m\ns 1\nf 1/1/1 4/1/1 3/1/1 2/1/1\nf 1//1 2//1 5//1\nf -4/1 -3/1 -1/1\nf 3 4 5\nf 4 1 5\n"
        "f 1 6 2 3 4\nl 1 2\np 3\n# end\n");
    writeMesh((scratch / "tet.obj").string(), tetrahedron());
    put("obj", "writer.obj", fileBytes(scratch / "tet.obj"));

    // OFF: plain, colours, counts on the header line, a pentagon.
    std::string off = "COFF\n# pyramid\n5 5 0\n";
    for (const auto& p : kPyramid) off += std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + " 255 0 0 255\n";
    for (const auto& f : kPyramidFaces) {
      off += std::to_string(f.size());
      for (uint32_t i : f) off += " " + std::to_string(i);
      off += " 0.5 0.5 0.5\n";
    }
    put("off", "pyramid.off", off);
    put("off", "inline.off", "OFF 5 2 0\n0 0 0\n2 0 0\n3 1 0\n1 2 0\n-1 1 0\n5 0 1 2 3 4\n3 0 2 1\n");
    put("off", "stoff.off", "STNOFF\n3 1 0\n0 0 0 0 0 1 0 0\n1 0 0 0 0 1 1 0\n0 1 0 0 0 1 0 1\n3 0 1 2\n");

    // PLY: ascii and both binary byte orders.
    put("ply", "ascii.ply", ply("ascii"));
    put("ply", "le.ply", ply("binary_little_endian"));
    put("ply", "be.ply", ply("binary_big_endian"));

    // GLB: the single-mesh writer; .gltf: data URI and external files.
    writeMesh((scratch / "tet.glb").string(), tetrahedron());
    put("glb", "writer.glb", fileBytes(scratch / "tet.glb"));
    const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const uint16_t indices[4] = {0, 1, 2, 0};
    std::string buffer(reinterpret_cast<const char*>(positions), sizeof positions);
    buffer.append(reinterpret_cast<const char*>(indices), sizeof indices);
    put("gltf", "external.gltf", gltf("buffer.bin"));
    put("gltf", "datauri.gltf", gltf("data:application/octet-stream;base64," + base64(buffer)));
    std::string json = gltf("");
    json.replace(json.find(R"(,"uri":"")"), 9, "");  // buffer 0 is the GLB's BIN chunk
    put("glb", "scene.glb", glbContainer(json, buffer));

    // .gim.exr: one chart (version 2), and two charts with a base-colour image.
    writeGeometryImage((scratch / "one.gim.exr").string(), image(3, 0));
    put("gimexr", "one.gim.exr", fileBytes(scratch / "one.gim.exr"));
    Scene scene = singleMeshScene({image(3, 0), image(4, 1)}, "seed.obj");
    scene.charts[1].baseColor.width = 2;
    scene.charts[1].baseColor.height = 2;
    scene.charts[1].baseColor.rgba.assign(16, 200);
    writeSceneFile((scratch / "two.gim.exr").string(), scene);
    put("gimexr", "two.gim.exr", fileBytes(scratch / "two.gim.exr"));
    // A chart with a LOD chain: 5 x 5, level 1 of 3 x 3, 1 x 1 tiles (a level part and a tiles part).
    Scene lod = singleMeshScene({image(5, 0)}, "seed.obj");
    lod.charts[0].lod.levels.push_back(image(3, 0));
    lod.charts[0].lod.tiles = 1;
    lod.charts[0].lod.bounds = {LodTile{glm::vec3(0.5f, 0.5f, 0.0f), 0.75f, 0.0f, 0.0f},
                                LodTile{glm::vec3(0.5f, 0.5f, 0.0f), 0.75f, 0.01f, 2.5f}};
    writeSceneFile((scratch / "lod.gim.exr").string(), lod);
    put("gimexr", "lod.gim.exr", fileBytes(scratch / "lod.gim.exr"));

    // Edge lists.
    put("edges", "pairs.txt", "# a b\n0 1\n1 2\t# tab\r\n\n  3 4\n");
    put("edges", "last.txt", "4294967295 0");

    fs::remove_all(scratch);
  } catch (const Error& e) {
    std::cerr << "fuzz_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
