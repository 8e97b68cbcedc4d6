// Object File Format: "[ST][C][N]OFF", counts, vertices, polygons. Values after the first three
// of a vertex line (normals, colours, texture coordinates) and after a polygon's indices (face
// colours) are skipped up to the end of the line, which avoids having to know how many values a
// colour has.
#include <cstdint>
#include <string>

#include "io/soup.h"

namespace gim::io {

namespace {

struct OffParser {
  const std::string& source;
  TextCursor c;
  Soup soup;

  [[noreturn]] void error(ErrorKind kind, const std::string& what) const {
    fail(kind, source, "line " + std::to_string(c.line) + ": " + what);
  }
  [[noreturn]] void truncated(const std::string& what) const {
    fail(ErrorKind::Io, source, "truncated file: " + what);
  }

  // The next number, which may be on a following line.
  template <class T>
  void next(T& out, const std::string& what) {
    if (!c.skipToToken()) truncated("expected " + what);
    if (!c.number(out)) error(ErrorKind::Parse, "malformed number " + c.here() + " (expected " + what + ")");
  }

  void run() {
    if (!c.skipToToken()) fail(ErrorKind::EmptyMesh, source, "empty file");
    const std::string_view magic = c.word();
    const bool offMagic = magic.size() >= 3 && magic.substr(magic.size() - 3) == "OFF";
    std::string_view prefix = offMagic ? magic.substr(0, magic.size() - 3) : std::string_view("?");
    if (prefix.starts_with("ST")) prefix.remove_prefix(2);
    if (prefix.starts_with("C")) prefix.remove_prefix(1);
    if (prefix.starts_with("N")) prefix.remove_prefix(1);
    if (!prefix.empty())
      error(ErrorKind::Parse, "not a supported OFF header '" + std::string(magic.substr(0, 32)) +
                                  "' (expected OFF, COFF, NOFF, CNOFF or STOFF)");
    if (!c.atLineEnd()) {
      const char* mark = c.p;
      if (c.word() == "BINARY") error(ErrorKind::Parse, "binary OFF is not supported");
      c.p = mark;  // the counts may follow the header on the same line
    }

    long long nv, nf;
    next(nv, "vertex count");
    next(nf, "face count");
    const uint32_t countLine = c.line;
    c.nextLine();  // skips the edge count, which is not needed
    if (nv < 0 || nf < 0 || nv >= (long long)kInvalid)
      error(ErrorKind::Parse, "invalid counts " + std::to_string(nv) + " vertices, " + std::to_string(nf) + " faces");
    // A vertex takes at least 6 bytes ("0 0 0\n"), a face at least 8 ("3 0 1 2\n"), the last
    // one maybe without its newline: counts the rest of the file cannot hold are refused before
    // anything is reserved.
    const uint64_t left = uint64_t(c.end - c.p);
    const uint64_t need = uint64_t(nv) <= left && uint64_t(nf) <= left ? uint64_t(nv) * 6 + uint64_t(nf) * 8 : UINT64_MAX;
    if (need > left + 1)
      fail(ErrorKind::Io, source, "truncated file: line " + std::to_string(countLine) + ": vertex or face count exceeds file size (" +
                                      std::to_string(nv) + " vertices and " + std::to_string(nf) + " faces need more than the " +
                                      std::to_string(left) + " bytes left)");

    soup.points.reserve(size_t(nv));
    for (long long i = 0; i < nv; ++i) {
      Vec3 p;
      const std::string what = "vertex " + std::to_string(i) + " of " + std::to_string(nv);
      for (int k = 0; k < 3; ++k) next(p[k], what);
      if (!isFinite(p)) error(ErrorKind::NonFinite, "vertex " + std::to_string(i) + ": non-finite coordinate");
      if (!inFloatRange(p)) error(ErrorKind::NonFinite, "vertex " + std::to_string(i) + ": coordinate beyond float range");
      soup.points.push_back(p);
      c.nextLine();
    }
    std::vector<uint32_t> polygon;
    std::vector<FanPolygon> fans;  // polygons of more than 4 corners, ear-clipped at the end
    for (long long f = 0; f < nf; ++f) {
      const std::string what = "face " + std::to_string(f) + " of " + std::to_string(nf);
      long long n;
      next(n, what);
      if (n < 3) error(ErrorKind::Parse, "face " + std::to_string(f) + " has " + std::to_string(n) + " vertices (at least 3 needed)");
      polygon.clear();
      for (long long k = 0; k < n; ++k) {
        long long i;
        next(i, what);
        if (i < 0 || i >= nv)
          error(ErrorKind::IndexOutOfRange, "face " + std::to_string(f) + ": vertex index " + std::to_string(i) +
                                                " out of range (" + std::to_string(nv) + " vertices)");
        polygon.push_back(uint32_t(i));
      }
      if (polygon.size() > 4) fans.push_back({soup.triangles.size(), uint32_t(polygon.size())});
      for (size_t k = 1; k + 1 < polygon.size(); ++k) {
        soup.triangles.push_back({polygon[0], polygon[k], polygon[k + 1]});
        soup.trianglePolygon.push_back(uint32_t(f));
      }
      c.nextLine();
    }
    soup.rawFaces = size_t(nf);
    triangulatePolygons(soup, fans);
  }
};

}  // namespace

Soup parseOff(const std::string& source, std::string_view text) {
  OffParser parser{source, TextCursor(text), {}};
  parser.soup.source = source;
  parser.run();
  return std::move(parser.soup);
}

}  // namespace gim::io
