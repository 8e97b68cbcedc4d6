// Wavefront OBJ: v, vn and f records; everything else (vt, g, o, s, usemtl, mtllib, l, p, ...)
// is skipped. Faces may reference vertices defined later (positive indices are checked at the
// end); negative indices are relative to the vertices defined so far.
#include <cstdint>
#include <string>

#include "io/soup.h"

namespace gim::io {

namespace {

struct ObjParser {
  const std::string& source;
  TextCursor c;
  Soup soup;
  std::vector<uint32_t> polygon, polygonNormals;
  std::vector<FanPolygon> fans;  // polygons of more than 4 corners, ear-clipped at the end
  bool anyNormalRef = false;

  [[noreturn]] void error(ErrorKind kind, const std::string& what) const {
    fail(kind, source, "line " + std::to_string(c.line) + ": " + what);
  }

  void readVector(double* v, int minCount, int maxCount, const char* what) {
    int n = 0;
    while (!c.atLineEnd()) {
      double x;
      if (!c.number(x)) error(ErrorKind::Parse, std::string("malformed number ") + c.here() + " in " + what);
      if (n < 3) v[n] = x;
      if (++n > maxCount) error(ErrorKind::Parse, std::string("too many values in ") + what);
    }
    if (n < minCount) error(ErrorKind::Parse, std::string("expected ") + std::to_string(minCount) + " values in " + what);
  }

  // Resolves a 1-based or negative OBJ index against `count` items defined so far. Positive
  // indices are kept as given (checked once the whole file is read). `count` is far below 2^62
  // (the file size is capped), so -count does not overflow where -i could (LLONG_MIN).
  uint32_t resolve(long long i, size_t count, const char* what) {
    if (i == 0) error(ErrorKind::IndexOutOfRange, std::string(what) + " index 0 is invalid (OBJ indices start at 1)");
    if (i < 0) {
      if (i < -(long long)count)
        error(ErrorKind::IndexOutOfRange, std::string(what) + " index " + std::to_string(i) + " out of range (" +
                                              std::to_string(count) + " defined so far)");
      return uint32_t((long long)count + i);
    }
    if (i > (long long)UINT32_MAX) error(ErrorKind::IndexOutOfRange, std::string(what) + " index " + std::to_string(i) + " out of range");
    return uint32_t(i - 1);
  }

  void readFace() {
    polygon.clear();
    polygonNormals.clear();
    while (!c.atLineEnd()) {
      long long vi, ti, ni;
      if (!c.number(vi, "/")) error(ErrorKind::Parse, "malformed face index " + c.here());
      uint32_t normal = kInvalid;
      if (c.p < c.end && *c.p == '/') {
        ++c.p;
        if (c.p < c.end && *c.p != '/' && !TextCursor::blank(*c.p) && *c.p != '\n') {
          if (!c.number(ti, "/")) error(ErrorKind::Parse, "malformed texture index " + c.here());
        }
        if (c.p < c.end && *c.p == '/') {
          ++c.p;
          if (!c.number(ni)) error(ErrorKind::Parse, "malformed normal index " + c.here());
          normal = resolve(ni, soup.normals.size(), "normal");
          anyNormalRef = true;
        }
      }
      polygon.push_back(resolve(vi, soup.points.size(), "vertex"));
      polygonNormals.push_back(normal);
    }
    if (polygon.size() < 3)
      error(ErrorKind::Parse, "face with " + std::to_string(polygon.size()) + " vertices (at least 3 needed)");
    const uint32_t polygonIndex = uint32_t(soup.rawFaces++);
    if (polygon.size() > 4) fans.push_back({soup.triangles.size(), uint32_t(polygon.size())});
    for (size_t k = 1; k + 1 < polygon.size(); ++k) {
      soup.triangles.push_back({polygon[0], polygon[k], polygon[k + 1]});
      soup.triangleLine.push_back(c.line);
      soup.trianglePolygon.push_back(polygonIndex);
      soup.cornerNormals.insert(soup.cornerNormals.end(), {polygonNormals[0], polygonNormals[k], polygonNormals[k + 1]});
    }
  }

  void run() {
    while (c.skipToToken()) {
      const std::string_view key = c.word();
      if (key == "v") {
        double v[3] = {0, 0, 0};
        readVector(v, 3, 7, "vertex");  // x y z [w] or x y z r g b (vertex colours)
        const Vec3 p(v[0], v[1], v[2]);
        const std::string vertex = "vertex " + std::to_string(soup.points.size() + 1);
        if (!isFinite(p)) error(ErrorKind::NonFinite, vertex + ": non-finite coordinate");
        if (!inFloatRange(p)) error(ErrorKind::NonFinite, vertex + ": coordinate beyond float range");
        soup.points.push_back(p);
      } else if (key == "vn") {
        double v[3] = {0, 0, 0};
        readVector(v, 3, 3, "normal");
        const Vec3 n(v[0], v[1], v[2]);
        const std::string normal = "normal " + std::to_string(soup.normals.size() + 1);
        if (!isFinite(n)) error(ErrorKind::NonFinite, normal + ": non-finite value");
        if (!inFloatRange(n)) error(ErrorKind::NonFinite, normal + ": value beyond float range");
        soup.normals.emplace_back(float(v[0]), float(v[1]), float(v[2]));
      } else if (key == "f") {
        readFace();
      }
      c.nextLine();
    }
    // Positive indices may point forward; check them now, against the whole file.
    for (size_t t = 0; t < soup.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) {
        if (soup.triangles[t][k] >= soup.points.size())
          fail(ErrorKind::IndexOutOfRange, source,
               "line " + std::to_string(soup.triangleLine[t]) + ": vertex index " +
                   std::to_string(uint64_t(soup.triangles[t][k]) + 1) + " out of range (" +
                   std::to_string(soup.points.size()) + " vertices)");
        const uint32_t n = soup.cornerNormals[3 * t + k];
        if (n != kInvalid && n >= soup.normals.size())
          fail(ErrorKind::IndexOutOfRange, source,
               "line " + std::to_string(soup.triangleLine[t]) + ": normal index " + std::to_string(uint64_t(n) + 1) +
                   " out of range (" + std::to_string(soup.normals.size()) + " normals)");
      }
    }
    triangulatePolygons(soup, fans);
    if (!anyNormalRef) {
      soup.cornerNormals.clear();
      soup.normals.clear();
    }
  }
};

}  // namespace

Soup parseObj(const std::string& source, std::string_view text) {
  ObjParser parser{source, TextCursor(text), {}, {}, {}, {}};
  parser.soup.source = source;
  parser.soup.oneBasedVertices = true;
  parser.run();
  return std::move(parser.soup);
}

}  // namespace gim::io
