#pragma once
// Half-edge triangle mesh with typed handles (pmp-style: connectivity in arrays, opposite
// half-edge implicit as index xor 1, edge = half-edge index / 2).
//
// A SurfaceMesh is always a valid oriented 2-manifold (possibly with boundary): the only way to
// make one is SurfaceMesh::build, which validates the triangle soup and throws gim::Error naming
// the problem and the face or vertex (non-manifold edge or vertex, inconsistent orientation,
// degenerate face, NaN/Inf coordinate, index out of range, empty mesh).
//
// Boundary half-edges exist (face() invalid), so every vertex has a complete one-ring.
// For a boundary vertex, halfedge(v) is its outgoing boundary half-edge (face() invalid), the
// last one counter-clockwise: a rotation with nextAroundVertex() from it visits the interior
// spokes in counter-clockwise order, the faces of those half-edges in order, and comes back.
#include <array>
#include <cstdint>
#include <iterator>
#include <span>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/invalid.h"

namespace gim {

using Vec2 = glm::dvec2;
using Vec3 = glm::dvec3;


template <class Tag>
struct Handle {
  uint32_t idx = kInvalid;
  constexpr Handle() = default;
  constexpr explicit Handle(uint32_t i) : idx(i) {}
  constexpr bool valid() const { return idx != kInvalid; }
  friend constexpr bool operator==(Handle a, Handle b) { return a.idx == b.idx; }
  friend constexpr auto operator<=>(Handle a, Handle b) { return a.idx <=> b.idx; }
};
using Vertex = Handle<struct VertexTag>;
using Halfedge = Handle<struct HalfedgeTag>;
using Edge = Handle<struct EdgeTag>;
using Face = Handle<struct FaceTag>;

using Triangle = std::array<uint32_t, 3>;

// The angle at p between the directions to a and b, in [0, pi] (atan2 of |u x w| and u . w).
double cornerAngle(const Vec3& p, const Vec3& a, const Vec3& b);

// Two unit vectors t0, t1 spanning the plane of unit normal n, with (t0, t1, n) right-handed:
// counter-clockwise in (t0, t1) coordinates is counter-clockwise seen from n's side.
std::array<Vec3, 2> planeBasis(const Vec3& n);

class SurfaceMesh {
public:
  SurfaceMesh() = default;

  // Builds the half-edge structure from a triangle soup and validates it. `source` names the
  // input in error messages (a file name, or "<generated>"). Vertices that no face references
  // are dropped (indices are compacted, order kept). Throws gim::Error.
  static SurfaceMesh build(std::vector<Vec3> points, std::span<const Triangle> triangles,
                           const std::string& source = "<mesh>");

  size_t numVertices() const { return points_.size(); }
  size_t numFaces() const { return faceHalfedge_.size(); }
  size_t numHalfedges() const { return to_.size(); }
  size_t numEdges() const { return to_.size() / 2; }

  const Vec3& position(Vertex v) const { return points_[v.idx]; }
  const std::vector<Vec3>& positions() const { return points_; }
  // Index of v in the original soup passed to build() (before unreferenced vertices were dropped).
  uint32_t sourceIndex(Vertex v) const { return sourceIndex_[v.idx]; }

  Halfedge halfedge(Vertex v) const { return Halfedge(vertexHalfedge_[v.idx]); }
  Halfedge halfedge(Face f) const { return Halfedge(faceHalfedge_[f.idx]); }
  Halfedge halfedge(Edge e, int i) const { return Halfedge(e.idx * 2 + uint32_t(i)); }

  Vertex toVertex(Halfedge h) const { return Vertex(to_[h.idx]); }
  Vertex fromVertex(Halfedge h) const { return Vertex(to_[h.idx ^ 1u]); }
  Halfedge next(Halfedge h) const { return Halfedge(next_[h.idx]); }
  Halfedge prev(Halfedge h) const { return Halfedge(prev_[h.idx]); }
  static Halfedge opposite(Halfedge h) { return Halfedge(h.idx ^ 1u); }
  static Edge edge(Halfedge h) { return Edge(h.idx >> 1); }
  Face face(Halfedge h) const { return Face(face_[h.idx]); }

  // Counter-clockwise rotation around fromVertex(h): the next outgoing half-edge.
  Halfedge nextAroundVertex(Halfedge h) const { return opposite(prev(h)); }
  // Clockwise rotation around fromVertex(h).
  Halfedge prevAroundVertex(Halfedge h) const { return next(opposite(h)); }

  // The outgoing half-edges of a vertex, counter-clockwise from halfedge(v) (for a boundary
  // vertex its boundary half-edge first), each once: for (Halfedge h : mesh.outgoing(v)).
  class OutgoingRange {
  public:
    class iterator {
    public:
      Halfedge operator*() const { return h_; }
      iterator& operator++() {
        h_ = mesh_->nextAroundVertex(h_);
        done_ = h_ == start_;
        return *this;
      }
      bool operator==(std::default_sentinel_t) const { return done_; }

    private:
      friend class OutgoingRange;
      iterator(const SurfaceMesh* mesh, Halfedge start) : mesh_(mesh), h_(start), start_(start), done_(!start.valid()) {}
      const SurfaceMesh* mesh_;
      Halfedge h_, start_;
      bool done_;
    };
    iterator begin() const { return iterator(mesh_, start_); }
    std::default_sentinel_t end() const { return {}; }

  private:
    friend class SurfaceMesh;
    OutgoingRange(const SurfaceMesh* mesh, Halfedge start) : mesh_(mesh), start_(start) {}
    const SurfaceMesh* mesh_;
    Halfedge start_;
  };
  OutgoingRange outgoing(Vertex v) const { return OutgoingRange(this, halfedge(v)); }

  bool isBoundary(Halfedge h) const { return face_[h.idx] == kInvalid; }
  bool isBoundary(Edge e) const { return isBoundary(halfedge(e, 0)) || isBoundary(halfedge(e, 1)); }
  bool isBoundary(Vertex v) const { return isBoundary(halfedge(v)); }

  // The three vertices of f in counter-clockwise order, starting at toVertex(halfedge(f)).
  std::array<Vertex, 3> vertices(Face f) const;
  // Half-edge from a to b, invalid if there is none.
  Halfedge findHalfedge(Vertex a, Vertex b) const;
  size_t valence(Vertex v) const;

  Vec3 faceNormal(Face f) const;  // unit normal (zero for a degenerate face)
  double faceArea(Face f) const;
  // Angle-weighted vertex normal (unit).
  Vec3 vertexNormal(Vertex v) const;
  // Sum of the face angles at v: 2 pi inside a flat region, pi on a straight piece of boundary,
  // pi / 2 at the corner of a flat square.
  double angleSum(Vertex v) const;
  // Dihedral angle at an interior edge in radians: 0 for coplanar faces, pi for a fold back.
  double dihedralAngle(Edge e) const;
  double edgeLength(Edge e) const;
  // The bend of the surface at an inner edge, spread over the edge's diamond (its two ends and
  // its two faces' centroids): the diamond's area, the dihedral angle, and the integral of k^2
  // over the diamond with k = angle / (centroid-to-centroid distance). All 0 for a boundary or
  // degenerate edge.
  struct EdgeBend {
    double area = 0, angle = 0, curvature2 = 0;
  };
  EdgeBend edgeBend(Edge e) const;
  // The unit normal of the plane the mesh lies on, else (0, 0, 0): every vertex within 1e-3 of
  // the bounding-box diagonal of the plane through the vertices' mean whose normal is the sum of
  // the faces' area vectors. By distance, not by face normals, and loosely: a CAD face's slivers
  // have arbitrary normals, and its vertices are written with a few digits (block: 1e-4 off).
  Vec3 flatNormal() const;

  // Connected components (by faces) and boundary loops (each a list of boundary half-edges in
  // order). Euler characteristic V - E + F.
  size_t numComponents() const;
  std::vector<std::vector<Halfedge>> boundaryLoops() const;
  long eulerCharacteristic() const { return long(numVertices()) - long(numEdges()) + long(numFaces()); }

  // Axis-aligned bounding box.
  std::array<Vec3, 2> bounds() const;

  // The triangle soup this mesh was built from (compacted indices), for writers.
  std::vector<Triangle> triangles() const;

private:
  std::vector<Vec3> points_;
  std::vector<uint32_t> sourceIndex_;
  std::vector<uint32_t> vertexHalfedge_;
  std::vector<uint32_t> to_, next_, prev_, face_;
  std::vector<uint32_t> faceHalfedge_;
};

}  // namespace gim
