// readScene: glTF files as scenes (hierarchy, instancing, materials, texture transform, decoded
// textures, confined external files, unsupported required extensions) and OBJ as a scene of one.
#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <meshoptimizer.h>

#include "core/error.h"
#include "io/input_scene.h"
#include "io/io.h"

using namespace gim;

namespace {

struct TempDir {
  std::filesystem::path dir;
  TempDir() {
    static int counter = 0;
    dir = std::filesystem::temp_directory_path() / ("gim_test_io_scene_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  std::string write(const std::string& name, const std::string& bytes) const {
    const auto p = dir / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << bytes;
    return p.string();
  }
};

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = uint32_t(uint8_t(in[i])) << 16 | uint32_t(uint8_t(in[i + 1])) << 8 | uint8_t(in[i + 2]);
    for (int k = 3; k >= 0; --k) out += t[v >> (6 * k) & 63];
  }
  if (i + 1 == in.size()) {
    const uint32_t v = uint32_t(uint8_t(in[i])) << 16;
    out += t[v >> 18 & 63], out += t[v >> 12 & 63], out += "==";
  } else if (i + 2 == in.size()) {
    const uint32_t v = uint32_t(uint8_t(in[i])) << 16 | uint32_t(uint8_t(in[i + 1])) << 8;
    out += t[v >> 18 & 63], out += t[v >> 12 & 63], out += t[v >> 6 & 63], out += '=';
  }
  return out;
}

// One triangle: positions (3 x vec3), uv (3 x vec2), indices (3 x u16 + pad).
std::string triangleBuffer() {
  std::string b;
  auto put = [&](auto v) { b.append(reinterpret_cast<const char*>(&v), sizeof v); };
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(v);
  for (float v : {0.f, 0.f, 1.f, 0.f, 0.f, 1.f}) put(v);
  for (uint16_t i : {uint16_t(0), uint16_t(1), uint16_t(2), uint16_t(0)}) put(i);
  return b;  // 36 + 24 + 8 = 68 bytes
}

// A 1x1 PNG (RGBA 10 20 30 255), made by hand: signature, IHDR, IDAT (zlib stored), IEND.
std::string onePixelPng() {
  auto crc32 = [](const std::string& s) {
    uint32_t c = 0xffffffffu;
    for (unsigned char ch : s) {
      c ^= ch;
      for (int k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
    }
    return c ^ 0xffffffffu;
  };
  auto be32 = [](uint32_t v) {
    std::string s(4, '\0');
    for (int k = 0; k < 4; ++k) s[size_t(k)] = char(v >> (24 - 8 * k));
    return s;
  };
  auto chunk = [&](const std::string& type, const std::string& data) {
    return be32(uint32_t(data.size())) + type + data + be32(crc32(type + data));
  };
  const std::string raw = std::string("\0", 1) + "\x0a\x14\x1e\xff";  // filter 0, one RGBA pixel
  uint32_t a = 1, b = 0;
  for (unsigned char ch : raw) a = (a + ch) % 65521, b = (b + a) % 65521;
  std::string z = "\x78\x01";
  z += '\x01';                                         // final stored block
  z += char(raw.size()), z += '\0', z += char(~raw.size()), z += '\xff';
  z += raw + be32(b << 16 | a);
  const std::string ihdr = be32(1) + be32(1) + std::string("\x08\x06\x00\x00\x00", 5);
  return std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", ihdr) + chunk("IDAT", z) + chunk("IEND", "");
}

std::string gltfWith(const std::string& extra, const std::string& bufferUri) {
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
  "nodes":[{"name":"root","children":[1,2,3]},
           {"name":"a","mesh":0,"translation":[1,0,0]},
           {"name":"b","mesh":0,"scale":[-1,1,1]},
           {"name":"c","mesh":0,"rotation":[0,0,0.7071067811865476,0.7071067811865476]}],
  "meshes":[{"name":"tri","primitives":[{"attributes":{"POSITION":0,"TEXCOORD_0":1},"indices":2,"material":0},
                                        {"attributes":{"POSITION":0},"mode":1}]}],
  "materials":[{"name":"m","pbrMetallicRoughness":{"baseColorFactor":[0.5,0.25,1,1],"metallicFactor":0.1,"roughnessFactor":0.7,
               "baseColorTexture":{"index":0,"extensions":{"KHR_texture_transform":{"offset":[0.5,0],"scale":[2,2]}}}},
               "emissiveFactor":[0.1,0.2,0.3],"alphaMode":"MASK","alphaCutoff":0.25,"doubleSided":true}],
  "textures":[{"source":0,"sampler":0}],
  "samplers":[{"magFilter":9728,"wrapS":33071,"wrapT":33648}],
  "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
               {"bufferView":1,"componentType":5126,"count":3,"type":"VEC2"},
               {"bufferView":2,"componentType":5123,"count":3,"type":"SCALAR"}],
  "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":24},
                 {"buffer":0,"byteOffset":60,"byteLength":6}],
  "buffers":[{"byteLength":68,"uri":")" + bufferUri + R"("}])" + extra + "}";
}

void replaceOnce(std::string& s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  REQUIRE(at != std::string::npos);
  s.replace(at, from.size(), to);
}

void expectError(const std::string& path, ErrorKind kind, std::initializer_list<const char*> fragments) {
  try {
    readScene(path);
    FAIL("no error for " << path);
  } catch (const Error& e) {
    const std::string what = e.what();
    CAPTURE(what);
    CHECK(e.kind() == kind);
    CHECK(what.rfind(path, 0) == 0);
    CHECK(what.find('\n') == std::string::npos);
    for (const char* f : fragments) CHECK(what.find(f) != std::string::npos);
  }
}

}  // namespace

TEST_CASE("glTF scene: hierarchy, a mesh instanced three times, materials, texture transform, lines skipped") {
  TempDir tmp;
  tmp.write("buf.bin", triangleBuffer());
  tmp.write("tex.png", onePixelPng());
  const std::string path = tmp.write("scene.gltf", gltfWith(R"(,"images":[{"uri":"tex.png"}])", "buf.bin"));
  const InputScene s = readScene(path);
  CHECK(s.upAxis == 1);
  REQUIRE(s.nodes.size() == 4);
  CHECK(s.roots == std::vector<uint32_t>{0});
  CHECK(s.nodes[0].children == std::vector<uint32_t>{1, 2, 3});
  CHECK(s.nodes[2].name == "b");
  CHECK(s.nodes[2].parent == 0);
  CHECK(s.nodes[2].scale == glm::dvec3(-1, 1, 1));
  CHECK(s.nodes[1].translation == glm::dvec3(1, 0, 0));
  CHECK(s.nodes[3].rotation.z == doctest::Approx(0.7071067811865476));
  int instances = 0;
  for (const Node& n : s.nodes) instances += n.mesh == 0;
  CHECK(instances == 3);
  REQUIRE(s.meshes.size() == 1);
  CHECK(s.meshes[0].name == "tri");
  REQUIRE(s.meshes[0].primitives.size() == 1);  // the lines primitive is skipped ...
  REQUIRE(s.notes.size() == 1);                  // ... with a note
  CHECK(s.notes[0].find("lines skipped") != std::string::npos);
  const InputPrimitive& p = s.meshes[0].primitives[0];
  CHECK(p.triangles == std::vector<Triangle>{{0, 1, 2}});
  CHECK(p.texcoords[1] == glm::vec2(1, 0));
  CHECK(p.material == 0);
  REQUIRE(s.materials.size() == 1);
  const InputMaterial& m = s.materials[0];
  CHECK(m.factors.name == "m");
  CHECK(m.factors.baseColorFactor == glm::vec4(0.5f, 0.25f, 1, 1));
  CHECK(m.factors.metallicFactor == doctest::Approx(0.1));
  CHECK(m.factors.alphaMode == AlphaMode::Mask);
  CHECK(m.factors.alphaCutoff == doctest::Approx(0.25));
  CHECK(m.factors.doubleSided);
  CHECK(m.factors.emissiveFactor.z == doctest::Approx(0.3));
  CHECK(m.baseColorTexture.texture == 0);
  CHECK(m.baseColorTexture.offset == glm::vec2(0.5f, 0));
  CHECK(m.baseColorTexture.scale == glm::vec2(2, 2));
  REQUIRE(s.textures.size() == 1);
  CHECK(s.textures[0].wrapS == kWrapClamp);
  CHECK(s.textures[0].wrapT == kWrapMirror);
  CHECK(s.textures[0].magFilter == kFilterNearest);
  REQUIRE(s.textures[0].image.width == 1);
  CHECK(s.textures[0].image.rgba == std::vector<uint8_t>{10, 20, 30, 255});
  // World transforms: the rotated instance maps x to y.
  const auto world = s.worldTransforms();
  const glm::dvec4 q = world[3] * glm::dvec4(1, 0, 0, 1);
  CHECK(q.x == doctest::Approx(0).epsilon(1e-9));
  CHECK(q.y == doctest::Approx(1));
}

TEST_CASE("glTF scene: the texcoord set the base colour texture names (texCoord, or KHR_texture_transform's)") {
  TempDir tmp;
  tmp.write("buf.bin", triangleBuffer());
  tmp.write("tex.png", onePixelPng());
  // TEXCOORD_1 is the real uv (accessor 1: (0,0) (1,0) (0,1)); TEXCOORD_0 reads the positions'
  // floats as pairs: (0,0) (0,1) (0,0).
  std::string base = gltfWith(R"(,"images":[{"uri":"tex.png"}])", "buf.bin");
  replaceOnce(base, R"("TEXCOORD_0":1)", R"("TEXCOORD_0":3,"TEXCOORD_1":1)");
  replaceOnce(base, R"({"bufferView":2,"componentType":5123,"count":3,"type":"SCALAR"}])",
              R"({"bufferView":2,"componentType":5123,"count":3,"type":"SCALAR"},{"bufferView":0,"componentType":5126,"count":3,"type":"VEC2"}])");
  {
    const InputScene s = readScene(tmp.write("set0.gltf", base));
    CHECK(s.meshes[0].primitives[0].texcoords[1] == glm::vec2(0, 1));  // no texCoord: TEXCOORD_0
  }
  std::string one = base;
  replaceOnce(one, R"("baseColorTexture":{"index":0,)", R"("baseColorTexture":{"index":0,"texCoord":1,)");
  {
    const InputScene s = readScene(tmp.write("set1.gltf", one));
    CHECK(s.meshes[0].primitives[0].texcoords[1] == glm::vec2(1, 0));
    CHECK(s.materials[0].baseColorTexture.texture == 0);
    CHECK(s.materials[0].baseColorTexture.texCoord == 1);
    CHECK(s.notes.size() == 1);  // only the lines primitive's
  }
  std::string transform = base;
  replaceOnce(transform, R"("scale":[2,2]})", R"("scale":[2,2],"texCoord":1})");
  CHECK(readScene(tmp.write("khr.gltf", transform)).meshes[0].primitives[0].texcoords[1] == glm::vec2(1, 0));
  // A set the primitive does not have: no texcoords (the texture is then not sampled).
  std::string missing = base;
  replaceOnce(missing, R"("baseColorTexture":{"index":0,)", R"("baseColorTexture":{"index":0,"texCoord":4,)");
  CHECK(readScene(tmp.write("set4.gltf", missing)).meshes[0].primitives[0].texcoords.empty());
}

TEST_CASE("glTF scene: errors name the file and the element, one line") {
  TempDir tmp;
  const std::string buf = "data:application/octet-stream;base64," + base64(triangleBuffer());
  tmp.write("tex.png", onePixelPng());
  // A required extension this reader does not implement.
  expectError(tmp.write("draco.gltf", gltfWith(R"(,"extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"])", buf)),
              ErrorKind::Parse, {"KHR_draco_mesh_compression"});
  // A missing external buffer; a buffer outside the model's folder; a folder as a buffer.
  expectError(tmp.write("missing.gltf", gltfWith("", "nothere.bin")), ErrorKind::Io, {"nothere.bin"});
  tmp.write("outside.bin", triangleBuffer());
  expectError(tmp.write("sub/escape.gltf", gltfWith("", "../outside.bin")), ErrorKind::Io, {"outside the model's folder"});
  expectError(tmp.write("dot.gltf", gltfWith("", ".")), ErrorKind::Io, {"not a regular file"});
  // A data URI that is not base64 names itself, not a missing file.
  expectError(tmp.write("plain.gltf", gltfWith("", "data:text/plain,hello")), ErrorKind::Io,
              {"data URI 'data:text/plain,hello' is not base64-encoded"});
  // A texture that is not an image; a missing texture file.
  tmp.write("fake.png", "this is not a png");
  expectError(tmp.write("fake.gltf", gltfWith(R"(,"images":[{"uri":"fake.png"}])", buf)), ErrorKind::Parse, {"image 0", "fake.png"});
  expectError(tmp.write("notex.gltf", gltfWith(R"(,"images":[{"uri":"gone.png"}])", buf)), ErrorKind::Io, {"gone.png"});
  // An accessor past the end of its buffer view.
  std::string past = gltfWith(R"(,"images":[{"uri":"tex.png"}])", buf);
  replaceOnce(past, R"("count":3,"type":"VEC3")", R"("count":9,"type":"VEC3")");
  expectError(tmp.write("past.gltf", past), ErrorKind::Parse, {"accessor 0", "past the end"});
  // A POSITION accessor without a buffer view claiming 4294967295 elements.
  std::string huge = gltfWith(R"(,"images":[{"uri":"tex.png"}])", buf);
  replaceOnce(huge, R"({"bufferView":0,"componentType":5126,"count":3,)", R"({"componentType":5126,"count":4294967295,)");
  expectError(tmp.write("huge.gltf", huge), ErrorKind::Parse, {"accessor 0", "without a buffer view"});
  // A scene index the file does not have.
  try {
    readScene(tmp.write("ok.gltf", gltfWith(R"(,"images":[{"uri":"tex.png"}])", buf)), {5});
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("scene 5 does not exist") != std::string::npos);
  }
}

TEST_CASE("OBJ as a scene: one node, one mesh, per-corner normals kept as split points") {
  TempDir tmp;
  // Two triangles sharing an edge, with different normals on each side: 6 points.
  const std::string path = tmp.write("fold.obj",
                                     "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\n"
                                     "vn 0 0 1\nvn 0 0.7071 0.7071\n"
                                     "f 1//1 2//1 3//1\nf 2//2 4//2 3//2\n");
  const InputScene s = readScene(path);
  CHECK(s.upAxis == 2);
  REQUIRE(s.nodes.size() == 1);
  CHECK(s.nodes[0].mesh == 0);
  REQUIRE(s.meshes.size() == 1);
  const InputPrimitive& p = s.meshes[0].primitives[0];
  CHECK(p.points.size() == 6);
  CHECK(p.normals.size() == 6);
  CHECK(p.triangles.size() == 2);
  CHECK(s.meshes[0].name == "fold");
}

// ---- EXT_meshopt_compression ----

namespace {

std::string glb(const std::string& json, const std::string& bin) {
  auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  std::string j = json, b = bin;
  while (j.size() % 4) j += ' ';
  while (b.size() % 4) b += '\0';
  std::string out = "glTF" + u32(2) + u32(uint32_t(12 + 8 + j.size() + (b.empty() ? 0 : 8 + b.size())));
  out += u32(uint32_t(j.size())) + "JSON" + j;
  if (!b.empty()) out += u32(uint32_t(b.size())) + std::string("BIN\0", 4) + b;
  return out;
}

// A unit quad as gltfpack -c writes it: positions (float, ATTRIBUTES), normals (normalized bytes,
// OCTAHEDRAL filter), u16 indices (TRIANGLES), all in buffer 0 compressed; buffer 1 the fallback.
struct CompressedQuad {
  std::string bin;     // the compressed views, one after the other, 4-byte aligned
  std::string json;
  size_t positionsAt = 0, positionsBytes = 0;
};

CompressedQuad compressedQuad(const std::string& buffer0 = "") {
  const float positions[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  const float normals[16] = {0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0};
  const unsigned int indices[6] = {0, 1, 2, 0, 2, 3};
  CompressedQuad q;
  auto add = [&](std::vector<unsigned char> encoded, size_t size) {
    while (q.bin.size() % 4) q.bin += '\0';
    const size_t at = q.bin.size();
    q.bin.append(reinterpret_cast<const char*>(encoded.data()), size);
    return std::make_pair(at, size);
  };
  std::vector<unsigned char> e(meshopt_encodeVertexBufferBound(4, 12));
  const auto [pAt, pSize] = add(e, meshopt_encodeVertexBuffer(e.data(), e.size(), positions, 4, 12));
  int8_t oct[16];
  meshopt_encodeFilterOct(oct, 4, 4, 8, normals);
  e.assign(meshopt_encodeVertexBufferBound(4, 4), 0);
  const auto [nAt, nSize] = add(e, meshopt_encodeVertexBuffer(e.data(), e.size(), oct, 4, 4));
  e.assign(meshopt_encodeIndexBufferBound(6, 4), 0);
  const auto [iAt, iSize] = add(e, meshopt_encodeIndexBuffer(e.data(), e.size(), indices, 6));
  q.positionsAt = pAt, q.positionsBytes = pSize;
  auto view = [](size_t fallbackOffset, size_t length, size_t stride, size_t at, size_t size, const char* mode,
                 const char* filter, bool attribute) {
    return "{\"buffer\":1,\"byteOffset\":" + std::to_string(fallbackOffset) + ",\"byteLength\":" + std::to_string(length) +
           (attribute ? ",\"byteStride\":" + std::to_string(stride) : std::string()) +
           ",\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,\"byteOffset\":" + std::to_string(at) +
           ",\"byteLength\":" + std::to_string(size) + ",\"byteStride\":" + std::to_string(stride) +
           ",\"count\":" + std::to_string(length / stride) + ",\"mode\":\"" + mode + "\",\"filter\":\"" + filter + "\"}}}";
  };
  q.json = R"({"asset":{"version":"2.0"},"extensionsUsed":["EXT_meshopt_compression"],
  "extensionsRequired":["EXT_meshopt_compression"],"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
  "meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1},"indices":2}]}],
  "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
               {"bufferView":1,"componentType":5120,"normalized":true,"count":4,"type":"VEC3"},
               {"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}],
  "bufferViews":[)" + view(0, 48, 12, pAt, pSize, "ATTRIBUTES", "NONE", true) + "," +
           view(48, 16, 4, nAt, nSize, "ATTRIBUTES", "OCTAHEDRAL", true) + "," +
           view(64, 12, 2, iAt, iSize, "TRIANGLES", "NONE", false) + R"(],
  "buffers":[{"byteLength":)" + std::to_string(q.bin.size()) + buffer0 + R"(},
             {"byteLength":76,"extensions":{"EXT_meshopt_compression":{"fallback":true}}}]})";
  return q;
}

void checkQuad(const InputScene& s) {
  REQUIRE(s.meshes.size() == 1);
  REQUIRE(s.meshes[0].primitives.size() == 1);
  const InputPrimitive& p = s.meshes[0].primitives[0];
  CHECK(p.points == std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});
  CHECK(p.triangles == std::vector<Triangle>{{0, 1, 2}, {0, 2, 3}});
  REQUIRE(p.normals.size() == 4);
  for (const glm::vec3& n : p.normals) CHECK(glm::length(n - glm::vec3(0, 0, 1)) < 1.0f / 64);
}

}  // namespace

TEST_CASE("EXT_meshopt_compression: decoded views (vertex codec, octahedral filter, index codec), .glb and .gltf") {
  TempDir tmp;
  const CompressedQuad q = compressedQuad();
  checkQuad(readScene(tmp.write("quad.glb", glb(q.json, q.bin))));
  // The same as .gltf with the compressed bytes in an external file.
  const CompressedQuad external = compressedQuad(R"(,"uri":"quad.bin")");
  tmp.write("quad.bin", external.bin);
  checkQuad(readScene(tmp.write("quad.gltf", external.json)));
  // readMesh's view agrees.
  CHECK(readMesh(tmp.dir.string() + "/quad.glb").numFaces() == 2);

  // Damaged compressed bytes, a view past its buffer, a count no memory holds: one-line errors.
  std::string damaged = q.bin;
  for (size_t i = q.positionsAt; i < q.positionsAt + q.positionsBytes; ++i) damaged[i] = char(0xff);
  expectError(tmp.write("damaged.glb", glb(q.json, damaged)), ErrorKind::Parse,
              {"bufferView 0: EXT_meshopt_compression: the ATTRIBUTES data does not decode"});
  std::string past = q.json;
  replaceOnce(past, "\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,\"byteOffset\":0,", "\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,\"byteOffset\":4000,");
  expectError(tmp.write("past.glb", glb(past, q.bin)), ErrorKind::Parse, {"bufferView 0: EXT_meshopt_compression: bytes 4000 + "});
  std::string huge = q.json;
  replaceOnce(huge, "\"count\":4,\"mode\":\"ATTRIBUTES\",\"filter\":\"NONE\"", "\"count\":4000000000,\"mode\":\"ATTRIBUTES\",\"filter\":\"NONE\"");
  expectError(tmp.write("huge.glb", glb(huge, q.bin)), ErrorKind::Resource, {"bufferView 0: EXT_meshopt_compression: 4000000000 elements"});
  std::string mode = q.json;
  replaceOnce(mode, "\"mode\":\"TRIANGLES\"", "\"mode\":\"STRIPS\"");
  expectError(tmp.write("mode.glb", glb(mode, q.bin)), ErrorKind::Parse, {"bufferView 2: EXT_meshopt_compression: unknown mode \"STRIPS\""});
}

TEST_CASE("sparse accessors: a base with elements replaced, and zeros with every element given") {
  TempDir tmp;
  std::string b;
  auto put = [&](auto v) { b.append(reinterpret_cast<const char*>(&v), sizeof v); };
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(v);     // 0: base positions
  for (uint16_t i : {uint16_t(2), uint16_t(0)}) put(i);                      // 36: sparse index 2 (+ pad)
  for (float v : {0.f, 2.f, 0.f}) put(v);                                    // 40: its value
  for (uint8_t i : {uint8_t(0), uint8_t(1), uint8_t(2), uint8_t(0)}) put(i); // 52: indices 0 1 2 (+ pad)
  for (float v : {0.f, 0.f, 5.f, 1.f, 0.f, 5.f, 0.f, 1.f, 5.f}) put(v);     // 56: all three values
  const std::string json = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0,1]}],"nodes":[{"mesh":0},{"mesh":1}],
  "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]},{"primitives":[{"attributes":{"POSITION":1}}]}],
  "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,2,0],
                "sparse":{"count":1,"indices":{"bufferView":1,"componentType":5123},"values":{"bufferView":2}}},
               {"componentType":5126,"count":3,"type":"VEC3","min":[0,0,5],"max":[1,1,5],
                "sparse":{"count":3,"indices":{"bufferView":3,"componentType":5121},"values":{"bufferView":4}}}],
  "bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":2},
                 {"buffer":0,"byteOffset":40,"byteLength":12},{"buffer":0,"byteOffset":52,"byteLength":3},
                 {"buffer":0,"byteOffset":56,"byteLength":36}],
  "buffers":[{"byteLength":92,"uri":"data:application/octet-stream;base64,)" + base64(b) + R"("}]})";
  const InputScene s = readScene(tmp.write("sparse.gltf", json));
  REQUIRE(s.meshes.size() == 2);
  CHECK(s.meshes[0].primitives[0].points == std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {0, 2, 0}});
  CHECK(s.meshes[1].primitives[0].points == std::vector<Vec3>{{0, 0, 5}, {1, 0, 5}, {0, 1, 5}});
  // Sparse indices past their buffer view.
  std::string bad = json;
  replaceOnce(bad, R"("count":3,"indices":{"bufferView":3,"componentType":5121})", R"("count":3,"indices":{"bufferView":3,"byteOffset":1,"componentType":5121})");
  expectError(tmp.write("bad.gltf", bad), ErrorKind::Parse, {"accessor 1: sparse indices: 3 elements run past the end of buffer view 3"});
  // A sparse index past the accessor's count.
  b[36] = 7;
  std::string seven = json;
  replaceOnce(seven, json.substr(json.find("base64,") + 7), base64(b) + R"("}]})");
  expectError(tmp.write("seven.gltf", seven), ErrorKind::Parse, {"accessor 0: sparse index 7 (entry 0) is not below 3"});
}
