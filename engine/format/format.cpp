#include "format/format.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include <OpenImageIO/imageio.h>

#include "core/error.h"
#include "gim_conventions.h"

namespace gim {

namespace {

namespace fs = std::filesystem;

// Every flag bit gim_conventions.h defines; anything else marks a foreign or damaged file.
constexpr uint32_t kKnownFlags = conv::kFlagDiagonalBD | (conv::kFlagSnapMask << conv::kFlagSnapShift) |
                                 conv::kFlagPass2 | conv::kFlagBoundary;
constexpr double kUnitTolerance = 1e-3;
constexpr double kUvTolerance = 1e-6;
constexpr int kRowsPerChunk = 64;

enum class Slot : uint8_t { Position, Uv, Normal, Flags, Feature };

struct ChannelDesc {
  std::string name;
  Slot slot;
  int component;  // x/y/z (or u/v); for normals octant * 3 + axis
  bool isUint;
};

// The channels in the order the writer hands them to OIIO. OpenEXR stores them sorted by
// name, so the reader finds each one by name.
const std::vector<ChannelDesc>& channels() {
  static const std::vector<ChannelDesc> list = [] {
    std::vector<ChannelDesc> c;
    const char* xyz[3] = {"X", "Y", "Z"};
    for (int i = 0; i < 3; ++i) c.push_back({std::string("P.") + xyz[i], Slot::Position, i, false});
    c.push_back({"uv.U", Slot::Uv, 0, false});
    c.push_back({"uv.V", Slot::Uv, 1, false});
    for (int k = 0; k < int(conv::kOctants); ++k)
      for (int i = 0; i < 3; ++i)
        c.push_back({std::string("N").append(std::to_string(k)).append(".").append(xyz[i]), Slot::Normal, k * 3 + i,
                     false});
    c.push_back({"flags", Slot::Flags, 0, true});
    c.push_back({"feature", Slot::Feature, 0, true});
    return c;
  }();
  return list;
}

std::string oneLine(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  for (char& ch : text)
    if (ch == '\n' || ch == '\r') ch = ' ';
  return text.empty() ? std::string("unknown OpenImageIO error") : text;
}

std::string pixelName(size_t p, int n) {
  return "pixel (" + std::to_string(p % size_t(n)) + ", " + std::to_string(p / size_t(n)) + ")";
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// The checks shared by writer and reader: the first problem found, or nothing.
std::optional<std::string> checkArrays(const GeometryImage& image) {
  const int n = image.n;
  if (std::string problem = sizeProblem(image, true); !problem.empty()) return problem;
  const size_t pixels = image.pixels();
  if (!isValid(image.bounds)) return std::string("bounding box is not finite or its minimum exceeds its maximum");
  if (!std::isfinite(image.sharpAngleDeg)) return std::string("sharp angle is not finite");
  for (size_t p = 0; p < pixels; ++p) {
    if (!finite(image.position[p])) return pixelName(p, n) + ": position is not finite";
    const glm::vec2 uv = image.uv[p];
    if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) return pixelName(p, n) + ": uv is not finite";
    if (uv.x < -kUvTolerance || uv.x > 1 + kUvTolerance || uv.y < -kUvTolerance || uv.y > 1 + kUvTolerance)
      return pixelName(p, n) + ": uv (" + std::to_string(uv.x) + ", " + std::to_string(uv.y) + ") outside [0,1]";
    for (unsigned k = 0; k < conv::kOctants; ++k) {
      const glm::vec3& nk = image.octantNormal(p, k);
      if (!finite(nk)) return pixelName(p, n) + ": octant " + std::to_string(k) + " normal is not finite";
      const double len = std::sqrt(double(nk.x) * nk.x + double(nk.y) * nk.y + double(nk.z) * nk.z);
      if (std::abs(len - 1) > kUnitTolerance)
        return pixelName(p, n) + ": octant " + std::to_string(k) + " normal has length " + std::to_string(len);
    }
    const uint32_t f = image.flags[p];
    if (f & ~kKnownFlags) return pixelName(p, n) + ": unknown flag bits " + std::to_string(f & ~kKnownFlags);
    const uint32_t snap = (f >> conv::kFlagSnapShift) & conv::kFlagSnapMask;
    if (snap != conv::kSnapNone && snap != conv::kSnapCorner && snap != conv::kSnapEdge)
      return pixelName(p, n) + ": invalid snap kind " + std::to_string(snap);
  }
  return std::nullopt;
}

// float& or const float&, so writer and reader share one mapping.
template <class Image>
auto& floatSlot(Image& image, const ChannelDesc& c, size_t p) {
  switch (c.slot) {
    case Slot::Position: return image.position[p][c.component];
    case Slot::Uv: return image.uv[p][c.component];
    default: return image.normal[p * conv::kOctants + size_t(c.component / 3)][c.component % 3];
  }
}

template <class Image>
auto& uintSlot(Image& image, const ChannelDesc& c, size_t p) {
  return c.slot == Slot::Flags ? image.flags[p] : image.feature[p];
}

void removeQuietly(const std::string& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

void writeExr(const std::string& path, const std::string& tmp, const GeometryImage& image) {
  const int n = image.n;
  const auto& list = channels();
  const int nch = int(list.size());

  OIIO::ImageSpec spec(n, n, nch, OIIO::TypeDesc::FLOAT);
  spec.channelnames.clear();
  spec.channelformats.clear();
  for (const ChannelDesc& c : list) {
    spec.channelnames.push_back(c.name);
    spec.channelformats.push_back(c.isUint ? OIIO::TypeDesc::UINT : OIIO::TypeDesc::FLOAT);
  }
  spec.attribute("compression", "zip");
  // OIIO stamps the current time unless DateTime is set; an empty one keeps files reproducible.
  spec.attribute("DateTime", "");
  spec.attribute("Software", "gim");
  spec.attribute("gim:version", kFormatVersion);
  spec.attribute("gim:resolution", n);
  const double angle = image.sharpAngleDeg;
  spec.attribute("gim:sharpAngle", OIIO::TypeDesc::DOUBLE, &angle);
  spec.attribute("gim:snapped", image.snapped ? 1 : 0);
  spec.attribute("gim:source", image.source);
  const OIIO::TypeDesc vec3(OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::VEC3);
  spec.attribute("gim:bboxMin", vec3, &image.bounds[0][0]);
  spec.attribute("gim:bboxMax", vec3, &image.bounds[1][0]);
  spec.attribute("gim:octants",
                 "octant k spans neighbour directions k..k+1 counter-clockwise (gim_conventions.h, docs/format.md)");
  spec.attribute("gim:flags", "bit 0 quad split B-D, bits 1-2 snap kind (1 corner, 2 edge), bit 3 pass 2, bit 4 border");

  auto out = OIIO::ImageOutput::create(tmp);
  if (!out) throw Error(ErrorKind::Io, path + ": cannot create an OpenEXR writer: " + oneLine(OIIO::geterror()));
  if (!out->open(tmp, spec)) throw Error(ErrorKind::Io, path + ": cannot write: " + oneLine(out->geterror()));

  // Every channel is 4 bytes (float or uint32), interleaved per pixel in `list` order.
  const size_t pixelBytes = size_t(nch) * 4;
  std::vector<unsigned char> rows(size_t(std::min(n, kRowsPerChunk)) * size_t(n) * pixelBytes);
  for (int y0 = 0; y0 < n; y0 += kRowsPerChunk) {
    const int y1 = std::min(n, y0 + kRowsPerChunk);
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < n; ++x) {
        const size_t p = size_t(y) * size_t(n) + size_t(x);
        unsigned char* dst = rows.data() + (size_t(y - y0) * size_t(n) + size_t(x)) * pixelBytes;
        for (int c = 0; c < nch; ++c) {
          if (list[c].isUint)
            std::memcpy(dst + size_t(c) * 4, &uintSlot(image, list[c], p), 4);
          else
            std::memcpy(dst + size_t(c) * 4, &floatSlot(image, list[c], p), 4);
        }
      }
    if (!out->write_scanlines(y0, y1, 0, OIIO::TypeUnknown, rows.data()))
      throw Error(ErrorKind::Io, path + ": cannot write: " + oneLine(out->geterror()));
  }
  if (!out->close()) throw Error(ErrorKind::Io, path + ": cannot write: " + oneLine(out->geterror()));
}

[[noreturn]] void formatError(const std::string& path, const std::string& problem) {
  throw Error(ErrorKind::Format, path + ": " + problem);
}

int intAttribute(const std::string& path, const OIIO::ImageSpec& spec, const char* name) {
  const OIIO::ParamValue* p = spec.find_attribute(name);
  if (!p) formatError(path, std::string("missing attribute ") + name);
  if (p->type() != OIIO::TypeDesc::INT) formatError(path, std::string("attribute ") + name + " is not an int");
  return p->get<int>();
}

glm::vec3 vec3Attribute(const std::string& path, const OIIO::ImageSpec& spec, const char* name) {
  const OIIO::ParamValue* p = spec.find_attribute(name);
  if (!p) formatError(path, std::string("missing attribute ") + name);
  const OIIO::TypeDesc t = p->type();
  if (t.basetype != OIIO::TypeDesc::FLOAT || t.basevalues() != 3 || p->nvalues() != 1)
    formatError(path, std::string("attribute ") + name + " is not 3 floats");
  const float* v = static_cast<const float*>(p->data());
  return glm::vec3(v[0], v[1], v[2]);
}

}  // namespace

void writeGeometryImage(const std::string& path, const GeometryImage& image) {
  if (auto problem = checkArrays(image))
    throw Error(ErrorKind::InvalidArgument, path + ": cannot write geometry image: " + *problem);
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid()) + ".exr";
  try {
    writeExr(path, tmp, image);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw Error(ErrorKind::Io, path + ": cannot write: " + ec.message());
  } catch (...) {
    removeQuietly(tmp);
    throw;
  }
}

GeometryImage readGeometryImage(const std::string& path) {
  {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(ErrorKind::Io, path + ": no such file");
    if (fs::is_directory(path, ec)) throw Error(ErrorKind::Io, path + ": is a directory");
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw Error(ErrorKind::Io, path + ": cannot open for reading");
  }
  // Always the OpenEXR reader: a renamed PNG is a foreign file, not something to decode.
  auto in = OIIO::ImageInput::create("openexr");
  if (!in) throw Error(ErrorKind::Io, path + ": no OpenEXR reader in OpenImageIO: " + oneLine(OIIO::geterror()));
  OIIO::ImageSpec spec;
  if (!in->open(path, spec)) formatError(path, "not a readable OpenEXR file: " + oneLine(in->geterror()));

  const OIIO::ParamValue* version = spec.find_attribute("gim:version");
  if (!version) formatError(path, "not a gim geometry image (no gim:version attribute)");
  const int v = intAttribute(path, spec, "gim:version");
  if (v != kFormatVersion)
    formatError(path, "unsupported gim:version " + std::to_string(v) + " (this build reads version " +
                          std::to_string(kFormatVersion) + ")");
  if (spec.deep) formatError(path, "deep image, expected a flat scanline image");
  if (spec.tile_width != 0) formatError(path, "tiled image, expected a scanline image");
  if (spec.depth != 1 || spec.x != 0 || spec.y != 0 || spec.z != 0)
    formatError(path, "data window does not start at (0, 0)");
  if (spec.width != spec.height)
    formatError(path, "not square (" + std::to_string(spec.width) + " x " + std::to_string(spec.height) + ")");
  const int n = spec.width;
  if (n < 2) formatError(path, "resolution " + std::to_string(n) + " is below 2");
  const int resolution = intAttribute(path, spec, "gim:resolution");
  if (resolution != n)
    formatError(path, "gim:resolution " + std::to_string(resolution) + " does not match the image size " +
                          std::to_string(n));

  GeometryImage image;
  image.n = n;
  {
    const OIIO::ParamValue* p = spec.find_attribute("gim:sharpAngle");
    if (!p) formatError(path, "missing attribute gim:sharpAngle");
    if (p->type() == OIIO::TypeDesc::DOUBLE)
      image.sharpAngleDeg = p->get<double>();
    else if (p->type() == OIIO::TypeDesc::FLOAT)
      image.sharpAngleDeg = p->get<float>();
    else
      formatError(path, "attribute gim:sharpAngle is not a number");
  }
  const int snapped = intAttribute(path, spec, "gim:snapped");
  if (snapped != 0 && snapped != 1) formatError(path, "attribute gim:snapped is not 0 or 1");
  image.snapped = snapped == 1;
  {
    // OIIO does not write empty string attributes, so a missing gim:source is the empty name.
    const OIIO::ParamValue* p = spec.find_attribute("gim:source");
    if (p && p->type() != OIIO::TypeDesc::STRING) formatError(path, "attribute gim:source is not a string");
    if (p) image.source = p->get_string();
  }
  image.bounds[0] = vec3Attribute(path, spec, "gim:bboxMin");
  image.bounds[1] = vec3Attribute(path, spec, "gim:bboxMax");

  // Channels by name; their order and any extra channels are the file's business.
  const auto& list = channels();
  std::vector<size_t> offset(list.size());
  std::vector<size_t> channelOffset(size_t(spec.nchannels));
  size_t pixelBytes = 0;
  for (int c = 0; c < spec.nchannels; ++c) {
    channelOffset[size_t(c)] = pixelBytes;
    pixelBytes += spec.channelformat(c).size();
  }
  for (size_t i = 0; i < list.size(); ++i) {
    const int c = spec.channelindex(list[i].name);
    if (c < 0) formatError(path, "missing channel " + list[i].name);
    const OIIO::TypeDesc want = list[i].isUint ? OIIO::TypeDesc::UINT : OIIO::TypeDesc::FLOAT;
    if (spec.channelformat(c) != want)
      formatError(path, "channel " + list[i].name + " is " + spec.channelformat(c).c_str() + ", expected " +
                            want.c_str());
    offset[i] = channelOffset[size_t(c)];
  }

  const size_t pixels = image.pixels();
  image.position.resize(pixels);
  image.uv.resize(pixels);
  image.normal.resize(pixels * conv::kOctants);
  image.flags.resize(pixels);
  image.feature.resize(pixels);
  std::vector<unsigned char> rows(size_t(std::min(n, kRowsPerChunk)) * size_t(n) * pixelBytes);
  for (int y0 = 0; y0 < n; y0 += kRowsPerChunk) {
    const int y1 = std::min(n, y0 + kRowsPerChunk);
    if (!in->read_scanlines(0, 0, y0, y1, 0, 0, spec.nchannels, OIIO::TypeUnknown, rows.data()))
      formatError(path, "cannot read pixels (truncated or damaged file): " + oneLine(in->geterror()));
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < n; ++x) {
        const size_t p = size_t(y) * size_t(n) + size_t(x);
        const unsigned char* src = rows.data() + (size_t(y - y0) * size_t(n) + size_t(x)) * pixelBytes;
        for (size_t i = 0; i < list.size(); ++i) {
          if (list[i].isUint)
            std::memcpy(&uintSlot(image, list[i], p), src + offset[i], 4);
          else
            std::memcpy(&floatSlot(image, list[i], p), src + offset[i], 4);
        }
      }
  }
  in->close();
  if (auto problem = checkArrays(image)) formatError(path, *problem);
  return image;
}

}  // namespace gim
