#pragma once
// The parts of a .gim.exr file (internal to the format module, docs/format.md): a geometry part
// holds one chart's geometry image (31 channels), a base-colour part one chart's RGBA8 attribute
// image (4 UINT channels), a LOD level part one coarser level of its chain (the geometry
// channels), a LOD tiles part the chain's tile bounds (6 FLOAT channels). Writer and reader share the channel tables, the limits and the checks
// here. `where` is the message prefix ("scene.gim.exr: part 3 (chart 2): "); every problem is a
// gim::Error whose message starts with it.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "format/compact.h"
#include "gimage/scene.h"

namespace gim::format {

// Limits the reader checks on every part header before it allocates anything, and the writer
// checks so that it never writes a file the reader refuses.
inline constexpr int kMaxSide = 16384;                        // width and height of one part
inline constexpr uint64_t kMaxPartBytes = uint64_t(2) << 30;  // uncompressed pixels of one part
// Deflate (OpenEXR's ZIP) cannot shrink data more than about 1032 : 1 and PIZ, RLE and none
// less; a header whose pixels would need more than this many times the file's size is damaged.
inline constexpr uint64_t kMaxCompressionRatio = 4096;
// A sample of today's geometry layout (31 channels of 4 bytes), also what a compact one decodes into.
inline constexpr uint64_t kGeometryPixelBytes = 31 * 4;

enum class PartKind { Geometry, BaseColor, LodLevel, LodTiles, Table };
// The gim:content attribute: "geometry", "baseColor", "lodLevel", "lodTiles", "compactTable".
const char* contentName(PartKind kind);
// The kind a gim:content names, or nothing for another string.
std::optional<PartKind> kindOfContent(const std::string& content);

// "" or "W x H pixels, more than the limit of 16384 per side" / "... need N MiB, more than ...".
std::string sizeLimitProblem(int64_t width, int64_t height, uint64_t pixelBytes);
// "" or the first problem (size, finite values, unit normals, flags) of an image to write or read.
std::string geometryProblem(const GeometryImage& image);
// "" or the problem of a base-colour image: empty (0 x 0, no bytes) or 1..kMaxSide per side with
// width * height * 4 bytes.
std::string baseColorProblem(const Rgba8Image& image);

// Writer: the part's spec (channels, compression, reproducible attributes, gim:content,
// gim:chart and for geometry the chart's metadata), then its pixels into the current subimage.
OIIO::ImageSpec geometrySpec(const Chart& chart, uint32_t index);
OIIO::ImageSpec baseColorSpec(const Rgba8Image& image, uint32_t chart);
void writeGeometryPixels(OIIO::ImageOutput& out, const GeometryImage& image, const std::string& where);
void writeBaseColorPixels(OIIO::ImageOutput& out, const Rgba8Image& image, const std::string& where);
// A LOD level part: the geometry channels and the image's own metadata (as geometrySpec, without
// gim:mesh and gim:material), gim:level = level (1..L-1); its pixels are writeGeometryPixels'.
OIIO::ImageSpec lodLevelSpec(const GeometryImage& image, uint32_t chart, int level);
// The LOD tiles part: tiles x (tiles * L) pixels, pixel (i, l * tiles + j) = lod.tile(l, i, j)
// (so pixel index = bounds index), gim:tiles.
OIIO::ImageSpec lodTilesSpec(const LodChain& lod, uint32_t chart);
void writeLodTilesPixels(OIIO::ImageOutput& out, const LodChain& lod, const std::string& where);
// Compact geometry and LOD level parts (docs/format.md): makeCompact turns the spec of
// geometrySpec / lodLevelSpec into the compact one (channels, gim:encoding, gim:positions, the
// box, gim:quantError, gim:normals, gim:features, gim:bboxMin/Max of the decoded positions);
// its table part (only when c.table is not empty) follows it, gim:level = the owner's level (0
// for the chart's geometry).
void makeCompact(OIIO::ImageSpec& spec, const CompactImage& c, const Quantization& q);
void writeCompactPixels(OIIO::ImageOutput& out, const CompactImage& c, const Quantization& q, const std::string& where);
OIIO::ImageSpec tableSpec(uint32_t chart, int level, uint64_t entries);
void writeTablePixels(OIIO::ImageOutput& out, const CompactImage& c, const std::string& where);

// Reader. checkLayout: a flat scanline image at (0, 0), sides 1..kMaxSide, at most kMaxPartBytes
// of pixels (all channels, as stored), a lossless compression.
void checkLayout(const OIIO::ImageSpec& spec, const std::string& where);
// gim:content of a version-2 part, or nothing when the attribute is missing.
std::optional<PartKind> partKind(const OIIO::ImageSpec& spec, const std::string& where);
// Every attribute of an int type, throwing "<where>missing attribute <name>" / "... is not an int".
int intAttribute(const OIIO::ImageSpec& spec, const char* name, const std::string& where);

// A geometry part's header: n and the metadata (arrays still empty), mesh and material (version
// 2 geometry parts only; `legacy` reads a version-1 image or a LOD level part, which have
// neither), after checking the channels.
struct GeometryHeader {
  GeometryImage image;
  int mesh = 0, material = 0;
  bool compact = false;         // gim:encoding "compact"
  Quantization quantization;    // compact: gim:positions, the box, gim:quantError
  uint32_t normals = 0, features = 0;  // compact: gim:normals, gim:features
  uint64_t tableEntries() const { return uint64_t(normals) + features; }
};
GeometryHeader readGeometryHeader(const OIIO::ImageSpec& spec, bool legacy, const std::string& where);
// Fills image's arrays from subimage `part` and checks them (geometryProblem).
void readGeometryPixels(OIIO::ImageInput& in, int part, const OIIO::ImageSpec& spec, GeometryImage& image,
                        const std::string& where);
// A compact part's pixels and its table (tablePart < 0: none, when tableEntries() is 0), decoded
// into image and checked (decodeCompact, then geometryProblem); table problems name tableWhere.
void readCompactPixels(OIIO::ImageInput& in, int part, const OIIO::ImageSpec& spec, const GeometryHeader& header,
                       GeometryImage& image, const std::string& where, int tablePart, const OIIO::ImageSpec* table,
                       const std::string& tableWhere);
// A table part's header: the UINT channel `value` and the size tableWidth x tableHeight(entries).
void checkTableHeader(const OIIO::ImageSpec& spec, uint64_t entries, const std::string& where);
void checkBaseColorHeader(const OIIO::ImageSpec& spec, const std::string& where);
Rgba8Image readBaseColorPixels(OIIO::ImageInput& in, int part, const OIIO::ImageSpec& spec, const std::string& where);
// A LOD tiles part's header: its channels (FLOAT), and gim:tiles (>= 1), which it returns.
int readLodTilesHeader(const OIIO::ImageSpec& spec, const std::string& where);
// The part's bounds, in pixel order (= LodChain::bounds order); values are lodProblem's to check.
std::vector<LodTile> readLodTilesPixels(OIIO::ImageInput& in, int part, const OIIO::ImageSpec& spec,
                                        const std::string& where);

// OpenImageIO's error text on one line.
std::string oneLine(std::string text);
[[noreturn]] void formatError(const std::string& where, const std::string& problem);

}  // namespace gim::format
