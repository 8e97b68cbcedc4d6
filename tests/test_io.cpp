#include <doctest/doctest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <set>
#include <sstream>

#include <sys/stat.h>
#include <unistd.h>

#include "core/error.h"
#include "features/features.h"
#include "io/io.h"
#include "shared_data.h"

using namespace gim;
namespace fs = std::filesystem;

namespace {

// A fresh folder per test case, removed afterwards.
struct TempDir {
  fs::path dir;
  TempDir() {
    static int counter = 0;
    dir = fs::temp_directory_path() / ("gim_test_io_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string write(const std::string& name, const std::string& bytes) const {
    const std::string path = (dir / name).string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }
  std::string path(const std::string& name) const { return (dir / name).string(); }
};

std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Asserts that `f` throws gim::Error of `kind` whose one-line message starts with `path` and
// contains every one of `parts`.
void expectError(const std::function<void()>& f, ErrorKind kind, const std::string& path,
                 std::initializer_list<std::string> parts) {
  try {
    f();
  } catch (const Error& e) {
    const std::string m = e.what();
    CHECK_MESSAGE(e.kind() == kind, m);
    CHECK_MESSAGE(m.rfind(path + ": ", 0) == 0, m);
    CHECK_MESSAGE(m.find('\n') == std::string::npos, m);
    for (const std::string& p : parts) CHECK_MESSAGE(m.find(p) != std::string::npos, "missing '" << p << "' in: " << m);
    return;
  }
  FAIL("expected gim::Error for " << path);
}

void expectReadError(const std::string& path, ErrorKind kind, std::initializer_list<std::string> parts) {
  expectError([&] { readMesh(path); }, kind, path, parts);
}

bool closed(const SurfaceMesh& m) { return m.boundaryLoops().empty(); }

double signedVolume(const SurfaceMesh& m) {
  double v = 0;
  for (const Triangle& t : m.triangles())
    v += glm::dot(m.positions()[t[0]], glm::cross(m.positions()[t[1]], m.positions()[t[2]])) / 6.0;
  return v;
}

std::string base64(const std::string& bytes) {
  static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    if (i + 2 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 2]));
    out += abc[(v >> 18) & 63];
    out += abc[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? abc[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? abc[v & 63] : '=';
  }
  return out;
}

// Little- or big-endian binary writer for PLY data.
struct Bytes {
  bool big = false;
  std::string s;
  template <class T>
  void put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big) std::reverse(b, b + sizeof(T));
    s.append(b, sizeof(T));
  }
};

// The unit cube's faces, counter-clockwise from outside, as 0-based corner lists.
const int kCubeFaces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {3, 7, 6, 2}, {0, 4, 7, 3}, {1, 2, 6, 5}};
const Vec3 kCubeCorners[8] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

// The tetrahedron (0,0,0) (1,0,0) (0,1,0) (0,0,1), outward.
const std::vector<Triangle> kTetFaces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

std::string plyTetrahedron(const char* format) {
  // Properties the reader must skip sit between and after x, y, z; z is an int, y a double.
  return std::string("ply\nformat ") + format +
         " 1.0\ncomment hand-made\nelement vertex 4\nproperty float x\nproperty uchar red\nproperty double y\n"
         "property int z\nproperty list uchar float uv\nelement edge 1\nproperty int vertex1\nproperty int vertex2\n"
         "element face 4\nproperty uchar flags\nproperty list uchar uint vertex_indices\nproperty short tail\n"
         "end_header\n";
}

std::string binaryPly(bool big) {
  Bytes b{big, plyTetrahedron(big ? "binary_big_endian" : "binary_little_endian")};
  const int xyz[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (const auto& p : xyz) {
    b.put(float(p[0]));
    b.put(uint8_t(200));
    b.put(double(p[1]));
    b.put(int32_t(p[2]));
    b.put(uint8_t(2));
    b.put(0.25f);
    b.put(0.75f);
  }
  b.put(int32_t(0));
  b.put(int32_t(1));
  for (const Triangle& t : kTetFaces) {
    b.put(uint8_t(7));
    b.put(uint8_t(3));
    for (uint32_t i : t) b.put(uint32_t(i));
    b.put(int16_t(-1));
  }
  return b.s;
}

}  // namespace

TEST_CASE("namingOutOfMemory turns an allocation failure into a Resource error naming where") {
  CHECK(namingOutOfMemory("a.obj: ", "reading its vertices and faces", [] { return 7; }) == 7);
  try {
    namingOutOfMemory("a.obj: ", "reading its vertices and faces", []() -> int { throw std::bad_alloc(); });
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Resource);
    CHECK(std::string(e.what()) == "a.obj: out of memory reading its vertices and faces");
  }
}

TEST_CASE("obj: quads, every index style and negative indices give the exact cube") {
  TempDir tmp;
  // Index styles i, i/t, i//n, i/t/n and relative indices; lines that must be ignored (mtllib,
  // o, g, usemtl, s, vt, l, p), a trailing comment and a CRLF line.
  const std::string path = tmp.write("cube.obj",
                                     "# cube\nmtllib cube.mtl\no cube\n"
                                     "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\r\n"
                                     "vt 0 0\nvn 0 0 1\ng sides\nusemtl red\ns off\nl 1 2\np 3\n"
                                     "f 1 4 3 2 # bottom\n"
                                     "f 5/1 6/1 7/1 8/1\n"
                                     "f 1//1 2//1 6//1 5//1\n"
                                     "f -5 -1 -2 -6\n"
                                     "f -8 -4 -1 -5\n"
                                     "f 2/1/1 3/1/1 7/1/1 6/1/1\n");
  ReadInfo info;
  const SurfaceMesh m = readMesh(path, {}, &info);
  CHECK(m.numVertices() == 8);
  CHECK(m.numFaces() == 12);
  CHECK(info.rawVertices == 8);
  CHECK(info.rawFaces == 6);
  CHECK(closed(m));
  CHECK(m.eulerCharacteristic() == 2);
  for (uint32_t v = 0; v < 8; ++v) CHECK(m.position(Vertex(v)) == kCubeCorners[v]);
  // Fan triangulation (0, k, k+1) of each quad, in file order.
  const std::vector<Triangle> expected = {{0, 3, 2}, {0, 2, 1}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                                          {3, 7, 6}, {3, 6, 2}, {0, 4, 7}, {0, 7, 3}, {1, 2, 6}, {1, 6, 5}};
  CHECK(m.triangles() == expected);
  CHECK(signedVolume(m) == doctest::Approx(1.0));
  // The only normal, vn 1, is shared by every corner that has one: no seams.
  CHECK(info.normalSeamEdges.empty());
}

TEST_CASE("obj: a cube split per face welds to 8 vertices, its normal seams are the 12 cube edges") {
  TempDir tmp;
  // 24 vertices (4 per face) with one normal per face, like an exported flat-shaded cube. One
  // copy of the origin is written as "0 -0 -0": -0 must weld with +0.
  const char* normals[6] = {"0 0 -1", "0 0 1", "0 -1 0", "0 1 0", "-1 0 0", "1 0 0"};
  std::string obj;
  for (int f = 0; f < 6; ++f) {
    obj += std::string("vn ") + normals[f] + "\n";
    for (int k = 0; k < 4; ++k) {
      const Vec3 p = kCubeCorners[kCubeFaces[f][k]];
      obj += (f == 2 && k == 0) ? std::string("v 0 -0 -0\n")
                                : "v " + std::to_string(int(p.x)) + " " + std::to_string(int(p.y)) + " " +
                                      std::to_string(int(p.z)) + "\n";
    }
  }
  for (int f = 0; f < 6; ++f) {
    obj += "f";
    for (int k = 0; k < 4; ++k) obj.append(" ").append(std::to_string(4 * f + k + 1)).append("//").append(std::to_string(f + 1));
    obj += "\n";
  }
  const std::string path = tmp.write("split.obj", obj);
  ReadInfo info;
  const SurfaceMesh m = readMesh(path, {}, &info);
  CHECK(m.numVertices() == 8);
  CHECK(m.numFaces() == 12);
  CHECK(info.rawVertices == 24);
  CHECK(info.rawFaces == 6);
  CHECK(closed(m));
  // Welded vertices in order of first occurrence: the bottom face's corners 0 3 2 1, then the
  // top face's 4 5 6 7.
  const int order[8] = {0, 3, 2, 1, 4, 5, 6, 7};
  for (uint32_t v = 0; v < 8; ++v) CHECK(m.position(Vertex(v)) == kCubeCorners[order[v]]);
  // Every cube edge joins faces with different normals; the 6 quad diagonals join two triangles
  // of one face and are not seams. A cube edge's endpoints differ in exactly one coordinate.
  REQUIRE(info.normalSeamEdges.size() == 12);
  for (auto [a, b] : info.normalSeamEdges) {
    CHECK(a < b);
    CHECK(m.findHalfedge(Vertex(a), Vertex(b)).valid());
    const Vec3 d = glm::abs(m.position(Vertex(a)) - m.position(Vertex(b)));
    CHECK(d.x + d.y + d.z == 1.0);
  }
  CHECK(std::is_sorted(info.normalSeamEdges.begin(), info.normalSeamEdges.end()));

  // Without welding the 24 vertices stay apart: six separate two-triangle squares.
  const SurfaceMesh raw = readMesh(path, ReadOptions{false});
  CHECK(raw.numVertices() == 24);
  CHECK(raw.numComponents() == 6);
  CHECK(raw.boundaryLoops().size() == 6);
}

TEST_CASE("off: comments, colours and polygons of any size") {
  TempDir tmp;
  // A square pyramid: the base is one quad (fan-split), the colour values per vertex (4) and per
  // face (3) follow the coordinates and indices and must be skipped.
  const std::string path = tmp.write("pyramid.off",
                                     "COFF\n# square pyramid\n\n5 5 8\n"
                                     "0 0 0 255 0 0 255\n1 0 0 255 0 0 255\n1 1 0 0 255 0 255\n0 1 0 0 0 255 255\n"
                                     "0.5 0.5 1 9 9 9 9\n"
                                     "4 0 3 2 1 0.5 0.5 0.5\n3 0 1 4\n3 1 2 4   # comment\n3 2 3 4\n3 3 0 4\n");
  ReadInfo info;
  const SurfaceMesh m = readMesh(path, {}, &info);
  CHECK(m.numVertices() == 5);
  CHECK(m.numFaces() == 6);
  CHECK(info.rawFaces == 5);
  CHECK(closed(m));
  const std::vector<Triangle> expected = {{0, 3, 2}, {0, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  CHECK(m.triangles() == expected);
  CHECK(m.position(Vertex(4)) == Vec3(0.5, 0.5, 1));
  CHECK(signedVolume(m) == doctest::Approx(1.0 / 3.0));

  // Counts on the header line, plain OFF.
  const std::string inline_ = tmp.write("inline.off", "OFF 4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  CHECK(readMesh(inline_).numFaces() == 4);
}

TEST_CASE("ply: ascii and binary in both byte orders, mixed types, skipped properties and elements") {
  TempDir tmp;
  std::string ascii = plyTetrahedron("ascii");
  ascii += "0 200 0 0 2 0.25 0.75\n1 200 0 0 2 0.25 0.75\n0 200 1 0 2 0.25 0.75\n0 200 0 1 2 0.25 0.75\n0 1\n";
  for (const Triangle& t : kTetFaces)
    ascii += "7 3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + " -1\n";
  const std::string paths[3] = {tmp.write("ascii.ply", ascii), tmp.write("le.ply", binaryPly(false)),
                                tmp.write("be.ply", binaryPly(true))};
  for (const std::string& path : paths) {
    CAPTURE(path);
    ReadInfo info;
    const SurfaceMesh m = readMesh(path, {}, &info);
    CHECK(m.numVertices() == 4);
    CHECK(m.numFaces() == 4);
    CHECK(info.rawFaces == 4);
    CHECK(closed(m));
    CHECK(m.triangles() == kTetFaces);
    CHECK(m.position(Vertex(1)) == Vec3(1, 0, 0));
    CHECK(m.position(Vertex(2)) == Vec3(0, 1, 0));
    CHECK(m.position(Vertex(3)) == Vec3(0, 0, 1));
  }
}

TEST_CASE("gltf: interleaved buffer, u16 indices, nested node transforms with a mirror") {
  TempDir tmp;
  // A tetrahedron with a vertex per face corner (12), position and normal interleaved with a
  // 24-byte stride. The parent node mirrors x (negative determinant): without reversing the
  // winding the mesh would come out inside-out.
  const Vec3 p[4] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const float s = float(1 / std::sqrt(3.0));
  const glm::vec3 n[4] = {{0, 0, -1}, {0, -1, 0}, {-1, 0, 0}, {s, s, s}};
  Bytes b;
  for (int f = 0; f < 4; ++f)
    for (uint32_t i : kTetFaces[size_t(f)]) {
      for (int k = 0; k < 3; ++k) b.put(float(p[i][k]));
      for (int k = 0; k < 3; ++k) b.put(n[f][k]);
    }
  for (uint16_t i = 0; i < 12; ++i) b.put(i);
  REQUIRE(b.s.size() == 312);
  const std::string gltf =
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
  "nodes":[{"matrix":[-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1],"children":[1]},{"translation":[1,2,3],"mesh":0}],
  "meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1},"indices":2}]}],
  "accessors":[{"bufferView":0,"byteOffset":0,"componentType":5126,"count":12,"type":"VEC3","min":[0,0,0],"max":[1,1,1]},
               {"bufferView":0,"byteOffset":12,"componentType":5126,"count":12,"type":"VEC3"},
               {"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}],
  "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":288,"byteStride":24,"target":34962},
                 {"buffer":0,"byteOffset":288,"byteLength":24,"target":34963}],
  "buffers":[{"byteLength":312,"uri":"data:application/octet-stream;base64,)" +
      base64(b.s) + R"("}]})";
  const std::string path = tmp.write("tet.gltf", gltf);
  ReadInfo info;
  const SurfaceMesh m = readMesh(path, {}, &info);
  CHECK(m.numVertices() == 4);
  CHECK(m.numFaces() == 4);
  CHECK(info.rawVertices == 12);
  CHECK(closed(m));
  // World position = mirror(p + (1,2,3)); welded in first-occurrence order A C B D.
  CHECK(m.position(Vertex(0)) == Vec3(-1, 2, 3));
  CHECK(m.position(Vertex(1)) == Vec3(-1, 3, 3));
  CHECK(m.position(Vertex(2)) == Vec3(-2, 2, 3));
  CHECK(m.position(Vertex(3)) == Vec3(-1, 2, 4));
  const std::vector<Triangle> flipped = {{0, 2, 1}, {0, 3, 2}, {0, 1, 3}, {2, 3, 1}};
  CHECK(m.triangles() == flipped);
  CHECK(signedVolume(m) == doctest::Approx(1.0 / 6.0));
  CHECK(info.normalSeamEdges.size() == 6);  // every edge of a flat-shaded tetrahedron

  // As a soup: the file's 12 vertices, normals mirrored by the inverse transpose.
  const RenderMesh soup = readTriangleSoup(path);
  REQUIRE(soup.positions.size() == 12);
  CHECK(soup.indices == std::vector<uint32_t>{0, 2, 1, 3, 5, 4, 6, 8, 7, 9, 11, 10});
  CHECK(soup.normals[0] == glm::vec3(0, 0, -1));
  CHECK(soup.normals[3] == glm::vec3(0, -1, 0));
  CHECK(soup.normals[6] == glm::vec3(1, 0, 0));
  CHECK(soup.normals[9].x == doctest::Approx(-s));
  CHECK(soup.normals[9].y == doctest::Approx(s));
  CHECK(glm::length(soup.normals[9]) == doctest::Approx(1.0));
}

TEST_CASE("gltf: strips and fans without indices, root nodes when there is no scene") {
  TempDir tmp;
  // The unit square twice: as a strip (0 1 2 3, every other triangle reversed to keep the
  // winding) and, one unit higher, as a fan (0 1 3 2 around corner 0).
  Bytes b;
  const float strip[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  const float fan[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (const auto& p : strip)
    for (float x : p) b.put(x);
  for (const auto& p : fan)
    for (float x : p) b.put(x);
  const std::string gltf =
      R"({"asset":{"version":"2.0"},
  "nodes":[{"mesh":0},{"mesh":1,"translation":[0,0,1]}],
  "meshes":[{"primitives":[{"attributes":{"POSITION":0},"mode":5}]},{"primitives":[{"attributes":{"POSITION":1},"mode":6}]}],
  "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
               {"bufferView":0,"byteOffset":48,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
  "bufferViews":[{"buffer":0,"byteLength":96}],
  "buffers":[{"byteLength":96,"uri":"data:application/octet-stream;base64,)" +
      base64(b.s) + R"("}]})";
  const std::string path = tmp.write("strips.gltf", gltf);
  ReadInfo info;
  const SurfaceMesh m = readMesh(path, {}, &info);
  CHECK(m.numVertices() == 8);
  CHECK(m.numComponents() == 2);
  CHECK(info.rawFaces == 4);
  CHECK(info.normalSeamEdges.empty());  // no NORMAL attribute
  const std::vector<Triangle> expected = {{0, 1, 2}, {2, 1, 3}, {5, 6, 4}, {6, 7, 4}};
  CHECK(m.triangles() == expected);
  CHECK(m.position(Vertex(6)) == Vec3(1, 1, 1));
  for (uint32_t f = 0; f < 4; ++f) CHECK(m.faceNormal(Face(f)) == Vec3(0, 0, 1));
}

TEST_CASE("writers: OBJ and GLB round trip exactly through readTriangleSoup and are deterministic") {
  TempDir tmp;
  // Floats that a fixed-precision writer would damage: 0.1, a denormal, a huge value, -0.
  RenderMesh rm;
  rm.positions = {{0.1f, -0.0f, 3.4e38f}, {1e-40f, 1.0f / 3.0f, -7.25f}, {123456.789f, 2e-8f, 1.0f}, {5, 6, 7}};
  rm.normals = {{0, 0, 1}, {0.6f, 0.8f, 0}, {-1, 0, 0}, {1.0f / 3.0f, 2.0f / 3.0f, 2.0f / 3.0f}};
  rm.indices = {0, 1, 2, 2, 1, 3};
  for (const char* name : {"m.obj", "m.glb", "M.GLB"}) {
    CAPTURE(name);
    const std::string path = tmp.path(name);
    writeMesh(path, rm);
    const std::string first = fileBytes(path);
    writeMesh(path, rm);
    CHECK(fileBytes(path) == first);
    const RenderMesh back = readTriangleSoup(path);
    CHECK(back.positions == rm.positions);
    CHECK(back.normals == rm.normals);
    CHECK(back.indices == rm.indices);
    CHECK(std::bit_cast<uint32_t>(back.positions[0].y) == std::bit_cast<uint32_t>(-0.0f));
  }
  // No temporary files are left behind.
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(tmp.dir)) files += e.is_regular_file();
  CHECK(files == 3);

  // The GLB layout: 12-byte header, JSON chunk padded to 4, then the BIN chunk.
  const std::string glb = fileBytes(tmp.path("m.glb"));
  REQUIRE(glb.size() > 28);
  CHECK(glb.compare(0, 4, "glTF") == 0);
  uint32_t length, jsonLength;
  std::memcpy(&length, glb.data() + 8, 4);
  std::memcpy(&jsonLength, glb.data() + 12, 4);
  CHECK(length == glb.size());
  CHECK(jsonLength % 4 == 0);
  CHECK(glb.compare(16, 4, "JSON") == 0);
  CHECK(glb.find("\"generator\":\"gim\"") != std::string::npos);
  CHECK(glb.compare(20 + jsonLength + 4, 4, std::string("BIN\0", 4)) == 0);
}

TEST_CASE("toRenderMesh and readMesh of a written GLB") {
  TempDir tmp;
  const std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const SurfaceMesh tet = SurfaceMesh::build(p, kTetFaces, "tet");
  const RenderMesh rm = toRenderMesh(tet);
  CHECK(rm.positions.size() == 4);
  CHECK(rm.indices == std::vector<uint32_t>{0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3});
  for (uint32_t v = 0; v < 4; ++v) CHECK(rm.normals[v] == glm::vec3(tet.vertexNormal(Vertex(v))));
  // The corner at the origin sees three right angles: its normal is -(1,1,1)/sqrt(3).
  CHECK(rm.normals[0].x == doctest::Approx(-1 / std::sqrt(3.0)));
  const std::string path = tmp.path("tet.glb");
  writeMesh(path, rm);
  const SurfaceMesh back = readMesh(path);
  CHECK(back.positions() == p);
  CHECK(back.triangles() == kTetFaces);
}

TEST_CASE("readTriangleSoup keeps degenerate triangles and uses face normals where the file has none") {
  TempDir tmp;
  // Triangle 2 repeats a vertex: readMesh must reject it, the soup reader must not.
  const std::string path = tmp.write("soup.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n2 0 0\n3 0 1 2\n3 0 1 3\n");
  const RenderMesh soup = readTriangleSoup(path);
  REQUIRE(soup.positions.size() == 6);  // one vertex per corner
  CHECK(soup.indices == std::vector<uint32_t>{0, 1, 2, 3, 4, 5});
  CHECK(soup.normals[0] == glm::vec3(0, 0, 1));
  CHECK(soup.normals[5] == glm::vec3(0, 0, 0));
  expectReadError(path, ErrorKind::DegenerateFace, {"face 1"});
}

TEST_CASE("bad input: every failure names the file and where") {
  TempDir tmp;
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  // Three faces on the edge 1-2.
  expectReadError(tmp.write("nm_edge.obj", tri + "v 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n"), ErrorKind::NonManifoldEdge,
                  {"line 8", "(1, 2)"});
  // Bowtie: two triangles that touch only at file vertex 3.
  expectReadError(tmp.write("bowtie.obj", "v 0 0 0\nv 1 0 0\nv 0.5 0.5 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 3 4 5\n"),
                  ErrorKind::NonManifoldVertex, {"vertex 3"});
  // The second face runs along 1 -> 2 in the same direction as the first.
  expectReadError(tmp.write("orient.obj", tri + "v 1 1 1\nf 1 2 3\nf 1 2 4\n"), ErrorKind::InconsistentOrientation,
                  {"line 6", "line 5"});
  // Collinear corners; and two distinct file vertices that weld into one.
  expectReadError(tmp.write("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"), ErrorKind::DegenerateFace, {"line 4"});
  expectReadError(tmp.write("weld.obj", "v 0 0 0\nv 1 0 0\nv 0 0 0\nf 1 2 3\n"), ErrorKind::DegenerateFace,
                  {"line 4", "vertex 1"});
  expectReadError(tmp.write("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"), ErrorKind::NonFinite, {"line 2"});
  expectReadError(tmp.write("range.obj", tri + "f 1 2 9\n"), ErrorKind::IndexOutOfRange, {"line 4", "9"});
  expectReadError(tmp.write("relative.obj", tri + "f -1 -2 -4\n"), ErrorKind::IndexOutOfRange, {"line 4", "-4"});
  expectReadError(tmp.write("zero.obj", tri + "f 0 1 2\n"), ErrorKind::IndexOutOfRange, {"line 4"});
  expectReadError(tmp.write("normal.obj", tri + "vn 0 0 1\nf 1//1 2//2 3//1\n"), ErrorKind::IndexOutOfRange,
                  {"line 5", "normal"});
  expectReadError(tmp.write("number.obj", "v 1.0 abc 2\n"), ErrorKind::Parse, {"line 1", "abc"});
  expectReadError(tmp.write("number2.obj", tri + "f 1 2 3x\n"), ErrorKind::Parse, {"line 4"});
  expectReadError(tmp.write("short.obj", tri + "f 1 2\n"), ErrorKind::Parse, {"line 4"});
  expectReadError(tmp.write("empty.obj", ""), ErrorKind::EmptyMesh, {"empty"});
  expectReadError(tmp.write("empty.off", ""), ErrorKind::EmptyMesh, {"empty"});
  expectReadError(tmp.path("missing.obj"), ErrorKind::Io, {"cannot open"});
  expectReadError(tmp.write("mesh.stl", "solid"), ErrorKind::InvalidArgument, {"'.stl'"});
  expectReadError(tmp.path("noext"), ErrorKind::InvalidArgument, {"extension"});

  // OFF: the polygon number survives fan splitting (face 1 is the third triangle).
  expectReadError(tmp.write("poly.off", "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 2 0\n4 0 1 2 3\n3 0 2 4\n"),
                  ErrorKind::DegenerateFace, {"face 1"});
  expectReadError(tmp.write("trunc.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n"), ErrorKind::Io, {"truncated"});
  expectReadError(tmp.write("range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"), ErrorKind::IndexOutOfRange,
                  {"face 0", "3"});
  expectReadError(tmp.write("header.off", "4OFF\n"), ErrorKind::Parse, {"header"});

  // PLY: binary data cut short, bad index, bad header.
  const std::string le = binaryPly(false);
  expectReadError(tmp.write("trunc.ply", le.substr(0, le.size() - 3)), ErrorKind::Io, {"truncated", "face"});
  expectReadError(tmp.write("header_only.ply", plyTetrahedron("binary_big_endian")), ErrorKind::Io, {"truncated", "vertex"});
  expectReadError(tmp.write("range.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                         "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                         "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n"),
                  ErrorKind::IndexOutOfRange, {"face 0", "5"});
  expectReadError(tmp.write("bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float128 x\nend_header\n"),
                  ErrorKind::Parse, {"float128"});
  expectReadError(tmp.write("notply.ply", "hello\n"), ErrorKind::Parse, {"ply"});

  // GLB: cut short, and garbage.
  RenderMesh rm;
  rm.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  rm.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  rm.indices = {0, 1, 2};
  writeMesh(tmp.path("good.glb"), rm);
  const std::string glb = fileBytes(tmp.path("good.glb"));
  expectReadError(tmp.write("trunc.glb", glb.substr(0, glb.size() - 8)), ErrorKind::Io, {"truncated"});
  expectReadError(tmp.write("tiny.glb", glb.substr(0, 10)), ErrorKind::Parse, {"magic"});
  expectReadError(tmp.write("garbage.glb", std::string(64, 'x')), ErrorKind::Parse, {"glTF"});
  std::string badJson = glb;
  badJson[20] = '#';  // the JSON chunk no longer parses
  expectReadError(tmp.write("json.glb", badJson), ErrorKind::Parse, {});
  expectReadError(tmp.write("bad.gltf", "{\"asset\":{\"version\":\"2.0\"},\"accessors\":[{\"bufferView\":0,\"componentType\":5126,"
                                        "\"count\":1,\"type\":\"VEC3\",\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":0,"
                                        "\"componentType\":5125},\"values\":{\"bufferView\":0}}}],\"meshes\":[{\"primitives\":"
                                        "[{\"attributes\":{\"POSITION\":0}}]}],\"nodes\":[{\"mesh\":0}],"
                                        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":12}],\"buffers\":[{\"byteLength\":12,"
                                        "\"uri\":\"data:application/octet-stream;base64,BQAAAAAAAAAAAAAA\"}]}"),
                  ErrorKind::Parse, {"accessor 0: sparse index 5 (entry 0) is not below 1"});
}

TEST_CASE("writers: bad meshes and unwritable paths fail cleanly") {
  TempDir tmp;
  RenderMesh rm;
  rm.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  rm.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  rm.indices = {0, 1, 3};
  const std::string obj = tmp.path("bad.obj");
  expectError([&] { writeMesh(obj, rm); }, ErrorKind::InvalidArgument, obj, {"index 3"});
  rm.indices = {0, 1, 2};
  const std::string stl = tmp.path("out.stl");
  expectError([&] { writeMesh(stl, rm); }, ErrorKind::InvalidArgument, stl, {"'.stl'"});
  const std::string nowhere = tmp.path("no/such/folder/out.obj");
  expectError([&] { writeMesh(nowhere, rm); }, ErrorKind::Io, nowhere, {});
  // A folder where the file should go: the rename fails and the temporary file is removed.
  fs::create_directories(tmp.path("taken.obj/inner"));
  const std::string taken = tmp.path("taken.obj");
  expectError([&] { writeFileAtomic(taken, "x"); }, ErrorKind::Io, taken, {});
  size_t entries = 0;
  for (const auto& e : fs::directory_iterator(tmp.dir)) entries += e.path().filename().string().find(".tmp-") != std::string::npos;
  CHECK(entries == 0);
}

TEST_CASE("shared data: glTF samples, fandisk, and a non-manifold STL conversion (skipped without ../shared/data)" *
          doctest::skip(!std::filesystem::exists(sharedData()))) {
  const fs::path data = sharedData();
  for (const char* name : {"gltf/BoxTextured/BoxTextured.gltf", "gltf/BoxInterleaved/BoxInterleaved.glb"}) {
    CAPTURE(name);
    ReadInfo info;
    const SurfaceMesh m = readMesh((data / name).string(), {}, &info);
    CHECK(m.numVertices() == 8);
    CHECK(m.numFaces() == 12);
    CHECK(m.boundaryLoops().empty());
    CHECK(info.rawVertices == 24);
    CHECK(info.normalSeamEdges.size() == 12);
  }
  CHECK(readMesh((data / "gltf/Duck/Duck.glb").string()).numVertices() == 2108);
  const SurfaceMesh fandisk = readMesh((data / "models/fandisk.off").string());
  CHECK(fandisk.numVertices() == 6475);
  CHECK(fandisk.numFaces() == 12946);
  const std::string block = (data / "models/trimesh_angle_block.obj").string();
  try {
    readMesh(block);
    FAIL("trimesh_angle_block.obj must be rejected");
  } catch (const Error& e) {
    const std::string m = e.what();
    CHECK_MESSAGE((e.kind() == ErrorKind::NonManifoldEdge || e.kind() == ErrorKind::NonManifoldVertex), m);
    CHECK_MESSAGE(m.rfind(block + ": ", 0) == 0, m);
    CHECK_MESSAGE(m.find("non-manifold") != std::string::npos, m);
  }
}

// ---- Hostile input (issue 10 §3): each case below is a finding of the sanitizer run ----

TEST_CASE("obj: the most negative index is out of range, not a negation overflow") {
  TempDir tmp;
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  // -LLONG_MIN overflows; Release blamed "vertex index 4" for this face.
  expectReadError(tmp.write("llmin.obj", tri + "f -9223372036854775808 2 3\n"), ErrorKind::IndexOutOfRange,
                  {"line 4: vertex index -9223372036854775808 out of range (3 defined so far)"});
  expectReadError(tmp.write("llmin_vn.obj", tri + "vn 0 0 1\nf 1//-9223372036854775808 2//1 3//1\n"),
                  ErrorKind::IndexOutOfRange, {"line 5: normal index -9223372036854775808 out of range (1 defined so far)"});
  // The largest positive index that still fits, and the first one that does not.
  expectReadError(tmp.write("big.obj", tri + "f 1 2 4294967295\n"), ErrorKind::IndexOutOfRange,
                  {"line 4: vertex index 4294967295 out of range (3 vertices)"});
  expectReadError(tmp.write("bigger.obj", tri + "f 1 2 4294967296\n"), ErrorKind::IndexOutOfRange,
                  {"line 4: vertex index 4294967296 out of range"});
  // Relative indices at the edge of what is defined.
  CHECK(readMesh(tmp.write("rel.obj", tri + "f -3 -2 -1\n")).numFaces() == 1);
}

TEST_CASE("readers take regular files only: FIFOs, devices and directories fail at once") {
  TempDir tmp;
  const std::string fifo = tmp.path("pipe.obj");
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  // Without the check the read blocks forever (no writer ever opens the FIFO).
  expectReadError(fifo, ErrorKind::Io, {"is not a regular file"});
  expectError([&] { readTriangleSoup(fifo); }, ErrorKind::Io, fifo, {"is not a regular file"});
  // /dev/zero behind a symbolic link: read without end before.
  const std::string zero = tmp.path("zero.off");
  fs::create_symlink("/dev/zero", zero);
  expectReadError(zero, ErrorKind::Io, {"is not a regular file"});
  fs::create_directories(tmp.path("folder.ply"));
  expectReadError(tmp.path("folder.ply"), ErrorKind::Io, {"is a directory, not a file"});
  // A sparse file one byte over the 4 GiB limit: refused from its size, nothing is read.
  const std::string huge = tmp.path("huge.obj");
  std::ofstream(huge).close();
  fs::resize_file(huge, (uint64_t(4) << 30) + 1);
  expectReadError(huge, ErrorKind::Io, {"is larger than the 4 GiB limit"});

  // The --sharp-edges file: the same checks.
  expectError([&] { readEdgeList(fifo); }, ErrorKind::Io, fifo, {"is not a regular file"});
  expectError([&] { readEdgeList(zero); }, ErrorKind::Io, zero, {"is not a regular file"});
  expectError([&] { readEdgeList(tmp.path("folder.ply")); }, ErrorKind::Io, tmp.path("folder.ply"), {"is a directory, not a file"});
  expectError([&] { readEdgeList(huge); }, ErrorKind::Io, huge, {"is larger than the 4 GiB limit"});
  expectError([&] { readEdgeList(tmp.path("missing.txt")); }, ErrorKind::Io, tmp.path("missing.txt"), {"cannot open edge list"});
  CHECK(readEdgeList(tmp.write("edges.txt", "# a b\n1 2\n\n3 4 # last, no newline")) ==
        std::vector<std::pair<uint32_t, uint32_t>>{{1, 2}, {3, 4}});
}

TEST_CASE("counts the file cannot hold are refused before anything is reserved") {
  TempDir tmp;
  // 19 bytes that reserved 48 GiB of vertices.
  expectReadError(tmp.write("huge.off", "OFF\n2147483648 1 0"), ErrorKind::Io,
                  {"truncated file: line 2: vertex or face count exceeds file size (2147483648 vertices and 1 faces"});
  expectReadError(tmp.write("faces.off", "OFF\n3 99999999999 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"), ErrorKind::Io,
                  {"count exceeds file size"});
  // The smallest possible records, without a final newline, fit exactly.
  CHECK(readMesh(tmp.write("tight.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2")).numFaces() == 1);

  const std::string header = "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
                             "property float z\nend_header\n0 0 0\n";
  expectReadError(tmp.write("huge.ply", header), ErrorKind::Io,
                  {"truncated file: header: element 'vertex' count 4000000000 exceeds file size (6 bytes of data)"});
  // Binary: exact element sizes. Three floats per vertex, a uchar count per face: 3 vertices
  // and one face of 3 uint indices are 36 + 13 bytes; one vertex more does not fit.
  auto binary = [](int vertices) {
    Bytes b{false, "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(vertices) +
                       "\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
                       "property list uchar uint vertex_indices\nend_header\n"};
    for (const float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) b.put(v);
    b.put(uint8_t(3));
    for (uint32_t i = 0; i < 3; ++i) b.put(i);
    return b.s;
  };
  CHECK(readMesh(tmp.write("exact.ply", binary(3))).numFaces() == 1);
  // 4 * 12 + 1 = 49 bytes needed at least, 49 there: passes the count check; the fourth vertex
  // takes the face's first 12 bytes and the face's count is the last byte, 0.
  expectReadError(tmp.write("four.ply", binary(4)), ErrorKind::Parse, {"face 0 has 0 vertices (at least 3 needed)"});
  expectReadError(tmp.write("five.ply", binary(5)), ErrorKind::Io,
                  {"truncated file: header: element 'vertex' count 5 exceeds file size (49 bytes of data)"});
  // Elements after the vertices count too.
  std::string late = binary(3);
  late.replace(late.find("element face 1"), 14, "element face 50");
  expectReadError(tmp.write("late.ply", late), ErrorKind::Io, {"element 'face' count 50 exceeds file size"});
}

TEST_CASE("coordinates beyond float range are refused at read time") {
  TempDir tmp;
  const std::string rest = "v 0 1 0\nv 0 0 1\nf 1 2 3\n";
  expectReadError(tmp.write("big.obj", "v 1e39 0 0\n" + rest), ErrorKind::NonFinite,
                  {"line 1: vertex 1: coordinate beyond float range"});
  // 1e308 used to overflow the face area and be called a degenerate face.
  expectReadError(tmp.write("huge.obj", "v 0 0 0\nv 1e308 0 0\nv 0 1e308 0\nf 1 2 3\n"), ErrorKind::NonFinite,
                  {"line 2: vertex 2: coordinate beyond float range"});
  // FLT_MAX itself is a float.
  CHECK(readMesh(tmp.write("max.obj", "v 3.4028234663852886e38 0 0\nv 0 3.4028234663852886e38 0\n"
                                      "v 0 0 -3.4028234663852886e38\nf 1 2 3\n"))
            .numVertices() == 3);
  expectReadError(tmp.write("normal.obj", "vn 0 0 1e40\n"), ErrorKind::NonFinite, {"line 1: normal 1: value beyond float range"});
  expectReadError(tmp.write("nan_normal.obj", "vn 0 nan 1\n"), ErrorKind::NonFinite, {"line 1: normal 1: non-finite value"});
  expectReadError(tmp.write("big.off", "OFF\n3 1 0\n0 0 0\n-1e300 0 0\n0 1 0\n3 0 1 2\n"), ErrorKind::NonFinite,
                  {"line 4: vertex 1: coordinate beyond float range"});
  Bytes b{false, "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
                 "property double z\nend_header\n"};
  b.put(0.0);
  b.put(1e308);
  b.put(0.0);
  expectReadError(tmp.write("big.ply", b.s), ErrorKind::NonFinite, {"vertex 0: coordinate beyond float range"});
}

namespace {

// Twice the signed area of triangle t of `m` seen from +z.
double doubleAreaZ(const RenderMesh& m, size_t t) {
  const glm::vec3 a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]], c = m.positions[m.indices[3 * t + 2]];
  return double(b.x - a.x) * double(c.y - a.y) - double(b.y - a.y) * double(c.x - a.x);
}

// An OBJ of one face through `corners` (in the z = 0 plane).
std::string polygonObj(const std::vector<glm::dvec2>& corners) {
  std::string obj;
  char line[96];
  for (const glm::dvec2& p : corners) {
    std::snprintf(line, sizeof line, "v %.17g %.17g 0\n", p.x, p.y);
    obj += line;
  }
  obj += "f";
  for (size_t i = 0; i < corners.size(); ++i) obj.append(" ").append(std::to_string(i + 1));
  return obj + "\n";
}

}  // namespace

TEST_CASE("polygons of more than 4 corners are ear-clipped, not fanned") {
  TempDir tmp;
  // A collinear corner next to corner 0: the fan's first triangle (1 2 3) has no area and the
  // mesh was refused as degenerate.
  const std::string flat = tmp.write("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nf 1 2 3 4 5\n");
  const SurfaceMesh pentagon = readMesh(flat);
  CHECK(pentagon.numFaces() == 3);
  for (uint32_t f = 0; f < 3; ++f) CHECK(glm::dot(pentagon.faceNormal(Face(f)), Vec3(0, 0, 1)) == doctest::Approx(1.0));

  // A star of 2000 corners (radius 1 and 0.5 in turn): the fan from corner 0 covers the star's
  // outside with triangles of both orientations. Ear clipping: n - 2 triangles, every one
  // counter-clockwise, whose areas add up to the star's (so none overlap).
  const size_t n = 2000;
  std::vector<glm::dvec2> star;
  for (size_t i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * double(i) / double(n), r = i % 2 ? 0.5 : 1.0;
    star.push_back({r * std::cos(a), r * std::sin(a)});
  }
  double starArea = 0;
  for (size_t i = 0; i < n; ++i) starArea += star[i].x * star[(i + 1) % n].y - star[(i + 1) % n].x * star[i].y;
  const std::string starPath = tmp.write("star.obj", polygonObj(star));
  const RenderMesh soup = readTriangleSoup(starPath);
  REQUIRE(soup.indices.size() == 3 * (n - 2));
  double sum = 0;
  size_t inverted = 0;
  for (size_t t = 0; t < n - 2; ++t) {
    const double a = doubleAreaZ(soup, t);
    inverted += a <= 0;
    sum += a;
  }
  CHECK(inverted == 0);
  CHECK(sum == doctest::Approx(starArea).epsilon(1e-6));
  CHECK(readMesh(starPath).boundaryLoops().size() == 1);

  // A clockwise comb of 300 teeth (half its corners reflex, long ears along its back): every
  // triangle clockwise too, the areas add up to the comb's, 10 * 300 / 2 + 300 * 1.
  std::vector<glm::dvec2> comb;
  for (int i = 0; i < 300; ++i) {
    comb.push_back({i, 0});
    comb.push_back({i + 0.5, 10});
  }
  for (const glm::dvec2 p : {glm::dvec2(300, 0), glm::dvec2(300, -1), glm::dvec2(0, -1)}) comb.push_back(p);
  const RenderMesh combSoup = readTriangleSoup(tmp.write("comb.obj", polygonObj(comb)));
  REQUIRE(combSoup.indices.size() == 3 * (comb.size() - 2));
  double combSum = 0;
  size_t combWrong = 0;
  for (size_t t = 0; t < comb.size() - 2; ++t) {
    const double a = doubleAreaZ(combSoup, t);
    combWrong += a >= 0;
    combSum += a;
  }
  CHECK(combWrong == 0);
  CHECK(combSum == doctest::Approx(-2 * (10 * 300 / 2.0 + 300)).epsilon(1e-9));

  // A regular 1000-gon (the planar cap that failed to bake): on a circle every triangulation has
  // the same smallest angle (180/n degrees, at each ear), so what matters is how the triangles
  // are arranged. The fan gives corner 0 all 998 triangles; ear clipping spreads them.
  const size_t m = 1000;
  std::vector<glm::dvec2> circle;
  for (size_t i = 0; i < m; ++i) circle.push_back({std::cos(2 * std::numbers::pi * double(i) / double(m)), std::sin(2 * std::numbers::pi * double(i) / double(m))});
  const std::string circlePath = tmp.write("circle.obj", polygonObj(circle));
  const SurfaceMesh disk = readMesh(circlePath);
  REQUIRE(disk.numFaces() == m - 2);
  size_t valence = 0;
  for (uint32_t v = 0; v < disk.numVertices(); ++v) {
    size_t faces = 0;
    for (const Triangle& t : disk.triangles()) faces += t[0] == v || t[1] == v || t[2] == v;
    valence = std::max(valence, faces);
  }
  CAPTURE(valence);
  CHECK(valence <= m / 2);
  for (uint32_t f = 0; f < disk.numFaces(); ++f) CHECK(disk.faceNormal(Face(f)).z > 0.999);

  // Corner normals follow their corners ("f i//i": one normal per vertex survives as it is).
  std::string withNormals = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\n";
  for (int i = 0; i < 5; ++i) withNormals += "vn 0 " + std::to_string(0.1 * i) + " 1\n";
  withNormals += "f 1//1 2//2 3//3 4//4 5//5\n";
  const RenderMesh normals = readTriangleSoup(tmp.write("normals.obj", withNormals));
  REQUIRE(normals.positions.size() == 5);
  for (size_t i = 0; i < 5; ++i) CHECK(normals.normals[i] == glm::vec3(0, float(0.1 * double(i)), 1));
  for (size_t t = 0; t < 3; ++t) CHECK(doubleAreaZ(normals, t) > 0);

  // Labels: every triangle keeps its polygon's line (OBJ) or number (OFF). Corner 5 welds onto
  // corner 1, so the triangle on the polygon side 5-1 is degenerate.
  expectReadError(tmp.write("weld.obj", "v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 2 0\nv 0 0 0\nv 5 5 5\nf 1 2 3 4 5\n"),
                  ErrorKind::DegenerateFace, {"line 7"});
  expectReadError(tmp.write("weld.off", "OFF\n5 2 0\n0 0 0\n2 0 0\n3 1 0\n1 2 0\n0 0 0\n3 0 1 2\n5 0 1 2 3 4\n"),
                  ErrorKind::DegenerateFace, {"face 1"});
  // A polygon that crosses itself has no ears all the way down: it keeps the fan (and the mesh
  // check then reports what is wrong with it, as before).
  const RenderMesh bowtie = readTriangleSoup(tmp.write("bowtie.obj", "v 0 0 0\nv 2 2 0\nv 2 0 0\nv 0 2 0\nv 1 3 0\nf 1 2 3 4 5\n"));
  REQUIRE(bowtie.indices.size() == 9);
}

TEST_CASE("fuzz regression inputs: every reader returns or throws gim::Error") {
  // tests/fuzz/regressions/<harness>/: inputs that once crashed, hung or misbehaved (see the
  // README there); the exact errors are asserted above. Here: no other outcome, for all readers.
  const fs::path root = fs::path(GIM_SOURCE_DIR) / "tests" / "fuzz" / "regressions";
  REQUIRE(fs::is_directory(root));
  size_t reads = 0;
  auto survives = [&](const std::function<void()>& read, const fs::path& p) {
    ++reads;
    try {
      read();
    } catch (const Error&) {
    } catch (const std::exception& e) {
      FAIL_CHECK(p.string() << ": not a gim::Error: " << e.what());
    }
  };
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file()) continue;
    const fs::path& p = entry.path();
    const std::string harness = p.parent_path().filename().string();
    if (harness == "edges") {
      survives([&] { readEdgeList(p.string()); }, p);
    } else if (harness == "obj" || harness == "off" || harness == "ply" || harness == "gltf" || harness == "glb") {
      // The reader goes by extension: read a copy named as its harness says.
      TempDir tmp;
      const std::string copy = tmp.path("input." + harness);
      fs::copy_file(p, copy);
      survives([&] { readMesh(copy); }, p);
      survives([&] { readTriangleSoup(copy); }, p);
    }
  }
  CHECK(reads >= 10);  // 5 mesh files read twice, 1 edge list
}
