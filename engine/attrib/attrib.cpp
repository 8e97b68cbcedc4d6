#include "attrib/attrib.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>
#include <thread>

#include "core/error.h"
#include "eval/bvh.h"
#include "gim_conventions.h"
#include "param/param.h"
#include "snap/snap.h"

namespace gim {

namespace {

constexpr int kMaxWidth = 32768;
constexpr double kOnSurface = 1e-6;  // "lies on a triangle": within this fraction of the diagonal

[[noreturn]] void fail(ErrorKind kind, const std::string& what) { throw Error(kind, "attrib: " + what); }

bool finite(const glm::vec2& v) { return std::isfinite(v.x) && std::isfinite(v.y); }
bool finite(const glm::vec4& v) { return finite(glm::vec2(v.x, v.y)) && finite(glm::vec2(v.z, v.w)); }
bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

void checkInputs(const GeometryImage& image, const SurfaceMesh& disk, const std::vector<Vec2>& diskUv,
                 const ColorSource& src, int scale) {
  if (const std::string problem = sizeProblem(image); !problem.empty()) fail(ErrorKind::InvalidArgument, problem);
  if (image.uv.size() != image.pixels())
    fail(ErrorKind::InvalidArgument, std::to_string(image.uv.size()) + " sample uv for " + std::to_string(image.width) +
                                         " x " + std::to_string(image.height));
  for (size_t p = 0; p < image.uv.size(); ++p)
    if (!finite(image.uv[p]))
      fail(ErrorKind::NonFinite, "sample (" + std::to_string(p % size_t(image.width)) + ", " +
                                     std::to_string(p / size_t(image.width)) + ") has a non-finite uv");
  if (scale < 1) fail(ErrorKind::InvalidArgument, "texture scale " + std::to_string(scale) + " is below 1");
  const int side = std::max(image.width, image.height);
  if ((long long)scale * (side - 1) + 1 > kMaxWidth)
    fail(ErrorKind::Resource, "attribute image of " + std::to_string((long long)scale * (side - 1) + 1) +
                                  " texels a side is too large (at most " + std::to_string(kMaxWidth) + ")");
  if (diskUv.size() != disk.numVertices())
    fail(ErrorKind::InvalidArgument,
         std::to_string(diskUv.size()) + " uv for " + std::to_string(disk.numVertices()) + " disk vertices");
  for (size_t v = 0; v < diskUv.size(); ++v)
    if (!std::isfinite(diskUv[v].x) || !std::isfinite(diskUv[v].y))
      fail(ErrorKind::NonFinite, "disk vertex " + std::to_string(v) + " has a non-finite uv");
  if (disk.numFaces() == 0) fail(ErrorKind::InvalidArgument, "the disk mesh has no faces");

  const size_t nt = src.triangles.size();
  if (nt == 0) fail(ErrorKind::InvalidArgument, "the colour source has no triangles");
  const auto checkCorners = [&](size_t size, const char* what) {
    if (size != 0 && size != 3 * nt)
      fail(ErrorKind::InvalidArgument, std::to_string(size) + " corner " + what + " for " + std::to_string(nt) +
                                           " triangles (3 per triangle or none)");
  };
  checkCorners(src.cornerTexcoords.size(), "texcoords");
  checkCorners(src.cornerColors.size(), "colours");
  for (size_t p = 0; p < src.points.size(); ++p)
    if (!finite(src.points[p])) fail(ErrorKind::NonFinite, "source point " + std::to_string(p) + " is not finite");
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = src.triangles[t][size_t(k)];
      if (v >= src.points.size())
        fail(ErrorKind::IndexOutOfRange, "source triangle " + std::to_string(t) + " refers to point " +
                                             std::to_string(v) + " of " + std::to_string(src.points.size()));
      if (!src.cornerTexcoords.empty() && !finite(src.cornerTexcoords[3 * t + size_t(k)]))
        fail(ErrorKind::NonFinite, "source triangle " + std::to_string(t) + " has a non-finite texcoord");
      if (!src.cornerColors.empty() && !finite(src.cornerColors[3 * t + size_t(k)]))
        fail(ErrorKind::NonFinite, "source triangle " + std::to_string(t) + " has a non-finite colour");
    }
  }
  if (const InputTexture* tex = src.texture) {
    const Rgba8Image& im = tex->image;
    if (im.width <= 0 || im.height <= 0 || im.rgba.size() != size_t(im.width) * size_t(im.height) * 4)
      fail(ErrorKind::InvalidArgument, "texture '" + tex->name + "' has " + std::to_string(im.rgba.size()) +
                                           " bytes for " + std::to_string(im.width) + " x " +
                                           std::to_string(im.height) + " texels");
  }
}

double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }

// The source triangles with unit normals and a BVH: which triangle a surface point lies on.
class SourceSurface {
public:
  explicit SourceSurface(const ColorSource& src) : src_(src), normal_(src.triangles.size()) {
    std::vector<eval::Box> boxes(src.triangles.size());
    eval::Box all;
    for (size_t t = 0; t < src.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) boxes[t].grow(corner(uint32_t(t), k));
      all.grow(boxes[t]);
      const Vec3 n = glm::cross(corner(uint32_t(t), 1) - corner(uint32_t(t), 0), corner(uint32_t(t), 2) - corner(uint32_t(t), 0));
      const double len = glm::length(n);
      normal_[t] = len > 0 ? n / len : Vec3(0);
    }
    bvh_ = eval::Bvh(boxes);
    const double diagonal = glm::length(all.hi - all.lo);
    eps2_ = std::max(kOnSurface * kOnSurface * diagonal * diagonal, 1e-300);
  }

  Vec3 corner(uint32_t t, int k) const { return src_.points[src_.triangles[t][size_t(k)]]; }
  double distance2(uint32_t t, const Vec3& q, Vec3* closest = nullptr) const {
    return eval::pointTriangleDistance2(q, corner(t, 0), corner(t, 1), corner(t, 2), closest);
  }
  bool onTriangle(uint32_t t, const Vec3& q) const { return distance2(t, q) <= eps2_; }

  // The triangle q lies on whose normal agrees best with n; the nearest when q lies on none.
  // Score max(d^2, eps^2) + eps^2 (1 - n_t . n): never below d^2, so the BVH's pruning stays exact;
  // every triangle q lies on scores within [eps^2, 3 eps^2], ranked by normal agreement.
  uint32_t find(const Vec3& q, const Vec3& n, uint32_t hint) const {
    const auto score = [&](uint32_t t) {
      return std::max(distance2(t, q), eps2_) + eps2_ * (1.0 - glm::dot(normal_[t], n));
    };
    return bvh_.nearest(q, score, hint).primitive;
  }

  // Barycentric weights (of corners 0, 1, 2) of q's closest point on triangle t.
  Vec3 weights(uint32_t t, const Vec3& q) const {
    Vec3 c;
    distance2(t, q, &c);
    const Vec3 a = corner(t, 0), e0 = corner(t, 1) - a, e1 = corner(t, 2) - a, d = c - a;
    const double d00 = glm::dot(e0, e0), d01 = glm::dot(e0, e1), d11 = glm::dot(e1, e1);
    const double denom = d00 * d11 - d01 * d01;
    if (!(denom > 1e-30 * d00 * d11)) {  // degenerate: the corner nearest to the closest point
      int best = 0;
      double bestD = glm::dot(d, d);
      for (int k = 1; k < 3; ++k) {
        const Vec3 dk = c - corner(t, k);
        if (glm::dot(dk, dk) < bestD) best = k, bestD = glm::dot(dk, dk);
      }
      Vec3 w(0);
      w[best] = 1;
      return w;
    }
    const double d20 = glm::dot(d, e0), d21 = glm::dot(d, e1);
    Vec3 w(0, std::clamp((d11 * d20 - d01 * d21) / denom, 0.0, 1.0), std::clamp((d00 * d21 - d01 * d20) / denom, 0.0, 1.0));
    const double s = w.y + w.z;
    if (s > 1) w /= s;
    w.x = 1 - w.y - w.z;
    return w;
  }

private:
  const ColorSource& src_;
  std::vector<Vec3> normal_;
  eval::Bvh bvh_;
  double eps2_ = 0;
};

// Per-texel work, shared read-only by the worker threads once prepareFaces has run over every
// disk face.
class Sampler {
public:
  Sampler(const GeometryImage& image, const SurfaceMesh& disk, const std::vector<Vec2>& diskUv,
          const ColorSource& src, int scale)
      : image_(image), disk_(disk), diskUv_(diskUv), src_(src), scale_(scale), locator_(disk, diskUv),
        surface_(src), faces_(disk.numFaces()),
        extent_(GridShape{image.width, image.height}.extent()) {
    const Vec2 o = transformTexcoord(src.ref, Vec2(0, 0));
    texOrigin_ = o;
    texU_ = transformTexcoord(src.ref, Vec2(1, 0)) - o;
    texV_ = transformTexcoord(src.ref, Vec2(0, 1)) - o;
    buildStencils();
  }

  int width() const { return scale_ * (image_.width - 1) + 1; }
  int height() const { return scale_ * (image_.height - 1) + 1; }
  size_t numFaces() const { return faces_.size(); }

  // Disk faces [begin, end): corners, normal, and the source triangle under the centroid with
  // the source weights of the face's corners when all three lie on it (then every point of the
  // face does, and its source weights are the face weights mapped linearly).
  void prepareFaces(size_t begin, size_t end) {
    uint32_t hint = kInvalid;
    for (size_t f = begin; f < end; ++f) {
      FaceInfo& info = faces_[f];
      const auto v = disk_.vertices(Face(uint32_t(f)));
      for (int k = 0; k < 3; ++k) info.v[k] = v[size_t(k)].idx;
      Halfedge h = disk_.halfedge(Face(uint32_t(f)));
      for (int k = 0; k < 3; ++k, h = disk_.next(h)) info.neighbour[k] = disk_.face(SurfaceMesh::opposite(h)).idx;
      info.normal = disk_.faceNormal(Face(uint32_t(f)));
      const Vec3 centroid = (position(info, 0) + position(info, 1) + position(info, 2)) / 3.0;
      info.source = hint = surface_.find(centroid, info.normal, hint);
      info.linear = true;
      for (int k = 0; k < 3; ++k) {
        info.linear = info.linear && surface_.onTriangle(info.source, position(info, k));
        info.sourceWeights[k] = surface_.weights(info.source, position(info, k));
      }
    }
  }

  void row(int j, uint8_t* out) const {
    uint32_t face = kInvalid, source = kInvalid;
    for (int i = 0, w = width(); i < w; ++i) {
      const glm::dvec4 c = colorAt(parameterPoint(i, j), face, source);
      for (int k = 0; k < 3; ++k) out[4 * i + k] = linearToSrgb(c[k]);
      out[4 * i + 3] = uint8_t(std::clamp(c[3], 0.0, 1.0) * 255.0 + 0.5);
    }
  }

private:
  struct FaceInfo {
    uint32_t v[3];
    uint32_t neighbour[3];  // faces across the three edges (kInvalid on the border)
    Vec3 normal;
    uint32_t source = kInvalid;
    bool linear = false;
    Vec3 sourceWeights[3];  // source weights of corner k
  };

  Vec3 position(const FaceInfo& info, int k) const { return disk_.positions()[info.v[k]]; }

  // The regular-grid triangle under texel (i, j) of a quad (by its diagonal bit), as corner
  // pixel offsets and barycentric weights, for every texel position in a quad: entry
  // [(d * (scale + 1) + fy) * (scale + 1) + fx], fx, fy in texels from the quad's corner A.
  struct Stencil {
    int dx[3], dy[3];
    double w[3];
  };

  void buildStencils() {
    const int m = scale_ + 1;
    stencils_.resize(size_t(2 * m * m));
    for (uint32_t d = 0; d < 2; ++d) {
      for (int iy = 0; iy < m; ++iy) {
        for (int ix = 0; ix < m; ++ix) {
          const Vec2 f(double(ix) / scale_, double(iy) / scale_);
          // t0 lies right of / below the diagonal (A-C: fx >= fy; B-D: fx + fy <= 1).
          const uint32_t t = d == 0 ? (ix >= iy ? 0u : 1u) : (ix + iy <= scale_ ? 0u : 1u);
          Stencil& st = stencils_[size_t((int(d) * m + iy) * m + ix)];
          Vec2 c[3];
          for (uint32_t k = 0; k < 3; ++k) {
            const uint32_t q = conv::kTriCorner[d * 6 + t * 3 + k];
            st.dx[k] = conv::kCornerDx[q];
            st.dy[k] = conv::kCornerDy[q];
            c[k] = Vec2(st.dx[k], st.dy[k]);
          }
          const double area = cross(c[1] - c[0], c[2] - c[0]);
          st.w[1] = cross(f - c[0], c[2] - c[0]) / area;
          st.w[2] = cross(c[1] - c[0], f - c[0]) / area;
          st.w[0] = 1.0 - st.w[1] - st.w[2];
        }
      }
    }
  }

  // Grid quad and texel offset in it of texel index i along an axis of `samples` samples.
  void cell(int i, int samples, int& q, int& f) const {
    q = i / scale_;
    f = i - q * scale_;
    if (q >= samples - 1) q = samples - 2, f = scale_;
  }

  // The parameter point the reconstruction puts at texel (i, j): the regular-grid triangle of
  // its quad (by the diagonal bit), those barycentric weights on the samples' deformed uv.
  Vec2 parameterPoint(int i, int j) const {
    int x, y, fx, fy;
    cell(i, image_.width, x, fx);
    cell(j, image_.height, y, fy);
    const size_t n = size_t(image_.width);
    const int d = (image_.flags[size_t(y) * n + size_t(x)] & conv::kFlagDiagonalBD) ? 1 : 0;
    const int m = scale_ + 1;
    const Stencil& st = stencils_[size_t((d * m + fy) * m + fx)];
    Vec2 p(0.0);
    for (int k = 0; k < 3; ++k) p += st.w[k] * Vec2(image_.uv[(size_t(y + st.dy[k])) * n + size_t(x + st.dx[k])]);
    return p * extent_;
  }

  // p's weights in face f when p lies strictly inside it (every sub-area positive).
  bool strictlyInside(uint32_t f, Vec2 p, Vec3& bary) const {
    const FaceInfo& info = faces_[f];
    const Vec2 a = diskUv_[info.v[0]], b = diskUv_[info.v[1]], c = diskUv_[info.v[2]];
    const double w0 = cross(b - p, c - p), w1 = cross(c - p, a - p), w2 = cross(a - p, b - p);
    if (!(w0 > 0 && w1 > 0 && w2 > 0)) return false;
    const double inv = 1.0 / (w0 + w1 + w2);
    bary = Vec3(w0 * inv, w1 * inv, 1.0 - w0 * inv - w1 * inv);
    return true;
  }

  // UvLocator::locate, first trying the previous texel's face and its neighbours: a point
  // strictly inside a face lies in no other (the parameterization has no overlaps), so the
  // shortcut finds the face the locator would.
  UvLocator::Hit locate(Vec2 p, uint32_t& face) const {
    Vec3 bary;
    if (face != kInvalid) {
      if (strictlyInside(face, p, bary)) return {Face(face), bary};
      for (uint32_t g : faces_[face].neighbour)
        if (g != kInvalid && strictlyInside(g, p, bary)) {
          face = g;
          return {Face(g), bary};
        }
    }
    const UvLocator::Hit hit = locator_.locate(p);
    face = hit.face.idx;
    return hit;
  }

  glm::dvec4 colorAt(Vec2 p, uint32_t& face, uint32_t& hint) const {
    const UvLocator::Hit hit = locate(p, face);
    const FaceInfo& info = faces_[hit.face.idx];
    uint32_t t = info.source;
    Vec3 w;
    if (info.linear) {
      w = hit.bary[0] * info.sourceWeights[0] + hit.bary[1] * info.sourceWeights[1] + hit.bary[2] * info.sourceWeights[2];
    } else {  // the face spans several source triangles: the one under this texel's point
      const Vec3 q = hit.bary[0] * position(info, 0) + hit.bary[1] * position(info, 1) + hit.bary[2] * position(info, 2);
      t = surface_.onTriangle(t, q) ? t : surface_.find(q, info.normal, hint != kInvalid ? hint : t);
      hint = t;
      w = surface_.weights(t, q);
    }

    glm::dvec4 color(1.0);
    if (src_.texture) {
      Vec2 uv(0.0);
      if (!src_.cornerTexcoords.empty())
        for (int k = 0; k < 3; ++k) uv += w[k] * Vec2(src_.cornerTexcoords[3 * size_t(t) + size_t(k)]);
      color = sampleTexture(*src_.texture, texOrigin_ + uv.x * texU_ + uv.y * texV_);
    }
    if (!src_.cornerColors.empty()) {
      glm::dvec4 vc(0.0);
      for (int k = 0; k < 3; ++k) vc += w[k] * glm::dvec4(src_.cornerColors[3 * size_t(t) + size_t(k)]);
      color *= glm::clamp(vc, glm::dvec4(0.0), glm::dvec4(1.0));
    }
    return color;
  }

  const GeometryImage& image_;
  const SurfaceMesh& disk_;
  const std::vector<Vec2>& diskUv_;
  const ColorSource& src_;
  int scale_;
  UvLocator locator_;
  SourceSurface surface_;
  std::vector<FaceInfo> faces_;
  Vec2 extent_;  // the parameter domain of a rectangular chart (snap/snap.h GridShape): the image uv times this
  std::vector<Stencil> stencils_;
  Vec2 texOrigin_, texU_, texV_;  // the texture transform as an affine map
};

// Runs body(k) for k in [0, count) on `workers` threads, handing out indices in order.
template <class Body>
void parallelFor(int workers, size_t count, const Body& body) {
  std::atomic<size_t> next{0};
  const auto work = [&] {
    for (size_t k; (k = next.fetch_add(1, std::memory_order_relaxed)) < count;) body(k);
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers && size_t(w) < count; ++w) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
}

}  // namespace

Rgba8Image sampleBaseColor(const GeometryImage& image, const SurfaceMesh& disk, const std::vector<Vec2>& diskUv,
                           const ColorSource& source, int scale, int threads) {
  checkInputs(image, disk, diskUv, source, scale);
  if (!source.texture && source.cornerColors.empty()) return {};
  Sampler sampler(image, disk, diskUv, source, scale);
  const int workers = threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
  constexpr size_t kFaceBlock = 4096;
  const size_t faces = sampler.numFaces();
  parallelFor(workers, (faces + kFaceBlock - 1) / kFaceBlock, [&](size_t b) {
    sampler.prepareFaces(b * kFaceBlock, std::min(faces, (b + 1) * kFaceBlock));
  });

  Rgba8Image out;
  out.width = sampler.width();
  out.height = sampler.height();
  out.rgba.resize(size_t(out.width) * size_t(out.height) * 4);
  parallelFor(workers, size_t(out.height), [&](size_t j) {
    sampler.row(int(j), &out.rgba[j * size_t(out.width) * 4]);
  });
  return out;
}

}  // namespace gim
