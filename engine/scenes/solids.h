#pragma once
// Closed solids built directly as triangle meshes (no CSG): consistently oriented outward,
// manifold, planar parts triangulated as grids or as rings around their holes. Feature counts
// below are for detectFeatures at 30 degrees; every round wall has facets of 360 / segments
// degrees, so they hold for segments >= 16. Round holes are regular `segments`-gons.
// All throw gim::Error(InvalidArgument) for segments < 8 and (Resource) for segments > 4096.
#include "mesh/mesh.h"

namespace gim::scenes {

// The unit corner tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1): faces {0,2,1}, {0,1,3},
// {0,3,2}, {1,2,3} in that order. The smallest closed mesh (genus 0).
SurfaceMesh tetrahedron();

// The paper's square torus: the cube [-1,1]^3 minus a round through-hole of radius 0.5 along z.
// Genus 1; 8 corners (the cube's vertices); 14 sharp segments: 12 cube edges and the 2 hole rims
// (closed loops). Each cube edge has ceil(segments / 4) mesh edges.
SurfaceMesh squareTorus(int segments = 16);

// The paper's pipe-hole, simplified: the cube [-1,1]^3
//  + a round boss of radius 0.5 on top, z in [1, 1.8];
//  - a blind hole of radius 0.25 along z drilled into the boss down to a flat bottom at z = 0.2;
//  - a through-hole of radius 0.3 along x, centred on y = 0, z = -0.4 (it stays below the blind
//    hole's bottom).
// Genus 1; 8 corners (the cube's vertices); 18 sharp segments: 12 cube edges and 6 closed loops
// (boss foot, boss top rim, blind-hole rim, blind-hole bottom, the x-hole's two rims).
SurfaceMesh pipeHole(int segments = 16);

// A slab [0, 2 * holes + 1] x [0, 3] x [0, 1] with `holes` unit square through-holes at
// x in [2i + 1, 2i + 2], y in [1, 2]: unit quads split in two. Genus `holes`. Throws
// gim::Error(InvalidArgument) for holes < 0 and (Resource) for holes > 100000.
SurfaceMesh holedSlab(int holes);

// A perforated plate, triangulated as CAD exporters do: `columns` x `rows` unit cells, z in
// [0, 0.4], a round through-hole of radius 0.3 (a `segments`-gon, a multiple of 4) at the centre
// of every cell but the first (x, y in [0, 1]). A face's cell is fanned from its 4 corners to the
// quarters of its hole (needles), one triangle per cell side. Genus columns * rows - 1 (23 by
// default, 2278 vertices). Throws gim::Error(InvalidArgument) for counts < 1 or segments not a
// multiple of 4 (or < 8), (Resource) for more than 10^6 cells or 4096 segments.
SurfaceMesh perforatedPlate(int columns = 6, int rows = 4, int segments = 48);

}  // namespace gim::scenes
