#pragma once
// A baked Scene as glTF 2.0 (.glb), and as one world-space triangle mesh.
//
// The .glb keeps the scene's structure: the same nodes in the same order (names, `matrix` when
// the node stores one, else translation / rotation / scale, each left out when it is the
// default), the same roots, one glTF mesh per SceneMesh (name kept) referenced by the same nodes
// (instancing kept), one triangle primitive per chart in the mesh's chart order: remesh(chart.image)
// (POSITION with min/max, NORMAL, indices: UNSIGNED_SHORT below 65535 vertices, else UNSIGNED_INT).
// glTF material i is scene material i (name, pbrMetallicRoughness factors, emissiveFactor,
// alphaMode, alphaCutoff for MASK only, doubleSided). A chart with a baseColor image gets its
// own material after those: a copy of its scene material plus baseColorTexture -> an embedded
// PNG (RGBA8, PNG row 0 = image row 0) with a LINEAR, CLAMP_TO_EDGE sampler; the texture is
// multiplied by baseColorFactor in glTF, as Chart::baseColor is stored without the factor.
// Its TEXCOORD_0 puts the vertex of pixel (x, y) of an n x n chart, at grid position
// s = x / (n - 1), t = y / (n - 1), where the attribute image has its sample for (s, t):
//   u = (s * (w - 1) + 0.5) / w,  v = (t * (h - 1) + 0.5) / h   (w x h the image size),
// so the image's texel centres (i / (w - 1) of the domain) land on glTF's texel centres
// ((i + 0.5) / w); glTF uv (0, 0) is the top-left of the PNG, its first row, image row y = 0.
// Buffer views are tightly packed (no byteStride), 4-byte aligned, in chart then texture
// order; the bytes depend only on the scene (fixed key order, shortest round-trip numbers).
#include <string>

#include "gimage/gimage.h"
#include "gimage/scene.h"

namespace gim {

// Writes `scene` to `path` atomically (writeFileAtomic). Throws gim::Error: InvalidArgument for
// an inconsistent scene (Scene::structureProblem, chart image sizes, an attribute image whose
// size does not match its pixels, a chart without triangles), non-finite or out-of-range
// values (naming the node / material / chart); Resource beyond the 4 GiB a .glb can hold; Io
// when the file cannot be written (no partial file is left).
void writeSceneGlb(const std::string& path, const Scene& scene);

// The world-space triangles of every instance (Scene::instances() order, then the mesh's chart
// order): each chart remeshed once and transformed per instance, normals by the inverse
// transpose (the cofactor matrix, so a singular transform still has defined normals), winding
// reversed where the transform's determinant is negative so that triangles keep facing out.
// texcoords stay empty. Throws gim::Error(InvalidArgument) for an inconsistent scene.
RenderMesh flattenScene(const Scene& scene);

}  // namespace gim
