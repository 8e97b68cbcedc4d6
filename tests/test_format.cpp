#include <doctest/doctest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <thread>

#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/printable.h"
#include "format/format.h"
#include "gim_conventions.h"
#include "splitmix.h"

using namespace gim;
namespace fs = std::filesystem;

namespace {

float unit(uint64_t& state) { return float(splitmix(state) >> 40) * (1.0f / 16777216.0f); }

// Every field filled with data a float-typed channel could not hold: feature ids above 2^24
// (a float would round them), 0xffffffff, negative zero and subnormal coordinates.
GeometryImage syntheticImage(int width, int height, uint64_t seed) {
  GeometryImage g;
  g.width = width;
  g.height = height;
  const size_t pixels = g.pixels();
  uint64_t s = seed;
  g.position.resize(pixels);
  g.uv.resize(pixels);
  g.normal.resize(pixels * 8);
  g.flags.resize(pixels);
  g.feature.resize(pixels);
  for (size_t p = 0; p < pixels; ++p) {
    g.position[p] = glm::vec3(unit(s) * 4 - 2, unit(s) * 1e-3f, unit(s) * 1e6f);
    g.uv[p] = glm::vec2(unit(s), unit(s));
    for (size_t k = 0; k < 8; ++k) {
      glm::vec3 v(unit(s) - 0.5f, unit(s) - 0.5f, unit(s) + 0.1f);
      g.normal[p * 8 + k] = glm::normalize(v);
    }
    const uint32_t snap = uint32_t(splitmix(s) % 3);
    g.flags[p] = uint32_t(splitmix(s) & (conv::kFlagDiagonalBD | conv::kFlagPass2 | conv::kFlagBoundary)) |
                 (snap << conv::kFlagSnapShift);
    g.feature[p] = snap == conv::kSnapNone ? kInvalid : uint32_t(splitmix(s)) | 0x01000001u;
  }
  g.position[0] = glm::vec3(-0.0f, std::numeric_limits<float>::denorm_min(), 0.0f);
  g.uv[0] = glm::vec2(0, 0);
  g.uv[pixels - 1] = glm::vec2(1, 1);
  g.feature[1] = 0xfffffffeu;
  g.sharpAngleDeg = 33.333333333333336;  // not representable as a float
  g.snapped = false;
  g.source = "models/fandisk copy.obj";
  g.bounds = {glm::vec3(-2, 0, 0), glm::vec3(2, 1e-3f, 1e6f)};
  return g;
}
GeometryImage syntheticImage(int n, uint64_t seed = 1) { return syntheticImage(n, n, seed); }

template <class T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

void spit(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("gim-test-format-" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
  size_t entries() const { return size_t(std::distance(fs::directory_iterator(path), fs::directory_iterator())); }
};

// Reads `src` natively (per-channel types kept) and writes `dst` after `edit` changed the spec
// and the pixel bytes: how the damaged-file cases are made.
using Edit = std::function<void(OIIO::ImageSpec&, std::vector<unsigned char>&)>;
void rewrite(const std::string& src, const std::string& dst, const Edit& edit) {
  auto in = OIIO::ImageInput::open(src);
  REQUIRE(in);
  OIIO::ImageSpec spec = in->spec();
  std::vector<unsigned char> data(spec.image_bytes(true));
  REQUIRE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeUnknown, data.data()));
  in->close();
  edit(spec, data);
  auto out = OIIO::ImageOutput::create(dst);
  REQUIRE(out);
  REQUIRE(out->open(dst, spec));
  REQUIRE(out->write_image(OIIO::TypeUnknown, data.data()));
  REQUIRE(out->close());
}

// Byte offset of channel `name` in pixel (x, y) of a native buffer; every gim channel is 4 bytes.
size_t at(const OIIO::ImageSpec& spec, const char* name, int x, int y) {
  const int c = spec.channelindex(name);
  REQUIRE(c >= 0);
  return (size_t(y) * size_t(spec.width) + size_t(x)) * spec.pixel_bytes(true) + size_t(c) * 4;
}

template <class T>
void poke(std::vector<unsigned char>& data, size_t offset, T value) {
  std::memcpy(data.data() + offset, &value, sizeof(T));
}

void dropChannel(OIIO::ImageSpec& spec, std::vector<unsigned char>& data, const char* name) {
  const int drop = spec.channelindex(name);
  REQUIRE(drop >= 0);
  const size_t oldBytes = spec.pixel_bytes(true);
  std::vector<unsigned char> packed;
  for (size_t p = 0; p < size_t(spec.width) * size_t(spec.height); ++p)
    for (int c = 0; c < spec.nchannels; ++c)
      if (c != drop) packed.insert(packed.end(), data.begin() + long(p * oldBytes + size_t(c) * 4),
                                   data.begin() + long(p * oldBytes + size_t(c) * 4 + 4));
  spec.channelnames.erase(spec.channelnames.begin() + drop);
  if (!spec.channelformats.empty()) spec.channelformats.erase(spec.channelformats.begin() + drop);
  spec.nchannels -= 1;
  data = std::move(packed);
}

// Runs the reader and returns the error it must throw.
Error readError(const std::string& path) {
  try {
    readGeometryImage(path);
  } catch (const Error& e) {
    return e;
  }
  FAIL("reading " << path << " did not throw");
  return Error(ErrorKind::Io, "");
}

void checkError(const std::string& path, ErrorKind kind, const std::string& part) {
  const Error e = readError(path);
  const std::string what = e.what();
  INFO(what);
  CHECK(e.kind() == kind);
  CHECK(what.find(path) == 0);
  CHECK(what.find(part) != std::string::npos);
  CHECK(what.find('\n') == std::string::npos);
}

}  // namespace

TEST_CASE("round trip keeps every array and metadata field bit-exact") {
  TempDir dir;
  // n = 67 is above the reader's 64-row chunk, so a second chunk with a short tail is read.
  for (int n : {2, 5, 67}) {
    const GeometryImage g = syntheticImage(n, uint64_t(n));
    const std::string path = dir.file("a.gim.exr");
    writeGeometryImage(path, g);
    const GeometryImage r = readGeometryImage(path);
    CHECK(r.width == n);
    CHECK(sameBits(r.position, g.position));
    CHECK(sameBits(r.uv, g.uv));
    CHECK(sameBits(r.normal, g.normal));
    CHECK(r.flags == g.flags);
    CHECK(r.feature == g.feature);
    CHECK(r.sharpAngleDeg == g.sharpAngleDeg);
    CHECK(r.snapped == g.snapped);
    CHECK(r.source == g.source);
    CHECK(std::memcmp(&r.bounds, &g.bounds, sizeof(g.bounds)) == 0);
  }
  // Second case: snapped, empty source.
  GeometryImage g = syntheticImage(3, 7);
  g.snapped = true;
  g.source.clear();
  writeGeometryImage(dir.file("b.gim.exr"), g);
  const GeometryImage r = readGeometryImage(dir.file("b.gim.exr"));
  CHECK(r.snapped);
  CHECK(r.source.empty());
  CHECK(r.feature == g.feature);
}

TEST_CASE("the file stores flags and feature as UINT channels and the metadata as attributes") {
  TempDir dir;
  const std::string path = dir.file("a.gim.exr");
  writeGeometryImage(path, syntheticImage(4));
  auto in = OIIO::ImageInput::open(path);
  REQUIRE(in);
  const OIIO::ImageSpec& spec = in->spec();
  CHECK(spec.nchannels == 3 + 2 + 24 + 2);
  CHECK(spec.tile_width == 0);
  CHECK(spec.channelformat(spec.channelindex("flags")) == OIIO::TypeDesc::UINT);
  CHECK(spec.channelformat(spec.channelindex("feature")) == OIIO::TypeDesc::UINT);
  CHECK(spec.channelformat(spec.channelindex("N7.Z")) == OIIO::TypeDesc::FLOAT);
  CHECK(spec.get_string_attribute("compression") == "zip");
  CHECK(spec.get_int_attribute("gim:version") == kFormatVersion);
  CHECK(spec.get_int_attribute("gim:resolution") == 4);
  CHECK(spec.get_int_attribute("gim:snapped") == 0);
  CHECK(spec.get_string_attribute("gim:source") == "models/fandisk copy.obj");
  CHECK(spec.find_attribute("gim:octants") != nullptr);
  in->close();
}

TEST_CASE("the same image gives byte-identical files, also a second later") {
  TempDir dir;
  const GeometryImage g = syntheticImage(9);
  writeGeometryImage(dir.file("a.gim.exr"), g);
  // OIIO stamps DateTime with the clock by default; a write in the next second would differ.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  writeGeometryImage(dir.file("b.gim.exr"), g);
  const std::string a = slurp(dir.file("a.gim.exr"));
  CHECK(a.size() > 100);
  CHECK(a == slurp(dir.file("b.gim.exr")));
  // A rewrite of what was read is the same file too.
  writeGeometryImage(dir.file("c.gim.exr"), readGeometryImage(dir.file("a.gim.exr")));
  CHECK(a == slurp(dir.file("c.gim.exr")));
}

TEST_CASE("oiiotool --info reads the file (skipped without /usr/bin/oiiotool)" * doctest::skip(!std::filesystem::exists("/usr/bin/oiiotool"))) {
  TempDir dir;
  const std::string path = dir.file("a.gim.exr");
  writeGeometryImage(path, syntheticImage(4));
  const std::string out = dir.file("info.txt");
  const std::string cmd = "/usr/bin/oiiotool --info -v '" + path + "' > '" + out + "' 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const std::string info = slurp(out);
  INFO(info);
  CHECK(info.find("4 x    4, 31 channel") != std::string::npos);
  CHECK(info.find("feature (uint)") != std::string::npos);
  CHECK(info.find("gim:version: 2") != std::string::npos);
  CHECK(info.find("gim:sharpAngle") != std::string::npos);
}

TEST_CASE("writes are atomic: a failed write leaves nothing, a good one replaces the file") {
  TempDir dir;
  const GeometryImage g = syntheticImage(4);
  const std::string missing = dir.file("no/such/folder/a.gim.exr");
  try {
    writeGeometryImage(missing, g);
    FAIL("write into a missing folder did not throw");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Io);
    CHECK(std::string(e.what()).find(missing) == 0);
  }
  CHECK(dir.entries() == 0);

  const std::string path = dir.file("a.gim.exr");
  spit(path, "old contents");
  writeGeometryImage(path, g);
  CHECK(dir.entries() == 1);  // no temporary left behind
  CHECK(readGeometryImage(path).feature == g.feature);

  // An image the reader would refuse is not written, and the old file stays.
  const std::string before = slurp(path);
  GeometryImage bad = g;
  bad.normal[5 * 8 + 2] = glm::vec3(0, 0, 0);
  try {
    writeGeometryImage(path, bad);
    FAIL("write of a zero normal did not throw");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidArgument);
    CHECK(std::string(e.what()).find("pixel (1, 1): octant 2 normal") != std::string::npos);
  }
  bad = g;
  bad.feature.pop_back();
  CHECK_THROWS_AS(writeGeometryImage(path, bad), Error);
  CHECK(slurp(path) == before);
  CHECK(dir.entries() == 1);
}

TEST_CASE("damaged and foreign files are refused with the file name and the problem") {
  TempDir dir;
  const std::string good = dir.file("good.gim.exr");
  writeGeometryImage(good, syntheticImage(6));
  const std::string bad = dir.file("bad.gim.exr");

  SUBCASE("missing file") { checkError(dir.file("nothing.gim.exr"), ErrorKind::Io, "no such file"); }
  SUBCASE("a folder") {
    fs::create_directory(bad);
    checkError(bad, ErrorKind::Io, "is a directory");
  }
  SUBCASE("a foreign EXR without gim attributes") {
    OIIO::ImageSpec spec(8, 8, 3, OIIO::TypeDesc::FLOAT);
    std::vector<float> rgb(8 * 8 * 3, 0.5f);
    auto out = OIIO::ImageOutput::create(bad);
    REQUIRE(out->open(bad, spec));
    REQUIRE(out->write_image(OIIO::TypeDesc::FLOAT, rgb.data()));
    REQUIRE(out->close());
    checkError(bad, ErrorKind::Format, "not a gim geometry image (no gim:version attribute)");
  }
  SUBCASE("a tiled EXR") {
    // OpenEXR sizes a tiled part's offset tables by its levels and tiles: refused from the raw header.
    OIIO::ImageSpec spec(8, 8, 3, OIIO::TypeDesc::FLOAT);
    spec.tile_width = spec.tile_height = 4;
    spec.attribute("gim:version", kFormatVersion);
    std::vector<float> rgb(8 * 8 * 3, 0.5f);
    auto out = OIIO::ImageOutput::create(bad);
    REQUIRE(out->open(bad, spec));
    REQUIRE(out->write_image(OIIO::TypeDesc::FLOAT, rgb.data()));
    REQUIRE(out->close());
    checkError(bad, ErrorKind::Format, "a tiled part (gim files hold scanline images only)");
  }
  SUBCASE("a future version") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto&) { s.attribute("gim:version", kCompactFormatVersion + 1); });
    checkError(bad, ErrorKind::Format, "unsupported gim:version 4");
  }
  SUBCASE("a missing channel") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto& d) { dropChannel(s, d, "N3.Y"); });
    checkError(bad, ErrorKind::Format, "missing channel N3.Y");
  }
  SUBCASE("a flags channel stored as float") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto&) {
      s.channelformats[size_t(s.channelindex("flags"))] = OIIO::TypeDesc::FLOAT;
    });
    checkError(bad, ErrorKind::Format, "channel flags is float, expected uint");
  }
  SUBCASE("a missing attribute") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto&) { s.erase_attribute("gim:bboxMax"); });
    checkError(bad, ErrorKind::Format, "missing attribute gim:bboxMax");
  }
  // One row fewer (6 x 5), the pixels cut to match; a v2i gim:resolution of (w, h).
  const auto shorten = [](OIIO::ImageSpec& s, auto& d) {
    s.height = s.width - 1;
    s.full_height = s.height;
    d.resize(s.image_bytes(true));
  };
  const auto v2i = [](OIIO::ImageSpec& s, int w, int h) {
    const int size[2] = {w, h};
    s.attribute("gim:resolution", OIIO::TypeDesc(OIIO::TypeDesc::INT, OIIO::TypeDesc::VEC2), size);
  };
  SUBCASE("a size other than gim:resolution") {
    rewrite(good, bad, shorten);
    checkError(bad, ErrorKind::Format, "gim:resolution 6 does not match the image size 6 x 5");
  }
  SUBCASE("a square image with a v2i gim:resolution") {
    rewrite(good, bad, [&](OIIO::ImageSpec& s, auto&) { v2i(s, 6, 6); });
    checkError(bad, ErrorKind::Format, "gim:resolution is a v2i for a square image");
  }
  SUBCASE("a v2i gim:resolution with its sides swapped") {
    rewrite(good, bad, [&](OIIO::ImageSpec& s, auto& d) {
      shorten(s, d);
      v2i(s, 5, 6);
    });
    checkError(bad, ErrorKind::Format, "gim:resolution 5 x 6 does not match the image size 6 x 5");
  }
  SUBCASE("a mistyped gim:resolution") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto&) { s.attribute("gim:resolution", 6.0f); });
    checkError(bad, ErrorKind::Format, "attribute gim:resolution is not an int or a v2i");
  }
  SUBCASE("NaN position") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto& d) {
      poke(d, at(s, "P.Y", 3, 2), std::numeric_limits<float>::quiet_NaN());
    });
    checkError(bad, ErrorKind::Format, "pixel (3, 2): position is not finite");
  }
  SUBCASE("infinite normal") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto& d) {
      poke(d, at(s, "N0.X", 5, 5), std::numeric_limits<float>::infinity());
    });
    checkError(bad, ErrorKind::Format, "pixel (5, 5): octant 0 normal is not finite");
  }
  SUBCASE("a normal that is not unit") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto& d) {
      poke(d, at(s, "N5.X", 1, 4), 0.0f);
      poke(d, at(s, "N5.Y", 1, 4), 0.0f);
      poke(d, at(s, "N5.Z", 1, 4), 1.002f);  // just past the 1e-3 tolerance
    });
    checkError(bad, ErrorKind::Format, "pixel (1, 4): octant 5 normal has length 1.002");
  }
  SUBCASE("unknown flag bits") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto& d) { poke(d, at(s, "flags", 0, 1), uint32_t(1u << 7)); });
    checkError(bad, ErrorKind::Format, "pixel (0, 1): unknown flag bits 128");
  }
  SUBCASE("snap kind 3 does not exist") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto& d) {
      poke(d, at(s, "flags", 2, 0), uint32_t(conv::kFlagSnapMask << conv::kFlagSnapShift));
    });
    checkError(bad, ErrorKind::Format, "pixel (2, 0): invalid snap kind 3");
  }
  SUBCASE("uv outside the unit square") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto& d) { poke(d, at(s, "uv.V", 4, 3), 1.00001f); });
    checkError(bad, ErrorKind::Format, "pixel (4, 3): uv");
  }
  SUBCASE("truncated file") {
    const std::string bytes = slurp(good);
    spit(bad, bytes.substr(0, bytes.size() / 2));
    checkError(bad, ErrorKind::Format, "bad.gim.exr: ");
  }
  SUBCASE("empty file") {
    spit(bad, "");
    checkError(bad, ErrorKind::Format, "not a readable OpenEXR file");
  }
  SUBCASE("random garbage") {
    uint64_t s = 99;
    std::string bytes(4096, '\0');
    for (char& c : bytes) c = char(splitmix(s) & 0xff);
    spit(bad, bytes);
    checkError(bad, ErrorKind::Format, "not a readable OpenEXR file");
  }
}

// ---- Version 2: scenes ----

namespace {

using Json = nlohmann::ordered_json;

// Bytes that differ from texel to texel and channel to channel, 0 and 255 included.
Rgba8Image patternImage(int width, int height, uint64_t seed) {
  Rgba8Image img;
  img.width = width;
  img.height = height;
  uint64_t s = seed;
  for (int i = 0; i < width * height * 4; ++i) img.rgba.push_back(uint8_t(splitmix(s)));
  img.rgba[0] = 0;
  img.rgba[1] = 255;
  return img;
}

Node trsNode(const char* name, int parent, std::vector<uint32_t> children, int mesh) {
  Node n;
  n.name = name;
  n.parent = parent;
  n.children = std::move(children);
  n.mesh = mesh;
  return n;
}

// 3 charts of different n (the second and third with base-colour images, 17 x 17 and 6 x 4), two
// meshes (mesh 0 instanced twice), 4 nodes (TRS and matrix), 2 materials with no default field.
Scene sampleScene() {
  Scene s;
  s.source = "garage/scene.gltf";
  s.upAxis = 1;
  const int sizes[3] = {3, 5, 9};
  for (int c = 0; c < 3; ++c) {
    Chart chart;
    chart.image = syntheticImage(sizes[c], uint64_t(100 + c));
    chart.image.source = "garage/part " + std::to_string(c) + ".bin";
    chart.image.snapped = c != 1;
    chart.mesh = c == 1 ? 1 : 0;
    chart.material = c == 1 ? 0 : 1;
    s.charts.push_back(std::move(chart));
  }
  s.charts[1].baseColor = patternImage(17, 17, 5);
  s.charts[2].baseColor = patternImage(6, 4, 6);
  s.meshes = {SceneMesh{"hull", {0, 2}}, SceneMesh{"wheel \"ü\"", {1}}};

  Node root = trsNode("root", -1, {1, 2}, -1);
  root.translation = glm::dvec3(1.5, -2.0, 0.1);
  root.rotation = glm::dquat(0.9238795325112867, 0.0, 0.3826834323650898, 0.0);
  root.scale = glm::dvec3(2.0, 0.5, 1.0 / 3.0);
  Node body = trsNode("body", 0, {3}, 0);
  body.hasMatrix = true;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) body.matrix[c][r] = (c == r ? 1.0 : 0.0) + 0.1 * (c * 4 + r + 1) / 7.0;
  Node wheel = trsNode("wheel", 0, {}, 1);
  wheel.translation = glm::dvec3(-0.0, 1e-300, 123456.789);
  Node copy = trsNode("hull copy", 1, {}, 0);
  copy.rotation = glm::dquat(0.5, 0.5, -0.5, 0.5);
  s.nodes = {root, body, wheel, copy};
  s.roots = {0};

  Material paint{"paint", glm::vec4(0.8f, 0.1f, 0.2f, 0.9f), 0.25f, 0.3f, glm::vec3(0.1f, 0.2f, 0.3f), AlphaMode::Mask,
                 0.33f, true};
  Material glass{"glass", glm::vec4(0.1f, 0.2f, 0.3f, 0.4f), 0.7f, 0.05f, glm::vec3(1.0f, 0.5f, 1e-20f),
                 AlphaMode::Blend, 0.75f, true};
  s.materials = {paint, glass};
  REQUIRE(s.structureProblem().empty());
  return s;
}

template <class T>
bool sameBytes(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

void checkSameImage(const GeometryImage& r, const GeometryImage& g) {
  CHECK(r.width == g.width);
  CHECK(r.height == g.height);
  CHECK(sameBits(r.position, g.position));
  CHECK(sameBits(r.uv, g.uv));
  CHECK(sameBits(r.normal, g.normal));
  CHECK(r.flags == g.flags);
  CHECK(r.feature == g.feature);
  CHECK(sameBytes(r.sharpAngleDeg, g.sharpAngleDeg));
  CHECK(r.snapped == g.snapped);
  CHECK(r.source == g.source);
  CHECK(sameBytes(r.bounds, g.bounds));
}

void checkSameScene(const Scene& r, const Scene& s) {
  CHECK(r.source == s.source);
  CHECK(r.upAxis == s.upAxis);
  REQUIRE(r.charts.size() == s.charts.size());
  for (size_t c = 0; c < s.charts.size(); ++c) {
    INFO("chart " << c);
    checkSameImage(r.charts[c].image, s.charts[c].image);
    CHECK(r.charts[c].mesh == s.charts[c].mesh);
    CHECK(r.charts[c].material == s.charts[c].material);
    CHECK(r.charts[c].baseColor.width == s.charts[c].baseColor.width);
    CHECK(r.charts[c].baseColor.height == s.charts[c].baseColor.height);
    CHECK(r.charts[c].baseColor.rgba == s.charts[c].baseColor.rgba);
  }
  REQUIRE(r.meshes.size() == s.meshes.size());
  for (size_t m = 0; m < s.meshes.size(); ++m) {
    CHECK(r.meshes[m].name == s.meshes[m].name);
    CHECK(r.meshes[m].charts == s.meshes[m].charts);
  }
  REQUIRE(r.nodes.size() == s.nodes.size());
  for (size_t i = 0; i < s.nodes.size(); ++i) {
    INFO("node " << i);
    const Node &a = r.nodes[i], &b = s.nodes[i];
    CHECK(a.name == b.name);
    CHECK(a.parent == b.parent);
    CHECK(a.children == b.children);
    CHECK(a.mesh == b.mesh);
    CHECK(a.hasMatrix == b.hasMatrix);
    CHECK(sameBytes(a.matrix, b.matrix));
    CHECK(sameBytes(a.translation, b.translation));
    CHECK(sameBytes(a.rotation, b.rotation));
    CHECK(sameBytes(a.scale, b.scale));
  }
  CHECK(r.roots == s.roots);
  REQUIRE(r.materials.size() == s.materials.size());
  for (size_t i = 0; i < s.materials.size(); ++i) {
    INFO("material " << i);
    const Material &a = r.materials[i], &b = s.materials[i];
    CHECK(a.name == b.name);
    CHECK(sameBytes(a.baseColorFactor, b.baseColorFactor));
    CHECK(sameBytes(a.metallicFactor, b.metallicFactor));
    CHECK(sameBytes(a.roughnessFactor, b.roughnessFactor));
    CHECK(sameBytes(a.emissiveFactor, b.emissiveFactor));
    CHECK(a.alphaMode == b.alphaMode);
    CHECK(sameBytes(a.alphaCutoff, b.alphaCutoff));
    CHECK(a.doubleSided == b.doubleSided);
  }
}

// A version-1 file as the version-1 writer made it (docs/format.md, "Version 1"), written here
// with OIIO directly so the legacy reader is checked against the documented layout, not against
// the new writer.
void writeVersion1(const std::string& path, const GeometryImage& g) {
  std::vector<std::string> names;
  const char* xyz[3] = {"X", "Y", "Z"};
  for (const char* a : xyz) names.push_back(std::string("P.") + a);
  names.push_back("uv.U");
  names.push_back("uv.V");
  for (int k = 0; k < 8; ++k)
    for (const char* a : xyz) names.push_back(std::string("N").append(std::to_string(k)).append(".").append(a));
  names.push_back("flags");
  names.push_back("feature");
  OIIO::ImageSpec spec(g.width, g.width, 31, OIIO::TypeDesc::FLOAT);
  spec.channelnames = names;
  spec.channelformats.assign(31, OIIO::TypeDesc::FLOAT);
  spec.channelformats[29] = spec.channelformats[30] = OIIO::TypeDesc::UINT;
  spec.attribute("compression", "zip");
  spec.attribute("DateTime", "");
  spec.attribute("gim:version", 1);
  spec.attribute("gim:resolution", g.width);
  spec.attribute("gim:sharpAngle", OIIO::TypeDesc::DOUBLE, &g.sharpAngleDeg);
  spec.attribute("gim:snapped", g.snapped ? 1 : 0);
  spec.attribute("gim:source", g.source);
  const OIIO::TypeDesc vec3(OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::VEC3);
  spec.attribute("gim:bboxMin", vec3, &g.bounds[0][0]);
  spec.attribute("gim:bboxMax", vec3, &g.bounds[1][0]);
  std::vector<unsigned char> data;
  for (size_t p = 0; p < g.pixels(); ++p) {
    auto put = [&](const void* v) { data.insert(data.end(), (const unsigned char*)v, (const unsigned char*)v + 4); };
    for (int i = 0; i < 3; ++i) put(&g.position[p][i]);
    for (int i = 0; i < 2; ++i) put(&g.uv[p][i]);
    for (int k = 0; k < 8; ++k)
      for (int i = 0; i < 3; ++i) put(&g.normal[p * 8 + size_t(k)][i]);
    put(&g.flags[p]);
    put(&g.feature[p]);
  }
  auto out = OIIO::ImageOutput::create(path);
  REQUIRE(out);
  REQUIRE(out->open(path, spec));
  REQUIRE(out->write_image(OIIO::TypeUnknown, data.data()));
  REQUIRE(out->close());
}

// Reads every part of `src` natively and writes them to `dst` after `edit(part, spec, pixels)`.
using PartEdit = std::function<void(int, OIIO::ImageSpec&, std::vector<unsigned char>&)>;
void rewriteParts(const std::string& src, const std::string& dst, const PartEdit& edit) {
  auto in = OIIO::ImageInput::open(src);
  REQUIRE(in);
  std::vector<OIIO::ImageSpec> specs;
  std::vector<std::vector<unsigned char>> pixels;
  for (int i = 0; in->seek_subimage(i, 0); ++i) {
    specs.push_back(in->spec());
    pixels.emplace_back(specs.back().image_bytes(true));
    REQUIRE(in->read_image(i, 0, 0, specs.back().nchannels, OIIO::TypeUnknown, pixels.back().data()));
  }
  (void)in->geterror();  // the failed seek past the last part
  in->close();
  for (size_t i = 0; i < specs.size(); ++i) edit(int(i), specs[i], pixels[i]);
  auto out = OIIO::ImageOutput::create(dst);
  REQUIRE(out);
  REQUIRE(out->open(dst, int(specs.size()), specs.data()));
  for (size_t i = 0; i < specs.size(); ++i) {
    if (i > 0) REQUIRE(out->open(dst, specs[i], OIIO::ImageOutput::AppendSubimage));
    REQUIRE(out->write_image(OIIO::TypeUnknown, pixels[i].data()));
  }
  REQUIRE(out->close());
}

// Rewrites part 0's gim:scene after `edit` changed the parsed JSON.
void editJson(const std::string& src, const std::string& dst, const std::function<void(Json&)>& edit) {
  rewriteParts(src, dst, [&](int part, OIIO::ImageSpec& s, auto&) {
    if (part != 0) return;
    Json j = Json::parse(s.get_string_attribute("gim:scene"));
    edit(j);
    s.attribute("gim:scene", j.dump());
  });
}

void checkSceneError(const std::string& path, ErrorKind kind, const std::string& part) {
  try {
    readSceneFile(path);
    FAIL("reading " << path << " did not throw");
  } catch (const Error& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(e.kind() == kind);
    CHECK(what.find(path + ": ") == 0);
    CHECK(what.find(part) != std::string::npos);
    CHECK(what.find('\n') == std::string::npos);
  }
}

void checkWriteError(const std::string& path, const Scene& scene, const std::string& part) {
  try {
    writeSceneFile(path, scene);
    FAIL("writing did not throw");
  } catch (const Error& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(e.kind() == ErrorKind::InvalidArgument);
    CHECK(what.find(path + ": cannot write scene: ") == 0);
    CHECK(what.find(part) != std::string::npos);
  }
  CHECK(!fs::exists(path));
}

// Sets the data window of the `part`-th header of an OpenEXR file to width x height; the bytes
// that follow stay as they were (what a damaged or hostile header looks like).
std::string withDataWindow(std::string bytes, int part, int width, int height) {
  const std::string key("dataWindow\0box2i\0\x10\0\0\0", 21);
  size_t at = 0;
  for (int i = 0; i <= part; ++i) {
    at = bytes.find(key, i == 0 ? 0 : at + 1);
    REQUIRE(at != std::string::npos);
  }
  const int32_t box[4] = {0, 0, width - 1, height - 1};
  std::memcpy(&bytes[at + key.size()], box, sizeof(box));
  return bytes;
}

// `bytes` with the first occurrence of `from` replaced by `to`.
std::string withBytesReplaced(std::string bytes, const std::string& from, const std::string& to) {
  const size_t at = bytes.find(from);
  REQUIRE(at != std::string::npos);
  bytes.replace(at, from.size(), to);
  return bytes;
}

// `bytes` with the chunkCount attribute of part `part` set to `count`.
std::string withChunkCount(std::string bytes, int part, int32_t count) {
  const std::string key("chunkCount\0int\0\x04\0\0\0", 19);
  size_t at = 0;
  for (int i = 0; i <= part; ++i) {
    at = bytes.find(key, i == 0 ? 0 : at + 1);
    REQUIRE(at != std::string::npos);
  }
  std::memcpy(&bytes[at + key.size()], &count, sizeof(count));
  return bytes;
}

long maxRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024;
}

}  // namespace

TEST_CASE("a scene round-trips: charts, base colours, meshes, nodes, materials, bit-exact") {
  TempDir dir;
  const Scene s = sampleScene();
  const std::string path = dir.file("scene.gim.exr");
  writeSceneFile(path, s);
  CHECK(dir.entries() == 1);
  CHECK(readFormatVersion(path) == 2);
  checkSameScene(readSceneFile(path), s);
}

TEST_CASE("a scene file has one part per chart and per base-colour image, the scene JSON on part 0") {
  TempDir dir;
  const std::string path = dir.file("scene.gim.exr");
  writeSceneFile(path, sampleScene());
  auto in = OIIO::ImageInput::open(path);
  REQUIRE(in);
  CHECK(in->spec().get_int_attribute("oiio:subimages") == 5);
  const struct {
    int width, height;
    const char* content;
    int chart;
    const char* name;
  } want[5] = {{3, 3, "geometry", 0, "chart0"},
               {5, 5, "geometry", 1, "chart1"},
               {17, 17, "baseColor", 1, "chart1.baseColor"},
               {9, 9, "geometry", 2, "chart2"},
               {6, 4, "baseColor", 2, "chart2.baseColor"}};
  for (int i = 0; i < 5; ++i) {
    INFO("part " << i);
    REQUIRE(in->seek_subimage(i, 0));
    const OIIO::ImageSpec& spec = in->spec();
    CHECK(spec.width == want[i].width);
    CHECK(spec.height == want[i].height);
    CHECK(spec.get_string_attribute("gim:content") == want[i].content);
    CHECK(spec.get_int_attribute("gim:chart") == want[i].chart);
    CHECK(spec.get_string_attribute("oiio:subimagename") == want[i].name);
    CHECK(spec.get_string_attribute("compression") == "zip");
    CHECK(spec.find_attribute("gim:scene") == (i == 0 ? spec.find_attribute("gim:scene") : nullptr));
    if (std::string(want[i].content) == "baseColor") {
      CHECK(spec.nchannels == 4);
      CHECK(spec.channelformat(spec.channelindex("R")) == OIIO::TypeDesc::UINT);
      CHECK(spec.channelformat(spec.channelindex("A")) == OIIO::TypeDesc::UINT);
    } else {
      CHECK(spec.nchannels == 31);
      CHECK(spec.get_int_attribute("gim:resolution") == want[i].width);
    }
  }
  REQUIRE(in->seek_subimage(0, 0));
  CHECK(in->spec().get_int_attribute("gim:version") == 2);
  CHECK(in->spec().get_int_attribute("gim:mesh") == 0);
  CHECK(in->spec().get_int_attribute("gim:material") == 1);
  const Json j = Json::parse(in->spec().get_string_attribute("gim:scene"));
  CHECK(j["upAxis"] == 1);
  CHECK(j["meshes"][1]["charts"] == Json::array({1}));
  CHECK(j["nodes"][1].contains("matrix"));
  CHECK(!j["nodes"][1].contains("translation"));
  CHECK(j["nodes"][0]["rotation"][1] == 0.3826834323650898);  // glTF order x, y, z, w
  CHECK(j["materials"][1]["alphaMode"] == "BLEND");
  in->close();
}

TEST_CASE("the same scene gives byte-identical files, also a second later and after a read") {
  TempDir dir;
  const Scene s = sampleScene();
  writeSceneFile(dir.file("a.gim.exr"), s);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  writeSceneFile(dir.file("b.gim.exr"), s);
  const std::string a = slurp(dir.file("a.gim.exr"));
  CHECK(a.size() > 1000);
  CHECK(a == slurp(dir.file("b.gim.exr")));
  writeSceneFile(dir.file("c.gim.exr"), readSceneFile(dir.file("a.gim.exr")));
  CHECK(a == slurp(dir.file("c.gim.exr")));
  // writeGeometryImage is the file of singleMeshScene.
  const GeometryImage g = syntheticImage(4);
  writeGeometryImage(dir.file("d.gim.exr"), g);
  writeSceneFile(dir.file("e.gim.exr"), singleMeshScene({g}, g.source));
  CHECK(slurp(dir.file("d.gim.exr")) == slurp(dir.file("e.gim.exr")));
}

TEST_CASE("oiiotool --info -v -a lists every part and the scene attribute (skipped without /usr/bin/oiiotool)" * doctest::skip(!std::filesystem::exists("/usr/bin/oiiotool"))) {
  TempDir dir;
  const std::string path = dir.file("scene.gim.exr");
  writeSceneFile(path, sampleScene());
  const std::string out = dir.file("info.txt");
  const std::string cmd = "/usr/bin/oiiotool --info -v -a '" + path + "' > '" + out + "' 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const std::string info = slurp(out);
  INFO(info);
  CHECK(info.find("5 subimages") != std::string::npos);
  CHECK(info.find("gim:version: 2") != std::string::npos);
  CHECK(info.find("gim:scene: \"{\"source\":\"garage/scene.gltf\"") != std::string::npos);
  CHECK(info.find("chart1.baseColor") != std::string::npos);
  CHECK(info.find("17 x   17, 4 channel, uint") != std::string::npos);
}

TEST_CASE("a version-1 file still reads, as a scene of one chart and as an image") {
  TempDir dir;
  const std::string path = dir.file("old.gim.exr");
  const GeometryImage g = syntheticImage(67, 3);  // above the 64-row chunk
  writeVersion1(path, g);
  CHECK(readFormatVersion(path) == 1);
  checkSameImage(readGeometryImage(path), g);
  const Scene s = readSceneFile(path);
  checkSameScene(s, singleMeshScene({g}, g.source));
  CHECK(s.meshes[0].name == "models/fandisk copy.obj");
  CHECK(s.materials[0].name == "default");
  // Rewritten, it is a version-2 file of the same image.
  writeSceneFile(dir.file("new.gim.exr"), s);
  CHECK(readFormatVersion(dir.file("new.gim.exr")) == 2);
  checkSameImage(readGeometryImage(dir.file("new.gim.exr")), g);
  // Damage is reported as for version 2, without a part (the file has one image).
  rewrite(path, dir.file("bad.gim.exr"), [](OIIO::ImageSpec& s, auto& d) { dropChannel(s, d, "uv.U"); });
  checkSceneError(dir.file("bad.gim.exr"), ErrorKind::Format, "bad.gim.exr: missing channel uv.U");
}

TEST_CASE("readGeometryImage refuses a file of several charts, naming the count") {
  TempDir dir;
  const std::string path = dir.file("scene.gim.exr");
  writeSceneFile(path, sampleScene());
  const Error e = readError(path);
  CHECK(e.kind() == ErrorKind::Format);
  CHECK(std::string(e.what()) == path + ": holds 3 charts; use readSceneFile");
  // One chart with a base colour image is still one chart.
  Scene one = singleMeshScene({syntheticImage(5)}, "x.obj");
  one.charts[0].baseColor = patternImage(17, 17, 1);
  writeSceneFile(path, one);
  checkSameImage(readGeometryImage(path), one.charts[0].image);
}

TEST_CASE("the writer refuses scenes the reader would refuse, and writes nothing") {
  TempDir dir;
  const std::string path = dir.file("s.gim.exr");
  Scene s = sampleScene();
  SUBCASE("no charts") {
    Scene empty;
    empty.materials.push_back(Material{"default"});
    empty.nodes.push_back(trsNode("lamp", -1, {}, -1));
    empty.roots = {0};
    checkWriteError(path, empty, "no charts (a .gim.exr file holds at least one)");
  }
  SUBCASE("a chart of a missing mesh") {
    s.charts[2].mesh = 5;
    checkWriteError(path, s, "chart 2: mesh 5 does not exist");
  }
  SUBCASE("no material") {
    s.materials.clear();
    checkWriteError(path, s, "no material");
  }
  SUBCASE("a non-finite translation") {
    s.nodes[2].translation.y = std::numeric_limits<double>::infinity();
    checkWriteError(path, s, "node 2: translation is not finite");
  }
  SUBCASE("a NaN material factor") {
    s.materials[1].roughnessFactor = std::numeric_limits<float>::quiet_NaN();
    checkWriteError(path, s, "material 1: roughnessFactor is not finite");
  }
  SUBCASE("a name that is not UTF-8") {
    s.meshes[1].name = "bad \xff name";
    checkWriteError(path, s, "mesh 1: name is not valid UTF-8");
  }
  SUBCASE("a base colour image of the wrong byte count") {
    s.charts[1].baseColor.rgba.pop_back();
    checkWriteError(path, s, "chart 1: base colour image has 1155 bytes, expected 1156 for 17 x 17");
  }
  SUBCASE("an invalid geometry image") {
    s.charts[0].image.uv[4].x = 2.0f;
    checkWriteError(path, s, "chart 0: pixel (1, 1): uv");
  }
  SUBCASE("an up axis other than y or z") {
    s.upAxis = 0;
    checkWriteError(path, s, "up axis 0 is not 1 (y) or 2 (z)");
  }
  CHECK(dir.entries() == 0);
}

TEST_CASE("damaged scene files are refused naming the file and the part, in bounded memory") {
  TempDir dir;
  const std::string good = dir.file("good.gim.exr");
  writeSceneFile(good, sampleScene());
  const std::string bad = dir.file("bad.gim.exr");
  // Parts: 0 chart 0, 1 chart 1, 2 chart 1 base colour, 3 chart 2, 4 chart 2 base colour.

  SUBCASE("truncated in the pixels") {
    const std::string bytes = slurp(good);
    spit(bad, bytes.substr(0, bytes.size() * 3 / 4));
    checkSceneError(bad, ErrorKind::Format, ": part ");
  }
  SUBCASE("truncated in the headers") {
    spit(bad, slurp(good).substr(0, 300));
    checkSceneError(bad, ErrorKind::Format, "not a readable OpenEXR file");
  }
  SUBCASE("gim:scene is not JSON") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 0) s.attribute("gim:scene", "{\"source\": ");
    });
    checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): gim:scene: not JSON: ");
  }
  SUBCASE("gim:scene nested absurdly deep") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 0) s.attribute("gim:scene", std::string(100000, '['));
    });
    checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): gim:scene: nested more than 16 deep");
  }
  SUBCASE("a value of the wrong JSON type") {
    editJson(good, bad, [](Json& j) { j["upAxis"] = "y"; });
    checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): gim:scene: upAxis: expected an integer, found string");
  }
  SUBCASE("a float where an index belongs") {
    editJson(good, bad, [](Json& j) { j["nodes"][3]["parent"] = 1.0; });
    checkSceneError(bad, ErrorKind::Format, "gim:scene: nodes[3].parent: expected an integer, found number");
  }
  SUBCASE("a node of a missing mesh") {
    editJson(good, bad, [](Json& j) { j["nodes"][1]["mesh"] = 7; });
    checkSceneError(bad, ErrorKind::Format, "gim:scene: nodes[1].mesh: mesh 7 does not exist (expected -1 to 1)");
  }
  SUBCASE("a mesh of a missing chart") {
    editJson(good, bad, [](Json& j) { j["meshes"][0]["charts"][1] = 3; });
    checkSceneError(bad, ErrorKind::Format, "gim:scene: meshes[0].charts[1]: chart 3 does not exist (expected 0 to 2)");
  }
  SUBCASE("a missing key") {
    editJson(good, bad, [](Json& j) { j["nodes"][2].erase("scale"); });
    checkSceneError(bad, ErrorKind::Format, "gim:scene: nodes[2]: missing key \"scale\"");
  }
  SUBCASE("an unknown key") {
    editJson(good, bad, [](Json& j) { j["materials"][0]["sheen"] = 1.0; });
    checkSceneError(bad, ErrorKind::Format, "gim:scene: materials[0]: unknown key \"sheen\"");
  }
  SUBCASE("a short vector") {
    editJson(good, bad, [](Json& j) { j["materials"][1]["emissiveFactor"].erase(2); });
    checkSceneError(bad, ErrorKind::Format, "gim:scene: materials[1].emissiveFactor: expected 3 numbers, found 2");
  }
  SUBCASE("an unknown alpha mode") {
    editJson(good, bad, [](Json& j) { j["materials"][1]["alphaMode"] = "blend"; });
    checkSceneError(bad, ErrorKind::Format, "gim:scene: materials[1].alphaMode: \"blend\" is not OPAQUE, MASK or BLEND");
  }
  SUBCASE("a hierarchy that is not a forest") {
    editJson(good, bad, [](Json& j) {
      j["nodes"][3]["children"] = Json::array({1});
      j["nodes"][1]["parent"] = 3;
    });
    checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): gim:scene: node ");
  }
  SUBCASE("no materials") {
    editJson(good, bad, [](Json& j) { j["materials"] = Json::array(); });
    checkSceneError(bad, ErrorKind::Format, "gim:scene: materials: empty");
  }
  SUBCASE("a chart referencing a missing mesh") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 3) s.attribute("gim:mesh", 5);
    });
    checkSceneError(bad, ErrorKind::Format, "part 3 (chart 2): gim:mesh 5 does not exist (the scene has 2 meshes)");
  }
  SUBCASE("a chart referencing a missing material") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 1) s.attribute("gim:material", 2);
    });
    checkSceneError(bad, ErrorKind::Format, "part 1 (chart 1): gim:material 2 does not exist (the scene has 2 materials)");
  }
  SUBCASE("a chart missing from its mesh's list") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 1) s.attribute("gim:mesh", 0);
    });
    checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): gim:scene: mesh 1: chart 1 does not belong to it");
  }
  SUBCASE("parts out of order") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 3) s.attribute("gim:chart", 1);
    });
    checkSceneError(bad, ErrorKind::Format, "part 3: geometry of chart 1 where chart 2 was expected");
  }
  SUBCASE("a part without gim:content") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 4) s.erase_attribute("gim:content");
    });
    checkSceneError(bad, ErrorKind::Format, "part 4: missing attribute gim:content");
  }
  SUBCASE("a base-colour value above 255") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto& d) {
      if (part == 2) poke(d, (size_t(4) * 17 + 3) * 16 + size_t(s.channelindex("B")) * 4, uint32_t(300));
    });
    checkSceneError(bad, ErrorKind::Format, "part 2 (chart 1 base colour): pixel (3, 4): channel B is 300, above 255");
  }
  SUBCASE("a base-colour channel missing") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto& d) {
      if (part == 4) dropChannel(s, d, "G");
    });
    checkSceneError(bad, ErrorKind::Format, "part 4 (chart 2 base colour): missing channel G");
  }
  SUBCASE("a geometry value damaged in a later part") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto& d) {
      if (part == 3) poke(d, at(s, "P.Z", 8, 7), std::numeric_limits<float>::infinity());
    });
    checkSceneError(bad, ErrorKind::Format, "part 3 (chart 2): pixel (8, 7): position is not finite");
  }
  SUBCASE("lossy compression") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 1) s.attribute("compression", "pxr24");
    });
    checkSceneError(bad, ErrorKind::Format, "part 1 (chart 1): compression \"pxr24\" is lossy or unknown");
  }
  SUBCASE("a header claiming 8000 x 8000 pixels") {
    spit(bad, withDataWindow(slurp(good), 3, 8000, 8000));
    checkSceneError(bad, ErrorKind::Format, "part 3 (chart 2): 8000 x 8000 pixels need 7568 MiB, more than the limit of 2048 MiB per part");
  }
  SUBCASE("a header claiming 46341 x 46341 pixels") {
    spit(bad, withDataWindow(slurp(good), 4, 46341, 46341));
    checkSceneError(bad, ErrorKind::Format, "part 4 (chart 2 base colour): 46341 x 46341 pixels, more than the limit of 16384 per side");
  }
  SUBCASE("a header claiming more pixels than the file can compress") {
    // 1200 x 1200 x 31 channels is 170 MiB, under the per-part limit: only the file size gives it away.
    spit(bad, withDataWindow(slurp(good), 1, 1200, 1200));
    checkSceneError(bad, ErrorKind::Format, "part 1 (chart 1): the headers describe ");
  }
  SUBCASE("a chunk count no file of this size can index") {
    // OpenEXR sizes a multi-part file's offset tables by chunkCount when it opens the file.
    spit(bad, withChunkCount(slurp(good), 2, 0x7fffffff));
    checkSceneError(bad, ErrorKind::Format, "part 2 (chart 1 base colour): the header claims 2147483647 chunks, more than a file of ");
  }
  SUBCASE("a negative chunk count") {
    spit(bad, withChunkCount(slurp(good), 0, -2));
    checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): negative chunkCount -2 (damaged header)");
  }
  SUBCASE("a name longer than the version field allows") {
    // Without OpenEXR's long-names flag a name has at most 31 bytes; OpenEXR would read a longer
    // one as two fields and everything after it out of step (the fuzzer's 2 GB string).
    spit(bad, withBytesReplaced(slurp(good), std::string("gim:octants\0", 12),
                                std::string("gim:octants_and_a_name_over_31_bytes\0", 37)));
    checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): attribute name or type longer than 31 bytes (damaged or foreign header)");
  }
  SUBCASE("an attribute type gim files do not hold") {
    spit(bad, withBytesReplaced(slurp(good), std::string("gim:flags\0string\0", 17),
                                std::string("gim:flags\0stringvector\0", 23)));
    checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): attribute gim:flags of type stringvector, which gim files do not hold");
  }
  SUBCASE("readGeometryImage of a damaged file") {
    spit(bad, withDataWindow(slurp(good), 0, 8000, 8000));
    checkError(bad, ErrorKind::Format, "part 0 (chart 0): 8000 x 8000 pixels");
  }
  CHECK(maxRssMiB() < 512);
}

// ---- Level-of-detail chains (Chart::lod) ----

namespace {

// Level l + 1 of `g` by taking every other sample of every array (n = (g.width - 1) / 2 + 1).
GeometryImage everyOtherSample(const GeometryImage& g) {
  GeometryImage h = g;
  h.width = h.height = (g.width - 1) / 2 + 1;
  const size_t pixels = h.pixels();
  h.position.resize(pixels);
  h.uv.resize(pixels);
  h.normal.resize(pixels * 8);
  h.flags.resize(pixels);
  h.feature.resize(pixels);
  for (int y = 0; y < h.width; ++y)
    for (int x = 0; x < h.width; ++x) {
      const size_t p = size_t(y) * size_t(h.width) + size_t(x), q = size_t(2 * y) * size_t(g.width) + size_t(2 * x);
      h.position[p] = g.position[q];
      h.uv[p] = g.uv[q];
      for (size_t k = 0; k < 8; ++k) h.normal[p * 8 + k] = g.normal[q * 8 + k];
      h.flags[p] = g.flags[q];
      h.feature[p] = g.feature[q];
    }
  h.updateBounds();
  return h;
}

// A chain of `levels` coarser levels and `tiles` x `tiles` tiles, every bound distinct and finite
// (zero, negative zero, a subnormal and large values included).
LodChain chainOf(const GeometryImage& image, int levels, int tiles, float salt) {
  LodChain lod;
  const GeometryImage* finer = &image;
  for (int l = 0; l < levels; ++l) {
    lod.levels.push_back(everyOtherSample(*finer));
    finer = &lod.levels.back();
  }
  lod.tiles = tiles;
  for (size_t k = 0; k < lod.levelCount() * size_t(tiles) * size_t(tiles); ++k) {
    const float f = float(k);
    lod.bounds.push_back(LodTile{glm::vec3(f * 0.5f - 3.0f + salt, -f * 1e-3f, f * 1e5f + 0.25f), f * 0.125f + salt,
                                 f * 1e-4f, f * 0.1f + 1e-3f});
  }
  lod.bounds[0].center.x = -0.0f;
  lod.bounds[0].error = std::numeric_limits<float>::denorm_min();
  return lod;
}

// sampleScene with chart 1 a 33 x 33 image with levels 17 and 9 and 8 x 8 tiles (its base colour
// stays, so its levels follow a base-colour part) and chart 2 (9 x 9) with levels 5 and 3 and
// 2 x 2 tiles. Parts: 0 chart 0; 1 chart 1, 2 its base colour, 3 level 1, 4 level 2, 5 LOD tiles;
// 6 chart 2, 7 its base colour, 8 level 1, 9 level 2, 10 LOD tiles.
Scene chainScene() {
  Scene s = sampleScene();
  GeometryImage big = syntheticImage(33, 7);
  big.source = s.charts[1].image.source;
  s.charts[1].image = big;
  s.charts[1].lod = chainOf(s.charts[1].image, 2, 8, 0.0f);
  s.charts[2].lod = chainOf(s.charts[2].image, 2, 2, 0.5f);
  REQUIRE(lodProblem(s.charts[1].image, s.charts[1].lod).empty());
  REQUIRE(lodProblem(s.charts[2].image, s.charts[2].lod).empty());
  return s;
}

void checkSameChain(const LodChain& r, const LodChain& s) {
  REQUIRE(r.levels.size() == s.levels.size());
  for (size_t l = 0; l < s.levels.size(); ++l) {
    INFO("level " << l + 1);
    checkSameImage(r.levels[l], s.levels[l]);
  }
  CHECK(r.tiles == s.tiles);
  CHECK(sameBits(r.bounds, s.bounds));
}

// Reads every part of `src` natively, lets `edit` change, add or drop parts, writes `dst`.
using PartsEdit = std::function<void(std::vector<OIIO::ImageSpec>&, std::vector<std::vector<unsigned char>>&)>;
void rewriteAllParts(const std::string& src, const std::string& dst, const PartsEdit& edit) {
  auto in = OIIO::ImageInput::open(src);
  REQUIRE(in);
  std::vector<OIIO::ImageSpec> specs;
  std::vector<std::vector<unsigned char>> pixels;
  for (int i = 0; in->seek_subimage(i, 0); ++i) {
    specs.push_back(in->spec());
    pixels.emplace_back(specs.back().image_bytes(true));
    REQUIRE(in->read_image(i, 0, 0, specs.back().nchannels, OIIO::TypeUnknown, pixels.back().data()));
  }
  (void)in->geterror();
  in->close();
  edit(specs, pixels);
  auto out = OIIO::ImageOutput::create(dst);
  REQUIRE(out);
  REQUIRE(out->open(dst, int(specs.size()), specs.data()));
  for (size_t i = 0; i < specs.size(); ++i) {
    if (i > 0) REQUIRE(out->open(dst, specs[i], OIIO::ImageOutput::AppendSubimage));
    REQUIRE(out->write_image(OIIO::TypeUnknown, pixels[i].data()));
  }
  REQUIRE(out->close());
}

void dropParts(const std::string& src, const std::string& dst, std::vector<int> drop) {
  rewriteAllParts(src, dst, [&](auto& specs, auto& pixels) {
    std::sort(drop.rbegin(), drop.rend());
    for (int i : drop) {
      specs.erase(specs.begin() + i);
      pixels.erase(pixels.begin() + i);
    }
  });
}

// The top-left m x m pixels of a geometry part, gim:resolution m.
void cropGeometry(OIIO::ImageSpec& spec, std::vector<unsigned char>& data, int m) {
  const size_t bytes = spec.pixel_bytes(true);
  std::vector<unsigned char> out;
  for (int y = 0; y < m; ++y)
    out.insert(out.end(), data.begin() + long(size_t(y) * size_t(spec.width) * bytes),
               data.begin() + long((size_t(y) * size_t(spec.width) + size_t(m)) * bytes));
  spec.width = spec.height = m;
  spec.attribute("gim:resolution", m);
  data = std::move(out);
}

}  // namespace

TEST_CASE("a chart's LOD chain round-trips bit-exactly: every level's arrays and metadata, tiles, bounds") {
  TempDir dir;
  const Scene s = chainScene();
  const std::string path = dir.file("lod.gim.exr");
  writeSceneFile(path, s);
  CHECK(dir.entries() == 1);
  CHECK(readFormatVersion(path) == 2);
  const Scene r = readSceneFile(path);
  checkSameScene(r, s);
  CHECK(r.charts[0].lod.empty());
  CHECK(r.charts[0].lod.tiles == 0);
  CHECK(r.charts[0].lod.bounds.empty());
  for (size_t c = 1; c < 3; ++c) {
    INFO("chart " << c);
    checkSameChain(r.charts[c].lod, s.charts[c].lod);
  }
  REQUIRE(r.charts[1].lod.levels.size() == 2);
  CHECK(r.charts[1].lod.levels[0].width == 17);
  CHECK(r.charts[1].lod.levels[1].width == 9);
  CHECK(r.charts[1].lod.bounds.size() == 192);
  CHECK(r.charts[1].lod.tile(2, 7, 7).radius == 191 * 0.125f);
  CHECK(std::signbit(r.charts[1].lod.bounds[0].center.x));
  CHECK(r.charts[1].lod.bounds[0].error == std::numeric_limits<float>::denorm_min());
  CHECK(r.charts[2].lod.levels[1].width == 3);
  CHECK(r.charts[2].lod.bounds.size() == 12);
}

TEST_CASE("a LOD chain is one part per coarser level and one of tile bounds, after the chart's parts") {
  TempDir dir;
  const std::string path = dir.file("lod.gim.exr");
  const Scene s = chainScene();
  writeSceneFile(path, s);
  auto in = OIIO::ImageInput::open(path);
  REQUIRE(in);
  CHECK(in->spec().get_int_attribute("oiio:subimages") == 11);
  const struct {
    int width, height;
    const char* content;
    int chart, level;
    const char* name;
  } want[11] = {{3, 3, "geometry", 0, -1, "chart0"},         {33, 33, "geometry", 1, -1, "chart1"},
                {17, 17, "baseColor", 1, -1, "chart1.baseColor"}, {17, 17, "lodLevel", 1, 1, "chart1.lod1"},
                {9, 9, "lodLevel", 1, 2, "chart1.lod2"},     {8, 24, "lodTiles", 1, -1, "chart1.lodTiles"},
                {9, 9, "geometry", 2, -1, "chart2"},         {6, 4, "baseColor", 2, -1, "chart2.baseColor"},
                {5, 5, "lodLevel", 2, 1, "chart2.lod1"},     {3, 3, "lodLevel", 2, 2, "chart2.lod2"},
                {2, 6, "lodTiles", 2, -1, "chart2.lodTiles"}};
  for (int i = 0; i < 11; ++i) {
    INFO("part " << i);
    REQUIRE(in->seek_subimage(i, 0));
    const OIIO::ImageSpec& spec = in->spec();
    CHECK(spec.width == want[i].width);
    CHECK(spec.height == want[i].height);
    CHECK(spec.get_string_attribute("gim:content") == want[i].content);
    CHECK(spec.get_int_attribute("gim:chart") == want[i].chart);
    CHECK(spec.get_int_attribute("gim:level", -1) == want[i].level);
    CHECK(spec.get_string_attribute("oiio:subimagename") == want[i].name);
    CHECK(spec.get_string_attribute("compression") == "zip");
    const std::string content = want[i].content;
    if (content == "lodLevel") {
      CHECK(spec.nchannels == 31);
      CHECK(spec.channelformat(spec.channelindex("P.X")) == OIIO::TypeDesc::FLOAT);
      CHECK(spec.channelformat(spec.channelindex("feature")) == OIIO::TypeDesc::UINT);
      CHECK(spec.get_int_attribute("gim:resolution") == want[i].width);
      CHECK(spec.find_attribute("gim:mesh") == nullptr);
      CHECK(spec.find_attribute("gim:material") == nullptr);
      CHECK(spec.get_string_attribute("gim:source") == s.charts[size_t(want[i].chart)].image.source);
    }
    if (content == "lodTiles") {
      CHECK(spec.nchannels == 6);
      for (const char* c : {"center.X", "center.Y", "center.Z", "radius", "error", "normalErrorDeg"})
        CHECK(spec.channelformat(spec.channelindex(c)) == OIIO::TypeDesc::FLOAT);
      CHECK(spec.get_int_attribute("gim:tiles") == want[i].width);
    }
  }
  // Pixel (i, l * tiles + j) of the tiles part is tile (l, i, j).
  REQUIRE(in->seek_subimage(5, 0));
  std::vector<float> row(size_t(8) * 6);
  REQUIRE(in->read_scanlines(5, 0, 2 * 8 + 5, 2 * 8 + 6, 0, 0, 6, OIIO::TypeDesc::FLOAT, row.data()));
  CHECK(row[size_t(3) * 6 + size_t(in->spec().channelindex("radius"))] == s.charts[1].lod.tile(2, 3, 5).radius);
  CHECK(row[size_t(3) * 6 + size_t(in->spec().channelindex("center.Z"))] == s.charts[1].lod.tile(2, 3, 5).center.z);
  in->close();
}

TEST_CASE("a scene with LOD chains gives byte-identical files, also after a read") {
  TempDir dir;
  const Scene s = chainScene();
  writeSceneFile(dir.file("a.gim.exr"), s);
  writeSceneFile(dir.file("b.gim.exr"), s);
  const std::string a = slurp(dir.file("a.gim.exr"));
  CHECK(a == slurp(dir.file("b.gim.exr")));
  writeSceneFile(dir.file("c.gim.exr"), readSceneFile(dir.file("a.gim.exr")));
  CHECK(a == slurp(dir.file("c.gim.exr")));
  // Without the chains, the file is the one of the scene that never had them.
  Scene plain = s;
  for (Chart& c : plain.charts) c.lod = LodChain{};
  writeSceneFile(dir.file("d.gim.exr"), plain);
  Scene stripped = readSceneFile(dir.file("a.gim.exr"));
  for (Chart& c : stripped.charts) c.lod = LodChain{};
  writeSceneFile(dir.file("e.gim.exr"), stripped);
  CHECK(slurp(dir.file("d.gim.exr")) == slurp(dir.file("e.gim.exr")));
  CHECK(slurp(dir.file("d.gim.exr")).size() < a.size());
}

TEST_CASE("readGeometryImage reads a one-chart file with a LOD chain as one chart") {
  TempDir dir;
  const std::string path = dir.file("one.gim.exr");
  Scene one = singleMeshScene({syntheticImage(33, 9)}, "x.obj");
  one.charts[0].lod = chainOf(one.charts[0].image, 3, 4, 1.0f);  // 17, 9, 5
  writeSceneFile(path, one);
  checkSameImage(readGeometryImage(path), one.charts[0].image);
  checkSameChain(readSceneFile(path).charts[0].lod, one.charts[0].lod);
}

TEST_CASE("the writer refuses a LOD chain that does not fit its chart, naming the chart, and writes nothing") {
  TempDir dir;
  const std::string path = dir.file("s.gim.exr");
  Scene s = chainScene();
  SUBCASE("a level of the wrong size") {
    s.charts[1].lod.levels[1] = syntheticImage(8, 3);
    checkWriteError(path, s, "chart 1: LOD chain: level 2 has size 8 x 8, not 9");
  }
  SUBCASE("a rectangular chart") {
    s.charts[1].image = syntheticImage(33, 17, 4);
    checkWriteError(path, s, "chart 1: LOD chain: a chain needs a square chart, not 33 x 17");
  }
  SUBCASE("tile bounds missing") {
    s.charts[2].lod.bounds.pop_back();
    checkWriteError(path, s, "chart 2: LOD chain: chain has 11 tile bounds, not 12");
  }
  SUBCASE("tiles that do not divide the coarsest level") {
    s.charts[1].lod.tiles = 3;
    checkWriteError(path, s, "chart 1: LOD chain: tiles 3 do not divide the coarsest level's 8 quads");
  }
  SUBCASE("a negative tile error") {
    s.charts[1].lod.bounds[5].error = -1.0f;
    checkWriteError(path, s, "chart 1: LOD chain: tile bound 5 is not finite and non-negative");
  }
  SUBCASE("a NaN tile centre") {
    s.charts[2].lod.bounds[11].center.y = std::numeric_limits<float>::quiet_NaN();
    checkWriteError(path, s, "chart 2: LOD chain: tile bound 11 is not finite and non-negative");
  }
  SUBCASE("tiles without levels") {
    s.charts[0].lod.tiles = 1;
    checkWriteError(path, s, "chart 0: LOD chain: a chain without levels has tiles or bounds");
  }
  SUBCASE("a level with an invalid normal") {
    s.charts[1].lod.levels[0].normal[(18 * 8) + 2] = glm::vec3(0.0f);
    checkWriteError(path, s, "chart 1: LOD level 1: pixel (1, 1): octant 2 normal has length 0.000000");
  }
  CHECK(dir.entries() == 0);
}

TEST_CASE("damaged LOD parts are refused naming the file, the part and the chart") {
  TempDir dir;
  const std::string good = dir.file("good.gim.exr");
  writeSceneFile(good, chainScene());
  const std::string bad = dir.file("bad.gim.exr");
  // Parts: 0 chart 0; 1 chart 1, 2 base colour, 3 level 1 (17), 4 level 2 (9), 5 tiles (8 x 24);
  // 6 chart 2, 7 base colour, 8 level 1 (5), 9 level 2 (3), 10 tiles (2 x 6).

  SUBCASE("a level part of the wrong size") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto& d) {
      if (part == 4) cropGeometry(s, d, 5);
    });
    checkSceneError(bad, ErrorKind::Format, "part 4 (chart 1 level 2): level 2 is 5 x 5, expected 9 x 9 (half of level 1's 17)");
  }
  SUBCASE("the first level of the wrong size, after the base colour") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto& d) {
      if (part == 8) cropGeometry(s, d, 4);
    });
    checkSceneError(bad, ErrorKind::Format, "part 8 (chart 2 level 1): level 1 is 4 x 4, expected 5 x 5 (half of level 0's 9)");
  }
  SUBCASE("levels out of order") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 3) s.attribute("gim:level", 2);
      if (part == 4) s.attribute("gim:level", 1);
    });
    checkSceneError(bad, ErrorKind::Format, "bad.gim.exr: part 3: LOD level 2 of chart 1 where level 1 was expected (parts out of order or a level missing)");
  }
  SUBCASE("the first level missing") {
    dropParts(good, bad, {3});
    checkSceneError(bad, ErrorKind::Format, "part 3: LOD level 2 of chart 1 where level 1 was expected");
  }
  SUBCASE("the last level missing") {
    dropParts(good, bad, {4});
    checkSceneError(bad, ErrorKind::Format, "part 4 (chart 1 LOD tiles): tile bounds of 8 x 24 pixels, expected 8 x 16 (gim:tiles 8, 2 levels)");
  }
  SUBCASE("tile bounds of the wrong size") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 10) s.attribute("gim:tiles", 1);
    });
    checkSceneError(bad, ErrorKind::Format, "part 10 (chart 2 LOD tiles): tile bounds of 2 x 6 pixels, expected 1 x 3 (gim:tiles 1, 3 levels)");
  }
  SUBCASE("gim:tiles below 1") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 5) s.attribute("gim:tiles", 0);
    });
    checkSceneError(bad, ErrorKind::Format, "part 5 (chart 1 LOD tiles): gim:tiles 0 is below 1");
  }
  SUBCASE("levels without their tiles part, in the middle and at the end of the file") {
    dropParts(good, bad, {5});
    checkSceneError(bad, ErrorKind::Format, "part 4 (chart 1 level 2): LOD levels without a lodTiles part after them");
    dropParts(good, bad, {10});
    checkSceneError(bad, ErrorKind::Format, "part 9 (chart 2 level 2): LOD levels without a lodTiles part after them");
  }
  SUBCASE("tiles without levels") {
    dropParts(good, bad, {3, 4});
    checkSceneError(bad, ErrorKind::Format, "part 3: LOD tiles of chart 1 do not follow that chart's LOD level parts (parts out of order or missing)");
  }
  SUBCASE("a level part without its chart") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 8) s.attribute("gim:chart", 1);
    });
    checkSceneError(bad, ErrorKind::Format, "part 8: LOD level 1 of chart 1 does not follow that chart's geometry part (parts out of order)");
  }
  SUBCASE("a level part before its chart's geometry") {
    rewriteAllParts(good, bad, [](auto& specs, auto& pixels) {
      std::swap(specs[6], specs[8]);
      std::swap(pixels[6], pixels[8]);
    });
    checkSceneError(bad, ErrorKind::Format, "part 6: LOD level 1 of chart 2 does not follow that chart's geometry part (parts out of order)");
  }
  SUBCASE("the tiles before the last level") {
    rewriteAllParts(good, bad, [](auto& specs, auto& pixels) {
      std::swap(specs[9], specs[10]);
      std::swap(pixels[9], pixels[10]);
    });
    checkSceneError(bad, ErrorKind::Format, "part 9 (chart 2 LOD tiles): tile bounds of 2 x 6 pixels, expected 2 x 4 (gim:tiles 2, 2 levels)");
  }
  SUBCASE("a level after the tiles") {
    rewriteAllParts(good, bad, [](auto& specs, auto& pixels) {
      specs.push_back(specs[9]);
      pixels.push_back(pixels[9]);
      specs.back().attribute("gim:level", 3);
      specs.back().attribute("oiio:subimagename", "chart2.lod3");
    });
    checkSceneError(bad, ErrorKind::Format, "part 11: LOD level 3 of chart 2 does not follow that chart's geometry part (parts out of order)");
  }
  SUBCASE("a level part without gim:level") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 3) s.erase_attribute("gim:level");
    });
    checkSceneError(bad, ErrorKind::Format, "part 3: missing attribute gim:level");
  }
  SUBCASE("a level part missing a channel") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto& d) {
      if (part == 9) dropChannel(s, d, "N3.Y");
    });
    checkSceneError(bad, ErrorKind::Format, "part 9 (chart 2 level 2): missing channel N3.Y");
  }
  SUBCASE("a tiles part missing a channel") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto& d) {
      if (part == 5) dropChannel(s, d, "normalErrorDeg");
    });
    checkSceneError(bad, ErrorKind::Format, "part 5 (chart 1 LOD tiles): missing channel normalErrorDeg");
  }
  SUBCASE("a level value damaged") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto& d) {
      if (part == 4) poke(d, at(s, "P.Y", 3, 2), std::numeric_limits<float>::quiet_NaN());
    });
    checkSceneError(bad, ErrorKind::Format, "part 4 (chart 1 level 2): pixel (3, 2): position is not finite");
  }
  SUBCASE("a negative tile error (lodProblem after reading)") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto& d) {
      if (part == 5) poke(d, (size_t(10) * 6 + size_t(s.channelindex("error"))) * 4, -2.0f);
    });
    checkSceneError(bad, ErrorKind::Format, "part 5 (chart 1 LOD tiles): LOD chain: tile bound 10 is not finite and non-negative");
  }
  SUBCASE("tiles that do not divide the coarsest level (lodProblem after reading)") {
    // 3 x 9 bounds for 3 tiles: the right size for gim:tiles 3, which does not divide 8 quads.
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto& d) {
      if (part != 5) return;
      s.width = 3;
      s.height = 9;
      s.attribute("gim:tiles", 3);
      d.resize(size_t(3 * 9) * s.pixel_bytes(true));
    });
    checkSceneError(bad, ErrorKind::Format, "part 5 (chart 1 LOD tiles): LOD chain: tiles 3 do not divide the coarsest level's 8 quads");
  }
  SUBCASE("a lossy level part") {
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto&) {
      if (part == 3) s.attribute("compression", "pxr24");
    });
    checkSceneError(bad, ErrorKind::Format, "part 3 (chart 1 level 1): compression \"pxr24\" is lossy or unknown");
  }
  SUBCASE("a level header claiming 8000 x 8000 pixels") {
    spit(bad, withDataWindow(slurp(good), 4, 8000, 8000));
    checkSceneError(bad, ErrorKind::Format, "part 4 (chart 1 level 2): 8000 x 8000 pixels need 7568 MiB, more than the limit of 2048 MiB per part");
  }
  SUBCASE("a tiles header claiming more pixels than the file can compress") {
    // 8000 x 8000 x 6 floats is 1464 MiB, under the per-part limit: the budget of all parts refuses it.
    spit(bad, withDataWindow(slurp(good), 10, 8000, 8000));
    checkSceneError(bad, ErrorKind::Format, "part 10 (chart 2 LOD tiles): the headers describe ");
  }
  SUBCASE("readGeometryImage of a damaged one-chart chain") {
    Scene one = singleMeshScene({syntheticImage(9, 2)}, "x.obj");
    one.charts[0].lod = chainOf(one.charts[0].image, 1, 2, 0.0f);
    writeSceneFile(good, one);
    rewriteParts(good, bad, [](int part, OIIO::ImageSpec& s, auto& d) {
      if (part == 1) cropGeometry(s, d, 4);
    });
    checkError(bad, ErrorKind::Format, "part 1 (chart 0 level 1): level 1 is 4 x 4, expected 5 x 5");
  }
  CHECK(maxRssMiB() < 512);
}

// ---- Compact parts (WriteOptions::compact) ----

namespace {

double angleDeg(const glm::vec3& a, const glm::vec3& b) {
  const glm::dvec3 x(a), y(b);
  return glm::degrees(std::atan2(glm::length(glm::cross(x, y)), glm::dot(x, y)));
}

// chainScene with the octants of every sample sharing normals in varied patterns (1, 2, 3 or 8
// distinct normals), as baked images do, so that the compact table has overflow entries.
Scene compactScene() {
  Scene s = chainScene();
  const auto share = [](GeometryImage& g) {
    for (size_t p = 0; p < g.pixels(); ++p) {
      static const int kPattern[4][8] = {{0, 0, 0, 0, 0, 0, 0, 0}, {0, 0, 1, 1, 1, 1, 0, 0},
                                         {0, 1, 1, 2, 2, 2, 0, 0}, {0, 1, 2, 3, 4, 5, 6, 7}};
      const int* pat = kPattern[p % 4];
      glm::vec3 n[8];
      for (int k = 0; k < 8; ++k) n[k] = g.normal[p * 8 + size_t(k)];
      for (int k = 0; k < 8; ++k) g.normal[p * 8 + size_t(k)] = n[pat[k]];
    }
    // Axis normals and one pair of distinct normals that encode alike (differ by one float ulp).
    for (int k = 0; k < 8; ++k) g.normal[size_t(k)] = glm::vec3(0, 0, k < 4 ? 1.0f : -1.0f);
    g.normal[8] = glm::vec3(1, 0, 0);
    for (int k = 1; k < 8; ++k) g.normal[8 + size_t(k)] = glm::vec3(0, 0, 1);
    g.normal[9] = glm::vec3(0, std::nextafter(0.0f, 1.0f), 1);
  };
  for (Chart& c : s.charts) {
    share(c.image);
    for (GeometryImage& l : c.lod.levels) share(l);
  }
  return s;
}

// `r` decodes `g` within the compact bounds: positions within 1e-5 of the chart box diagonal,
// normals within 0.01 deg, the same octants sharing a normal, uv, flags, feature and metadata exact.
void checkCompactImage(const GeometryImage& r, const GeometryImage& g, double diagonal) {
  REQUIRE(r.width == g.width);
  REQUIRE(r.height == g.height);
  CHECK(sameBits(r.uv, g.uv));
  CHECK(sameBits(r.flags, g.flags));
  CHECK(sameBits(r.feature, g.feature));
  CHECK(r.sharpAngleDeg == g.sharpAngleDeg);
  CHECK(r.snapped == g.snapped);
  CHECK(r.source == g.source);
  double worstP = 0, worstN = 0;
  size_t structure = 0;
  for (size_t p = 0; p < g.pixels(); ++p) {
    worstP = std::max(worstP, double(glm::length(glm::dvec3(r.position[p]) - glm::dvec3(g.position[p]))));
    for (unsigned k = 0; k < 8; ++k) {
      worstN = std::max(worstN, angleDeg(r.octantNormal(p, k), g.octantNormal(p, k)));
      for (unsigned j = 0; j < k; ++j) {
        const bool same = std::memcmp(&g.octantNormal(p, k), &g.octantNormal(p, j), 12) == 0;
        const bool sameR = std::memcmp(&r.octantNormal(p, k), &r.octantNormal(p, j), 12) == 0;
        structure += same != sameR;
      }
    }
  }
  CHECK(worstP < 1e-5 * diagonal);
  CHECK(worstN < 0.01);
  CHECK(structure == 0);
  CHECK(std::memcmp(&r.normal[0], &g.normal[0], 8 * 12) == 0);  // axis normals exact
  CHECK(std::memcmp(&r.normal[8], &g.normal[8], 12) == 0);
}

double chartDiagonal(const Chart& c) {
  Bounds b = boundsOf(c.image.position);
  for (const GeometryImage& l : c.lod.levels) b = merge(b, boundsOf(l.position));
  return glm::length(glm::dvec3(b[1]) - glm::dvec3(b[0]));
}

// The compact file of compactScene: parts 0 chart 0, 1 its table, 2 chart 1, 3 its table, 4 base
// colour, 5 level 1, 6 its table, 7 level 2, 8 its table, 9 LOD tiles, 10 chart 2, ...
std::string writeCompact(const TempDir& dir, const char* name = "compact.gim.exr") {
  const std::string path = dir.file(name);
  writeSceneFile(path, compactScene(), WriteOptions{true});
  return path;
}

}  // namespace

TEST_CASE("compact files round-trip within the packing's bounds, with the same octant structure") {
  TempDir dir;
  const Scene s = compactScene();
  const std::string path = writeCompact(dir);
  CHECK(dir.entries() == 1);
  CHECK(readFormatVersion(path) == kCompactFormatVersion);
  const Scene r = readSceneFile(path);
  REQUIRE(r.charts.size() == s.charts.size());
  for (size_t c = 0; c < s.charts.size(); ++c) {
    INFO("chart " << c);
    const double diagonal = chartDiagonal(s.charts[c]);
    checkCompactImage(r.charts[c].image, s.charts[c].image, diagonal);
    REQUIRE(r.charts[c].lod.levels.size() == s.charts[c].lod.levels.size());
    for (size_t l = 0; l < s.charts[c].lod.levels.size(); ++l)
      checkCompactImage(r.charts[c].lod.levels[l], s.charts[c].lod.levels[l], diagonal);
    CHECK(sameBits(r.charts[c].lod.bounds, s.charts[c].lod.bounds));
    CHECK(r.charts[c].baseColor.rgba == s.charts[c].baseColor.rgba);
    CHECK(r.charts[c].mesh == s.charts[c].mesh);
  }
  CHECK(r.nodes.size() == s.nodes.size());
  // A part of quantized positions: two UINT words, the box and the measured error recorded.
  auto in = OIIO::ImageInput::open(path);
  REQUIRE(in);
  const OIIO::ImageSpec& spec = in->spec();
  CHECK(spec.get_string_attribute("gim:encoding") == "compact");
  CHECK(spec.get_string_attribute("gim:positions") == "bbox16");
  CHECK(spec.channelindex("Pq.XY") >= 0);
  CHECK(spec.channelindex("N0.X") < 0);
  CHECK(spec.pixel_bytes(true) == 24);
  const double error = spec.find_attribute("gim:quantError")->get<double>();
  CHECK(error > 0);
  CHECK(error < 1e-5);
  REQUIRE(in->seek_subimage(1, 0));
  CHECK(in->spec().get_string_attribute("gim:content") == "compactTable");
  CHECK(in->spec().get_string_attribute("oiio:subimagename") == "chart0.table");
}

TEST_CASE("rectangular charts round-trip in both layouts, their gim:resolution a v2i (width, height)") {
  TempDir dir;
  Scene s = sampleScene();
  s.charts[0].image = syntheticImage(7, 3, 11);
  s.charts[2].image = syntheticImage(3, 70, 12);  // 70 rows: past the reader's 64-row chunk
  const std::string plain = dir.file("plain.gim.exr"), compact = dir.file("compact.gim.exr");
  writeSceneFile(plain, s);
  checkSameScene(readSceneFile(plain), s);
  writeSceneFile(compact, s, WriteOptions{true});
  const Scene r = readSceneFile(compact);
  REQUIRE(r.charts.size() == s.charts.size());
  for (size_t c = 0; c < s.charts.size(); ++c) {
    INFO("chart " << c);
    const GeometryImage &a = r.charts[c].image, &b = s.charts[c].image;
    REQUIRE(a.width == b.width);
    REQUIRE(a.height == b.height);
    CHECK(sameBits(a.uv, b.uv));
    CHECK(a.flags == b.flags);
    CHECK(a.feature == b.feature);
    double worstP = 0, worstN = 0;
    for (size_t p = 0; p < b.pixels(); ++p) {
      worstP = std::max(worstP, double(glm::length(glm::dvec3(a.position[p]) - glm::dvec3(b.position[p]))));
      for (unsigned k = 0; k < 8; ++k) worstN = std::max(worstN, angleDeg(a.octantNormal(p, k), b.octantNormal(p, k)));
    }
    CHECK(worstP < 1e-5 * chartDiagonal(s.charts[c]));
    CHECK(worstN < 0.01);
  }
  // The attribute: v2i (7, 3) on the rectangle, an int on the square chart 1 as before.
  auto in = OIIO::ImageInput::open(plain);
  REQUIRE(in);
  const OIIO::ParamValue* res = in->spec().find_attribute("gim:resolution");
  REQUIRE(res);
  REQUIRE(res->type() == OIIO::TypeDesc(OIIO::TypeDesc::INT, OIIO::TypeDesc::VEC2));
  CHECK(static_cast<const int*>(res->data())[0] == 7);
  CHECK(static_cast<const int*>(res->data())[1] == 3);
  CHECK(in->spec().width == 7);
  CHECK(in->spec().height == 3);
  REQUIRE(in->seek_subimage(1, 0));
  CHECK(in->spec().find_attribute("gim:resolution")->type() == OIIO::TypeDesc::INT);
  CHECK(in->spec().get_int_attribute("gim:resolution") == 5);
}

TEST_CASE("compact writing is deterministic and idempotent, the default layout is unchanged") {
  TempDir dir;
  const std::string a = writeCompact(dir, "a.gim.exr"), b = writeCompact(dir, "b.gim.exr");
  CHECK(slurp(a) == slurp(b));
  // Re-writing what a compact file decodes to gives the same pixels (the decoded values encode
  // back to their own codes); only gim:quantError, the error of that write, is 0 now.
  const std::string c = dir.file("c.gim.exr");
  const Scene ra = readSceneFile(a);
  writeSceneFile(c, ra, WriteOptions{true});
  const Scene rc = readSceneFile(c);
  for (size_t i = 0; i < ra.charts.size(); ++i) {
    CHECK(sameBits(rc.charts[i].image.position, ra.charts[i].image.position));
    CHECK(sameBits(rc.charts[i].image.normal, ra.charts[i].image.normal));
    for (size_t l = 0; l < ra.charts[i].lod.levels.size(); ++l) {
      CHECK(sameBits(rc.charts[i].lod.levels[l].position, ra.charts[i].lod.levels[l].position));
      CHECK(sameBits(rc.charts[i].lod.levels[l].normal, ra.charts[i].lod.levels[l].normal));
    }
  }
  auto in = OIIO::ImageInput::open(c);
  REQUIRE(in);
  CHECK(in->spec().find_attribute("gim:quantError")->get<double>() == 0.0);
  in->close();
  const std::string d = dir.file("d.gim.exr"), e = dir.file("e.gim.exr");
  writeSceneFile(d, compactScene());
  writeSceneFile(e, compactScene(), WriteOptions{});
  CHECK(slurp(d) == slurp(e));
  CHECK(readFormatVersion(d) == 2);
  CHECK(slurp(a).size() < slurp(d).size());
}

TEST_CASE("compact positions fall back to float32 where 16 bits would err 1e-5 of the diagonal or more") {
  TempDir dir;
  Scene s = singleMeshScene({syntheticImage(33, 3)}, "far.obj");
  // A box 0.75 long at 100 from the origin: floats there are 2^-17 apart, 16-bit steps 1.5 of
  // that, so some positions lie a whole float spacing (7.6e-6 > 1e-5 of 0.75) from every code.
  for (glm::vec3& p : s.charts[0].image.position) p = glm::vec3(100.0f, 100.0f, 100.0f + 0.75f * (p.z * 1e-6f));
  s.charts[0].image.updateBounds();
  const std::string path = dir.file("far.gim.exr");
  writeSceneFile(path, s, WriteOptions{true});
  auto in = OIIO::ImageInput::open(path);
  REQUIRE(in);
  CHECK(in->spec().get_string_attribute("gim:positions") == "float32");
  CHECK(in->spec().find_attribute("gim:quantError")->get<double>() >= 1e-5);
  CHECK(in->spec().pixel_bytes(true) == 28);
  in->close();
  const GeometryImage r = readGeometryImage(path);
  CHECK(sameBits(r.position, s.charts[0].image.position));
}

TEST_CASE("damaged compact parts are refused naming the file, the part and the chart") {
  TempDir dir;
  const std::string good = writeCompact(dir), bad = dir.file("bad.gim.exr");
  const auto editPart = [&](int which, const std::function<void(OIIO::ImageSpec&, std::vector<unsigned char>&)>& f) {
    rewriteParts(good, bad, [&](int part, OIIO::ImageSpec& s, std::vector<unsigned char>& d) {
      if (part == which) f(s, d);
    });
  };
  // An octant index that skips one (octant 1 uses normal 2).
  editPart(0, [](OIIO::ImageSpec& s, std::vector<unsigned char>& d) {
    poke(d, at(s, "sample", 1, 1), uint32_t(2u << 3));
  });
  checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): pixel (1, 1): octant 1 uses normal 2");
  // More extra normals than gim:normals.
  editPart(0, [](OIIO::ImageSpec& s, auto&) { s.attribute("gim:normals", s.get_int_attribute("gim:normals") - 1); });
  checkSceneError(bad, ErrorKind::Format, "table size mismatch");
  // A table missing.
  dropParts(good, bad, {1});
  checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): its table part (");
  // A table of another level.
  editPart(6, [](OIIO::ImageSpec& s, auto&) { s.attribute("gim:level", 2); });
  checkSceneError(bad, ErrorKind::Format, "part 6: a table of chart 1 level 2 that does not follow");
  // Position code with bits above 16.
  editPart(2, [](OIIO::ImageSpec& s, std::vector<unsigned char>& d) { poke(d, at(s, "Pq.Z", 3, 2), 0x10000u); });
  checkSceneError(bad, ErrorKind::Format, "part 2 (chart 1): pixel (3, 2): Pq.Z 65536 has bits above");
  // An invalid normal code and a duplicate normal.
  editPart(0, [](OIIO::ImageSpec& s, std::vector<unsigned char>& d) { poke(d, at(s, "N", 2, 1), 0x8000u); });
  checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): pixel (2, 1): normal 0 has the invalid octahedral code");
  editPart(1, [](OIIO::ImageSpec&, std::vector<unsigned char>& d) { std::memcpy(d.data() + 4, d.data() + 8, 4); });
  checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): pixel (1, 0): normals 1 and 2 are the same");
  // A feature flag on a sample past the stored features: the counts disagree.
  editPart(0, [](OIIO::ImageSpec& s, std::vector<unsigned char>& d) {
    uint32_t w;
    std::memcpy(&w, d.data() + at(s, "sample", 0, 0), 4);
    poke(d, at(s, "sample", 0, 0), w ^ (0x80u << 24));
  });
  checkSceneError(bad, ErrorKind::Format, "(table size mismatch)");
  // Box, positions mode, encoding and version mismatches.
  editPart(0, [](OIIO::ImageSpec& s, auto&) { s.attribute("gim:positions", "half"); });
  checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): attribute gim:positions is not");
  editPart(2, [](OIIO::ImageSpec& s, auto&) {
    const float lo[3] = {1, 1, 1}, hi[3] = {0, 0, 0};
    s.attribute("gim:quantMin", OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::VEC3), lo);
    s.attribute("gim:quantMax", OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::VEC3), hi);
  });
  checkSceneError(bad, ErrorKind::Format, "part 2 (chart 1): gim:quantMin / gim:quantMax is not a finite box");
  editPart(0, [](OIIO::ImageSpec& s, auto&) { s.attribute("gim:version", kFormatVersion); });
  checkSceneError(bad, ErrorKind::Format, "part 0 (chart 0): a compact geometry part in a version-2 file");
  // Raw headers: a table part claiming a huge data window is refused before anything is read.
  spit(bad, withDataWindow(slurp(good), 1, 16384, 16384));
  checkSceneError(bad, ErrorKind::Format, "part 1 (chart 0 table): ");
}

TEST_CASE("printable: UTF-8 kept, control bytes (C0, DEL, C1) and broken sequences escaped") {
  CHECK(gim::printable("chart \xc3\xa9t\xc3\xa9") == "chart \xc3\xa9t\xc3\xa9");  // "été" stays
  CHECK(gim::printable("a\nb\x7f") == "a\\x0ab\\x7f");
  CHECK(gim::printable("\xc2\x9b[2J") == "\\xc2\\x9b[2J");  // CSI, U+009B
  CHECK(gim::printable("\xc3") == "\\xc3");                   // cut short
  CHECK(gim::printable("\xff\xfe") == "\\xff\\xfe");
}
