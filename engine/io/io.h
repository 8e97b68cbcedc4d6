#pragma once
// Mesh files. Readers: OBJ, OFF, PLY (ASCII and binary), glTF 2.0 (.gltf/.glb). Inputs must be
// regular files of at most 4 GiB. Polygons of more than 4 corners are ear-clipped in their
// best-fit plane (quads fanned); vertices are welded by exact position (glTF and STL-like data split vertices
// at normal and uv seams). Writers: OBJ and binary glTF (.glb) with normals. Every failure is a
// gim::Error whose message starts with the path as given and names the place in the file's own
// numbering: "line N" for OBJ, polygon "face N" (0-based) for OFF/PLY, "mesh M primitive P
// (node N) triangle T" for glTF; vertex numbers are the file's (1-based in OBJ). Writers are
// atomic (temporary file, then rename): a failed write leaves no partial file.
#include <string>
#include <utility>
#include <vector>

#include "gimage/gimage.h"
#include "mesh/mesh.h"

namespace gim {

struct ReadOptions {
  bool weld = true;  // merge vertices with bit-identical positions
};

// What a reader found besides the mesh.
struct ReadInfo {
  size_t rawVertices = 0;   // vertices in the file (before welding)
  size_t rawFaces = 0;      // polygons in the file (before triangulation)
  // Welded vertex pairs (indices into the returned mesh) where the input split its normals:
  // the smoothing-group sharp edges for --sharp-from-normals. Only filled for glTF and OBJ
  // with vn; each pair is an edge of the mesh, sorted, unique.
  std::vector<std::pair<uint32_t, uint32_t>> normalSeamEdges;
};

// Reads by extension (.obj .off .ply .gltf .glb, case-insensitive).
SurfaceMesh readMesh(const std::string& path, const ReadOptions& options = {}, ReadInfo* info = nullptr);


// Reads any supported file as a plain triangle soup without welding or validation (for
// evaluating reconstructions, which may legitimately contain degenerate triangles). Normals are
// taken from the file where it has them per corner (OBJ vn, glTF NORMAL), else face normals.
// Vertex layout: where every corner's normal is the normal of its own file vertex (glTF; OBJ with
// "f i//i"), the file's vertices are kept one to one, so writeMesh -> readTriangleSoup is exact;
// otherwise there is one vertex per distinct (position, normal) pair in order of first use, and
// one per corner where the file gives no normal.
RenderMesh readTriangleSoup(const std::string& path);

// Writes by extension (.obj or .glb). Throws gim::Error.
void writeMesh(const std::string& path, const RenderMesh& mesh);
// Convenience: a SurfaceMesh with angle-weighted vertex normals.
RenderMesh toRenderMesh(const SurfaceMesh& mesh);

// Writes `bytes` to `path` atomically (path.tmp-XXXX in the same folder, then rename).
void writeFileAtomic(const std::string& path, const std::string& bytes);

}  // namespace gim
