// Stanford PLY, ASCII and binary (both byte orders). Reads x, y, z of "vertex" (any scalar type)
// and the vertex_indices / vertex_index list of "face"; every other property and element is
// skipped by its declared type.
#include <algorithm>
#include <bit>
#include <cstring>
#include <string>

#include "io/soup.h"

namespace gim::io {

namespace {

enum class Scalar { I8, U8, I16, U16, I32, U32, F32, F64 };

int scalarSize(Scalar s) {
  switch (s) {
    case Scalar::I8: case Scalar::U8: return 1;
    case Scalar::I16: case Scalar::U16: return 2;
    case Scalar::I32: case Scalar::U32: case Scalar::F32: return 4;
    case Scalar::F64: return 8;
  }
  return 0;
}

bool parseScalar(std::string_view name, Scalar& out) {
  struct Entry { const char* a; const char* b; Scalar s; };
  static const Entry table[] = {
      {"char", "int8", Scalar::I8},     {"uchar", "uint8", Scalar::U8},     {"short", "int16", Scalar::I16},
      {"ushort", "uint16", Scalar::U16}, {"int", "int32", Scalar::I32},     {"uint", "uint32", Scalar::U32},
      {"float", "float32", Scalar::F32}, {"double", "float64", Scalar::F64},
  };
  for (const Entry& e : table)
    if (name == e.a || name == e.b) {
      out = e.s;
      return true;
    }
  return false;
}

struct Property {
  std::string name;
  Scalar type = Scalar::F32;
  bool list = false;
  Scalar countType = Scalar::U8;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};

enum class Format { Ascii, Little, Big };

struct PlyParser {
  PlyParser(const std::string& s, std::string_view b) : source(s), bytes(b) {}

  const std::string& source;
  std::string_view bytes;
  Format format = Format::Ascii;
  std::vector<Element> elements;
  size_t dataStart = 0;
  Soup soup;
  std::vector<FanPolygon> fans;  // polygons of more than 4 corners, ear-clipped at the end

  // Data cursors: text for ASCII, a byte offset for binary.
  TextCursor text{std::string_view()};
  size_t pos = 0;
  const Element* element = nullptr;
  uint64_t item = 0;

  [[noreturn]] void headerError(const std::string& what) const { fail(ErrorKind::Parse, source, "header: " + what); }

  std::string where() const {
    std::string s = "element '" + element->name + "' item " + std::to_string(item) + " of " + std::to_string(element->count);
    if (format == Format::Ascii) s = "line " + std::to_string(text.line) + " (" + s + ")";
    return s;
  }

  void parseHeader() {
    size_t at = 0;
    bool first = true, sawFormat = false;
    for (;;) {
      if (at >= bytes.size()) headerError("no end_header line");
      size_t eol = bytes.find('\n', at);
      if (eol == std::string_view::npos) eol = bytes.size();
      std::string_view line = bytes.substr(at, eol - at);
      at = std::min(eol + 1, bytes.size());
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      TextCursor c(line);
      const std::string_view key = c.word();
      if (first) {
        if (key != "ply") fail(ErrorKind::Parse, source, "not a PLY file (missing 'ply' magic)");
        first = false;
        continue;
      }
      if (key.empty() || key == "comment" || key == "obj_info") continue;
      if (key == "end_header") break;
      if (key == "format") {
        const std::string_view f = c.word();
        if (f == "ascii") format = Format::Ascii;
        else if (f == "binary_little_endian") format = Format::Little;
        else if (f == "binary_big_endian") format = Format::Big;
        else headerError("unknown format '" + std::string(f) + "'");
        sawFormat = true;
      } else if (key == "element") {
        Element e;
        e.name = std::string(c.word());
        if (!c.number(e.count)) headerError("element '" + e.name + "' has no valid count");
        elements.push_back(std::move(e));
      } else if (key == "property") {
        if (elements.empty()) headerError("property before any element");
        Property p;
        std::string_view type = c.word();
        if (type == "list") {
          p.list = true;
          const std::string_view countType = c.word();
          if (!parseScalar(countType, p.countType)) headerError("unknown list count type '" + std::string(countType) + "'");
          type = c.word();
        }
        if (!parseScalar(type, p.type)) headerError("unknown property type '" + std::string(type) + "'");
        p.name = std::string(c.word());
        elements.back().properties.push_back(std::move(p));
      } else {
        headerError("unknown header line '" + std::string(line.substr(0, 40)) + "'");
      }
    }
    if (!sawFormat) headerError("no format line");
    dataStart = at;
  }

  // One value of a property, as a double (exact for every integer type).
  double value(Scalar s) {
    if (format == Format::Ascii) {
      if (!text.skipToToken()) fail(ErrorKind::Io, source, "truncated file: " + where() + " is incomplete");
      double v;
      if (!text.number(v)) fail(ErrorKind::Parse, source, where() + ": malformed number " + text.here());
      return v;
    }
    const int n = scalarSize(s);
    if (bytes.size() - pos < size_t(n))
      fail(ErrorKind::Io, source, "truncated binary data: " + where() + " is incomplete");
    unsigned char b[8];
    std::memcpy(b, bytes.data() + pos, size_t(n));
    pos += size_t(n);
    if ((format == Format::Big) != (std::endian::native == std::endian::big)) std::reverse(b, b + n);
    switch (s) {
      case Scalar::I8: return double(int8_t(b[0]));
      case Scalar::U8: return double(b[0]);
      case Scalar::I16: { int16_t v; std::memcpy(&v, b, 2); return v; }
      case Scalar::U16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
      case Scalar::I32: { int32_t v; std::memcpy(&v, b, 4); return v; }
      case Scalar::U32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
      case Scalar::F32: { float v; std::memcpy(&v, b, 4); return v; }
      case Scalar::F64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0;
  }

  uint64_t listCount(const Property& p) {
    const double n = value(p.countType);
    if (!(n >= 0 && n <= 0xffffffff && n == std::floor(n)))
      fail(ErrorKind::Parse, source, where() + ": invalid list length for '" + p.name + "'");
    return uint64_t(n);
  }

  void skipProperty(const Property& p) {
    if (!p.list) {
      value(p.type);
      return;
    }
    const uint64_t n = listCount(p);
    if (format != Format::Ascii) {
      const uint64_t size = n * uint64_t(scalarSize(p.type));
      if (bytes.size() - pos < size) fail(ErrorKind::Io, source, "truncated binary data: " + where() + " is incomplete");
      pos += size_t(size);
      return;
    }
    for (uint64_t i = 0; i < n; ++i) value(p.type);
  }

  void readVertices(const Element& e) {
    int axis[3] = {-1, -1, -1};
    for (size_t i = 0; i < e.properties.size(); ++i) {
      const Property& p = e.properties[i];
      for (int k = 0; k < 3; ++k)
        if (p.name == std::string_view(&"xyz"[k], 1) && !p.list) axis[k] = int(i);
    }
    if (axis[0] < 0 || axis[1] < 0 || axis[2] < 0) fail(ErrorKind::Parse, source, "header: element 'vertex' lacks x, y or z");
    soup.points.reserve(size_t(e.count));  // checkCounts(): each item has bytes in the file
    for (item = 0; item < e.count; ++item) {
      Vec3 p(0);
      for (size_t i = 0; i < e.properties.size(); ++i) {
        const Property& prop = e.properties[i];
        if (int(i) == axis[0]) p.x = value(prop.type);
        else if (int(i) == axis[1]) p.y = value(prop.type);
        else if (int(i) == axis[2]) p.z = value(prop.type);
        else skipProperty(prop);
      }
      if (!isFinite(p)) fail(ErrorKind::NonFinite, source, "vertex " + std::to_string(item) + ": non-finite coordinate");
      if (!inFloatRange(p)) fail(ErrorKind::NonFinite, source, "vertex " + std::to_string(item) + ": coordinate beyond float range");
      soup.points.push_back(p);
    }
  }

  void readFaces(const Element& e, uint64_t numVertices) {
    int list = -1;
    for (size_t i = 0; i < e.properties.size(); ++i) {
      const Property& p = e.properties[i];
      if (p.list && (p.name == "vertex_indices" || p.name == "vertex_index") && list < 0) list = int(i);
    }
    if (list < 0) fail(ErrorKind::Parse, source, "header: element 'face' has no vertex_indices list");
    std::vector<uint32_t> polygon;
    for (item = 0; item < e.count; ++item) {
      for (size_t i = 0; i < e.properties.size(); ++i) {
        const Property& prop = e.properties[i];
        if (int(i) != list) {
          skipProperty(prop);
          continue;
        }
        const uint64_t n = listCount(prop);
        if (n < 3) fail(ErrorKind::Parse, source, "face " + std::to_string(item) + " has " + std::to_string(n) + " vertices (at least 3 needed)");
        polygon.clear();
        for (uint64_t k = 0; k < n; ++k) {
          const double v = value(prop.type);
          if (!(v >= 0 && double(v) < double(numVertices)) || v != std::floor(v))
            fail(ErrorKind::IndexOutOfRange, source, "face " + std::to_string(item) + ": vertex index " +
                                                         std::to_string(v < 0 ? (long long)v : (long long)std::min(v, 1e18)) +
                                                         " out of range (" + std::to_string(numVertices) + " vertices)");
          polygon.push_back(uint32_t(v));
        }
        if (polygon.size() > 4) fans.push_back({soup.triangles.size(), uint32_t(polygon.size())});
        for (size_t k = 1; k + 1 < polygon.size(); ++k) {
          soup.triangles.push_back({polygon[0], polygon[k], polygon[k + 1]});
          soup.trianglePolygon.push_back(uint32_t(item));
        }
      }
    }
    soup.rawFaces += size_t(e.count);
  }

  void skipElement(const Element& e) {
    if (e.properties.empty()) return;
    const bool fixed = std::none_of(e.properties.begin(), e.properties.end(), [](const Property& p) { return p.list; });
    if (fixed && format != Format::Ascii) {
      uint64_t size = 0;
      for (const Property& p : e.properties) size += uint64_t(scalarSize(p.type));
      if (e.count > (bytes.size() - pos) / size)
        fail(ErrorKind::Io, source, "truncated binary data: element '" + e.name + "' is incomplete");
      pos += size_t(e.count * size);
      return;
    }
    for (item = 0; item < e.count; ++item)
      for (const Property& p : e.properties) skipProperty(p);
  }

  // The fewest bytes one item of `e` can take: binary, its scalars (a list: its count); ASCII, a
  // digit and a separator per property (a list: its count).
  uint64_t minItemBytes(const Element& e) const {
    uint64_t n = 0;
    for (const Property& p : e.properties) n += format == Format::Ascii ? 2 : uint64_t(scalarSize(p.list ? p.countType : p.type));
    return n;
  }

  // Element counts the data cannot hold are refused before anything is reserved or looped over.
  void checkCounts() const {
    const uint64_t left = bytes.size() - dataStart, limit = left + (format == Format::Ascii ? 1 : 0);  // last newline
    uint64_t need = 0;
    for (const Element& e : elements) {
      const uint64_t size = minItemBytes(e);
      if (size > 0 && (e.count > (limit - need) / size))
        fail(ErrorKind::Io, source, "truncated file: header: element '" + e.name + "' count " + std::to_string(e.count) +
                                        " exceeds file size (" + std::to_string(left) + " bytes of data)");
      need += e.count * size;
    }
  }

  void run() {
    bool readVertexElement = false;
    parseHeader();
    checkCounts();
    text = TextCursor(bytes.substr(dataStart));
    text.line = uint32_t(std::count(bytes.begin(), bytes.begin() + ptrdiff_t(dataStart), '\n')) + 1;
    pos = dataStart;
    uint64_t numVertices = 0;
    bool sawVertices = false;
    for (const Element& e : elements)
      if (e.name == "vertex") {
        numVertices = e.count;
        sawVertices = true;
        break;
      }
    if (!sawVertices) fail(ErrorKind::Parse, source, "header: no 'vertex' element");
    if (numVertices > 0xffffffffull) fail(ErrorKind::Parse, source, "header: too many vertices");
    for (const Element& e : elements) {
      element = &e;
      if (e.name == "vertex" && !readVertexElement) {
        readVertexElement = true;
        readVertices(e);
      } else if (e.name == "face") {
        readFaces(e, numVertices);
      } else {
        skipElement(e);
      }
    }
    triangulatePolygons(soup, fans);
  }
};

}  // namespace

Soup parsePly(const std::string& source, std::string_view bytes) {
  PlyParser parser(source, bytes);
  parser.soup.source = source;
  parser.run();
  return std::move(parser.soup);
}

}  // namespace gim::io
