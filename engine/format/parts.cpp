#include "format/parts.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "core/error.h"
#include "gim_conventions.h"

namespace gim::format {

namespace {

// Every flag bit gim_conventions.h defines; anything else marks a foreign or damaged file.
constexpr uint32_t kKnownFlags = conv::kFlagDiagonalBD | (conv::kFlagSnapMask << conv::kFlagSnapShift) |
                                 conv::kFlagPass2 | conv::kFlagBoundary;
constexpr double kUnitTolerance = 1e-3;
constexpr double kUvTolerance = 1e-6;
constexpr int kRowsPerChunk = 64;
constexpr uint64_t kBaseColorPixelBytes = 4 * 4;
constexpr uint64_t kLodTilePixelBytes = 6 * 4;

enum class Slot : uint8_t { Position, Uv, Normal, Flags, Feature };

struct ChannelDesc {
  std::string name;
  Slot slot;
  int component;  // x/y/z (or u/v); for normals octant * 3 + axis
  bool isUint;
};

// The geometry channels in the order the writer hands them to OIIO. OpenEXR stores them sorted
// by name, so the reader finds each one by name.
const std::vector<ChannelDesc>& geometryChannels() {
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

const char* const kRgba[4] = {"R", "G", "B", "A"};
// The LOD tiles channels, in LodTile order.
const char* const kTileChannels[6] = {"center.X", "center.Y", "center.Z", "radius", "error", "normalErrorDeg"};

float& tileSlot(LodTile& t, size_t c) {
  return c < 3 ? t.center[int(c)] : c == 3 ? t.radius : c == 4 ? t.error : t.normalErrorDeg;
}

std::string pixelName(size_t p, int width) {
  return "pixel (" + std::to_string(p % size_t(width)) + ", " + std::to_string(p / size_t(width)) + ")";
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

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

// The attributes every part carries, so that files are reproducible: OIIO stamps the current
// time unless DateTime is set, and an empty one is not written.
void commonAttributes(OIIO::ImageSpec& spec, PartKind kind, uint32_t chart, const std::string& name) {
  spec.attribute("compression", "zip");
  spec.attribute("DateTime", "");
  spec.attribute("Software", "gim");
  spec.attribute("oiio:subimagename", name);
  spec.attribute("gim:content", contentName(kind));
  spec.attribute("gim:chart", int(chart));
}

glm::vec3 vec3Attribute(const OIIO::ImageSpec& spec, const char* name, const std::string& where) {
  const OIIO::ParamValue* p = spec.find_attribute(name);
  if (!p) formatError(where, std::string("missing attribute ") + name);
  const OIIO::TypeDesc t = p->type();
  if (t.basetype != OIIO::TypeDesc::FLOAT || t.basevalues() != 3 || p->nvalues() != 1)
    formatError(where, std::string("attribute ") + name + " is not 3 floats");
  const float* v = static_cast<const float*>(p->data());
  return glm::vec3(v[0], v[1], v[2]);
}

// Byte offset of each wanted channel inside a stored pixel (all channels, native types), after
// checking that it exists and has type `want`.
std::vector<size_t> channelOffsets(const OIIO::ImageSpec& spec, const std::vector<std::string>& names,
                                   const std::vector<OIIO::TypeDesc>& want, const std::string& where) {
  std::vector<size_t> start(size_t(spec.nchannels));
  size_t bytes = 0;
  for (int c = 0; c < spec.nchannels; ++c) {
    start[size_t(c)] = bytes;
    bytes += spec.channelformat(c).size();
  }
  std::vector<size_t> offset(names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    const int c = spec.channelindex(names[i]);
    if (c < 0) formatError(where, "missing channel " + names[i]);
    if (spec.channelformat(c) != want[i])
      formatError(where, "channel " + names[i] + " is " + spec.channelformat(c).c_str() + ", expected " +
                             want[i].c_str());
    offset[i] = start[size_t(c)];
  }
  return offset;
}

// Channels by name; their order and any extra channels are the file's business.
std::vector<size_t> geometryOffsets(const OIIO::ImageSpec& spec, const std::string& where) {
  std::vector<std::string> names;
  std::vector<OIIO::TypeDesc> types;
  for (const ChannelDesc& c : geometryChannels()) {
    names.push_back(c.name);
    types.push_back(c.isUint ? OIIO::TypeDesc::UINT : OIIO::TypeDesc::FLOAT);
  }
  return channelOffsets(spec, names, types, where);
}

std::vector<size_t> baseColorOffsets(const OIIO::ImageSpec& spec, const std::string& where) {
  return channelOffsets(spec, {kRgba[0], kRgba[1], kRgba[2], kRgba[3]},
                        std::vector<OIIO::TypeDesc>(4, OIIO::TypeDesc::UINT), where);
}

// Reads subimage `part` in chunks of rows, all channels in their stored types, and hands each
// pixel's bytes to `visit(pixelIndex, bytes)`.
template <class Visit>
void readPixels(OIIO::ImageInput& in, int part, const OIIO::ImageSpec& spec, const std::string& where, Visit&& visit) {
  const int w = spec.width, h = spec.height;
  const size_t pixelBytes = spec.pixel_bytes(true);
  std::vector<unsigned char> rows(size_t(std::min(h, kRowsPerChunk)) * size_t(w) * pixelBytes);
  for (int y0 = 0; y0 < h; y0 += kRowsPerChunk) {
    const int y1 = std::min(h, y0 + kRowsPerChunk);
    if (!in.read_scanlines(part, 0, y0, y1, 0, 0, spec.nchannels, OIIO::TypeUnknown, rows.data()))
      formatError(where, "cannot read pixels (truncated or damaged file): " + oneLine(in.geterror()));
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t local = size_t(y - y0) * size_t(w) + size_t(x);
        visit(size_t(y) * size_t(w) + size_t(x), rows.data() + local * pixelBytes);
      }
  }
}

// Hands rows of `height` x `width` pixels of `pixelBytes` bytes, filled by `fill(pixel, dst)`, to
// the current subimage of `out`.
template <class Fill>
void writePixels(OIIO::ImageOutput& out, int width, int height, size_t pixelBytes, const std::string& where,
                 Fill&& fill) {
  std::vector<unsigned char> rows(size_t(std::min(height, kRowsPerChunk)) * size_t(width) * pixelBytes);
  for (int y0 = 0; y0 < height; y0 += kRowsPerChunk) {
    const int y1 = std::min(height, y0 + kRowsPerChunk);
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < width; ++x) {
        const size_t local = size_t(y - y0) * size_t(width) + size_t(x);
        fill(size_t(y) * size_t(width) + size_t(x), rows.data() + local * pixelBytes);
      }
    if (!out.write_scanlines(y0, y1, 0, OIIO::TypeUnknown, rows.data()))
      throw Error(ErrorKind::Io, where + "cannot write: " + oneLine(out.geterror()));
  }
}

}  // namespace

std::string oneLine(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  for (char& ch : text)
    if (ch == '\n' || ch == '\r') ch = ' ';
  return text.empty() ? std::string("unknown OpenImageIO error") : text;
}

void formatError(const std::string& where, const std::string& problem) {
  throw Error(ErrorKind::Format, where + problem);
}

std::string sizeLimitProblem(int64_t width, int64_t height, uint64_t pixelBytes) {
  if (width > kMaxSide || height > kMaxSide)
    return std::to_string(width) + " x " + std::to_string(height) + " pixels, more than the limit of " +
           std::to_string(kMaxSide) + " per side";
  const uint64_t bytes = uint64_t(width) * uint64_t(height) * pixelBytes;
  if (bytes > kMaxPartBytes)
    return std::to_string(width) + " x " + std::to_string(height) + " pixels need " + std::to_string(bytes >> 20) +
           " MiB, more than the limit of " + std::to_string(kMaxPartBytes >> 20) + " MiB per part";
  return {};
}

const char* contentName(PartKind kind) {
  switch (kind) {
    case PartKind::Geometry: return "geometry";
    case PartKind::BaseColor: return "baseColor";
    case PartKind::LodLevel: return "lodLevel";
    case PartKind::LodTiles: return "lodTiles";
    case PartKind::Table: return "compactTable";
  }
  return "";
}

std::optional<PartKind> kindOfContent(const std::string& content) {
  for (PartKind k : {PartKind::Geometry, PartKind::BaseColor, PartKind::LodLevel, PartKind::LodTiles, PartKind::Table})
    if (content == contentName(k)) return k;
  return std::nullopt;
}

std::string geometryProblem(const GeometryImage& image) {
  const int n = image.width;
  if (std::string problem = sizeProblem(image, true); !problem.empty()) return problem;
  if (std::string problem = sizeLimitProblem(image.width, image.height, kGeometryPixelBytes); !problem.empty())
    return problem;
  const size_t pixels = image.pixels();
  if (!isValid(image.bounds)) return "bounding box is not finite or its minimum exceeds its maximum";
  if (!std::isfinite(image.sharpAngleDeg)) return "sharp angle is not finite";
  if (image.source.find('\0') != std::string::npos) return "source name contains a NUL byte";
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
  return {};
}

std::string baseColorProblem(const Rgba8Image& image) {
  if (image.width == 0 && image.height == 0 && image.rgba.empty()) return {};
  if (image.width < 1 || image.height < 1)
    return "base colour image is " + std::to_string(image.width) + " x " + std::to_string(image.height) +
           " (a side below 1 with the other non-zero, or bytes without pixels)";
  if (std::string problem = sizeLimitProblem(image.width, image.height, kBaseColorPixelBytes); !problem.empty())
    return "base colour image: " + problem;
  const size_t want = size_t(image.width) * size_t(image.height) * 4;
  if (image.rgba.size() != want)
    return "base colour image has " + std::to_string(image.rgba.size()) + " bytes, expected " + std::to_string(want) +
           " for " + std::to_string(image.width) + " x " + std::to_string(image.height);
  return {};
}

namespace {

// The geometry channels of a part of the image's size.
OIIO::ImageSpec geometryChannelSpec(const GeometryImage& image) {
  const auto& list = geometryChannels();
  OIIO::ImageSpec spec(image.width, image.height, int(list.size()), OIIO::TypeDesc::FLOAT);
  spec.channelnames.clear();
  spec.channelformats.clear();
  for (const ChannelDesc& c : list) {
    spec.channelnames.push_back(c.name);
    spec.channelformats.push_back(c.isUint ? OIIO::TypeDesc::UINT : OIIO::TypeDesc::FLOAT);
  }
  return spec;
}

// The image's own metadata: resolution (an int n for a square image, as files before rectangles
// had it; a v2i (width, height) for a rectangle), sharp angle, snapped, source, bounding box.
void imageAttributes(OIIO::ImageSpec& spec, const GeometryImage& image) {
  if (image.square()) {
    spec.attribute("gim:resolution", image.width);
  } else {
    const int size[2] = {image.width, image.height};
    spec.attribute("gim:resolution", OIIO::TypeDesc(OIIO::TypeDesc::INT, OIIO::TypeDesc::VEC2), size);
  }
  const double angle = image.sharpAngleDeg;
  spec.attribute("gim:sharpAngle", OIIO::TypeDesc::DOUBLE, &angle);
  spec.attribute("gim:snapped", image.snapped ? 1 : 0);
  spec.attribute("gim:source", image.source);
  const OIIO::TypeDesc vec3(OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::VEC3);
  spec.attribute("gim:bboxMin", vec3, &image.bounds[0][0]);
  spec.attribute("gim:bboxMax", vec3, &image.bounds[1][0]);
}

}  // namespace

OIIO::ImageSpec geometrySpec(const Chart& chart, uint32_t index) {
  OIIO::ImageSpec spec = geometryChannelSpec(chart.image);
  commonAttributes(spec, PartKind::Geometry, index, "chart" + std::to_string(index));
  spec.attribute("gim:mesh", int(chart.mesh));
  spec.attribute("gim:material", int(chart.material));
  imageAttributes(spec, chart.image);
  return spec;
}

OIIO::ImageSpec lodLevelSpec(const GeometryImage& image, uint32_t chart, int level) {
  OIIO::ImageSpec spec = geometryChannelSpec(image);
  commonAttributes(spec, PartKind::LodLevel, chart, "chart" + std::to_string(chart) + ".lod" + std::to_string(level));
  spec.attribute("gim:level", level);
  imageAttributes(spec, image);
  return spec;
}

OIIO::ImageSpec lodTilesSpec(const LodChain& lod, uint32_t chart) {
  OIIO::ImageSpec spec(lod.tiles, lod.tiles * int(lod.levelCount()), 6, OIIO::TypeDesc::FLOAT);
  spec.channelnames.assign(std::begin(kTileChannels), std::end(kTileChannels));
  commonAttributes(spec, PartKind::LodTiles, chart, "chart" + std::to_string(chart) + ".lodTiles");
  spec.attribute("gim:tiles", lod.tiles);
  return spec;
}

void writeLodTilesPixels(OIIO::ImageOutput& out, const LodChain& lod, const std::string& where) {
  writePixels(out, lod.tiles, lod.tiles * int(lod.levelCount()), kLodTilePixelBytes, where,
              [&](size_t p, unsigned char* dst) {
                LodTile t = lod.bounds[p];
                for (size_t c = 0; c < 6; ++c) std::memcpy(dst + c * 4, &tileSlot(t, c), 4);
              });
}

OIIO::ImageSpec baseColorSpec(const Rgba8Image& image, uint32_t chart) {
  OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT);
  spec.channelnames.assign(std::begin(kRgba), std::end(kRgba));
  commonAttributes(spec, PartKind::BaseColor, chart, "chart" + std::to_string(chart) + ".baseColor");
  return spec;
}

void writeGeometryPixels(OIIO::ImageOutput& out, const GeometryImage& image, const std::string& where) {
  // Every channel is 4 bytes (float or uint32), interleaved per pixel in list order.
  const auto& list = geometryChannels();
  writePixels(out, image.width, image.height, list.size() * 4, where, [&](size_t p, unsigned char* dst) {
    for (size_t c = 0; c < list.size(); ++c) {
      if (list[c].isUint)
        std::memcpy(dst + c * 4, &uintSlot(image, list[c], p), 4);
      else
        std::memcpy(dst + c * 4, &floatSlot(image, list[c], p), 4);
    }
  });
}

void writeBaseColorPixels(OIIO::ImageOutput& out, const Rgba8Image& image, const std::string& where) {
  writePixels(out, image.width, image.height, kBaseColorPixelBytes, where, [&](size_t p, unsigned char* dst) {
    for (size_t c = 0; c < 4; ++c) {
      const uint32_t v = image.rgba[p * 4 + c];
      std::memcpy(dst + c * 4, &v, 4);
    }
  });
}

void checkLayout(const OIIO::ImageSpec& spec, const std::string& where) {
  if (spec.deep) formatError(where, "deep image, expected a flat scanline image");
  if (spec.tile_width != 0) formatError(where, "tiled image, expected a scanline image");
  if (spec.depth != 1 || spec.x != 0 || spec.y != 0 || spec.z != 0)
    formatError(where, "data window does not start at (0, 0)");
  if (spec.width < 1 || spec.height < 1)
    formatError(where, "empty data window (" + std::to_string(spec.width) + " x " + std::to_string(spec.height) + ")");
  uint64_t pixelBytes = 0;
  for (int c = 0; c < spec.nchannels; ++c) pixelBytes += spec.channelformat(c).size();
  if (std::string problem = sizeLimitProblem(spec.width, spec.height, pixelBytes); !problem.empty())
    formatError(where, problem);
  // Lossy codecs (PXR24 rounds floats to 24 bits, B44 and DWA are for half) would have changed
  // the samples without a trace; gim writes ZIP, and any lossless rewrite is accepted.
  const std::string compression = spec.get_string_attribute("compression", "none");
  const std::string codec = compression.substr(0, compression.find(':'));
  if (codec != "none" && codec != "rle" && codec != "zip" && codec != "zips" && codec != "piz")
    formatError(where, "compression \"" + compression + "\" is lossy or unknown (expected zip, zips, piz, rle or none)");
}

std::optional<PartKind> partKind(const OIIO::ImageSpec& spec, const std::string& where) {
  const OIIO::ParamValue* p = spec.find_attribute("gim:content");
  if (!p) return std::nullopt;
  if (p->type() != OIIO::TypeDesc::STRING) formatError(where, "attribute gim:content is not a string");
  const std::string content = p->get_string();
  if (const std::optional<PartKind> kind = kindOfContent(content)) return kind;
  formatError(where, "unknown gim:content \"" + content +
                         "\" (expected geometry, baseColor, lodLevel, lodTiles or compactTable)");
}

int intAttribute(const OIIO::ImageSpec& spec, const char* name, const std::string& where) {
  const OIIO::ParamValue* p = spec.find_attribute(name);
  if (!p) formatError(where, std::string("missing attribute ") + name);
  if (p->type() != OIIO::TypeDesc::INT) formatError(where, std::string("attribute ") + name + " is not an int");
  return p->get<int>();
}

namespace {

// The compact part's channels: positions (quantized: two UINT words; float32: P.X P.Y P.Z),
// uv, the sample word and normal 0's code.
struct CompactChannels {
  std::vector<std::string> names;
  std::vector<OIIO::TypeDesc> types;
};
CompactChannels compactChannels(bool quantized) {
  CompactChannels c;
  if (quantized) {
    c.names = {"Pq.XY", "Pq.Z"};
    c.types = {OIIO::TypeDesc::UINT, OIIO::TypeDesc::UINT};
  } else {
    c.names = {"P.X", "P.Y", "P.Z"};
    c.types = {OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::FLOAT};
  }
  for (const char* name : {"uv.U", "uv.V"}) c.names.push_back(name), c.types.push_back(OIIO::TypeDesc::FLOAT);
  for (const char* name : {"sample", "N"}) c.names.push_back(name), c.types.push_back(OIIO::TypeDesc::UINT);
  return c;
}

uint32_t countAttribute(const OIIO::ImageSpec& spec, const char* name, const std::string& where) {
  const int v = intAttribute(spec, name, where);
  if (v < 0) formatError(where, std::string(name) + " " + std::to_string(v) + " is negative");
  return uint32_t(v);
}

void readCompactHeader(const OIIO::ImageSpec& spec, GeometryHeader& header, const std::string& where) {
  header.compact = true;
  Quantization& q = header.quantization;
  const OIIO::ParamValue* p = spec.find_attribute("gim:positions");
  if (!p) formatError(where, "missing attribute gim:positions");
  const std::string mode = p->type() == OIIO::TypeDesc::STRING ? p->get_string() : std::string();
  if (mode != "bbox16" && mode != "float32")
    formatError(where, "attribute gim:positions is not \"bbox16\" or \"float32\"");
  q.quantized = mode == "bbox16";
  if (q.quantized) {
    q.lo = vec3Attribute(spec, "gim:quantMin", where);
    q.hi = vec3Attribute(spec, "gim:quantMax", where);
    if (!isValid(Bounds{q.lo, q.hi})) formatError(where, "gim:quantMin / gim:quantMax is not a finite box (min <= max)");
  }
  const OIIO::ParamValue* e = spec.find_attribute("gim:quantError");
  if (!e) formatError(where, "missing attribute gim:quantError");
  if (e->type() != OIIO::TypeDesc::DOUBLE) formatError(where, "attribute gim:quantError is not a double");
  q.error = e->get<double>();
  header.normals = countAttribute(spec, "gim:normals", where);
  header.features = countAttribute(spec, "gim:features", where);
  const uint64_t pixels = uint64_t(spec.width) * uint64_t(spec.height);
  if (header.normals > 7 * pixels || header.features > pixels)
    formatError(where, "gim:normals " + std::to_string(header.normals) + " / gim:features " +
                           std::to_string(header.features) + " exceed what " + std::to_string(pixels) +
                           " samples can hold (7 extra normals and 1 feature each)");
  const CompactChannels c = compactChannels(q.quantized);
  channelOffsets(spec, c.names, c.types, where);
}

}  // namespace

void makeCompact(OIIO::ImageSpec& spec, const CompactImage& c, const Quantization& q) {
  const CompactChannels ch = compactChannels(q.quantized);
  spec.nchannels = int(ch.names.size());
  spec.channelnames = ch.names;
  spec.channelformats = ch.types;
  spec.format = OIIO::TypeDesc::UINT;
  spec.attribute("gim:encoding", "compact");
  spec.attribute("gim:positions", q.quantized ? "bbox16" : "float32");
  const OIIO::TypeDesc vec3(OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::VEC3);
  if (q.quantized) {
    spec.attribute("gim:quantMin", vec3, &q.lo[0]);
    spec.attribute("gim:quantMax", vec3, &q.hi[0]);
  }
  spec.attribute("gim:quantError", OIIO::TypeDesc::DOUBLE, &q.error);
  spec.attribute("gim:normals", int(c.normals));
  spec.attribute("gim:features", int(c.features));
  spec.attribute("gim:bboxMin", vec3, &c.bounds[0][0]);
  spec.attribute("gim:bboxMax", vec3, &c.bounds[1][0]);
}

void writeCompactPixels(OIIO::ImageOutput& out, const CompactImage& c, const Quantization& q,
                        const std::string& where) {
  const size_t words = q.quantized ? 6 : 7;
  writePixels(out, c.width, c.height, words * 4, where, [&](size_t p, unsigned char* dst) {
    size_t o = 0;
    const auto put = [&](const void* v) { std::memcpy(dst + o, v, 4), o += 4; };
    if (q.quantized) {
      put(&c.posXY[p]);
      put(&c.posZ[p]);
    } else {
      for (int i = 0; i < 3; ++i) put(&c.position[p][i]);
    }
    put(&c.uv[p][0]);
    put(&c.uv[p][1]);
    put(&c.sample[p]);
    put(&c.normal[p]);
  });
}

OIIO::ImageSpec tableSpec(uint32_t chart, int level, uint64_t entries) {
  OIIO::ImageSpec spec(tableWidth(entries), tableHeight(entries), 1, OIIO::TypeDesc::UINT);
  spec.channelnames = {"value"};
  commonAttributes(spec, PartKind::Table, chart,
                   "chart" + std::to_string(chart) + (level > 0 ? ".lod" + std::to_string(level) : std::string()) +
                       ".table");
  spec.attribute("gim:level", level);
  return spec;
}

void writeTablePixels(OIIO::ImageOutput& out, const CompactImage& c, const std::string& where) {
  const uint64_t entries = c.table.size();
  writePixels(out, tableWidth(entries), tableHeight(entries), 4, where, [&](size_t p, unsigned char* dst) {
    const uint32_t v = p < c.table.size() ? c.table[p] : 0u;
    std::memcpy(dst, &v, 4);
  });
}

void checkTableHeader(const OIIO::ImageSpec& spec, uint64_t entries, const std::string& where) {
  channelOffsets(spec, {"value"}, {OIIO::TypeDesc::UINT}, where);
  const int w = tableWidth(entries), h = tableHeight(entries);
  if (spec.width != w || spec.height != h)
    formatError(where, "a table of " + std::to_string(spec.width) + " x " + std::to_string(spec.height) +
                           " entries, expected " + std::to_string(w) + " x " + std::to_string(h) + " for " +
                           std::to_string(entries) + " (gim:normals + gim:features of its part: table size mismatch)");
}

void readCompactPixels(OIIO::ImageInput& in, int part, const OIIO::ImageSpec& spec, const GeometryHeader& header,
                       GeometryImage& image, const std::string& where, int tablePart, const OIIO::ImageSpec* table,
                       const std::string& tableWhere) {
  const Quantization& q = header.quantization;
  const CompactChannels ch = compactChannels(q.quantized);
  const std::vector<size_t> offset = channelOffsets(spec, ch.names, ch.types, where);
  const size_t pixels = image.pixels();
  CompactImage c;
  c.width = image.width;
  c.height = image.height;
  if (q.quantized) {
    c.posXY.resize(pixels);
    c.posZ.resize(pixels);
  } else {
    c.position.resize(pixels);
  }
  c.uv.resize(pixels);
  c.sample.resize(pixels);
  c.normal.resize(pixels);
  c.normals = header.normals;
  c.features = header.features;
  readPixels(in, part, spec, where, [&](size_t p, const unsigned char* src) {
    size_t i = 0;
    const auto get = [&](void* v) { std::memcpy(v, src + offset[i++], 4); };
    if (q.quantized) {
      get(&c.posXY[p]);
      get(&c.posZ[p]);
    } else {
      for (int a = 0; a < 3; ++a) get(&c.position[p][a]);
    }
    get(&c.uv[p][0]);
    get(&c.uv[p][1]);
    get(&c.sample[p]);
    get(&c.normal[p]);
  });
  if (tablePart >= 0) {
    const std::vector<size_t> value = channelOffsets(*table, {"value"}, {OIIO::TypeDesc::UINT}, tableWhere);
    c.table.resize(size_t(table->width) * size_t(table->height));
    readPixels(in, tablePart, *table, tableWhere,
               [&](size_t p, const unsigned char* src) { std::memcpy(&c.table[p], src + value[0], 4); });
  }
  if (std::string problem = decodeCompact(c, q, image); !problem.empty()) formatError(where, problem);
  if (std::string problem = geometryProblem(image); !problem.empty()) formatError(where, problem);
}

GeometryHeader readGeometryHeader(const OIIO::ImageSpec& spec, bool legacy, const std::string& where) {
  const std::string size = std::to_string(spec.width) + " x " + std::to_string(spec.height);
  if (spec.width < 2 || spec.height < 2) formatError(where, "image size " + size + " is below 2");
  const OIIO::ParamValue* res = spec.find_attribute("gim:resolution");
  if (!res) formatError(where, "missing attribute gim:resolution");
  if (res->type() == OIIO::TypeDesc::INT) {
    const int n = res->get<int>();
    if (n != spec.width || n != spec.height)
      formatError(where, "gim:resolution " + std::to_string(n) + " does not match the image size " + size);
  } else if (res->type() == OIIO::TypeDesc(OIIO::TypeDesc::INT, OIIO::TypeDesc::VEC2)) {
    const int* v = static_cast<const int*>(res->data());
    if (v[0] != spec.width || v[1] != spec.height)
      formatError(where, "gim:resolution " + std::to_string(v[0]) + " x " + std::to_string(v[1]) +
                             " does not match the image size " + size);
    if (v[0] == v[1]) formatError(where, "gim:resolution is a v2i for a square image (an int n is its form)");
  } else {
    formatError(where, "attribute gim:resolution is not an int or a v2i");
  }
  GeometryHeader header;
  GeometryImage& image = header.image;
  image.width = spec.width;
  image.height = spec.height;
  if (!legacy) {
    header.mesh = intAttribute(spec, "gim:mesh", where);
    header.material = intAttribute(spec, "gim:material", where);
    if (header.mesh < 0) formatError(where, "gim:mesh " + std::to_string(header.mesh) + " is negative");
    if (header.material < 0) formatError(where, "gim:material " + std::to_string(header.material) + " is negative");
  }
  {
    const OIIO::ParamValue* p = spec.find_attribute("gim:sharpAngle");
    if (!p) formatError(where, "missing attribute gim:sharpAngle");
    if (p->type() == OIIO::TypeDesc::DOUBLE)
      image.sharpAngleDeg = p->get<double>();
    else if (p->type() == OIIO::TypeDesc::FLOAT)
      image.sharpAngleDeg = p->get<float>();
    else
      formatError(where, "attribute gim:sharpAngle is not a number");
  }
  const int snapped = intAttribute(spec, "gim:snapped", where);
  if (snapped != 0 && snapped != 1) formatError(where, "attribute gim:snapped is not 0 or 1");
  image.snapped = snapped == 1;
  {
    // OIIO does not write empty string attributes, so a missing gim:source is the empty name.
    const OIIO::ParamValue* p = spec.find_attribute("gim:source");
    if (p && p->type() != OIIO::TypeDesc::STRING) formatError(where, "attribute gim:source is not a string");
    if (p) image.source = p->get_string();
  }
  image.bounds[0] = vec3Attribute(spec, "gim:bboxMin", where);
  image.bounds[1] = vec3Attribute(spec, "gim:bboxMax", where);
  if (const OIIO::ParamValue* p = spec.find_attribute("gim:encoding")) {
    if (p->type() != OIIO::TypeDesc::STRING || p->get_string() != "compact")
      formatError(where, "attribute gim:encoding is not the string \"compact\"");
    readCompactHeader(spec, header, where);
  } else {
    geometryOffsets(spec, where);
  }
  return header;
}

void readGeometryPixels(OIIO::ImageInput& in, int part, const OIIO::ImageSpec& spec, GeometryImage& image,
                        const std::string& where) {
  const auto& list = geometryChannels();
  const std::vector<size_t> offset = geometryOffsets(spec, where);
  const size_t pixels = image.pixels();
  image.position.resize(pixels);
  image.uv.resize(pixels);
  image.normal.resize(pixels * conv::kOctants);
  image.flags.resize(pixels);
  image.feature.resize(pixels);
  readPixels(in, part, spec, where, [&](size_t p, const unsigned char* src) {
    for (size_t i = 0; i < list.size(); ++i) {
      if (list[i].isUint)
        std::memcpy(&uintSlot(image, list[i], p), src + offset[i], 4);
      else
        std::memcpy(&floatSlot(image, list[i], p), src + offset[i], 4);
    }
  });
  if (std::string problem = geometryProblem(image); !problem.empty()) formatError(where, problem);
}

void checkBaseColorHeader(const OIIO::ImageSpec& spec, const std::string& where) {
  baseColorOffsets(spec, where);
}

Rgba8Image readBaseColorPixels(OIIO::ImageInput& in, int part, const OIIO::ImageSpec& spec, const std::string& where) {
  const std::vector<size_t> offset = baseColorOffsets(spec, where);
  Rgba8Image image;
  image.width = spec.width;
  image.height = spec.height;
  image.rgba.resize(size_t(spec.width) * size_t(spec.height) * 4);
  readPixels(in, part, spec, where, [&](size_t p, const unsigned char* src) {
    for (size_t c = 0; c < 4; ++c) {
      uint32_t v;
      std::memcpy(&v, src + offset[c], 4);
      if (v > 255)
        formatError(where, pixelName(p, spec.width) + ": channel " + kRgba[c] + " is " + std::to_string(v) +
                               ", above 255");
      image.rgba[p * 4 + c] = uint8_t(v);
    }
  });
  return image;
}

int readLodTilesHeader(const OIIO::ImageSpec& spec, const std::string& where) {
  channelOffsets(spec, {std::begin(kTileChannels), std::end(kTileChannels)},
                 std::vector<OIIO::TypeDesc>(6, OIIO::TypeDesc::FLOAT), where);
  const int tiles = intAttribute(spec, "gim:tiles", where);
  if (tiles < 1) formatError(where, "gim:tiles " + std::to_string(tiles) + " is below 1");
  return tiles;
}

std::vector<LodTile> readLodTilesPixels(OIIO::ImageInput& in, int part, const OIIO::ImageSpec& spec,
                                        const std::string& where) {
  const std::vector<size_t> offset =
      channelOffsets(spec, {std::begin(kTileChannels), std::end(kTileChannels)},
                     std::vector<OIIO::TypeDesc>(6, OIIO::TypeDesc::FLOAT), where);
  std::vector<LodTile> bounds(size_t(spec.width) * size_t(spec.height));
  readPixels(in, part, spec, where, [&](size_t p, const unsigned char* src) {
    for (size_t c = 0; c < 6; ++c) std::memcpy(&tileSlot(bounds[p], c), src + offset[c], 4);
  });
  return bounds;
}

}  // namespace gim::format
