#include <doctest/doctest.h>
#include <unistd.h>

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

#include "core/error.h"
#include "format/format.h"
#include "gim_conventions.h"

using namespace gim;
namespace fs = std::filesystem;

namespace {

uint64_t splitmix(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

float unit(uint64_t& state) { return float(splitmix(state) >> 40) * (1.0f / 16777216.0f); }

// Every field filled with data a float-typed channel could not hold: feature ids above 2^24
// (a float would round them), 0xffffffff, negative zero and subnormal coordinates.
GeometryImage syntheticImage(int n, uint64_t seed = 1) {
  GeometryImage g;
  g.n = n;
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

template <class T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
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
  spec.channelformats.erase(spec.channelformats.begin() + drop);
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
    CHECK(r.n == n);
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

TEST_CASE("oiiotool --info reads the file") {
  if (!fs::exists("/usr/bin/oiiotool")) {
    MESSAGE("skipped: /usr/bin/oiiotool is not installed (package openimageio-tools)");
    return;
  }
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
  CHECK(info.find("gim:version: 1") != std::string::npos);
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
  SUBCASE("a future version") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto&) { s.attribute("gim:version", kFormatVersion + 1); });
    checkError(bad, ErrorKind::Format, "unsupported gim:version 2");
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
  SUBCASE("not square") {
    rewrite(good, bad, [](OIIO::ImageSpec& s, auto& d) {
      s.height = s.width - 1;
      s.full_height = s.height;
      d.resize(s.image_bytes(true));
    });
    checkError(bad, ErrorKind::Format, "not square (6 x 5)");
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
