#include "eval/bvh.h"

#include <algorithm>
#include <numeric>

namespace gim::eval {

namespace {

constexpr uint32_t kLeafSize = 4;

}  // namespace

double pointSegmentDistance2(const Vec3& p, const Vec3& a, const Vec3& b, Vec3* closest) {
  const Vec3 ab = b - a;
  const double len2 = glm::dot(ab, ab);
  double t = len2 > 0 ? glm::dot(p - a, ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const Vec3 q = a + t * ab;
  if (closest) *closest = q;
  const Vec3 d = p - q;
  return glm::dot(d, d);
}

// Voronoi-region walk over the triangle's vertices, edges and face (as in Ericson, Real-Time
// Collision Detection, 5.1.5), with the face case guarded for slivers.
double pointTriangleDistance2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* closest) {
  const Vec3 ab = b - a, ac = c - a;
  const Vec3 n = glm::cross(ab, ac);
  const double n2 = glm::dot(n, n);
  // Zero (or, relative to the edge lengths, vanishing) area: the triangle is its edges.
  if (!(n2 > 1e-30 * glm::dot(ab, ab) * glm::dot(ac, ac))) {
    Vec3 q0, q1, q2;
    const double d0 = pointSegmentDistance2(p, a, b, &q0);
    const double d1 = pointSegmentDistance2(p, b, c, &q1);
    const double d2 = pointSegmentDistance2(p, c, a, &q2);
    double d = d0;
    Vec3 q = q0;
    if (d1 < d) d = d1, q = q1;
    if (d2 < d) d = d2, q = q2;
    if (closest) *closest = q;
    return d;
  }

  auto result = [&](const Vec3& q) {
    if (closest) *closest = q;
    const Vec3 d = p - q;
    return glm::dot(d, d);
  };
  const Vec3 ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return result(a);
  const Vec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return result(b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return result(a + (d1 / (d1 - d3)) * ab);
  const Vec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return result(c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return result(a + (d2 / (d2 - d6)) * ac);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return result(b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b));
  // Inside the face: project onto the plane.
  const double t = glm::dot(ap, n) / n2;
  return result(p - t * n);
}

Bvh::Bvh(std::span<const Box> boxes) {
  const uint32_t count = uint32_t(boxes.size());
  if (count == 0) return;
  order_.resize(count);
  std::iota(order_.begin(), order_.end(), 0u);
  std::vector<Vec3> centre(count);
  for (uint32_t i = 0; i < count; ++i) centre[i] = 0.5 * (boxes[i].lo + boxes[i].hi);

  nodes_.reserve(2 * (count / kLeafSize + 1));
  nodes_.push_back({});
  struct Task {
    uint32_t node, first, count;
  };
  std::vector<Task> tasks{{0, 0, count}};
  while (!tasks.empty()) {
    const Task task = tasks.back();
    tasks.pop_back();
    Box box, centres;
    for (uint32_t i = task.first; i < task.first + task.count; ++i) {
      box.grow(boxes[order_[i]]);
      centres.grow(centre[order_[i]]);
    }
    nodes_[task.node].box = box;
    if (task.count <= kLeafSize) {
      nodes_[task.node].first = task.first;
      nodes_[task.node].count = task.count;
      continue;
    }
    // Median split along the longest axis of the centres: balanced, so the depth stays below
    // log2(count) and the query stack cannot overflow.
    const Vec3 extent = centres.hi - centres.lo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    const uint32_t half = task.count / 2;
    auto begin = order_.begin() + task.first;
    std::nth_element(begin, begin + half, begin + task.count, [&](uint32_t a, uint32_t b) {
      const double ca = centre[a][axis], cb = centre[b][axis];
      return ca < cb || (ca == cb && a < b);
    });
    const uint32_t left = uint32_t(nodes_.size());
    nodes_.push_back({});
    nodes_.push_back({});
    nodes_[task.node].first = left;
    nodes_[task.node].count = 0;
    tasks.push_back({left, task.first, half});
    tasks.push_back({left + 1, task.first + half, task.count - half});
  }
}

}  // namespace gim::eval
