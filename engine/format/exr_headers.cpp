#include "format/exr_headers.h"

#include <algorithm>
#include <cstring>
#include <fstream>

#include "core/error.h"

namespace gim::format {

namespace {

// OpenEXR file layout (openexr.com, "OpenEXR File Layout"): magic number, version field, then
// headers of attributes (name\0 type\0 int32 size, value), each header closed by an empty name;
// a multi-part file closes its list of headers with one more empty header.
constexpr unsigned char kMagic[4] = {0x76, 0x2f, 0x31, 0x01};
constexpr uint32_t kMultiPartFlag = 0x1000, kLongNamesFlag = 0x400;

// The attribute types a gim file holds (OpenImageIO's writer, the gim attributes) with the size
// OpenEXR reads for each whatever the size field says (0: the size field's, as for strings);
// chlist is parsed on its own. Any other type (stringvector, preview, ...) is refused before
// OpenEXR reads it: some of them are sized by counts inside their values.
int32_t typeSize(const std::string& type) {
  static const std::pair<const char*, int32_t> kTypes[] = {
      {"string", 0},  {"int", 4},    {"float", 4},  {"double", 8},  {"compression", 1}, {"lineOrder", 1},
      {"box2i", 16},  {"box2f", 16}, {"v2i", 8},    {"v2f", 8},     {"v3i", 12},        {"v3f", 12},
      {"v2d", 16},    {"v3d", 24},   {"m33f", 36},  {"m44f", 64},   {"m33d", 72},       {"m44d", 128},
      {"rational", 8}, {"timecode", 8}, {"keycode", 28}, {"chromaticities", 32}, {"envmap", 1}, {"tiledesc", 9}};
  for (const auto& [name, size] : kTypes)
    if (type == name) return size;
  return -1;
}
constexpr int32_t kMaxChannelListBytes = 1 << 20;

int32_t littleInt(const unsigned char* b) {
  return int32_t(uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24);
}

class Reader {
public:
  Reader(const std::string& path, uint64_t fileBytes) : path_(path), in_(path, std::ios::binary), size_(fileBytes) {
    if (!in_) throw Error(ErrorKind::Io, path + ": cannot open for reading");
  }
  // OpenEXR reads names of at most 31 bytes unless the version field sets the long-names flag
  // (then 255), and reads a longer one as two fields: such a name is a problem of the part.
  size_t maxName = 31;

  [[noreturn]] void fail(const std::string& why) const {
    throw Error(ErrorKind::Format, path_ + ": not a readable OpenEXR file: " + why);
  }
  void read(void* dst, uint64_t n) {
    if (n > size_ - pos_) fail("the headers run past the end of the file (" + std::to_string(size_) + " bytes)");
    in_.read(static_cast<char*>(dst), std::streamsize(n));
    if (!in_) fail("cannot read the headers");
    pos_ += n;
  }
  void skip(uint64_t n) {
    if (n > size_ - pos_) fail("the headers run past the end of the file (" + std::to_string(size_) + " bytes)");
    in_.seekg(std::streamoff(n), std::ios::cur);
    pos_ += n;
  }
  int32_t int32() {
    unsigned char b[4];
    read(b, 4);
    return littleInt(b);
  }
  // A NUL-terminated name of at most 255 bytes (long names), "" for the terminating empty name.
  std::string name() {
    std::string s;
    for (;;) {
      char c;
      read(&c, 1);
      if (c == '\0') return s;
      if (s.size() == 255) fail("a name in the headers is longer than 255 bytes");
      s.push_back(c);
    }
  }

private:
  std::string path_;
  std::ifstream in_;
  uint64_t size_, pos_ = 0;
};

// Sum of the sample sizes in a chlist value: (name\0, int32 type, 4 bytes, 2 x int32) per channel,
// closed by an empty name that must be the value's last byte (OpenEXR reads up to it, not to the
// size field: anything after it would be read as the next attribute).
uint64_t channelBytes(Reader& r, const std::vector<unsigned char>& list, std::string& problem) {
  uint64_t bytes = 0;
  size_t at = 0;
  while (at < list.size() && list[at] != 0) {
    const void* end = std::memchr(list.data() + at, 0, list.size() - at);
    if (!end) r.fail("unterminated channel name");
    const size_t length = size_t(static_cast<const unsigned char*>(end) - (list.data() + at));
    if (length > r.maxName && problem.empty())
      problem = "a channel name of " + std::to_string(length) + " bytes (at most " + std::to_string(r.maxName) + " here)";
    at = size_t(static_cast<const unsigned char*>(end) - list.data()) + 1;
    if (list.size() - at < 16) r.fail("truncated channel list");
    const int32_t type = littleInt(list.data() + at);
    if (type < 0 || type > 2) r.fail("unknown channel type " + std::to_string(type));
    bytes += type == 1 ? 2 : 4;  // HALF, else UINT or FLOAT
    at += 16;
  }
  if (at + 1 != list.size() && problem.empty()) problem = "the channel list does not end at its size";
  return bytes;
}

}  // namespace

uint64_t offsetTableEntries(const ExrPartHeader& h) {
  if (h.chunkCount) return uint64_t(std::max(*h.chunkCount, 0));
  if (h.height < 1) return 0;
  // Scanlines per block (OpenEXR's compression enum): NONE, RLE, ZIPS 1; ZIP, PXR24 16;
  // PIZ, B44, B44A, DWAA 32; DWAB 256.
  uint64_t lines = 1;
  switch (h.compression) {
    case 3: case 5: lines = 16; break;
    case 4: case 6: case 7: case 8: lines = 32; break;
    case 9: lines = 256; break;
    default: break;
  }
  return (uint64_t(h.height) + lines - 1) / lines;
}

std::vector<ExrPartHeader> readExrHeaders(const std::string& path, uint64_t fileBytes) {
  Reader r(path, fileBytes);
  unsigned char magic[4];
  if (fileBytes < 8) r.fail("too short (" + std::to_string(fileBytes) + " bytes)");
  r.read(magic, 4);
  if (std::memcmp(magic, kMagic, 4) != 0) r.fail("no OpenEXR magic number");
  const uint32_t version = uint32_t(r.int32());
  const bool multiPart = (version & kMultiPartFlag) != 0;
  if (version & kLongNamesFlag) r.maxName = 255;
  std::vector<ExrPartHeader> parts;
  for (;;) {
    std::string attribute = r.name();
    if (attribute.empty()) {
      if (multiPart && !parts.empty()) break;  // the empty header that ends the list
      r.fail("empty header");
    }
    ExrPartHeader h;
    for (; !attribute.empty(); attribute = r.name()) {
      const std::string type = r.name();
      const int32_t size = r.int32();
      if (size < 0) r.fail("attribute " + attribute + " has a negative size");
      if (h.layoutProblem.empty()) {
        const int32_t expected = type == "chlist" ? 0 : typeSize(type);
        if (attribute.size() > r.maxName || type.size() > r.maxName)
          h.layoutProblem = "attribute name or type longer than " + std::to_string(r.maxName) + " bytes";
        else if (expected < 0)
          h.layoutProblem = "attribute " + attribute + " of type " + type + ", which gim files do not hold";
        else if (expected > 0 && size != expected)
          h.layoutProblem = "attribute " + attribute + " of type " + type + " has " + std::to_string(size) +
                            " bytes, not " + std::to_string(expected);
      }
      if (attribute == "dataWindow" && type == "box2i" && size == 16) {
        const int64_t x0 = r.int32(), y0 = r.int32(), x1 = r.int32(), y1 = r.int32();
        h.width = x1 - x0 + 1;
        h.height = y1 - y0 + 1;
      } else if (attribute == "channels" && type == "chlist") {
        if (size > kMaxChannelListBytes) r.fail("a channel list of " + std::to_string(size) + " bytes");
        std::vector<unsigned char> list(static_cast<size_t>(size));
        r.read(list.data(), list.size());
        h.pixelBytes = channelBytes(r, list, h.layoutProblem);
      } else if ((attribute == "gim:version" || attribute == "gim:chart") && type == "int" && size == 4) {
        if (attribute == "gim:version") h.hasVersion = true;
        (attribute == "gim:version" ? h.version : h.chart) = r.int32();
      } else if (attribute == "gim:level" && type == "int" && size == 4) {
        h.level = r.int32();
      } else if (attribute == "chunkCount" && type == "int" && size == 4) {
        h.chunkCount = r.int32();
      } else if (attribute == "compression" && type == "compression" && size == 1) {
        unsigned char c;
        r.read(&c, 1);
        h.compression = c;
      } else if (attribute == "type" && type == "string" && size <= 64) {
        h.type.resize(size_t(size));
        r.read(h.type.data(), h.type.size());
      } else if (attribute == "gim:content" && type == "string" && size <= 64) {
        h.content.resize(size_t(size));
        r.read(h.content.data(), h.content.size());
      } else {
        if (attribute == "gim:version") h.hasVersion = true;
        if (attribute == "tiles") h.tiled = true;
        r.skip(uint64_t(size));
      }
    }
    parts.push_back(std::move(h));
    if (!multiPart) break;
  }
  return parts;
}

}  // namespace gim::format
