#include "features/features.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <string_view>

#include "core/error.h"

namespace gim {
namespace {

// Outgoing sharp half-edges of v, ordered by edge index so that chains start deterministically.
std::vector<Halfedge> sharpOutgoing(const SurfaceMesh& mesh, const Features& f, Vertex v) {
  std::vector<Halfedge> out;
  for (const Halfedge h : mesh.outgoing(v))
    if (f.isSharp(SurfaceMesh::edge(h))) out.push_back(h);
  std::sort(out.begin(), out.end(), [](Halfedge a, Halfedge b) { return a.idx < b.idx; });
  return out;
}

// A chain passes through a vertex only when it is interior with exactly two sharp edges.
bool passThrough(const SurfaceMesh& mesh, const Features& f, Vertex v) {
  return f.sharpValence[v.idx] == 2 && !mesh.isBoundary(v);
}

// Follows sharp edges from h until a vertex where chains stop (or back to h for a loop).
SharpSegment walk(const SurfaceMesh& mesh, Features& f, Halfedge h, int32_t id) {
  SharpSegment seg;
  Halfedge first = h;
  while (true) {
    seg.halfedges.push_back(h);
    f.segmentOf[SurfaceMesh::edge(h).idx] = id;
    Vertex w = mesh.toVertex(h);
    if (!passThrough(mesh, f, w)) break;
    Halfedge next;
    for (Halfedge o : sharpOutgoing(mesh, f, w))
      if (SurfaceMesh::edge(o) != SurfaceMesh::edge(h)) next = o;
    if (next == first) {
      seg.closed = true;
      break;
    }
    if (!next.valid() || f.segmentOf[SurfaceMesh::edge(next).idx] >= 0) break;
    h = next;
  }
  return seg;
}

}  // namespace

Features detectFeatures(const SurfaceMesh& mesh, const FeatureOptions& options) {
  if (!(options.sharpAngleDeg >= 0.0 && options.sharpAngleDeg <= 180.0))
    throw Error(ErrorKind::InvalidArgument,
                "sharp angle " + std::to_string(options.sharpAngleDeg) + " degrees is outside [0, 180]");
  Features f;
  const size_t ne = mesh.numEdges(), nv = mesh.numVertices();
  f.sharp.assign(ne, 0);
  f.segmentOf.assign(ne, -1);
  f.isCorner.assign(nv, 0);
  f.sharpValence.assign(nv, 0);

  const double threshold = options.sharpAngleDeg * std::numbers::pi / 180.0;
  for (uint32_t e = 0; e < ne; ++e)
    if (!mesh.isBoundary(Edge(e)) && mesh.dihedralAngle(Edge(e)) > threshold) f.sharp[e] = 1;

  for (size_t i = 0; i < options.userEdges.size(); ++i) {
    auto [a, b] = options.userEdges[i];
    std::string where = "user edge " + std::to_string(i + 1) + " (" + std::to_string(a) + " " + std::to_string(b) + ")";
    if (a >= nv || b >= nv)
      throw Error(ErrorKind::IndexOutOfRange, where + ": vertex index out of range (" + std::to_string(nv) + " vertices)");
    Halfedge h = a == b ? Halfedge() : mesh.findHalfedge(Vertex(a), Vertex(b));
    if (!h.valid()) throw Error(ErrorKind::InvalidArgument, where + ": not an edge of the mesh");
    Edge e = SurfaceMesh::edge(h);
    if (!mesh.isBoundary(e)) f.sharp[e.idx] = 1;
  }

  for (uint32_t e = 0; e < ne; ++e) {
    if (!f.sharp[e]) continue;
    ++f.numSharpEdges;
    for (int i = 0; i < 2; ++i) {
      uint8_t& val = f.sharpValence[mesh.toVertex(mesh.halfedge(Edge(e), i)).idx];
      if (val < 255) ++val;
    }
  }
  for (uint32_t v = 0; v < nv; ++v) {
    if (f.sharpValence[v] > 2) {
      f.isCorner[v] = 1;
      f.corners.push_back(Vertex(v));
    }
  }

  // Open chains start at the lowest-index stopping vertex; what is left are closed loops.
  for (uint32_t v = 0; v < nv; ++v) {
    if (f.sharpValence[v] == 0 || passThrough(mesh, f, Vertex(v))) continue;
    for (Halfedge h : sharpOutgoing(mesh, f, Vertex(v))) {
      if (f.segmentOf[SurfaceMesh::edge(h).idx] >= 0) continue;
      f.segments.push_back(walk(mesh, f, h, int32_t(f.segments.size())));
    }
  }
  for (uint32_t e = 0; e < ne; ++e) {
    if (!f.sharp[e] || f.segmentOf[e] >= 0) continue;
    f.segments.push_back(walk(mesh, f, mesh.halfedge(Edge(e), 0), int32_t(f.segments.size())));
  }
  return f;
}

namespace {

// The whole of a regular file (fstat after opening: a FIFO or a device is refused without
// blocking), at most 4 GiB. The io module's reader does the same for mesh files; this module
// does not depend on it.
std::string readEdgeFile(const std::string& path) {
  auto fail = [&](const std::string& what) { return Error(ErrorKind::Io, path + ": " + what); };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) throw fail(std::string("cannot open edge list (") + std::strerror(errno) + ")");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw fail(std::string("read error (") + std::strerror(errno) + ")");
  if (S_ISDIR(st.st_mode)) throw fail("is a directory, not a file");
  if (!S_ISREG(st.st_mode)) throw fail("is not a regular file (a FIFO, device or socket)");
  constexpr uint64_t kMaxBytes = uint64_t(4) << 30;
  if (uint64_t(st.st_size) > kMaxBytes) throw fail("is larger than the 4 GiB limit of edge lists");
  std::string bytes;
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw fail(std::string("read error (") + std::strerror(errno) + ")");
    if (n == 0) break;
    if (bytes.size() + size_t(n) > kMaxBytes) throw fail("is larger than the 4 GiB limit of edge lists");
    bytes.append(buf, size_t(n));
  }
  return bytes;
}

}  // namespace

std::vector<std::pair<uint32_t, uint32_t>> readEdgeList(const std::string& path) {
  const std::string bytes = readEdgeFile(path);
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  size_t lineNo = 0;
  for (size_t at = 0; at < bytes.size();) {
    ++lineNo;
    size_t eol = bytes.find('\n', at);
    if (eol == std::string::npos) eol = bytes.size();
    std::string_view line(bytes.data() + at, eol - at);
    at = eol + 1;
    if (auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    const char* p = line.data();
    const char* end = p + line.size();
    auto skipSpace = [&] {
      while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
    };
    auto fail = [&](const std::string& what) {
      return Error(ErrorKind::Parse, path + ": line " + std::to_string(lineNo) + ": " + what);
    };
    skipSpace();
    if (p == end) continue;
    uint32_t v[2];
    for (int i = 0; i < 2; ++i) {
      skipSpace();
      auto [next, ec] = std::from_chars(p, end, v[i]);
      if (ec == std::errc::result_out_of_range) throw fail("vertex index out of range");
      if (ec != std::errc() || (next < end && *next != ' ' && *next != '\t' && *next != '\r'))
        throw fail("expected two non-negative vertex indices");
      p = next;
    }
    skipSpace();
    if (p != end) throw fail("expected two vertex indices, found more");
    edges.emplace_back(v[0], v[1]);
  }
  return edges;
}

}  // namespace gim
