#pragma once
// Polygon-soup repair: one triangle primitive as a file gives it (glTF sample models, CAD
// exports) in, clean connected components out, each a valid SurfaceMesh, every step counted.
//
// Steps, in order (each rule exact, so the result never depends on hashing or thread order):
//  1. weld: points at the same position (bit for bit, -0 == +0) become one vertex, the one with
//     the lowest input index; unreferenced points are ignored;
//  2. degenerate faces removed: a repeated (welded) index, a non-finite corner, or zero area as
//     SurfaceMesh::build judges it (twice the area not above 1e-12 * longest edge^2);
//  3. duplicate faces removed: the same three welded vertices as an earlier face, either way round;
//  4. edges with more than two faces are cut (non-manifold edges);
//  5. orientation: a breadth-first walk from each component's lowest face flips faces across
//     two-face edges; an edge whose two faces still disagree (a Moebius strip) is cut too;
//     components are the faces connected across uncut edges (a bowtie is two components);
//  6. each component keeps the orientation of the larger face area (reorientedFaces counts the
//     faces flipped against it); a closed component with negative signed volume is then turned
//     inside out (flippedComponents);
//  7. each vertex is split into one vertex per fan (faces around it linked across uncut edges).
// After these steps every component passes SurfaceMesh::build by construction (a fan is a path
// or a cycle of consistently oriented faces). Should build still refuse one, the face or vertex
// it names is dropped (droppedFaces) and the steps from 4 on run again, so it ends.
//
// Why by hand and not CGAL 5.5's Polygon Mesh Processing (read in its 5.5.1 headers):
// repair_polygon_soup removes only polygons left with fewer than three points (a zero-area
// triangle stays, and build would refuse it) and swaps polygons around to drop duplicates;
// orient_polygon_soup (the same Gueziec cutting as steps 4-7) keeps each component's first
// polygon's orientation instead of the area majority, gives no component ids, does not tell its
// visitor about the orientation-conflict edges it cuts (so nonManifoldEdges could not be
// counted), and on a 1M-triangle grid took about three times as long as steps 1-7 together
// (per-edge flat_sets; measured on the same machine). Its in-place edits (std::reverse of a
// polygon, points pushed back) could have been tracked per corner, but it would have saved
// little code. CGAL is the oracle in tests/test_repair.cpp instead: on the same soup it adds as
// many vertices and orients each component the same way or the opposite way.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mesh/mesh.h"

namespace gim {

struct RepairStats {
  size_t inputVertices = 0, inputTriangles = 0;
  size_t weldedVertices = 0;        // referenced points merged into a lower one by exact position
  size_t degenerateFaces = 0;       // removed: zero area, non-finite corner or repeated index
  size_t duplicateFaces = 0;        // removed: same vertex set as an earlier face (either orientation)
  size_t nonManifoldEdges = 0;      // edges with > 2 faces, or 2 faces that could not be oriented, cut
  size_t nonManifoldVertices = 0;   // welded vertices split into more than one (one per fan)
  size_t reorientedFaces = 0;       // faces flipped to make a component consistently oriented
  size_t flippedComponents = 0;     // closed components of negative volume turned inside out
  size_t components = 0, tinyComponents = 0;  // tiny: fewer than 4 faces (kept)
  size_t droppedFaces = 0;          // faces SurfaceMesh::build still refused (0 by construction)
};

struct RepairedComponent {
  SurfaceMesh mesh;                                  // valid, connected, consistently oriented
  // Per mesh vertex: the input point of its first corner (in mesh face order).
  std::vector<uint32_t> inputPoint;
  // Per mesh face f, per corner k in mesh.vertices(Face(f)) order: the input corner 3 * t + j
  // (triangles[t][j]) it came from. Mesh faces keep their input triangles' order, and a face
  // keeps its first corner: unflipped (j = 0, 1, 2), flipped (j = 0, 2, 1).
  std::vector<std::array<uint32_t, 3>> inputCorner;
};

// Repairs one primitive's soup. `points` may repeat positions (welded here); `source` starts
// every error message. Components come in order of their lowest input triangle; mesh vertices
// in order of first use by the faces. Deterministic: the same input gives the same output.
// `stats`, when given, is filled (also when it throws EmptyMesh).
// Throws gim::Error: IndexOutOfRange for an index >= points.size() (a reader bug, not a defect
// of the data), Resource for more than 2^32 / 3 triangles, and EmptyMesh only when no face is
// left: "<source>: no faces left after repair (12 degenerate, 3 duplicate)".
std::vector<RepairedComponent> repairSoup(std::span<const Vec3> points, std::span<const Triangle> triangles,
                                          const std::string& source, RepairStats* stats = nullptr);

}  // namespace gim
