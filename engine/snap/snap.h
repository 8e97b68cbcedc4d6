#pragma once
// Grid alignment to sharp features (paper §3.1), exactly as the paper orders it:
//  1. corners: each corner moves its closest sample onto itself; a sample closest to several
//     corners takes the closest one; corner samples never move again;
//  2. edge pass 1: for every intersection of a sharp edge with a grid edge (grid edges as
//     displaced by step 1), the closer of the grid edge's two end samples is the candidate; each
//     sample keeps its closest intersection; then all candidates move at once and are marked;
//  3. edge pass 2: the same, but where the closer end sample was marked (moved) in pass 1 the
//     other end sample may take the intersection.
// Samples on the square's boundary slide along their side only (an intersection off their side
// is projected onto it along the side is not taken: only intersections on the side count); the
// four image corners never move. Beyond the paper: a move that would make a grid quad fold
// (non-positive area in the parameter domain, for either triangulation) is refused and counted.
#include <cstdint>
#include <vector>

#include "features/features.h"
#include "mesh/mesh.h"

namespace gim {

enum class SnapKind : uint8_t { None = 0, Corner = 1, Edge = 2 };  // values = gim_conventions.h

struct SnapOptions {
  bool corners = true;
  bool pass1 = true;
  bool pass2 = true;  // pass2 requires pass1
};

struct SnapStats {
  size_t cornersSnapped = 0;
  size_t cornersDropped = 0;     // corners that lost their sample to a closer corner
  size_t edgePass1 = 0;
  size_t edgePass2 = 0;
  size_t refusedFold = 0;        // moves refused because a quad would fold
  size_t intersections = 0;      // sharp-edge / grid-edge intersections found (pass 1)
};

struct SampleGrid {
  int n = 0;                     // n x n samples; sample (x, y) has index y * n + x
  std::vector<Vec2> uv;          // sample positions in the parameter domain
  std::vector<SnapKind> kind;    // what each sample snapped to
  std::vector<uint32_t> feature; // corner: vertex index; edge: edge index; else kInvalid
  std::vector<uint8_t> pass;     // 0 = not moved, 1 = corner, 2 = edge pass 1, 3 = edge pass 2
  SnapStats stats;

  size_t index(int x, int y) const { return size_t(y) * size_t(n) + size_t(x); }
  Vec2 regular(int x, int y) const { return Vec2(x, y) / double(n - 1); }
};

// The regular n x n grid (no snapping): the Gu et al. 2002 baseline.
SampleGrid regularGrid(int n);

// Deforms the regular grid. `uv` is the per-vertex parameterization in [0,1]^2.
SampleGrid alignGrid(const SurfaceMesh& mesh, const Features& features, const std::vector<Vec2>& uv,
                     int n, const SnapOptions& options = {});

}  // namespace gim
