#pragma once
// Internal to the io module: what every parser produces, before welding and validation, and
// the small text/number helpers the text parsers share.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "core/error.h"
#include "io/input_scene.h"
#include "io/io.h"

namespace gim::io {

// A named range of triangles (glTF: one primitive of one mesh of one node).
struct TriangleGroup {
  uint32_t firstTriangle = 0;
  std::string label;
};

// A triangle soup in the file's own vertex numbering, with enough bookkeeping to say where in
// the file a triangle or a vertex came from.
struct Soup {
  std::string source;  // the path as given; every message starts with it
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
  size_t rawFaces = 0;

  // Where each triangle came from: a 1-based line (OBJ), else a 0-based polygon number, else a
  // group (glTF). Polygons split into fans share their line / polygon number.
  std::vector<uint32_t> triangleLine;
  std::vector<uint32_t> trianglePolygon;
  std::vector<TriangleGroup> groups;
  bool oneBasedVertices = false;  // OBJ numbers its vertices from 1

  // Corner normals: index into `normals` per triangle corner (3 per triangle), kInvalid where the
  // file gives none. Empty when the file has no normals at all.
  std::vector<glm::vec3> normals;
  std::vector<uint32_t> cornerNormals;

  std::string triangleLabel(uint32_t t) const;
  std::string vertexLabel(uint32_t v) const;
};

// The largest file a reader accepts: 4 GiB (a mesh file of that size already needs tens of GiB
// of memory once parsed).
inline constexpr uint64_t kMaxFileBytes = uint64_t(4) << 30;

// Whole-file read of a regular file (checked with fstat after opening, so a FIFO, a device such
// as /dev/zero or a symbolic link to one is refused without blocking), at most kMaxFileBytes;
// throws Error(Io) naming the path ("is a directory, not a file", "is not a regular file", "is
// larger than the 4 GiB limit", "cannot open file (...)", "read error (...)").
std::string readFileBytes(const std::string& path);

// The extension in lower case (".obj"), and the same after checking it names a mesh format
// (Error(InvalidArgument) naming the path otherwise).
std::string lowerExtension(const std::string& path);
std::string meshExtension(const std::string& path);

// A polygon of more than 4 corners that a parser has stored as the fan soup.triangles[first],
// ..., soup.triangles[first + corners - 3] (corner 0 with corners k and k + 1), with its labels
// and, where the soup has them, its corner normals.
struct FanPolygon {
  size_t firstTriangle = 0;
  uint32_t corners = 0;
};
// Replaces each fan by an ear-clipping triangulation in the polygon's best-fit plane (Newell
// normal), choosing at each step the ear whose largest angle is smallest, so that no needless
// caps (angles near 180 degrees) appear; the same n - 2 triangle slots, labels and corner normals
// are kept. A polygon that is not simple in that plane (no ear left), has no area, or has more
// than kMaxEarClipCorners corners keeps its fan. Every vertex index must be valid.
inline constexpr uint32_t kMaxEarClipCorners = 10000;  // ear clipping is O(n^2) in the worst case
void triangulatePolygons(Soup& soup, const std::vector<FanPolygon>& polygons);

// Coordinates are stored as floats in geometry images: a file coordinate whose magnitude exceeds
// the float range is refused at read time ("vertex N: coordinate beyond float range").
inline bool inFloatRange(const Vec3& p) {
  constexpr double m = 3.4028234663852886e38;  // FLT_MAX
  return std::abs(p.x) <= m && std::abs(p.y) <= m && std::abs(p.z) <= m;
}

Soup parseObj(const std::string& source, std::string_view text);
Soup parseOff(const std::string& source, std::string_view text);
Soup parsePly(const std::string& source, std::string_view bytes);
// `binary`: .glb container; `baseDir` resolves external buffers.
Soup parseGltf(const std::string& source, const std::string& bytes, bool binary, const std::string& baseDir);
// The whole scene; `sceneIndex` -1 for the file's default; images decoded when `decodeImages`.
InputScene parseGltfScene(const std::string& source, const std::string& bytes, bool binary, const std::string& baseDir,
                          int sceneIndex, bool decodeImages);

// Encoders for the writers; `mesh` has been checked (sizes, index range, finite values).
std::string encodeObj(const RenderMesh& mesh);
std::string encodeGlb(const RenderMesh& mesh);

[[noreturn]] inline void fail(ErrorKind kind, const std::string& source, const std::string& what) {
  throw Error(kind, source + ": " + what);
}

inline bool isFinite(const Vec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

// A cursor over text that knows its line number. Numbers are parsed with std::from_chars and
// must end at white space, end of line, end of text or one of `stops`.
struct TextCursor {
  const char* p;
  const char* end;
  uint32_t line = 1;

  TextCursor(std::string_view text) : p(text.data()), end(text.data() + text.size()) {}

  bool atEnd() const { return p >= end; }
  static bool blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
  // Skips blanks on the current line.
  void skipBlanks() {
    while (p < end && blank(*p)) ++p;
  }
  bool atLineEnd() {
    skipBlanks();
    return p >= end || *p == '\n' || *p == '#';
  }
  // Moves past the next newline.
  void nextLine() {
    while (p < end && *p != '\n') ++p;
    if (p < end) {
      ++p;
      ++line;
    }
  }
  // Skips blanks, newlines and '#' comments; false at end of text.
  bool skipToToken() {
    for (;;) {
      skipBlanks();
      if (p >= end) return false;
      if (*p == '\n') {
        ++p;
        ++line;
      } else if (*p == '#') {
        nextLine();
      } else {
        return true;
      }
    }
  }
  std::string_view word() {
    skipBlanks();
    const char* b = p;
    while (p < end && !blank(*p) && *p != '\n') ++p;
    return {b, size_t(p - b)};
  }
  bool endsToken(const char* q, std::string_view stops) const {
    return q >= end || blank(*q) || *q == '\n' || *q == '#' || stops.find(*q) != std::string_view::npos;
  }
  template <class T>
  bool number(T& out, std::string_view stops = {}) {
    skipBlanks();
    const char* b = p;
    if (b < end && *b == '+') ++b;
    const auto [q, ec] = std::from_chars(b, end, out);
    if (ec != std::errc() || !endsToken(q, stops)) return false;
    p = q;
    return true;
  }
  // The offending token, for messages.
  std::string here() {
    skipBlanks();
    const char* q = p;
    while (q < end && !blank(*q) && *q != '\n' && q - p < 32) ++q;
    if (q == p) return "end of line";
    std::string token(1, '\'');
    token.append(p, q);
    token += '\'';
    return token;
  }
};

}  // namespace gim::io
