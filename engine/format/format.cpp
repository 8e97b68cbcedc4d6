#include "format/format.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>

#include <OpenImageIO/imageio.h>

#include "core/error.h"
#include "core/printable.h"
#include "format/exr_headers.h"
#include "format/parts.h"
#include "format/scene_json.h"

namespace gim {

namespace {

namespace fs = std::filesystem;
using format::formatError;
using format::oneLine;
using format::PartKind;

constexpr int kLegacyVersion = 1;

void removeQuietly(const std::string& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

// ---- Writing ----

void checkScene(const std::string& path, const Scene& scene) {
  const std::string where = path + ": cannot write scene: ";
  if (scene.charts.empty())
    throw Error(ErrorKind::InvalidArgument, where + "no charts (a .gim.exr file holds at least one)");
  if (std::string problem = scene.structureProblem(); !problem.empty())
    throw Error(ErrorKind::InvalidArgument, where + problem);
  for (size_t c = 0; c < scene.charts.size(); ++c) {
    const Chart& chart = scene.charts[c];
    std::string problem = format::geometryProblem(chart.image);
    if (problem.empty()) problem = format::baseColorProblem(chart.baseColor);
    if (problem.empty()) {
      if (std::string p = lodProblem(chart.image, chart.lod); !p.empty()) problem = "LOD chain: " + p;
    }
    for (size_t l = 0; problem.empty() && l < chart.lod.levels.size(); ++l)
      if (std::string p = format::geometryProblem(chart.lod.levels[l]); !p.empty())
        problem = "LOD level " + std::to_string(l + 1) + ": " + p;
    if (!problem.empty()) throw Error(ErrorKind::InvalidArgument, where + "chart " + std::to_string(c) + ": " + problem);
  }
}

void writeParts(const std::string& path, const std::string& tmp, const Scene& scene, const std::string& json,
                const WriteOptions& options) {
  struct Part {
    PartKind kind;
    uint32_t chart;
    int level;  // LodLevel: 1..L-1; Table: its part's level (0: the chart's geometry)
  };
  std::vector<OIIO::ImageSpec> specs;
  std::vector<Part> parts;
  // Compact: per chart its quantization and every level's encoding (level 0 first).
  std::vector<format::Quantization> quant(options.compact ? scene.charts.size() : 0);
  std::vector<std::vector<format::CompactImage>> encoded(quant.size());
  const auto compactPart = [&](uint32_t c, int level) {
    if (!options.compact) return;
    const format::CompactImage& e = encoded[c][size_t(level)];
    format::makeCompact(specs.back(), e, quant[c]);
    if (e.table.empty()) return;
    specs.push_back(format::tableSpec(c, level, e.table.size()));
    parts.push_back({PartKind::Table, c, level});
  };
  for (uint32_t c = 0; c < uint32_t(scene.charts.size()); ++c) {
    const Chart& chart = scene.charts[c];
    if (options.compact) {
      quant[c] = format::chooseQuantization(chart);
      encoded[c].push_back(format::encodeCompact(chart.image, quant[c]));
      for (const GeometryImage& level : chart.lod.levels) encoded[c].push_back(format::encodeCompact(level, quant[c]));
    }
    specs.push_back(format::geometrySpec(chart, c));
    parts.push_back({PartKind::Geometry, c, 0});
    compactPart(c, 0);
    if (!chart.baseColor.empty()) {
      specs.push_back(format::baseColorSpec(chart.baseColor, c));
      parts.push_back({PartKind::BaseColor, c, 0});
    }
    if (chart.lod.empty()) continue;
    for (size_t l = 0; l < chart.lod.levels.size(); ++l) {
      specs.push_back(format::lodLevelSpec(chart.lod.levels[l], c, int(l + 1)));
      parts.push_back({PartKind::LodLevel, c, int(l + 1)});
      compactPart(c, int(l + 1));
    }
    specs.push_back(format::lodTilesSpec(chart.lod, c));
    parts.push_back({PartKind::LodTiles, c, 0});
  }
  OIIO::ImageSpec& first = specs[0];
  first.attribute("gim:version", options.compact ? kCompactFormatVersion : kFormatVersion);
  first.attribute("gim:scene", json);
  first.attribute("gim:octants",
                  "octant k spans neighbour directions k..k+1 counter-clockwise (gim_conventions.h, docs/format.md)");
  first.attribute("gim:flags", "bit 0 quad split B-D, bits 1-2 snap kind (1 corner, 2 edge), bit 3 pass 2, bit 4 border");
  // The parts of a multi-part OpenEXR file share one display window: the union of their sizes.
  int width = 0, height = 0;
  for (const OIIO::ImageSpec& s : specs) width = std::max(width, s.width), height = std::max(height, s.height);
  for (OIIO::ImageSpec& s : specs) s.full_x = 0, s.full_y = 0, s.full_width = width, s.full_height = height;

  auto out = OIIO::ImageOutput::create(tmp);
  if (!out) throw Error(ErrorKind::Io, path + ": cannot create an OpenEXR writer: " + oneLine(OIIO::geterror()));
  if (!out->open(tmp, int(specs.size()), specs.data()))
    throw Error(ErrorKind::Io, path + ": cannot write: " + oneLine(out->geterror()));
  const std::string where = path + ": ";
  for (size_t i = 0; i < specs.size(); ++i) {
    if (i > 0 && !out->open(tmp, specs[i], OIIO::ImageOutput::AppendSubimage))
      throw Error(ErrorKind::Io, path + ": cannot write: " + oneLine(out->geterror()));
    const Part& p = parts[i];
    const Chart& chart = scene.charts[p.chart];
    switch (p.kind) {
      case PartKind::Geometry:
      case PartKind::LodLevel:
        if (options.compact)
          format::writeCompactPixels(*out, encoded[p.chart][size_t(p.level)], quant[p.chart], where);
        else
          format::writeGeometryPixels(*out, p.level == 0 ? chart.image : chart.lod.levels[size_t(p.level - 1)], where);
        break;
      case PartKind::BaseColor: format::writeBaseColorPixels(*out, chart.baseColor, where); break;
      case PartKind::LodTiles: format::writeLodTilesPixels(*out, chart.lod, where); break;
      case PartKind::Table: format::writeTablePixels(*out, encoded[p.chart][size_t(p.level)], where); break;
    }
  }
  if (!out->close()) throw Error(ErrorKind::Io, path + ": cannot write: " + oneLine(out->geterror()));
}

// ---- Reading ----

// Bytes of memory available now (MemAvailable), or 0 when unknown.
uint64_t availableMemory() {
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  uint64_t kib = 0;
  while (meminfo >> key >> kib) {
    if (key == "MemAvailable:") return kib * 1024;
    meminfo.ignore(256, '\n');
  }
  const long pages = ::sysconf(_SC_AVPHYS_PAGES), size = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && size > 0 ? uint64_t(pages) * uint64_t(size) : 0;
}

// Adds a part's pixel bytes to the running total and refuses totals no honest file describes
// (more than kMaxCompressionRatio times the file size) or this machine can hold.
// `bytes` are the part's pixels as stored, `memory` what reading it holds (a compact geometry
// part decodes into the 124 bytes a sample of today's layout).
struct Budget {
  uint64_t fileBytes, available, total = 0, memory = 0;

  void add(uint64_t bytes, uint64_t decoded, const std::string& where) {
    total += bytes;
    memory += std::max(bytes, decoded);
    if (total > format::kMaxCompressionRatio * fileBytes)
      formatError(where, "the headers describe " + std::to_string(total) + " bytes of pixels, more than " +
                             std::to_string(format::kMaxCompressionRatio) + " times the file's " +
                             std::to_string(fileBytes) + " bytes (damaged header)");
    if (available > 0 && memory > available / 2)
      throw Error(ErrorKind::Resource, where + "the file's pixels need " + std::to_string(memory >> 20) +
                                           " MiB, more than half the memory available (" +
                                           std::to_string(available >> 20) + " MiB)");
  }
};

// "<path>: part 3 (chart 2): ", "... (chart 2 base colour): ", "... (chart 2 level 1): ",
// "... (chart 2 LOD tiles): ".
std::string partWhere(const std::string& path, size_t part, PartKind kind, uint32_t chart, int level = 0) {
  std::string what;
  switch (kind) {
    case PartKind::Geometry: break;
    case PartKind::BaseColor: what = " base colour"; break;
    case PartKind::LodLevel: what = " level " + std::to_string(level); break;
    case PartKind::LodTiles: what = " LOD tiles"; break;
    case PartKind::Table: what = level > 0 ? " level " + std::to_string(level) + " table" : " table"; break;
  }
  return path + ": part " + std::to_string(part) + " (chart " + std::to_string(chart) + what + "): ";
}

// The raw headers of a gim file, checked before OpenImageIO (and OpenEXR) sizes anything by
// them: a gim:version on part 0; per part a scanline image (OpenEXR sizes a tiled part's tables
// by its levels and tiles), channels, an offset table the file can hold, kMaxSide and
// kMaxPartBytes; all parts together the Budget.
void checkRawHeaders(const std::string& path, const std::vector<format::ExrPartHeader>& headers, uint64_t fileBytes) {
  if (!headers[0].hasVersion) formatError(path + ": ", "not a gim geometry image (no gim:version attribute)");
  const bool legacy = headers[0].version == kLegacyVersion;
  Budget budget{fileBytes, availableMemory()};
  for (size_t i = 0; i < headers.size(); ++i) {
    const format::ExrPartHeader& h = headers[i];
    std::string where = path + ": ";
    if (!legacy || headers.size() > 1) {
      where += "part " + std::to_string(i) + ": ";
      const std::optional<PartKind> kind = format::kindOfContent(h.content);
      if (h.chart >= 0 && kind && ((kind != PartKind::LodLevel && kind != PartKind::Table) || h.level >= 0))
        where = partWhere(path, i, *kind, uint32_t(h.chart), h.level);
    }
    if (!h.layoutProblem.empty()) formatError(where, h.layoutProblem + " (damaged or foreign header)");
    if (h.tiled || (!h.type.empty() && h.type != "scanlineimage"))
      formatError(where, "a " + (h.type.empty() ? std::string("tiled") : "\"" + printable(h.type) + "\"") +
                             " part (gim files hold scanline images only)");
    if (h.width < 1 || h.height < 1)
      formatError(where, "empty or missing data window (" + std::to_string(h.width) + " x " + std::to_string(h.height) + ")");
    if (h.pixelBytes == 0) formatError(where, "no channels");
    if (std::string problem = format::sizeLimitProblem(h.width, h.height, h.pixelBytes); !problem.empty())
      formatError(where, problem);
    if (h.chunkCount && *h.chunkCount < 0)
      formatError(where, "negative chunkCount " + std::to_string(*h.chunkCount) + " (damaged header)");
    if (const uint64_t entries = format::offsetTableEntries(h); entries > fileBytes / 8)
      formatError(where, "the header claims " + std::to_string(entries) + " chunks, more than a file of " +
                             std::to_string(fileBytes) + " bytes can index (damaged header)");
    const uint64_t pixels = uint64_t(h.width) * uint64_t(h.height);
    const bool geometry = h.content == "geometry" || h.content == "lodLevel" || legacy;
    budget.add(pixels * h.pixelBytes, geometry ? pixels * format::kGeometryPixelBytes : 0, where);
  }
}

struct File {
  std::unique_ptr<OIIO::ImageInput> in;
  OIIO::ImageSpec first;                        // part 0's header
  std::vector<format::ExrPartHeader> headers;   // every part's, as the file's bytes say
  uint64_t bytes = 0;                           // the file's size
  int version = 0;
};

File openFile(const std::string& path) {
  File f;
  {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(ErrorKind::Io, path + ": no such file");
    if (fs::is_directory(path, ec)) throw Error(ErrorKind::Io, path + ": is a directory");
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw Error(ErrorKind::Io, path + ": cannot open for reading");
    f.bytes = fs::file_size(path, ec);
    if (ec) throw Error(ErrorKind::Io, path + ": cannot read the file size: " + ec.message());
  }
  f.headers = format::readExrHeaders(path, f.bytes);
  checkRawHeaders(path, f.headers, f.bytes);
  // Always the OpenEXR reader: a renamed PNG is a foreign file, not something to decode.
  f.in = OIIO::ImageInput::create("openexr");
  if (!f.in) throw Error(ErrorKind::Io, path + ": no OpenEXR reader in OpenImageIO: " + oneLine(OIIO::geterror()));
  if (!f.in->open(path, f.first)) formatError(path + ": ", "not a readable OpenEXR file: " + oneLine(f.in->geterror()));
  const std::string where = path + ": ";
  if (!f.first.find_attribute("gim:version")) formatError(where, "not a gim geometry image (no gim:version attribute)");
  f.version = format::intAttribute(f.first, "gim:version", where);
  if (f.version != kLegacyVersion && f.version != kFormatVersion && f.version != kCompactFormatVersion)
    formatError(where, "unsupported gim:version " + std::to_string(f.version) + " (this build reads versions " +
                           std::to_string(kLegacyVersion) + ", " + std::to_string(kFormatVersion) + " and " +
                           std::to_string(kCompactFormatVersion) + ")");
  return f;
}

// OpenImageIO's view of part `i` must be the size its raw header claims (checkRawHeaders).
void checkSameSize(const File& f, size_t i, const OIIO::ImageSpec& spec, const std::string& where) {
  const format::ExrPartHeader& h = f.headers[i];
  if (spec.width != h.width || spec.height != h.height)
    formatError(where, "OpenImageIO reads " + std::to_string(spec.width) + " x " + std::to_string(spec.height) +
                           " pixels where the header says " + std::to_string(h.width) + " x " + std::to_string(h.height));
}

GeometryImage readLegacy(const std::string& path, File& f) {
  const std::string where = path + ": ";
  format::checkLayout(f.first, where);
  checkSameSize(f, 0, f.first, where);
  format::GeometryHeader header = format::readGeometryHeader(f.first, true, where);
  namingOutOfMemory(where, "reading the pixels", [&] { format::readGeometryPixels(*f.in, 0, f.first, header.image, where); });
  f.in->close();
  return std::move(header.image);
}

struct Part {
  OIIO::ImageSpec spec;
  PartKind kind;
  uint32_t chart;
  int level = 0;                // LOD level parts: gim:level
  int tiles = 0;                // the LOD tiles part: gim:tiles
  std::string where;            // "<path>: part 3 (chart 2): "
  format::GeometryHeader geometry;  // geometry and LOD level parts: the checked header
};

// Version 3 files hold compact geometry and LOD level parts only, version 2 files none.
void checkEncoding(const File& f, const Part& p) {
  const bool wantCompact = f.version == kCompactFormatVersion;
  if (p.geometry.compact != wantCompact)
    formatError(p.where, std::string(p.geometry.compact ? "a compact" : "an uncompact") + " geometry part in a version-" +
                             std::to_string(f.version) + " file (compact parts are version " +
                             std::to_string(kCompactFormatVersion) + " and only there)");
}

// Every part's header, checked (order, sizes, channels, attributes) before any pixel is read.
std::vector<Part> readHeaders(const std::string& path, File& f, size_t& charts) {
  const int count = std::max(1, f.first.get_int_attribute("oiio:subimages", 1));
  if (size_t(count) != f.headers.size())
    formatError(path + ": ", "OpenImageIO reads " + std::to_string(count) + " parts where the file has " +
                                 std::to_string(f.headers.size()) + " headers");
  std::vector<Part> parts;
  charts = 0;
  for (int i = 0; i < count; ++i) {
    std::string where = path + ": part " + std::to_string(i) + ": ";
    Part p;
    if (i == 0) {
      p.spec = f.first;
    } else {
      if (!f.in->seek_subimage(i, 0)) formatError(where, "cannot read the header: " + oneLine(f.in->geterror()));
      p.spec = f.in->spec();
    }
    const std::optional<PartKind> kind = format::partKind(p.spec, where);
    if (!kind) formatError(where, "missing attribute gim:content");
    const int chart = format::intAttribute(p.spec, "gim:chart", where);
    p.kind = *kind;
    // A compact part with table entries is followed directly by its table part, which is
    // otherwise transparent to the order below: `prev` is the part before it.
    const Part* last = parts.empty() ? nullptr : &parts.back();
    if (last && (last->kind == PartKind::Geometry || last->kind == PartKind::LodLevel) &&
        last->geometry.tableEntries() > 0 && p.kind != PartKind::Table)
      formatError(last->where, "its table part (" + std::to_string(last->geometry.tableEntries()) +
                                   " entries) does not follow it (parts out of order or missing)");
    if (p.kind == PartKind::Table) {
      p.level = format::intAttribute(p.spec, "gim:level", where);
      if (!last || last->kind == PartKind::Table || last->chart != uint32_t(chart) || last->level != p.level ||
          !(last->kind == PartKind::Geometry || last->kind == PartKind::LodLevel) || last->geometry.tableEntries() == 0)
        formatError(where, "a table of chart " + std::to_string(chart) + " level " + std::to_string(p.level) +
                               " that does not follow a compact part of that chart and level with table entries "
                               "(parts out of order)");
    }
    const Part* prev = last && last->kind == PartKind::Table ? &parts[parts.size() - 2] : last;
    // A chart's parts: geometry, base colour (optional), LOD levels 1..L-1 and the LOD tiles
    // (both or neither). The current chart is charts - 1.
    const bool sameChart = prev && chart == int(charts) - 1 && prev->chart == uint32_t(chart);
    if (p.kind == PartKind::Geometry || p.kind == PartKind::BaseColor) {
      if (prev && prev->kind == PartKind::LodLevel)
        formatError(prev->where, "LOD levels without a lodTiles part after them (parts out of order or missing)");
    }
    if (p.kind == PartKind::Geometry && chart != int(charts))
      formatError(where, "geometry of chart " + std::to_string(chart) + " where chart " + std::to_string(charts) +
                             " was expected (parts out of order)");
    if (p.kind == PartKind::BaseColor && (!sameChart || prev->kind != PartKind::Geometry))
      formatError(where, "base colour of chart " + std::to_string(chart) +
                             " does not follow that chart's geometry part (parts out of order)");
    if (p.kind == PartKind::LodLevel) {
      p.level = format::intAttribute(p.spec, "gim:level", where);
      if (!sameChart || prev->kind == PartKind::LodTiles)
        formatError(where, "LOD level " + std::to_string(p.level) + " of chart " + std::to_string(chart) +
                               " does not follow that chart's geometry part (parts out of order)");
      const int expected = prev->kind == PartKind::LodLevel ? prev->level + 1 : 1;
      if (p.level != expected)
        formatError(where, "LOD level " + std::to_string(p.level) + " of chart " + std::to_string(chart) +
                               " where level " + std::to_string(expected) +
                               " was expected (parts out of order or a level missing)");
    }
    if (p.kind == PartKind::LodTiles && (!sameChart || prev->kind != PartKind::LodLevel))
      formatError(where, "LOD tiles of chart " + std::to_string(chart) +
                             " do not follow that chart's LOD level parts (parts out of order or missing)");
    p.chart = uint32_t(chart);
    p.where = partWhere(path, size_t(i), p.kind, p.chart, p.level);
    format::checkLayout(p.spec, p.where);
    checkSameSize(f, size_t(i), p.spec, p.where);
    switch (p.kind) {
      case PartKind::Geometry:
        p.geometry = format::readGeometryHeader(p.spec, false, p.where);
        checkEncoding(f, p);
        ++charts;
        break;
      case PartKind::BaseColor: format::checkBaseColorHeader(p.spec, p.where); break;
      case PartKind::Table: format::checkTableHeader(p.spec, last->geometry.tableEntries(), p.where); break;
      case PartKind::LodLevel: {
        p.geometry = format::readGeometryHeader(p.spec, true, p.where);
        checkEncoding(f, p);
        // The previous level: the chart's geometry (behind its table and base colour, if any) or level - 1.
        size_t back = parts.size() - 1;
        while (parts[back].kind != PartKind::Geometry && parts[back].kind != PartKind::LodLevel) --back;
        const Part& finer = parts[back];
        const GeometryImage& fine = finer.geometry.image;
        if (!fine.square())
          formatError(p.where, "level " + std::to_string(p.level - 1) + " is " + std::to_string(fine.width) + " x " +
                                   std::to_string(fine.height) + ": level-of-detail chains are square");
        const int n = fine.width, want = (n - 1) / 2 + 1;
        if (n < 3 || (n - 1) % 2 != 0)
          formatError(p.where, "level " + std::to_string(p.level - 1) + " is " + std::to_string(n) + " x " +
                                   std::to_string(n) + ", which has no coarser level (n - 1 is not even)");
        if (p.geometry.image.width != want || p.geometry.image.height != want)
          formatError(p.where, "level " + std::to_string(p.level) + " is " + std::to_string(p.geometry.image.width) +
                                   " x " + std::to_string(p.geometry.image.height) + ", expected " + std::to_string(want) +
                                   " x " + std::to_string(want) + " (half of level " + std::to_string(p.level - 1) +
                                   "'s " + std::to_string(n) + ")");
        break;
      }
      case PartKind::LodTiles: {
        p.tiles = format::readLodTilesHeader(p.spec, p.where);
        const int64_t levels = int64_t(prev->level) + 1;
        if (p.spec.width != p.tiles || int64_t(p.spec.height) != int64_t(p.tiles) * levels)
          formatError(p.where, "tile bounds of " + std::to_string(p.spec.width) + " x " +
                                   std::to_string(p.spec.height) + " pixels, expected " + std::to_string(p.tiles) +
                                   " x " + std::to_string(int64_t(p.tiles) * levels) + " (gim:tiles " +
                                   std::to_string(p.tiles) + ", " + std::to_string(levels) + " levels)");
        break;
      }
    }
    parts.push_back(std::move(p));
  }
  {
    const Part& last = parts.back();
    if ((last.kind == PartKind::Geometry || last.kind == PartKind::LodLevel) && last.geometry.tableEntries() > 0)
      formatError(last.where, "its table part (" + std::to_string(last.geometry.tableEntries()) +
                                  " entries) does not follow it (parts out of order or missing)");
    const Part& owner = last.kind == PartKind::Table ? parts[parts.size() - 2] : last;
    if (owner.kind == PartKind::LodLevel)
      formatError(owner.where, "LOD levels without a lodTiles part after them (parts out of order or missing)");
  }
  return parts;
}

Scene readVersion2(const std::string& path, File& f, bool oneChart) {
  size_t charts = 0;
  std::vector<Part> parts = readHeaders(path, f, charts);
  if (oneChart && charts != 1)
    formatError(path + ": ", "holds " + std::to_string(charts) + " charts; use readSceneFile");
  Scene scene;
  {
    const Part& first = parts[0];
    const OIIO::ParamValue* p = first.spec.find_attribute("gim:scene");
    if (!p) formatError(first.where, "missing attribute gim:scene");
    if (p->type() != OIIO::TypeDesc::STRING) formatError(first.where, "attribute gim:scene is not a string");
    format::sceneFromJson(p->get_string(), charts, scene, first.where);
  }
  for (const Part& p : parts) {
    if (p.kind != PartKind::Geometry) continue;
    if (size_t(p.geometry.mesh) >= scene.meshes.size())
      formatError(p.where, "gim:mesh " + std::to_string(p.geometry.mesh) + " does not exist (the scene has " +
                               std::to_string(scene.meshes.size()) + " meshes)");
    if (size_t(p.geometry.material) >= scene.materials.size())
      formatError(p.where, "gim:material " + std::to_string(p.geometry.material) + " does not exist (the scene has " +
                               std::to_string(scene.materials.size()) + " materials)");
    Chart chart;
    chart.mesh = uint32_t(p.geometry.mesh);
    chart.material = uint32_t(p.geometry.material);
    scene.charts.push_back(std::move(chart));
  }
  if (std::string problem = scene.structureProblem(); !problem.empty())
    formatError(parts[0].where + "gim:scene: ", problem);
  for (size_t i = 0; i < parts.size(); ++i) {
    Part& p = parts[i];
    Chart& chart = scene.charts[p.chart];
    namingOutOfMemory(p.where, "reading the pixels", [&] {
      switch (p.kind) {
        case PartKind::Geometry:
        case PartKind::LodLevel: {
          GeometryImage* image = &chart.image;
          if (p.kind == PartKind::LodLevel) {
            chart.lod.levels.emplace_back();
            image = &chart.lod.levels.back();
          }
          *image = std::move(p.geometry.image);
          if (!p.geometry.compact) {
            format::readGeometryPixels(*f.in, int(i), p.spec, *image, p.where);
          } else {
            // Its table, if any, is the next part (readHeaders); the loop skips it.
            const bool table = p.geometry.tableEntries() > 0;
            format::readCompactPixels(*f.in, int(i), p.spec, p.geometry, *image, p.where, table ? int(i + 1) : -1,
                                      table ? &parts[i + 1].spec : nullptr, table ? parts[i + 1].where : p.where);
          }
          break;
        }
        case PartKind::BaseColor: chart.baseColor = format::readBaseColorPixels(*f.in, int(i), p.spec, p.where); break;
        case PartKind::Table: break;
        case PartKind::LodTiles:
          chart.lod.tiles = p.tiles;
          chart.lod.bounds = format::readLodTilesPixels(*f.in, int(i), p.spec, p.where);
          if (std::string problem = lodProblem(chart.image, chart.lod); !problem.empty())
            formatError(p.where, "LOD chain: " + problem);
          break;
      }
    });
  }
  f.in->close();
  return scene;
}

}  // namespace

void writeSceneFile(const std::string& path, const Scene& scene, const WriteOptions& options) {
  checkScene(path, scene);
  const std::string json = format::sceneToJson(scene, path + ": cannot write scene: ");
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid()) + ".exr";
  try {
    writeParts(path, tmp, scene, json, options);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw Error(ErrorKind::Io, path + ": cannot write: " + ec.message());
  } catch (...) {
    removeQuietly(tmp);
    throw;
  }
}

Scene readSceneFile(const std::string& path) {
  File f = openFile(path);
  if (f.version == kLegacyVersion) {
    GeometryImage image = readLegacy(path, f);
    const std::string source = image.source;
    return singleMeshScene({std::move(image)}, source);
  }
  return readVersion2(path, f, false);
}

void writeGeometryImage(const std::string& path, const GeometryImage& image) {
  writeSceneFile(path, singleMeshScene({image}, image.source));
}

GeometryImage readGeometryImage(const std::string& path) {
  File f = openFile(path);
  if (f.version == kLegacyVersion) return readLegacy(path, f);
  return std::move(readVersion2(path, f, true).charts[0].image);
}

int readFormatVersion(const std::string& path) { return openFile(path).version; }

}  // namespace gim
