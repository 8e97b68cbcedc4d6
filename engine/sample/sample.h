#pragma once
// Sampling (paper §3.2): position image, uv image (the deformed grid), 8 octant normals per
// sample, one diagonal bit per quad. Octants and the diagonal bit follow shaders/gim_conventions.h.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "features/features.h"
#include "gimage/gimage.h"
#include "mesh/mesh.h"
#include "snap/snap.h"

namespace gim {

struct SampleStats {
  size_t cornerSamples = 0;
  size_t edgeSamples = 0;
  size_t fallbackSamples = 0;   // snapped samples that fell back to the vertex normal
  size_t featureDiagonals = 0;  // quads whose diagonal follows a sharp feature
  size_t seamJoins = 0;         // runs of octants joined across a seam
};

// Samples the mesh at the grid (uv: per vertex of `mesh`; features: of `mesh`).
//  - position: barycentric in the uv triangle under the sample; a corner sample takes its vertex,
//    an edge sample the point of its mesh edge at its uv (projected onto the edge in uv).
//  - plain sample: vertex normals interpolated, or the face normal when the face has a vertex on
//    a sharp feature; the same in all 8 octants.
//  - corner / edge sample: each sharp edge leaving it is followed along its sharp chain (through
//    vertices of sharp valence 2) to the neighbour sample it reaches: the neighbour snapped onto
//    the chain that is closest along it (Fig. 7); if none is, the neighbour whose direction is
//    closest in angle to where the chain leaves the 1-ring polygon (or to where it ends, inside).
//    Corners: the faces between consecutive sharp edges (counter-clockwise) give angle-weighted
//    normals for the octants between their directions; edges: the face on the left of each
//    half-edge takes the octants counter-clockwise from its direction to the other's. Falls back
//    to the vertex normal (corner) / the mean of the two face normals (edge) when fewer than two
//    distinct directions are reached or they are not in counter-clockwise order.
//  - border samples: at a mesh boundary vertex the faces run from one boundary edge to the other
//    over the octants used by existing quads; octants outside the square (never read) copy the
//    nearest used octant's normal.
//  - diagonal bit: the diagonal whose two samples are joined by a sharp chain (one reached the
//    other through the snapped-neighbour rule above); otherwise, or if both are, a diagonal whose
//    two triangles both face the sum of the quad's 32 octant normals (dot > 0) over one with a
//    triangle that does not (a quad folded over a reflex corner keeps its unfolded split, three
//    samples on a line make no zero-area triangle), then the shorter 3D diagonal of the stored
//    positions (tie: A-C). Before those two rules: a quad at a square corner where the mesh's
//    interior angle (at the vertex with that corner's uv) is at least pi - 1e-3, and whose two
//    border edges are on the input boundary (not on a seam), takes the diagonal through the
//    corner, as its triangle across the corner would lie outside the chart (over a neighbouring
//    chart's corner triangle: a fin after welding) or be a sliver.
//  - seams (`seam` given, for a disk cut from a closed mesh or one of higher genus): border
//    samples take seam->position (so mates are bit-identical) and the mesh's vertex normals are
//    replaced by seam->vertexNormal when it is given. Then (paper §3.2, last paragraph) every
//    border sample's used octants are split into runs of equal normals; the run beside the seam
//    edge ahead of a sample is joined with the run beside the same seam edge at the sample across
//    it (seam->ahead), unless the mesh edge there is sharp; joined runs take the normalized sum of
//    their normals. A sharp segment jumping across the seam so keeps one normal on each side of it,
//    and smooth regions get identical normals on both sides.
// The caller fills source, sharpAngleDeg and snapped. With `sharpNormals` false (the --no-snap
// baseline) every sample is sampled as plain with interpolated vertex normals (no feature test),
// snap kind none and feature kInvalid, and every quad takes the shorter 3D diagonal.
// Throws gim::Error(InvalidArgument) when the sizes of grid, uv and features do not match the
// mesh or n < 2, or the seam's arrays do not have 4(n-1) entries (vertexNormal: 0 or one per
// vertex); a snapped sample whose feature index is out of range is sampled as plain.
GeometryImage sampleGeometryImage(const SurfaceMesh& mesh, const Features& features,
                                  const std::vector<Vec2>& uv, const SampleGrid& grid,
                                  bool sharpNormals = true, SampleStats* stats = nullptr,
                                  const SeamInfo* seam = nullptr);

}  // namespace gim
