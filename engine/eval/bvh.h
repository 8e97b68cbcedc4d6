#pragma once
// Internal to eval: a bounding-volume hierarchy over boxes (triangles, segments) for exact
// nearest-primitive queries, and the point-triangle / point-segment distances it is used with.
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "mesh/mesh.h"

namespace gim::eval {

struct Box {
  Vec3 lo{std::numeric_limits<double>::infinity()};
  Vec3 hi{-std::numeric_limits<double>::infinity()};
  void grow(const Vec3& p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  void grow(const Box& b) {
    lo = glm::min(lo, b.lo);
    hi = glm::max(hi, b.hi);
  }
};

// Squared distance from p to the closest point of triangle (a, b, c); *closest receives that
// point. A degenerate (zero-area) triangle is treated as its three edges.
double pointTriangleDistance2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* closest = nullptr);
double pointSegmentDistance2(const Vec3& p, const Vec3& a, const Vec3& b, Vec3* closest = nullptr);

struct Nearest {
  uint32_t primitive = kInvalid;
  double distance2 = std::numeric_limits<double>::infinity();
};

class Bvh {
public:
  Bvh() = default;
  explicit Bvh(std::span<const Box> boxes);

  bool empty() const { return nodes_.empty(); }

  // The primitive nearest to p: `distance2(i)` is the squared distance from p to primitive i.
  // Among primitives at the same computed distance the lowest index wins, so the answer does
  // not depend on the traversal order, nor on `hint`: a primitive likely to be near (the
  // previous answer of a coherent sequence of queries) whose distance bounds the search.
  // Only primitives closer than sqrt(limit2) are searched for; with none, the result has no
  // primitive (kInvalid) and distance2 = limit2.
  template <class Distance2>
  Nearest nearest(const Vec3& p, Distance2&& distance2, uint32_t hint = kInvalid,
                  double limit2 = std::numeric_limits<double>::infinity()) const {
    Nearest best;
    best.distance2 = limit2;
    if (nodes_.empty()) return best;
    if (hint < order_.size()) {
      const double d = distance2(hint);
      if (d <= best.distance2) best = {hint, d};
    }
    uint32_t stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes_[stack[--top]];
      if (boxDistance2(node.box, p) > best.distance2) continue;
      if (node.count > 0) {
        for (uint32_t i = node.first; i < node.first + node.count; ++i) {
          const uint32_t prim = order_[i];
          const double d = distance2(prim);
          if (d < best.distance2 || (d == best.distance2 && prim < best.primitive)) best = {prim, d};
        }
        continue;
      }
      // Push the farther child first so the nearer one is searched first.
      const uint32_t l = node.first, r = node.first + 1;
      const double dl = boxDistance2(nodes_[l].box, p), dr = boxDistance2(nodes_[r].box, p);
      if (dl <= dr) {
        stack[top++] = r;
        stack[top++] = l;
      } else {
        stack[top++] = l;
        stack[top++] = r;
      }
    }
    return best;
  }

private:
  struct Node {
    Box box;
    uint32_t first = 0;  // leaf: first index into order_; inner: index of the left child (right = +1)
    uint32_t count = 0;  // primitives in a leaf, 0 for an inner node
  };

  static double boxDistance2(const Box& b, const Vec3& p) {
    const Vec3 d = glm::max(glm::max(b.lo - p, p - b.hi), Vec3(0));
    return glm::dot(d, d);
  }

  std::vector<Node> nodes_;
  std::vector<uint32_t> order_;
};

}  // namespace gim::eval
