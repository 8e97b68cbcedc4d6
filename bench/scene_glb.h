#pragma once
// Generated input scenes for gim_bench's scene table, and the binary glTF writer that stores
// them: the scenes go through readScene like any file, and gltfpack reads the same bytes.
#include <functional>
#include <string>

#include "io/input_scene.h"
#include "mesh/mesh.h"

namespace gim::bench {

// Appends `mesh`, transformed by `xf` (orientation-preserving), to `prim` the way an author's
// export stores a faceted solid: one point per (vertex, normal), the normal the area-weighted
// average of the faces around the vertex whose normals are within `creaseDeg` of the corner's
// face, so normals split exactly at creases. `color` (empty for none) gives COLOR_0 from the
// transformed position; a primitive has colours on all points or on none.
void appendSolid(InputPrimitive& prim, const SurfaceMesh& mesh, const glm::dmat4& xf, double creaseDeg,
                 const std::function<glm::vec4(const Vec3&)>& color = {});

// The .glb bytes of `scene`: one buffer; per primitive POSITION (with min / max), NORMAL,
// TEXCOORD_0 and COLOR_0 (VEC4 float) where present, uint32 indices; material factors; nodes
// with `matrix` or TRS; scene 0 = the roots. Deterministic. Throws gim::Error(InvalidArgument)
// for a scene with textures (not written) or attribute arrays whose sizes do not match.
std::string encodeSceneGlb(const InputScene& scene);

// Three solids (square torus, pipe-hole, open box) in one primitive of one mesh, COLOR_0 a
// smooth function of position: several charts from one primitive, vertex colours.
InputScene componentsScene();
// A pipe-hole referenced by four nodes (identity, rotated, mirrored, scaled by 0.5) under one
// parent, and a holed slab, each mesh with its own material colour: instancing, a mirrored
// instance, a hierarchy.
InputScene instancedScene();

}  // namespace gim::bench
