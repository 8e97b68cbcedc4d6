#include "lod/lod.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <map>
#include <string>

#include "core/error.h"
#include "gim_conventions.h"

namespace gim {

namespace {

bool powerOfTwo(int m) { return m > 0 && (m & (m - 1)) == 0; }

uint32_t bitsOf(float f) { return std::bit_cast<uint32_t>(f); }

bool samePosition(const glm::vec3& a, const glm::vec3& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void appendBits(std::vector<uint32_t>& key, const glm::vec3& p) {
  key.push_back(bitsOf(p.x));
  key.push_back(bitsOf(p.y));
  key.push_back(bitsOf(p.z));
}

// Quads per tile side at `level`.
int tileQuads(const GeometryImage& finest, const LodChain& chain, size_t level) {
  return (lodLevel(finest, chain, level).width - 1) / chain.tiles;
}

void checkChain(const GeometryImage& finest, const LodChain& chain, const char* what) {
  if (const std::string p = sizeProblem(finest); !p.empty())
    throw Error(ErrorKind::InvalidArgument, std::string(what) + ": " + p);
  if (chain.empty()) throw Error(ErrorKind::InvalidArgument, std::string(what) + ": the chart has no LOD chain");
  if (const std::string p = lodProblem(finest, chain); !p.empty())
    throw Error(ErrorKind::InvalidArgument, std::string(what) + ": " + p);
}

}  // namespace

std::vector<int> lodLevelSizes(int n0, int maxLevels, int minSize) {
  std::vector<int> sizes{n0};
  if (n0 < minSize || !powerOfTwo(n0 - 1)) return sizes;
  while (maxLevels <= 0 || int(sizes.size()) < maxLevels) {
    const int m = sizes.back() - 1;
    if (m < 2 || m / 2 + 1 < minSize) break;
    sizes.push_back(m / 2 + 1);
  }
  return sizes;
}

const GeometryImage& lodLevel(const GeometryImage& finest, const LodChain& chain, size_t level) {
  if (level == 0) return finest;
  if (level > chain.levels.size())
    throw Error(ErrorKind::InvalidArgument, "LOD level " + std::to_string(level) + " of a chain of " +
                                                std::to_string(chain.levelCount()));
  return chain.levels[level - 1];
}

LodTopology lodTopology(const GeometryImage& finest, const LodChain& chain) {
  checkChain(finest, chain, "LOD topology");
  const int T = chain.tiles;
  const size_t L = chain.levelCount();
  LodTopology out;
  out.tiles = T;
  const uint32_t corners = uint32_t((T + 1) * (T + 1)), edges = uint32_t(2 * T * (T + 1));
  out.cornerGroup.resize(corners);
  out.edgeGroup.resize(edges);
  for (uint32_t c = 0; c < corners; ++c) out.cornerGroup[c] = c;
  for (uint32_t e = 0; e < edges; ++e) out.edgeGroup[e] = e;
  const auto sample = [&](size_t level, int x, int y) -> const glm::vec3& {
    const GeometryImage& img = lodLevel(finest, chain, level);
    return img.position[size_t(y) * size_t(img.width) + size_t(x)];
  };

  // Border corners: grouped by their positions at every level.
  std::map<std::vector<uint32_t>, uint32_t> cornerOf;
  for (int cy = 0; cy <= T; ++cy)
    for (int cx = 0; cx <= T; ++cx) {
      if (cx != 0 && cx != T && cy != 0 && cy != T) continue;
      std::vector<uint32_t> key;
      for (size_t l = 0; l < L; ++l) {
        const int q = tileQuads(finest, chain, l);
        appendBits(key, sample(l, cx * q, cy * q));
      }
      const uint32_t c = uint32_t(cy * (T + 1) + cx);
      out.cornerGroup[c] = cornerOf.emplace(std::move(key), c).first->second;
    }

  // Border edges: an edge and the one whose samples are its own reversed, at every level.
  struct BorderEdge {
    uint32_t index;
    int x0, y0, dx, dy;  // first corner and direction on the lattice
  };
  std::vector<BorderEdge> border;
  // In the border's counter-clockwise order, in which a seam's two sides run opposite ways.
  for (int c = 0; c < T; ++c) {
    border.push_back({uint32_t(c), c, 0, 1, 0});                                   // bottom row, +x
    border.push_back({uint32_t(T * T + c), c + 1, T, -1, 0});                      // top row, -x
    border.push_back({uint32_t(T * (T + 1) + c * (T + 1)), 0, c + 1, 0, -1});      // left column, -y
    border.push_back({uint32_t(T * (T + 1) + c * (T + 1) + T), T, c, 0, 1});       // right column, +y
  }
  const auto edgeKey = [&](const BorderEdge& e, bool reversed) {
    std::vector<uint32_t> key;
    for (size_t l = 0; l < L; ++l) {
      const int q = tileQuads(finest, chain, l);
      for (int k = 0; k <= q; ++k) {
        const int s = reversed ? q - k : k;
        appendBits(key, sample(l, e.x0 * q + e.dx * s, e.y0 * q + e.dy * s));
      }
    }
    return key;
  };
  std::map<std::vector<uint32_t>, std::vector<uint32_t>> edgesOf;
  for (const BorderEdge& e : border) edgesOf[edgeKey(e, false)].push_back(e.index);
  for (const BorderEdge& e : border) {
    const auto it = edgesOf.find(edgeKey(e, true));
    if (it == edgesOf.end()) continue;
    for (uint32_t f : it->second)
      if (f != e.index) {
        const uint32_t g = std::min(e.index, f);
        out.edgeGroup[e.index] = std::min(out.edgeGroup[e.index], g);
        out.edgeGroup[f] = std::min(out.edgeGroup[f], g);
      }
  }
  return out;
}

LodBorderLevels lodBorderLevels(const LodTopology& topology, std::span<const uint8_t> tileLevel) {
  const int T = topology.tiles;
  if (T < 1 || tileLevel.size() != size_t(T) * size_t(T) ||
      topology.cornerGroup.size() != size_t((T + 1) * (T + 1)) || topology.edgeGroup.size() != size_t(2 * T * (T + 1)))
    throw Error(ErrorKind::InvalidArgument, "LOD border levels: " + std::to_string(tileLevel.size()) +
                                                " tile levels for a topology of " + std::to_string(T) + " tiles per side");
  LodBorderLevels out;
  out.corner.assign(topology.cornerGroup.size(), 0);
  out.edge.assign(topology.edgeGroup.size(), 0);
  for (int j = 0; j < T; ++j)
    for (int i = 0; i < T; ++i) {
      const uint8_t a = tileLevel[size_t(j * T + i)];
      for (int c : {j * (T + 1) + i, j * (T + 1) + i + 1, (j + 1) * (T + 1) + i, (j + 1) * (T + 1) + i + 1}) {
        uint8_t& g = out.corner[topology.cornerGroup[size_t(c)]];
        g = std::max(g, a);
      }
      for (int e : {j * T + i, (j + 1) * T + i, T * (T + 1) + j * (T + 1) + i, T * (T + 1) + j * (T + 1) + i + 1}) {
        uint8_t& g = out.edge[topology.edgeGroup[size_t(e)]];
        g = std::max(g, a);
      }
    }
  for (size_t c = 0; c < out.corner.size(); ++c) out.corner[c] = out.corner[topology.cornerGroup[c]];
  for (size_t e = 0; e < out.edge.size(); ++e) out.edge[e] = out.edge[topology.edgeGroup[e]];
  return out;
}

std::vector<LodCorner> lodStream(const GeometryImage& finest, const LodChain& chain, const LodTopology& topology,
                                 std::span<const uint8_t> tileLevel) {
  checkChain(finest, chain, "LOD stream");
  const int T = chain.tiles;
  if (topology.tiles != T)
    throw Error(ErrorKind::InvalidArgument, "LOD stream: a topology of " + std::to_string(topology.tiles) +
                                                " tiles per side for a chain of " + std::to_string(T));
  const size_t L = chain.levelCount();
  for (size_t t = 0; t < tileLevel.size(); ++t)
    if (tileLevel[t] >= L)
      throw Error(ErrorKind::InvalidArgument, "LOD stream: tile " + std::to_string(t) + " at level " +
                                                  std::to_string(tileLevel[t]) + " of a chain of " + std::to_string(L));
  const LodBorderLevels border = lodBorderLevels(topology, tileLevel);
  std::vector<int> quads(L);
  for (size_t l = 0; l < L; ++l) quads[l] = tileQuads(finest, chain, l);

  const auto cornerAt = [&](int cx, int cy) {
    const uint32_t m = border.corner[size_t(cy * (T + 1) + cx)];
    return LodCorner{m, uint32_t(cx * quads[m]), uint32_t(cy * quads[m]), 0};
  };
  // Where tile (ti, tj) at level a puts its sample (px, py).
  const auto place = [&](int ti, int tj, uint32_t a, int px, int py) {
    const int q = quads[a], lx = px - ti * q, ly = py - tj * q;
    const bool onX = lx == 0 || lx == q, onY = ly == 0 || ly == q;
    if (onX && onY) return cornerAt(ti + lx / q, tj + ly / q);
    if (!onX && !onY) return LodCorner{a, uint32_t(px), uint32_t(py), 0};
    const bool vertical = onX;  // the sample lies on a vertical tile edge
    const int cx = ti + lx / q, cy = tj + ly / q;
    const int e = vertical ? T * (T + 1) + tj * (T + 1) + cx : cy * T + ti;
    const uint32_t c = border.edge[size_t(e)];
    if (c <= a) return LodCorner{a, uint32_t(px), uint32_t(py), 0};
    const int along = vertical ? ly : lx, r = 1 << (c - a), qc = quads[c];
    const int k = (2 * along + r - 1) / (2 * r);  // along / r rounded, halves down
    if (k == 0 || k == qc) return vertical ? cornerAt(cx, tj + k / qc) : cornerAt(ti + k / qc, cy);
    return vertical ? LodCorner{c, uint32_t(cx * qc), uint32_t(tj * qc + k), 0}
                    : LodCorner{c, uint32_t(ti * qc + k), uint32_t(cy * qc), 0};
  };
  const auto positionOf = [&](const LodCorner& v) -> const glm::vec3& {
    const GeometryImage& img = lodLevel(finest, chain, v.level);
    return img.position[size_t(v.y) * size_t(img.width) + v.x];
  };

  std::vector<LodCorner> out;
  for (int tj = 0; tj < T; ++tj)
    for (int ti = 0; ti < T; ++ti) {
      const uint32_t a = tileLevel[size_t(tj * T + ti)];
      const GeometryImage& img = lodLevel(finest, chain, a);
      const int q = quads[a];
      for (int qy = 0; qy < q; ++qy)
        for (int qx = 0; qx < q; ++qx) {
          const int x = ti * q + qx, y = tj * q + qy;
          const uint32_t d = (img.flags[size_t(y) * size_t(img.width) + size_t(x)] & conv::kFlagDiagonalBD) ? 1u : 0u;
          for (uint32_t t = 0; t < 2; ++t) {
            LodCorner tri[3];
            for (uint32_t k = 0; k < 3; ++k) {
              const uint32_t i = d * 6 + t * 3 + k, c = conv::kTriCorner[i];
              tri[k] = place(ti, tj, a, x + conv::kCornerDx[c], y + conv::kCornerDy[c]);
              tri[k].octant = conv::kTriOctant[i];
            }
            const glm::vec3 &p0 = positionOf(tri[0]), &p1 = positionOf(tri[1]), &p2 = positionOf(tri[2]);
            if (samePosition(p0, p1) || samePosition(p1, p2) || samePosition(p0, p2)) continue;
            out.insert(out.end(), tri, tri + 3);
          }
        }
    }
  return out;
}

RenderMesh lodMesh(const GeometryImage& finest, const LodChain& chain, std::span<const LodCorner> stream) {
  RenderMesh mesh;
  mesh.positions.reserve(stream.size());
  mesh.normals.reserve(stream.size());
  mesh.indices.reserve(stream.size());
  for (const LodCorner& v : stream) {
    const GeometryImage& img = lodLevel(finest, chain, v.level);
    if (v.x >= uint32_t(img.width) || v.y >= uint32_t(img.height) || v.octant >= conv::kOctants)
      throw Error(ErrorKind::InvalidArgument, "LOD mesh: corner (" + std::to_string(v.x) + ", " + std::to_string(v.y) +
                                                  ") of level " + std::to_string(v.level) + " is outside it");
    const size_t pixel = size_t(v.y) * size_t(img.width) + v.x;
    mesh.indices.push_back(uint32_t(mesh.positions.size()));
    mesh.positions.push_back(img.position[pixel]);
    mesh.normals.push_back(img.octantNormal(pixel, v.octant));
  }
  return mesh;
}

std::vector<uint8_t> selectLodLevels(const LodChain& chain, const LodView& view) {
  const int T = chain.tiles;
  const size_t L = chain.levelCount();
  if (chain.bounds.size() != L * size_t(T) * size_t(T))
    throw Error(ErrorKind::InvalidArgument, "LOD selection: the chain has " + std::to_string(chain.bounds.size()) +
                                                " tile bounds, not " + std::to_string(L * size_t(T) * size_t(T)));
  const glm::mat4& m = view.model;
  const float scale = std::max({glm::length(glm::vec3(m[0])), glm::length(glm::vec3(m[1])), glm::length(glm::vec3(m[2]))});
  const float pixels = view.projScale * view.viewportHeight * 0.5f;
  std::vector<uint8_t> level(size_t(T) * size_t(T), 0);
  for (int j = 0; j < T; ++j)
    for (int i = 0; i < T; ++i)
      for (size_t l = L; l-- > 1;) {
        const LodTile& b = chain.tile(l, i, j);
        const glm::vec3 centre = glm::vec3(m * glm::vec4(b.center, 1.0f));
        const float distance = std::max(glm::length(centre - view.eye) - b.radius * scale, view.zNear);
        if (b.error * scale / distance * pixels <= view.pixelError) {
          level[size_t(j * T + i)] = uint8_t(l);
          break;
        }
      }
  return level;
}

}  // namespace gim
